"""The sparse eigensolver of ``eigenpairs`` (``_eigensolver``: Lanczos on an ``L D L^T``
factor solved by ``_core.LdlFactor``) against ARPACK on the same matrices."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from alphacontours import _core, _eigensolver
from alphacontours import operators as ops
from alphacontours._eigensolver import LanczosBreakdown, LDLFactor, largest_eigenpairs
from alphacontours.errors import SketchError
from alphacontours.shape import shape_from_polygons
from test_mesh import circle
from test_operators import mesh_of, rectangle


def grid_spd(nx: int, ny: int, shift: float = 1e-3) -> sp.csc_matrix:
    """5-point Laplacian of an ``nx x ny`` grid plus ``shift`` times the identity."""
    a = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(nx, nx))
    b = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(ny, ny))
    return (sp.kron(a, sp.eye(ny)) + sp.kron(sp.eye(nx), b) + shift * sp.eye(nx * ny)).tocsc()


def test_ldl_factor_solves_like_superlu():
    A = grid_spd(60, 70)
    F = LDLFactor(A)
    rng = np.random.default_rng(1)
    B = rng.standard_normal((A.shape[0], 7))
    X = F.solve(B)
    np.testing.assert_allclose(A @ X, B, atol=1e-9 * np.abs(B).max())
    np.testing.assert_allclose(X, spla.spsolve(A, B), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(F.solve(B[:, 2]), X[:, 2], rtol=1e-13, atol=0)
    # in the factor's order: A[q][:, q]
    q = F.order
    assert q is not None and np.array_equal(np.sort(q), np.arange(A.shape[0]))
    Aq = A[q][:, q]
    np.testing.assert_allclose(Aq @ F.solve_ordered(B), B, atol=1e-9 * np.abs(B).max())
    assert F.nnz >= A.shape[0]


def test_ldl_factor_is_the_core_factorisation_in_superlus_order():
    """An SPD matrix is factorised by the core (no SuperLU factor kept) in SuperLU's
    minimum-degree order: the same fill as SuperLU's own ``L D L^T``, the same pivots."""
    A = grid_spd(40, 30)
    F = LDLFactor(A)
    assert F._lu is None
    lu = spla.splu(
        A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
    )
    assert F.nnz == lu.L.nnz
    np.testing.assert_array_equal(F.order, np.argsort(lu.perm_c))


def test_ldl_factor_falls_back_to_superlu_when_indefinite():
    """A symmetric indefinite matrix: the core refuses a non-positive pivot, SuperLU's
    factorisation (as before) solves it."""
    A = (grid_spd(12, 11) - 0.5 * sp.eye(132)).tocsc()
    F = LDLFactor(A)
    assert F._lu is not None
    b = np.random.default_rng(4).standard_normal(132)
    np.testing.assert_allclose(A @ F.solve(b), b, atol=1e-8 * np.abs(b).max())
    A = A.copy()
    A.sort_indices()
    args = (A.indptr.astype(np.int64), A.indices.astype(np.int64), A.data)
    with pytest.raises(SketchError, match="not positive definite"):
        _core.LdlFactor.factorize(*args, np.arange(132, dtype=np.int64))
    with pytest.raises(SketchError, match="permutation"):
        _core.LdlFactor.factorize(*args, np.zeros(132, dtype=np.int64))
    with pytest.raises(SketchError, match="negative"):
        _core.LdlFactor.factorize(*args, -np.arange(132, dtype=np.int64))


def test_ldl_factor_columns_do_not_depend_on_the_block():
    """A wide block is split over threads by column ranges: every column is bit for bit
    the column solved alone."""
    A = grid_spd(150, 150)
    F = LDLFactor(A)
    B = np.random.default_rng(2).standard_normal((A.shape[0], 24))
    X = F.solve_ordered(B)
    for i in (0, 11, 23):
        assert np.array_equal(X[:, i], F.solve_ordered(B[:, i : i + 1])[:, 0])


def test_ldl_factor_rejects_bad_arrays():
    p = np.array([0, 2, 3], dtype=np.int64)
    i = np.array([0, 1, 1], dtype=np.int64)
    x = np.array([1.0, 0.5, 1.0])
    d = np.array([2.0, 1.0])
    f = _core.LdlFactor(p, i, x, d)
    y = f.solve(np.array([[2.0], [1.0]]))
    # L = [[1, 0], [.5, 1]], D = diag(2, 1): L D L^T = [[2, 1], [1, 1.5]]
    np.testing.assert_allclose(np.array([[2.0, 1.0], [1.0, 1.5]]) @ y, [[2.0], [1.0]])
    with pytest.raises(SketchError, match="negative"):
        _core.LdlFactor(p, -i, x, d)
    with pytest.raises(SketchError, match="out of range"):
        _core.LdlFactor(p, i + 5, x, d)
    with pytest.raises(SketchError, match="pivot"):
        _core.LdlFactor(p, i, x, np.array([2.0, 0.0]))
    with pytest.raises(SketchError, match="indptr"):
        _core.LdlFactor(p[:2], i, x, d)
    with pytest.raises(SketchError, match="rows"):
        f.solve(np.ones((3, 1)))


@pytest.mark.parametrize("block, max_dim", [(1, None), (1, 40), (3, 48)])
def test_lanczos_on_a_known_spectrum(block, max_dim):
    """A diagonal operator with the spectrum of a shift-invert (``1 / i``); a small basis
    forces thick restarts."""
    n, k = 700, 20
    d = 1.0 / np.arange(1, n + 1)
    perm = np.random.default_rng(3).permutation(n)
    dd = d[perm][:, None]
    theta, X = largest_eigenpairs(lambda V: dd * V, lambda V: V, n, k, block=block, max_dim=max_dim)
    np.testing.assert_allclose(theta, d[:k], rtol=1e-12)
    np.testing.assert_allclose(X.T @ X, np.eye(k), atol=1e-12)
    # each Ritz vector is a unit vector on the right coordinate
    where = np.argsort(perm)  # coordinate of the eigenvalue d[i]
    np.testing.assert_allclose(np.abs(X[where[:k], np.arange(k)]), 1.0, atol=1e-8)
    st = _eigensolver.STATS
    assert st["solves"] >= st["columns"] > k
    assert st["restarts"] > 0 or max_dim is None
    assert all(st[t] >= 0 for t in ("t_solve", "t_orth", "t_ritz"))


def test_lanczos_reports_breakdown():
    """Five distinct eigenvalues: the Krylov space is invariant after five vectors."""
    n = 600
    d = np.repeat([5.0, 4.0, 3.0, 2.0, 1.0], n // 5)[:, None]
    with pytest.raises(LanczosBreakdown):
        largest_eigenpairs(lambda V: d * V, lambda V: V, n, 8)


@pytest.fixture(scope="module")
def drawing():
    """A few-thousand-vertex mesh of three pieces, one with a hole."""
    outer = circle(round(2 * np.pi / 0.03))
    hole = 0.4 * circle(round(2 * np.pi * 0.4 / 0.03))
    box = rectangle(0.8, 0.5, 0.03) + np.array([1.3, -0.2])
    small = rectangle(0.2, 0.2, 0.03) + np.array([1.3, 0.6])
    return mesh_of(shape_from_polygons([outer, box, small], holes=[hole]), 0.03)


def m_angles(M: sp.spmatrix, X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Principal angles between the spans of ``X`` and ``Y`` in the ``M`` inner product."""

    def orth(Z: np.ndarray) -> np.ndarray:
        C = sla.cholesky(Z.T @ (M @ Z), lower=False)
        return sla.solve_triangular(C, Z.T, trans="T").T

    cos = np.linalg.svd(orth(X).T @ (M @ orth(Y)), compute_uv=False)
    return np.arccos(np.clip(cos, -1.0, 1.0))


def arpack_reference(L: sp.spmatrix, M: sp.spmatrix, k: int) -> tuple[np.ndarray, np.ndarray]:
    """ARPACK's shift-invert ``eigsh`` on the whole (block diagonal) problem."""
    sigma = -0.1 / float(M.sum())
    w, x = spla.eigsh(L.tocsc(), k=k, M=M.tocsc(), sigma=sigma, which="LM", tol=0)
    order = np.argsort(w)
    return w[order], x[:, order]


@pytest.mark.parametrize(
    "laplacian, mass, boundary",
    [
        ("intrinsic", "lumped", "neumann"),
        ("cotan", "full", "neumann"),
        ("cotan", "lumped", "dirichlet"),
    ],
)
def test_eigenpairs_equal_arpack(drawing, laplacian, mass, boundary):
    mesh = drawing
    k = 30
    w, x = ops.eigenpairs(mesh, k, laplacian=laplacian, mass=mass, boundary=boundary)
    L, M = ops.laplacian(mesh, laplacian, mass)
    if boundary == "dirichlet":
        free = ~ops._boundary_vertex_mask(mesh, L.shape[0])
        idx = np.flatnonzero(free)
        Lf, Mf = L[idx][:, idx], M[idx][:, idx]
        xf = x[idx]
        assert np.all(x[~free] == 0)
    else:
        Lf, Mf, xf = L, M, x
    assert Lf.shape[0] > 1000  # the sparse path, not the dense one
    w0, x0 = arpack_reference(Lf, Mf, k + 2)
    if boundary == "neumann":
        assert np.sum(w == 0.0) == 3  # one exact zero per piece
        np.testing.assert_allclose(w0[:3], 0.0, atol=1e-8)
    # the last index before a gap (a near-multiple pair must not be cut in two)
    gaps = np.flatnonzero(np.diff(w0) > 1e-6 * w0.max())
    kk = int(gaps[gaps < k].max()) + 1
    pos = w0[:kk] > 1e-8
    np.testing.assert_allclose(w[:kk][pos], w0[:kk][pos], rtol=1e-8)
    # the same eigenspaces: subspace angles in the M inner product
    assert m_angles(Mf, xf[:, :kk], x0[:, :kk]).max() < 1e-6
    # residuals and M-orthonormality of what eigenpairs returns
    r = Lf @ xf - (Mf @ xf) * w
    scale = np.linalg.norm(Mf @ xf, axis=0) * np.maximum(w, w[w > 0].min())
    assert np.max(np.linalg.norm(r, axis=0) / scale) < 1e-7
    np.testing.assert_allclose(xf.T @ (Mf @ xf), np.eye(k), atol=1e-9)


def test_eigenpairs_arpack_fallback(drawing, monkeypatch):
    """When the Lanczos iteration breaks down, ARPACK on the same factor gives the same
    pairs."""
    mesh = drawing
    w1, x1 = ops.eigenpairs(mesh, 12)

    def broken(*args, **kwargs):
        raise LanczosBreakdown("test")

    monkeypatch.setattr(ops, "largest_eigenpairs", broken)
    w2, x2 = ops.eigenpairs(mesh, 12)
    np.testing.assert_allclose(w2, w1, rtol=1e-9, atol=1e-12)
    M = ops.laplacian(mesh)[1]
    assert m_angles(M, x1[:, 3:], x2[:, 3:]).max() < 1e-7
