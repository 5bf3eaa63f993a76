"""The intrinsic Delaunay Laplacian of the Rust core (``rust/src/operators``) against the
reference, ``robust_laplacian.mesh_laplacian`` (geometry-central's tufted Laplacian).

The core follows geometry-central's edge order, representative half-edges, flip queue and
Delaunay tolerance, and evaluates the same formulas in the same order: on every mesh
tried its off-diagonal entries and its mass are *bit for bit* those of the reference (the
same edges flip, near-ties included). The diagonal is minus the row sum of the
off-diagonal entries in both, summed in column order by the core and in scipy's order for
the reference: they differ by round-off, at most 2.1e-16 of ``max |L|`` measured on
Witch_08, Fox_07, Koala, DR_05 and gen25k. The tolerances below are ``TOL_L = 1e-13`` of
``max |L|`` (entry-wise, the diagonal included) and exact equality for the off-diagonal
entries and ``M``. With ``mollify_factor = 0`` a needle whose Heron area rounds to 0 has
infinite weights: the reference's diagonal is then NaN, the core's infinite (see
:func:`compare`).
"""

from __future__ import annotations

import types

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.spatial import Delaunay

import alphacontours as ac
from alphacontours import _core
from alphacontours.errors import AlphaContoursError, SketchError
from alphacontours.operators import INTRINSIC_BACKENDS, laplacian, laplacian_matrix
from conftest import sketch_params

pytest.importorskip("robust_laplacian")

#: Entry-wise tolerance on ``L``, relative to ``max |L|`` (measured: <= 2.1e-16).
TOL_L = 1e-13
MOLLIFY = (1e-3, 1e-5, 0.0)
CORPUS = (
    "alphacontours-paper/Witch_08.svg",
    "alphacontours-paper/Fox_07.svg",
    "alphacontours-paper/Koala.svg",
    "alphacontours-paper/Penguin.svg",
    "alphacontours-paper/fish.scap",
)


def mesh_of(v: np.ndarray, t: np.ndarray):
    """A mesh-like object, triangles turned counter-clockwise."""
    v = np.asarray(v, dtype=np.float64)
    t = np.asarray(t, dtype=np.int64).copy()
    e1, e2 = v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]
    cw = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    t[cw] = t[cw][:, [0, 2, 1]]
    return types.SimpleNamespace(vertices=v, triangles=t, stroke_vertices=[])


def both(mesh, mollify_factor: float):
    rust = laplacian(mesh, mollify_factor=mollify_factor, necks="keep", backend="rust")
    ref = laplacian(mesh, mollify_factor=mollify_factor, necks="keep", backend="robust_laplacian")
    return rust, ref


def compare(mesh, mollify_factor: float) -> float:
    """Check the core against the reference; return ``max |dL| / max |L|``."""
    (L, M), (L0, M0) = both(mesh, mollify_factor)
    assert L.shape == L0.shape and M.shape == M0.shape
    finite = np.isfinite(L0.data).all()
    if not finite:
        # mollify_factor = 0 on a needle whose Heron area rounds to 0: infinite weights.
        # The reference's diagonal is then NaN (inf - inf in its own diagonal, which it
        # subtracts), the core's is -(sum of the row); the off-diagonal entries still agree.
        assert mollify_factor == 0.0
    off, off0 = sp.triu(L, 1).tocsr(), sp.triu(L0, 1).tocsr()
    off.eliminate_zeros()
    off0.eliminate_zeros()
    assert (off.indptr == off0.indptr).all() and (off.indices == off0.indices).all()
    same = (off.data == off0.data) | (np.isnan(off.data) & np.isnan(off0.data))
    assert same.all(), f"{(~same).sum()} off-diagonal entries differ"
    assert np.array_equal(M.diagonal(), M0.diagonal()), "the lumped masses differ"
    if not finite:
        return 0.0
    scale = abs(L0).max()
    err = abs(L - L0).max() / scale
    assert err <= TOL_L, err
    # the contract: symmetric, off-diagonal <= the flip tolerance, diagonal = -row sum
    assert abs(L - L.T).max() == 0
    assert (L - sp.diags(L.diagonal())).max() <= 1e-6
    rowsum = np.asarray((L - sp.diags(L.diagonal())).sum(axis=1)).ravel()
    np.testing.assert_allclose(L.diagonal(), -rowsum, rtol=0, atol=1e-15 * scale)
    return err


@pytest.mark.parametrize("path", sketch_params(CORPUS, drop_others=True))
def test_corpus_meshes_match_the_reference(path):
    mesh = ac.alpha_contours(ac.load(path)).triangulate()
    for mf in MOLLIFY:
        compare(mesh, mf)


def random_delaunay(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Delaunay triangulation of random points: slivers on the convex hull, whose
    boundary edges face obtuse angles (they flip on the cover)."""
    rng = np.random.default_rng(seed)
    p = rng.random((n, 2))
    return p, Delaunay(p).simplices


def test_obtuse_boundary_triangles_flip_on_the_cover():
    v, t = random_delaunay(400, 1)
    mesh = mesh_of(v, t)
    out = _core.intrinsic_laplacian(mesh.vertices, mesh.triangles, 0.0)
    assert out["flips"] > 0  # the hull's obtuse triangles, nothing else is non-Delaunay
    for mf in MOLLIFY:
        compare(mesh, mf)


def test_non_delaunay_meshes_with_needles():
    rng = np.random.default_rng(7)
    # a jittered grid with random diagonals (many interior flips) ...
    nx, ny = 30, 20
    x, y = np.meshgrid(np.arange(nx + 1.0), np.arange(ny + 1.0))
    v = np.c_[x.ravel(), y.ravel()] + rng.uniform(-0.3, 0.3, ((nx + 1) * (ny + 1), 2))
    tris = []
    for j in range(ny):
        for i in range(nx):
            a, b = j * (nx + 1) + i, j * (nx + 1) + i + 1
            c, d = a + nx + 1, b + nx + 1
            tris += [[a, b, d], [a, d, c]] if rng.random() < 0.5 else [[a, b, c], [b, d, c]]
    # ... and a fan of needles: points 1e-9 and 1e-6 off the bottom row's edges
    t = np.asarray(tris)
    for k, h in enumerate([1e-9, 1e-6, 1e-3]):
        a, b = 2 * k + 1, 2 * k + 2
        v = np.vstack([v, 0.5 * (v[a] + v[b]) + [0.0, -h]])
        t = np.vstack([t, [[a, len(v) - 1, b]]])
    mesh = mesh_of(v, t)
    flips = [
        _core.intrinsic_laplacian(mesh.vertices, mesh.triangles, mf)["flips"] for mf in MOLLIFY
    ]
    assert min(flips) > 50
    for mf in MOLLIFY:
        compare(mesh, mf)


def test_non_manifold_meshes_fall_back():
    v = np.array([[0, 0], [1, 0], [0.5, 1], [0.5, -1], [0.2, 2.0]], dtype=float)
    # three triangles on the edge (0, 1), all counter-clockwise
    mesh = mesh_of(v, [[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    assert "unsupported" in _core.intrinsic_laplacian(mesh.vertices, mesh.triangles, 1e-3)
    L, M = laplacian(mesh, necks="keep")  # auto: robust_laplacian
    L0, M0 = laplacian(mesh, necks="keep", backend="robust_laplacian")
    assert abs(L - L0).max() == 0 and abs(M - M0).max() == 0
    with pytest.raises(AlphaContoursError, match="does not handle"):
        laplacian(mesh, necks="keep", backend="rust")


def test_backend_option():
    assert INTRINSIC_BACKENDS == ("auto", "rust", "robust_laplacian")
    mesh = mesh_of(*random_delaunay(50, 3))
    with pytest.raises(SketchError, match="backend"):
        laplacian(mesh, backend="igl")
    with pytest.raises(SketchError, match="backend"):
        laplacian_matrix(mesh, "cotan", backend="nope")
    L = laplacian_matrix(mesh, necks="keep")
    L1 = laplacian_matrix(mesh, necks="keep", backend="rust")
    assert abs(L - L1).max() == 0
    with pytest.raises(SketchError):
        _core.intrinsic_laplacian(mesh.vertices, mesh.triangles + 100, 1e-3)
    with pytest.raises(SketchError):
        _core.intrinsic_laplacian(mesh.vertices, mesh.triangles, -1.0)


def test_unused_vertices_match_the_reference():
    v, t = random_delaunay(60, 5)
    v = np.vstack([v, [[3.0, 3.0], [4.0, 4.0]]])  # two vertices in no triangle
    compare(mesh_of(v, t), 1e-3)
