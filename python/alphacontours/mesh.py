"""Triangulating a sketch shape (paper Sec. 5.1).

The mesh is a constrained Delaunay triangulation (CDT, Shewchuk's Triangle) whose
constrained segments are the contour edges and whose vertices include every stroke
sample, so that a function on the mesh restricts to the strokes by indexing.

Pipeline of :func:`triangulate_shape`
-------------------------------------
1. Validation: every contour and stroke is an ``(n, 2)`` array of finite floats.
2. A clean planar straight-line graph (PSLG) is built before Triangle sees anything:
   exact and near duplicate points (closer than ``merge_tol`` times the bounding-box
   diagonal) are merged (contour points win, stroke samples map to the merged
   vertex); zero-length edges are dropped; a vertex lying on a contour edge (a stroke
   sample on the boundary, a touching contour, a collinear overlap) splits that edge
   there; proper crossings of contour edges are split at the crossing point; edges
   that then occur an even number of times (overlaps traversed twice, zero-width
   "antennas") are removed, since they do not change the region. Only contour edges
   are segments; stroke samples are free vertices unless they split a segment. This
   avoids Triangle's fatal "Topological inconsistency after splitting a segment".
   Afterwards no two points are closer than the tolerance, no point lies that close to
   the inside of a segment, no two segments cross or coincide, and the segments form
   closed curves (:func:`_clean_graph`). The tolerance is tiny (1e-12 of the diagonal):
   real shapes have needle spikes ~1e-10 wide (see ``merge_tol``), and Triangle's
   exact predicates need no more than distinct points and non-crossing segments.
3. Inside/outside: the PSLG is triangulated once with its convex hull and every
   triangle is labelled by the even-odd rule, computed combinatorially: triangles are
   grouped into components that are connected without crossing a segment, and the
   parity flips across every segment, starting from 0 beyond the convex hull. Holes
   and the outside are the parity-0 components. No geometric point-in-polygon test and
   no guessed hole seeds are involved; when quality refinement is asked for, the
   centroid of one triangle of each parity-0 component is the hole seed of a second
   Triangle run (a centroid lies strictly inside its triangle, so the seed is robust).
4. Thin slivers (Sec. 4.2 of the paper: contours that run at ~1e-5 bbox from an
   isolated stroke): see :func:`triangulate_shape`, parameter ``conforming``. Each
   round splits the boundary edges with an obtuse opposite angle at the apex's foot,
   only the edge the foot was computed on (a foot within the tolerance of a second,
   nearly coincident edge must not split that one too: it would duplicate an edge and
   break the even-odd labelling).

Conventions: x right, y up; triangles counter-clockwise (positive signed area);
boundary loops oriented with the shape on their left, like the contours.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ._checks import as_points as _as_points
from ._typing import ShapeLike
from .errors import AlphaContoursError, SketchError

__all__ = ["SketchMesh", "triangulate_shape"]


# --------------------------------------------------------------------------------------
# The mesh
# --------------------------------------------------------------------------------------


@dataclass
class SketchMesh:
    """A triangle mesh of a sketch shape.

    Attributes
    ----------
    vertices : (V, 2) float64 array
        Vertex positions in the sketch's coordinates and units (SVG sketches: y down).
        ``V, F = mesh`` unpacks ``(vertices, triangles)``.
    triangles : (F, 3) int64 array
        Vertex indices, counter-clockwise (every triangle has positive signed area).
    stroke_vertices : list of (n_i,) int64 arrays
        For stroke ``i`` of ``shape.strokes``, the mesh vertex of each of its samples
        (near-duplicate samples share a vertex).
    boundary_loops : list of (m_j,) int64 arrays
        Closed boundary vertex loops, first vertex not repeated, oriented with the mesh
        on the left (exterior loops counter-clockwise, hole loops clockwise).
    info : dict
        Diagnostics of the meshing run: ``"merged_points"``, ``"split_segments"``,
        ``"crossings"``, ``"dropped_segments"``, ``"conforming_points"``,
        ``"conforming_rounds"``, ``"obtuse_boundary_edges"``,
        ``"outside_samples"``, ``"seconds"``.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    stroke_vertices: list[np.ndarray] = field(default_factory=list)
    boundary_loops: list[np.ndarray] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def n_vertices(self) -> int:
        """Number of vertices ``V``."""
        return len(self.vertices)

    @property
    def n_triangles(self) -> int:
        """Number of triangles ``F``."""
        return len(self.triangles)

    def triangle_areas(self) -> np.ndarray:
        """Signed triangle areas, ``(F,)``, sketch units squared (positive: CCW)."""
        p = self.vertices
        t = self.triangles
        e1 = p[t[:, 1]] - p[t[:, 0]]
        e2 = p[t[:, 2]] - p[t[:, 0]]
        return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])

    @property
    def area(self) -> float:
        """Total area, sketch units squared."""
        return float(self.triangle_areas().sum())

    @property
    def boundary_edges(self) -> np.ndarray:
        """Directed boundary edges ``(E_b, 2)`` (mesh on the left), in loop order."""
        if not self.boundary_loops:
            return np.zeros((0, 2), dtype=np.int64)
        return np.concatenate(
            [np.stack([lp, np.roll(lp, -1)], axis=1) for lp in self.boundary_loops]
        )

    @property
    def boundary_vertices(self) -> np.ndarray:
        """Sorted unique indices of the vertices on the boundary."""
        if not self.boundary_loops:
            return np.zeros(0, dtype=np.int64)
        return np.unique(np.concatenate(self.boundary_loops))

    # ---------------------------------------------------------------- conveniences

    def __iter__(self) -> Iterator[np.ndarray]:
        """``V, F = mesh``: the vertices and the triangles (libigl style)."""
        return iter((self.vertices, self.triangles))

    @property
    def VF(self) -> tuple[np.ndarray, np.ndarray]:
        """``(vertices, triangles)``, the arrays of libigl and robust_laplacian."""
        return self.vertices, self.triangles

    def __repr__(self) -> str:
        n_loops = len(self.boundary_loops)
        return (
            f"SketchMesh(n_vertices={self.n_vertices}, n_triangles={self.n_triangles}, "
            f"strokes={len(self.stroke_vertices)}, boundary_loops={n_loops}, "
            f"area={self.area:.6g})"
        )

    def _repr_svg_(self) -> str:
        from .render import mesh_svg

        return mesh_svg(self, width=480)

    def to_meshio(self, *, sketch_frame: bool = False) -> Any:
        """A :class:`meshio.Mesh`, upright (y up) unless ``sketch_frame``; see
        :func:`alphacontours.interop.to_meshio`."""
        from .interop import to_meshio

        return to_meshio(self, sketch_frame=sketch_frame)

    def to_trimesh(self, *, sketch_frame: bool = False) -> Any:
        """A :class:`trimesh.Trimesh`, upright (y up) unless ``sketch_frame``; see
        :func:`alphacontours.interop.to_trimesh`."""
        from .interop import to_trimesh

        return to_trimesh(self, sketch_frame=sketch_frame)

    # ---------------------------------------------------------------- export / import

    def save(self, path: str | Path, *, sketch_frame: bool = False) -> None:
        """Write the mesh; the suffix picks the format: ``.obj``, ``.ply``, ``.vtk``,
        ``.vtu``, ``.msh``, ``.off``, ``.stl`` or ``.npz`` (everything, lossless, sketch
        coordinates; read back with :meth:`load`).

        Mesh files are upright (``(x, -y, 0)``: the sketch's y-down flipped, so the
        drawing opens the right way up in mesh viewers; faces counter-clockwise seen from
        ``+z``) unless ``sketch_frame=True``; the frame is stated in the header of
        ``.obj``, ``.ply`` and ``.off`` files. See :mod:`alphacontours.interop`.
        """
        from .interop import write_mesh

        write_mesh(self, path, sketch_frame=sketch_frame)

    @classmethod
    def load(cls, path: str | Path) -> SketchMesh:
        """Read a mesh written by :meth:`save` to ``.npz``."""
        path = Path(path)
        if path.suffix.lower() != ".npz":
            raise SketchError(f"{path}: SketchMesh.load reads .npz files only")
        with np.load(path) as z:

            def split(flat: np.ndarray, off: np.ndarray) -> list[np.ndarray]:
                return [flat[off[i] : off[i + 1]].copy() for i in range(len(off) - 1)]

            return cls(
                vertices=z["vertices"].astype(np.float64),
                triangles=z["triangles"].astype(np.int64),
                stroke_vertices=split(z["stroke_vertices"], z["stroke_offsets"]),
                boundary_loops=split(z["boundary_loops"], z["boundary_offsets"]),
            )


# --------------------------------------------------------------------------------------
# PSLG cleaning
# --------------------------------------------------------------------------------------


def _merge_points(points: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge points closer than ``tol`` (transitively).

    Returns the representative index of each point (the smallest index of its group,
    so earlier points win) and the compacted labels ``0..K-1`` in order of first
    appearance.
    """
    n = len(points)
    pairs = cKDTree(points).query_pairs(tol, output_type="ndarray")
    if len(pairs) == 0:
        return np.arange(n), np.arange(n)
    g = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, comp = connected_components(g, directed=False)
    rep_of_comp = np.full(comp.max() + 1, n, dtype=np.int64)
    np.minimum.at(rep_of_comp, comp, np.arange(n))
    rep = rep_of_comp[comp]
    _, labels = np.unique(rep, return_inverse=True)
    return rep, labels


def _split_segments_at_vertices(
    points: np.ndarray, segs: np.ndarray, tol: float
) -> tuple[np.ndarray, int]:
    """Split every segment at the vertices lying on it (closer than ``tol``).

    Returns the new segments and the number of split points inserted.
    """
    if len(segs) == 0:
        return segs, 0
    a = points[segs[:, 0]]
    b = points[segs[:, 1]]
    ab = b - a
    length = np.hypot(ab[:, 0], ab[:, 1])
    cands = cKDTree(points).query_ball_point(0.5 * (a + b), 0.5 * length + tol, return_sorted=False)
    sizes = np.fromiter((len(c) for c in cands), dtype=np.int64, count=len(cands))
    if sizes.sum() == 0:
        return segs, 0
    e = np.repeat(np.arange(len(segs)), sizes)
    v = np.fromiter((i for c in cands for i in c), dtype=np.int64, count=int(sizes.sum()))
    keep = (v != segs[e, 0]) & (v != segs[e, 1])
    e, v = e[keep], v[keep]
    av = points[v] - a[e]
    t = np.einsum("ij,ij->i", av, ab[e]) / length[e] ** 2
    dist = np.abs(av[:, 0] * ab[e, 1] - av[:, 1] * ab[e, 0]) / length[e]
    on = (dist <= tol) & (t * length[e] > tol) & ((1.0 - t) * length[e] > tol)
    e, v, t = e[on], v[on], t[on]
    if len(e) == 0:
        return segs, 0
    order = np.lexsort((t, e))
    e, v = e[order], v[order]
    # chain a -> v1 -> ... -> vk -> b for every split segment
    first = np.r_[True, e[1:] != e[:-1]]
    last = np.r_[e[1:] != e[:-1], True]
    prev = np.where(first, segs[e, 0], np.r_[-1, v[:-1]])
    chain = np.stack([prev, v], axis=1)
    tail = np.stack([v[last], segs[e[last], 1]], axis=1)
    untouched = np.ones(len(segs), dtype=bool)
    untouched[e] = False
    return np.concatenate([segs[untouched], chain, tail]), len(v)


def _segment_crossings(points: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """Proper crossing points of segments that share no endpoint, ``(K, 2)``."""
    import shapely

    if len(segs) < 2:
        return np.zeros((0, 2))
    lines = shapely.linestrings(points[segs])
    tree = shapely.STRtree(lines)
    i, j = tree.query(lines, predicate="intersects")
    keep = i < j
    i, j = i[keep], j[keep]
    share = (
        (segs[i, 0] == segs[j, 0])
        | (segs[i, 0] == segs[j, 1])
        | (segs[i, 1] == segs[j, 0])
        | (segs[i, 1] == segs[j, 1])
    )
    i, j = i[~share], j[~share]
    if len(i) == 0:
        return np.zeros((0, 2))
    p, r = points[segs[i, 0]], points[segs[i, 1]] - points[segs[i, 0]]
    q, s = points[segs[j, 0]], points[segs[j, 1]] - points[segs[j, 0]]
    den = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
    qp = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[:, 0] * s[:, 1] - qp[:, 1] * s[:, 0]) / den
        u = (qp[:, 0] * r[:, 1] - qp[:, 1] * r[:, 0]) / den
    ok = (den != 0) & (t > 0) & (t < 1) & (u > 0) & (u < 1)
    return p[ok] + t[ok, None] * r[ok]


@dataclass
class _Pslg:
    points: np.ndarray  # (P, 2)
    segments: np.ndarray  # (E, 2), every one a boundary edge (odd multiplicity)
    stroke_ids: list[np.ndarray]  # per stroke, index into points
    info: dict[str, Any]


def _clean_pslg(contours: list[np.ndarray], strokes: list[np.ndarray], tol: float) -> _Pslg:
    """Steps 2 of the module docstring: a PSLG Triangle can digest."""
    pts = np.concatenate(contours + strokes) if strokes else np.concatenate(contours)
    sizes_c = [len(c) for c in contours]
    offs = np.concatenate([[0], np.cumsum(sizes_c)])
    segs = np.concatenate(
        [
            np.stack([np.arange(o, o + n), o + (np.arange(n) + 1) % n], axis=1)
            for o, n in zip(offs[:-1], sizes_c)
        ]
    )
    n_c = int(offs[-1])
    stroke_sizes = [len(s) for s in strokes]
    stroke_idx = n_c + np.arange(int(sum(stroke_sizes)), dtype=np.int64)
    info: dict[str, Any] = {
        "merged_points": 0,
        "split_segments": 0,
        "crossings": 0,
        "dropped_segments": 0,
    }
    pts, segs, stroke_idx = _clean_graph(pts, segs, stroke_idx, tol, info)
    stroke_ids = np.split(stroke_idx, np.cumsum(stroke_sizes)[:-1]) if strokes else []
    return _Pslg(pts, segs, stroke_ids, info)


def _clean_graph(
    pts: np.ndarray, segs: np.ndarray, keep: np.ndarray, tol: float, info: dict[str, Any]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clean a planar straight-line graph until Triangle can digest it.

    Merges points closer than ``tol`` (earlier points win), drops zero-length edges,
    splits every edge at the vertices within ``tol`` of it and at proper crossings (up
    to 6 rounds), then removes edges of even multiplicity and the points that are
    neither edge endpoints nor in ``keep``. Returns ``(points, segments, keep)`` with
    ``keep`` re-indexed; adds to the counters in ``info``.

    Afterwards no two points are closer than ``tol``, no point lies within ``tol`` of the
    interior of an edge, no two edges cross or coincide, and every point has an even
    number of incident edges (the edges form closed curves).
    """
    for _round in range(6):
        rep, labels = _merge_points(pts, tol)
        n_before = len(pts)
        pts = pts[np.unique(rep)]  # np.unique(rep) is in label order
        info["merged_points"] += n_before - len(pts)
        segs = labels[segs]
        keep = labels[keep]
        segs = segs[segs[:, 0] != segs[:, 1]]
        segs, n_split = _split_segments_at_vertices(pts, segs, tol)
        info["split_segments"] += n_split
        crossings = _segment_crossings(pts, segs)
        if len(crossings) == 0:
            break
        info["crossings"] += len(crossings)
        pts = np.concatenate([pts, crossings])
    else:
        raise AlphaContoursError(
            "contour edges still cross after 6 rounds of splitting; the contours are "
            "too degenerate to triangulate",
            stage="mesh",
        )
    # drop edges occurring an even number of times: they do not change the region
    key = np.sort(segs, axis=1)
    _, first, counts = np.unique(key, axis=0, return_index=True, return_counts=True)
    odd = counts % 2 == 1
    info["dropped_segments"] += int(len(segs) - odd.sum())
    segs = segs[np.sort(first[odd])]
    if len(segs) < 3:
        raise SketchError("the contours enclose no area (fewer than 3 boundary edges left)")
    # keep only segment endpoints and the points asked for
    used = np.zeros(len(pts), dtype=bool)
    used[segs.ravel()] = True
    used[keep] = True
    remap = np.cumsum(used) - 1
    return pts[used], remap[segs], remap[keep]


# --------------------------------------------------------------------------------------
# Triangulation and even-odd classification
# --------------------------------------------------------------------------------------


def _member(values: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """``np.isin(values, keys)`` for int64 arrays, by sorting (several times faster than
    numpy's hash-based ``isin`` on the ~1e5-element edge-key arrays used here)."""
    if len(keys) == 0:
        return np.zeros(len(values), dtype=bool)
    s = np.sort(keys)
    pos = np.minimum(np.searchsorted(s, values), len(s) - 1)
    return s[pos] == values


def _edge_keys(u: np.ndarray, v: np.ndarray, n: int) -> np.ndarray:
    return np.minimum(u, v).astype(np.int64) * n + np.maximum(u, v)


def _classify(tri: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Even-odd labels of the triangles of a convex-hull triangulation.

    Returns ``(inside, seeds)``: a boolean per triangle, and one interior point of each
    outside component (hole seeds).
    """
    t = tri["triangles"]
    nb = tri["neighbors"]
    nv = len(tri["vertices"])
    seg = tri["segments"]
    mark = tri["segment_markers"].ravel()
    seg = seg[mark >= 2]  # ours (markers 2..); the convex-hull ones ('c') are marker 1
    seg_keys = _edge_keys(seg[:, 0], seg[:, 1], nv)
    nt = len(t)
    tid = np.repeat(np.arange(nt), 3)
    opp_u = t[:, [1, 2, 0]].ravel()
    opp_v = t[:, [2, 0, 1]].ravel()
    nbr = nb.ravel()
    is_seg = _member(_edge_keys(opp_u, opp_v, nv), seg_keys)
    free = (nbr >= 0) & ~is_seg
    g = sp.coo_matrix((np.ones(free.sum()), (tid[free], nbr[free])), shape=(nt, nt))
    n_comp, comp = connected_components(g, directed=False)
    # parity constraints: hull edges against the outside (parity 0), segments flip
    parity = np.full(n_comp, -1, dtype=np.int64)
    hull = nbr < 0
    hull_comp = comp[tid[hull]]
    hull_par = is_seg[hull].astype(np.int64)
    adj: list[list[int]] = [[] for _ in range(n_comp)]
    cross = is_seg & (nbr >= 0)
    ca, cb = comp[tid[cross]], comp[nbr[cross]]
    pair_keys = np.unique(ca.astype(np.int64) * n_comp + cb)
    for a, b in zip((pair_keys // n_comp).tolist(), (pair_keys % n_comp).tolist()):
        adj[a].append(b)
    queue = []
    for c, p in zip(hull_comp, hull_par):
        if parity[c] == -1:
            parity[c] = p
            queue.append(int(c))
        elif parity[c] != p:
            raise AlphaContoursError(
                "inconsistent even-odd labelling at the convex hull", stage="mesh"
            )
    while queue:
        c = queue.pop()
        for d in adj[c]:
            if parity[d] == -1:
                parity[d] = 1 - parity[c]
                queue.append(d)
            elif parity[d] == parity[c]:
                raise AlphaContoursError(
                    "inconsistent even-odd labelling: the boundary edges do not form closed curves",
                    stage="mesh",
                )
    if np.any(parity < 0):  # cannot happen: the dual graph of a hull triangulation is connected
        raise AlphaContoursError("unlabelled triangles in the even-odd pass", stage="mesh")
    inside = parity[comp] == 1
    p = tri["vertices"]
    cen = p[t].mean(axis=1)
    outside_comps = np.flatnonzero(parity == 0)
    first_tri = np.full(n_comp, -1, dtype=np.int64)
    first_tri[comp[::-1]] = np.arange(nt)[::-1]
    seeds = cen[first_tri[outside_comps]]
    return inside, seeds


def _triangle(
    pslg_points: np.ndarray, segs: np.ndarray, opts: str, holes: np.ndarray | None = None
) -> dict:
    import triangle

    data: dict[str, np.ndarray] = {
        "vertices": pslg_points,
        "segments": segs.astype(np.int32),
        "segment_markers": (np.arange(len(segs)) + 2).astype(np.int32)[:, None],
    }
    if holes is not None and len(holes):
        data["holes"] = holes
    out = triangle.triangulate(data, opts)
    if "triangles" not in out or len(out["triangles"]) == 0:
        raise AlphaContoursError("Triangle returned no triangles", stage="mesh")
    return out


def _triangulate_pslg(
    points: np.ndarray, segs: np.ndarray, quality: float | None, max_area: float | None
) -> tuple[np.ndarray, np.ndarray]:
    """Triangulate the inside of a clean PSLG; returns ``(vertices, triangles)``.

    Input vertices keep their indices (Triangle appends Steiner points after them).
    """
    first = _triangle(points, segs, "pcn")
    inside, seeds = _classify(first)
    if not np.any(inside):
        raise SketchError("the contours enclose no area: no triangle is inside the shape")
    if quality is None and max_area is None:
        return first["vertices"], first["triangles"][inside].astype(np.int64)
    opts = "pD"  # D: conforming Delaunay, no encroached subsegment
    if quality is not None:
        opts += "q" + np.format_float_positional(float(quality), trim="-")
    if max_area is not None:
        opts += "a" + np.format_float_positional(float(max_area), trim="-")  # no exponent
    second = _triangle(points, segs, opts, holes=seeds)
    return second["vertices"], second["triangles"].astype(np.int64)


def _boundary_half_edges(tris: np.ndarray, nv: int) -> np.ndarray:
    """Mask over ``tris``' half-edges ``(t[:, k], t[:, k+1])`` (raveled, 3 per triangle):
    those without an opposite half-edge, i.e. on the boundary (one sort, no hashing)."""
    u = tris.ravel()
    v = tris[:, [1, 2, 0]].ravel()
    key = np.minimum(u, v).astype(np.int64) * nv + np.maximum(u, v)
    order = np.argsort(key, kind="stable")
    sk = key[order]
    same = sk[1:] == sk[:-1]
    paired = np.zeros(len(key), dtype=bool)
    paired[1:] |= same
    paired[:-1] |= same
    out = np.empty(len(key), dtype=bool)
    out[order] = ~paired
    return out


def _obtuse_boundary_feet(
    verts: np.ndarray, tris: np.ndarray, cos_tol: float = 1e-10
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Feet of the apexes of boundary edges whose opposite angle exceeds 90 degrees.

    Returns ``(feet (K, 2), u (K,), v (K,), t (K,))``: the foot on boundary edge
    ``(u, v)`` is ``verts[u] + t (verts[v] - verts[u])``.
    """
    nv = len(verts)
    u = tris.ravel()
    v = tris[:, [1, 2, 0]].ravel()
    w = tris[:, [2, 0, 1]].ravel()
    bnd = _boundary_half_edges(tris, nv)
    u, v, w = u[bnd], v[bnd], w[bnd]
    pu, pv, pw = verts[u], verts[v], verts[w]
    a, b = pu - pw, pv - pw
    cosang = np.einsum("ij,ij->i", a, b) / (np.hypot(a[:, 0], a[:, 1]) * np.hypot(b[:, 0], b[:, 1]))
    bad = cosang < -cos_tol
    if not np.any(bad):
        z = np.zeros(0, dtype=np.int64)
        return np.zeros((0, 2)), z, z, np.zeros(0)
    u, v, pu, pv, pw = u[bad], v[bad], pu[bad], pv[bad], pw[bad]
    d = pv - pu
    t = np.clip(np.einsum("ij,ij->i", pw - pu, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    return pu + t[:, None] * d, u.astype(np.int64), v.astype(np.int64), t


def _insert_feet(
    points: np.ndarray,
    segs: np.ndarray,
    feet: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    t: np.ndarray,
    tol: float,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Split segment ``(u, v)`` at each foot (one foot per segment).

    Only the segment the foot was computed on is split, so a foot cannot duplicate a
    second, nearly coincident segment; a foot within ``tol`` of an end of its segment
    or of any point is skipped (its boundary angle stays obtuse). The pieces are
    collinear with their segment up to round-off, so no crossing appears.
    """
    n = len(points)
    length = np.hypot(*(points[v] - points[u]).T)
    ok = (t * length > tol) & ((1.0 - t) * length > tol)
    if np.any(ok):
        dist, _ = cKDTree(points).query(feet[ok], distance_upper_bound=tol)
        ok[np.flatnonzero(ok)[np.isfinite(dist)]] = False
    if not np.any(ok):
        return points, segs, 0
    feet, u, v = feet[ok], u[ok], v[ok]
    keys = _edge_keys(segs[:, 0], segs[:, 1], n)
    order = np.argsort(keys)
    pos = np.searchsorted(keys[order], _edge_keys(u, v, n))
    pos = np.minimum(pos, len(keys) - 1)
    hit = keys[order][pos] == _edge_keys(u, v, n)
    feet, pos = feet[hit], pos[hit]
    seg_id = order[pos]
    seg_id, first = np.unique(seg_id, return_index=True)  # one foot per segment
    feet = feet[first]
    new_ids = n + np.arange(len(seg_id))
    tail = np.stack([new_ids, segs[seg_id, 1]], axis=1)
    segs = segs.copy()
    segs[seg_id, 1] = new_ids
    return np.concatenate([points, feet]), np.concatenate([segs, tail]), len(seg_id)


def _boundary_loops(tris: np.ndarray, nv: int) -> list[np.ndarray]:
    """Chain the boundary half-edges into loops (mesh on the left).

    At a vertex with several outgoing boundary edges (a pinch) the next edge is found by
    walking the triangle fan from the incoming edge, so loops never cross.
    """
    u = tris.ravel()
    v = tris[:, [1, 2, 0]].ravel()
    w = tris[:, [2, 0, 1]].ravel()
    fwd = u.astype(np.int64) * nv + v
    bnd = _boundary_half_edges(tris, nv)
    bu, bv = u[bnd], v[bnd]
    if len(bu) == 0:
        return []
    out_count = np.bincount(bu, minlength=nv)
    # simple case: the unique outgoing boundary edge of each vertex
    next_of_vertex = np.full(nv, -1, dtype=np.int64)
    next_of_vertex[bu] = np.arange(len(bu))
    third = dict(zip(fwd.tolist(), w.tolist()))  # half-edge (a,b) -> third vertex
    bnd_set = set(fwd[bnd].tolist())
    edge_id = {int(k): i for i, k in enumerate(fwd[bnd].tolist())}

    def next_edge(i: int) -> int:
        a, b = int(bu[i]), int(bv[i])
        if out_count[b] == 1:
            return int(next_of_vertex[b])
        # rotate around b through the fan, starting in the triangle of (a, b)
        c = third[a * nv + b]
        for _ in range(len(tris) + 1):
            key = b * nv + c
            if key in bnd_set:
                return edge_id[key]
            c = third[c * nv + b]  # the triangle on the other side of (b, c) is (c, b, x)
        raise AlphaContoursError("boundary fan walk did not terminate", stage="mesh")

    visited = np.zeros(len(bu), dtype=bool)
    loops = []
    for start in range(len(bu)):
        if visited[start]:
            continue
        loop = []
        i = start
        while not visited[i]:
            visited[i] = True
            loop.append(int(bu[i]))
            i = next_edge(i)
        if i != start:
            raise AlphaContoursError("boundary edges do not form closed loops", stage="mesh")
        loops.append(np.asarray(loop, dtype=np.int64))
    return loops


# --------------------------------------------------------------------------------------
# Public entry point
# --------------------------------------------------------------------------------------


def triangulate_shape(
    shape: ShapeLike,
    *,
    quality: float | bool | None = None,
    max_area: float | None = None,
    conforming: bool = True,
    merge_tol: float = 1e-12,
    outside: str = "raise",
    max_conforming_rounds: int = 12,
) -> SketchMesh:
    """Constrained Delaunay triangulation of a sketch shape.

    Parameters
    ----------
    shape : SketchShape
        Contours (any orientation: inside is decided by the even-odd rule over all
        contours) and strokes (every sample becomes a mesh vertex).
    quality : float or bool, optional
        Minimum angle in degrees for Triangle's quality refinement (``True``: 20);
        ``None`` (default): no refinement, the plain CDT of the contour points and stroke
        samples, as in the paper. Angles above ~33 may not terminate. Refinement inserts
        Steiner vertices, also on the contour edges.
    max_area : float, optional
        Maximum triangle area in sketch units squared (implies refinement).
    conforming : bool, default True
        Split boundary edges whose opposite angle is obtuse at the foot of the apex,
        until no boundary angle exceeds 90 degrees (at most ``max_conforming_rounds``
        rounds). Together with the Delaunay property of the interior edges this makes
        every cotangent weight non-negative (see Notes).
    merge_tol : float, default 1e-12
        Points closer than ``merge_tol`` times the bounding-box diagonal are merged, and
        a vertex that close to a contour edge splits it (never less than 1000 units in
        the last place of the largest coordinate). It must stay below the thinnest
        feature of the shape: the manifold fix caps its offset at a quarter of the local
        feature size, so a stroke ending 1e-9 of the diagonal after its previous sample
        sits at the tip of a spike about that wide; merging its two sides would cancel
        the spike and leave the sample outside the mesh (1e-9 did so on 7 of the 58
        corpus sketches).
    outside : {"raise", "nearest"}
        What to do with a stroke sample that is not in the meshed region: raise a
        :class:`SketchError` (default) or map it to the nearest mesh vertex (counted in
        ``mesh.info["outside_samples"]``).
    max_conforming_rounds : int, default 12

    Returns
    -------
    SketchMesh

    Raises
    ------
    SketchError
        NaN/inf or malformed arrays; contours enclosing no area; a stroke sample outside
        the shape (with ``outside="raise"``).
    AlphaContoursError
        The contours are too degenerate for a consistent even-odd labelling.

    Notes
    -----
    *Thin slivers.* The manifold fix leaves contours running ~1e-5 bbox on either side
    of isolated strokes. A plain CDT there has triangles made of a contour edge (length
    ~ the sampling step h) and a stroke sample at distance w ~ 1e-5 bbox: the angle at
    the sample is close to 180 degrees and the cotangent weight of the boundary edge is
    ~ -h / (4 w), hugely negative. Interior edges of a CDT are already Delaunay (the
    intrinsic Delaunay triangulation of a flat domain with the same vertices and only
    boundary constraints *is* this CDT, so intrinsic edge flips would change nothing),
    and boundary edges cannot be flipped. Minimum-angle refinement would fix it but
    needs elements of size ~w along the whole sliver (~ L/w = 10^5 triangles per
    stroke). Instead ``conforming=True`` inserts, on each boundary edge with an obtuse
    opposite angle, the orthogonal projection of the apex: the two new triangles have a
    right angle at the foot, so every boundary angle is at most 90 degrees (maximum
    angle condition) for the cost of about one vertex per sample per side. With all
    cotangent weights >= 0 the Laplacian is an M-matrix; it is positive semi-definite
    in any case, and no weight is infinite because no triangle is degenerate.
    """
    t0 = time.perf_counter()
    if not (hasattr(shape, "contours") and hasattr(shape, "strokes")):
        raise SketchError(f"triangulate_shape: expected a SketchShape, got {type(shape).__name__}")
    if outside not in ("raise", "nearest"):
        raise SketchError(f"outside must be 'raise' or 'nearest', got {outside!r}")
    if quality is True:
        quality = 20.0
    elif quality is False:
        quality = None
    if quality is not None and not (0.0 < float(quality) < 60.0):
        raise SketchError(f"quality is a minimum angle in degrees in (0, 60), got {quality}")
    if max_area is not None and not (np.isfinite(max_area) and max_area > 0):
        raise SketchError(f"max_area must be a positive finite number, got {max_area}")
    if not shape.contours:
        raise SketchError("the shape has no contours: nothing to triangulate")
    contours = []
    for i, c in enumerate(shape.contours):
        p = _as_points(c.points, f"contour {i} ({c.kind})", min_points=1)
        if len(p) >= 2 and np.array_equal(p[0], p[-1]):
            p = p[:-1]
        contours.append(p)
    strokes = [_as_points(s, f"stroke {i}") for i, s in enumerate(shape.strokes)]
    allpts = np.concatenate(contours)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    diag = float(np.hypot(*(hi - lo)))
    if diag == 0.0:
        raise SketchError("the contours enclose no area: all contour points coincide")
    scale = float(np.abs(allpts).max())
    tol = max(merge_tol * diag, 1e3 * np.finfo(np.float64).eps * scale)

    pslg = _clean_pslg(contours, strokes, tol)
    points, segs = pslg.points, pslg.segments
    stroke_sizes = [len(ids) for ids in pslg.stroke_ids]
    stroke_idx = np.concatenate(pslg.stroke_ids) if strokes else np.zeros(0, dtype=np.int64)
    info = dict(pslg.info)
    info["conforming_points"] = 0
    info["conforming_rounds"] = 0
    for rnd in range(max_conforming_rounds + 1):
        verts, tris = _triangulate_pslg(points, segs, quality, max_area)
        if conforming:
            feet, fu, fv, ft = _obtuse_boundary_feet(verts, tris)
        else:
            feet = np.zeros((0, 2))
        info["obtuse_boundary_edges"] = len(feet)
        if len(feet) == 0 or rnd == max_conforming_rounds:
            break
        if len(verts) == len(points):
            # plain CDT: the boundary edges are our segments; split each at its foot
            points, segs, added = _insert_feet(points, segs, feet, fu, fv, ft, tol)
        else:
            # refinement added Steiner points on the segments: clean the whole graph
            n0 = len(points)
            cleaned = _clean_graph(np.concatenate([points, feet]), segs, stroke_idx, tol, info)
            added = len(cleaned[0]) - n0
            if added > 0:
                points, segs, stroke_idx = cleaned
        if added <= 0:  # nothing inserted: this mesh (of these points) is final
            break
        info["conforming_points"] += added
        info["conforming_rounds"] = rnd + 1
    stroke_ids = np.split(stroke_idx, np.cumsum(stroke_sizes)[:-1]) if strokes else []

    # orientation, orphan vertices, stroke mapping
    p = verts
    e1 = p[tris[:, 1]] - p[tris[:, 0]]
    e2 = p[tris[:, 2]] - p[tris[:, 0]]
    cross = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    tris = np.where((cross < 0)[:, None], tris[:, [0, 2, 1]], tris)
    if np.any(cross == 0):
        raise AlphaContoursError(
            f"{int(np.sum(cross == 0))} degenerate (zero-area) triangles in the mesh",
            stage="mesh",
        )
    used = np.zeros(len(p), dtype=bool)
    used[tris.ravel()] = True
    remap = np.cumsum(used) - 1
    new_verts = p[used]
    new_tris = remap[tris]
    stroke_vertices = []
    n_out = 0
    tree = None
    for i, ids in enumerate(stroke_ids):
        ok = used[ids]
        if not ok.all():
            bad = np.flatnonzero(~ok)
            if outside == "raise":
                j = int(bad[0])
                raise SketchError(
                    f"stroke {i} sample {j} at {strokes[i][j].tolist()} lies outside the "
                    f"shape ({len(bad)} sample(s) of this stroke do); a sketch shape must "
                    "contain its strokes (use outside='nearest' to snap them)"
                )
            if tree is None:
                tree = cKDTree(new_verts)
            mapped = remap[ids]
            mapped[bad] = tree.query(strokes[i][bad])[1]
            n_out += len(bad)
            stroke_vertices.append(mapped.astype(np.int64))
        else:
            stroke_vertices.append(remap[ids].astype(np.int64))
    info["outside_samples"] = n_out
    loops = _boundary_loops(new_tris, len(new_verts))
    info["seconds"] = time.perf_counter() - t0
    return SketchMesh(
        vertices=np.ascontiguousarray(new_verts, dtype=np.float64),
        triangles=np.ascontiguousarray(new_tris, dtype=np.int64),
        stroke_vertices=stroke_vertices,
        boundary_loops=loops,
        info=info,
    )


def __getattr__(name: str) -> Any:
    # Deprecated location, kept for one release: shape_from_polygons builds a SketchShape
    # and now lives in alphacontours.shape (mesh does not import shape).
    if name == "shape_from_polygons":
        import warnings

        from .shape import shape_from_polygons

        warnings.warn(
            "alphacontours.mesh.shape_from_polygons moved to alphacontours.shape "
            "(or use alphacontours.shape_from_polygons)",
            DeprecationWarning,
            stacklevel=2,
        )
        return shape_from_polygons
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
