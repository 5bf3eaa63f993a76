"""Tests of alphacontours.operators against known spectra."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import brentq
from scipy.special import jn_zeros, jnp_zeros, jvp, yvp

from alphacontours.errors import AlphaContoursError, SketchError
from alphacontours.mesh import SketchMesh, triangulate_shape
from alphacontours.operators import (
    cotan_laplacian,
    eigenpairs,
    fiedler_vector,
    mass_matrix,
    restrict_to_strokes,
)
from alphacontours.shape import shape_from_polygons
from test_mesh import circle, sliver_shape


def rectangle(w: float, h: float, step: float) -> np.ndarray:
    nx, ny = round(w / step), round(h / step)
    x = np.arange(nx) * w / nx
    y = np.arange(ny) * h / ny
    return np.concatenate(
        [np.c_[x, 0 * x], np.c_[w + 0 * y, y], np.c_[w - x, h + 0 * x], np.c_[0 * y, h - y]]
    )


def mesh_of(shape, h: float) -> SketchMesh:
    """Quality mesh with edge length about h."""
    return triangulate_shape(shape, quality=30.0, max_area=np.sqrt(3) / 4 * h * h)


def square_mesh(h: float) -> SketchMesh:
    return mesh_of(shape_from_polygons(rectangle(1.0, 1.0, h)), h)


def disk_mesh(h: float, r: float = 1.0, hole: float | None = None) -> SketchMesh:
    holes = [circle(round(2 * np.pi * hole / h), hole)] if hole else None
    return mesh_of(shape_from_polygons(circle(round(2 * np.pi * r / h), r), holes=holes), h)


def neumann_square(k: int) -> np.ndarray:
    w = np.sort([np.pi**2 * (m * m + n * n) for m in range(12) for n in range(12)])
    return w[1 : k + 1]


def neumann_disk(k: int) -> np.ndarray:
    """Squares of the zeros of J_m' (m >= 1 twice, m = 0 once), non-zero ones."""
    w = [z * z for z in jnp_zeros(0, 6)]
    for m in range(1, 12):
        w += [z * z for z in jnp_zeros(m, 6)] * 2
    return np.sort(w)[:k]


def dirichlet_disk(k: int) -> np.ndarray:
    w = [z * z for z in jn_zeros(0, 6)]
    for m in range(1, 12):
        w += [z * z for z in jn_zeros(m, 6)] * 2
    return np.sort(w)[:k]


def neumann_annulus(a: float, b: float, k: int) -> np.ndarray:
    """Non-zero Neumann eigenvalues of the annulus a < r < b: roots of the Bessel
    cross product J_m'(ka) Y_m'(kb) - J_m'(kb) Y_m'(ka) (twice for m >= 1)."""

    def cross(x: np.ndarray, m: int) -> np.ndarray:
        return jvp(m, x * a) * yvp(m, x * b) - jvp(m, x * b) * yvp(m, x * a)

    w = []
    grid = np.linspace(1e-3, 25.0, 2500)
    for m in range(0, 15):
        f = cross(grid, m)
        for i in np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0):
            root = brentq(cross, grid[i], grid[i + 1], args=(m,))
            w += [root * root] * (1 if m == 0 else 2)
    return np.sort(w)[:k]


def test_laplacian_structure():
    mesh = disk_mesh(0.2)
    L = cotan_laplacian(mesh)
    assert isinstance(L, sp.csr_matrix) and L.shape == (mesh.n_vertices,) * 2
    assert abs(L - L.T).max() < 1e-12
    np.testing.assert_allclose(L @ np.ones(mesh.n_vertices), 0.0, atol=1e-10)
    w = np.linalg.eigvalsh(L.toarray())
    assert w.min() > -1e-10 * w.max()
    # Dirichlet energy of a linear function = |grad|^2 * area
    f = 2.0 * mesh.vertices[:, 0] - mesh.vertices[:, 1]
    assert f @ L @ f == pytest.approx(5.0 * mesh.area, rel=1e-10)
    # dimensionless: invariant under scaling
    scaled = SketchMesh(3.7 * mesh.vertices, mesh.triangles)
    assert abs(cotan_laplacian(scaled) - L).max() < 1e-10
    # conforming mesh: all off-diagonal entries <= 0 (M-matrix)
    off = L - sp.diags(L.diagonal())
    assert off.max() <= 1e-12


@pytest.mark.parametrize("kind", ["lumped", "full"])
def test_mass_matrix(kind):
    mesh = disk_mesh(0.2)
    M = mass_matrix(mesh, kind)
    one = np.ones(mesh.n_vertices)
    assert one @ M @ one == pytest.approx(mesh.area, rel=1e-12)
    x = mesh.vertices[:, 0]
    # integral of x^2 over the polygonal disk: exact for "full" (P1 interpolant is not x^2,
    # but its integral converges); check symmetric positive definite
    assert abs(M - M.T).max() == 0
    assert np.linalg.eigvalsh(M.toarray()).min() > 0
    assert x @ M @ x == pytest.approx(np.pi / 4, rel=0.03)
    with pytest.raises(SketchError, match="kind"):
        mass_matrix(mesh, "diagonal")


def convergence(ref: np.ndarray, meshes: list[SketchMesh], **kw) -> list[float]:
    errs = []
    for mesh in meshes:
        w, _ = eigenpairs(mesh, len(ref) + (0 if kw.get("boundary") == "dirichlet" else 1), **kw)
        got = w if kw.get("boundary") == "dirichlet" else w[1:]
        errs.append(float(np.max(np.abs(got / ref - 1))))
    return errs


def test_neumann_square():
    ref = neumann_square(10)
    errs = convergence(ref, [square_mesh(h) for h in (0.1, 0.05, 0.025)])
    assert errs[-1] < 0.01, errs
    assert errs[0] > errs[1] > errs[2]
    rate = np.log2(errs[1] / errs[2])
    assert 1.5 < rate < 2.5, rate  # second order in h


def test_neumann_disk_first_eigenvalue_zero():
    mesh = disk_mesh(0.05)
    w, x = eigenpairs(mesh, 11)
    assert abs(w[0]) < 1e-9
    assert np.ptp(x[:, 0]) < 1e-8 * np.abs(x[:, 0]).max()  # constant
    assert np.max(np.abs(w[1:] / neumann_disk(10) - 1)) < 0.01
    M = mass_matrix(mesh)
    np.testing.assert_allclose(x.T @ M @ x, np.eye(11), atol=1e-9)
    # the double eigenvalues come in pairs
    assert w[2] == pytest.approx(w[1], rel=1e-3)


def test_neumann_disk_convergence():
    errs = convergence(neumann_disk(10), [disk_mesh(h) for h in (0.2, 0.1, 0.05)])
    assert errs[-1] < 0.01 and errs[0] > errs[1] > errs[2], errs


def test_dirichlet_disk():
    ref = dirichlet_disk(6)
    assert ref[0] == pytest.approx(5.7832, abs=1e-4)
    errs = convergence(ref, [disk_mesh(h) for h in (0.2, 0.1, 0.05)], boundary="dirichlet")
    assert errs[-1] < 0.01 and errs[0] > errs[1] > errs[2], errs
    mesh = disk_mesh(0.1)
    _, x = eigenpairs(mesh, 1, boundary="dirichlet")
    assert np.all(x[mesh.boundary_vertices] == 0)
    assert np.all(x[:, 0] >= -1e-12)  # the ground state has one sign


def test_neumann_annulus():
    ref = neumann_annulus(0.5, 1.0, 10)
    mesh = disk_mesh(0.04, 1.0, hole=0.5)
    w, _ = eigenpairs(mesh, 11)
    assert abs(w[0]) < 1e-8
    assert np.max(np.abs(w[1:] / ref - 1)) < 0.01


@pytest.mark.parametrize("mass", ["lumped", "full"])
def test_mass_kinds_agree(mass):
    w, _ = eigenpairs(disk_mesh(0.1), 6, mass=mass)
    assert np.max(np.abs(w[1:] / neumann_disk(5) - 1)) < 0.02


def test_fiedler_vector_of_a_rectangle():
    shape = shape_from_polygons(rectangle(2.0, 1.0, 0.1))
    mesh = mesh_of(shape, 0.1)
    f = fiedler_vector(mesh)
    expected = np.cos(np.pi * mesh.vertices[:, 0] / 2)
    corr = np.corrcoef(f, expected)[0, 1]
    assert abs(corr) > 0.999


def test_restrict_to_strokes():
    strokes = [np.c_[np.linspace(-0.5, 0.5, 9), np.zeros(9)], np.array([[0.0, 0.5]])]
    mesh = triangulate_shape(shape_from_polygons(circle(40), strokes=strokes))
    f = mesh.vertices[:, 0] + 2 * mesh.vertices[:, 1]
    parts = restrict_to_strokes(mesh, f)
    assert [len(p) for p in parts] == [9, 1]
    np.testing.assert_allclose(parts[0], strokes[0][:, 0])
    np.testing.assert_allclose(parts[1], [1.0])
    two = restrict_to_strokes(mesh, np.c_[f, -f])
    assert two[0].shape == (9, 2)
    with pytest.raises(SketchError, match=r"expected f of shape"):
        restrict_to_strokes(mesh, f[:-1])


def test_sliver_operators_are_finite():
    """Disk plus a 2e-5 bbox wide sliver around an isolated stroke (manifold fix)."""
    shape = sliver_shape()
    for conforming in (False, True):
        mesh = triangulate_shape(shape, conforming=conforming)
        L = cotan_laplacian(mesh)
        assert np.all(np.isfinite(L.data))
        for mass in ("lumped", "full"):
            w, x = eigenpairs(mesh, 12, mass=mass)
            assert np.all(np.isfinite(w)) and np.all(np.isfinite(x))
            assert w.min() > -1e-9 * w.max()
            assert abs(w[0]) < 1e-8 and w[1] > 1e-3
        off = (L - sp.diags(L.diagonal())).max()
        if conforming:
            assert off <= 1e-12  # every cotangent weight >= 0
        else:
            assert off > 10.0  # the obtuse sliver triangles: large negative weights
    # the low spectrum of the mesh as it is (plain cotangent Laplacian, or necks kept):
    # the antenna's quarter-wave mode (pi / 2)^2 and the disk's modes
    mesh = triangulate_shape(shape)
    for kw in ({"laplacian": "cotan"}, {"necks": "keep"}):
        w, x = eigenpairs(mesh, 4, **kw)
        on_stroke = restrict_to_strokes(mesh, x)[0]
        assert np.any(np.abs(w - (np.pi / 2) ** 2) < 0.1)
        assert np.all(np.isfinite(on_stroke))
    # widened necks (the default): the stroke conducts like a band one sampling step
    # wide with the strip's mass, so its own mode leaves the low spectrum and the
    # disk's modes stay
    keep, _ = eigenpairs(mesh, 6, necks="keep")
    w, _ = eigenpairs(mesh, 5)
    assert np.all(np.abs(w - (np.pi / 2) ** 2) > 0.3)
    others = keep[np.abs(keep - (np.pi / 2) ** 2) > 0.1]  # the antenna's mode removed
    np.testing.assert_allclose(w, others[:5], rtol=1e-3)


def test_eigenpairs_validation():
    mesh = disk_mesh(0.3)
    with pytest.raises(SketchError, match="boundary"):
        eigenpairs(mesh, 3, boundary="robin")
    with pytest.raises(SketchError, match="only"):
        eigenpairs(mesh, mesh.n_vertices + 1)
    with pytest.raises(SketchError, match="sigma"):
        eigenpairs(disk_mesh(0.05), 3, sigma=1.0)
    bad = SketchMesh(mesh.vertices, mesh.triangles[:, :2])
    with pytest.raises(SketchError, match=r"expected shape \(F, 3\)"):
        cotan_laplacian(bad)
    flipped = SketchMesh(mesh.vertices, mesh.triangles[:, ::-1].copy())
    with pytest.raises(AlphaContoursError, match="non-positive signed area") as info:
        cotan_laplacian(flipped)
    assert info.value.stage == "operators" and not isinstance(info.value, SketchError)


def test_eigenfunction_pictures(tmp_path):
    from matplotlib.figure import Figure

    from alphacontours.fields_plot import (
        draw_mesh_function,
        draw_stroke_function,
        eigenfunction_figure,
    )

    strokes = [
        np.c_[np.linspace(-0.6, 0.6, 25), 0.3 * np.sin(np.linspace(0, 6, 25))],
        np.array([[0.2, -0.5]]),
    ]
    shape = shape_from_polygons(circle(60), strokes=strokes)
    mesh = triangulate_shape(shape, quality=25)
    w, x = eigenpairs(mesh, 5)
    for on in ("strokes", "mesh"):
        fig = eigenfunction_figure(mesh, x[:, 1:], w[1:], strokes=shape.strokes, on=on, ncols=3)
        fig.savefig(tmp_path / f"{on}.png", dpi=40)
        assert (tmp_path / f"{on}.png").stat().st_size > 1000
        assert len(fig.axes) == 7  # 2 x 3 grid (the last two panels blank) + colour bar
        titles = [ax.get_title() for ax in fig.axes[:4]]
        assert titles[0].startswith("$\\lambda_{0}$ = ")
    fig = Figure()
    ax = fig.subplots()
    lc = draw_stroke_function(shape.strokes, restrict_to_strokes(mesh, x[:, 1]), ax, invert_y=True)
    assert len(lc.get_segments()) == 24 + 1 and ax.yaxis_inverted()
    art = draw_mesh_function(mesh, x[:, 1], ax, symmetric=True, edges=True)
    fig.colorbar(art, ax=ax)
    with pytest.raises(SketchError, match="one value array per stroke"):
        draw_stroke_function(shape.strokes, [x[:3, 1]], ax)
    with pytest.raises(SketchError, match=r"stroke 0: expected samples"):
        draw_stroke_function(shape.strokes, [x[:3, 1], x[:1, 1]], ax)
    with pytest.raises(SketchError, match="needs the strokes"):
        eigenfunction_figure(mesh, x)


def test_many_components():
    """One zero eigenvalue per component; more components than k must not stall ARPACK."""
    rings = [circle(round(2 * np.pi / 0.05))]
    offsets = np.array([[2.0 + 0.3 * (i % 6), 0.3 * (i // 6)] for i in range(24)])
    rings += [rectangle(0.2, 0.2, 0.05) + off for off in offsets]
    shape = shape_from_polygons(rings)
    mesh = mesh_of(shape, 0.05)
    w, x = eigenpairs(mesh, 10)
    np.testing.assert_allclose(w, 0.0, atol=1e-8)
    assert np.linalg.matrix_rank(x, tol=1e-6) == 10
    w, _ = eigenpairs(mesh, 27)
    np.testing.assert_allclose(w[:25], 0.0, atol=1e-8)
    np.testing.assert_allclose(w[25:], neumann_disk(2), rtol=0.01)  # the disk's first pair
    f = fiedler_vector(mesh)  # separates components: piecewise constant
    M = mass_matrix(mesh)
    assert f @ (cotan_laplacian(mesh) @ f) < 1e-8 and f @ M @ f == pytest.approx(1.0)


def test_function_grid_figure(tmp_path):
    from alphacontours.fields_plot import function_grid_figure

    strokes = [np.c_[np.linspace(-0.6, 0.6, 25), np.zeros(25)], np.array([[0.2, -0.5]])]
    shape = shape_from_polygons(circle(60), strokes=strokes)
    mesh = triangulate_shape(shape)
    _, x = eigenpairs(mesh, 4)
    panels = restrict_to_strokes(mesh, x[:, 1])
    spiky = [p.copy() for p in panels]
    spiky[0][3] = 100.0  # one outlier: the 99th percentile scale clips it
    fig = function_grid_figure(
        [panels, spiky, x[:, 2]],
        strokes=shape.strokes,
        mesh=mesh,
        titles=["a", "b", "c"],
        suptitle="test",
        invert_y=True,
    )
    assert [ax.get_title() for ax in fig.axes[:3]] == ["a", "b", "c"]
    assert all(ax.yaxis_inverted() for ax in fig.axes[:3])
    fig.savefig(tmp_path / "grid.png", dpi=30)
    with pytest.raises(SketchError, match="expected 3 titles"):
        function_grid_figure([panels] * 3, strokes=shape.strokes, titles=["a"])
    with pytest.raises(SketchError, match="one value array per stroke"):
        function_grid_figure([panels[:1]], strokes=shape.strokes)
    with pytest.raises(SketchError, match="quantile"):
        function_grid_figure([panels], strokes=shape.strokes, normalize=1.5)


def test_eigenpairs_exact_zeros_on_ill_conditioned_meshes():
    """Masses spanning many orders of magnitude (needle tips, the manifold fix's
    slivers) break a dense ``eigh(L, M)``; shift-invert with the constant deflated gives
    exact zeros, one per component, and the same positive spectrum as a quality mesh."""
    shape = sliver_shape()
    for mass in ("lumped", "full"):
        w, x = eigenpairs(triangulate_shape(shape), 6, mass=mass)
        assert w[0] == 0.0 and np.all(w[1:] > 0)
    # two disks (one with a stroke): 2 exact zeros, then the two disks' first pairs
    rings = [circle(120), circle(120, 1.0, (3.0, 0.0))]
    shape = shape_from_polygons(rings, strokes=[np.c_[np.linspace(-0.5, 0.5, 30), np.zeros(30)]])
    mesh = mesh_of(shape, 0.08)
    w, x = eigenpairs(mesh, 6)
    np.testing.assert_array_equal(w[:2], 0.0)
    np.testing.assert_allclose(w[2:], np.repeat(neumann_disk(1), 4), rtol=0.02)
    M = mass_matrix(mesh)
    np.testing.assert_allclose(x.T @ M @ x, np.eye(6), atol=1e-9)


def test_cli_eigs(tmp_path, capsys):
    from alphacontours.cli import main

    t = np.linspace(0, 2 * np.pi, 80)
    chord = np.c_[np.linspace(-0.7, 0.7, 30), 0.1 * np.ones(30)]
    sk = ac_sketch([np.c_[np.cos(t), np.sin(t)], chord])
    src = tmp_path / "disk.json"
    sk.save_json(src)
    out, npz = tmp_path / "e.png", tmp_path / "e.npz"
    assert main(["eigs", str(src), "-k", "3", "-o", str(out), "--npz", str(npz)]) == 0
    assert out.stat().st_size > 5000
    with np.load(npz) as z:
        assert z["evals"].shape == (3,) and np.all(z["evals"] > 0)  # constants skipped
        assert z["evecs"].shape[1] == 3 and z["stroke_values"].shape[1] == 3
        assert z["stroke_offsets"][-1] == len(z["strokes"])
    assert "3 eigenfunction(s)" in capsys.readouterr().out
    assert main(["eigs", str(src), "--fiedler", "--on", "mesh", "-o", str(out)]) == 0
    err = capsys.readouterr().err  # several pieces: the largest one's, and said so
    assert "--fiedler: the shape has 2 pieces" in err and "of the largest piece" in err
    for argv, message in [
        (["eigs", str(src), "-o", str(tmp_path / "e.jpg")], "unknown picture format"),
        (["eigs", str(src)], "nothing to write"),
        (["eigs", str(tmp_path / "missing.svg"), "-o", str(out)], "missing.svg"),
        (["eigs", str(src), "-k", "100000", "-o", str(out)], "unknowns"),
        (["eigs", str(src), "-k", "0", "-o", str(out)], "positive integer"),
    ]:
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err


def ac_sketch(polylines):
    from alphacontours import Sketch

    return Sketch.from_polylines(polylines)
