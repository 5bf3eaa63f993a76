"""The Steklov (Dirichlet-to-Neumann) operator of a sketch shape by boundary elements
(paper Sec. 5.2).

Discretisation
--------------
Constant elements on the oriented contours (all of them: exteriors and holes, every
component), collocation at the element midpoints. With the 2D fundamental solution
``G(x, y) = -(1 / 2 pi) log |x - y|`` (so that ``-Delta G = delta``; the paper's
``1 / (4 pi |x - y|)`` is the 3D kernel) and the outward normal ``n`` (the contours have
the shape on their left, so ``n`` is the tangent turned clockwise):

* single layer ``V[i, j] = int_{e_j} G(x_i, y) ds_y``,
* double layer ``K[i, j] = int_{e_j} dG/dn_y (x_i, y) ds_y``,

both integrated *exactly* for every pair (self, near and far): over a straight segment
``int log|x - y| ds`` has a closed form (``s/2 log(s^2 + h^2) - s + |h| atan(s/|h|)`` in
the segment's frame) and ``int dG/dn_y ds = -theta / (2 pi)``, ``theta`` the signed angle
the segment subtends at ``x``. No quadrature, so near-singular pairs (slivers, points close
to the boundary) are as accurate as far ones; ``K[i, i] = 0`` on a flat element.

Green's representation of a harmonic ``u`` gives, at an interior point,
``u(x) = [V du/dn](x) - [K u](x)``, and at a smooth boundary point
``u / 2 = V du/dn - K u``, hence the Dirichlet-to-Neumann map
``S = V^{-1} (I / 2 + K)``, ``du/dn = S u`` (outward derivative), ``S >= 0`` with the
constants (one per connected component) in its kernel.

Logarithmic capacity
--------------------
The log kernel makes ``V`` singular when the boundary's logarithmic capacity is 1 (the
unit circle is the classic case) and indefinite above. Every operator is therefore built
in a normalised frame: translated to the bounding-box centre and scaled by
``scale = 0.5 / bbox_diagonal``, so the diameter is at most 0.5 and the capacity at most
0.5 / sqrt(3) < 0.29, far from 1 (``V`` is then positive definite). Scaling multiplies
``S`` by ``1 / scale``; it is undone on the way out, so every returned quantity is in
sketch units (``S``, eigenvalues: 1 / sketch unit).

Near-touching boundaries
------------------------
Collocation with constant elements is accurate when elements are no longer than their
distance to the rest of the boundary. The manifold fix's slivers (two contour sides
2e-5 bbox apart, elements ~1e-2 bbox long) violate this badly: one element per contour
edge then gives a discrete operator with clearly negative eigenvalues (spurious modes).
:func:`steklov` therefore subdivides such elements by default (:func:`refine_elements`,
within an element budget), which restores positivity where the budget suffices;
:func:`steklov_eigenpairs` warns when the result is still not positive semi-definite
(an eigenvalue below ``-PSD_TOLERANCE = -1e-8`` times the largest diagonal entry of the
scaled energy form).

On alpha-contours shapes the budget does not suffice: almost every corpus sketch has
slivers and pinches needing more elements than an ``O(N^3)`` solve affords, and plain
:func:`steklov` is indefinite on most of them. The supported route for sketches is
:func:`sketch_steklov` (what ``alphacontours steklov`` runs): :func:`regularize_shape`
at ``0.05 alpha`` (removes the slivers, fills the pinches), :func:`coarsen_boundary` to
the budget, :func:`steklov`, and, while the operator is not positive semi-definite, the
regularization radius raised by half and the operator rebuilt. On all 59 ``.svg`` /
``.scap`` sketches of the shared corpus (3000 elements; ``python benches/steklov_corpus.py``)
this gives no NaN and no eigenvalue below ``-3e-12`` times the largest of the ``c + 10``
smallest (``c`` components; the negative ones are round-off of the zero modes); the
radius stays at 0.05 alpha on 41 sketches and is raised up to 0.38 alpha on the others
(``ring_SA_cluster``, 6 builds); the area changes by less than 5 % on 49 sketches, by up
to 13 % on drawings with many thin parts (``Kettle_simp``, 65 components sharing the
3000 elements) and by +12 % where the closing fills narrow gaps (``tu-berlin/81``)
(``tests/test_steklov_corpus.py``). :func:`fem_steklov_eigenpairs` (the
Dirichlet-to-Neumann map of the cotangent Laplacian) is the alternative that keeps the
shape exactly.

Cost
----
Assembly ``O(N^2)`` in Rust (:func:`layer_potentials`, ~0.6 s for N = 5000); the LU
factorisation and solve ``S = V^{-1} (I/2 + K)`` (LAPACK, in place, ``8 N^3 / 3`` flops)
and the Cholesky factorisation of the shifted energy form for the shift-invert Lanczos
eigen-solver (``N^3 / 3``) dominate: ``benches/operators_bench.py --only bem``.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from .errors import AlphaContoursError, SketchError
from .shape import SketchShape
from .steklov_elements import (
    BoundaryElements,
    boundary_elements,
    element_rings,
    layer_potentials,
    refine_elements,
)

__all__ = [
    "BoundaryElements",
    "SketchSteklov",
    "SteklovOperator",
    "boundary_elements",
    "boundary_interpolant",
    "coarsen_boundary",
    "element_rings",
    "fem_steklov_eigenpairs",
    "harmonic_extension",
    "layer_potentials",
    "refine_elements",
    "regularize_shape",
    "sketch_steklov",
    "steklov",
    "steklov_eigenpairs",
]


@dataclass
class SteklovOperator:
    """A factorised boundary-element Steklov operator (build once, apply many times).

    Attributes
    ----------
    elements : BoundaryElements
        In sketch units.
    S : (N, N) float64
        Dirichlet-to-Neumann matrix in sketch units: ``S @ u`` is the outward normal
        derivative (1 / sketch unit times the unit of ``u``) at the element midpoints of
        the harmonic function with boundary values ``u`` there.
    center, scale : (2,) float64, float
        The normalised frame: ``x' = (x - center) * scale``.
    asymmetry : float
        ``||A - A^T||_F / ||A||_F`` for ``A = diag(lengths) @ S`` (0 for the exact
        operator; the collocation error).
    kernel : (N, c) float64
        Basis of the constants of the ``c`` connected components of the shape
        (piecewise constant over the contours), orthonormal for ``diag(lengths)``;
        ``S @ kernel = 0`` up to round-off.
    info : dict
        Element refinement diagnostics, see :func:`refine_elements`.
    seconds : dict of str to float
        ``"build"`` (elements and the layer matrices) and ``"solve"`` (``V^{-1} (I/2 + K)``).
    """

    elements: BoundaryElements
    S: np.ndarray
    center: np.ndarray
    scale: float
    asymmetry: float
    kernel: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Number of elements."""
        return self.elements.n

    def neumann(self, u: np.ndarray) -> np.ndarray:
        """Outward normal derivative ``S @ u`` of the harmonic extension of ``u``."""
        u = _boundary_values(self, u)
        return self.S @ u

    def symmetric_matrix(self) -> np.ndarray:
        """The Steklov energy form: symmetrised ``A = diag(lengths) @ S``.

        ``P^T (A + A^T) / 2 P`` with ``P`` the ``diag(lengths)``-orthogonal projection
        off :attr:`kernel`, so that the component constants stay exactly in the kernel
        (plain symmetrisation would move them by the asymmetry). Units: 1 (lengths times
        1 / length); exactly symmetric, Fortran-ordered.
        """
        return _energy(self.S, self.elements.lengths, self.kernel)


def _energy(
    S: np.ndarray, w: np.ndarray, Z: np.ndarray, *, half_scaled: bool = False
) -> np.ndarray:
    """``P^T sym(diag(w) S) P`` (see :meth:`SteklovOperator.symmetric_matrix`), built with
    one ``N x N`` array (rank-``c`` updates in place, symmetrised by blocks);
    ``half_scaled``: ``W^{-1/2} (...) W^{-1/2}`` instead, the standard symmetric form of
    ``A u = lambda W u``."""
    from scipy.linalg import blas

    A = np.multiply(S, w[:, None], order="F")
    # P = I - Z Z^T W: P^T A_s P = A_s - WZ G^T - G WZ^T with A_s = sym(A), G = A_s Z -
    # WZ (Z^T A_s Z) / 2; the update is symmetric, so it can precede the symmetrisation
    AZ = 0.5 * (A @ Z + A.T @ Z)
    WZ = w[:, None] * Z
    M = Z.T @ AZ
    G = AZ - 0.5 * WZ @ (0.5 * (M + M.T))
    A = blas.dgemm(-1.0, WZ, G, beta=1.0, c=A, trans_b=True, overwrite_c=True)
    A = blas.dgemm(-1.0, G, WZ, beta=1.0, c=A, trans_b=True, overwrite_c=True)
    _symmetrize(A)
    if half_scaled:
        isw = 1.0 / np.sqrt(w)
        A *= isw[:, None]
        A *= isw[None, :]
    return A


def _symmetrize(A: np.ndarray, block: int = 512) -> None:
    """``A <- (A + A^T) / 2`` in place, by blocks (no ``N x N`` temporary)."""
    n = A.shape[0]
    for i0 in range(0, n, block):
        i1 = min(n, i0 + block)
        for j0 in range(i0, n, block):
            j1 = min(n, j0 + block)
            avg = 0.5 * (A[i0:i1, j0:j1] + A[j0:j1, i0:i1].T)
            A[i0:i1, j0:j1] = avg
            A[j0:j1, i0:i1] = avg.T


def _frame(elements: BoundaryElements) -> tuple[np.ndarray, float]:
    p = elements.nodes
    lo, hi = p.min(axis=0), p.max(axis=0)
    diag = float(np.hypot(*(hi - lo)))
    if diag == 0.0:
        raise SketchError("the contours have zero extent")
    return 0.5 * (lo + hi), 0.5 / diag


def steklov(
    shape: SketchShape,
    *,
    refine: float | None = 1.0,
    max_elements: int = 4000,
    normalize: bool = True,
) -> SteklovOperator:
    """Boundary-element Steklov (Dirichlet-to-Neumann) operator of a shape.

    For alpha-contours shapes use :func:`sketch_steklov`, which regularizes the manifold
    fix's slivers first (this function on a raw sketch shape is usually indefinite).

    Parameters
    ----------
    shape : SketchShape
        Its contours are the boundary (every component and hole); one element per
        contour edge, see :func:`boundary_elements`.
    refine : float or None, default 1.0
        Subdivide elements longer than ``refine`` times their gap to the rest of the
        boundary (:func:`refine_elements`); a no-op on boundaries without near-touching
        parts. ``None``: one element per contour edge, as in the paper; on thin slivers
        (the manifold fix's, gap / length ~ 1e-3) that operator is not positive
        semi-definite.
    max_elements : int, default 4000
        Element budget of the refinement (a ``RuntimeWarning`` says when it binds; even
        a capped refinement restores positivity on the manifold-fix slivers we tested).
    normalize : bool, default True
        Build in the capacity-safe frame (see the module notes). ``False`` builds in the
        sketch's own coordinates, which fails (singular ``V``) on a boundary of
        logarithmic capacity 1 such as the unit circle: for diagnosis only.

    Returns
    -------
    SteklovOperator
        ``O(N^2)`` memory (``~24 N^2`` bytes at the peak), ``O(N^3)`` time (see the module
        notes on cost).
    """
    from ._progress import info as _info
    from ._progress import stage

    t0 = time.perf_counter()
    el = boundary_elements(shape)
    info: dict[str, Any] = {"elements_before": el.n, "elements_after": el.n, "capped": False}
    if refine is not None:
        with stage("Steklov: refining near gaps"):
            el, info = refine_elements(el, gap_ratio=refine, max_elements=max_elements)
    if normalize:
        center, scale = _frame(el)
    else:
        center, scale = np.zeros(2), 1.0
    local = BoundaryElements((el.nodes - center) * scale, el.end, el.contour)
    with stage(f"Steklov: layer potentials ({el.n} elements)"):
        V, K = layer_potentials(local, local.midpoints, self_targets=True)
    t1 = time.perf_counter()
    rhs = K  # I/2 + K, in place (Fortran-ordered, as dgetrs wants it)
    rhs[np.diag_indices_from(rhs)] += 0.5
    kernel = _component_constants(rhs, el)
    with stage(f"Steklov: solving V S = I/2 + K ({el.n} x {el.n})"):
        S = _solve_in_place(V, rhs)  # V^{-1} (I/2 + K); V and rhs are overwritten
    del V, K, rhs
    _info(
        f"Steklov: {el.n} elements, potentials {t1 - t0:.1f} s, solve "
        f"{time.perf_counter() - t1:.1f} s"
    )
    S *= scale
    t2 = time.perf_counter()
    asym = _asymmetry(S, el.lengths)
    return SteklovOperator(
        elements=el,
        S=S,
        center=center,
        scale=scale,
        asymmetry=asym,
        kernel=kernel,
        info=info,
        seconds={"build": t1 - t0, "solve": t2 - t1},
    )


def _solve_in_place(V: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``V^{-1} rhs`` by LU (LAPACK ``dgetrf`` / ``dgetrs``), overwriting both arguments
    (no copies when they are Fortran-ordered float64); the result is ``rhs``'s memory.

    Raises
    ------
    AlphaContoursError
        ``V`` is singular (an exactly zero or non-finite pivot).
    """
    from scipy.linalg import lapack

    lu, piv, info = lapack.dgetrf(V, overwrite_a=True)
    if info < 0:  # pragma: no cover - bad argument: a bug
        raise AlphaContoursError(f"dgetrf: illegal argument {-info}", stage="steklov")
    if info > 0 or not np.all(np.isfinite(np.diagonal(lu))):
        raise AlphaContoursError("single-layer matrix is singular", stage="steklov")
    x, info = lapack.dgetrs(lu, piv, rhs, overwrite_b=True)
    if info != 0:  # pragma: no cover - bad argument: a bug
        raise AlphaContoursError(f"dgetrs: illegal argument {-info}", stage="steklov")
    return x


def _asymmetry(S: np.ndarray, w: np.ndarray, block: int = 256) -> float:
    """``||A - A^T||_F / ||A||_F`` for ``A = diag(w) @ S``, by blocks of rows (memory
    ``O(block N)`` instead of two ``N x N`` temporaries)."""
    n = len(w)
    num = den = 0.0
    for r0 in range(0, n, block):
        r1 = min(n, r0 + block)
        rows = w[r0:r1, None] * S[r0:r1]
        cols = (S[:, r0:r1] * w[:, None]).T
        num += float(np.sum((rows - cols) ** 2))
        den += float(np.sum(rows**2))
    return float(np.sqrt(num / den)) if den > 0 else 0.0


def _component_constants(rhs: np.ndarray, el: BoundaryElements) -> np.ndarray:
    """Null space of ``I/2 + K`` among the contour-wise constant vectors.

    ``(I/2 + K) 1_c`` is, up to round-off, 0 / 1 / -1 valued (winding numbers), and the
    combinations of contour indicators that it annihilates are the constants of the
    connected components (an exterior with its holes). Returned ``diag(lengths)``-
    orthonormal.
    """
    n_c = int(el.contour.max()) + 1
    ind = np.zeros((el.n, n_c))
    ind[np.arange(el.n), el.contour] = 1.0
    R = rhs @ ind  # (N, n_c)
    _, sv, vt = np.linalg.svd(R, full_matrices=False)  # N >= n_c: vt is (n_c, n_c)
    null = vt[sv <= 1e-6 * max(1.0, sv.max()) * np.sqrt(el.n)]
    if len(null) == 0:
        raise AlphaContoursError(
            "the boundary operator has no constant in its kernel: are the contours closed "
            "and consistently nested?",
            stage="steklov",
        )
    Z = ind @ null.T
    w = el.lengths
    q, _ = np.linalg.qr(np.sqrt(w)[:, None] * Z)  # W-orthonormal basis of the same span
    return q / np.sqrt(w)[:, None]


def _operator(obj: SketchShape | SteklovOperator) -> SteklovOperator:
    if isinstance(obj, SteklovOperator):
        return obj
    if isinstance(obj, SketchShape):
        return steklov(obj)
    raise SketchError(f"expected a SketchShape or a SteklovOperator, got {type(obj).__name__}")


def steklov_eigenpairs(
    shape: SketchShape | SteklovOperator, k: int = 10, *, sigma: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Smallest Steklov eigenpairs: ``du/dn = lambda u`` on the boundary.

    Solves ``A u = lambda W u`` with ``W = diag(lengths)`` (the boundary mass) and ``A``
    the mass-symmetrised ``W S`` (``(W S + (W S)^T) / 2``; the asymmetry removed is
    ``operator.asymmetry``).

    Parameters
    ----------
    shape : SketchShape or SteklovOperator
        A prebuilt operator avoids the ``O(N^3)`` set-up.
    k : int, default 10
    sigma : float, optional
        Negative shift of the shift-invert Lanczos iteration (Cholesky-factorised), used
        when ``N > 600`` and ``k <= N / 8``; default ``-1e-6`` times the mean diagonal of
        the symmetrised operator. Otherwise (or if the shifted matrix is not positive
        definite) a dense symmetric solver computes the ``k`` smallest pairs.

    Returns
    -------
    evals : (k,) float64
        Ascending, 1 / sketch unit; 0 once per connected component, then positive.
    evecs : (N, k) float64
        Values at the element midpoints, ``W``-orthonormal
        (``evecs.T @ diag(lengths) @ evecs = I``), largest-magnitude entry positive.
    """
    op = _operator(shape)
    n = op.n
    if not isinstance(k, (int, np.integer)) or not 1 <= k <= n:
        raise SketchError(f"k must be an integer in [1, {n}], got {k!r}")
    w = op.elements.lengths
    isw = 1.0 / np.sqrt(w)
    B = _energy(op.S, w, op.kernel, half_scaled=True)  # W^{-1/2} A W^{-1/2}
    diag_scale = float(np.abs(np.diagonal(B)).max())
    chol = None
    if n > 600 and k <= n // 8:
        if sigma is None:
            sigma = -1e-6 * float(np.abs(np.diagonal(B)).mean())
        if not sigma < 0:
            raise SketchError(f"sigma must be negative, got {sigma}")
        from scipy.linalg import lapack

        B[np.diag_indices(n)] -= sigma
        c, info = lapack.dpotrf(B, lower=False, clean=False, overwrite_a=True)
        if info == 0:
            chol = c
        else:  # B has eigenvalues below sigma: the dense solver, on a rebuilt B
            del B, c
            B = _energy(op.S, w, op.kernel, half_scaled=True)
    if chol is None:
        lam, y = sla.eigh(
            B, subset_by_index=[0, k - 1], driver="evr", overwrite_a=True, check_finite=False
        )
    else:
        factor = (chol, False)
        op_inv = spla.LinearOperator(
            (n, n),
            matvec=lambda v: sla.cho_solve(factor, v, check_finite=False),
            dtype=np.float64,
        )
        # shift-invert mode only applies OPinv; the matrix itself is never multiplied
        unused = spla.LinearOperator((n, n), matvec=_never, dtype=np.float64)
        from ._linalg import single_threaded_blas

        with single_threaded_blas():  # one-vector triangular solves: threads only contend
            lam, y = spla.eigsh(unused, k=k, sigma=sigma, which="LM", OPinv=op_inv)
    del B, chol
    order = np.argsort(lam)
    lam, y = lam[order], y[:, order]
    if lam[0] < -PSD_TOLERANCE * diag_scale:
        warnings.warn(
            f"the discrete Steklov operator is not positive semi-definite (smallest "
            f"eigenvalue {lam[0]:.3g}, asymmetry {op.asymmetry:.2g}): the collocation is "
            "under-resolved where the contours nearly touch themselves (thin spikes, "
            "zero-width antennas); try steklov(shape, refine=1.0) or clean the contours",
            RuntimeWarning,
            stacklevel=2,
        )
    u = isw[:, None] * y
    u /= np.sqrt(np.einsum("ij,ij->j", u * w[:, None], u))
    pick = np.argmax(np.abs(u), axis=0)
    u *= np.sign(u[pick, np.arange(u.shape[1])])
    return lam, u


def _never(v: np.ndarray) -> np.ndarray:  # pragma: no cover - eigsh's shift-invert mode
    raise AssertionError("eigsh multiplied by the matrix in shift-invert mode")


def _boundary_values(op: SteklovOperator, values: Any) -> np.ndarray:
    if callable(values):
        values = values(op.elements.midpoints)
    u = np.asarray(values, dtype=np.float64)
    if u.ndim not in (1, 2) or u.shape[0] != op.n:
        raise SketchError(
            f"boundary values: expected shape ({op.n},) or ({op.n}, m) (one per element "
            f"midpoint), got {u.shape}"
        )
    if not np.all(np.isfinite(u)):
        raise SketchError("boundary values contain NaN or infinite entries")
    return u


def boundary_interpolant(
    op: SteklovOperator, values: np.ndarray, points: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Boundary values at the points of the boundary nearest to ``points``.

    The values live at the element midpoints; between two consecutive midpoints they are
    interpolated linearly in arc length, so the boundary function is continuous.

    Returns
    -------
    values : (P,) or (P, m) float64
    distance : (P,) float64
        Distance of each point to the boundary, sketch units.
    """
    import shapely

    u = _boundary_values(op, values)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    el = op.elements
    a, b = el.starts, el.ends
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    (qi, ej), dist = shapely.STRtree(lines).query_nearest(
        shapely.points(pts), return_distance=True, all_matches=False
    )
    j = np.empty(len(pts), dtype=np.int64)
    d = np.empty(len(pts))
    j[qi], d[qi] = ej, dist
    ab = b[j] - a[j]
    ln = el.lengths
    t = np.clip(np.einsum("ij,ij->i", pts - a[j], ab) / (ln[j] ** 2), 0.0, 1.0)
    nxt = el.end
    prv = np.empty_like(nxt)
    prv[nxt] = np.arange(el.n)
    before = t < 0.5
    other = np.where(before, prv[j], nxt[j])
    # arc length from this element's midpoint towards the other one's
    s = np.where(before, (0.5 - t) * ln[j], (t - 0.5) * ln[j])
    w = s / (0.5 * ln[j] + 0.5 * ln[other])
    if u.ndim == 2:
        w = w[:, None]
    return (1.0 - w) * u[j] + w * u[other], d


def harmonic_extension(
    shape: SketchShape | SteklovOperator,
    boundary_values: np.ndarray | Callable[[np.ndarray], np.ndarray],
    points: np.ndarray,
    *,
    boundary_tol: float | None = None,
    outside: str = "formula",
    block: int = 4_000_000,
) -> np.ndarray:
    """Harmonic extension of boundary values to interior points.

    ``u(x) = [V du/dn](x) - [K u](x)`` with ``du/dn = S u`` (outward normal), evaluated
    with the exact element integrals.

    Parameters
    ----------
    shape : SketchShape or SteklovOperator
    boundary_values : (N,) or (N, m) array, or callable
        Values at the element midpoints (``op.elements.midpoints``), or a function mapping
        an ``(N, 2)`` array of midpoints to them.
    points : (P, 2) array
        Evaluation points, in sketch units, inside the shape (at a point outside, the
        formula gives 0 up to discretisation error).
    boundary_tol : float, optional
        Points closer than this to the boundary (sketch units) get the boundary values
        themselves (:func:`boundary_interpolant`) instead of the representation formula,
        which jumps there (half the value on the boundary; on an element's line, a whole
        or no value depending on round-off). Stroke samples often lie exactly on the
        contours. Default ``1e-9`` times the boundary's bounding-box diagonal (0: never);
        pass
        the Hausdorff distance of a coarsened boundary (:func:`coarsen_boundary`) so that
        samples just outside it are treated as on it.
    outside : {"formula", "nearest"}
        Points outside the boundary (farther than ``boundary_tol``): the representation
        formula (about 0 there) or the value at the nearest boundary point (a continuous
        extension, constant along the normals; for strokes left out of a simplified
        domain, see :func:`regularize_shape`).
    block : int
        Matrix entries per evaluation block (memory ~ 16 * block bytes).

    Returns
    -------
    (P,) or (P, m) float64 array
    """
    op = _operator(shape)
    u = _boundary_values(op, boundary_values)
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise SketchError(f"points: expected an (P, 2) array, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise SketchError("points contain NaN or infinite coordinates")
    if outside not in ("formula", "nearest"):
        raise SketchError(f"outside must be 'formula' or 'nearest', got {outside!r}")
    el = op.elements
    if boundary_tol is None:
        boundary_tol = 1e-9 * float(np.hypot(*np.ptp(el.nodes, axis=0)))
    out = np.empty((len(pts), *u.shape[1:]))
    if len(pts) == 0:
        return out
    on_values, dist = boundary_interpolant(op, u, pts)
    use_boundary = dist <= boundary_tol if boundary_tol > 0 else np.zeros(len(pts), dtype=bool)
    if outside == "nearest":
        from . import _core

        rings = [np.ascontiguousarray(r) for r in element_rings(el)]
        inside = _core.contains_points(rings, np.ascontiguousarray(pts), 0.0)
        use_boundary |= ~np.asarray(inside, dtype=bool)
    out[use_boundary] = on_values[use_boundary]
    todo = np.flatnonzero(~use_boundary)
    q = (op.S @ u) / op.scale  # normal derivative in the normalised frame
    local = BoundaryElements((el.nodes - op.center) * op.scale, el.end, el.contour)
    step = max(1, int(block) // max(el.n, 1))
    for r0 in range(0, len(todo), step):
        rows = todo[r0 : r0 + step]
        V, K = layer_potentials(local, (pts[rows] - op.center) * op.scale)
        out[rows] = V @ q - K @ u
    return out


def regularize_shape(shape: SketchShape, radius: float) -> SketchShape:
    """The shape without its features below the scale ``radius``: a morphological
    opening (erode, then dilate) followed by a closing (dilate, then erode).

    The opening removes the parts thinner than ``2 radius`` (the manifold fix's slivers
    around isolated strokes, ~1e-5 of the diagonal wide, and thin spikes); the closing
    fills the gaps narrower than ``2 radius`` (the manifold fix's pinches, where two
    boundary parts run 2e-5 of the diagonal apart, and narrow cracks), joining what
    they separate. Elsewhere the boundary is unchanged, except that corners are rounded
    to ``radius``. A component whose opening is empty (thinner than ``2 radius``
    everywhere: an isolated stroke's sliver, a dot) is dilated by ``radius`` instead. The
    strokes are kept: samples in removed parts lie outside the result (use
    ``harmonic_extension(..., outside="nearest")``).

    Why: a sliver of width ``w`` and length ``l`` carries Steklov eigenvalues from about
    ``w (pi / l)^2 / 2`` up, far below the shape's own (about ``1 / size``), so the low
    Steklov spectrum of a raw alpha-contours shape lives on its slivers; and boundaries
    closer than an element length make the collocation operator indefinite. A radius of
    a few percent of alpha removes both and changes the area by a fraction of a percent.
    """
    import shapely

    from .shape import shape_from_polygons

    r = float(radius)
    if not (np.isfinite(r) and r >= 0):
        raise SketchError(f"radius: expected a number >= 0, got {radius!r}")
    if r == 0:
        return shape
    x0, y0, x1, y1 = shape.bbox
    diag = float(np.hypot(x1 - x0, y1 - y0))
    pieces = []
    for poly in getattr(shape.to_shapely(), "geoms", []):
        opened = shapely.buffer(shapely.buffer(poly, -r, quad_segs=4), r, quad_segs=4)
        if opened.is_empty or opened.area <= 1e-12 * diag * diag:
            # a component thinner than 2 r everywhere (an isolated stroke's sliver, a
            # dot): thickened to 2 r rather than dropped, so its strokes stay inside
            opened = shapely.buffer(poly, r, quad_segs=4)
        pieces.append(opened)
    if not pieces:
        raise SketchError("the shape has no area to regularize")
    geom = shapely.union_all(pieces)
    geom = shapely.buffer(shapely.buffer(geom, r, quad_segs=4), -r, quad_segs=4)
    # no edge much shorter than the features kept (the buffers leave some): the element
    # refinement would see the two neighbours of such an edge as a near-touching pair
    geom = shapely.simplify(geom, 0.05 * r, preserve_topology=True)
    polys = [g for g in getattr(geom, "geoms", [geom]) if g.geom_type == "Polygon"]
    polys = [g for g in polys if not g.is_empty and g.area > 1e-12 * diag * diag]
    if not polys:
        raise SketchError("the regularization left nothing of the shape")
    out = shape_from_polygons(polys, strokes=shape.strokes, alpha=shape.alpha)
    out.step = shape.step
    return out


_MAX_ATTEMPTS = 8
#: Relative round-off bound on negative Steklov eigenvalues (times the largest diagonal
#: entry of the scaled energy form, an upper bound of the largest eigenvalue's order).
PSD_TOLERANCE = 1e-8


def _is_psd(op: SteklovOperator) -> bool:
    """Whether the symmetrised operator has no eigenvalue below ``-PSD_TOLERANCE`` times
    its largest diagonal entry (a Cholesky factorisation of the shifted form succeeds)."""
    from scipy.linalg import lapack

    B = _energy(op.S, op.elements.lengths, op.kernel, half_scaled=True)
    shift = PSD_TOLERANCE * float(np.abs(np.diagonal(B)).max())
    B[np.diag_indices(op.n)] += shift
    _, info = lapack.dpotrf(B, lower=False, clean=False, overwrite_a=True)
    return info == 0


@dataclass
class SketchSteklov:
    """The Steklov operator of a sketch shape as :func:`sketch_steklov` builds it.

    Attributes
    ----------
    operator : SteklovOperator
        Built on :attr:`boundary`.
    domain : SketchShape
        The shape after :func:`regularize_shape` (the input itself at radius 0).
    boundary : SketchShape
        ``domain`` with its contours coarsened to the element budget (:func:`coarsen_boundary`).
    radius : float
        The regularization radius used, sketch units (raised from the requested one when
        the budget forced a coarsening by more than half of it; warned about).
    tolerance : float
        Hausdorff bound of the coarsening, sketch units (0: not coarsened). Pass
        ``max(2 * tolerance, ...)`` as ``boundary_tol`` to :func:`harmonic_extension`.
    """

    operator: SteklovOperator
    domain: SketchShape
    boundary: SketchShape
    radius: float
    tolerance: float


def sketch_steklov(
    shape: SketchShape, *, regularize: float = 0.05, max_elements: int = 3000
) -> SketchSteklov:
    """The boundary-element Steklov operator of an alpha-contours shape, made robust to
    the manifold fix's slivers and pinches (what ``alphacontours steklov`` does).

    1. :func:`regularize_shape` at the radius ``regularize * shape.alpha`` (default
       ``0.05 alpha``): removes the slivers (width ~1e-5 of the diagonal) and fills the
       pinches, whose boundaries no affordable element size resolves and whose tiny
       Steklov eigenvalues would otherwise fill the low spectrum;
    2. :func:`coarsen_boundary` to ``0.6 * max_elements`` contour vertices (the rest of
       the budget for the refinement of near gaps); should that move the boundary by more
       than half the radius (parts closer than an element again), the radius is raised to
       twice the coarsening tolerance, and by half at least, and step 1 repeated;
    3. :func:`steklov` with ``max_elements``; should the operator not be positive
       semi-definite to round-off (an eigenvalue below ``-PSD_TOLERANCE`` times the
       largest diagonal entry of the scaled energy form: near-touching parts the budget
       does not resolve), the radius is raised by half and steps 1-3 repeated (up to 8
       builds in all; warned, with the area change). The build returned is always
       checked: should the last one still be indefinite, a warning says so.

    On every sketch of the shared corpus the result is positive semi-definite to
    round-off (``tests/test_steklov_corpus.py`` with ``ALPHACONTOURS_FULL_CORPUS=1``).

    Parameters
    ----------
    shape : SketchShape
        With a finite ``alpha`` (sketch units) when ``regularize > 0``.
    regularize : float, default 0.05
        Radius in units of ``shape.alpha``; 0 keeps the shape as it is.
    max_elements : int, default 3000
        Boundary-element budget (time ``O(N^3)``, memory ``~40 N^2`` bytes); at least 16.

    Raises
    ------
    SketchError
        Bad ``regularize`` / ``max_elements``, or nothing left of the shape.
    """
    r = float(regularize)
    if not (np.isfinite(r) and r >= 0):
        raise SketchError(f"regularize: expected a number >= 0, got {regularize!r}")
    if int(max_elements) < 16:
        raise SketchError(f"max_elements: expected at least 16, got {max_elements!r}")
    alpha = float(shape.alpha) if shape.alpha is not None else float("nan")
    if r > 0 and not (np.isfinite(alpha) and alpha > 0):
        raise SketchError(f"regularize > 0 needs a shape with a finite alpha, got {shape.alpha}")
    from ._progress import info, stage

    radius = r * alpha if r > 0 else 0.0
    budget = int(0.6 * max_elements)
    attempts = 0
    psd: bool | None = None  # not checked (radius 0)
    while True:
        attempts += 1
        info(f"Steklov: build {attempts}, regularization radius {radius:.3g}")
        with stage(f"Steklov: regularizing the shape (build {attempts})"):
            domain = regularize_shape(shape, radius)
        n_raw = sum(len(c.points) for c in domain.contours)
        with stage("Steklov: coarsening the boundary"):
            coarse, tol = coarsen_boundary(domain, budget)
        # coarsening by more than half the radius brings boundary parts closer than an
        # element again (an indefinite operator): regularize more coarsely instead. The
        # tolerance grows with the radius (a larger radius rounds more corners, which
        # need vertices too), so the radius grows by half at least: raised only to
        # 2 tol, it crept to the fixed point of tol(radius) = radius / 2 and spent the
        # attempts on builds that were never checked (ring_SA_cluster: 7 of 8).
        if radius > 0 and tol > 0.5 * radius and attempts < _MAX_ATTEMPTS:
            radius = max(2.0 * tol, 1.5 * radius)
            continue
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            op = steklov(coarse, max_elements=int(max_elements))
        if radius == 0:
            break
        # near-touching parts the element budget does not resolve make the operator
        # indefinite (spurious negative modes): regularize more coarsely until it is not.
        # The last build is checked too, so that the warning below says what it is.
        with stage("Steklov: positive semi-definite check"):
            psd = _is_psd(op)
        if psd or attempts >= _MAX_ATTEMPTS:
            break
        radius *= 1.5
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if psd is False:
        warnings.warn(
            f"the Steklov operator is still not positive semi-definite after {attempts} "
            f"builds (regularization radius up to {radius / alpha:.3g} alpha, area "
            f"{100 * (domain.area / shape.area - 1):+.2g} %): its lowest eigenpairs are "
            f"spurious; raise max_elements (now {max_elements}) or regularize",
            RuntimeWarning,
            stacklevel=2,
        )
    elif r > 0 and radius > r * alpha:
        warnings.warn(
            f"regularization radius raised to {radius / alpha:.3g} alpha (area "
            f"{100 * (domain.area / shape.area - 1):+.2g} %) for a positive semi-definite "
            f"operator within {max_elements} boundary elements (raise max_elements for "
            "finer detail)",
            RuntimeWarning,
            stacklevel=2,
        )
    if tol > 0:
        warnings.warn(
            f"contours coarsened from {n_raw} to "
            f"{sum(len(c.points) for c in coarse.contours)} vertices "
            f"(tolerance {tol:.3g} sketch units) for the boundary-element solve",
            RuntimeWarning,
            stacklevel=2,
        )
    return SketchSteklov(op, domain, coarse, float(radius), float(tol))


def coarsen_boundary(shape: SketchShape, max_vertices: int) -> tuple[SketchShape, float]:
    """The shape with its contours simplified to at most ``max_vertices`` vertices.

    Douglas-Peucker with topology preserved (``shapely.simplify``), the tolerance found
    by bisection; the strokes are kept as they are. For boundary elements on sketches
    whose contours have more vertices than an ``O(N^3)`` solve affords: low Steklov
    eigenfunctions are smooth on the scale of the tolerance.

    Returns
    -------
    shape : SketchShape
        ``shape`` itself when it already has at most ``max_vertices`` contour vertices.
    tolerance : float
        The Hausdorff distance bound between the old and new boundary (sketch units; 0
        when nothing changed). Stroke samples on the old boundary may lie this far outside
        the new one: pass it as ``boundary_tol`` to :func:`harmonic_extension`.
    """
    import shapely

    from .shape import shape_from_polygons

    n0 = sum(len(c.points) for c in shape.contours)
    if n0 <= max_vertices:
        return shape, 0.0
    if max_vertices < 4 * len(shape.contours):
        raise SketchError(
            f"max_vertices = {max_vertices} is too small for {len(shape.contours)} contours"
        )
    geom = shape.to_shapely()

    def count(g: Any) -> int:
        polys = getattr(g, "geoms", [g])
        return sum(
            len(p.exterior.coords) - 1 + sum(len(r.coords) - 1 for r in p.interiors)
            for p in polys
            if not p.is_empty
        )

    x0, y0, x1, y1 = shape.bbox
    diag = float(np.hypot(x1 - x0, y1 - y0))
    lo, hi = 0.0, 0.05 * diag
    best = shapely.simplify(geom, hi, preserve_topology=True)
    if count(best) > max_vertices:
        raise SketchError(
            f"cannot coarsen the contours to {max_vertices} vertices "
            f"({count(best)} left at a tolerance of 5 % of the diagonal)"
        )
    tol = hi
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        g = shapely.simplify(geom, mid, preserve_topology=True)
        if count(g) <= max_vertices:
            hi, best, tol = mid, g, mid
        else:
            lo = mid
        if hi - lo < 1e-3 * hi:
            break
    polys = [p for p in getattr(best, "geoms", [best]) if not p.is_empty and p.area > 0]
    out = shape_from_polygons(polys, strokes=shape.strokes, alpha=shape.alpha)
    out.step = shape.step
    return out, float(tol)


def fem_steklov_eigenpairs(mesh: Any, k: int = 10) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steklov eigenpairs of the cotangent Laplacian (finite-element reference).

    The discrete Dirichlet-to-Neumann map is the Schur complement of the stiffness
    matrix on the boundary vertices, ``S = L_bb - L_bi L_ii^{-1} L_ib``; the generalised
    problem ``S u = lambda M_b u`` uses the lumped boundary mass (half the length of the
    incident boundary edges).

    Parameters
    ----------
    mesh : SketchMesh
    k : int

    Returns
    -------
    evals : (k,), 1 / sketch unit
    evecs : (n_b, k), ``M_b``-orthonormal
    boundary : (n_b,) int64, the boundary vertex of each row of ``evecs``
    """
    from .operators import cotan_laplacian

    L = cotan_laplacian(mesh).tocsr()
    n = L.shape[0]
    edges = mesh.boundary_edges
    if len(edges) == 0:
        raise SketchError("the mesh has no boundary")
    b = np.unique(edges)
    interior = np.setdiff1d(np.arange(n), b)
    p = np.asarray(mesh.vertices)
    ln = np.linalg.norm(p[edges[:, 1]] - p[edges[:, 0]], axis=1)
    mb = np.bincount(edges.ravel(), weights=np.repeat(0.5 * ln, 2), minlength=n)[b]
    Lbb = L[b][:, b].toarray()
    Lbi = L[b][:, interior]
    Lii = L[interior][:, interior].tocsc()
    X = spla.splu(Lii).solve(Lbi.T.toarray())
    S = Lbb - Lbi @ X
    S = 0.5 * (S + S.T)
    lam, u = sla.eigh(S, np.diag(mb), subset_by_index=[0, min(k, len(b)) - 1])
    return lam, u, b
