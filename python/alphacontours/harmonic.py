"""Harmonic interpolation on a sketch (paper Sec. 7, Fig. 21).

Given values at a few chosen nodes (Dirichlet conditions), find the function ``u`` with
``(L u)_i = 0`` at every other node (natural, Neumann, boundary elsewhere): the
minimiser of the Dirichlet energy ``u @ L @ u`` with those values. With the constrained
nodes ``c`` and the free ones ``f``,

    L_ff u_f = -L_fc u_c,

``L_ff`` is factorised once per set of constrained nodes
(:class:`HarmonicInterpolator`) and any number of value vectors are solved for.

A connected component of the domain without any constrained node has no determined
value (any constant is harmonic there): it is set to NaN. With the cotangent Laplacian
of a Delaunay mesh (an M-matrix) the discrete maximum principle holds: the values lie in
the range of the prescribed ones. Linear functions are reproduced exactly when they are
prescribed on the whole boundary (linear precision of the cotangent Laplacian).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from ._linalg import factorise_spd as _factorise
from ._linalg import graph_components as _components
from .baselines import LaplacianDomain, as_domain
from .errors import SketchError
from .heat import resolve_vertex

__all__ = [
    "HarmonicInterpolator",
    "HarmonicResult",
    "harmonic_figure",
    "harmonic_interpolation",
]


class HarmonicInterpolator:
    """Harmonic interpolation with a fixed set of constrained nodes.

    Parameters
    ----------
    domain : LaplacianDomain, SketchMesh or SketchShape
    constrained : sequence of int
        The nodes with prescribed (Dirichlet) values, distinct.

    Attributes
    ----------
    domain : LaplacianDomain
    constrained, free : int64 arrays
    undetermined : (V,) bool array
        Nodes of components without a constrained node (NaN in every solution).
    factor_seconds : float
    """

    def __init__(self, domain: Any, constrained: Any) -> None:
        self.domain = as_domain(domain)
        n = self.domain.n_vertices
        c = np.asarray(constrained, dtype=np.int64).ravel()
        if c.size == 0:
            raise SketchError("harmonic interpolation needs at least one constrained node")
        if c.min() < 0 or c.max() >= n:
            raise SketchError(f"constrained nodes must be in [0, {n}), got {c.min()}..{c.max()}")
        if len(np.unique(c)) != len(c):
            raise SketchError("constrained nodes must be distinct")
        self.constrained = c
        _, comp = _components(self.domain.L)
        has = np.zeros(comp.max() + 1, dtype=bool)
        has[comp[c]] = True
        self.undetermined = ~has[comp]
        is_c = np.zeros(n, dtype=bool)
        is_c[c] = True
        self.free = np.flatnonzero(~is_c & ~self.undetermined)
        L = sp.csr_matrix(self.domain.L)
        self._L_fc = L[self.free][:, c].tocsr()
        t0 = time.perf_counter()
        self._solve = _factorise(L[self.free][:, self.free]) if len(self.free) else None
        self.factor_seconds = time.perf_counter() - t0

    def solve(self, values: Any) -> np.ndarray:
        """The harmonic function(s) with ``values`` at the constrained nodes.

        Parameters
        ----------
        values : (k,) or (k, m) array
            One value (or ``m`` values) per constrained node.

        Returns
        -------
        (V,) or (V, m) float64 array
            Exactly ``values`` at the constrained nodes, NaN on undetermined components.
        """
        b = np.asarray(values, dtype=np.float64)
        k = len(self.constrained)
        if b.shape[:1] != (k,) or b.ndim > 2:
            raise SketchError(f"values: expected shape ({k},) or ({k}, m), got {b.shape}")
        if not np.all(np.isfinite(b)):
            raise SketchError("values: contains NaN or infinite numbers")
        out = np.full((self.domain.n_vertices, *b.shape[1:]), np.nan)
        out[self.constrained] = b
        if self._solve is not None:
            rhs = -(self._L_fc @ b)
            if rhs.ndim == 1:
                out[self.free] = self._solve(rhs)
            else:
                out[self.free] = np.column_stack(
                    [self._solve(np.ascontiguousarray(rhs[:, j])) for j in range(rhs.shape[1])]
                )
        return out


@dataclass
class HarmonicResult:
    """Result of :func:`harmonic_interpolation`.

    Attributes
    ----------
    u : (V,) float64 array
        The harmonic function at every node (NaN on components without a constraint).
    strokes : list of (n_i,) float64 arrays
        ``u`` at every stroke sample.
    vertices : (k,) int64 array
        The constrained nodes (the points, snapped).
    values : (k,) float64 array
    domain : LaplacianDomain
    seconds : dict of str to float
    """

    u: np.ndarray
    strokes: list[np.ndarray]
    vertices: np.ndarray
    values: np.ndarray
    domain: LaplacianDomain
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def mesh(self) -> Any:
        """The mesh the domain was built from, if any."""
        return self.domain.info.get("mesh")


def snap_constraints(domain: LaplacianDomain, points: Any, values: Any) -> tuple:
    """Snap points (or take node indices) and merge duplicates: ``(nodes, values)``.

    Two points that snap to the same node must carry the same value.
    """
    if isinstance(points, np.ndarray) and points.ndim == 2:
        items = list(points.astype(np.float64))  # points, even with integer coordinates
    elif (
        isinstance(points, np.ndarray)
        and points.ndim == 1
        and np.issubdtype(points.dtype, np.integer)
    ):
        items = list(points)  # node indices
    else:
        items = list(points)
    vals = np.asarray(values, dtype=np.float64)
    if vals.shape[:1] != (len(items),):
        raise SketchError(
            f"expected one value per point: {len(items)} points, values of shape {vals.shape}"
        )
    if not np.all(np.isfinite(vals)):
        raise SketchError("values: contains NaN or infinite numbers")
    nodes = np.array(
        [resolve_vertex(domain, p, f"points[{i}]") for i, p in enumerate(items)], dtype=np.int64
    )
    uniq, first, inv = np.unique(nodes, return_index=True, return_inverse=True)
    for j in range(len(uniq)):
        same = vals[inv.ravel() == j]
        if not np.all(same == same[0]):
            raise SketchError(
                f"points snapped to the same vertex {int(uniq[j])} "
                f"({domain.vertices[uniq[j]].tolist()}) with different values {same.tolist()}"
            )
    return uniq, vals[first]


def harmonic_interpolation(
    mesh_or_shape: Any, points: Any, values: Any, *, mesh_kw: dict | None = None
) -> HarmonicResult:
    """Harmonic interpolation of values prescribed at points (paper Fig. 21).

    Parameters
    ----------
    mesh_or_shape : SketchMesh, SketchShape or LaplacianDomain
        A shape is triangulated (``mesh_kw``: options of
        :func:`~alphacontours.mesh.triangulate_shape`).
    points : (k, 2) array of points, or sequence of node indices
        Each point is snapped to the nearest node (mesh vertex); integers are node
        indices. Points snapping to the same node must carry the same value.
    values : (k,) or (k, m) array
        The Dirichlet values.

    Returns
    -------
    HarmonicResult
        ``u`` per node (the prescribed values exactly at the constrained nodes, NaN on
        components with no constraint), ``strokes`` per stroke sample.
    """
    domain = as_domain(mesh_or_shape, mesh_kw=mesh_kw)
    nodes, vals = snap_constraints(domain, points, values)
    interp = HarmonicInterpolator(domain, nodes)
    t0 = time.perf_counter()
    u = interp.solve(vals)
    return HarmonicResult(
        u=u,
        strokes=domain.restrict_to_strokes(u),
        vertices=nodes,
        values=vals,
        domain=domain,
        seconds={"factor": interp.factor_seconds, "solve": time.perf_counter() - t0},
    )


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

    from .heat import draw_domain_function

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
    pts = v[result.vertices]
    ax.scatter(
        pts[:, 0],
        pts[:, 1],
        c=result.values,
        cmap=base,
        norm=norm,
        s=60,
        edgecolors="k",
        linewidths=1.0,
        zorder=5,
    )
    for p, val in zip(pts, result.values):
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
