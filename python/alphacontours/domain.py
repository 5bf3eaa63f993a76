"""The discretised domain the applications work on (:class:`LaplacianDomain`).

A :class:`LaplacianDomain` is a set of nodes with a stiffness Laplacian ``L`` (symmetric
positive semi-definite, ``L @ 1 = 0``), a mass matrix ``M`` and the node of every stroke
sample. :func:`as_domain` builds it for a sketch shape or a mesh (the default,
well-conditioned Laplacian of :func:`~alphacontours.operators.laplacian`); the
baselines of :mod:`alphacontours.baselines` build their own. Heat flow and harmonic
interpolation accept any of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from .errors import SketchError

__all__ = [
    "LaplacianDomain",
    "SnapWarning",
    "as_domain",
    "snap_distance",
    "snap_points",
    "snap_to_nodes",
]


class SnapWarning(UserWarning):
    """A point (heat source, harmonic value, deform handle) was moved farther than the
    snapping distance to reach the nearest node."""


@dataclass
class LaplacianDomain:
    """A discretised domain with a Laplacian: what the applications need.

    Attributes
    ----------
    kind : str
        ``"mesh"`` (the triangulated sketch shape: the intrinsic or cotangent Laplacian),
        ``"alpha_shape"``, ``"point_cloud"`` or ``"raster"``.
    vertices : (V, 2) float64 array
        Node positions in sketch units (mesh vertices, unique samples, pixel centres).
    L : (V, V) scipy.sparse.csr_matrix
        Stiffness Laplacian: symmetric positive semi-definite, ``L @ 1 = 0``,
        off-diagonal entries <= 0 for the graph and (Delaunay) mesh Laplacians.
    M : (V, V) scipy.sparse.csr_matrix
        Mass matrix (sketch units squared), diagonal except for a mesh built with
        ``mass="full"``. Nodes in no element (isolated samples of an alpha shape) have
        zero mass.
    stroke_vertices : list of (n_i,) int64 arrays
        The node of every sample of every stroke (empty when built from bare points).
    triangles : (F, 3) int64 array or None
        Counter-clockwise triangles, for meshes and alpha shapes.
    boundary_loops : list of int64 arrays
        Boundary vertex loops of a mesh (empty otherwise).
    info : dict
        Diagnostics (sizes, parameters, seconds); the raster adds ``"grid"``
        ``(x0, y0, h, nx, ny)`` and ``"pixels"`` ``(V, 2)`` integer ``(ix, iy)``.
    """

    kind: str
    vertices: np.ndarray
    L: sp.csr_matrix
    M: sp.csr_matrix
    stroke_vertices: list[np.ndarray] = field(default_factory=list)
    triangles: np.ndarray | None = None
    boundary_loops: list[np.ndarray] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def n_vertices(self) -> int:
        """Number of nodes ``V``."""
        return len(self.vertices)

    def laplacian(self) -> sp.csr_matrix:
        """The stiffness Laplacian ``L``."""
        return self.L

    def mass(self) -> sp.csr_matrix:
        """The mass matrix ``M``."""
        return self.M

    def restrict_to_strokes(self, f: np.ndarray) -> list[np.ndarray]:
        """Values of a node function ``f`` at every stroke sample."""
        f = np.asarray(f)
        if f.shape[:1] != (self.n_vertices,):
            raise SketchError(
                f"expected f of shape ({self.n_vertices},) or ({self.n_vertices}, m), got {f.shape}"
            )
        return [f[np.asarray(ids)] for ids in self.stroke_vertices]

    def nearest_vertex(self, points: Any) -> np.ndarray:
        """Index of the node nearest to each point (``(N, 2)`` in, ``(N,)`` out)."""
        p = _as_xy(points, "points")
        return cKDTree(self.vertices).query(p)[1].astype(np.int64)

    def __repr__(self) -> str:
        extra = f", triangles={len(self.triangles)}" if self.triangles is not None else ""
        return (
            f"{type(self).__name__}(kind={self.kind!r}, vertices={self.n_vertices}{extra}, "
            f"strokes={len(self.stroke_vertices)})"
        )


def _as_xy(points: Any, what: str) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.shape == (2,):
        p = p.reshape(1, 2)
    if p.ndim != 2 or p.shape[1] != 2:
        raise SketchError(f"{what}: expected an (N, 2) array, got shape {np.shape(points)}")
    if not np.all(np.isfinite(p)):
        raise SketchError(f"{what}: contains NaN or infinite coordinates")
    return p


def as_domain(
    obj: Any,
    *,
    mass: str = "lumped",
    mesh_kw: dict | None = None,
    laplacian: str = "intrinsic",
) -> LaplacianDomain:
    """The :class:`LaplacianDomain` of a sketch shape, a mesh or a baseline.

    Parameters
    ----------
    obj : LaplacianDomain, SketchMesh (or any object with ``vertices`` and counter-
        clockwise ``triangles``), SketchShape or Sketch
        A shape is triangulated (``shape.triangulate(**mesh_kw)``); a :class:`Sketch` first
        goes through :func:`~alphacontours.alpha_contours` with the automatic alpha.
        A mesh gets the Laplacian ``laplacian`` and its mass matrix of kind ``mass``
        (:func:`~alphacontours.operators.laplacian`). A domain is returned as
        it is.
    mass : {"lumped", "full"}
    mesh_kw : dict, optional
        Options of :func:`~alphacontours.mesh.triangulate_shape`.
    laplacian : {"intrinsic", "cotan"}, default "intrinsic"
        The well-conditioned intrinsic Delaunay Laplacian with widened necks (default)
        or the plain cotangent Laplacian of the mesh.
    """
    from .operators import laplacian as laplacian_and_mass
    from .shape import SketchShape
    from .sketch import Sketch, alpha_contours

    if isinstance(obj, LaplacianDomain):
        return obj
    if isinstance(obj, Sketch):
        obj = alpha_contours(obj)
    alpha = getattr(obj, "alpha", None)  # a shape's alpha, before it becomes a mesh
    if isinstance(obj, SketchShape):
        obj = obj.triangulate(**(mesh_kw or {}))
    if not (hasattr(obj, "vertices") and hasattr(obj, "triangles")):
        raise SketchError(
            f"expected a SketchShape, a SketchMesh or a LaplacianDomain, got {type(obj).__name__}"
        )
    L, M = laplacian_and_mass(obj, laplacian, mass)
    return LaplacianDomain(
        kind="mesh",
        vertices=np.asarray(obj.vertices, dtype=np.float64),
        L=L,
        M=M,
        stroke_vertices=[
            np.asarray(s, dtype=np.int64) for s in getattr(obj, "stroke_vertices", [])
        ],
        triangles=np.asarray(obj.triangles, dtype=np.int64),
        boundary_loops=list(getattr(obj, "boundary_loops", []) or []),
        info={"mesh": obj, "mass": mass, "laplacian": laplacian, **_alpha_info(alpha)},
    )


def _alpha_info(alpha: Any) -> dict[str, float]:
    try:
        a = float(alpha)
    except (TypeError, ValueError):
        return {}
    return {"alpha": a} if np.isfinite(a) and a > 0 else {}


def warn_moved(
    label: str, point: np.ndarray, node: np.ndarray, distance: float, limit: float
) -> None:
    """Emit the :class:`SnapWarning` of a point moved to ``node``."""
    import warnings

    warnings.warn(
        f"{label} ({point[0]:.6g}, {point[1]:.6g}) is {distance:.4g} units from the shape: "
        f"moved to the nearest node ({node[0]:.6g}, {node[1]:.6g}), more than alpha = "
        f"{limit:.4g} (inside a hole or outside the shape?)",
        SnapWarning,
        stacklevel=4,
    )


def _side(u: np.ndarray, w: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Twice the signed area of ``(u, w, q)`` per row (> 0: ``q`` left of ``u -> w``)."""
    return (w[:, 0] - u[:, 0]) * (q[1] - u[:, 1]) - (w[:, 1] - u[:, 1]) * (q[0] - u[:, 0])


def _in_triangles(v: np.ndarray, t: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``(N,)`` bool: which points lie in (or on) one of the counter-clockwise triangles."""
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    lo = np.minimum(np.minimum(a, b), c)
    hi = np.maximum(np.maximum(a, b), c)
    out = np.zeros(len(p), dtype=bool)
    for i, q in enumerate(p):
        k = np.flatnonzero(np.all((lo <= q) & (q <= hi), axis=1))
        if len(k) == 0:
            continue

        ak, bk, ck = a[k], b[k], c[k]
        out[i] = bool(
            np.any((_side(ak, bk, q) >= 0) & (_side(bk, ck, q) >= 0) & (_side(ck, ak, q) >= 0))
        )
    return out


def snap_distance(domain: LaplacianDomain) -> float:
    """How far a point may be moved to its node without a :class:`SnapWarning`: the
    shape's alpha (``domain.info["alpha"]``, or a baseline's ``alpha``), else 1 % of the
    nodes' bounding-box diagonal (sketch units)."""
    for a in (domain.info.get("alpha"), getattr(domain, "alpha", None)):
        if a is not None and np.isfinite(float(a)) and float(a) > 0:
            return float(a)
    v = domain.vertices
    return 0.01 * float(np.hypot(*(v.max(axis=0) - v.min(axis=0)))) if len(v) else 0.0


def snap_points(
    domain: LaplacianDomain,
    points: Any,
    what: str = "point",
    *,
    max_distance: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The node nearest to each point, with the rules every application follows.

    A point outside the bounding box of the nodes (the sketch's) grown by ``max_distance``
    is an error; a point outside the domain's triangles (for a mesh; any point
    for a point cloud or a raster) farther than ``max_distance`` (default
    :func:`snap_distance`: the shape's alpha) from its node is moved with a
    :class:`SnapWarning` naming the point, its node and the distance (a point in a hole,
    or beside the strokes).

    Parameters
    ----------
    domain : LaplacianDomain
    points : (N, 2) or (2,) array
        Sketch coordinates.
    what : str
        Name of the points in the messages (``"source"``, ``"value 2"``, ...).

    Returns
    -------
    nodes : (N,) int64 array
    distances : (N,) float64 array
        Sketch units.

    Raises
    ------
    SketchError
        A non-finite point, or one outside the bounding box.
    """
    limit = snap_distance(domain) if max_distance is None else float(max_distance)
    return snap_to_nodes(domain.vertices, domain.triangles, points, what, limit)


def snap_to_nodes(
    vertices: np.ndarray,
    triangles: np.ndarray | None,
    points: Any,
    what: str,
    max_distance: float,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`snap_points` on bare arrays: nodes ``vertices`` (V, 2), optional
    counter-clockwise ``triangles`` (a point inside one is never warned about), the
    snapping distance ``max_distance`` in sketch units."""
    p = _as_xy(points, what)
    v = np.asarray(vertices, dtype=np.float64)
    limit = float(max_distance)
    lo, hi = v.min(axis=0), v.max(axis=0)
    out = np.any((p < lo - limit) | (p > hi + limit), axis=1)
    if out.any():
        q = p[np.flatnonzero(out)[0]]
        raise SketchError(
            f"{what} ({q[0]:.6g}, {q[1]:.6g}) lies outside the sketch's bounding box "
            f"x {lo[0]:.6g} .. {hi[0]:.6g}, y {lo[1]:.6g} .. {hi[1]:.6g} (grown by alpha = "
            f"{limit:.4g})"
        )
    dist, nodes = cKDTree(v).query(p)
    far = dist > limit
    if far.any() and triangles is not None and len(triangles):
        far[far] = ~_in_triangles(v, np.asarray(triangles), p[far])  # inside: no warning
    for i in np.flatnonzero(far):
        warn_moved(what if len(p) == 1 else f"{what} {i}", p[i], v[nodes[i]], dist[i], limit)
    return nodes.astype(np.int64), dist
