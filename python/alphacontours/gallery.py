"""A gallery of the paper's figure types on given sketches (``alphacontours gallery``).

Figures (file names start with the figure number of the paper):

* ``fig12_<name>_laplacian.png`` / ``fig12_<name>_steklov.png``: the first Laplacian
  eigenfunctions restricted to the strokes, and the first Steklov eigenfunctions
  harmonically extended to the strokes (paper Fig. 12; as in the paper, with every hole of
  the shape filled; the Steklov operator is always the positive semi-definite
  boundary-element one of :func:`~alphacontours.steklov.sketch_steklov`, and only
  positive eigenvalues are drawn);
* ``fig13_<name>_fiedler.png``: the Fiedler vector on the mesh and on the strokes (13;
  holes filled as for Fig. 12);
* ``fig14_<name>_alpha_shape.png``: the classical alpha shape vs ours at the same alpha (14);
* ``fig18_<name>_robustness.png``: shapes at alpha, 1.25 alpha, 2 alpha, and at the
  resampling step h vs h / 4 (18);
* ``fig19_<name1>__<name2>_fmap.png``: the functional-map correspondence of consecutive
  pairs of the given sketches (1st with 2nd, 3rd with 4th, ...; 19);
* ``fig20_<name>_heat.png``: heat flow from a point source (20);
* ``fig21_<name>_harmonic.png``: harmonic interpolation between two values (21);
* ``fig22_<name>_arap.png``: an As-Rigid-As-Possible deformation (22).

Figures that rely on a module that is not there (``alphacontours.baselines``,
``heat``, ``harmonic``, ``arap``; looked up at run time) or whose computation fails are
skipped with a printed note (the alpha-shape comparison falls back to a local Delaunay
circumradius filter). ``index.html`` and ``README.md`` in the output folder list the
pictures with their captions and timings, and the notes.
"""

from __future__ import annotations

import html
import importlib
import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._files import atomic_write, save_figure
from ._typing import PathLike
from .errors import AlphaContoursError, SketchError
from .render import literal_text

__all__ = ["FIGURES", "GalleryEntry", "GalleryResult", "run_gallery"]

#: Figure numbers of the paper that the gallery can draw.
FIGURES = ("12", "13", "14", "18", "19", "20", "21", "22")

_FILL = "#a6cee3"


@dataclass
class GalleryEntry:
    """One picture: ``figure`` (paper figure number), ``path``, ``caption``, ``seconds``,
    and ``data``: numbers drawn in it (e.g. ``"eigenvalues"`` for Figs. 12 and 13)."""

    figure: str
    path: Path
    caption: str
    seconds: float
    data: dict[str, Any] = field(default_factory=dict)


@dataclass
class GalleryResult:
    """What :func:`run_gallery` wrote: the pictures, the notes (skipped figures), and the
    index files."""

    out_dir: Path
    entries: list[GalleryEntry] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    index_html: Path | None = None
    readme: Path | None = None

    @property
    def paths(self) -> list[Path]:
        """The PNG files written."""
        return [e.path for e in self.entries]


def _optional(module: str, name: str) -> Callable[..., Any] | None:
    """``alphacontours.<module>.<name>`` if it exists (looked up at run time)."""
    try:
        mod = importlib.import_module(f"alphacontours.{module}")
    except ImportError:
        return None
    return getattr(mod, name, None)


class _Item:
    """A sketch of the gallery with its lazily computed shape, mesh and step, and the
    piece options (see :func:`run_gallery`)."""

    def __init__(
        self,
        name: str,
        sketch: Any,
        *,
        fill_holes: bool | None = None,
        keep: str = "all",
        min_area: float | str = 0.0,
        preprocess: bool | str = "paper",
    ) -> None:
        self.name = name
        self.sketch = sketch
        self.preprocess = preprocess
        self.fill_holes = fill_holes
        self.keep = keep
        self.min_area = min_area
        self._shape: Any = None
        self._mesh: Any = None
        self._filled: Any = None
        self._filled_mesh: Any = None

    def select(self, shape: Any) -> Any:
        """``shape`` with the item's ``keep`` and ``min_area`` (and its holes filled when
        ``fill_holes`` is True): :func:`~alphacontours.pieces.select_pieces`."""
        from .pieces import select_pieces

        return select_pieces(
            shape, fill_holes=self.fill_holes is True, keep=self.keep, min_area=self.min_area
        )

    @property
    def shape(self) -> Any:
        if self._shape is None:
            from .sketch import alpha_contours

            self._shape = self.select(alpha_contours(self.sketch, preprocess=self.preprocess))
        return self._shape

    @property
    def mesh(self) -> Any:
        if self._mesh is None:
            self._mesh = self.shape.triangulate(outside="nearest")
        return self._mesh

    @property
    def filled(self) -> Any:
        """The shape of Figs. 12 and 13: every hole filled (the paper's setup), unless
        ``fill_holes`` is False (then :attr:`shape`, holes kept)."""
        if self._filled is None:
            shape = self.shape
            if shape.interiors and self.fill_holes is not False:
                from .pieces import select_pieces

                shape = select_pieces(shape, fill_holes=True)
            self._filled = shape
        return self._filled

    @property
    def filled_mesh(self) -> Any:
        if self._filled_mesh is None:
            self._filled_mesh = self.filled.triangulate(outside="nearest")
        return self._filled_mesh


def _new_figure(ncols: int, nrows: int = 1, panel: float = 4.0, aspect: float = 1.0) -> Any:
    from matplotlib.figure import Figure

    h = panel * min(max(aspect, 0.35), 2.0)
    return Figure(figsize=(panel * ncols, h * nrows + 0.5), layout="constrained")


def _aspect(shape: Any) -> float:
    x0, y0, x1, y1 = shape.bbox
    return (y1 - y0) / (x1 - x0) if x1 > x0 else 1.0


def _strokes_grey(
    ax: Any, strokes: Sequence[np.ndarray], color: str = "0.65", lw: float = 0.6
) -> None:
    from matplotlib.collections import LineCollection

    lines = [np.asarray(s) for s in strokes if len(s) > 1]
    if lines:
        ax.add_collection(LineCollection(lines, colors=color, linewidths=lw, zorder=2))


def _finish(ax: Any, points: np.ndarray, invert_y: bool = True) -> None:
    lo, hi = points.min(axis=0), points.max(axis=0)
    m = 0.03 * float(np.hypot(*(hi - lo)) or 1.0)
    ax.set_xlim(lo[0] - m, hi[0] + m)
    ax.set_ylim((hi[1] + m, lo[1] - m) if invert_y else (lo[1] - m, hi[1] + m))
    ax.set_aspect("equal")
    ax.set_axis_off()


# --------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------


def _n_components(mesh: Any) -> int:
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    t = np.asarray(mesh.triangles)
    n = len(mesh.vertices)
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    g = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    used = np.zeros(n, dtype=bool)
    used[t.ravel()] = True
    return int(connected_components(g, directed=False)[0] - np.count_nonzero(~used))


def _fig12_laplacian(item: _Item, k: int) -> tuple[Any, str, dict[str, Any]]:
    from .fields_plot import eigenfunction_figure
    from .operators import eigenpairs

    mesh = item.filled_mesh
    skip = _n_components(mesh)  # the zero modes: one constant per component
    kk = int(min(k + skip, mesh.n_vertices))
    evals, evecs = eigenpairs(mesh, kk)
    fig = eigenfunction_figure(
        mesh, evecs[:, skip:], evals[skip:], strokes=item.shape.strokes, invert_y=True, ncols=4
    )
    for j, ax in enumerate(fig.axes[: kk - skip]):  # number them as in the full spectrum
        ax.set_title(f"$\\lambda_{{{j + skip}}}$ = {float(evals[j + skip]):.4g}", fontsize=9)
    name = literal_text(item.name)
    holes = "holes kept" if item.fill_holes is False else "holes filled"
    fig.suptitle(f"{name}: Laplacian eigenfunctions on the strokes ({holes})")
    caption = (
        f"Laplacian eigenfunctions {skip}..{kk - 1} (Neumann, lumped mass; the {skip} zero "
        f"mode(s) left out) restricted to the strokes; {_holes_note(item)}"
    )
    return fig, caption, {"eigenvalues": np.asarray(evals[skip:], dtype=np.float64)}


def _holes_note(item: _Item) -> str:
    n = len(item.shape.interiors)
    if item.fill_holes is False:
        return f"{n} hole(s) of the shape kept (not the paper's setup)" if n else "no hole"
    if item.fill_holes is True:
        return "every hole of the shape filled"
    return f"{n} hole(s) of the shape filled, as in the paper" if n else "the shape has no hole"


def _boundary_function_grid(
    item: _Item, segs: np.ndarray, values: np.ndarray, evals: np.ndarray, symbol: str, first: int
) -> Any:
    from matplotlib.collections import LineCollection
    from matplotlib.colors import TwoSlopeNorm

    kk = values.shape[1]
    ncols = max(1, min(4, kk))
    nrows = max(1, -(-kk // ncols))
    fig = _new_figure(ncols, nrows, panel=3.0, aspect=_aspect(item.shape))
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    pts = np.concatenate([segs.reshape(-1, 2)] + [s for s in item.shape.strokes if len(s)])
    for j, ax in enumerate(axes):
        if j >= kk:
            ax.set_axis_off()
            continue
        u = values[:, j]
        m = float(np.max(np.abs(u))) or 1.0
        _strokes_grey(ax, item.shape.strokes, "0.8", 0.5)
        lc = LineCollection(
            list(segs), cmap="coolwarm", norm=TwoSlopeNorm(0.0, -m, m), linewidths=2.2, zorder=3
        )
        lc.set_array(u)
        ax.add_collection(lc)
        _finish(ax, pts)
        ax.set_title(f"${symbol}_{{{j + first}}}$ = {float(evals[j]):.4g}", fontsize=9)
    return fig


def _fig12_steklov(item: _Item, k: int, max_elements: int) -> tuple[Any, str, dict[str, Any]]:
    """Steklov eigenfunctions harmonically extended to the strokes (Fig. 12, bottom), on
    the filled shape, through :func:`~alphacontours.steklov.sketch_steklov` (regularized
    and coarsened until the operator is positive semi-definite); the constants and any
    eigenvalue that is not positive are not drawn."""
    from .fields_plot import function_grid_figure
    from .steklov import harmonic_extension, sketch_steklov, steklov_eigenpairs

    shape = item.filled
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        built = sketch_steklov(shape, max_elements=max_elements)
        op = built.operator
        n_zero = op.kernel.shape[1]
        k_solve = int(min(op.n, n_zero + k))
        while True:
            evals, evecs = steklov_eigenpairs(op, k_solve)
            positive = np.flatnonzero(evals > 1e-9 * np.abs(evals).max())[:k]
            if len(positive) == k or k_solve == op.n:
                break
            k_solve = int(min(op.n, 2 * k_solve))
    if len(positive) == 0:
        raise AlphaContoursError("the Steklov operator has no positive eigenvalue", stage="steklov")
    pts = np.concatenate(shape.strokes)
    diag = float(np.hypot(*np.ptp(op.elements.nodes, axis=0)))
    btol = max(2.0 * built.tolerance, 1e-9 * diag)
    vals = harmonic_extension(op, evecs[:, positive], pts, boundary_tol=btol, outside="nearest")
    offs = np.cumsum([0] + [len(st) for st in shape.strokes])
    panels = [
        [vals[offs[i] : offs[i + 1], j] for i in range(len(shape.strokes))]
        for j in range(len(positive))
    ]
    fig = function_grid_figure(
        panels,
        strokes=shape.strokes,
        outline=[c.points for c in built.boundary.contours],
        titles=[rf"$\sigma_{{{int(i)}}}$ = {float(evals[i]):.4g}" for i in positive],
        suptitle=f"{literal_text(item.name)}: Steklov eigenfunctions, harmonic extension "
        "on the strokes",
        ncols=4,
        panel_size=3.0,
        invert_y=True,
    )
    msgs = sorted({str(w.message).split(":")[0].split(" (")[0] for w in caught})
    extra = " (notes: " + "; ".join(msgs) + ")" if msgs else ""
    n_neg = int(np.count_nonzero(evals < -1e-9 * np.abs(evals).max()))
    caption = (
        f"Steklov (Dirichlet-to-Neumann) eigenfunctions {int(positive[0])}..{int(positive[-1])}"
        f" harmonically extended to the strokes (boundary elements, {op.n} elements, positive "
        f"semi-definite path; the {n_zero} constant mode(s) left out"
        f"{f', {n_neg} negative mode(s) not drawn' if n_neg else ''}); {_holes_note(item)}"
        f"{extra}"
    )
    return fig, caption, {"eigenvalues": np.asarray(evals[positive], dtype=np.float64)}


def _fig13(item: _Item) -> tuple[Any, str, dict[str, Any]]:
    from .fields_plot import draw_mesh_function, draw_stroke_function
    from .operators import fiedler_vector

    mesh = item.filled_mesh
    n_pieces = _n_components(mesh)
    data = {
        "pieces": n_pieces,
        "holes": max(len(mesh.boundary_loops) - n_pieces, 0),
        "area": float(mesh.area),
    }
    f = fiedler_vector(mesh)
    fig = _new_figure(2, 1, panel=5.0, aspect=_aspect(item.shape))
    ax1, ax2 = fig.subplots(1, 2)
    draw_mesh_function(mesh, f, ax1, symmetric=True, invert_y=True)
    vals = [f[np.asarray(ids)] for ids in mesh.stroke_vertices]
    draw_stroke_function(item.shape.strokes, vals, ax2, symmetric=True, invert_y=True)
    ax1.set_title("on the mesh", fontsize=9)
    ax2.set_title("on the strokes", fontsize=9)
    fig.suptitle(f"{literal_text(item.name)}: Fiedler vector")
    return (
        fig,
        "Fiedler vector (second Neumann eigenfunction) on the mesh and on the strokes; "
        f"{_holes_note(item)}; the mesh has {n_pieces} piece(s)",
        data,
    )


def _local_alpha_shape(
    strokes: Sequence[np.ndarray], alpha: float
) -> tuple[np.ndarray, np.ndarray]:
    """Fallback: the Delaunay triangles of the unique samples with circumradius <= alpha."""
    from scipy.spatial import Delaunay

    p = np.unique(np.concatenate([np.asarray(s) for s in strokes if len(s)]), axis=0)
    tri = Delaunay(p).simplices
    a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    la, lb, lc = (
        np.linalg.norm(b - c, axis=1),
        np.linalg.norm(c - a, axis=1),
        np.linalg.norm(a - b, axis=1),
    )
    area2 = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        r = la * lb * lc / (2.0 * area2)
    return p, tri[(area2 > 0) & (r <= alpha)]


def _fig14(item: _Item) -> tuple[Any, str]:
    from matplotlib.collections import PolyCollection

    from .render import draw

    shape = item.shape
    fn = _optional("baselines", "classical_alpha_shape")
    if fn is not None:
        dom = fn(shape, shape.alpha)
        verts, tris, source = dom.vertices, dom.triangles, "alphacontours.baselines"
    else:
        verts, tris = _local_alpha_shape(shape.strokes, shape.alpha)
        source = "local Delaunay circumradius filter"
    if len(tris):
        e1 = verts[tris[:, 1]] - verts[tris[:, 0]]
        e2 = verts[tris[:, 2]] - verts[tris[:, 0]]
        area_as = float(0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum())
    else:
        area_as = 0.0
    fig = _new_figure(2, 1, panel=5.0, aspect=_aspect(shape))
    ax1, ax2 = fig.subplots(1, 2)
    if len(tris):
        ax1.add_collection(
            PolyCollection(
                list(verts[tris]), facecolors=_FILL, edgecolors=_FILL, linewidths=0.3, zorder=1
            )
        )
    _strokes_grey(ax1, shape.strokes, "#222222", 0.8)
    _finish(ax1, np.concatenate([s for s in shape.strokes if len(s)]))
    draw(ax2, shape)
    smaller = 100.0 * (1.0 - shape.area / area_as) if area_as > 0 else float("nan")
    ax1.set_title(f"classical alpha shape: area {area_as:.4g}", fontsize=9)
    ax2.set_title(f"alpha contours: area {shape.area:.4g} ({smaller:.0f}% smaller)", fontsize=9)
    fig.suptitle(f"{literal_text(item.name)}: alpha = {shape.alpha:.4g}")
    return fig, (
        f"classical alpha shape ({source}) vs alpha contours at alpha = {shape.alpha:.4g}: "
        f"areas {area_as:.4g} vs {shape.area:.4g} ({smaller:.0f}% smaller)"
    )


def _fig18(item: _Item) -> tuple[Any, str]:
    from .metrics import iou
    from .render import draw
    from .sketch import alpha_contours

    base = item.shape
    a, h = base.alpha, base.step
    fig = _new_figure(3, 2, panel=3.6, aspect=_aspect(base))
    axes = fig.subplots(2, 3)
    areas = []
    for ax, f in zip(axes[0], (1.0, 1.25, 2.0)):
        s = (
            base
            if f == 1.0
            else item.select(
                alpha_contours(item.sketch, alpha=f * a, step=h, preprocess=item.preprocess)
            )
        )
        draw(ax, s)
        areas.append(s.area)
        ax.set_title(
            f"{f:g} alpha = {f * a:.4g}: {len(s.exteriors)} / {len(s.interiors)} contours",
            fontsize=8,
        )
    fine = item.select(alpha_contours(item.sketch, alpha=a, step=h / 4, preprocess=item.preprocess))
    draw(axes[1][0], base)
    axes[1][0].set_title(f"step h = {h:.3g}", fontsize=8)
    draw(axes[1][1], fine)
    axes[1][1].set_title(f"step h / 4 = {h / 4:.3g}", fontsize=8)
    try:
        overlap = iou(base, fine)
        axes[1][2].text(
            0.5,
            0.5,
            f"IoU(h, h/4) = {overlap:.4f}\narea h: {base.area:.5g}\narea h/4: {fine.area:.5g}",
            ha="center",
            va="center",
            fontsize=10,
        )
        extra = f", IoU(h, h/4) = {overlap:.4f}"
    except AlphaContoursError:  # shapely missing
        extra = ""
    axes[1][2].set_axis_off()
    fig.suptitle(f"{literal_text(item.name)}: alpha and sampling")
    return fig, (
        f"shapes at alpha, 1.25 alpha, 2 alpha (areas {areas[0]:.4g}, {areas[1]:.4g}, "
        f"{areas[2]:.4g}) and at step h vs h/4{extra}"
    )


def _heat_source(shape: Any) -> np.ndarray:
    pts = np.concatenate([s for s in shape.strokes if len(s)])
    c = pts.mean(axis=0)
    return pts[int(np.argmin(np.sum((pts - c) ** 2, axis=1)))]


def _stroke_field_figure(
    item: _Item, res: Any, figure: tuple[str, str], title: str, cmap: str
) -> Any:
    """The picture of a field result ``res``: ``alphacontours.<module>.<name>`` of
    ``figure`` (``(res, strokes=..., title=...)``), or, when that is missing, its values
    on the strokes (``res.strokes``) alone in colour map ``cmap``."""
    fig_fn = _optional(*figure)
    if fig_fn is not None:
        return fig_fn(res, strokes=item.shape.strokes, title=title)
    from .fields_plot import draw_stroke_function

    fig = _new_figure(1, 1, panel=6.0, aspect=_aspect(item.shape))
    ax = fig.subplots()
    draw_stroke_function(item.shape.strokes, res.strokes, ax, cmap=cmap, invert_y=True)
    return fig


def _fig20(item: _Item) -> tuple[Any, str] | None:
    heat = _optional("heat", "heat")
    if heat is None:
        return None
    shape, mesh = item.shape, item.mesh
    x0, y0, x1, y1 = shape.bbox
    diag = math.hypot(x1 - x0, y1 - y0)
    src = _heat_source(shape)
    t = (0.1 * diag) ** 2
    res = heat(mesh, src, t, 30)
    title = f"{literal_text(item.name)}: heat flow, t = {t:.4g}"
    fig = _stroke_field_figure(item, res, ("heat", "heat_figure"), title, "plasma")
    return (
        fig,
        f"heat flow from a point source at ({src[0]:.4g}, {src[1]:.4g}), t = {t:.4g} "
        "(implicit Euler, 30 steps)",
    )


def _fig21(item: _Item) -> tuple[Any, str] | None:
    fn = _optional("harmonic", "harmonic_interpolation")
    if fn is None:
        return None
    shape = item.shape
    pts = np.concatenate([s for s in shape.strokes if len(s)])
    a, b = pts[int(np.argmin(pts[:, 0]))], pts[int(np.argmax(pts[:, 0]))]
    res = fn(item.mesh, np.array([a, b]), np.array([0.0, 1.0]))
    title = f"{literal_text(item.name)}: harmonic interpolation"
    fig = _stroke_field_figure(item, res, ("harmonic", "harmonic_figure"), title, "viridis")
    return (
        fig,
        "harmonic interpolation between 0 at the leftmost and 1 at the rightmost stroke sample",
    )


def _fig22(item: _Item) -> tuple[Any, str] | None:
    fn = _optional("arap", "deform_sketch")
    if fn is None:
        return None
    shape = item.shape
    pts = np.concatenate([s for s in shape.strokes if len(s)])
    x0, y0, x1, y1 = shape.bbox
    diag = math.hypot(x1 - x0, y1 - y0)
    top = pts[int(np.argmin(pts[:, 1]))]  # y down: the topmost sample
    bottom = pts[int(np.argmax(pts[:, 1]))]
    target = top + np.array([0.15 * diag, 0.0])
    radius = 3.0 * shape.step if math.isfinite(shape.step) else 0.01 * diag
    res = fn(shape, [(top, target)], [bottom], radius=radius, mesh=item.mesh)
    fig_fn = _optional("arap", "deform_figure")
    if fig_fn is not None:
        fig = fig_fn(res, title=f"{literal_text(item.name)}: ARAP deformation")
    else:
        from .render import draw

        fig = _new_figure(2, 1, panel=5.0, aspect=_aspect(shape))
        ax1, ax2 = fig.subplots(1, 2)
        draw(ax1, None, shape.strokes)
        draw(ax2, None, res.strokes)
    return fig, (
        f"ARAP deformation: the topmost sample moved by 0.15 x the diagonal to the right, the "
        f"bottommost fixed (regions of radius {radius:.3g})"
    )


def _fig19(a: _Item, b: _Item, k: int | None, n_alphas: int | None) -> tuple[Any, str]:
    from .fmaps import correspondence_figure, fmap_sketches

    kw: dict[str, Any] = {"fill_holes": a.fill_holes is True, "keep": a.keep}
    kw["min_area"] = a.min_area
    kw["preprocess"] = a.preprocess
    if k is not None:
        kw["k"] = k
    if n_alphas is not None:
        kw["n_alphas"] = n_alphas
    res = fmap_sketches(a.sketch, b.sketch, **kw)
    fig = correspondence_figure(res, titles=(a.name, b.name))
    e = res.energy[res.best_index]
    energies = ", ".join("-" if not math.isfinite(x) else f"{x:.4g}" for x in res.energy)
    return fig, (
        f"functional map {a.name} -> {b.name} (k = {res.k}): chosen alpha {res.alpha[0]:.4g} / "
        f"{res.alpha[1]:.4g} ({res.factor:g} x automatic), energy {e:.4g}; "
        f"energies per alpha: {energies}"
        if res.factor is not None
        else f"functional map {a.name} -> {b.name} (k = {res.k}), energy {e:.4g}"
    )


# --------------------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------------------


def _as_items(sketches: Sequence[Any], **pieces: Any) -> list[_Item]:
    from .io import load
    from .sketch import Sketch

    items: list[_Item] = []
    used: dict[str, int] = {}
    for s in sketches:
        if isinstance(s, Sketch):
            name = Path(s.source).stem if s.source else f"sketch{len(items) + 1}"
            sk = s
        elif isinstance(s, (str, os.PathLike)):
            sk = load(s)
            name = Path(os.fspath(s)).stem
        else:
            raise SketchError(
                f"gallery: expected sketch paths or Sketch objects, got {type(s).__name__}"
            )
        name = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name)
        if name in used:
            used[name] += 1
            name = f"{name}-{used[name]}"
        else:
            used[name] = 1
        items.append(_Item(name, sk, **pieces))
    return items


def run_gallery(
    out_dir: PathLike,
    sketches: Sequence[Any] = (),
    *,
    figures: Sequence[str] | None = None,
    k: int = 8,
    steklov: str = "bem",
    steklov_elements: int = 2000,
    fmap_k: int | None = None,
    n_alphas: int | None = None,
    fill_holes: bool | None = None,
    keep: str = "all",
    min_area: float | str = 0.0,
    preprocess: bool | str = "paper",
    dpi: int = 110,
    verbose: bool = True,
) -> GalleryResult:
    """Render the paper's figure types into ``out_dir`` (see the module documentation).

    Parameters
    ----------
    out_dir : path
        Created if needed.
    sketches : sequence of paths or Sketch objects
        Default (empty): the bundled demo sketch (:mod:`alphacontours.demo`).
    figures : sequence of str, optional
        Figure numbers to draw (default all of :data:`FIGURES`).
    k : int
        Number of Laplacian / Steklov eigenfunctions drawn (8).
    steklov : {"bem"}
        Steklov operator of Fig. 12: the paper's boundary elements through
        :func:`~alphacontours.steklov.sketch_steklov` (regularized until positive
        semi-definite). The only choice; kept for compatibility (``"fem"``, the
        finite-element Dirichlet-to-Neumann map, is
        :func:`~alphacontours.steklov.fem_steklov_eigenpairs`, not drawn here).
    steklov_elements : int
        Element budget of the boundary-element operator (its cost is cubic in it).
    fmap_k, n_alphas : int, optional
        Options of :func:`~alphacontours.fmaps.fmap_sketches` for Fig. 19.
    fill_holes : bool or None
        ``None`` (default): the paper's setup, every hole filled for Figs. 12 and 13 and
        the shape as computed for the others. ``True``: every hole filled in every
        figure. ``False``: the holes kept everywhere, Figs. 12 and 13 included.
    keep : {"all", "largest"}
        Every piece of each shape (default) or only the largest, in every figure.
    min_area : float or str
        Drop the pieces smaller than this (sketch units squared; ``"P%"``: a share of
        the shape's area), in every figure (:func:`~alphacontours.pieces.select_pieces`).
    preprocess : bool or {"paper", "original", "none"}
        The stroke preprocessing of every shape, as in
        :func:`~alphacontours.sketch.alpha_contours` (``"none"``: the strokes are taken as
        already preprocessed curves). In Fig. 18 the step is not used with ``"none"``.
    dpi : int
    verbose : bool
        Print a line per picture and the notes.

    Returns
    -------
    GalleryResult
    """
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SketchError(f"{out}: cannot create the output folder: {e.strerror or e}") from None
    wanted = list(FIGURES) if figures is None else [str(f).removeprefix("fig") for f in figures]
    bad = [f for f in wanted if f not in FIGURES]
    if bad:
        raise SketchError(f"figures: unknown {bad} (expected some of {', '.join(FIGURES)})")
    if not isinstance(k, (int, np.integer)) or k < 1:
        raise SketchError(f"k must be a positive integer, got {k!r}")
    if steklov != "bem":
        raise SketchError(
            f"steklov must be 'bem' (the positive semi-definite boundary-element path of "
            f"sketch_steklov), got {steklov!r}"
        )
    if fill_holes not in (None, True, False):
        raise SketchError(f"fill_holes must be None, True or False, got {fill_holes!r}")
    if keep not in ("all", "largest"):
        raise SketchError(f"keep must be 'all' or 'largest', got {keep!r}")
    from .pieces import resolve_min_area

    resolve_min_area(min_area, 1.0)  # a bad value fails before any figure
    if not (isinstance(preprocess, bool) or preprocess in ("paper", "original", "none")):
        raise SketchError(
            f"preprocess must be 'paper', 'original', 'none' or a bool, got {preprocess!r}"
        )
    pieces = {
        "fill_holes": fill_holes,
        "keep": keep,
        "min_area": min_area,
        "preprocess": preprocess,
    }
    if sketches:
        items = _as_items(list(sketches), **pieces)
    else:
        from .demo import demo_sketch

        items = [_Item("demo", demo_sketch(), **pieces)]
    result = GalleryResult(out_dir=out)
    per_item = {"12": 2, "13": 1, "14": 1, "18": 1, "20": 1, "21": 1, "22": 1}
    planned = sum(per_item.get(f, 0) for f in wanted) * len(items)
    planned += len(items) // 2 if "19" in wanted else 0
    bar = _bar(planned)

    def say(text: str) -> None:
        if bar is not None:
            bar.write(text, file=sys.stdout)
        else:
            print(text)

    def note(text: str) -> None:
        result.notes.append(text)
        if verbose:
            say(f"note: {text}")

    def emit(
        fig_id: str, stem: str, make: Callable[[], tuple[Any, ...] | None], missing: str = ""
    ) -> None:
        t0 = time.perf_counter()
        if bar is not None:
            bar.set_postfix_str(stem, refresh=True)
        try:
            made = make()
        except (
            AlphaContoursError,
            ValueError,
            RuntimeError,
            ArithmeticError,
            MemoryError,
            np.linalg.LinAlgError,
        ) as e:
            note(f"Fig. {fig_id} ({stem}) skipped: {type(e).__name__}: {' '.join(str(e).split())}")
            _advance(bar)
            return
        if made is None:
            note(f"Fig. {fig_id} ({stem}) skipped: {missing} is not available")
            _advance(bar)
            return
        fig, caption = made[0], made[1]
        data = made[2] if len(made) > 2 else {}
        path = out / f"{stem}.png"
        save_figure(fig, path, dpi=dpi, facecolor="white")
        dt = time.perf_counter() - t0
        result.entries.append(GalleryEntry(fig_id, path, caption, dt, data))
        if verbose:
            say(f"wrote {path} ({dt:.1f} s)")
        _advance(bar)

    for it in items:
        n = it.name
        if "12" in wanted:
            emit("12", f"fig12_{n}_laplacian", lambda it=it: _fig12_laplacian(it, k))
            emit(
                "12",
                f"fig12_{n}_steklov",
                lambda it=it: _fig12_steklov(it, k, steklov_elements),
            )
        if "13" in wanted:
            emit("13", f"fig13_{n}_fiedler", lambda it=it: _fig13(it))
        if "14" in wanted:
            emit("14", f"fig14_{n}_alpha_shape", lambda it=it: _fig14(it))
        if "18" in wanted:
            emit("18", f"fig18_{n}_robustness", lambda it=it: _fig18(it))
        if "20" in wanted:
            emit("20", f"fig20_{n}_heat", lambda it=it: _fig20(it), "alphacontours.heat.heat")
        if "21" in wanted:
            emit(
                "21",
                f"fig21_{n}_harmonic",
                lambda it=it: _fig21(it),
                "alphacontours.harmonic.harmonic_interpolation",
            )
        if "22" in wanted:
            emit(
                "22",
                f"fig22_{n}_arap",
                lambda it=it: _fig22(it),
                "alphacontours.arap.deform_sketch",
            )
    if "19" in wanted:
        if len(items) < 2:
            note("Fig. 19 (functional map) skipped: it needs two sketches")
        for a, b in zip(items[0::2], items[1::2]):
            emit(
                "19",
                f"fig19_{a.name}__{b.name}_fmap",
                lambda a=a, b=b: _fig19(a, b, fmap_k, n_alphas),
            )
        if len(items) >= 2 and len(items) % 2:
            note(f"Fig. 19: {items[-1].name} has no partner (sketches are paired in order)")
    if bar is not None:
        bar.close()
    _write_index(result, [it.name for it in items])
    return result


def _bar(total: int) -> Any:
    """A tqdm bar over the pictures on stderr, or None when bars are off
    (:func:`alphacontours._progress.bars_enabled`)."""
    from ._progress import bars_enabled

    if total <= 0 or not bars_enabled():
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="gallery", unit="picture", file=sys.stderr, leave=False)


def _advance(bar: Any) -> None:
    if bar is not None:
        bar.update(1)


def _write_index(result: GalleryResult, names: list[str]) -> None:
    out = result.out_dir
    title = "alphacontours gallery: " + ", ".join(names)
    md = [f"# {title}", ""]
    body = [f"<h1>{html.escape(title)}</h1>"]
    for e in result.entries:
        rel = e.path.name
        md += [
            f"## Fig. {e.figure}: {rel}",
            "",
            f"![{rel}]({rel})",
            "",
            f"{e.caption} ({e.seconds:.1f} s)",
            "",
        ]
        body.append(
            f"<h2>Fig. {html.escape(e.figure)}: {html.escape(rel)}</h2>"
            f'<p><img src="{html.escape(rel)}" style="max-width:100%"></p>'
            f"<p>{html.escape(e.caption)} ({e.seconds:.1f} s)</p>"
        )
    if result.notes:
        md += ["## Notes", ""] + [f"- {n}" for n in result.notes] + [""]
        body.append(
            "<h2>Notes</h2><ul>"
            + "".join(f"<li>{html.escape(n)}</li>" for n in result.notes)
            + "</ul>"
        )
    result.readme = out / "README.md"
    atomic_write(result.readme, "\n".join(md))
    result.index_html = out / "index.html"
    atomic_write(
        result.index_html,
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>"
        + html.escape(title)
        + "</title></head><body>"
        + "\n".join(body)
        + "</body></html>\n",
    )
