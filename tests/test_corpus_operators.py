"""Meshes and Laplacian spectra of real sketch shapes.

* Every sketch of the shared corpus (skipped without ``../shared``; the original code's
  ``.m`` files are left out: the same sketches are there as ``.svg``): the mesh of the
  alpha-contours shape is valid (positive triangles, the shape's area, every stroke sample
  a vertex, a 2-manifold with boundary) and its 10 smallest Neumann eigenpairs are finite
  and non-negative. Lumped mass and k = 10 keep the whole corpus well under a minute.
* A densely hatched disk generated here: its shape has the unit disk's spectrum.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.special import jnp_zeros

import alphacontours as ac
from alphacontours.operators import eigenpairs, laplacian
from conftest import sketch_params


def fans_per_vertex(tris: np.ndarray, nv: int) -> np.ndarray:
    """Number of triangle fans (connected through edges incident to the vertex) around
    each vertex: 1 everywhere on a 2-manifold with boundary."""
    nt = len(tris)
    corner_v = tris.ravel()  # corner 3 t + k sits at vertex tris[t, k]
    # half-edge (a -> b) of triangle t, with the corners of t at a and at b
    a = tris.ravel()
    b = tris[:, [1, 2, 0]].ravel()
    ca = np.arange(3 * nt)
    cb = (3 * np.arange(nt)[:, None] + np.array([1, 2, 0])[None, :]).ravel()
    key = np.minimum(a, b).astype(np.int64) * nv + np.maximum(a, b)
    order = np.argsort(key, kind="stable")
    sk = key[order]
    pair = np.flatnonzero(sk[1:] == sk[:-1])  # interior edge: two half-edges, h1 and h2
    h1, h2 = order[pair], order[pair + 1]
    # h1 = (a -> b) in t1, h2 = (b -> a) in t2: corners at a: ca[h1] ~ cb[h2]; at b: cb[h1] ~ ca[h2]
    rows = np.concatenate([ca[h1], cb[h1]])
    cols = np.concatenate([cb[h2], ca[h2]])
    g = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * nt, 3 * nt))
    _, label = connected_components(g, directed=False)
    pairs = np.unique(corner_v.astype(np.int64) * (3 * nt) + label)
    return np.bincount(pairs // (3 * nt), minlength=nv)


def check_mesh(mesh: ac.SketchMesh, shape: ac.SketchShape) -> None:
    v, t = mesh.vertices, mesh.triangles
    diag = float(np.hypot(*np.ptp(v, axis=0)))
    assert np.all(np.isfinite(v))
    assert np.all(mesh.triangle_areas() > 0), "every triangle counter-clockwise, non-degenerate"
    assert mesh.area == pytest.approx(shape.area, rel=1e-9)
    # every stroke sample is a mesh vertex (up to the mesher's merge tolerance)
    assert len(mesh.stroke_vertices) == len(shape.strokes)
    for s, ids in zip(shape.strokes, mesh.stroke_vertices):
        assert len(ids) == len(s)
        assert np.abs(v[ids] - s).max() <= 1e-10 * diag
    # 2-manifold with boundary: every directed edge once, every edge in <= 2 triangles,
    # and one fan of triangles around every vertex (no pinch, no bow tie)
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    assert len(np.unique(e, axis=0)) == len(e)
    _und, cnt = np.unique(np.sort(e, axis=1), axis=0, return_counts=True)
    assert cnt.max() <= 2
    assert np.all(np.bincount(t.ravel(), minlength=len(v)) > 0), "no orphan vertex"
    fans = fans_per_vertex(t, len(v))
    assert fans.max() == 1, f"{int(np.sum(fans > 1))} non-manifold vertices"
    # the boundary loops are exactly the boundary edges, and bound the mesh's area
    assert len(mesh.boundary_edges) == int(np.sum(cnt == 1))
    loop_area = 0.0
    for lp in mesh.boundary_loops:
        p, q = v[lp], v[np.roll(lp, -1)]
        loop_area += 0.5 * float(np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]))
    assert loop_area == pytest.approx(mesh.area, rel=1e-9)


@pytest.mark.shared
@pytest.mark.parametrize("path", sketch_params())
def test_corpus_mesh_and_spectrum(path):
    shape = ac.alpha_contours(ac.load(path))
    mesh = shape.triangulate()
    check_mesh(mesh, shape)
    assert mesh.info["outside_samples"] == 0
    w, x = eigenpairs(mesh, 10)
    assert w.shape == (10,) and x.shape == (mesh.n_vertices, 10)
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(x))
    assert np.all(np.diff(w) >= 0)
    assert w.min() >= -1e-8 * max(w.max(), 0.0)
    # the pairs are consistent: M-orthonormal, and each eigenvalue is its vector's
    # Rayleigh quotient, with the Dirichlet energy summed edge by edge (x^T L x itself
    # loses ~1e-8 to cancellation with cotangent weights up to 1e7: the constants of tiny
    # components come out at -4e-8 instead of 0)
    L, M = laplacian(mesh)  # the default pair: intrinsic, necks widened
    np.testing.assert_allclose(x.T @ (M @ x), np.eye(10), atol=1e-8)
    scale = max(float(w.max()), 1e-300)
    np.testing.assert_allclose(dirichlet_energy(L, x), w, rtol=1e-8, atol=1e-12 * scale)


def dirichlet_energy(L: sp.spmatrix, x: np.ndarray) -> np.ndarray:
    """``x_j^T L x_j`` for each column, as ``sum over edges -L_ij (x_i - x_j)^2``."""
    c = sp.triu(L, k=1).tocoo()
    d = x[c.row] - x[c.col]
    return np.einsum("e,ej,ej->j", -c.data, d, d)


# -- a densely hatched disk ------------------------------------------------------------


def neumann_disk(k: int) -> np.ndarray:
    """The first ``k`` non-zero Neumann eigenvalues of the unit disk: squares of the
    zeros of J_m' (m >= 1 twice: cos and sin)."""
    w = [z * z for z in jnp_zeros(0, 6)]
    for m in range(1, 12):
        w += [z * z for z in jnp_zeros(m, 6)] * 2
    return np.sort(w)[:k]


def hatched_disk(n_hatch: int = 60, jitter: float = 0.003, seed: int = 0) -> list[np.ndarray]:
    """The unit circle drawn by two jittered open strokes (each a little over half the
    circle, overlapping at both ends) and ``n_hatch`` slightly tilted, jittered parallel
    hatching strokes across it (spacing 2 / (n_hatch + 1), well below alpha)."""
    rng = np.random.default_rng(seed)
    strokes = []
    for t0 in (0.0, np.pi):
        t = np.linspace(t0 - 0.25, t0 + np.pi + 0.25, 300)
        r = 1.0 + jitter * np.sin(7 * t + t0) + 0.3 * jitter * rng.standard_normal(len(t))
        strokes.append(np.c_[r * np.cos(t), r * np.sin(t)])
    for y in np.linspace(-1.0, 1.0, n_hatch + 2)[1:-1]:
        half = np.sqrt(1.0 - y * y)
        x = np.linspace(-half, half, max(2, int(40 * half)))
        yy = y + 0.01 * x + 0.3 * jitter * rng.standard_normal(len(x))
        strokes.append(np.c_[0.985 * x, yy])
    return strokes


def test_hatched_disk_has_the_disk_spectrum():
    shape = ac.alpha_contours(ac.Sketch.from_polylines(hatched_disk()))
    spacing = 2.0 / 61
    assert shape.alpha > spacing  # the hatching is alpha-dense: the shape is one disk
    assert len(shape.exteriors) == 1 and not shape.interiors
    assert shape.area == pytest.approx(np.pi, rel=0.02)
    mesh = shape.triangulate()
    check_mesh(mesh, shape)
    w, x = eigenpairs(mesh, 9)
    assert w[0] == 0.0 and np.ptp(x[:, 0]) == 0.0  # the constant, exactly
    ref = neumann_disk(8)
    err = np.abs(w[1:] / ref - 1)
    assert err.max() < 0.05, err
