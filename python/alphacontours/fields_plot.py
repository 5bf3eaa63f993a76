"""Pictures of scalar functions on strokes and meshes (paper Figs. 12 and 13).

Everything draws on matplotlib ``Axes`` and builds figures with
:class:`matplotlib.figure.Figure` directly (no ``pyplot``, no global backend change), so
it works headless; ``fig.savefig("x.png")`` renders with Agg.

Coordinates are drawn as given (x right, y up). For sketches that come from SVG (y
down) pass ``invert_y=True`` to see them the way they were drawn.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.tri import Triangulation

from .errors import SketchError

__all__ = [
    "draw_mesh_function",
    "draw_stroke_function",
    "eigenfunction_figure",
]


def _norm(values: np.ndarray, vmin: float | None, vmax: float | None, symmetric: bool) -> Normalize:
    finite = values[np.isfinite(values)]
    lo = float(finite.min()) if vmin is None and finite.size else vmin
    hi = float(finite.max()) if vmax is None and finite.size else vmax
    lo = 0.0 if lo is None else lo
    hi = 1.0 if hi is None else hi
    if symmetric:
        m = max(abs(lo), abs(hi)) or 1.0
        return TwoSlopeNorm(0.0, -m, m)
    if hi <= lo:
        hi = lo + 1.0
    return Normalize(lo, hi)


def _finish(ax: Any, invert_y: bool) -> None:
    ax.set_aspect("equal")
    ax.autoscale_view()
    if invert_y and not ax.yaxis_inverted():
        ax.invert_yaxis()
    ax.set_axis_off()


def draw_stroke_function(
    strokes: Sequence[np.ndarray],
    values: Sequence[np.ndarray],
    ax: Any,
    *,
    cmap: str = "coolwarm",
    vmin: float | None = None,
    vmax: float | None = None,
    symmetric: bool = False,
    linewidth: float = 2.0,
    invert_y: bool = False,
) -> LineCollection:
    """Draw a scalar function on strokes as a colour-mapped line collection.

    Parameters
    ----------
    strokes : sequence of (n_i, 2) arrays
        Stroke samples (``shape.strokes``).
    values : sequence of (n_i,) arrays
        The function at each sample, e.g. ``restrict_to_strokes(mesh, f)`` or
        ``harmonic_extension(op, u, stroke)``. Each segment gets the mean of its end
        values; a single-sample stroke is drawn as a dot-length segment.
    ax : matplotlib Axes
    cmap, vmin, vmax : colour map and range (default: the range of the values)
    symmetric : bool
        Centre the colour map at 0 (signed eigenfunctions).
    linewidth : float, points
    invert_y : bool
        Flip the y axis (for y-down sketch coordinates).

    Returns
    -------
    LineCollection
        Already added to ``ax``; pass it to ``fig.colorbar`` for a colour bar.
    """
    if len(strokes) != len(values):
        raise SketchError(
            f"expected one value array per stroke: {len(strokes)} strokes, {len(values)} arrays"
        )
    segs, vals = [], []
    for i, (s, f) in enumerate(zip(strokes, values)):
        s = np.asarray(s, dtype=np.float64)
        f = np.asarray(f, dtype=np.float64)
        if s.ndim != 2 or s.shape[1] != 2 or f.shape != (len(s),):
            raise SketchError(
                f"stroke {i}: expected samples (n, 2) and values (n,), got {s.shape} and {f.shape}"
            )
        if len(s) == 1:
            s = np.repeat(s, 2, axis=0)
            f = np.repeat(f, 2)
        segs.append(np.stack([s[:-1], s[1:]], axis=1))
        vals.append(0.5 * (f[:-1] + f[1:]))
    seg = np.concatenate(segs) if segs else np.zeros((0, 2, 2))
    val = np.concatenate(vals) if vals else np.zeros(0)
    lc = LineCollection(
        list(seg),
        cmap=cmap,
        norm=_norm(val, vmin, vmax, symmetric),
        linewidths=linewidth,
        capstyle="round",
    )
    lc.set_array(val)
    ax.add_collection(lc)
    _finish(ax, invert_y)
    return lc


def draw_mesh_function(
    mesh: Any,
    f: np.ndarray,
    ax: Any,
    *,
    cmap: str = "coolwarm",
    vmin: float | None = None,
    vmax: float | None = None,
    symmetric: bool = False,
    shading: str = "gouraud",
    boundary: bool = True,
    edges: bool = False,
    invert_y: bool = False,
) -> Any:
    """Draw a vertex function on a triangle mesh (``tripcolor``).

    Parameters
    ----------
    mesh : SketchMesh
    f : (V,) array
        Values at the mesh vertices.
    ax : matplotlib Axes
    cmap, vmin, vmax, symmetric : colour mapping, see :func:`draw_stroke_function`
    shading : {"gouraud", "flat"}
    boundary : bool
        Draw the boundary loops in black.
    edges : bool
        Draw the triangle edges (thin grey).
    invert_y : bool

    Returns
    -------
    The ``tripcolor`` artist (for ``fig.colorbar``).
    """
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(f, dtype=np.float64)
    if f.shape != (len(v),):
        raise SketchError(f"expected f of shape ({len(v)},), got {f.shape}")
    tri = Triangulation(v[:, 0], v[:, 1], np.asarray(mesh.triangles))
    art = ax.tripcolor(tri, f, cmap=cmap, norm=_norm(f, vmin, vmax, symmetric), shading=shading)
    if edges:
        ax.triplot(tri, color="0.6", linewidth=0.2)
    if boundary:
        loops = [v[np.r_[lp, lp[:1]]] for lp in mesh.boundary_loops]
        ax.add_collection(LineCollection(loops, colors="k", linewidths=0.6))
    _finish(ax, invert_y)
    return art


def eigenfunction_figure(
    mesh: Any,
    evecs: np.ndarray,
    evals: np.ndarray | None = None,
    *,
    strokes: Sequence[np.ndarray] | None = None,
    on: str = "strokes",
    ncols: int = 4,
    panel_size: float = 3.0,
    invert_y: bool = False,
    cmap: str = "coolwarm",
) -> Figure:
    """A grid of eigenfunctions, one panel each (paper Fig. 12 top / Fig. 13).

    Parameters
    ----------
    mesh : SketchMesh
    evecs : (V, k) array
        Vertex functions (e.g. from :func:`~alphacontours.operators.eigenpairs`).
    evals : (k,) array, optional
        Shown in the panel titles.
    strokes : sequence of (n_i, 2) arrays, optional
        The shape's strokes; needed for ``on="strokes"`` (values are taken at
        ``mesh.stroke_vertices``).
    on : {"strokes", "mesh"}
        Draw on the strokes (restricted, over a light outline of the shape) or on the
        whole mesh.
    ncols : int
    panel_size : float, inches
    invert_y : bool
    cmap : str

    Returns
    -------
    matplotlib.figure.Figure
        Save with ``fig.savefig(path, dpi=...)``.
    """
    evecs = np.asarray(evecs, dtype=np.float64)
    if evecs.ndim == 1:
        evecs = evecs[:, None]
    if evecs.shape[0] != len(mesh.vertices):
        raise SketchError(f"expected evecs of shape ({len(mesh.vertices)}, k), got {evecs.shape}")
    if on not in ("strokes", "mesh"):
        raise SketchError(f"on must be 'strokes' or 'mesh', got {on!r}")
    if on == "strokes" and strokes is None:
        raise SketchError("on='strokes' needs the strokes (shape.strokes)")
    k = evecs.shape[1]
    ncols = max(1, min(ncols, k))
    nrows = -(-k // ncols)
    fig = Figure(figsize=(panel_size * ncols, panel_size * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    v = np.asarray(mesh.vertices)
    for j, ax in enumerate(axes.ravel()):
        if j >= k:
            ax.set_axis_off()
            continue
        fj = evecs[:, j]
        if on == "mesh":
            draw_mesh_function(mesh, fj, ax, cmap=cmap, symmetric=True, invert_y=invert_y)
        else:
            loops = [v[np.r_[lp, lp[:1]]] for lp in mesh.boundary_loops]
            ax.add_collection(LineCollection(loops, colors="0.75", linewidths=0.5))
            vals = [fj[np.asarray(ids)] for ids in mesh.stroke_vertices]
            draw_stroke_function(strokes, vals, ax, cmap=cmap, symmetric=True, invert_y=invert_y)
        if evals is not None:
            ax.set_title(f"$\\lambda_{{{j}}}$ = {float(evals[j]):.4g}", fontsize=9)
    return fig
