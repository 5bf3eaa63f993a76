"""As-Rigid-As-Possible deformation of a triangulated sketch shape (Sorkine and Alexa
2007; paper Sec. 7, Fig. 22).

Energy
------
With rest positions ``p``, deformed positions ``x`` and one rotation per cell,

* ``energy="spokes"`` (Sorkine and Alexa's cells: the one-ring of every vertex)::

      E(x, R) = sum_i sum_{j in N(i)} w_ij |(x_i - x_j) - R_i (p_i - p_j)|^2,

  ``w_ij = -L_ij`` the off-diagonal of the operators' default Laplacian
  (:func:`~alphacontours.operators.laplacian`: intrinsic Delaunay, mollified, necks
  widened; every ``w_ij >= 0``, so ``E >= 0`` term by term) or, with
  ``laplacian="cotan"``, of the cotangent Laplacian (``(cot a_ij + cot b_ij) / 2``,
  negative on obtuse pairs);
* ``energy="elements"`` (one rotation per triangle, as in 2D ARAP parameterisation)::

      E(x, R) = sum_f area_f |J_f - R_f|_F^2,

  ``J_f`` the Jacobian of the piecewise-linear map on triangle ``f``; its Hessian in
  ``x`` is the cotangent Laplacian.

Local-global solver
-------------------
*Local step*: every cell's best rotation for fixed ``x``, in closed form: with the 2x2
covariance ``S = sum w e e'^T`` (``e = p_i - p_j``, ``e' = x_i - x_j``; for elements
``S = J_f^T``) the rotation maximising ``tr(R S)`` is the rotation by ``atan2(S_12 -
S_21, S_11 + S_22)``, the same as ``V U^T`` from the SVD ``S = U Sigma V^T`` with the
reflection fix (det = +1). *Global step*: for fixed rotations ``E`` is quadratic in
``x`` with matrix ``L`` (the Laplacian of the weights); the constrained vertices are
eliminated (``x_c`` given) and the free ones solve ``L_ff x_f = b_f - L_fc x_c``, with
``L_ff`` factorised once in :func:`arap_precompute` ("factor once, solve many times").
Each step minimises exactly over its block, so ``E(x_k) = min_R E(x_k, R)`` never
increases; constraints hold exactly.

Pieces without a handle
-----------------------
A connected piece without constrained vertices (a dot, a detached stroke, an eye) has
no determined position. It is not solved for: it is kept rigid and moved with the
rigid motion that best fits the deformation of the solved vertices nearest to it, so
it follows the drawing around it (:attr:`ArapData.floating`,
:attr:`DeformResult.floating_pieces`).

Sub-resolution vertices and convergence (issue 12)
--------------------------------------------------
The vertices closer than the resolution width (4e-5 of the diagonal) to the resolved
geometry are slaved to it (:mod:`alphacontours.arap_reduce`): ``x = P y + o``, the
global step minimises over the affine space through the current iterate (``P^T L P``
factorised once), the offsets are turned into the current frames when that does not
raise the energy. Without it, the thin triangles those vertices span flipped (their
relative positions cost ``~eps^2``). ``accelerate`` adds Anderson acceleration with an
energy safeguard. Both keep every step non-increasing.

Why the energy rose before (issue 12)
-------------------------------------
With the plain cotangent Laplacian of the default meshes, pieces joined to the handles
only through the manifold fix's 2e-5-wide strips make ``L_ff`` nearly singular (the
strips' weights are ~1e-3 of the others, the largest diagonal entries 1e6 to 5e8 times
the median): the global step's solve lost the digits that the small energy changes
live in, and the "exact" minimisation was not. The default weights (mollified intrinsic
Laplacian, widened necks) bound the diagonal ratio below 1e3 and give such pieces a
real link.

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
from .arap_reduce import Reduction, orient_slaves, subresolution_reduction
from .errors import SketchError
from .mesh import SketchMesh
from .pieces import select_pieces
from .shape import Contour, SketchShape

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
    floating : list of int64 arrays
        The vertices of each connected piece without a constrained vertex. They are not
        solved for: :func:`arap_solve` moves each such piece rigidly with the part of the
        deformed mesh nearest to it (a dot, a detached stroke follows the drawing around
        it).
    free : int64 array
        The unknowns: the vertices of the constrained pieces that are not constrained.
    energy : {"spokes", "elements"}
    L : scipy.sparse.csr_matrix
        The matrix of the global step (the Hessian of the energy / 2).
    laplacian : {"intrinsic", "cotan"}
        The weights of the spokes energy (elements: always the cotangent Laplacian, the
        exact Hessian of ``sum area |J - R|^2``).
    seconds : float
        Precomputation time.
    """

    rest: np.ndarray
    triangles: np.ndarray
    constrained: np.ndarray
    floating: list[np.ndarray]
    free: np.ndarray
    energy: str
    L: sp.csr_matrix
    laplacian: str
    seconds: float
    # spokes: directed edges (i, j) with weights; elements: gradients and areas
    _ei: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _ej: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _w: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _grad: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _area: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _solve: Any = field(repr=False, default=None)
    _L_fk: sp.csr_matrix = field(repr=False, default=None)  # type: ignore[assignment]
    #: sub-resolution vertices slaved to the resolved ones (None: every vertex solved)
    reduction: Reduction | None = field(repr=False, default=None)
    # reduced solve: indices into reduction.masters of the free / constrained masters,
    # and the vertices of the solved pieces
    _free_r: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _known_r: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _solved: np.ndarray = field(repr=False, default=None)  # type: ignore[assignment]
    _P_solved: sp.csr_matrix = field(repr=False, default=None)  # type: ignore[assignment]

    @property
    def known(self) -> np.ndarray:
        """The eliminated unknowns (the constrained vertices)."""
        return self.constrained


def _gradients(v: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(grad (F, 3, 2), area (F,))``: the gradient of each corner's hat function on
    its triangle (``perp(opposite edge) / (2 area)``) and the triangle areas."""
    p0, p1, p2 = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    e1, e2 = p1 - p0, p2 - p0
    a2 = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    if np.any(a2 <= 0):
        raise SketchError(
            "ARAP needs counter-clockwise, non-degenerate triangles "
            f"({int(np.sum(a2 <= 0))} with non-positive signed area)"
        )
    grad = np.empty((len(t), 3, 2))
    for k, (i, j) in enumerate(((p1, p2), (p2, p0), (p0, p1))):
        d = j - i  # the edge opposite corner k, counter-clockwise
        grad[:, k, 0] = -d[:, 1] / a2
        grad[:, k, 1] = d[:, 0] / a2
    return grad, 0.5 * a2


def arap_precompute(
    mesh: Any,
    constrained_vertices: Any,
    *,
    energy: str = "spokes",
    laplacian: str = "intrinsic",
    resolution: float | None = None,
) -> ArapData:
    """Precompute ARAP for a mesh and its constrained vertices.

    Parameters
    ----------
    mesh : SketchMesh (or any object with ``vertices`` (V, 2) and CCW ``triangles``)
    constrained_vertices : sequence of int
        Distinct vertex indices whose positions :func:`arap_solve` will prescribe
        (handles and fixed vertices alike).
    energy : {"spokes", "elements"}
        Rotation per vertex one-ring (Sorkine and Alexa 2007) or per triangle.
    laplacian : {"intrinsic", "cotan"}
        Weights of the spokes energy: the default Laplacian of the operators
        (:func:`~alphacontours.operators.laplacian`: non-negative weights, necks widened,
        well conditioned) or the plain cotangent weights (negative on obtuse triangles).
    resolution : float, optional
        Resolution width, sketch units: the vertices within it of the resolved geometry
        (clusters joined by shorter edges, strip vertices along stroke edges) are
        slaved to it instead of solved for (:mod:`alphacontours.arap_reduce`). Default
        :data:`~alphacontours.necks.NECK_WIDTH` times the bounding-box diagonal; ``0``:
        every vertex is an unknown (the plain discretisation).

    Returns
    -------
    ArapData
        With ``L_ff`` (``P^T L P`` restricted to the free resolved vertices)
        factorised.
    """
    from .operators import LAPLACIAN_KINDS, cotan_laplacian, laplacian_matrix

    t0 = time.perf_counter()
    if energy not in _ENERGIES:
        raise SketchError(f"energy must be one of {_ENERGIES}, got {energy!r}")
    if laplacian not in LAPLACIAN_KINDS:
        raise SketchError(f"laplacian must be one of {LAPLACIAN_KINDS}, got {laplacian!r}")
    v, t = _mesh_arrays(mesh)
    grad, area = _gradients(v, t)
    n = len(v)
    c = np.asarray(constrained_vertices, dtype=np.int64).ravel()
    if c.size and (c.min() < 0 or c.max() >= n):
        raise SketchError(f"constrained vertices must be in [0, {n}), got {c.min()}..{c.max()}")
    if len(np.unique(c)) != len(c):
        raise SketchError("constrained vertices must be distinct")
    if energy == "spokes":
        L = laplacian_matrix(mesh, laplacian)
        C = L.tocoo()
        off = C.row != C.col
        ei, ej, w = C.row[off].astype(np.int64), C.col[off].astype(np.int64), -C.data[off]
    else:
        L = cotan_laplacian(mesh)
        ei = ej = w = None
    if resolution is not None and not (math.isfinite(resolution) and resolution >= 0):
        raise SketchError(f"resolution must be a finite number >= 0, got {resolution!r}")
    L = sp.csr_matrix(L)
    red = None if resolution == 0 else subresolution_reduction(mesh, c, resolution)
    if red is None:
        n_comp, comp = _components(L)
        has = np.zeros(n_comp, dtype=bool)
        has[comp[c]] = True
        floating = [np.flatnonzero(comp == k) for k in np.flatnonzero(~has)]
        is_c = np.zeros(n, dtype=bool)
        is_c[c] = True
        free = np.flatnonzero(~is_c & has[comp])
        Lf = L[free][:, free]
        solve = _factorise(Lf) if len(free) else None
        extra: dict[str, Any] = {"_L_fk": L[free][:, c].tocsr()}
    else:
        P = red.P
        Lr = sp.csr_matrix(P.T @ L @ P)
        midx = np.full(n, -1, dtype=np.int64)
        midx[red.masters] = np.arange(len(red.masters))
        known_r = midx[c]
        n_comp, comp_r = _components(Lr)
        has = np.zeros(n_comp, dtype=bool)
        has[comp_r[known_r]] = True
        comp = comp_r[P.indices[P.indptr[:-1]]]  # a vertex's piece: its first master's
        floating = [np.flatnonzero(comp == k) for k in np.flatnonzero(~has)]
        is_kr = np.zeros(len(red.masters), dtype=bool)
        is_kr[known_r] = True
        free_r = np.flatnonzero(~is_kr & has[comp_r])
        free = red.masters[free_r]
        solve = _factorise(Lr[free_r][:, free_r]) if len(free_r) else None
        extra = {
            "_L_fk": Lr[free_r][:, known_r].tocsr(),
            "reduction": red,
            "_free_r": free_r,
            "_known_r": known_r,
            "_solved": has[comp],
            "_P_solved": P[has[comp]].tocsr(),
        }
    return ArapData(
        rest=v,
        triangles=t,
        constrained=c,
        floating=floating,
        free=free,
        energy=energy,
        L=L,
        laplacian=laplacian if energy == "spokes" else "cotan",
        seconds=time.perf_counter() - t0,
        _ei=ei,
        _ej=ej,
        _w=w,
        _grad=grad,
        _area=area,
        _solve=solve,
        **extra,
    )


def _jacobians(data: ArapData, x: np.ndarray) -> np.ndarray:
    """``(F, 2, 2)``: the Jacobian of the piecewise-linear map ``rest -> x`` per triangle."""
    xt = x[data.triangles]  # (F, 3, 2)
    return np.einsum("fka,fkb->fab", xt, data._grad)


def _local_step(data: ArapData, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Best rotation per cell: ``(cos, sin, energy)`` (energy at these rotations)."""
    if data.energy == "elements":
        J = _jacobians(data, x)
        theta = np.arctan2(J[:, 1, 0] - J[:, 0, 1], J[:, 0, 0] + J[:, 1, 1])
        cs, sn = np.cos(theta), np.sin(theta)
        R = np.stack([np.stack([cs, -sn], -1), np.stack([sn, cs], -1)], axis=1)
        energy = float(np.sum(data._area * np.sum((J - R) ** 2, axis=(1, 2))))
        return cs, sn, energy
    p = data.rest
    e = p[data._ei] - p[data._ej]
    d = x[data._ei] - x[data._ej]
    w = data._w
    n = len(p)
    # S = sum w e d^T; angle = atan2(S12 - S21, S11 + S22)
    tr = np.bincount(data._ei, weights=w * (e[:, 0] * d[:, 0] + e[:, 1] * d[:, 1]), minlength=n)
    sk = np.bincount(data._ei, weights=w * (e[:, 0] * d[:, 1] - e[:, 1] * d[:, 0]), minlength=n)
    theta = np.arctan2(sk, tr)
    cs, sn = np.cos(theta), np.sin(theta)
    c, s = cs[data._ei], sn[data._ei]
    re = np.c_[c * e[:, 0] - s * e[:, 1], s * e[:, 0] + c * e[:, 1]]
    energy = float(np.sum(w * np.sum((d - re) ** 2, axis=1)))
    return cs, sn, energy


def _rhs(data: ArapData, cs: np.ndarray, sn: np.ndarray) -> np.ndarray:
    """``b`` of the global step ``L x = b`` for the given rotations."""
    p = data.rest
    n = len(p)
    if data.energy == "spokes":
        # b_i = sum_j w_ij / 2 (R_i + R_j) e_ij (each directed edge once)
        e = p[data._ei] - p[data._ej]
        w = data._w
        c = 0.5 * (cs[data._ei] + cs[data._ej])
        s = 0.5 * (sn[data._ei] + sn[data._ej])
        re = np.c_[c * e[:, 0] - s * e[:, 1], s * e[:, 0] + c * e[:, 1]]
        bx = np.bincount(data._ei, weights=w * re[:, 0], minlength=n)
        by = np.bincount(data._ei, weights=w * re[:, 1], minlength=n)
        return np.c_[bx, by]
    # b_k = sum_f area_f R_f grad_k^f
    g = data._grad  # (F, 3, 2)
    rg = (
        np.stack(
            [
                cs[:, None] * g[..., 0] - sn[:, None] * g[..., 1],
                sn[:, None] * g[..., 0] + cs[:, None] * g[..., 1],
            ],
            axis=-1,
        )
        * data._area[:, None, None]
    )
    t = data.triangles.ravel()
    return np.c_[
        np.bincount(t, weights=rg[..., 0].ravel(), minlength=n),
        np.bincount(t, weights=rg[..., 1].ravel(), minlength=n),
    ]


def _global_step(data: ArapData, b: np.ndarray, xk: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """Solve for the free vertices with the known ones ``xk``; the others (floating
    pieces) keep their positions in ``x0``. With a reduction, the unknowns are the free
    resolved vertices and ``x = P y + offsets`` on the solved pieces."""
    x = np.array(x0, dtype=np.float64)
    red = data.reduction
    if red is None:
        x[data.known] = xk
        if data._solve is not None:
            x[data.free] = data._solve(np.ascontiguousarray(b[data.free] - data._L_fk @ xk))
        return x
    # the affine space through x0: x = P y + off, the slaves' offsets those of x0
    y = x[red.masters]
    off = x - red.P @ y
    y[data._known_r] = xk
    if data._solve is not None:
        f = data._free_r
        rhs = (red.P.T @ (b - data.L @ off))[f] - data._L_fk @ xk
        y[f] = data._solve(np.ascontiguousarray(rhs))
    return _project(data, x, y, off)


def _project(
    data: ArapData, x: np.ndarray, y: np.ndarray, off: np.ndarray | None = None
) -> np.ndarray:
    """``x`` with the solved pieces at ``P y + off`` (default: the rest offsets)."""
    red = data.reduction
    assert red is not None
    s = data._solved
    off = red.offsets if off is None else off
    if s.all():
        return red.P @ y + off
    x = np.array(x, dtype=np.float64)
    x[s] = (data._P_solved @ y) + off[s]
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
    accelerate: int = 0,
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
        frame). The constrained vertices are set to ``positions`` in any case; the
        floating pieces (``data.floating``) start at rest and are placed at the end.
    tol : float, default 0
        Stop early when the energy drops by less than ``tol`` times its value.
    return_energies : bool
        Also return the energies ``min_R E`` of the starting positions and after each
        iteration (non-increasing).
    accelerate : int, default 0
        Anderson acceleration of the local-global map with this many previous steps
        (0: plain local-global). An extrapolated iterate is kept only when its energy
        does not exceed the last one; otherwise the plain step is taken and the history
        restarts, so the energies stay non-increasing (Peng et al. 2018).

    Returns
    -------
    (V, 2) float64 array, or ``(positions, energies)``
        The floating pieces moved rigidly with the deformed vertices nearest to them
        (their ARAP energy stays 0, so the energies are those of the solved pieces).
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
    xk = x_c
    if isinstance(initial, str):
        if initial == "rest":
            x = p.copy()
        elif initial == "rigid":
            R, tr = _rigid_fit(p[data.constrained], x_c) if k else (np.eye(2), np.zeros(2))
            x = p @ R.T + tr
        elif initial == "harmonic":
            x = _global_step(data, data.L @ p, xk, p)  # L x = L p: p + harmonic displacement
        else:
            raise SketchError(
                f"initial must be 'harmonic', 'rigid', 'rest' or an array, got {initial!r}"
            )
    else:
        x = np.array(initial, dtype=np.float64)
        if x.shape != p.shape:
            raise SketchError(f"initial: expected shape {p.shape}, got {x.shape}")
    x[data.known] = xk
    for piece in data.floating:  # kept rigid (at rest) while the others are solved
        x[piece] = p[piece]
    if data.reduction is not None:  # start in the reduced space (E then never rises)
        x = _project(data, x, x[data.reduction.masters])
    cs, sn, e = _local_step(data, x)
    energies = [e]
    if not isinstance(accelerate, (int, np.integer)) or accelerate < 0:
        raise SketchError(f"accelerate: expected an integer >= 0, got {accelerate!r}")
    solved = np.ones(len(p), dtype=bool)
    for piece in data.floating:
        solved[piece] = False
    d_g: list[np.ndarray] = []
    d_f: list[np.ndarray] = []
    last: tuple[np.ndarray, np.ndarray] | None = None
    for _ in range(int(iterations)):
        if data.reduction is not None:
            # turn the slaves' offsets into the current frames when that does not
            # raise the energy (the global step then works in the space through x)
            xo = orient_slaves(data.reduction, p, data.triangles, x)
            cand = _local_step(data, xo)
            if cand[2] <= e:
                x, (cs, sn, e) = xo, cand
        g = _global_step(data, _rhs(data, cs, sn), xk, x)
        step = None
        if accelerate:
            gv, fv = g[solved].ravel(), (g - x)[solved].ravel()
            if last is not None:
                d_g.append(gv - last[0])
                d_f.append(fv - last[1])
                del d_g[:-accelerate], d_f[:-accelerate]
            last = (gv, fv)
            if d_f:
                gamma = np.linalg.lstsq(np.stack(d_f, axis=1), fv, rcond=None)[0]
                xa = g.copy()
                xa[solved] = (gv - np.stack(d_g, axis=1) @ gamma).reshape(-1, 2)
                cand = _local_step(data, xa)
                if np.isfinite(cand[2]) and cand[2] <= energies[-1]:
                    step = (xa, *cand)
                else:  # restart from the plain step
                    d_g.clear()
                    d_f.clear()
                    last = None
        if step is None:
            step = (g, *_local_step(data, g))
        x, cs, sn, e = step
        energies.append(e)
        if tol > 0 and energies[-2] - e <= tol * max(energies[-2], 1e-300):
            break
    if data.reduction is not None:
        x = orient_slaves(data.reduction, data.rest, data.triangles, x)
    x = _place_floating(data, x)
    if return_energies:
        return x, np.asarray(energies)
    return x


#: Vertices of the deformed pieces whose motion a floating piece follows.
_ANCHORS = 16


def _place_floating(data: ArapData, x: np.ndarray) -> np.ndarray:
    """Move every floating piece by the rigid motion that best fits the deformation of
    the ``_ANCHORS`` solved vertices nearest to it (its energy stays 0)."""
    if not data.floating:
        return x
    from scipy.spatial import cKDTree

    p = data.rest
    solved = np.ones(len(p), dtype=bool)
    for piece in data.floating:
        solved[piece] = False
    ids = np.flatnonzero(solved)
    if len(ids) == 0:
        return x
    tree = cKDTree(p[ids])
    x = x.copy()
    for piece in data.floating:
        d = tree.query(p[piece])[0]
        closest = p[piece[int(np.argmin(d))]]
        anchors = ids[np.atleast_1d(tree.query(closest, k=min(_ANCHORS, len(ids)))[1])]
        R, tr = _rigid_fit(p[anchors], x[anchors])
        x[piece] = p[piece] @ R.T + tr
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
        ARAP energy before the first and after every iteration (non-increasing).
    seconds : dict of str to float
        ``"mesh"``, ``"precompute"``, ``"solve"``.
    floating_pieces : int
        Connected pieces without a handle or fixed vertex, moved rigidly with the
        deformed part nearest to them (:func:`arap_solve`).
    carried_vertices : int
        Sub-resolution vertices (clusters closer than the resolution width, strip
        vertices along the strokes) slaved to the resolved ones in the solve
        (:mod:`alphacontours.arap_reduce`).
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
    floating_pieces: int = 0
    carried_vertices: int = 0

    @property
    def flipped(self) -> int:
        """Number of triangles whose orientation the deformation reversed (signed area
        <= 0 after; every rest triangle is counter-clockwise)."""
        t = self.mesh.triangles
        x = self.vertices
        e1, e2 = x[t[:, 1]] - x[t[:, 0]], x[t[:, 2]] - x[t[:, 0]]
        return int(np.sum(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] <= 0))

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
    iterations: int = 50,
    energy: str = "spokes",
    laplacian: str = "intrinsic",
    initial: Any = "harmonic",
    radius: float | None = None,
    mesh: SketchMesh | None = None,
    mesh_kw: dict | None = None,
    resolution: float | None = None,
    accelerate: int = 5,
) -> DeformResult:
    """Deform a sketch with ARAP on its triangulated shape (paper Fig. 22).

    Parameters
    ----------
    shape : SketchShape
        With its strokes (every sample is a mesh vertex, so the deformed strokes are read
        off the deformed mesh).
    handles : sequence of ((x, y), (x, y)) pairs, or (h, 2, 2) array
        ``(from, to)``: the mesh vertex nearest to ``from`` moves to ``to``. A ``from``
        point outside the sketch's bounding box (grown by alpha) is a
        :class:`SketchError`; one outside the shape and farther than alpha from it is
        moved with a :class:`~alphacontours.domain.SnapWarning`.
    fixed : (m, 2) points
        Mesh vertices (nearest to each point) that stay in place (the same rules).
    fill_holes : bool
        ``False``: the full shape (holes stay holes, parts separated by a hole deform
        independently); ``True``: the outer boundary only, the shape rebuilt from the
        exterior contours (the sketch as one solid per component).
    iterations : int
    energy : {"spokes", "elements"}
    laplacian : {"intrinsic", "cotan"}
        Weights of the spokes energy (:func:`arap_precompute`).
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
    resolution : float, optional
        Resolution width of :func:`arap_precompute` (sketch units; default 4e-5 of the
        diagonal; 0: every vertex solved for).
    accelerate : int, default 5
        Anderson acceleration of :func:`arap_solve` (0: plain local-global iterations).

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
        target = select_pieces(shape, fill_holes=True) if fill_holes else shape
        mesh = target.triangulate(**(mesh_kw or {}))
    timings["mesh"] = time.perf_counter() - t0
    from scipy.spatial import cKDTree

    from .domain import snap_to_nodes

    tree = cKDTree(mesh.vertices)
    v = mesh.vertices
    if math.isfinite(shape.alpha) and shape.alpha > 0:
        limit = float(shape.alpha)
    else:
        limit = 0.01 * float(np.hypot(*(v.max(axis=0) - v.min(axis=0))))

    def snap(points: np.ndarray, what: str) -> list[np.ndarray]:
        """The vertices of each point: the nearest one, plus all within ``radius``."""
        if len(points) == 0:
            return []
        near = snap_to_nodes(v, mesh.triangles, points, what, limit)[0]
        if not radius:
            return [np.array([i], dtype=np.int64) for i in near]
        balls = tree.query_ball_point(points, float(radius))
        return [
            np.union1d([i], np.asarray(b, dtype=np.int64)).astype(np.int64)
            for i, b in zip(near, balls)
        ]

    h_sets, f_sets = snap(h[:, 0], "handle"), snap(f, "fixed point")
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
    data = arap_precompute(mesh, uniq, energy=energy, laplacian=laplacian, resolution=resolution)
    timings["precompute"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    x, energies = arap_solve(
        data,
        targets[first],
        iterations,
        initial=initial,
        return_energies=True,
        accelerate=accelerate,
    )
    carried = data.reduction.n_slaves if data.reduction is not None else 0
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
        floating_pieces=len(data.floating),
        carried_vertices=carried,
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


def deform_figure(result: DeformResult, **kw: Any) -> Any:
    """See :func:`alphacontours.fields_plot.deform_figure`."""
    from .fields_plot import deform_figure as figure

    return figure(result, **kw)
