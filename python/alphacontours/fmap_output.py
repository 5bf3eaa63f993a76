"""Output of the functional maps (:mod:`.fmaps`): correspondence files and pictures
(paper Figs. 1 and 19)."""

from __future__ import annotations

import json
import os
from typing import TYPE_CHECKING, Any, Union

import numpy as np

from . import _files
from .errors import SketchError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .fmap_search import FmapResult

PathLike = Union[str, "os.PathLike[str]"]

__all__ = ["correspondence_colors", "correspondence_figure", "save_correspondence", "save_figure"]


def save_figure(fig: Figure, path: PathLike, dpi: int = 110) -> None:
    """Save a figure atomically (:func:`alphacontours._files.save_figure`), white
    background."""
    _files.save_figure(fig, path, dpi=dpi, facecolor="white")


def save_correspondence(result: FmapResult, path: PathLike) -> None:
    """Write the correspondence atomically: ``.json`` (see :meth:`FmapResult.to_dict`) or
    ``.npz`` (the same keys as arrays; ``alphas`` ``(n, 2)``, ``energies`` with NaN)."""
    name = os.fspath(path)
    suffix = os.path.splitext(name)[1].lower()
    if suffix not in (".json", ".npz"):
        raise SketchError(
            f"{name}: unknown correspondence format {suffix!r} (expected .json or .npz)"
        )
    if suffix == ".json":
        _files.atomic_write(name, json.dumps(result.to_dict(), allow_nan=False))
    else:
        with _files.atomic_open(name, "wb") as f:
            _write_npz(result, f)


def _write_npz(result: FmapResult, f: Any) -> None:
    np.savez_compressed(
        f,
        alpha=np.asarray(result.alpha, dtype=np.float64),
        factor=np.float64(np.nan if result.factor is None else result.factor),
        automatic_alpha=np.asarray(result.automatic_alpha, dtype=np.float64),
        k=np.int64(result.k),
        alphas=np.asarray(result.alphas, dtype=np.float64).reshape(-1, 2),
        energies=np.asarray(result.energy, dtype=np.float64),
        points1=result.points1,
        points2=result.points2,
        stroke_offsets1=result.stroke_offsets1,
        stroke_offsets2=result.stroke_offsets2,
        correspondence=result.correspondence,
        correspondence21=result.correspondence21,
        C=result.C,
        relative_energies=np.asarray(result.relative_energy, dtype=np.float64),
        hit_shares=np.asarray(result.hit_share, dtype=np.float64),
    )


def correspondence_colors(points: np.ndarray) -> np.ndarray:
    """RGB colours ``(N, 3)`` that vary smoothly with position: hue from the normalised x
    coordinate, value from the normalised y coordinate (HSV)."""
    from matplotlib.colors import hsv_to_rgb

    p = np.asarray(points, dtype=np.float64)
    lo, hi = p.min(axis=0), p.max(axis=0)
    u = (p - lo) / np.where(hi > lo, hi - lo, 1.0)
    hsv = np.stack([0.85 * u[:, 0], np.full(len(p), 0.9), 0.35 + 0.65 * u[:, 1]], axis=1)
    return hsv_to_rgb(hsv)


def _draw_colored(
    ax: Any,
    shape: Any,
    points: np.ndarray,
    offsets: np.ndarray,
    colors: np.ndarray,
    y_down: bool,
    lw: float,
) -> None:
    from matplotlib.collections import LineCollection

    from .render import draw

    draw(ax, shape, strokes=[], y_down=y_down, fill="#eeeeee", outline="#bbbbbb")
    segs, cols = [], []
    for s in range(len(offsets) - 1):
        a, b = int(offsets[s]), int(offsets[s + 1])
        if b - a >= 2:
            segs.append(np.stack([points[a : b - 1], points[a + 1 : b]], axis=1))
            cols.append(0.5 * (colors[a : b - 1] + colors[a + 1 : b]))
    if segs:
        ax.add_collection(
            LineCollection(
                list(np.concatenate(segs)),
                colors=np.concatenate(cols),
                linewidths=lw,
                capstyle="round",
                zorder=3,
            )
        )


def correspondence_figure(
    result: FmapResult,
    *,
    titles: tuple[str, str] | None = None,
    y_down: bool = True,
    panel_size: float = 5.0,
    linewidth: float = 1.6,
) -> Figure:
    """Side-by-side picture of a correspondence (paper Figs. 1, 19): sketch 1 coloured by a
    smooth function of position (:func:`correspondence_colors`), sketch 2 coloured by the
    colour of its corresponding sample of sketch 1 (``correspondence21``). The sketches'
    shapes are drawn in light grey underneath. ``y_down``: y axis pointing down (SVG)."""
    from matplotlib.figure import Figure

    c1 = correspondence_colors(result.points1)
    c2 = c1[result.correspondence21]
    fig = Figure(figsize=(2 * panel_size, panel_size + 0.5), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    _draw_colored(ax1, result.shape1, result.points1, result.stroke_offsets1, c1, y_down, linewidth)
    _draw_colored(ax2, result.shape2, result.points2, result.stroke_offsets2, c2, y_down, linewidth)
    t1, t2 = titles or ("sketch 1", "sketch 2")
    ax1.set_title(f"{t1} (alpha {result.alpha[0]:.4g})", fontsize=9)
    ax2.set_title(f"{t2} (alpha {result.alpha[1]:.4g})", fontsize=9)
    i = result.best_index
    f = "" if result.factor is None else f", {result.factor:.3g} x automatic alpha"
    q = result.quality
    hits = f", hits {100 * q['hit_share']:.0f} % of the samples" if q else ""
    fig.suptitle(
        f"functional map, k = {result.k}{f}, relative energy {result.relative_energy[i]:.3g}{hits}",
        fontsize=10,
    )
    return fig
