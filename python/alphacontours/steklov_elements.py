"""Constant boundary elements on a sketch shape's contours and their exact layer
potentials (the assembly behind :mod:`alphacontours.steklov`, paper Sec. 5.2).

The discretisation, the kernel ``G(x, y) = -(1 / 2 pi) log |x - y|`` and the closed-form
integrals are described in the notes of :mod:`alphacontours.steklov`; every name here is
also importable from there.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .errors import SketchError
from .shape import SketchShape

__all__ = [
    "BoundaryElements",
    "boundary_elements",
    "element_rings",
    "layer_potentials",
    "refine_elements",
]


@dataclass
class BoundaryElements:
    """Straight constant elements on the contours, in sketch units.

    Attributes
    ----------
    nodes : (N, 2) float64
        Element start points (the contour vertices, zero-length edges removed).
    end : (N,) int64
        Index into ``nodes`` of each element's end point (the next vertex of its contour).
    contour : (N,) int64
        Index of the closed boundary curve of each element (the connected pieces of the
        cleaned boundary; usually one per contour of the shape).
    """

    nodes: np.ndarray
    end: np.ndarray
    contour: np.ndarray

    @property
    def n(self) -> int:
        """Number of elements ``N``."""
        return len(self.nodes)

    @property
    def starts(self) -> np.ndarray:
        """Start points, ``(N, 2)``."""
        return self.nodes

    @property
    def ends(self) -> np.ndarray:
        """End points, ``(N, 2)``."""
        return self.nodes[self.end]

    @property
    def midpoints(self) -> np.ndarray:
        """Collocation points (element midpoints), ``(N, 2)``: where boundary values live."""
        return 0.5 * (self.nodes + self.ends)

    @property
    def lengths(self) -> np.ndarray:
        """Element lengths, ``(N,)``, sketch units (the boundary mass)."""
        d = self.ends - self.nodes
        return np.hypot(d[:, 0], d[:, 1])

    @property
    def normals(self) -> np.ndarray:
        """Unit outward normals, ``(N, 2)`` (tangent turned clockwise)."""
        d = (self.ends - self.nodes) / self.lengths[:, None]
        return np.stack([d[:, 1], -d[:, 0]], axis=1)


def boundary_elements(shape: SketchShape, *, merge_tol: float = 1e-6) -> BoundaryElements:
    """Constant boundary elements on every contour of ``shape``.

    Contours are oriented by their ``kind`` (exterior counter-clockwise, interior
    clockwise; a contour whose signed area disagrees is reversed); a repeated closing
    point and zero-length edges are dropped. Points closer than ``merge_tol`` times the
    bounding-box diagonal are merged, an edge is split where a vertex lies closer than
    that to it, and edges that then occur an even number of times (a zero-width
    "antenna" traversed out and back, two contours sharing an edge) are removed, exactly
    as the mesher cleans its input: they do not change the region but would make the
    single-layer matrix singular. The default ``merge_tol = 1e-6`` (coarser than the
    mesher's 1e-9, still 10x below the manifold fix's 1e-5 offset) also cancels
    antennas whose two sides are sampled differently (they would be slivers of width
    ~1e-7 bbox that no affordable element size resolves); the area changes by at most
    ``merge_tol * diagonal * perimeter``.

    Raises
    ------
    SketchError
        No contours, NaN/inf coordinates, a contour with fewer than 3 distinct points,
        nothing left after the clean-up.
    """
    from .mesh import clean_pslg

    if not isinstance(shape, SketchShape):
        raise SketchError(f"expected a SketchShape, got {type(shape).__name__}")
    if not shape.contours:
        raise SketchError("the shape has no contours: no boundary to discretise")
    pts = []
    for ci, c in enumerate(shape.contours):
        p = np.asarray(c.points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2:
            raise SketchError(f"contour {ci}: expected an (n, 2) array, got shape {p.shape}")
        if not np.all(np.isfinite(p)):
            raise SketchError(f"contour {ci}: contains NaN or infinite coordinates")
        if len(p) >= 2 and np.array_equal(p[0], p[-1]):
            p = p[:-1]
        p = p[np.any(p != np.roll(p, -1, axis=0), axis=1)]
        if len(p) < 3:
            raise SketchError(f"contour {ci}: fewer than 3 distinct points ({len(p)})")
        q = p - p[0]
        area = 0.5 * np.sum(q[:-1, 0] * q[1:, 1] - q[1:, 0] * q[:-1, 1])
        if (area < 0) == (c.kind == "exterior"):
            p = p[::-1]
        pts.append(p)
    P = np.concatenate(pts)
    tol = merge_tol * float(np.hypot(*np.ptp(P, axis=0)))
    pslg = clean_pslg(pts, [], tol)  # merged, split at touching vertices, pairs cancelled
    points, segs = pslg.points, pslg.segments
    start_of = np.full(len(points), -1, dtype=np.int64)
    start_of[segs[:, 0]] = np.arange(len(segs))
    end = start_of[segs[:, 1]]
    if np.any(end < 0):
        raise SketchError("the contours are not closed after merging near-duplicate points")
    # label the closed curves (the connected pieces of the boundary)
    g = sp.coo_matrix((np.ones(len(segs)), (segs[:, 0], segs[:, 1])), shape=(len(points),) * 2)
    _, curve = connected_components(g, directed=False)
    return BoundaryElements(
        nodes=np.ascontiguousarray(points[segs[:, 0]]),
        end=end,
        contour=curve[segs[:, 0]].astype(np.int64),
    )


def refine_elements(
    elements: BoundaryElements, *, gap_ratio: float = 1.0, max_elements: int = 4000
) -> tuple[BoundaryElements, dict[str, Any]]:
    """Subdivide elements that are long compared with their distance to the rest.

    Constant-element collocation needs elements no longer than (about) their distance to
    the non-adjacent boundary: where the contour passes close to itself (pinches, thin
    necks, the manifold fix's slivers) a long element sees a near-singular kernel
    through its single collocation point, and the discrete operator loses symmetry and
    positivity. Element ``j`` is split into ``length_j / (gap_ratio * d_j)``
    equal pieces (rounded to the nearest integer), ``d_j`` its distance to the nearest
    element not sharing a node with it, or, for a neighbour meeting it at less than 60
    degrees (a thin spike), the distance from its midpoint to that neighbour.

    Parameters
    ----------
    elements : BoundaryElements
    gap_ratio : float
        Target ratio of sub-element length to gap.
    max_elements : int
        Budget: if the subdivision asks for more, the extra pieces of every element are
        scaled down to fit (the closest gaps are then under-resolved; ``info["capped"]``
        is set and a ``RuntimeWarning`` is issued). A boundary that already has more
        elements is not refined.

    Returns
    -------
    elements : BoundaryElements
        Same geometry, more elements (the curve label of each piece is its parent's).
    info : dict
        ``"elements_before"``, ``"elements_after"``, ``"min_gap_over_length"``,
        ``"capped"``.
    """
    import shapely

    n = elements.n
    a, b = elements.starts, elements.ends
    ln = elements.lengths
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    tree = shapely.STRtree(lines)
    i, j = tree.query(lines, predicate="dwithin", distance=ln / gap_ratio)
    # adjacency: sharing a node (same coordinates). Adjacent pairs only count when they
    # make a sharp wedge (angle < 60 degrees at the shared node); the gap is then the
    # distance from the element's midpoint to the other element.
    _, sid = np.unique(a, axis=0, return_inverse=True)
    sid = sid.ravel()
    eid = sid[elements.end]
    keep = i != j
    i, j = i[keep], j[keep]
    shared = np.where(
        (sid[i] == sid[j]) | (sid[i] == eid[j]),
        sid[i],
        np.where((eid[i] == sid[j]) | (eid[i] == eid[j]), eid[i], -1),
    )
    adj = shared >= 0
    mid = 0.5 * (a + b)
    gap = np.full(n, np.inf)
    if len(i):
        dist = shapely.distance(lines[i], lines[j])
        # for adjacent pairs: midpoint-to-segment distance, if the wedge is sharp
        ia, ja = i[adj], j[adj]
        node_is_start_i = sid[ia] == shared[adj]
        far_i = np.where(node_is_start_i[:, None], b[ia], a[ia])
        node_is_start_j = sid[ja] == shared[adj]
        far_j = np.where(node_is_start_j[:, None], b[ja], a[ja])
        node = np.where(node_is_start_i[:, None], a[ia], b[ia])
        u, v = far_i - node, far_j - node
        cosang = np.einsum("ij,ij->i", u, v)
        cosang /= np.hypot(u[:, 0], u[:, 1]) * np.hypot(v[:, 0], v[:, 1])
        dm = shapely.distance(shapely.points(mid[ia]), lines[ja])
        dist[adj] = np.where(cosang > 0.5, dm, np.inf)
        np.minimum.at(gap, i, dist)
    tiny = 1e-12 * float(ln.max())
    counts = np.ones(n, dtype=np.int64)
    near = np.isfinite(gap)
    # rounded, not ceiled: elements about one gap long (e.g. two apart on a smooth
    # curve) stay whole
    want = ln[near] / (gap_ratio * np.maximum(gap[near], tiny))
    counts[near] = np.maximum(1, np.rint(np.minimum(want, 1e9))).astype(np.int64)
    info: dict[str, Any] = {
        "elements_before": n,
        "min_gap_over_length": float(np.min(gap / ln)) if near.any() else float("inf"),
        "capped": False,
    }
    extra = counts - 1
    budget = max(0, max_elements - n)
    if extra.sum() > budget:
        counts = 1 + np.floor(extra * (budget / extra.sum())).astype(np.int64)
        info["capped"] = True
        warnings.warn(
            f"boundary elements capped at {max(max_elements, n)}: near-touching parts of "
            f"the contours (gap / length down to {info['min_gap_over_length']:.2g}) are "
            "under-resolved; raise max_elements for an accurate operator",
            RuntimeWarning,
            stacklevel=3,
        )
    info["elements_after"] = int(counts.sum())
    if info["elements_after"] == n:
        return elements, info
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    parent = np.repeat(np.arange(n), counts)
    k = np.arange(len(parent)) - first[parent]
    t = (k / counts[parent])[:, None]
    nodes = a[parent] + t * (b[parent] - a[parent])
    end = np.arange(len(parent)) + 1
    last = k == counts[parent] - 1
    end[last] = first[elements.end[parent[last]]]
    return BoundaryElements(nodes, end, elements.contour[parent]), info


def layer_potentials(
    elements: BoundaryElements,
    targets: np.ndarray,
    *,
    self_targets: bool = False,
    workers: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Exact single- and double-layer integrals of unit densities over each element.

    Assembled in Rust (``alphacontours._core.layer_potentials``, the closed forms of the
    module notes), in parallel, without the GIL.

    Parameters
    ----------
    elements : BoundaryElements
        In the frame the kernel is to be evaluated in (see the module notes on capacity).
    targets : (m, 2) array
        Evaluation points.
    self_targets : bool
        ``True`` when ``targets`` are the element midpoints (row ``i`` on element ``i``):
        the principal value ``K[i, i] = 0`` is used there.
    workers : int, optional
        Threads; default ``_core.max_threads()`` (``ALPHACONTOURS_THREADS`` or the
        machine's available parallelism). The result does not depend on it.

    Returns
    -------
    V, K : (m, N) float64 arrays, Fortran-ordered (column-major, as LAPACK factorises them)
        ``V[i, j] = int_{e_j} G(x_i, y) ds``, ``K[i, j] = int_{e_j} dG/dn_y(x_i, y) ds``
        (``G = -(1 / 2 pi) log r``, ``n`` the outward normal).
    """
    from . import _core

    x = np.ascontiguousarray(targets, dtype=np.float64).reshape(-1, 2)
    n = elements.n
    if self_targets and len(x) != n:
        raise SketchError(f"self_targets needs {n} targets (one per element), got {len(x)}")
    nw = int(workers or _core.max_threads())
    v, k = _core.layer_potentials(
        np.ascontiguousarray(elements.nodes, dtype=np.float64),
        np.ascontiguousarray(elements.end, dtype=np.int64),
        x,
        bool(self_targets),
        max(1, nw),
    )
    shape = (len(x), n)
    return v.reshape(shape, order="F"), k.reshape(shape, order="F")


def element_rings(elements: BoundaryElements) -> list[np.ndarray]:
    """The closed boundary curves of the elements, as ``(n, 2)`` rings of element start
    points in traversal order (first point not repeated)."""
    seen = np.zeros(elements.n, dtype=bool)
    rings = []
    for s in range(elements.n):
        if seen[s]:
            continue
        ring = []
        j = s
        while not seen[j]:
            seen[j] = True
            ring.append(j)
            j = int(elements.end[j])
        rings.append(elements.nodes[np.asarray(ring)])
    return rings
