"""Heat flow from a point source (alphacontours.heat, paper Fig. 20)."""

from __future__ import annotations

import numpy as np
import pytest

from alphacontours import SketchError, shape_from_polygons, triangulate_shape
from alphacontours.baselines import as_domain
from alphacontours.cli import main
from alphacontours.heat import HeatSolver, heat, heat_figure
from alphacontours.operators import mass_matrix


def rect(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


@pytest.fixture(scope="module")
def square_mesh():
    """The unit square with a diagonal stroke of samples, ~400 vertices."""
    t = np.linspace(0.1, 0.9, 9)
    shape = shape_from_polygons(rect(0, 0, 1, 1), strokes=[np.c_[t, t]])
    return triangulate_shape(shape, quality=30.0, max_area=0.003)


@pytest.fixture(scope="module")
def two_squares():
    """Two disjoint squares (two connected components)."""
    shape = shape_from_polygons([rect(0, 0, 1, 1), rect(2, 0, 3, 1)])
    return triangulate_shape(shape, quality=30.0, max_area=0.01)


def test_mass_is_conserved_and_positive(square_mesh):
    res = heat(square_mesh, (0.3, 0.6), 0.05, steps=40, keep_history=True)
    m = mass_matrix(square_mesh).diagonal()
    totals = res.history @ m
    np.testing.assert_allclose(totals, 1.0, rtol=1e-12)
    assert res.total_heat == pytest.approx(1.0, rel=1e-12)
    # M-matrix (Delaunay, no obtuse boundary angle): strictly positive after one step
    assert np.all(res.history[1:] > 0)
    # the maximum decreases (discrete maximum principle for a point source)
    assert np.all(np.diff(res.history.max(axis=1)) < 0)


def test_full_mass_conserves_too(square_mesh):
    res = heat(square_mesh, 5, 0.05, steps=10, mass="full")
    M = mass_matrix(square_mesh, "full")
    assert float(np.ones(square_mesh.n_vertices) @ (M @ res.u)) == pytest.approx(1.0, rel=1e-12)
    assert res.total_heat == pytest.approx(1.0, rel=1e-12)


def test_converges_to_constant(square_mesh):
    # lambda_1 = pi^2 on the unit square: after t = 5 the transient is ~ e^-49 (implicit
    # Euler with dt = 0.1 damps it by (1 + 0.99)^-50)
    res = heat(square_mesh, (0.9, 0.1), 5.0, steps=50)
    np.testing.assert_allclose(res.u, 1.0 / square_mesh.area, rtol=1e-9)


def test_other_component_stays_cold(two_squares):
    res = heat(two_squares, (0.5, 0.5), 3.0, steps=30)
    right = two_squares.vertices[:, 0] > 1.5
    assert np.all(res.u[right] == 0.0)
    np.testing.assert_allclose(res.u[~right], 1.0, rtol=1e-8)  # area of the left square: 1


def test_source_snapping_and_stroke_values(square_mesh):
    p = np.array([0.31, 0.29])
    res = heat(square_mesh, p, 0.01, steps=5)
    d = np.hypot(*(square_mesh.vertices - p).T)
    assert res.source_vertex == int(np.argmin(d))
    res2 = heat(square_mesh, res.source_vertex, 0.01, steps=5)
    np.testing.assert_array_equal(res.u, res2.u)
    assert len(res.strokes) == 1
    np.testing.assert_array_equal(res.strokes[0], res.u[square_mesh.stroke_vertices[0]])
    # the source is the hottest point; heat is symmetric about the stroke's diagonal line
    assert int(np.argmax(res.u)) == res.source_vertex


def test_solver_factor_once_matches_manual_steps(square_mesh):
    dom = as_domain(square_mesh)
    solver = HeatSolver(dom, 0.002)
    u0, load0 = solver.point_source(7)
    u, hist = solver.run(u0, 3, load0=load0, keep=True)
    A = (dom.M + 0.002 * dom.L).toarray()
    ref = np.linalg.solve(A, load0)
    ref = np.linalg.solve(A, dom.M @ ref)
    ref = np.linalg.solve(A, dom.M @ ref)
    np.testing.assert_allclose(u, ref, rtol=1e-10, atol=1e-14)
    assert hist.shape == (4, dom.n_vertices)


def test_shape_input_and_figure(square_mesh, tmp_path):
    t = np.linspace(0.1, 0.9, 9)
    shape = shape_from_polygons(rect(0, 0, 1, 1), strokes=[np.c_[t, t]])
    res = heat(shape, (0.5, 0.5), 0.01, steps=5)
    assert res.mesh is not None and res.mesh.n_vertices == res.u.size
    fig = heat_figure(res, strokes=shape.strokes)
    fig.savefig(tmp_path / "h.png", dpi=40)
    assert (tmp_path / "h.png").stat().st_size > 1000


@pytest.mark.parametrize(
    "kw, msg",
    [
        ({"source": (0.5, 0.5), "t": -1.0}, "positive time"),
        ({"source": (0.5, 0.5), "t": 1.0, "steps": 0}, "steps"),
        ({"source": 10**9, "t": 1.0}, "out of range"),
        ({"source": (0.5, np.nan), "t": 1.0}, "finite point"),
        ({"source": (1, 2, 3), "t": 1.0}, "finite point"),
    ],
)
def test_bad_input(square_mesh, kw, msg):
    with pytest.raises(SketchError, match=msg):
        heat(square_mesh, **kw)


def sketch_file(tmp_path):
    import alphacontours as ac

    th = np.linspace(0, 2 * np.pi, 80, endpoint=False)
    circle = np.c_[50 + 40 * np.cos(th), 50 + 40 * np.sin(th)]
    y = np.linspace(20.0, 80.0, 31)
    lines = [np.c_[np.full_like(y, x), y] for x in (35.0, 50.0, 65.0)]
    p = tmp_path / "s.json"
    ac.Sketch.from_polylines([circle, *lines], closed=[True, False, False, False]).save_json(p)
    return p


def test_cli(tmp_path, capsys):
    sk = sketch_file(tmp_path)
    out = tmp_path / "heat.png"
    assert main(["heat", str(sk), "--source", "50,50", "--time", "50", "-o", str(out)]) == 0
    assert out.stat().st_size > 1000
    assert "total heat 1" in capsys.readouterr().out
    npz = tmp_path / "heat.npz"
    assert main(["heat", str(sk), "--source", "50,50", "--steps", "5", "-o", str(npz)]) == 0
    with np.load(npz) as z:
        assert z["u"].shape == (len(z["vertices"]),)
        assert z["stroke_offsets"][-1] == len(z["strokes"])
    with pytest.raises(SystemExit) as e:
        main(["heat", str(sk), "--source", "50", "-o", str(out)])
    assert e.value.code == 2
    with pytest.raises(SystemExit) as e:
        main(["heat", str(sk), "--source", "50,50", "-o", str(tmp_path / "x.txt")])
    assert e.value.code == 2
    assert "unknown output format" in capsys.readouterr().err
