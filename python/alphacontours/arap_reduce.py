"""Sub-resolution vertices of an ARAP deformation: slaved to the resolved ones.

Why
---
A sketch mesh has vertices closer together than its elements are wide: the manifold
fix's contours run ~1e-5 of the bounding-box diagonal from every isolated stroke, the
conforming feet sit that close to their samples, and samples of different strokes can
lie 1e-7 of the diagonal apart. ARAP's energy weighs a cell by its edge lengths squared
(``w_ij |e|^2``) or its area, so the relative position of two vertices ``eps`` apart
costs ``~eps^2``: nothing. The discrete solution is only accurate to the size of the
elements around (a sampling step), and at that accuracy those vertices land anywhere
within ~1e-3 units of each other: the thin triangles they span flip (issue 12 item 5;
2,163 flipped triangles over the corpus sweep of ``benches/arap_flips.py``, 86 % of them
thinner than the neck width). A continuous deformation is affine at that scale; the
discretisation cannot resolve it, so it must not be asked to.

What
----
Every vertex within the *resolution width* ``h`` (default
:data:`~alphacontours.necks.NECK_WIDTH` x the diagonal, 4e-5) of the resolved geometry
is made a function of it instead of an unknown:

* **clusters**: vertices joined by mesh edges shorter than ``h`` (a foot and its sample,
  samples of two strokes that touch, a dot's tiny contour) follow one *leader*: a
  constrained vertex, else a stroke sample, else the lowest index;
* **strip vertices**: a vertex that is not a stroke sample, within ``h`` of a stroke edge
  ``(a, b)`` of a neighbouring sample, is written in that edge's frame,
  ``p_v = p_a + lam (p_b - p_a) + d n_ab`` (``n_ab`` the unit normal, ``|d| < h``).

In the solve, ``x = P y + o``: ``y`` the positions of the resolved vertices (masters),
``P`` the barycentric rows (1 at the leader; ``1 - lam, lam`` at ``a, b``), ``o`` the
rest offsets. The energy restricted to that affine space is quadratic in ``y`` for fixed
rotations, with Hessian ``P^T L P``: the global step stays an exact minimisation (factor
once), the local step is unchanged, and the energy is non-increasing. After the solve
the offsets are turned (:func:`orient_slaves`): a cluster by the best rotation of the
mesh edges that leave it, a strip vertex into the deformed edge's frame
(``x_a + lam (x_b - x_a) + d n'_ab``), so a triangle on a stroke edge keeps its
orientation exactly and a strip keeps its width. Nothing moves by more than ``2 |o|``
(``< 2 h``) from the solved affine space; stroke samples stay mesh vertices.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

__all__ = ["Reduction", "orient_slaves", "subresolution_reduction"]


@dataclass
class Reduction:
    """The slaving of a mesh's sub-resolution vertices (:func:`subresolution_reduction`).

    Attributes
    ----------
    P : (V, m) scipy.sparse.csr_matrix
        Rows sum to 1: ``x = P @ x[masters] + offsets`` (translation of the offsets).
    masters : (m,) int64 array
        The resolved vertices (the unknowns and the constrained vertices).
    offsets : (V, 2) float64 array
        ``p - P @ p[masters]`` (zero at the masters), sketch units.
    width : float
        The resolution width ``h``, sketch units.
    cluster_slaves, cluster_leaders : int64 arrays
        Each cluster member and its leader.
    edge_slaves, edge_a, edge_b : int64 arrays
        Each strip vertex and the stroke edge it is written on.
    edge_lam, edge_d : float64 arrays
        Its coordinates in the edge's frame (``d`` in sketch units).
    """

    P: sp.csr_matrix
    masters: np.ndarray
    offsets: np.ndarray
    width: float
    cluster_slaves: np.ndarray
    cluster_leaders: np.ndarray
    edge_slaves: np.ndarray
    edge_a: np.ndarray
    edge_b: np.ndarray
    edge_lam: np.ndarray
    edge_d: np.ndarray
    _orient_cache: Any = None

    @property
    def n_slaves(self) -> int:
        """Number of slaved vertices."""
        return len(self.cluster_slaves) + len(self.edge_slaves)


def _mesh_edges(t: np.ndarray) -> np.ndarray:
    """Unique undirected edges ``(E, 2)``, smaller index first."""
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    e.sort(axis=1)
    return np.unique(e, axis=0)


def _turn(v: np.ndarray, th: np.ndarray) -> np.ndarray:
    """Rows of ``v`` turned by the angles ``th`` (radians)."""
    c, s = np.cos(th), np.sin(th)
    return np.c_[c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]]


def _perp_unit(u: np.ndarray) -> np.ndarray:
    """``u`` turned by +90 degrees and normalised (rows)."""
    n = np.c_[-u[:, 1], u[:, 0]]
    return n / np.maximum(np.hypot(n[:, 0], n[:, 1]), 1e-300)[:, None]


def _strip_frames(
    p: np.ndarray,
    edges: np.ndarray,
    strokes: list[np.ndarray],
    stroke: np.ndarray,
    cand: np.ndarray,
    width: float,
) -> tuple[np.ndarray, ...]:
    """For each candidate vertex within ``width`` of a stroke edge of a neighbouring
    sample: ``(v, a, b, lam, d, dist)``, the nearest such edge, the vertex's coordinates
    in its frame (``p_v = p_a + lam (p_b - p_a) + d n_ab``) and its distance to the
    edge."""
    n = len(p)
    empty = np.zeros(0, dtype=np.int64)
    sedges = [np.c_[s[:-1], s[1:]] for s in strokes if len(s) > 1]
    if not sedges or not cand.any():
        return empty, empty, empty, np.zeros(0), np.zeros(0), np.zeros(0)
    se = np.concatenate(sedges)
    se = se[se[:, 0] != se[:, 1]]
    se = np.unique(np.sort(se, axis=1), axis=0)
    # stroke edges incident to each sample (CSR by sample)
    inc = np.concatenate([se[:, 0], se[:, 1]])
    eid = np.concatenate([np.arange(len(se)), np.arange(len(se))])
    order = np.argsort(inc, kind="stable")
    inc, eid = inc[order], eid[order]
    ptr = np.searchsorted(inc, np.arange(n + 1))
    # (candidate, neighbouring sample) pairs from the mesh edges
    a0, a1 = edges[:, 0], edges[:, 1]
    m0, m1 = cand[a0] & stroke[a1], cand[a1] & stroke[a0]
    pv = np.concatenate([a0[m0], a1[m1]])
    ps = np.concatenate([a1[m0], a0[m1]])
    cnt = ptr[ps + 1] - ptr[ps]
    vv = np.repeat(pv, cnt)
    k = np.arange(len(vv)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    ee = eid[np.repeat(ptr[ps], cnt) + k]
    if len(vv) == 0:
        return empty, empty, empty, np.zeros(0), np.zeros(0), np.zeros(0)
    a, b = se[ee, 0], se[ee, 1]
    u = p[b] - p[a]
    uu = np.maximum(np.einsum("ij,ij->i", u, u), 1e-300)
    lam = np.einsum("ij,ij->i", p[vv] - p[a], u) / uu
    foot = p[a] + np.clip(lam, 0.0, 1.0)[:, None] * u
    dist = np.hypot(*(p[vv] - foot).T)
    ok = dist < width
    vv, a, b, lam, dist, u = vv[ok], a[ok], b[ok], lam[ok], dist[ok], u[ok]
    if len(vv) == 0:
        return empty, empty, empty, np.zeros(0), np.zeros(0), np.zeros(0)
    order = np.lexsort((dist, vv))
    best = order[np.r_[True, vv[order][1:] != vv[order][:-1]]]
    d = np.einsum("ij,ij->i", p[vv[best]] - p[a[best]], _perp_unit(u[best]))
    return vv[best], a[best], b[best], lam[best], d, dist[best]


def subresolution_reduction(
    mesh: Any, constrained: Any, width: float | None = None
) -> Reduction | None:
    """Slave the vertices of ``mesh`` that lie within ``width`` of the resolved geometry.

    Parameters
    ----------
    mesh : SketchMesh (or any object with ``vertices``, ``triangles`` and optionally
        ``stroke_vertices``)
    constrained : sequence of int
        Vertices that are never slaved (their positions are prescribed).
    width : float, optional
        Resolution width, sketch units; default
        :data:`~alphacontours.necks.NECK_WIDTH` times the bounding-box diagonal.

    Returns
    -------
    Reduction, or None when no vertex is slaved (then the solve is the plain one).
    """
    from scipy.sparse.csgraph import connected_components

    from .necks import NECK_WIDTH

    p = np.asarray(mesh.vertices, dtype=np.float64)
    t = np.asarray(mesh.triangles, dtype=np.int64)
    n = len(p)
    if n == 0 or len(t) == 0:
        return None
    if width is None:
        width = NECK_WIDTH * float(np.hypot(*(p.max(axis=0) - p.min(axis=0))))
    width = float(width)
    if not width > 0:
        return None
    is_c = np.zeros(n, dtype=bool)
    is_c[np.asarray(constrained, dtype=np.int64).ravel()] = True
    strokes = [np.asarray(s, dtype=np.int64) for s in getattr(mesh, "stroke_vertices", [])]
    stroke = np.zeros(n, dtype=bool)
    if strokes:
        stroke[np.concatenate(strokes)] = True
    edges = _mesh_edges(t)
    length = np.hypot(*(p[edges[:, 1]] - p[edges[:, 0]]).T)
    short = edges[length < width]
    g = sp.coo_matrix((np.ones(len(short)), (short[:, 0], short[:, 1])), shape=(n, n))
    _, group = connected_components(g, directed=False)
    rank = np.where(is_c, 0, np.where(stroke, 1, 2))
    order = np.lexsort((np.arange(n), rank, group))
    first = np.r_[True, group[order][1:] != group[order][:-1]]
    lead = np.empty(group.max() + 1, dtype=np.int64)
    lead[group[order][first]] = order[first]
    lg = lead[group]
    leader = np.arange(n)  # the vertex whose frame a slave follows; masters: their own
    # 1. clusters led by a constrained vertex or a stroke sample
    s = (lg != np.arange(n)) & (rank[lg] < 2) & ~is_c
    leader[s] = lg[s]
    slave = s.copy()
    # 2. the other vertices within width of the stroke edge of a neighbouring sample
    free2 = (rank == 2) & (rank[lg] == 2)
    e_v, e_a, e_b, e_lam, e_d, e_dist = _strip_frames(p, edges, strokes, stroke, free2, width)
    # a group without sample goes whole with the frame of its member nearest to a
    # stroke edge (close vertices must share a frame), else with its lowest index
    dist = np.full(n, np.inf)
    dist[e_v] = e_dist
    pick = np.lexsort((np.arange(n), dist, ~free2, group))
    firstg = np.r_[True, group[pick][1:] != group[pick][:-1]]
    rep = np.empty(group.max() + 1, dtype=np.int64)
    rep[group[pick][firstg]] = pick[firstg]
    rg = rep[group]
    keep = rg[e_v] == e_v
    e_v, e_a, e_b, e_lam, e_d = e_v[keep], e_a[keep], e_b[keep], e_lam[keep], e_d[keep]
    s2 = free2 & (rg != np.arange(n))
    leader[s2] = rg[s2]
    slave |= s2
    is_edge = np.zeros(n, dtype=bool)
    is_edge[e_v] = True
    slave |= is_edge
    if not slave.any():
        return None
    c_slaves = np.flatnonzero(slave & ~is_edge)
    masters = np.flatnonzero(~slave)
    midx = np.full(n, -1, dtype=np.int64)
    midx[masters] = np.arange(len(masters))
    # rows: a master 1 at itself, a strip vertex (1 - lam, lam) at the masters of a and
    # b (a sample may follow a leader), a cluster slave its leader's row
    top = np.where(slave & ~is_edge & ~is_edge[leader], leader, np.arange(n))
    base = ~slave | (slave & ~is_edge & ~is_edge[leader])
    rows = [np.flatnonzero(base), e_v, e_v]
    cols = [midx[top[base]], midx[top[e_a]], midx[top[e_b]]]
    vals = [np.ones(int(base.sum())), 1.0 - e_lam, e_lam]
    P = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(n, len(masters)),
    )
    follow = np.flatnonzero(slave & ~is_edge & is_edge[leader])  # follow a strip vertex
    if len(follow):
        P = P.tolil()
        for v in follow:
            P.rows[v] = list(P.rows[leader[v]])
            P.data[v] = list(P.data[leader[v]])
        P = P.tocsr()
    offsets = p - P @ p[masters]
    offsets[masters] = 0.0
    return Reduction(
        P=P,
        masters=masters,
        offsets=offsets,
        width=width,
        cluster_slaves=c_slaves,
        cluster_leaders=leader[c_slaves],
        edge_slaves=e_v,
        edge_a=e_a,
        edge_b=e_b,
        edge_lam=e_lam,
        edge_d=e_d,
    )


def _orient_plan(red: Reduction, t: np.ndarray, n: int) -> tuple:
    """What :func:`orient_slaves` needs of the mesh, computed once: the clusters led by
    a resolved vertex (slaves, leaders, cluster ids, the mesh edges leaving them) and
    the members of groups that follow a strip vertex."""
    s_all, l_all = red.cluster_slaves, red.cluster_leaders
    is_edge = np.zeros(n, dtype=bool)
    is_edge[red.edge_slaves] = True
    after = is_edge[l_all]
    s, lead = s_all[~after], l_all[~after]
    cid = np.full(n, -1, dtype=np.int64)
    leaders, inv = np.unique(lead, return_inverse=True)
    cid[leaders] = np.arange(len(leaders))
    cid[s] = inv.ravel()
    e = _mesh_edges(t)
    i = np.concatenate([e[:, 0], e[:, 1]])
    j = np.concatenate([e[:, 1], e[:, 0]])
    out = (cid[i] >= 0) & (cid[i] != cid[j])  # edges leaving a cluster
    return s, lead, cid, i[out], j[out], len(leaders), s_all[after], l_all[after]


def orient_slaves(red: Reduction, rest: Any, triangles: Any, x: np.ndarray) -> np.ndarray:
    """Turn the slaves' offsets with the deformation (see the module docstring).

    Parameters
    ----------
    red : Reduction
    rest : (V, 2) array
        Rest positions.
    triangles : (F, 3) int array
    x : (V, 2) array
        Deformed positions in the reduced space (``P y + offsets``).

    Returns
    -------
    (V, 2) float64 array
    """
    p = np.asarray(rest, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64)
    n = len(p)
    x = np.array(x, dtype=np.float64)
    if red._orient_cache is None:
        red._orient_cache = _orient_plan(red, t, n)
    s, lead, cid, i, j, k, s_after, l_after = red._orient_cache
    if len(s):
        ep, ex = p[j] - p[i], x[j] - x[i]
        tr = np.bincount(cid[i], weights=ep[:, 0] * ex[:, 0] + ep[:, 1] * ex[:, 1], minlength=k)
        sk = np.bincount(cid[i], weights=ep[:, 0] * ex[:, 1] - ep[:, 1] * ex[:, 0], minlength=k)
        th = np.arctan2(sk, tr)  # 0 for a cluster without edges out (tr = sk = 0)
        x[s] = x[lead] + _turn(p[s] - p[lead], th[cid[s]])
    if len(red.edge_slaves):
        a, b = red.edge_a, red.edge_b
        u = x[b] - x[a]
        x[red.edge_slaves] = x[a] + red.edge_lam[:, None] * u + red.edge_d[:, None] * _perp_unit(u)
        s, lead = s_after, l_after
        if len(s):
            k = np.searchsorted(red.edge_slaves, lead)
            ur, ud = p[b[k]] - p[a[k]], x[b[k]] - x[a[k]]
            th = np.arctan2(ud[:, 1], ud[:, 0]) - np.arctan2(ur[:, 1], ur[:, 0])
            x[s] = x[lead] + _turn(p[s] - p[lead], th)
    return x
