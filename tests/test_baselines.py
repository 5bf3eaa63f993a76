"""Baselines: classical alpha shape, point-cloud, raster Laplacians and the Crust."""

from __future__ import annotations

import importlib
import json

import numpy as np
import pytest
import scipy.sparse as sp

from alphacontours import SketchError, shape_from_polygons
from alphacontours.baselines import (
    as_domain,
    classical_alpha_shape,
    crust,
    point_cloud_laplacian,
    raster_laplacian,
)
from alphacontours.harmonic import harmonic_interpolation
from alphacontours.heat import heat


def importable(name: str) -> bool:
    try:
        importlib.import_module(name)
    except ImportError:
        return False
    return True


HAVE_CGAL = importable("CGAL.CGAL_Alpha_shape_2")
HAVE_ROBUST = importable("robust_laplacian")

#: A few corpus sketches whose original-code JSON records the peers' classical alpha area.
REFERENCE_JSON = [
    "alphacontours-paper__hand.json",
    "alphacontours-paper__Flower_fig4.json",
    "alphacontours-paper__Letter_A.json",
    "strokestrip-examples__phone.json",
    "tu-berlin__4.json",
]


def reference(shared, name):
    d = json.loads((shared / "reference" / "original_cpp" / name).read_text())
    curves = [np.asarray(c, dtype=float).reshape(-1, 2) for c in d["curves"]]
    return curves, float(d.get("peers_python_alpha", d["alpha"])), d


@pytest.mark.parametrize("name", REFERENCE_JSON)
def test_alpha_shape_area_matches_peers(shared, name):
    curves, alpha, d = reference(shared, name)
    a = classical_alpha_shape(curves, alpha)
    ref = d["peers_classical_alpha_shape_area"]
    assert abs(a.area - ref) <= 1e-9 * ref
    assert a.n_vertices == len(np.unique(np.concatenate(curves), axis=0))
    # the stroke map reproduces every sample
    for c, ids in zip(curves, a.stroke_vertices):
        np.testing.assert_array_equal(a.vertices[ids], c)


@pytest.mark.skipif(not HAVE_CGAL, reason="the CGAL Python bindings are not installed")
@pytest.mark.parametrize("name", REFERENCE_JSON[:2])
def test_cgal_regularized_matches_scipy(shared, name):
    curves, alpha, d = reference(shared, name)
    a = classical_alpha_shape(curves, alpha, backend="cgal")
    b = classical_alpha_shape(curves, alpha)
    assert abs(a.area - d["peers_classical_alpha_shape_area"]) <= 1e-9 * a.area
    key = lambda t: {tuple(sorted(r)) for r in t.tolist()}  # noqa: E731
    assert key(a.triangles) == key(b.triangles)


def test_alpha_shape_of_a_grid():
    g = np.stack(np.meshgrid(np.arange(6.0), np.arange(4.0)), axis=-1).reshape(-1, 2)
    far = np.array([[20.0, 20.0]])
    a = classical_alpha_shape(np.r_[g, far], 0.75)  # unit squares: R = sqrt(2)/2 < 0.75
    assert a.area == pytest.approx(15.0, rel=1e-12)
    assert a.info["isolated_vertices"] == 1
    assert len(a.boundary_edges) == 2 * (5 + 3)
    assert classical_alpha_shape(g, 0.7).area == 0.0  # no triangle that small
    # an alpha shape is a domain: heat conserves mass, harmonic interpolation works
    res = heat(a, (0.0, 0.0), 1.0, steps=10)
    assert res.total_heat == pytest.approx(1.0, rel=1e-12)
    assert res.u[-1] == 0.0  # the isolated vertex gets nothing
    h = harmonic_interpolation(a, [[0, 0], [5, 3]], [0.0, 1.0])
    assert np.isnan(h.u[-1]) and np.all(np.isfinite(h.u[:-1]))
    with pytest.raises(SketchError, match="alpha"):
        classical_alpha_shape(g)


def test_raster_pixels_and_laplacian():
    strokes = [np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 6.0]]), np.array([[3.0, 4.0]])]
    alpha = 1.3
    for conn in (4, 8):
        dom = raster_laplacian(strokes, alpha, resolution=64, connectivity=conn)
        x0, y0, h, nx, ny = dom.info["grid"]
        # brute force: every pixel centre within alpha of a segment (or of the dot)
        ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
        c = np.c_[x0 + (ix.ravel() + 0.5) * h, y0 + (iy.ravel() + 0.5) * h]

        def dseg(a, b, c=c):
            t = np.clip(((c - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
            return np.hypot(*(c - a - t[:, None] * (b - a)).T)

        d = np.minimum.reduce(
            [
                dseg(np.array([0.0, 0]), np.array([10.0, 0])),
                dseg(np.array([10.0, 0]), np.array([10.0, 6])),
                np.hypot(*(c - [3.0, 4.0]).T),
            ]
        )
        expect = {tuple(p) for p in c[d <= alpha].round(9).tolist()}
        assert {tuple(p) for p in dom.vertices.round(9).tolist()} == expect
        L = dom.L
        assert abs(L - L.T).max() < 1e-15
        np.testing.assert_allclose(L @ np.ones(dom.n_vertices), 0, atol=1e-12)
        assert (L - sp.diags(L.diagonal())).max() <= 0
        np.testing.assert_allclose(dom.M.diagonal(), h * h)
        # consistency: -M^-1 L (x^2 + y^2) = 4 at pixels with all 8 neighbours
        f = (dom.vertices**2).sum(1)
        deg = np.diff(L.indptr) - 1
        inner = deg == (4 if conn == 4 else 8)
        lap = -(L @ f) / dom.M.diagonal()
        np.testing.assert_allclose(lap[inner], 4.0, rtol=1e-9)
        # every sample maps to a pixel within alpha + h
        for s, ids in zip(strokes, dom.stroke_vertices):
            assert np.hypot(*(dom.vertices[ids] - s).T).max() <= h
    # the dot is a separate component: heat from the L does not reach it
    res = heat(dom, (0.0, 0.0), 5.0, steps=10)
    assert np.all(res.strokes[1] == 0.0) and np.all(res.strokes[0] > 0)


def test_raster_default_alpha_from_shape():
    shape = shape_from_polygons(
        np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float), strokes=[[[1, 1], [3, 3]]], alpha=0.5
    )
    dom = raster_laplacian(shape, resolution=32)
    assert dom.info["alpha"] == 0.5
    with pytest.raises(SketchError, match="needs strokes"):
        raster_laplacian(np.zeros((3, 2)), 1.0)


@pytest.mark.skipif(not HAVE_ROBUST, reason="robust-laplacian is not installed")
def test_point_cloud_laplacian():
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    strokes = [np.c_[np.cos(t), np.sin(t)], np.c_[np.cos(t), np.sin(t)][:20]]  # duplicates
    dom = point_cloud_laplacian(strokes)
    assert dom.n_vertices == 200 and dom.kind == "point_cloud"
    L = dom.L
    assert abs(L - L.T).max() < 1e-12
    np.testing.assert_allclose(L @ np.ones(200), 0, atol=1e-10)
    np.testing.assert_array_equal(dom.stroke_vertices[1], dom.stroke_vertices[0][:20])
    res = heat(dom, (1.0, 0.0), 0.1, steps=10)
    assert res.total_heat == pytest.approx(1.0, rel=1e-10)
    assert np.all(res.u >= 0)


def test_point_cloud_without_package(monkeypatch):
    import builtins

    real = builtins.__import__

    def fake(name, *a, **k):
        if name == "robust_laplacian":
            raise ImportError("no")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(ImportError, match="pip install"):
        point_cloud_laplacian(np.random.default_rng(0).random((10, 2)))


def test_crust_of_a_sampled_curve():
    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    r = 1 + 0.3 * np.cos(3 * t)
    pts = np.c_[r * np.cos(t), r * np.sin(t)]
    e = crust(pts)
    expect = {tuple(sorted((i, (i + 1) % 60))) for i in range(60)}
    assert {tuple(x) for x in e.tolist()} == expect
    # duplicates map to the first occurrence; strokes are stacked
    e2 = crust([pts[:30], pts[29:], pts[:1]])
    assert e2.max() < 61 and len(e2) == 60


def test_as_domain_errors():
    with pytest.raises(SketchError, match="expected a SketchShape"):
        as_domain(np.zeros((3, 2)))
