"""As-Rigid-As-Possible deformation of a triangulated sketch shape (Sorkine and Alexa
2007; paper Sec. 7, Fig. 22).

Energy
------
With rest positions ``p``, deformed positions ``x``, cotangent weights ``w`` and one
rotation per cell,

* ``energy="spokes"`` (Sorkine and Alexa's cells: the one-ring of every vertex)::

      E(x, R) = sum_i sum_{j in N(i)} w_ij |(x_i - x_j) - R_i (p_i - p_j)|^2,

  ``w_ij = (cot a_ij + cot b_ij) / 2`` (the off-diagonal of the cotangent Laplacian);
* ``energy="elements"`` (one rotation per triangle, as in 2D ARAP parameterisation)::

      E(x, R) = sum_f sum_{edges ij of f} (cot theta_ij^f / 2) |(x_i - x_j) - R_f (p_i - p_j)|^2
              = sum_f area_f |J_f - R_f|_F^2,

  ``J_f`` the Jacobian of the piecewise-linear map on triangle ``f``.

Local-global solver
-------------------
*Local step*: every cell's best rotation for fixed ``x``, in closed form: with the 2x2
covariance ``S = sum w e e'^T`` (``e = p_i - p_j``, ``e' = x_i - x_j``) the rotation
maximising ``tr(R S)`` is the rotation by ``atan2(S_12 - S_21, S_11 + S_22)``, the same
as ``V U^T`` from the SVD ``S = U Sigma V^T`` with the reflection fix (det = +1).
*Global step*: for fixed rotations ``E`` is quadratic in ``x`` with matrix the cotangent
Laplacian ``L``; the constrained vertices are eliminated (``x_c`` given) and the free ones
solve ``L_ff x_f = b_f - L_fc x_c``, with ``L_ff`` factorised once in
:func:`arap_precompute` ("factor once, solve many times"). Each step minimises exactly
over its block, so ``E(x_k) = min_R E(x_k, R)`` never increases; constraints hold
exactly. A connected component without constrained vertices is pinned at one vertex
(its rest position), so it stays where it is.

Coordinates are the mesh's (sketch units); nothing depends on the y direction.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from ._checks import mesh_arrays as _mesh_arrays
from ._linalg import factorise_spd as _factorise
from ._linalg import graph_components as _components
from .errors import SketchError
from .mesh import SketchMesh
from .shape import Contour, SketchShape, shape_from_polygons

__all__ = [
    "ArapData",
    "DeformResult",
    "arap_energy",
    "arap_precompute",
    "arap_solve",
    "deform_figure",
    "deform_sketch",
    "read_handles",
]

_ENERGIES = ("spokes", "elements")


@dataclass
class ArapData:
    """Precomputed ARAP data of a mesh and a set of constrained vertices
    (:func:`arap_precompute`).

    Attributes
    ----------
    rest : (V, 2) float64 array
    triangles : (F, 3) int64 array
    constrained : (k,) int64 array
        The user's constrained vertices, in the order their positions are given.
    pinned : (g,) int64 array
        One vertex per connected component without constraints (kept at rest).
    free : int64 array
    energy : {"spokes", "elements"}
    L : scipy.sparse.csr_matrix
        The cotangent Laplacian.
    seconds : float
        Precomputation time.
    """

    rest: np.ndarray
    triangles: np.ndarray
    constrained: np.ndarray
    pinned: np.ndarray
    free: np.ndarray
    energy: str
    L: sp.csr_matrix
    seconds: float
    # cells: directed edges (i, j) with weights and the cell index of each
    _ei: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _ej: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _w: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _cell: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _n_cells: int = 0
    _solve: Any = field(repr=False, default=None)
    _L_fk: sp.csr_matrix = field(repr=False, default=None)  # type: ignore[assignment]

    @property
    def known(self) -> np.ndarray:
        """Constrained then pinned vertices (the eliminated unknowns)."""
        return np.concatenate([self.constrained, self.pinned])


def _cotan_weights(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``(F, 3)``: half the cotangent of the angle at corner k (opposite edge k+1, k+2)."""
    out = np.empty((len(t), 3))
    e1 = v[t[:, 1]] - v[t[:, 0]]
    e2 = v[t[:, 2]] - v[t[:, 0]]
    a2 = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    if np.any(a2 <= 0):
        raise SketchError(
            "ARAP needs counter-clockwise, non-degenerate triangles "
            f"({int(np.sum(a2 <= 0))} with non-positive signed area)"
        )
    for k in range(3):
        o, i, j = t[:, k], t[:, (k + 1) % 3], t[:, (k + 2) % 3]
        a = v[i] - v[o]
        b = v[j] - v[o]
        out[:, k] = 0.5 * np.einsum("ij,ij->i", a, b) / a2
    return out


def arap_precompute(mesh: Any, constrained_vertices: Any, *, energy: str = "spokes") -> ArapData:
    """Precompute ARAP for a mesh and its constrained vertices.

    Parameters
    ----------
    mesh : SketchMesh (or any object with ``vertices`` (V, 2) and CCW ``triangles``)
    constrained_vertices : sequence of int
        Distinct vertex indices whose positions :func:`arap_solve` will prescribe
        (handles and fixed vertices alike).
    energy : {"spokes", "elements"}
        Rotation per vertex one-ring (Sorkine and Alexa 2007) or per triangle.

    Returns
    -------
    ArapData
        With ``L_ff`` factorised.
    """
    from .operators import cotan_laplacian

    t0 = time.perf_counter()
    if energy not in _ENERGIES:
        raise SketchError(f"energy must be one of {_ENERGIES}, got {energy!r}")
    v, t = _mesh_arrays(mesh)
    L = cotan_laplacian(mesh)
    n = len(v)
    c = np.asarray(constrained_vertices, dtype=np.int64).ravel()
    if c.size and (c.min() < 0 or c.max() >= n):
        raise SketchError(f"constrained vertices must be in [0, {n}), got {c.min()}..{c.max()}")
    if len(np.unique(c)) != len(c):
        raise SketchError("constrained vertices must be distinct")
    wc = _cotan_weights(v, t)
    n_comp, comp = _components(L)
    has = np.zeros(n_comp, dtype=bool)
    has[comp[c]] = True
    pinned = []
    for k in np.flatnonzero(~has):
        members = np.flatnonzero(comp == k)
        centre = v[members].mean(axis=0)
        pinned.append(members[np.argmin(np.hypot(*(v[members] - centre).T))])
    pinned_a = np.asarray(pinned, dtype=np.int64)
    known = np.concatenate([c, pinned_a])
    is_known = np.zeros(n, dtype=bool)
    is_known[known] = True
    free = np.flatnonzero(~is_known)
    # directed edges (i -> j) of every triangle, both directions, weight of that triangle
    ei = np.concatenate(
        [t[:, (k + 1) % 3] for k in range(3)] + [t[:, (k + 2) % 3] for k in range(3)]
    )
    ej = np.concatenate(
        [t[:, (k + 2) % 3] for k in range(3)] + [t[:, (k + 1) % 3] for k in range(3)]
    )
    w = np.concatenate([wc[:, k] for k in range(3)] * 2)
    if energy == "spokes":
        # merge the copies of i -> j (one per triangle containing the edge): weight w_ij
        key, inv = np.unique(ei * n + ej, return_inverse=True)
        w = np.bincount(inv.ravel(), weights=w, minlength=len(key))
        ei, ej = key // n, key % n
        cell, n_cells = ei, n  # cell of directed edge i -> j: vertex i
    else:
        cell, n_cells = np.tile(np.arange(len(t)), 6), len(t)
        # each undirected triangle edge once (the energy counts it once per triangle)
        half = 3 * len(t)
        ei, ej, w, cell = ei[:half], ej[:half], w[:half], cell[:half]
    Lf = L[free][:, free]
    solve = _factorise(Lf) if len(free) else None
    return ArapData(
        rest=v,
        triangles=t,
        constrained=c,
        pinned=pinned_a,
        free=free,
        energy=energy,
        L=L,
        seconds=time.perf_counter() - t0,
        _ei=ei,
        _ej=ej,
        _w=w,
        _cell=cell,
        _n_cells=n_cells,
        _solve=solve,
        _L_fk=L[free][:, known].tocsr(),
    )


def _local_step(data: ArapData, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Best rotation per cell: ``(cos, sin, energy)`` (energy at these rotations)."""
    p = data.rest
    e = p[data._ei] - p[data._ej]
    d = x[data._ei] - x[data._ej]
    w = data._w
    n = data._n_cells
    # S = sum w e d^T; angle = atan2(S12 - S21, S11 + S22)
    tr = np.bincount(data._cell, weights=w * (e[:, 0] * d[:, 0] + e[:, 1] * d[:, 1]), minlength=n)
    sk = np.bincount(data._cell, weights=w * (e[:, 0] * d[:, 1] - e[:, 1] * d[:, 0]), minlength=n)
    theta = np.arctan2(sk, tr)
    cs, sn = np.cos(theta), np.sin(theta)
    c, s = cs[data._cell], sn[data._cell]
    re = np.c_[c * e[:, 0] - s * e[:, 1], s * e[:, 0] + c * e[:, 1]]
    energy = float(np.sum(w * np.sum((d - re) ** 2, axis=1)))
    return cs, sn, energy


def _rhs(data: ArapData, cs: np.ndarray, sn: np.ndarray) -> np.ndarray:
    """``b`` of the global step ``L x = b`` for the given rotations."""
    p = data.rest
    e = p[data._ei] - p[data._ej]
    w = data._w
    n = len(p)
    if data.energy == "spokes":
        # b_i = sum_j w_ij / 2 (R_i + R_j) e_ij (each directed edge once)
        c = 0.5 * (cs[data._ei] + cs[data._ej])
        s = 0.5 * (sn[data._ei] + sn[data._ej])
        re = np.c_[c * e[:, 0] - s * e[:, 1], s * e[:, 0] + c * e[:, 1]]
        bx = np.bincount(data._ei, weights=w * re[:, 0], minlength=n)
        by = np.bincount(data._ei, weights=w * re[:, 1], minlength=n)
    else:
        c, s = cs[data._cell], sn[data._cell]
        re = np.c_[c * e[:, 0] - s * e[:, 1], s * e[:, 0] + c * e[:, 1]]
        bx = np.bincount(data._ei, weights=w * re[:, 0], minlength=n)
        bx -= np.bincount(data._ej, weights=w * re[:, 0], minlength=n)
        by = np.bincount(data._ei, weights=w * re[:, 1], minlength=n)
        by -= np.bincount(data._ej, weights=w * re[:, 1], minlength=n)
    return np.c_[bx, by]


def _global_step(data: ArapData, b: np.ndarray, xk: np.ndarray) -> np.ndarray:
    """Solve for the free vertices with the known ones ``xk`` (``(k + g, 2)``)."""
    x = np.empty_like(data.rest)
    x[data.known] = xk
    if data._solve is not None:
        x[data.free] = data._solve(np.ascontiguousarray(b[data.free] - data._L_fk @ xk))
    return x


def arap_energy(data: ArapData, x: Any) -> float:
    """``min_R E(x, R)``: the ARAP energy of positions ``x`` (``(V, 2)``) with the best
    rotations (sketch units squared; 0 exactly for rigid motions of the rest pose)."""
    x = np.asarray(x, dtype=np.float64)
    if x.shape != data.rest.shape:
        raise SketchError(f"positions: expected shape {data.rest.shape}, got {x.shape}")
    return _local_step(data, x)[2]


def _rigid_fit(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Best rotation ``R`` and translation ``t`` with ``dst ~ R src + t``."""
    if len(src) == 1:
        return np.eye(2), dst[0] - src[0]
    a = src - src.mean(0)
    b = dst - dst.mean(0)
    th = math.atan2(float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])), float(np.sum(a * b)))
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    return R, dst.mean(0) - R @ src.mean(0)


def arap_solve(
    data: ArapData,
    positions: Any,
    iterations: int = 20,
    *,
    initial: Any = "harmonic",
    tol: float = 0.0,
    return_energies: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """ARAP deformation with the constrained vertices at ``positions``.

    Parameters
    ----------
    data : ArapData
        From :func:`arap_precompute`.
    positions : (k, 2) array
        Targets of ``data.constrained``, in that order; met exactly.
    iterations : int, default 20
        Local-global iterations.
    initial : {"harmonic", "rigid", "rest"} or (V, 2) array
        Starting positions: ``"harmonic"`` (the rest pose plus the harmonic extension of
        the constraint displacements, same factorisation), ``"rigid"`` (the best rigid
        motion of the constrained vertices applied to the whole mesh; exact when the
        constraints move rigidly), ``"rest"``, or given positions (e.g. the previous
        frame). The constrained vertices are set to ``positions`` in any case.
    tol : float, default 0
        Stop early when the energy drops by less than ``tol`` times its value.
    return_energies : bool
        Also return the energies ``min_R E`` of the starting positions and after each
        iteration (non-increasing).

    Returns
    -------
    (V, 2) float64 array, or ``(positions, energies)``
    """
    x_c = np.asarray(positions, dtype=np.float64)
    k = len(data.constrained)
    if x_c.shape != (k, 2):
        raise SketchError(f"positions: expected shape ({k}, 2), got {x_c.shape}")
    if not np.all(np.isfinite(x_c)):
        raise SketchError("positions: contains NaN or infinite coordinates")
    if not isinstance(iterations, (int, np.integer)) or iterations < 0:
        raise SketchError(f"iterations: expected an integer >= 0, got {iterations!r}")
    p = data.rest
    xk = np.concatenate([x_c, p[data.pinned]])
    if isinstance(initial, str):
        if initial == "rest":
            x = p.copy()
        elif initial == "rigid":
            R, tr = _rigid_fit(p[data.constrained], x_c) if k else (np.eye(2), np.zeros(2))
            x = p @ R.T + tr
        elif initial == "harmonic":
            x = _global_step(data, data.L @ p, xk)  # L x = L p: p + harmonic displacement
        else:
            raise SketchError(
                f"initial must be 'harmonic', 'rigid', 'rest' or an array, got {initial!r}"
            )
    else:
        x = np.array(initial, dtype=np.float64)
        if x.shape != p.shape:
            raise SketchError(f"initial: expected shape {p.shape}, got {x.shape}")
    x[data.known] = xk
    cs, sn, e = _local_step(data, x)
    energies = [e]
    for _ in range(int(iterations)):
        x = _global_step(data, _rhs(data, cs, sn), xk)
        cs, sn, e = _local_step(data, x)
        energies.append(e)
        if tol > 0 and energies[-2] - e <= tol * max(energies[-2], 1e-300):
            break
    if return_energies:
        return x, np.asarray(energies)
    return x


# --------------------------------------------------------------------------------------
# Deforming a sketch
# --------------------------------------------------------------------------------------


@dataclass
class DeformResult:
    """Result of :func:`deform_sketch`.

    Attributes
    ----------
    strokes : list of (n_i, 2) float64 arrays
        The deformed stroke samples (read off the deformed mesh).
    rest_strokes : list of (n_i, 2) float64 arrays
        The strokes the mesh was built on (``shape.strokes``).
    vertices : (V, 2) float64 array
        Deformed mesh vertices.
    mesh : SketchMesh
        The rest mesh.
    handle_vertices, fixed_vertices : int64 arrays
        The snapped constraint vertices (all vertices of the regions with ``radius``).
    targets : (h, 2) float64 array
        Handle targets (the ``to`` points).
    handle_from : (h, 2) float64 array
        The ``from`` points.
    handle_nearest : (h,) int64 array
        The mesh vertex nearest to each ``from`` point.
    energies : (iterations + 1,) float64 array
    seconds : dict of str to float
        ``"mesh"``, ``"precompute"``, ``"solve"``.
    """

    strokes: list[np.ndarray]
    rest_strokes: list[np.ndarray]
    vertices: np.ndarray
    mesh: SketchMesh
    handle_vertices: np.ndarray
    fixed_vertices: np.ndarray
    targets: np.ndarray
    handle_from: np.ndarray
    handle_nearest: np.ndarray
    energies: np.ndarray
    alpha: float = float("nan")
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def shape(self) -> SketchShape:
        """The deformed sketch shape: the mesh boundary loops moved, and the deformed
        strokes (for :meth:`SketchShape.to_svg` and friends)."""
        contours = []
        for lp in self.mesh.boundary_loops:
            rest = Contour("exterior", self.mesh.vertices[lp])
            kind = "exterior" if rest.signed_area > 0 else "interior"
            contours.append(Contour(kind, self.vertices[lp]))
        return SketchShape(alpha=self.alpha, contours=contours, strokes=list(self.strokes))


def _points(obj: Any, what: str) -> np.ndarray:
    try:
        a = np.asarray(obj, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise SketchError(f"{what}: expected a list of [x, y] points ({e})") from None
    if a.size == 0:
        return np.zeros((0, 2))
    if a.ndim != 2 or a.shape[1] != 2:
        raise SketchError(f"{what}: expected a list of [x, y] points, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise SketchError(f"{what}: contains NaN or infinite coordinates")
    return a


def deform_sketch(
    shape: SketchShape,
    handles: Any,
    fixed: Any = (),
    *,
    fill_holes: bool = False,
    iterations: int = 30,
    energy: str = "spokes",
    initial: Any = "harmonic",
    radius: float | None = None,
    mesh: SketchMesh | None = None,
    mesh_kw: dict | None = None,
) -> DeformResult:
    """Deform a sketch with ARAP on its triangulated shape (paper Fig. 22).

    Parameters
    ----------
    shape : SketchShape
        With its strokes (every sample is a mesh vertex, so the deformed strokes are read
        off the deformed mesh).
    handles : sequence of ((x, y), (x, y)) pairs, or (h, 2, 2) array
        ``(from, to)``: the mesh vertex nearest to ``from`` moves to ``to``.
    fixed : (m, 2) points
        Mesh vertices (nearest to each point) that stay in place.
    fill_holes : bool
        ``False``: the full shape (holes stay holes, parts separated by a hole deform
        independently); ``True``: the outer boundary only, the shape rebuilt from the
        exterior contours (the sketch as one solid per component).
    iterations : int
    energy : {"spokes", "elements"}
    initial : see :func:`arap_solve`
    radius : float, optional
        Region constraints: every mesh vertex within ``radius`` (sketch units) of a
        handle's ``from`` point moves with it (translated by ``to - from``), every vertex
        within ``radius`` of a fixed point stays. Default: only the nearest vertex, which
        then goes exactly to ``to``. Single-vertex constraints on the thin strips around
        isolated strokes pull spikes (a strip has almost no area, hence almost no ARAP
        energy); regions of a few samples' size avoid that.
    mesh : SketchMesh, optional
        A mesh of ``shape`` (of the filled shape with ``fill_holes``) to reuse.
    mesh_kw : dict, optional
        Options of :func:`~alphacontours.mesh.triangulate_shape`.

    Returns
    -------
    DeformResult

    Raises
    ------
    SketchError
        No handles, a shape without strokes, two constraints on one vertex with
        different targets.
    """
    if not isinstance(shape, SketchShape):
        raise SketchError(f"deform_sketch: expected a SketchShape, got {type(shape).__name__}")
    if not shape.strokes:
        raise SketchError("deform_sketch: the shape has no strokes to deform")
    h = np.asarray(handles, dtype=np.float64) if len(handles) else np.zeros((0, 2, 2))
    if h.ndim != 3 or h.shape[1:] != (2, 2) or not np.all(np.isfinite(h)):
        raise SketchError(
            f"handles: expected (from, to) pairs of points, shape (h, 2, 2), got {h.shape}"
        )
    if len(h) == 0:
        raise SketchError("deform_sketch: at least one handle is needed")
    f = _points(fixed, "fixed")
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    if mesh is None:
        target = shape
        if fill_holes:
            target = shape_from_polygons(
                [c.points for c in shape.exteriors], strokes=shape.strokes, alpha=shape.alpha
            )
        mesh = target.triangulate(**(mesh_kw or {}))
    timings["mesh"] = time.perf_counter() - t0
    from scipy.spatial import cKDTree

    tree = cKDTree(mesh.vertices)

    def snap(points: np.ndarray) -> list[np.ndarray]:
        """The vertices of each point: the nearest one, plus all within ``radius``."""
        if len(points) == 0:
            return []
        near = tree.query(points)[1]
        if not radius:
            return [np.array([i], dtype=np.int64) for i in near]
        balls = tree.query_ball_point(points, float(radius))
        return [
            np.union1d([i], np.asarray(b, dtype=np.int64)).astype(np.int64)
            for i, b in zip(near, balls)
        ]

    h_sets, f_sets = snap(h[:, 0]), snap(f)
    hv = np.concatenate(h_sets) if h_sets else np.zeros(0, dtype=np.int64)
    fv = np.concatenate(f_sets) if f_sets else np.zeros(0, dtype=np.int64)
    verts = np.concatenate([hv, fv])
    # a handle region moves by the handle's translation, a fixed region stays
    shift = (
        np.concatenate(
            [np.repeat(h[:, 1] - h[:, 0], [len(s) for s in h_sets], axis=0), np.zeros((len(fv), 2))]
        )
        if len(h_sets)
        else np.zeros((len(fv), 2))
    )
    if not radius:  # single vertices: the handle vertex goes exactly to "to"
        shift[: len(hv)] = h[:, 1] - mesh.vertices[hv]
    targets = mesh.vertices[verts] + shift
    uniq, first, inv = np.unique(verts, return_index=True, return_inverse=True)
    inv = inv.ravel()
    for j in range(len(uniq)):
        tj = targets[inv == j]
        if not np.all(tj == tj[0]):
            raise SketchError(
                f"two constraints snap to mesh vertex {int(uniq[j])} at "
                f"{mesh.vertices[uniq[j]].tolist()} with different targets {tj.tolist()}"
            )
    t0 = time.perf_counter()
    data = arap_precompute(mesh, uniq, energy=energy)
    timings["precompute"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    x, energies = arap_solve(
        data, targets[first], iterations, initial=initial, return_energies=True
    )
    timings["solve"] = time.perf_counter() - t0
    return DeformResult(
        strokes=[x[np.asarray(ids)] for ids in mesh.stroke_vertices],
        rest_strokes=[np.asarray(s, dtype=np.float64) for s in shape.strokes],
        vertices=x,
        mesh=mesh,
        handle_vertices=hv,
        fixed_vertices=fv,
        targets=h[:, 1].copy(),
        handle_from=h[:, 0].copy(),
        handle_nearest=tree.query(h[:, 0])[1].astype(np.int64),
        energies=energies,
        alpha=float(shape.alpha),
        seconds=timings,
    )


def read_handles(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray, float | None]:
    """Read a handles file: ``(handles (h, 2, 2), fixed (m, 2), radius or None)``.

    Format (JSON, sketch coordinates)::

        {"fixed": [[x, y], ...],
         "handles": [{"from": [x, y], "to": [x, y]}, ...]}

    ``"fixed"`` is optional; a handle may also be written ``[[x0, y0], [x1, y1]]``; an
    optional top-level ``"radius"`` (sketch units) is returned as the third item.
    """
    name = os.fspath(path)
    try:
        with open(name, encoding="utf-8") as fh:
            doc = json.load(fh)
    except FileNotFoundError:
        raise SketchError(f"{name}: no such file") from None
    except (OSError, ValueError) as e:
        raise SketchError(f"{name}: not a JSON file ({e})") from None
    if not isinstance(doc, dict) or "handles" not in doc:
        raise SketchError(
            f'{name}: expected {{"handles": [{{"from": [x, y], "to": [x, y]}}, ...], '
            '"fixed": [[x, y], ...]}'
        )
    pairs = []
    for i, hd in enumerate(doc["handles"]):
        if isinstance(hd, dict):
            if "from" not in hd or "to" not in hd:
                raise SketchError(f'{name}: handles[{i}] needs "from" and "to"')
            pairs.append([hd["from"], hd["to"]])
        else:
            pairs.append(hd)
    try:
        h = np.asarray(pairs, dtype=np.float64).reshape(-1, 2, 2) if pairs else np.zeros((0, 2, 2))
    except (TypeError, ValueError) as e:
        raise SketchError(f"{name}: handles must be pairs of [x, y] points ({e})") from None
    if not np.all(np.isfinite(h)):
        raise SketchError(f"{name}: handles contain NaN or infinite coordinates")
    f = _points(doc.get("fixed", []), f"{name}: fixed")
    radius = doc.get("radius")
    if radius is not None:
        try:
            radius = float(radius)
        except (TypeError, ValueError):
            radius = float("nan")
        if not (math.isfinite(radius) and radius >= 0):
            raise SketchError(f"{name}: radius must be a number >= 0, got {doc['radius']!r}")
    return h, f, radius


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
