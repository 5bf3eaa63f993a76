"""Harmonic interpolation (alphacontours.harmonic, paper Fig. 21)."""

from __future__ import annotations

import numpy as np
import pytest

from alphacontours import SketchError, shape_from_polygons, triangulate_shape
from alphacontours.cli import main
from alphacontours.harmonic import HarmonicInterpolator, harmonic_figure, harmonic_interpolation


def rect(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


@pytest.fixture(scope="module")
def square_mesh():
    t = np.linspace(0.1, 0.9, 9)
    shape = shape_from_polygons(rect(0, 0, 2, 1), strokes=[np.c_[2 * t, t]])
    return triangulate_shape(shape, quality=30.0, max_area=0.004)


def test_reproduces_linear_function_on_a_square(square_mesh):
    v = square_mesh.vertices
    b = square_mesh.boundary_vertices
    f = 0.7 * v[:, 0] - 1.3 * v[:, 1] + 0.25
    res = harmonic_interpolation(square_mesh, b, f[b])
    assert len(res.vertices) == len(b)
    np.testing.assert_allclose(res.u, f, atol=1e-12)
    np.testing.assert_allclose(res.strokes[0], f[square_mesh.stroke_vertices[0]], atol=1e-12)


def test_dirichlet_values_exact_and_maximum_principle(square_mesh):
    pts = np.array([[0.1, 0.1], [1.9, 0.9], [1.0, 0.5], [0.3, 0.8]])
    vals = np.array([-1.0, 2.0, 0.5, 1.25])
    res = harmonic_interpolation(square_mesh, pts, vals, radius=0.0)  # single nodes
    nearest = [int(np.argmin(np.hypot(*(square_mesh.vertices - p).T))) for p in pts]
    np.testing.assert_array_equal(np.sort(res.vertices), np.sort(nearest))
    for p, val in zip(nearest, vals):
        assert res.u[p] == val  # exactly
    assert np.all(res.u >= vals.min() - 1e-12) and np.all(res.u <= vals.max() + 1e-12)
    # harmonic: L u = 0 at the free vertices
    from alphacontours.operators import cotan_laplacian

    r = cotan_laplacian(square_mesh) @ res.u
    free = np.setdiff1d(np.arange(square_mesh.n_vertices), res.vertices)
    assert np.abs(r[free]).max() < 1e-12


def test_interpolator_factor_once_solve_many(square_mesh):
    c = np.array([0, 5, 17, 40])
    interp = HarmonicInterpolator(square_mesh, c)
    a, b = np.array([1.0, 0, 0, 0]), np.array([0.0, 2, -1, 3])
    ua, ub = interp.solve(a), interp.solve(b)
    both = interp.solve(np.c_[a, b])
    np.testing.assert_allclose(both, np.c_[ua, ub], atol=1e-14)
    np.testing.assert_allclose(interp.solve(a + 2 * b), ua + 2 * ub, atol=1e-12)
    # constants are reproduced
    np.testing.assert_allclose(interp.solve(np.full(4, 3.5)), 3.5, atol=1e-12)


def test_component_without_values_is_nan():
    mesh = triangulate_shape(
        shape_from_polygons([rect(0, 0, 1, 1), rect(2, 0, 3, 1)]), quality=30.0, max_area=0.02
    )
    res = harmonic_interpolation(mesh, [[0.0, 0.0], [1.0, 1.0]], [0.0, 1.0])
    right = mesh.vertices[:, 0] > 1.5
    assert np.all(np.isnan(res.u[right]))
    assert np.all(np.isfinite(res.u[~right]))


def test_bad_input(square_mesh):
    with pytest.raises(SketchError, match="one value per centre"):
        harmonic_interpolation(square_mesh, [[0, 0], [1, 1]], [1.0])
    with pytest.raises(SketchError, match="one value per point"):
        harmonic_interpolation(square_mesh, [0, 1], [1.0])
    with pytest.raises(SketchError, match="different values"):
        harmonic_interpolation(square_mesh, [0, 0], [1.0, 2.0])
    with pytest.raises(SketchError, match="at least one"):
        HarmonicInterpolator(square_mesh, [])
    with pytest.raises(SketchError, match="NaN"):
        harmonic_interpolation(square_mesh, [[0, 0]], [np.nan])
    with pytest.raises(SketchError, match="outside the sketch's bounding box"):
        harmonic_interpolation(square_mesh, [[0, 0], [99999, 99999]], [0.0, 1.0])
    with pytest.raises(SketchError, match="radius"):
        harmonic_interpolation(square_mesh, [[0, 0]], [1.0], radius=-1.0)
    # same value twice on one vertex is fine; overlapping discs: nearest centre wins
    res = harmonic_interpolation(square_mesh, [0, 0, 5], [1.0, 1.0, 0.0])
    assert len(res.vertices) == 2
    res = harmonic_interpolation(
        square_mesh, [[0, 0], [0.05, 0], [2, 1]], [1.0, 2.0, 0.0], radius=0.2
    )
    v = square_mesh.vertices[res.regions[0]]
    assert np.all(np.hypot(*v.T) <= np.hypot(*(v - [0.05, 0]).T))


def test_values_on_discs_and_circles(square_mesh):
    """Fig. 21: a value on a disc reaches far, a value on a single vertex does not."""
    v = square_mesh.vertices
    pts, vals = np.array([[0.2, 0.5], [1.8, 0.5]]), [0.0, 1.0]
    disc = harmonic_interpolation(square_mesh, pts, vals, radius=0.15)
    for reg, c, val in zip(disc.regions, pts, vals):
        assert len(reg) > 5 and np.all(np.hypot(*(v[reg] - c).T) <= 0.15)
        assert np.all(disc.u[reg] == val)
    mid = np.abs(v[:, 0] - 1.0) < 0.1
    assert disc.u[mid].mean() == pytest.approx(0.5, abs=0.05)  # symmetric set-up
    # spread: the middle half of the values covers a good part of [0, 1]
    q1, q3 = np.percentile(disc.u, [25, 75])
    point = harmonic_interpolation(square_mesh, pts, vals, radius=0.0)
    p1, p3 = np.percentile(point.u, [25, 75])
    assert q3 - q1 > 0.5 and q3 - q1 > (p3 - p1) + 0.1
    circ = harmonic_interpolation(square_mesh, pts, vals, radius=0.15, region="circle")
    for reg, c in zip(circ.regions, pts):
        d = np.hypot(*(v[reg] - c).T)
        assert len(reg) >= 4 and np.all(np.abs(d - 0.15) < 0.05)


def test_snapping_warns_far_from_the_shape():
    from alphacontours.domain import SnapWarning

    ring = shape_from_polygons(rect(0, 0, 10, 10), holes=[rect(2, 2, 8, 8)], alpha=0.5)
    mesh = triangulate_shape(ring)
    with pytest.warns(SnapWarning, match=r"value 1 \(5, 5\) is 4.243 units from the shape"):
        harmonic_interpolation(ring, [[1, 1], [5, 5]], [0.0, 1.0], radius=0.0)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        harmonic_interpolation(mesh, [[1, 1], [9, 9]], [0.0, 1.0])  # inside: no warning


def test_figure_and_cli(square_mesh, tmp_path, capsys):
    res = harmonic_interpolation(square_mesh, [[0, 0], [2, 1]], [0.0, 1.0])
    harmonic_figure(res).savefig(tmp_path / "a.png", dpi=40)
    assert (tmp_path / "a.png").stat().st_size > 1000

    import alphacontours as ac

    th = np.linspace(0, 2 * np.pi, 80, endpoint=False)
    circle = np.c_[50 + 40 * np.cos(th), 50 + 40 * np.sin(th)]
    y = np.linspace(20.0, 80.0, 31)
    sk = tmp_path / "s.json"
    ac.Sketch.from_polylines(
        [circle, np.c_[np.full_like(y, 50.0), y]], closed=[True, False]
    ).save_json(sk)
    out = tmp_path / "h.png"
    args = ["harmonic", str(sk), "--value", "10,50,0", "--value", "90,50,1", "-o", str(out)]
    assert main(args) == 0
    assert out.stat().st_size > 1000
    js = tmp_path / "h.json"
    assert main([*args[:-1], str(js)]) == 0
    import json

    doc = json.loads(js.read_text())
    assert sorted(set(doc["values"])) == [0.0, 1.0]
    with pytest.raises(SystemExit) as e:
        main(["harmonic", str(sk), "--value", "10,50", "-o", str(out)])
    assert e.value.code == 2
    assert "X,Y,V" in capsys.readouterr().err
