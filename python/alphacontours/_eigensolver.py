"""The sparse eigensolver of :func:`alphacontours.operators.eigenpairs`: the largest
eigenpairs of a shift-inverted generalised problem by a (block) Lanczos iteration with
full re-orthogonalisation and thick restarts, on one sparse ``L D L^T`` factorisation
(SuperLU's minimum-degree order, by the core's port of SuperLU's ordering) computed and
solved in the compiled core.

Against ARPACK's shift-invert ``eigsh`` (the previous solver: the same operator, ``ncv =
2 k + 1``), for 50 pairs on a 42k-vertex mesh it spends 2.5x less CPU time (measured in
``docs/benchmarks_operators.md``) because

* the solves run in the factor's own order (no permutation per solve) through
  ``_core.LdlFactor`` (both triangular solves of SuperLU's ``L D L^T``, one pass over the
  factor each), ~4x faster than SuperLU's own ``solve`` for one vector;
* each step is re-orthogonalised once against the whole basis, after two cheap passes
  against the last two blocks (the Lanczos recurrence), where ARPACK runs two full passes
  and re-applies implicit shifts at every restart; the basis (``2 k + 20`` vectors) is
  large enough that 50 pairs converge without a restart, and the Ritz vectors are one
  matrix product (no ``dseupd``).

A block size above 1 is supported (multiple eigenvalues up to the block size are then
found in exact arithmetic) but not the default: on these meshes blocks of 4 to 24 vectors
need 1.4x to 3.5x more operator applications for the same residuals, and OpenBLAS's
narrow matrix products are no faster per column than matrix-vector products.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["LDLFactor", "LanczosBreakdown", "largest_eigenpairs"]

Block = Callable[[np.ndarray], np.ndarray]


class LanczosBreakdown(ArithmeticError):
    """The block Lanczos iteration lost rank or did not converge (callers fall back)."""


def minimum_degree_order(A: sp.csc_matrix, ordering: str = "core") -> np.ndarray:
    """SuperLU's symmetric minimum-degree order (``MMD_AT_PLUS_A``) of ``A``.

    Parameters
    ----------
    A : scipy.sparse.csc_matrix, shape (n, n)
        In canonical form (sorted indices, no duplicates: ``A.sum_duplicates()``).
    ordering : {"core", "superlu"}
        ``"core"``: ``_core.minimum_degree_order`` (the port); ``"superlu"``: read from
        the ``perm_c`` of a ``spilu`` that drops every entry. The same permutation.

    Returns
    -------
    q : ndarray of int64, shape (n,)
        ``q[k]``: the vertex eliminated k-th (``argsort(perm_c)``).
    """
    if ordering == "core":
        from . import _core

        return _core.minimum_degree_order(
            A.indptr.astype(np.int64), A.indices.astype(np.int64), A.shape[0]
        )
    ilu = spla.spilu(
        A,
        drop_tol=np.inf,
        fill_factor=1.0,
        permc_spec="MMD_AT_PLUS_A",
        diag_pivot_thresh=0.0,
        options={"SymmetricMode": True},
    )
    return np.argsort(ilu.perm_c).astype(np.int64)


class LDLFactor:
    """``A = P^T L D L^T P`` of a sparse symmetric positive definite ``A``, solved for many
    right-hand sides at once.

    The order is SuperLU's symmetric minimum degree (``MMD_AT_PLUS_A``: Liu's multiple
    minimum degree on the pattern of ``A^T + A``; SuperLU does not post-order it in
    symmetric mode), computed by the compiled core's port of SuperLU's ordering
    (``_core.minimum_degree_order``: the same permutation as SuperLU's ``perm_c``), or with
    ``ordering="superlu"`` taken from SuperLU itself, from an incomplete factorisation that
    drops every entry (``spilu``: the ordering with little numeric work; kept for the tests
    and the benchmarks). The numeric factorisation (up-looking, no pivoting) and the solves
    (both triangular solves over the rows of a block, one pass over the factor for all the
    columns) are the compiled core's, ``_core.LdlFactor``. When that factorisation meets a
    pivot that is not positive, SuperLU's own (``splu``, symmetric mode, no off-diagonal
    pivoting) is used as before this order was taken apart: its ``L D L^T`` is solved in
    the core when its row and column permutations agree, and by SuperLU's ``solve``
    otherwise.

    Parameters
    ----------
    A : scipy.sparse matrix, shape (n, n)
        Symmetric (both triangles stored); converted to CSC and put in canonical form
        (sorted indices, duplicates summed) in place when it is already CSC.
    ordering : {"core", "superlu"}
        Who computes the minimum-degree order (the same permutation either way).
    """

    def __init__(self, A: sp.spmatrix, ordering: str = "core") -> None:
        from . import _core

        if ordering not in ("core", "superlu"):
            raise ValueError(f"LDLFactor: ordering must be 'core' or 'superlu', not {ordering!r}")
        self.n = A.shape[0]
        A = sp.csc_matrix(A)
        A.sum_duplicates()  # sorted, no duplicates: the pattern SuperLU orders (spilu's)
        opts = {"diag_pivot_thresh": 0.0, "options": {"SymmetricMode": True}}
        self._lu = None
        self._fast = True
        indptr, indices = A.indptr.astype(np.int64), A.indices.astype(np.int64)
        try:
            q = minimum_degree_order(A, ordering)  # q[new] = old
            self._factor = _core.LdlFactor.factorize(indptr, indices, A.data, q)
            self._nnz = int(self._factor.nnz) + self.n
        except (RuntimeError, ValueError):  # not positive definite (SketchError) or singular
            self._lu = lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", **opts)
            self._nnz = int(lu.L.nnz)
            self._fast = bool(np.array_equal(lu.perm_r, lu.perm_c))
            if not self._fast:
                return
            Lf = sp.csc_matrix(lu.L)
            self._factor = _core.LdlFactor(
                Lf.indptr.astype(np.int64),
                Lf.indices.astype(np.int64),
                Lf.data.astype(np.float64),
                np.asarray(lu.U.diagonal(), dtype=np.float64),
            )
            q = np.argsort(lu.perm_c)
        self._inv = q
        self._perm = np.argsort(q)

    @property
    def order(self) -> np.ndarray | None:
        """``q`` with ``L D L^T = A[q][:, q]`` (``None``: SuperLU pivoted, use
        :meth:`solve`)."""
        return self._inv if self._fast else None

    def solve_ordered(self, B: np.ndarray) -> np.ndarray:
        """``A[q][:, q]^-1 B`` for ``B`` of shape ``(n, m)``, ``q`` = :attr:`order`: no
        permutation on the way (for iterations run in the factor's order)."""
        return self._factor.solve(np.ascontiguousarray(B, dtype=np.float64))

    @property
    def nnz(self) -> int:
        """Non-zero entries of the factor ``L`` (unit diagonal included)."""
        return self._nnz

    def solve(self, B: np.ndarray) -> np.ndarray:
        """``A^-1 B`` for ``B`` of shape ``(n,)`` or ``(n, m)``."""
        B = np.asarray(B, dtype=np.float64)
        if not self._fast:
            return self._lu.solve(B)
        vec = B.ndim == 1
        B2 = B[:, None] if vec else B
        # SuperLU: Pr A Pc = L U, with x[i] = y[perm_c[i]] and b'[perm_r[i]] = b[i]
        Y = self._factor.solve(np.ascontiguousarray(B2[self._inv]))
        X = Y[self._perm]
        return X[:, 0] if vec else X


def _morth(W: np.ndarray, mul_m: Block) -> tuple[np.ndarray, np.ndarray]:
    """``W = V R`` with ``V^T M V = I`` (Cholesky QR, twice); ``LanczosBreakdown`` when
    ``W`` is numerically rank deficient."""
    if W.shape[1] == 1:
        nrm2 = float(W[:, 0] @ mul_m(W)[:, 0])
        if not nrm2 > 0:
            raise LanczosBreakdown("block Lanczos: zero vector")
        nrm = np.sqrt(nrm2)
        return np.asfortranarray(W / nrm), np.array([[nrm]])
    R = np.eye(W.shape[1])
    V = W
    for _ in range(2):
        G = V.T @ mul_m(V)
        G = 0.5 * (G + G.T)
        try:
            C = sla.cholesky(G, lower=False, check_finite=False)
        except sla.LinAlgError:
            raise LanczosBreakdown("block Lanczos: rank-deficient block") from None
        d = np.abs(np.diag(C))
        if d.min() <= 1e-6 * d.max():
            raise LanczosBreakdown("block Lanczos: rank-deficient block")
        V = sla.solve_triangular(C, V.T, trans="T", lower=False, check_finite=False).T
        R = C @ R
    return np.asfortranarray(V), R


#: Counters of the last :func:`largest_eigenpairs` call (for benchmarks and tests):
#: ``columns`` (basis size at convergence), ``restarts``, ``solves`` (operator
#: applications, one per column), and the seconds spent in them (``t_solve``), in
#: Gram-Schmidt (``t_orth``) and in the Ritz step (``t_ritz``: the projected matrix's
#: eigenpairs at every convergence test, thick restarts, the Ritz vectors).
STATS: dict = {}


def largest_eigenpairs(
    apply_a: Block,
    mul_m: Block,
    n: int,
    k: int,
    *,
    project: Block | None = None,
    block: int = 1,
    max_dim: int | None = None,
    tol: float = 1e-12,
    max_restarts: int = 60,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` largest eigenpairs of an operator ``A`` self-adjoint and positive in the
    ``M`` inner product (``A = (L - sigma M)^-1 M`` in shift-invert).

    Parameters
    ----------
    apply_a, mul_m : callables ``(n, b) -> (n, b)``
        ``A X`` and ``M X``.
    n, k : int
        Size of the problem and number of pairs (``k + 2 block <= n / 2``).
    project : callable, optional
        Applied to every new block (``M``-orthogonal projection off a known invariant
        subspace, e.g. the constant of a Neumann block).
    block : int
        Block size ``b``.
    max_dim : int, optional
        Largest basis before a thick restart (default ``2 k + 20 b``, at most ``n / 2``).
    tol : float
        A pair is converged when ``||A x - theta x||_M <= tol * theta`` (``x``
        ``M``-normalised).
    max_restarts : int
    seed : int
        Seed of the random starting block (the result does not depend on anything else).

    Returns
    -------
    theta : (k,) array, descending
    X : (n, k) array, ``X^T M X = I``

    Raises
    ------
    LanczosBreakdown
        Rank loss or no convergence within ``max_restarts`` restarts.
    """
    b = int(block)
    if max_dim is None:
        max_dim = 2 * k + 20 * b
    max_dim = int(min(max_dim, n // 2))
    max_dim -= max_dim % b
    if k + 2 * b > max_dim:
        raise LanczosBreakdown("block Lanczos: problem too small for the block size")
    proj = project if project is not None else (lambda X: X)
    rng = np.random.default_rng(seed)
    Q = np.zeros((n, max_dim + b), order="F")
    T = np.zeros((max_dim + b, max_dim + b))
    V, _ = _morth(proj(rng.standard_normal((n, b))), mul_m)
    Q[:, :b] = V
    j = b  # columns of Q in use, the last block not yet expanded
    restarts = 0
    check = max(b, k // 10)  # test convergence every ~k / 10 columns
    checked = 0
    t_solve = t_orth = t_ritz = 0.0
    solves = 0
    while True:
        t0 = time.perf_counter()
        V = Q[:, j - b : j]
        W = proj(apply_a(V))
        solves += b
        t1 = time.perf_counter()
        t_solve += t1 - t0
        before = np.einsum("ij,ij->j", W, mul_m(W))
        # Gram-Schmidt: first against the last two blocks (the Lanczos recurrence, where
        # nearly all of A V lies; twice), then against the whole basis (round-off only)
        lo = max(0, j - 2 * b)
        Ql = Q[:, lo:j]
        hl = Ql.T @ mul_m(W)
        W = W - Ql @ hl
        h2 = Ql.T @ mul_m(W)
        W -= Ql @ h2
        hl += h2
        Qj = Q[:, :j]
        h = Qj.T @ mul_m(W)
        W -= Qj @ h
        h[lo:j] += hl
        T[:j, j - b : j] = h
        after = np.einsum("ij,ij->j", W, mul_m(W))
        if not np.all(after > 1e-20 * before):
            raise LanczosBreakdown("block Lanczos: invariant subspace (lost rank)")
        V, R = _morth(W, mul_m)
        Q[:, j : j + b] = V
        T[j : j + b, j - b : j] = R
        t0 = time.perf_counter()
        t_orth += t0 - t1
        if (j < k + b or j < checked + check) and j + b <= max_dim:
            j += b
            continue
        checked = j
        Ts = T[:j, :j]
        Ts = 0.5 * (Ts + Ts.T)
        theta, Y = np.linalg.eigh(Ts)
        theta, Y = theta[::-1], Y[:, ::-1]
        res = np.linalg.norm(R @ Y[j - b : j, :], axis=0)
        done = res[:k] <= tol * np.abs(theta[:k])
        if done.all():
            X = Q[:, :j] @ Y[:, :k]
            t_ritz += time.perf_counter() - t0
            STATS.clear()
            STATS.update(
                columns=j,
                restarts=restarts,
                solves=solves,
                t_solve=t_solve,
                t_orth=t_orth,
                t_ritz=t_ritz,
            )
            return theta[:k], X
        t_ritz += time.perf_counter() - t0
        if j + b <= max_dim:
            j += b
            continue
        restarts += 1
        if restarts > max_restarts:
            raise LanczosBreakdown(f"block Lanczos: {int((~done).sum())} pairs unconverged")
        # thick restart: keep the best Ritz vectors and the newest block
        t0 = time.perf_counter()
        keep = min(j - b, max(k + b, (j + k) // 2))
        Yk = Y[:, :keep]
        Q[:, :keep] = Q[:, :j] @ Yk
        Q[:, keep : keep + b] = Q[:, j : j + b]
        T[:] = 0.0
        T[:keep, :keep] = np.diag(theta[:keep])
        C = R @ Yk[j - b : j, :]
        T[keep : keep + b, :keep] = C
        T[:keep, keep : keep + b] = C.T
        j = keep + b
        checked = 0
        t_ritz += time.perf_counter() - t0
