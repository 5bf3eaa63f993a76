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
from scipy.spatial import cKDTree

from ._linalg import factorise_spd as _factorise
from ._linalg import graph_components as _components
from .domain import (
    LaplacianDomain,
    _in_triangles,
    as_domain,
    snap_distance,
    snap_points,
    warn_moved,
)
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
    vertices : (c,) int64 array
        The constrained nodes (every node of every region).
    values : (c,) float64 array
        The value at each constrained node.
    domain : LaplacianDomain
    seconds : dict of str to float
    regions : list of int64 arrays
        The constrained nodes of each prescribed value, in the order given.
    centres, radii, region_values : arrays
        Centre (sketch units), radius and value of each region (radius 0 for nodes).
    region : {"disc", "circle", "node"}
    """

    u: np.ndarray
    strokes: list[np.ndarray]
    vertices: np.ndarray
    values: np.ndarray
    domain: LaplacianDomain
    seconds: dict[str, float] = field(default_factory=dict)
    regions: list[np.ndarray] = field(default_factory=list)
    centres: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    radii: np.ndarray = field(default_factory=lambda: np.zeros(0))
    region_values: np.ndarray = field(default_factory=lambda: np.zeros(0))
    region: str = "disc"

    @property
    def mesh(self) -> Any:
        """The mesh the domain was built from, if any."""
        return self.domain.info.get("mesh")


def snap_constraints(domain: LaplacianDomain, points: Any, values: Any) -> tuple:
    """Snap points (or take node indices) and merge duplicates: ``(nodes, values)``.

    Two points that snap to the same node must carry the same value. Points follow the
    rules of :func:`~alphacontours.domain.snap_points` (an error outside the bounding box,
    a warning when moved farther than alpha).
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
        [resolve_vertex(domain, p, f"value {i}") for i, p in enumerate(items)], dtype=np.int64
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


def _node_spacing(domain: LaplacianDomain) -> float:
    """Median distance between a node and its nearest other node (sketch units)."""
    v = domain.vertices
    if len(v) < 2:
        return 0.0
    d = cKDTree(v).query(v, k=2)[0][:, 1]
    d = d[d > 0]
    return float(np.median(d)) if len(d) else 0.0


def region_constraints(
    domain: LaplacianDomain,
    centres: Any,
    values: Any,
    radius: Any,
    *,
    region: str = "disc",
) -> tuple[np.ndarray, np.ndarray, list[np.ndarray], np.ndarray]:
    """The nodes of discs (or circles) with prescribed values (paper Fig. 21).

    Parameters
    ----------
    domain : LaplacianDomain
    centres : (k, 2) array
        Sketch coordinates; each must lie in the bounding box of the nodes.
    values : (k,) array
    radius : float or (k,) array
        Sketch units, >= 0. 0: the nearest node only.
    region : {"disc", "circle"}
        ``"disc"``: every node within ``radius`` of the centre; ``"circle"``: the nodes
        within half the node spacing of the circle of that radius (its crossings with
        the strokes and the mesh).

    Returns
    -------
    nodes : (m,) int64 array
    node_values : (m,) float64 array
    regions : list of k int64 arrays
        The nodes of each region. A node claimed by several regions goes to the one
        whose centre is nearest. A region that catches no node (a centre in a hole) is
        centred on the node nearest to its centre instead (with the warning of
        :func:`~alphacontours.domain.snap_points` when that is farther than alpha).
    used_centres : (k, 2) float64 array
        The centres used (moved to the node where a region had to be re-centred).
    """
    if region not in ("disc", "circle"):
        raise SketchError(f"region must be 'disc' or 'circle', got {region!r}")
    c = np.array(centres, dtype=np.float64).reshape(-1, 2)
    vals = np.asarray(values, dtype=np.float64).ravel()
    k = len(c)
    if vals.shape != (k,):
        raise SketchError(f"expected one value per centre: {k} centres, {vals.size} values")
    if not np.all(np.isfinite(vals)):
        raise SketchError("values: contains NaN or infinite numbers")
    r = np.broadcast_to(np.asarray(radius, dtype=np.float64), (k,)).copy()
    if not np.all(np.isfinite(r) & (r >= 0)):
        raise SketchError(f"radius: expected numbers >= 0, got {np.asarray(radius).tolist()}")
    alpha = snap_distance(domain)
    v = domain.vertices
    lo, hi = v.min(axis=0), v.max(axis=0)
    outside = np.any((c < lo - alpha) | (c > hi + alpha), axis=1)
    if outside.any():  # the bounding-box rule of snap_points
        snap_points(domain, c[outside][:1], f"value {int(np.flatnonzero(outside)[0])}")
    gap, nearest = cKDTree(v).query(c)
    tree = cKDTree(domain.vertices)
    band = 0.5 * _node_spacing(domain)
    claims: list[np.ndarray] = []
    inside = np.zeros(k, dtype=bool)
    if domain.triangles is not None and len(domain.triangles):
        inside = _in_triangles(v, domain.triangles, c)
    for i in range(k):
        ids = np.array([nearest[i]])
        if ids.size and gap[i] > max(alpha, r[i]) and not inside[i]:
            warn_moved(f"value {i}", c[i], v[nearest[i]], gap[i], alpha)  # an empty region
        if r[i] > 0:
            for centre in (c[i], v[nearest[i]]):  # the point, else the node it snaps to
                got = np.asarray(tree.query_ball_point(centre, r[i] + band), dtype=np.int64)
                d = np.hypot(*(v[got] - centre).T) if len(got) else np.zeros(0)
                got = got[np.abs(d - r[i]) <= band] if region == "circle" else got[d <= r[i]]
                if len(got):
                    ids = got
                    c[i] = centre
                    break
        claims.append(ids.astype(np.int64))
    allv = np.concatenate(claims)
    owner = np.concatenate([np.full(len(x), i) for i, x in enumerate(claims)])
    dist = np.hypot(*(domain.vertices[allv] - c[owner]).T)
    order = np.lexsort((dist, allv))  # by node, nearest centre first
    allv, owner = allv[order], owner[order]
    first = np.r_[True, allv[1:] != allv[:-1]]
    nodes, owner = allv[first], owner[first]
    regions = [nodes[owner == i] for i in range(k)]
    return nodes, vals[owner], regions, c


def harmonic_interpolation(
    mesh_or_shape: Any,
    points: Any,
    values: Any,
    *,
    radius: Any = None,
    region: str = "disc",
    mesh_kw: dict | None = None,
    laplacian: str = "intrinsic",
) -> HarmonicResult:
    """Harmonic interpolation of values prescribed on discs, circles or nodes (Fig. 21).

    Parameters
    ----------
    mesh_or_shape : SketchMesh, SketchShape or LaplacianDomain
        A shape is triangulated (``mesh_kw``: options of
        :func:`~alphacontours.mesh.triangulate_shape`).
    points : (k, 2) array of centres, or sequence of node indices
        Sketch coordinates of the centres of the regions with prescribed values (each in
        the sketch's bounding box, else a :class:`SketchError`), or integer node indices
        (one node each, no region).
    values : (k,) array, or (k, m) for node indices
        The Dirichlet values.
    radius : float or (k,) array, optional
        Sketch units; default the shape's alpha (:func:`~alphacontours.domain.snap_distance`),
        so that a value covers a visible part of the drawing. 0: the nearest node only
        (a single node has almost no influence on a 2D Laplace solution: the values
        elsewhere tend to a constant).
    region : {"disc", "circle"}
        See :func:`region_constraints`.
    laplacian : {"intrinsic", "cotan"}
        For a mesh or a shape (:func:`~alphacontours.domain.as_domain`).

    Returns
    -------
    HarmonicResult
        ``u`` per node (the prescribed values exactly on the regions, NaN on components
        with no constraint), ``strokes`` per stroke sample, ``regions`` the nodes of each
        region.
    """
    domain = as_domain(mesh_or_shape, mesh_kw=mesh_kw, laplacian=laplacian)
    node_input = not (isinstance(points, np.ndarray) and points.ndim == 2) and all(
        isinstance(p, (int, np.integer)) for p in points
    )
    if node_input:
        nodes, vals = snap_constraints(domain, points, values)
        regions = [np.array([n]) for n in nodes]
        centres, radii, given = domain.vertices[nodes], np.zeros(len(nodes)), vals
    else:
        r = snap_distance(domain) if radius is None else radius
        nodes, vals, regions, centres = region_constraints(domain, points, values, r, region=region)
        radii = np.broadcast_to(np.asarray(r, dtype=np.float64), (len(regions),)).copy()
        given = np.asarray(values, dtype=np.float64).ravel()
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
        regions=regions,
        centres=centres,
        radii=radii,
        region_values=given,
        region=region if not node_input else "node",
    )


def harmonic_figure(result: HarmonicResult, **kw: Any) -> Any:
    """See :func:`alphacontours.fields_plot.harmonic_figure`."""
    from .fields_plot import harmonic_figure as figure

    return figure(result, **kw)
