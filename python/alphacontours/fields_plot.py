"""Pictures of scalar functions on strokes and meshes (paper Figs. 12 and 13).

Everything draws on matplotlib ``Axes`` and builds figures with
:class:`matplotlib.figure.Figure` directly (no ``pyplot``, no global backend change), so
it works headless; ``fig.savefig("x.png")`` renders with Agg.

Coordinates are drawn as given (x right, y up). For sketches that come from SVG (y
down) pass ``invert_y=True`` to see them the way they were drawn.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath
from matplotlib.tri import Triangulation

from .errors import SketchError

if TYPE_CHECKING:
    from .domain import LaplacianDomain

    # The results' .figure() methods call this module: no import back (no cycle).
    DeformResult = HarmonicResult = HeatResult = Any

__all__ = [
    "deform_figure",
    "draw_domain_function",
    "draw_mesh_function",
    "draw_shape_outline",
    "draw_stroke_function",
    "eigenfunction_figure",
    "function_grid_figure",
    "harmonic_figure",
    "heat_figure",
    "plot_field",
]

#: Diverging colour map of the eigenfunction pictures (sign matters, 0 in the middle).
DEFAULT_CMAP = "coolwarm"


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
    cmap: str = DEFAULT_CMAP,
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
        joinstyle="round",
    )
    lc.set_array(val)
    ax.add_collection(lc)
    _finish(ax, invert_y)
    return lc


def draw_shape_outline(
    loops: Sequence[np.ndarray],
    ax: Any,
    *,
    facecolor: Any = "0.93",
    edgecolor: Any = "0.55",
    linewidth: float = 0.4,
) -> PathPatch:
    """Fill a shape given by closed loops (holes oriented against their exterior, as the
    contours and ``mesh.boundary_loops`` are: the non-zero rule cuts them out).

    Returns the patch (already added to ``ax``).
    """
    verts, codes = [], []
    for lp in loops:
        lp = np.asarray(lp, dtype=np.float64)
        if len(lp) < 3:
            continue
        verts.append(np.vstack([lp, lp[:1]]))
        c = np.full(len(lp) + 1, MplPath.LINETO, dtype=MplPath.code_type)
        c[0], c[-1] = MplPath.MOVETO, MplPath.CLOSEPOLY
        codes.append(c)
    if not verts:
        path = MplPath(np.zeros((1, 2)), [MplPath.MOVETO])
    else:
        path = MplPath(np.concatenate(verts), np.concatenate(codes))
    patch = PathPatch(path, facecolor=facecolor, edgecolor=edgecolor, linewidth=linewidth)
    ax.add_patch(patch)
    return patch


def draw_mesh_function(
    mesh: Any,
    f: np.ndarray,
    ax: Any,
    *,
    cmap: str = DEFAULT_CMAP,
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


def plot_field(
    where: Any,
    values: Any,
    ax: Any = None,
    *,
    on: str | None = None,
    cmap: str = DEFAULT_CMAP,
    symmetric: bool | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
    invert_y: bool = True,
    colorbar: bool = True,
    title: str | None = None,
    linewidth: float = 2.0,
) -> Any:
    """Draw a scalar field on a mesh or on the strokes; returns the matplotlib Axes.

    Parameters
    ----------
    where : SketchMesh, SketchShape, Sketch or sequence of (n_i, 2) arrays
        A mesh (``values`` per vertex) or strokes (``values`` per stroke sample).
    values : (V,) array for a mesh; for strokes, one (n_i,) array per stroke or one
        flat array of all samples in stroke order
    ax : matplotlib Axes, optional
        Where to draw; default a new :class:`~matplotlib.figure.Figure` (no pyplot; in a
        notebook, show it with ``ax.figure``, save it with ``ax.figure.savefig``).
    on : {"mesh", "strokes"}, optional
        For a mesh: colour the triangles (default) or only the stroke samples
        (``mesh.stroke_vertices``).
    cmap, vmin, vmax
        Colour map and range (default: the range of the values).
    symmetric : bool, optional
        Centre the colours at 0; default: when the values change sign.
    invert_y : bool, default True
        y down, as the sketches are drawn (SVG coordinates); False for y-up data.
    colorbar : bool, default True
    title : str, optional
    linewidth : float, points (strokes)

    Examples
    --------
    >>> mesh = ac.alpha_contours(ac.load("sketch.svg")).triangulate()
    >>> evals, evecs = ac.eigenpairs(mesh, 6)
    >>> ax = ac.plot_field(mesh, evecs[:, 1], on="strokes", title="Fiedler vector")
    >>> ax.figure.savefig("fiedler.png")
    """
    from .mesh import SketchMesh

    if on not in (None, "mesh", "strokes"):
        raise SketchError(f"on must be 'mesh' or 'strokes', got {on!r}")
    if ax is None:
        fig = Figure(figsize=(6.0, 5.0))
        ax = fig.add_subplot(1, 1, 1)
    if isinstance(where, SketchMesh):
        f = np.asarray(values, dtype=np.float64).reshape(-1)
        if f.shape != (where.n_vertices,):
            raise SketchError(
                f"expected one value per mesh vertex ({where.n_vertices}), got {f.shape}"
            )
        sym = bool(np.nanmin(f) < 0 < np.nanmax(f)) if symmetric is None else symmetric
        if on == "strokes":
            strokes = [where.vertices[np.asarray(i)] for i in where.stroke_vertices]
            vals = [f[np.asarray(i)] for i in where.stroke_vertices]
            art = draw_stroke_function(
                strokes, vals, ax, cmap=cmap, vmin=vmin, vmax=vmax, symmetric=sym,
                linewidth=linewidth, invert_y=invert_y,
            )  # fmt: skip
        else:
            art = draw_mesh_function(
                where, f, ax, cmap=cmap, vmin=vmin, vmax=vmax, symmetric=sym, invert_y=invert_y
            )
    else:
        if on == "mesh":
            raise SketchError("on='mesh' needs a SketchMesh")
        strokes = [np.asarray(s, dtype=np.float64) for s in getattr(where, "strokes", where)]
        if isinstance(values, np.ndarray) and values.ndim == 1:
            sizes = np.cumsum([len(s) for s in strokes])[:-1]
            if len(values) != sum(len(s) for s in strokes):
                raise SketchError(
                    f"expected {sum(len(s) for s in strokes)} values (one per stroke sample), "
                    f"got {len(values)}"
                )
            vals = np.split(values.astype(np.float64), sizes)
        else:
            vals = [np.asarray(v, dtype=np.float64) for v in values]
        flat = np.concatenate(vals) if vals else np.zeros(0)
        sym = bool(flat.min() < 0 < flat.max()) if symmetric is None and len(flat) else bool(
            symmetric
        )
        art = draw_stroke_function(
            strokes, vals, ax, cmap=cmap, vmin=vmin, vmax=vmax, symmetric=sym,
            linewidth=linewidth, invert_y=invert_y,
        )  # fmt: skip
    if colorbar:
        ax.figure.colorbar(art, ax=ax, shrink=0.8)
    if title:
        ax.set_title(title)
    return ax


def _grid_shape(k: int, ncols: int | None) -> tuple[int, int]:
    if ncols is None:  # at most 5 columns, rows as even as possible (10 -> 2 x 5)
        rows = -(-k // 5)
        ncols = -(-k // rows)
    ncols = max(1, min(int(ncols), k))
    return -(-k // ncols), ncols


def function_grid_figure(
    panels: Sequence[np.ndarray | Sequence[np.ndarray]],
    *,
    strokes: Sequence[np.ndarray] | None = None,
    mesh: Any = None,
    outline: Sequence[np.ndarray] | None = None,
    titles: Sequence[str] | None = None,
    suptitle: str | None = None,
    ncols: int | None = None,
    panel_size: float = 3.2,
    invert_y: bool = False,
    cmap: str = DEFAULT_CMAP,
    normalize: bool | float = 0.99,
    colorbar: bool = True,
    colorbar_label: str | None = None,
    linewidth: float | None = None,
) -> Figure:
    """A grid of scalar functions, one panel each, with one shared colour bar.

    Each panel is either a function on the strokes (a list of per-stroke arrays, drawn as
    colour-mapped lines over the light-grey shape ``outline``) or, when ``mesh`` is given
    and the panel is a ``(V,)`` array, a function on the mesh (``tripcolor``).

    Parameters
    ----------
    panels : sequence
        Per panel: a list of ``(n_i,)`` arrays (one per stroke of ``strokes``) or a
        ``(V,)`` array of mesh-vertex values.
    strokes : sequence of (n_i, 2) arrays
        Needed for stroke panels.
    mesh : SketchMesh, optional
        Needed for mesh panels; its boundary loops are the default ``outline``.
    outline : sequence of closed (m, 2) loops, optional
        The shape drawn under stroke panels (e.g. ``[c.points for c in shape.contours]``).
    titles : sequence of str, optional
    suptitle : str, optional
    ncols : int, optional
        Default: at most 5 columns, rows as even as possible.
    panel_size : float
        Inches along the longer side of the sketch.
    invert_y : bool
        Flip the y axis (SVG and image coordinates are y down).
    cmap : str
    normalize : bool or float
        Divide each function by a quantile of its magnitude (a float ``q`` in (0, 1]; the
        default 0.99 keeps a few peaks at spike tips from washing out the rest, values
        beyond are drawn in the end colours; at least a quarter of the maximum, so
        localised functions are not blown up) or by its largest magnitude (``True``), so
        that one colour scale over [-1, 1], centred at 0, serves every panel. ``False``:
        no scaling, the common range is the largest magnitude over all panels.
    colorbar : bool
        One colour bar for the whole grid.
    colorbar_label : str, optional
    linewidth : float, optional
        Stroke width in points (default from the panel size).

    Returns
    -------
    matplotlib.figure.Figure
    """
    k = len(panels)
    if k == 0:
        raise SketchError("nothing to draw: no functions given")
    kinds = []
    for j, p in enumerate(panels):
        if isinstance(p, np.ndarray) and p.ndim == 1 and mesh is not None:
            if p.shape != (len(mesh.vertices),):
                raise SketchError(
                    f"panel {j}: expected {len(mesh.vertices)} mesh values, got {p.shape}"
                )
            kinds.append("mesh")
        else:
            if strokes is None:
                raise SketchError(f"panel {j}: a function on the strokes needs the strokes")
            if len(p) != len(strokes):
                raise SketchError(
                    f"panel {j}: expected one value array per stroke: {len(strokes)} "
                    f"strokes, {len(p)} arrays"
                )
            kinds.append("strokes")
    if titles is not None and len(titles) != k:
        raise SketchError(f"expected {k} titles, got {len(titles)}")

    def flat(p: Any) -> np.ndarray:
        if isinstance(p, np.ndarray) and p.ndim == 1:
            return p.astype(np.float64)
        return np.concatenate([np.ravel(np.asarray(a, dtype=np.float64)) for a in p])

    if normalize is True:
        quantile = 1.0
    elif normalize is False or normalize is None:
        quantile = None
    else:
        quantile = float(normalize)
        if not 0.0 < quantile <= 1.0:
            raise SketchError(f"normalize: expected a quantile in (0, 1], got {normalize!r}")
    scales, clipped = [], False
    for p in panels:
        f = np.abs(flat(p))
        f = f[np.isfinite(f)]
        top = float(f.max()) if f.size else 0.0
        s = float(np.quantile(f, quantile)) if f.size and quantile is not None else top
        # never amplify more than 4x: a mode localised on a small part (its value on the
        # rest a small constant) must not look saturated everywhere else
        s = max(s, 0.25 * top)
        clipped |= top > s * (1 + 1e-12)
        scales.append(s)
    if quantile is not None:
        scales = [s if s > 0 else 1.0 for s in scales]
        vmax = 1.0
    else:
        vmax = max(scales) or 1.0
        scales = [1.0] * k

    # geometry of a panel from the drawn data's bounding box
    parts = []
    if strokes is not None:
        parts += [np.asarray(s, dtype=np.float64).reshape(-1, 2) for s in strokes]
    if mesh is not None:
        parts.append(np.asarray(mesh.vertices, dtype=np.float64))
    if outline is not None:
        parts += [np.asarray(lp, dtype=np.float64).reshape(-1, 2) for lp in outline]
    pts = np.concatenate([p for p in parts if len(p)]) if parts else np.zeros((1, 2))
    w, h = np.ptp(pts, axis=0)
    w, h = max(float(w), 1e-12), max(float(h), 1e-12)
    aspect = min(max(w / h, 0.25), 4.0)
    pw, ph = (panel_size, panel_size / aspect) if aspect >= 1 else (panel_size * aspect, panel_size)
    nrows, ncols = _grid_shape(k, ncols)
    title_h = 0.35 if titles is not None else 0.0
    extra_w = 1.0 if colorbar else 0.0
    sup_h = 0.45 if suptitle else 0.0
    fig = Figure(
        figsize=(ncols * pw + extra_w, nrows * (ph + title_h) + sup_h),
        layout="constrained",
    )
    axes = fig.subplots(nrows, ncols, squeeze=False)
    if linewidth is None:
        # about 12 % of the panel covered with ink, whatever the amount of strokes
        length = 0.0
        for s in strokes or []:
            s = np.asarray(s, dtype=np.float64).reshape(-1, 2)
            length += float(np.hypot(*np.diff(s, axis=0).T).sum()) if len(s) > 1 else 0.0
        pt_per_unit = 72.0 * pw / w
        ink = 0.12 * (72.0 * pw) * (72.0 * ph) / max(length * pt_per_unit, 1e-9)
        linewidth = float(np.clip(ink, 0.3, 0.45 * panel_size))
    if outline is None and mesh is not None:
        v = np.asarray(mesh.vertices)
        outline = [v[lp] for lp in mesh.boundary_loops]
    mappable = None
    for j, ax in enumerate(axes.ravel()):
        if j >= k:
            ax.set_axis_off()
            continue
        p, s = panels[j], scales[j]
        if kinds[j] == "mesh":
            mappable = draw_mesh_function(
                mesh,
                np.asarray(p) / s,
                ax,
                cmap=cmap,
                vmin=-vmax,
                vmax=vmax,
                symmetric=True,
                invert_y=invert_y,
            )
        else:
            if outline is not None:
                draw_shape_outline(outline, ax)
            mappable = draw_stroke_function(
                strokes,
                [np.asarray(a, dtype=np.float64) / s for a in p],
                ax,
                cmap=cmap,
                vmin=-vmax,
                vmax=vmax,
                symmetric=True,
                linewidth=linewidth,
                invert_y=invert_y,
            )
        if titles is not None:
            ax.set_title(titles[j], fontsize=10)
    if colorbar and mappable is not None:
        label = colorbar_label
        if label is None:
            label = "value" if quantile is None else "value / " + _scale_name(quantile)
        cb = fig.colorbar(
            mappable,
            ax=axes.ravel().tolist(),
            shrink=min(0.9, 0.5 + 0.15 * nrows),
            extend="both" if clipped else "neither",
        )
        cb.set_label(label)
        cb.set_ticks([-vmax, -vmax / 2, 0.0, vmax / 2, vmax])
    if suptitle:
        fig.suptitle(suptitle, fontsize=11)
    return fig


def _scale_name(quantile: float | None, what: str = "|value|") -> str:
    if quantile is None:
        return ""
    if quantile >= 1.0:
        return f"max {what}"
    return f"{100 * quantile:.3g}th percentile of {what}"


def eigenfunction_figure(
    mesh: Any,
    evecs: np.ndarray,
    evals: np.ndarray | None = None,
    *,
    strokes: Sequence[np.ndarray] | None = None,
    on: str = "strokes",
    ncols: int | None = 4,
    panel_size: float = 3.0,
    invert_y: bool = False,
    cmap: str = DEFAULT_CMAP,
    indices: Sequence[int] | None = None,
    suptitle: str | None = None,
    colorbar: bool = True,
    normalize: bool | float = 0.99,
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
        Draw on the strokes (restricted, over the light-grey shape) or on the whole mesh.
    ncols : int, optional
        ``None``: at most 5 columns, rows as even as possible.
    panel_size : float, inches
    invert_y : bool
    cmap : str
    indices : sequence of int, optional
        Eigenvalue indices for the titles (default ``0, 1, ...``).
    suptitle : str, optional
    colorbar : bool
        One shared colour bar.
    normalize : bool or float
        Per-panel scaling (default: by the 99th percentile of the magnitude), see
        :func:`function_grid_figure`.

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
    idx = list(range(k)) if indices is None else [int(i) for i in indices]
    if len(idx) != k:
        raise SketchError(f"expected {k} indices, got {len(idx)}")
    if on == "mesh":
        panels: list[Any] = [evecs[:, j] for j in range(k)]
    else:
        panels = [[evecs[np.asarray(ids), j] for ids in mesh.stroke_vertices] for j in range(k)]
    titles = None
    if evals is not None:
        titles = [rf"$\lambda_{{{i}}}$ = {float(evals[j]):.4g}" for j, i in enumerate(idx)]
    return function_grid_figure(
        panels,
        strokes=strokes,
        mesh=mesh,
        titles=titles,
        suptitle=suptitle,
        ncols=ncols,
        panel_size=panel_size,
        invert_y=invert_y,
        cmap=cmap,
        normalize=normalize,
        colorbar=colorbar,
        colorbar_label=_colorbar_label(normalize, r"\varphi"),
    )


def _colorbar_label(normalize: bool | float, symbol: str) -> str:
    """``$phi$ / 99th percentile of $|phi|$`` and the like."""
    if normalize is False or normalize is None:
        return f"${symbol}$"
    q = 1.0 if normalize is True else float(normalize)
    return f"${symbol}$ / " + _scale_name(q, f"$|{symbol}|$")


# --------------------------------------------------------------------------------------
# Applications: heat flow, harmonic interpolation, deformation
# --------------------------------------------------------------------------------------


def draw_domain_function(
    domain: LaplacianDomain,
    f: np.ndarray,
    ax: Any,
    *,
    cmap: str = "inferno",
    norm: Any = None,
    alpha: float = 1.0,
) -> Any:
    """Draw a node function on a domain's own support: ``tripcolor`` on a mesh or an
    alpha shape, the pixels of a raster, dots for a point cloud. Returns the artist."""
    from matplotlib.tri import Triangulation

    v = domain.vertices
    f = np.asarray(f, dtype=np.float64)
    if domain.kind == "raster":
        x0, y0, h, nx, ny = domain.info["grid"]
        img = np.full((ny, nx), np.nan)
        pix = domain.info["pixels"]
        img[pix[:, 1], pix[:, 0]] = f
        return ax.imshow(
            img,
            origin="lower",
            extent=(x0, x0 + nx * h, y0, y0 + ny * h),
            cmap=cmap,
            norm=norm,
            interpolation="nearest",
            alpha=alpha,
        )
    if domain.triangles is not None and len(domain.triangles):
        tri = Triangulation(v[:, 0], v[:, 1], domain.triangles)
        return ax.tripcolor(tri, f, cmap=cmap, norm=norm, shading="gouraud", alpha=alpha)
    return ax.scatter(v[:, 0], v[:, 1], c=f, s=2, cmap=cmap, norm=norm, alpha=alpha, lw=0)


def heat_figure(
    result: HeatResult,
    *,
    strokes: list[np.ndarray] | None = None,
    log: bool = True,
    decades: float = 4.0,
    title: str | None = None,
    invert_y: bool = True,
    width: float = 6.0,
    cmap: str = "plasma",
    linewidth: float = 1.5,
) -> Any:
    """A picture of a heat flow: the temperature on the domain (faint) and on the strokes
    (thick), the source marked by a cyan star; values below the colour range are grey.

    Parameters
    ----------
    result : HeatResult
    strokes : list of (n_i, 2) arrays
        The stroke samples (``shape.strokes``); default: read off the domain nodes.
    log : bool
        Logarithmic colour scale over ``decades`` decades below the maximum (heat from a
        point source spans many orders of magnitude); linear otherwise.
    invert_y : bool
        y down, as SVG sketches are drawn.

    Returns
    -------
    matplotlib.figure.Figure (save with ``fig.savefig(path, dpi=...)``)
    """
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.colors import LogNorm, Normalize
    from matplotlib.figure import Figure

    dom = result.domain
    u = result.u
    top = float(np.max(u)) if u.size and np.max(u) > 0 else 1.0
    bottom = top * 10.0 ** (-decades) if log else 0.0
    norm = LogNorm(vmin=bottom, vmax=top) if log else Normalize(0.0, top)
    floor = 0.5 * bottom if log else -1.0  # below the colour range: drawn grey
    base = colormaps[cmap]
    v = dom.vertices
    lo, hi = v.min(axis=0), v.max(axis=0)
    aspect = float((hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-300))
    fig = Figure(figsize=(width, max(2.0, width * min(aspect, 2.0)) + 0.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    shown = np.where(u > bottom, u, floor) if log else u
    draw_domain_function(
        dom, shown, ax, cmap=base.with_extremes(under="0.9"), norm=norm, alpha=0.45
    )
    if strokes is None:
        strokes = [v[np.asarray(ids)] for ids in dom.stroke_vertices]
    segs, vals = [], []
    for s, f in zip(strokes, result.strokes):
        s = np.asarray(s)
        f = np.asarray(f, dtype=np.float64)
        if len(s) < 2:
            continue
        segs.append(np.stack([s[:-1], s[1:]], axis=1))
        vals.append(0.5 * (f[:-1] + f[1:]))
    if segs:
        val = np.concatenate(vals)
        if log:
            val = np.where(val > bottom, val, floor)
        lc = LineCollection(
            list(np.concatenate(segs)),
            cmap=base.with_extremes(under="0.55"),
            norm=norm,
            linewidths=linewidth,
            capstyle="round",
        )
        lc.set_array(val)
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, shrink=0.7, label="temperature", extend="min" if log else None)
    sp_ = v[result.source_vertex]
    ax.plot([sp_[0]], [sp_[1]], marker="*", color="cyan", ms=12, mec="k", mew=0.6)
    ax.set_aspect("equal")
    ax.autoscale_view()
    if invert_y:
        ax.invert_yaxis()
    ax.set_axis_off()
    ax.set_title(
        title or f"heat, t = {result.t:.4g} ({result.steps} implicit steps, {dom.kind})",
        fontsize=9,
    )
    return fig


def harmonic_figure(
    result: HarmonicResult,
    *,
    strokes: list[np.ndarray] | None = None,
    title: str | None = None,
    invert_y: bool = True,
    width: float = 6.0,
    cmap: str = "viridis",
    linewidth: float = 1.8,
) -> Any:
    """A picture of a harmonic interpolation: the function on the domain (faint) and on
    the strokes, the constrained points as labelled dots; undetermined parts are grey.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    dom = result.domain
    u = result.u
    if u.ndim != 1:
        raise SketchError("harmonic_figure draws one function: u must be (V,)")
    lo_v, hi_v = float(np.min(result.values)), float(np.max(result.values))
    if hi_v <= lo_v:
        hi_v = lo_v + 1.0
    norm = Normalize(lo_v, hi_v)
    base = colormaps[cmap].with_extremes(bad="0.8")
    v = dom.vertices
    lo, hi = v.min(axis=0), v.max(axis=0)
    aspect = float((hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-300))
    fig = Figure(figsize=(width, max(2.0, width * min(aspect, 2.0)) + 0.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    shown = np.where(np.isfinite(u), u, lo_v - 1e9 * (hi_v - lo_v))
    draw_domain_function(dom, shown, ax, cmap=base.with_extremes(under="0.9"), norm=norm, alpha=0.4)
    if strokes is None:
        strokes = [v[np.asarray(ids)] for ids in dom.stroke_vertices]
    segs, vals = [], []
    for s, f in zip(strokes, result.strokes):
        s = np.asarray(s)
        if len(s) < 2:
            continue
        segs.append(np.stack([s[:-1], s[1:]], axis=1))
        vals.append(0.5 * (f[:-1] + f[1:]))
    if segs:
        lc = LineCollection(
            list(np.concatenate(segs)),
            cmap=base,
            norm=norm,
            linewidths=linewidth,
            capstyle="round",
        )
        lc.set_array(np.ma.masked_invalid(np.concatenate(vals)))
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, shrink=0.7, label="u")
    from matplotlib.patches import Circle

    centres = np.asarray(getattr(result, "centres", np.zeros((0, 2))))
    radii = np.asarray(getattr(result, "radii", np.zeros(0)))
    if len(centres) == 0:  # older results: the constrained nodes
        centres, radii = v[result.vertices], np.zeros(len(result.vertices))
        labels = result.values
    else:
        labels = result.region_values
    for c, r, val in zip(centres, radii, labels):
        colour = base(norm(val))
        if r > 0:  # the disc (or circle) the value is prescribed on, as in Fig. 21
            ax.add_patch(Circle(c, r, facecolor="none", edgecolor="k", lw=2.6, zorder=5))
            ax.add_patch(Circle(c, r, facecolor="none", edgecolor=colour, lw=1.6, zorder=6))
        else:
            ax.scatter([c[0]], [c[1]], color=[colour], s=60, edgecolors="k", zorder=6)
    pts = centres + np.c_[radii, radii] * 0.71
    for p, val in zip(pts, labels):
        ax.annotate(f"{val:g}", p, xytext=(5, 5), textcoords="offset points", fontsize=8)
    ax.set_aspect("equal")
    ax.autoscale_view()
    if invert_y:
        ax.invert_yaxis()
    ax.set_axis_off()
    ax.set_title(
        title or f"harmonic interpolation of {len(result.values)} values ({dom.kind})", fontsize=9
    )
    return fig


def deform_figure(
    result: DeformResult,
    *,
    title: str | None = None,
    invert_y: bool = True,
    width: float = 10.0,
) -> Any:
    """Rest (left) and deformed (right) sketch with the mesh faint underneath, handles as
    red arrows (from the rest to the deformed position of the vertex nearest to each
    ``from`` point; dots: the deformed handle vertices) and fixed vertices as blue
    squares."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, width * 0.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    m = result.mesh
    hn = result.handle_nearest
    for ax, verts, strokes, label in (
        (axes[0], m.vertices, result.rest_strokes, "rest"),
        (axes[1], result.vertices, result.strokes, "deformed"),
    ):
        ax.triplot(verts[:, 0], verts[:, 1], m.triangles, color="#a6cee3", lw=0.2)
        ax.add_collection(
            LineCollection([s for s in strokes if len(s) > 1], colors="#222222", linewidths=0.9)
        )
        fv = verts[result.fixed_vertices]
        ax.plot(fv[:, 0], fv[:, 1], "s", color="#1f78b4", ms=5, mec="k", mew=0.5)
        ax.set_title(label, fontsize=9)
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_axis_off()
    for ax in axes:  # each handle's nearest vertex, from its rest to its deformed position
        for a, b in zip(m.vertices[hn], result.vertices[hn]):
            ax.annotate("", b, a, arrowprops={"arrowstyle": "->", "color": "#e31a1c", "lw": 1.2})
        hv = result.vertices[result.handle_vertices]
        ax.plot(hv[:, 0], hv[:, 1], "o", color="#e31a1c", ms=3)
    lo = np.minimum(m.vertices.min(0), result.vertices.min(0))
    hi = np.maximum(m.vertices.max(0), result.vertices.max(0))
    pad = 0.03 * float(np.hypot(*(hi - lo)))
    for ax in axes:
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim((hi[1] + pad, lo[1] - pad) if invert_y else (lo[1] - pad, hi[1] + pad))
    if title:
        fig.suptitle(title, fontsize=10)
    return fig
