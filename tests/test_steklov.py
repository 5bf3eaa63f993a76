"""Tests of alphacontours.steklov: BEM Steklov spectra, harmonic extension."""

from __future__ import annotations

import importlib
import warnings

import numpy as np
import pytest
import scipy.linalg as sla

from alphacontours.errors import SketchError
from alphacontours.mesh import triangulate_shape
from alphacontours.shape import Contour, SketchShape, shape_from_polygons
from alphacontours.steklov import (
    BoundaryElements,
    SteklovOperator,
    boundary_elements,
    fem_steklov_eigenpairs,
    harmonic_extension,
    layer_potentials,
    steklov,
    steklov_eigenpairs,
)
from test_mesh import circle, sliver_shape, square


def disk_steklov(k: int, r: float = 1.0) -> np.ndarray:
    """0, 1, 1, 2, 2, ... divided by r."""
    return np.array([0.0] + [m for m in range(1, k) for _ in (0, 1)])[:k] / r


def annulus_steklov(a: float, b: float, k: int) -> np.ndarray:
    """Steklov eigenvalues of the annulus a < r < b, closed form.

    For mode m >= 1, u = cos(m theta) (A r^m + B r^-m); du/dn = lambda u with
    d/dn = d/dr at r = b and -d/dr at r = a gives P c = lambda Q c with
    P = [[m b^(m-1), -m b^(-m-1)], [-m a^(m-1), m a^(-m-1)]],
    Q = [[b^m, b^-m], [a^m, a^-m]], each eigenvalue twice (cos, sin). For m = 0,
    u = A + B log r: P = [[0, 1/b], [0, -1/a]], Q = [[1, log b], [1, log a]] (0 and
    one positive eigenvalue, once each).
    """
    w = []
    for m in range(0, k):
        if m == 0:
            P = np.array([[0.0, 1 / b], [0.0, -1 / a]])
            Q = np.array([[1.0, np.log(b)], [1.0, np.log(a)]])
        else:
            P = m * np.array([[b ** (m - 1), -(b ** (-m - 1))], [-(a ** (m - 1)), a ** (-m - 1)]])
            Q = np.array([[b**m, b**-m], [a**m, a**-m]])
        lam = np.sort(np.real(sla.eig(P, Q, right=False)))
        w += list(lam) * (1 if m == 0 else 2)
    return np.sort(w)[:k]


def test_unit_circle():
    """The capacity-1 case: V is singular in the sketch's own frame."""
    shape = shape_from_polygons(circle(256))
    op = steklov(shape)
    w, u = steklov_eigenpairs(op, 11)
    assert abs(w[0]) < 1e-10
    np.testing.assert_allclose(w[1:], disk_steklov(11)[1:], rtol=0.01)
    # the eigenfunctions are cos / sin (k theta): u_1 is a combination of x and y
    mid = op.elements.midpoints
    coef, *_ = np.linalg.lstsq(mid, u[:, 1], rcond=None)
    assert np.linalg.norm(mid @ coef - u[:, 1]) < 1e-3 * np.linalg.norm(u[:, 1])
    gram = u.T @ (op.elements.lengths[:, None] * u)
    np.testing.assert_allclose(gram, np.eye(11), atol=1e-9)
    # why the normalised frame: the constant density is (nearly) in V's kernel on the
    # unit circle, while after scaling V is well conditioned on it
    el = boundary_elements(shape)
    raw, _ = layer_potentials(el, el.midpoints, self_targets=True)
    local = BoundaryElements((el.nodes - op.center) * op.scale, el.end, el.contour)
    scaled, _ = layer_potentials(local, local.midpoints, self_targets=True)
    one = np.ones(el.n) / np.sqrt(el.n)
    assert np.linalg.norm(raw @ one) / np.linalg.norm(raw, 2) < 1e-3
    assert np.linalg.norm(scaled @ one) / np.linalg.norm(scaled, 2) > 0.9
    assert np.linalg.eigvals(0.5 * (scaled + scaled.T)).real.min() > 0  # positive definite


@pytest.mark.parametrize("r", [0.05, 3.0, 250.0])
def test_disk_radius(r):
    w, _ = steklov_eigenpairs(shape_from_polygons(circle(200, r, (10.0, -3.0))), 9)
    np.testing.assert_allclose(w[1:] * r, disk_steklov(9)[1:], rtol=0.01)


def test_constants_in_kernel_and_symmetry():
    shape = shape_from_polygons([square(20, -1.0, 1.0)], holes=[circle(40, 0.4)])
    op = steklov(shape)
    assert isinstance(op, SteklovOperator)
    np.testing.assert_allclose(op.S @ np.ones(op.n), 0.0, atol=1e-8 * np.abs(op.S).max())
    assert 0 < op.asymmetry < 0.05
    A = op.symmetric_matrix()
    assert np.linalg.eigvalsh(A).min() > -1e-8 * np.abs(A).max()  # S >= 0


def test_annulus_closed_form():
    a, b = 0.5, 1.5
    shape = shape_from_polygons(circle(300, b), holes=[circle(150, a)])
    w, _ = steklov_eigenpairs(shape, 10)
    ref = annulus_steklov(a, b, 10)
    assert abs(w[0]) < 1e-9
    np.testing.assert_allclose(w[1:], ref[1:], rtol=0.01)


def test_square_with_hole_bem_vs_fem():
    shape = shape_from_polygons([square(40, -1.0, 1.0)], holes=[square(16, -0.4, 0.4)])
    w_bem, _ = steklov_eigenpairs(shape, 8)
    mesh = triangulate_shape(shape, quality=30, max_area=0.5 * (2.0 / 40) ** 2)
    w_fem, u_fem, b = fem_steklov_eigenpairs(mesh, 8)
    assert abs(w_bem[0]) < 1e-9 and abs(w_fem[0]) < 1e-9
    np.testing.assert_allclose(w_bem[1:], w_fem[1:], rtol=0.02)
    assert u_fem.shape == (len(b), 8)


def test_two_components():
    shape = shape_from_polygons([circle(100), circle(100, 1.0, (3.0, 0.0))])
    w, u = steklov_eigenpairs(shape, 4)
    assert np.all(np.abs(w[:2]) < 1e-9)
    np.testing.assert_allclose(w[2:], [1.0, 1.0], rtol=0.01)
    # the kernel is spanned by the component indicators
    comp = boundary_elements(shape).contour
    for j in range(2):
        assert np.ptp(u[comp == 0, j]) < 1e-6 and np.ptp(u[comp == 1, j]) < 1e-6


@pytest.mark.parametrize(
    "f",
    [lambda p: p[:, 0] ** 2 - p[:, 1] ** 2, lambda p: np.exp(p[:, 0]) * np.cos(p[:, 1])],
    ids=["x2-y2", "exp-cos"],
)
def test_harmonic_extension_disk(f):
    op = steklov(shape_from_polygons(circle(400)))
    rng = np.random.default_rng(0)
    r = np.sqrt(rng.uniform(0, 0.9**2, 200))
    t = rng.uniform(0, 2 * np.pi, 200)
    pts = np.c_[r * np.cos(t), r * np.sin(t)]
    got = harmonic_extension(op, f, pts)
    assert np.abs(got - f(pts)).max() < 2e-4
    # a boundary array works as well as the callable; several functions at once
    both = harmonic_extension(op, np.c_[f(op.elements.midpoints), np.ones(op.n)], pts)
    np.testing.assert_allclose(both[:, 0], got, atol=1e-12)
    np.testing.assert_allclose(both[:, 1], 1.0, atol=1e-8)


def test_harmonic_extension_with_hole():
    """Multiply connected: log r is harmonic in the annulus, not in the disk."""
    shape = shape_from_polygons([square(60, -1.5, 1.5)], holes=[circle(150, 0.5)])
    op = steklov(shape)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1.3, 1.3, (400, 2))
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) > 0.7]

    def f(p: np.ndarray) -> np.ndarray:
        return np.log(np.hypot(p[:, 0], p[:, 1])) + p[:, 0] * p[:, 1]

    assert np.abs(harmonic_extension(op, f, pts) - f(pts)).max() < 1e-3
    # the Neumann data of x: the x component of the outward normal
    nx = op.neumann(op.elements.midpoints[:, 0])
    away = np.abs(np.abs(op.elements.midpoints).max(axis=1) - 1.5) < 1e-12
    corner = np.abs(np.abs(op.elements.midpoints).min(axis=1)) > 1.3
    sel = away & ~corner
    np.testing.assert_allclose(nx[sel], op.elements.normals[sel, 0], atol=0.02)


def test_harmonic_extension_at_stroke_samples():
    strokes = [np.c_[np.linspace(-0.5, 0.5, 11), 0.2 * np.ones(11)]]
    shape = shape_from_polygons(circle(200), strokes=strokes)
    _, u = steklov_eigenpairs(shape, 3)
    on = harmonic_extension(shape, u[:, 1], shape.strokes[0])
    assert on.shape == (11,) and np.all(np.isfinite(on))


def test_layer_potentials_are_exact():
    """Against adaptive Gauss quadrature, for a far, a near and an on-line target."""
    nodes = np.array([[0.0, 0.0], [1.0, 0.2], [0.4, 1.0]])
    el = BoundaryElements(nodes, np.array([1, 2, 0]), np.zeros(3, dtype=np.int64))
    targets = np.array([[3.0, 2.0], [0.5, 0.1 + 1e-4], [2.0, 0.4], [0.45, 0.45]])
    V, K = layer_potentials(el, targets)
    g, wq = np.polynomial.legendre.leggauss(200)
    for i, x in enumerate(targets):
        for j in range(3):
            a, b = nodes[j], nodes[(j + 1) % 3]
            ln = np.linalg.norm(b - a)
            n = np.array([b[1] - a[1], a[0] - b[0]]) / ln
            # split the segment at the foot of x so the quadrature sees the peak
            t0 = np.clip(np.dot(x - a, b - a) / ln**2, 0, 1)
            v = k = 0.0
            for lo, hi in ((0.0, t0), (t0, 1.0)):
                if hi - lo < 1e-15:
                    continue
                # graded substitution towards the foot
                z = ((g + 1) / 2) ** 4
                s = lo + (hi - lo) * z if lo == t0 else hi - (hi - lo) * z
                jac = (hi - lo) * 4 * ((g + 1) / 2) ** 3 / 2 * ln
                y = a + s[:, None] * (b - a)
                d = y - x
                r2 = np.einsum("ij,ij->i", d, d)
                v += np.sum(wq * jac * -np.log(r2) / (4 * np.pi))
                k += np.sum(wq * jac * -(d @ n) / r2 / (2 * np.pi))
            assert V[i, j] == pytest.approx(v, rel=1e-8, abs=1e-12)
            assert K[i, j] == pytest.approx(k, rel=1e-8, abs=1e-12)
    # a closed curve seen from inside: K sums to -1 (Gauss), from outside to 0
    assert K[3].sum() == pytest.approx(-1.0, abs=1e-14)
    assert K[0].sum() == pytest.approx(0.0, abs=1e-14)


def test_orientation_is_normalised():
    cw = SketchShape(alpha=1.0, contours=[Contour("exterior", circle(120)[::-1])])
    w, _ = steklov_eigenpairs(cw, 5)
    np.testing.assert_allclose(w[1:], [1, 1, 2, 2], rtol=0.01)
    np.testing.assert_allclose(boundary_elements(cw).normals[0], [1.0, 0.0], atol=0.03)


def test_validation():
    with pytest.raises(SketchError, match="no contours"):
        steklov(SketchShape(alpha=1.0, contours=[]))
    nan = np.array([[0, 0], [1, np.nan], [0, 1.0]])
    bad = SketchShape(alpha=1.0, contours=[Contour("exterior", nan)])
    with pytest.raises(SketchError, match="NaN"):
        steklov(bad)
    op = steklov(shape_from_polygons(circle(50)))
    with pytest.raises(SketchError, match=r"expected shape \(50,\)"):
        harmonic_extension(op, np.ones(49), np.zeros((1, 2)))
    with pytest.raises(SketchError, match=r"\(P, 2\)"):
        harmonic_extension(op, np.ones(50), np.zeros((3,)))
    with pytest.raises(SketchError, match="k must be"):
        steklov_eigenpairs(op, 0)
    with pytest.raises(SketchError, match="SketchShape or a SteklovOperator"):
        steklov_eigenpairs("circle", 3)


def test_large_k_small_n_uses_dense_path_and_shift_invert_agrees():
    op = steklov(shape_from_polygons(circle(800)))
    w_si, _ = steklov_eigenpairs(op, 7)  # shift-invert Lanczos (N > 600, k small)
    w_d, _ = steklov_eigenpairs(op, 120)  # dense
    np.testing.assert_allclose(w_si, w_d[:7], atol=1e-8)


def test_refine_elements_keeps_geometry():
    from alphacontours.steklov import refine_elements

    # two disks 1e-3 apart: elements near the gap are split, the rest untouched
    shape = shape_from_polygons([circle(60), circle(60, 1.0, (2.001, 0.0))])
    el = boundary_elements(shape)
    fine, info = refine_elements(el)
    assert info["elements_before"] == el.n < fine.n == info["elements_after"]
    assert not info["capped"]
    assert fine.lengths.sum() == pytest.approx(el.lengths.sum(), rel=1e-12)
    a, b = fine.starts, fine.ends
    area = 0.5 * np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1])
    assert area == pytest.approx(sum(c.signed_area for c in shape.contours), rel=1e-12)
    _, K = layer_potentials(fine, fine.midpoints, self_targets=True)
    np.testing.assert_allclose(K.sum(axis=1), -0.5, atol=1e-12)  # closed, consistently oriented
    # far from the gap nothing changes: a lone disk is not refined
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing to refine: no budget warning either
        lone, info = refine_elements(
            boundary_elements(shape_from_polygons(circle(60))), max_elements=10
        )
    assert lone.n == 60 and info["elements_after"] == 60
    # a budget below the need: extra pieces scaled down, warned
    with pytest.warns(RuntimeWarning, match="capped at 150"):
        capped, info = refine_elements(el, max_elements=150)
    assert info["capped"] and el.n < capped.n <= 150


def test_sliver_needs_refinement():
    """The manifold fix's 2e-5 bbox sliver: gap / element length ~ 4e-3."""
    shape = sliver_shape()
    with pytest.warns(RuntimeWarning, match="not positive semi-definite"):
        steklov_eigenpairs(steklov(shape, refine=None), 4)
    with pytest.warns(RuntimeWarning, match="capped at 1500"):
        op = steklov(shape, max_elements=1500)
    w_bem, _ = steklov_eigenpairs(op, 5)  # no warning: positive
    assert w_bem.min() > -1e-10 * w_bem.max()
    w_fem, _, _ = fem_steklov_eigenpairs(triangulate_shape(shape), 5)
    np.testing.assert_allclose(w_bem[1:], w_fem[1:], rtol=0.15)


def test_harmonic_extension_on_the_boundary_and_outside():
    """Stroke samples often lie on the contours, where the representation formula jumps
    (half the value, or a whole or no value on an element's line, depending on
    round-off): points within boundary_tol get the boundary values instead."""
    op = steklov(shape_from_polygons(circle(300)))
    f = lambda p: p[:, 0] ** 2 - p[:, 1] ** 2  # noqa: E731
    el = op.elements
    on = np.concatenate([el.starts[::6], 0.3 * el.starts[1::6] + 0.7 * el.ends[1::6]])
    got = harmonic_extension(op, f, on)
    np.testing.assert_allclose(got, f(on), atol=5e-3)
    raw = harmonic_extension(op, f, on, boundary_tol=0.0)  # the formula: unreliable there
    assert np.abs(raw - f(on)).max() > 0.1
    far = np.array([[2.0, 0.0], [0.0, -3.0]])
    assert np.abs(harmonic_extension(op, f, far)).max() < 1e-3  # formula: ~0 outside
    nearest = harmonic_extension(op, f, far, outside="nearest")
    np.testing.assert_allclose(nearest, [1.0, -1.0], atol=5e-3)  # value at (1, 0), (0, -1)
    with pytest.raises(SketchError, match="outside"):
        harmonic_extension(op, f, far, outside="zero")


def test_regularize_and_coarsen():
    from alphacontours.steklov import coarsen_boundary, regularize_shape

    shape = sliver_shape()
    reg = regularize_shape(shape, 0.02)
    assert reg.area == pytest.approx(shape.area, rel=0.01)
    assert reg.strokes is shape.strokes or len(reg.strokes) == len(shape.strokes)
    # the sliver is gone: no boundary within 0.01 of the stroke's outer half
    el = boundary_elements(reg)
    assert el.midpoints[:, 0].max() < 1.0 + 1e-9
    w, _ = steklov_eigenpairs(steklov(reg), 5)
    np.testing.assert_allclose(w[1:], [1, 1, 2, 2], rtol=0.03)  # the disk's spectrum
    assert regularize_shape(shape, 0.0) is shape
    # an isolated thin component is thickened, not dropped
    thin = shape_from_polygons([circle(60), np.array([[3, 0], [4, 0], [4, 1e-4], [3, 1e-4]])])
    assert len(regularize_shape(thin, 0.05).exteriors) == 2
    big = shape_from_polygons(circle(3000, 2.0))
    small, tol = coarsen_boundary(big, 500)
    assert sum(len(c.points) for c in small.contours) <= 500 and 0 < tol < 1e-3
    assert coarsen_boundary(big, 5000) == (big, 0.0)


def test_cli_steklov(tmp_path, capsys):
    from alphacontours import Sketch
    from alphacontours.cli import main

    t = np.linspace(0, 2 * np.pi, 80)
    sk = Sketch.from_polylines(
        [np.c_[np.cos(t), np.sin(t)], np.c_[np.linspace(-0.7, 0.7, 30), 0.1 * np.ones(30)]]
    )
    src = tmp_path / "disk.json"
    sk.save_json(src)
    out, npz = tmp_path / "s.png", tmp_path / "s.npz"
    argv = ["steklov", str(src), "--alpha", "3", "-k", "4", "-o", str(out), "--npz", str(npz)]
    assert main(argv) == 0
    assert out.stat().st_size > 5000
    with np.load(npz) as z:
        w = z["evals"]
        assert w.shape == (4,) and np.all(w > 0)
        assert z["stroke_values"].shape == (len(z["strokes"]), 4)
    # a circle of radius about 1: lambda_k about 1, 1, 2, 2
    np.testing.assert_allclose(w, [1, 1, 2, 2], rtol=0.1)
    assert "4 Steklov eigenfunction(s)" in capsys.readouterr().out
    for argv, message in [
        (["steklov", str(src), "-o", str(tmp_path / "s.txt")], "unknown picture format"),
        (["steklov", str(src), "--regularize", "-1", "-o", str(out)], "--regularize"),
        (["steklov", str(src), "--npz", str(tmp_path / "s.csv")], ".npz"),
    ]:
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err


def _steklov_module():
    # (not `alphacontours.steklov`: the package's top level has a function of that name)
    return importlib.import_module("alphacontours.steklov")


def test_sketch_steklov_raises_the_radius_geometrically_and_checks_the_last_build(monkeypatch):
    """A coarsening tolerance that follows the radius (tol = 0.51 radius, so always "more
    than half of it"): the radius used to be set to 2 tol, which crept by 2 % per build
    and spent 7 of the 8 builds without a positive semi-definite check (seen on
    strokestrip-examples/ring_SA_cluster, whose returned operator had eigenvalues down
    to -2e-4 of its diagonal). It now grows by half at least, and the build returned is
    checked."""
    st = _steklov_module()
    radii: list[float] = []
    checked: list[object] = []
    regularize, coarsen, is_psd = st.regularize_shape, st.coarsen_boundary, st._is_psd

    def regularize_recorded(shape, radius):
        radii.append(radius)
        return regularize(shape, radius)

    def coarsen_following_the_radius(shape, max_vertices):
        coarse, _ = coarsen(shape, max_vertices)
        return coarse, 0.51 * radii[-1] if len(radii) < 4 else 0.0

    def is_psd_recorded(op):
        checked.append(op)
        return is_psd(op)

    monkeypatch.setattr(st, "regularize_shape", regularize_recorded)
    monkeypatch.setattr(st, "coarsen_boundary", coarsen_following_the_radius)
    monkeypatch.setattr(st, "_is_psd", is_psd_recorded)
    shape = shape_from_polygons([circle(200)], strokes=[circle(50, 0.5)])
    shape.alpha = 0.1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        built = st.sketch_steklov(shape, regularize=0.05, max_elements=400)
    assert len(radii) >= 4
    assert all(b >= 1.5 * a * (1 - 1e-12) for a, b in zip(radii, radii[1:])), radii
    assert checked and checked[-1] is built.operator
    assert built.radius == radii[-1]


def test_sketch_steklov_says_when_the_operator_stays_indefinite(monkeypatch):
    """When no build within the attempts is positive semi-definite, the warning says so
    (it used to claim the raised radius gave "a positive semi-definite operator")."""
    st = _steklov_module()
    monkeypatch.setattr(st, "_is_psd", lambda op: False)
    shape = sliver_shape()
    shape.alpha = 0.1
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        built = st.sketch_steklov(shape, regularize=1e-4, max_elements=400)
    messages = [str(w.message) for w in caught]
    assert any("still not positive semi-definite after 8 builds" in m for m in messages), messages
    assert not any("for a positive semi-definite operator" in m for m in messages), messages
    assert built.radius == pytest.approx(1e-5 * 1.5**7)


def test_sketch_steklov_raises_the_radius_until_positive():
    """The sliver (half-width 3.6e-5) survives a regularization radius of 1e-5: with 600
    elements the operator is indefinite, so the radius is raised by half until the opening
    removes the sliver (1e-5 * 1.5^4 = 5.1e-5), and the result is positive semi-definite."""
    from alphacontours.steklov import _is_psd, sketch_steklov

    shape = sliver_shape()
    assert not _is_psd(steklov(shape, refine=None))
    shape.alpha = 0.1
    with pytest.warns(RuntimeWarning, match="radius raised to 0.000506 alpha"):
        built = sketch_steklov(shape, regularize=1e-4, max_elements=600)
    assert built.radius == pytest.approx(1e-5 * 1.5**4)
    assert _is_psd(built.operator)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "not positive semi-definite" warning
        w, _ = steklov_eigenpairs(built.operator, 5)
    np.testing.assert_allclose(w[1:], [1, 1, 2, 2], rtol=0.03)  # the disk's spectrum
    # nothing to raise at radius 0; bad arguments
    assert sketch_steklov(shape, regularize=0.0, max_elements=600).radius == 0.0
    with pytest.raises(SketchError, match="regularize"):
        sketch_steklov(shape, regularize=-1.0)
    with pytest.raises(SketchError, match="max_elements"):
        sketch_steklov(shape, max_elements=8)
