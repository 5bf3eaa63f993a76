"""The core's port of SuperLU's ``MMD_AT_PLUS_A`` order (``_core.minimum_degree_order``,
``rust/src/sparse/order.rs``) against SuperLU's own (SciPy's ``spilu(...).perm_c``, as
the eigensolver took it before), on random symmetric patterns and on the shifted
Laplacians ``eigenpairs`` factorises for corpus meshes; and ``eigenpairs`` gives the same
bits with either order."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import alphacontours as ac
from alphacontours import _core, _eigensolver
from alphacontours import operators as ops
from alphacontours.errors import SketchError
from alphacontours.shape import shape_from_polygons
from conftest import sketch_params
from test_operators import mesh_of, rectangle


def superlu_order(A: sp.spmatrix) -> np.ndarray:
    """``argsort(perm_c)`` of SuperLU's ordering as ``LDLFactor(ordering="superlu")`` takes
    it (an ILU dropping everything, symmetric mode)."""
    A = sp.csc_matrix(A, copy=True)
    A.sum_duplicates()
    return _eigensolver.minimum_degree_order(A, "superlu")


def core_order(A: sp.spmatrix) -> np.ndarray:
    A = sp.csc_matrix(A, copy=True)
    A.sum_duplicates()
    return _eigensolver.minimum_degree_order(A, "core")


def spd(P: sp.spmatrix, rng: np.random.Generator) -> sp.csc_matrix:
    """A diagonally dominant SPD matrix with the symmetrised pattern of ``P``."""
    P = sp.csr_matrix(P)
    P = ((abs(P) + abs(P.T)) != 0).astype(np.float64)
    P.setdiag(0)
    P.eliminate_zeros()
    W = sp.triu(P, 1).tocoo()
    W.data = -rng.uniform(0.1, 1.0, W.nnz)
    W = W + W.T
    d = -np.asarray(W.sum(axis=1)).ravel() + 1.0
    return (W + sp.diags(d)).tocsc()


def grid(nx: int, ny: int) -> sp.spmatrix:
    a = sp.diags([1.0, 1.0], [-1, 1], shape=(nx, nx))
    b = sp.diags([1.0, 1.0], [-1, 1], shape=(ny, ny))
    return sp.kron(a, sp.eye(ny)) + sp.kron(sp.eye(nx), b)


def patterns():
    rng = np.random.default_rng(17)
    for t in range(40):
        n = int(rng.integers(2, 300))
        density = min(1.0, rng.uniform(0.5, 8.0) / n)
        yield f"random{t}", spd(sp.random(n, n, density=density, random_state=rng), rng)
    for nx, ny in [(1, 1), (1, 7), (2, 2), (5, 9), (30, 30), (64, 3)]:
        yield f"grid{nx}x{ny}", spd(grid(nx, ny), rng)
    for t in range(6):
        sizes = rng.integers(1, 50, size=6)
        blocks = [sp.random(m, m, density=0.1, random_state=rng) for m in sizes]
        B = sp.block_diag(blocks).tolil()
        if t % 2:  # a dense row (and column, once symmetrised) joins the pieces
            B[int(rng.integers(0, B.shape[0])), :] = 1.0
        yield f"pieces{t}", spd(B.tocsr(), rng)
    yield "n1", sp.csc_matrix(np.array([[2.0]]))
    yield "diagonal", sp.diags(np.arange(1.0, 30.0)).tocsc()
    yield "clique", spd(np.ones((12, 12)), rng)
    yield "star", spd(sp.csr_matrix(np.vstack([np.ones(40), np.zeros((39, 40))])), rng)


@pytest.mark.parametrize(("name", "A"), list(patterns()), ids=[p[0] for p in patterns()])
def test_the_core_order_is_superlus(name, A):
    q = core_order(A)
    assert q.dtype == np.int64 and q.shape == (A.shape[0],)
    np.testing.assert_array_equal(q, superlu_order(A))


def test_an_unsorted_pattern_with_duplicates_orders_as_its_canonical_form():
    """``LDLFactor`` puts the matrix in canonical form first, as ``spilu`` does: the
    order is SuperLU's even for unsorted indices and duplicate entries."""
    rng = np.random.default_rng(3)
    A = spd(grid(9, 11), rng).tocoo()
    dup = sp.coo_matrix(
        (
            np.concatenate([A.data, 0.5 * A.data[:40]]),
            (np.concatenate([A.row, A.row[:40]]), np.concatenate([A.col, A.col[:40]])),
        ),
        shape=A.shape,
    )
    C = sp.csc_matrix(dup)
    # shuffle the rows within each column (an unsorted, duplicated CSC)
    perm = np.concatenate(
        [rng.permutation(np.arange(a, b)) for a, b in zip(C.indptr, C.indptr[1:])]
    )
    U = sp.csc_matrix((C.data[perm], C.indices[perm], C.indptr), shape=C.shape)
    assert not U.has_sorted_indices
    F = _eigensolver.LDLFactor(U)
    np.testing.assert_array_equal(F.order, superlu_order(A))
    np.testing.assert_array_equal(F.order, _eigensolver.LDLFactor(A, ordering="superlu").order)


def test_bad_patterns_are_sketch_errors():
    p = np.array([0, 1, 2], dtype=np.int64)
    i = np.array([0, 1], dtype=np.int64)
    assert list(_core.minimum_degree_order(p, i, 2)) == [0, 1]
    with pytest.raises(SketchError):
        _core.minimum_degree_order(p, i, 3)  # indptr of the wrong length
    with pytest.raises(SketchError):
        _core.minimum_degree_order(p, np.array([0, 2], dtype=np.int64), 2)
    with pytest.raises(SketchError):
        _core.minimum_degree_order(p, np.array([0, -1], dtype=np.int64), 2)
    with pytest.raises(SketchError):
        _core.minimum_degree_order(np.array([0, 2, 1], dtype=np.int64), i, 2)
    with pytest.raises(SketchError):
        _core.minimum_degree_order(np.array([0, 1, 5], dtype=np.int64), i, 2)
    with pytest.raises(SketchError):  # n = 2^63 - 1: refused before anything is allocated
        _core.minimum_degree_order(p, i, 2**63 - 1)
    with pytest.raises(ValueError, match="ordering"):
        _eigensolver.LDLFactor(sp.eye(3).tocsc(), ordering="colamd")


class Recorder:
    """Records the matrices ``eigenpairs`` factorises, with a given ordering."""

    def __init__(self, ordering: str):
        self.ordering = ordering
        self.matrices: list[sp.csc_matrix] = []

    def __call__(self, A):
        self.matrices.append(sp.csc_matrix(A, copy=True))
        return _eigensolver.LDLFactor(A, ordering=self.ordering)


def eigenpairs_with(monkeypatch, mesh, k: int, ordering: str):
    rec = Recorder(ordering)
    with monkeypatch.context() as m:
        m.setattr(ops, "LDLFactor", rec)
        w, x = ops.eigenpairs(mesh, k)
    return w, x, rec.matrices


def check_orders_and_bits(monkeypatch, mesh, k: int) -> None:
    w1, x1, mats = eigenpairs_with(monkeypatch, mesh, k, "core")
    w2, x2, mats2 = eigenpairs_with(monkeypatch, mesh, k, "superlu")
    assert mats, "eigenpairs factorised nothing"
    assert len(mats) == len(mats2)
    for A in mats:
        np.testing.assert_array_equal(core_order(A), superlu_order(A))
    # the same factor, so the same iteration: the same bits
    np.testing.assert_array_equal(w1, w2)
    np.testing.assert_array_equal(x1, x2)


def test_eigenpairs_are_bit_identical_with_either_order(monkeypatch):
    mesh = mesh_of(shape_from_polygons(rectangle(3.0, 1.0, 0.05)), 0.05)
    check_orders_and_bits(monkeypatch, mesh, 12)


SUBSET = (
    "alphacontours-paper/Witch_08.svg",
    "strokestrip-examples/building_SA_cluster.scap",
    "tu-berlin/81.svg",
)


@pytest.mark.shared
@pytest.mark.parametrize("path", sketch_params(SUBSET, drop_others=True))
def test_corpus_orders_and_eigenpairs(path, monkeypatch):
    """On corpus meshes (several pieces for building and 81): SuperLU's order of every
    shifted Laplacian, and the same eigenpairs bits."""
    mesh = ac.alpha_contours(ac.load(path)).triangulate()
    check_orders_and_bits(monkeypatch, mesh, 20)
