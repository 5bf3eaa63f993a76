"""As-Rigid-As-Possible deformation (alphacontours.arap, paper Fig. 22)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from alphacontours import SketchError, shape_from_polygons, triangulate_shape
from alphacontours.arap import (
    _jacobians,
    _local_step,
    arap_energy,
    arap_precompute,
    arap_solve,
    deform_figure,
    deform_sketch,
    read_handles,
)
from alphacontours.cli import main


def rect(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


def rot(th: float) -> np.ndarray:
    return np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])


@pytest.fixture(scope="module")
def bar():
    """A 4 x 1 bar, ~300 vertices; handles: the left and right ends."""
    mesh = triangulate_shape(shape_from_polygons(rect(0, 0, 4, 1)), quality=30.0, max_area=0.012)
    v = mesh.vertices
    left = np.flatnonzero(v[:, 0] < 1e-9)
    right = np.flatnonzero(v[:, 0] > 4 - 1e-9)
    return mesh, left, right


@pytest.mark.parametrize("energy", ["spokes", "elements"])
@pytest.mark.parametrize("initial, iterations, tol", [("rigid", 2, 1e-12), ("harmonic", 150, 1e-6)])
def test_rigid_motion_of_handles_moves_everything_rigidly(bar, energy, initial, iterations, tol):
    mesh, left, right = bar
    v = mesh.vertices
    c = np.r_[left, right]
    R, t = rot(0.8), np.array([3.0, -2.0])
    data = arap_precompute(mesh, c, energy=energy)
    x, E = arap_solve(data, v[c] @ R.T + t, iterations, initial=initial, return_energies=True)
    assert np.abs(x - (v @ R.T + t)).max() < tol
    assert E[-1] < tol**2 * mesh.area
    assert arap_energy(data, v @ R.T + t) < 1e-20  # a rigid motion has zero energy


@pytest.mark.parametrize("accelerate", [0, 5])
@pytest.mark.parametrize("energy", ["spokes", "elements"])
def test_energy_decreases_monotonically_and_constraints_are_exact(bar, energy, accelerate):
    mesh, left, right = bar
    v = mesh.vertices
    c = np.r_[left, right]
    # bend: the right end turned by 90 degrees and lifted
    target = np.r_[v[left], (v[right] - [4.0, 0.5]) @ rot(np.pi / 2).T + [3.0, 2.5]]
    data = arap_precompute(mesh, c, energy=energy)
    for initial in ("harmonic", "rest"):
        x, E = arap_solve(
            data, target, 25, initial=initial, return_energies=True, accelerate=accelerate
        )
        assert len(E) == 26
        assert np.all(np.diff(E) <= 1e-12 * E[0]), np.diff(E).max()
        assert E[-1] < 0.5 * E[1]
        # not vacuous: the energy is far from zero and still moving at iteration 2
        assert E[1] > 1e-3 and E[2] < E[1] * (1 - 1e-6)
        np.testing.assert_array_equal(x[c], target)  # exactly, not approximately
    # the energies are min_R E(x, R) of the returned positions
    assert arap_energy(data, x) == pytest.approx(E[-1], rel=1e-12)
    # no fold-over in this moderate bend
    t = mesh.triangles
    e1, e2 = x[t[:, 1]] - x[t[:, 0]], x[t[:, 2]] - x[t[:, 0]]
    assert np.all(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] > 0)


@pytest.mark.parametrize("energy", ["spokes", "elements"])
def test_closed_form_rotation_is_the_svd_rotation(bar, energy):
    mesh, left, right = bar
    rng = np.random.default_rng(1)
    data = arap_precompute(mesh, np.r_[left, right], energy=energy)
    x = mesh.vertices + 0.3 * rng.standard_normal(mesh.vertices.shape)
    cs, sn, _ = _local_step(data, x)
    p = data.rest
    cells = rng.choice(mesh.n_triangles if energy == "elements" else mesh.n_vertices, 20)
    for f in cells:
        if energy == "elements":
            S = _jacobians(data, x)[f].T  # sum w e d^T of the triangle's edges
        else:
            sel = data._ei == f
            e = p[data._ei[sel]] - p[data._ej[sel]]
            d = x[data._ei[sel]] - x[data._ej[sel]]
            S = (data._w[sel, None, None] * e[:, :, None] * d[:, None, :]).sum(0)
        U, _, Vt = np.linalg.svd(S)
        Rsvd = Vt.T @ U.T
        if np.linalg.det(Rsvd) < 0:
            Vt[-1] *= -1
            Rsvd = Vt.T @ U.T
        np.testing.assert_allclose([[cs[f], -sn[f]], [sn[f], cs[f]]], Rsvd, atol=1e-10)


def test_elements_energy_is_the_jacobian_energy(bar):
    """sum area |J - R|^2 equals the per-triangle cotangent form of the energy."""
    mesh, left, right = bar
    rng = np.random.default_rng(2)
    data = arap_precompute(mesh, np.r_[left, right], energy="elements")
    x = mesh.vertices + 0.1 * rng.standard_normal(mesh.vertices.shape)
    cs, sn, e = _local_step(data, x)
    v, t = mesh.vertices, mesh.triangles
    total = 0.0
    for k in range(3):
        o, i, j = t[:, k], t[:, (k + 1) % 3], t[:, (k + 2) % 3]
        a, b = v[i] - v[o], v[j] - v[o]
        cot = np.einsum("ij,ij->i", a, b) / (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
        pe, de = v[i] - v[j], x[i] - x[j]
        re = np.c_[cs * pe[:, 0] - sn * pe[:, 1], sn * pe[:, 0] + cs * pe[:, 1]]
        total += float(np.sum(0.5 * cot * np.sum((de - re) ** 2, axis=1)))
    assert e == pytest.approx(total, rel=1e-10)


def test_anderson_acceleration_lowers_the_energy_faster(bar):
    mesh, left, right = bar
    v = mesh.vertices
    target = np.r_[v[left], (v[right] - [4.0, 0.5]) @ rot(np.pi / 2).T + [3.0, 2.5]]
    data = arap_precompute(mesh, np.r_[left, right])
    E0 = arap_solve(data, target, 15, return_energies=True)[1]
    E5 = arap_solve(data, target, 15, return_energies=True, accelerate=5)[1]
    ref = arap_solve(data, target, 400, return_energies=True, accelerate=5)[1][-1]
    assert E5[-1] - ref < 0.5 * (E0[-1] - ref)
    with pytest.raises(SketchError, match="accelerate"):
        arap_solve(data, target, 2, accelerate=-1)


def strip_shape(w: float = 5e-5):
    """A 2 x 2 square with a 4-long strip 2 w wide, a stroke along the strip's axis
    (the manifold fix's set-up: contour ``w`` from an isolated stroke) and one across
    the square."""
    e = 5.8 + w  # the strip ends w after the stroke, as the manifold fix makes it
    outer = np.array(
        [(0, 0), (2, 0), (2, 1 - w), (e, 1 - w), (e, 1 + w), (2, 1 + w), (2, 2), (0, 2)], float
    )
    xs = np.arange(0.6, 5.85, 0.2)
    strokes = [np.c_[xs, np.ones_like(xs)], np.c_[np.full(9, 0.5), np.linspace(0.2, 1.8, 9)]]
    return shape_from_polygons(outer, strokes=strokes), xs


def test_subresolution_vertices_are_slaved_and_turned():
    from alphacontours.arap_reduce import subresolution_reduction
    from alphacontours.necks import thin_triangles

    shape, _xs = strip_shape()
    mesh = shape.triangulate()
    v = mesh.vertices
    fixed = np.flatnonzero(v[:, 0] < 1e-9)
    red = subresolution_reduction(mesh, fixed)
    assert red is not None and red.n_slaves > 0
    # rows sum to one, the rest pose is reproduced, constrained vertices and every
    # vertex of a thick triangle away from the strip are masters
    np.testing.assert_allclose(np.asarray(red.P.sum(axis=1)).ravel(), 1.0)
    np.testing.assert_allclose(red.P @ v[red.masters] + red.offsets, v, atol=1e-12)
    assert np.isin(fixed, red.masters).all()
    assert np.abs(red.offsets).max() < red.width
    slaves = np.setdiff1d(np.arange(len(v)), red.masters)
    assert np.all(v[slaves, 0] > 2 - 1e-3)  # only strip vertices are slaved here
    thin = thin_triangles(mesh)
    assert np.isin(slaves, mesh.triangles[thin]).all()
    # a rigid motion of the constraints: everything moves rigidly to within the
    # resolution width (the solve translates the offsets, the end turns them); with
    # translated offsets only, the strip would be off by |o| |R - I| ~ the width
    R, tt = rot(1.1), np.array([2.0, -1.0])
    data = arap_precompute(mesh, fixed)
    assert data.reduction is not None
    x = arap_solve(data, v[fixed] @ R.T + tt, 10, initial="rigid")
    err = np.hypot(*(x - (v @ R.T + tt)).T)
    assert err.max() < 0.1 * red.width, err.max()
    # resolution=0: the plain discretisation
    assert arap_precompute(mesh, fixed, resolution=0).reduction is None
    with pytest.raises(SketchError, match="resolution"):
        arap_precompute(mesh, fixed, resolution=-1.0)


def test_strip_bent_without_flips():
    """The strip's end pulled round by up to 120 degrees: strokes carried, strip
    triangles (2e-5 of the diagonal wide) not flipped, energy non-increasing."""
    shape, xs = strip_shape()
    fixed = [(0.0, 0.0), (0.0, 1.0), (0.0, 2.0)]
    for to in [(5.0, 3.0), (3.0, 4.5), (1.0, 4.0)]:
        res = deform_sketch(shape, [((xs[-1], 1.0), to)], fixed)
        assert res.carried_vertices > 0
        assert res.flipped == 0
        E = res.energies
        assert np.all(np.diff(E) <= 1e-12 * E[0]) and E[-1] < 0.5 * E[0]
        for s, ids in zip(res.strokes, res.mesh.stroke_vertices):
            np.testing.assert_array_equal(s, res.vertices[ids])
        np.testing.assert_array_equal(res.vertices[res.handle_vertices[0]], to)


def test_free_component_moves_with_its_neighbourhood():
    mesh = triangulate_shape(
        shape_from_polygons([rect(0, 0, 1, 1), rect(1.2, 0, 2.2, 1)]), quality=30.0, max_area=0.02
    )
    v = mesh.vertices
    c = np.flatnonzero(v[:, 0] < 1e-9)
    data = arap_precompute(mesh, c)
    assert len(data.floating) == 1
    right = v[:, 0] > 1.1
    np.testing.assert_array_equal(np.sort(data.floating[0]), np.flatnonzero(right))
    # the left square translated: the right one follows with the same translation
    x = arap_solve(data, v[c] + [0.0, 0.5], 10)
    np.testing.assert_allclose(x[~right], v[~right] + [0.0, 0.5], atol=1e-9)
    np.testing.assert_allclose(x[right], v[right] + [0.0, 0.5], atol=1e-9)
    # rotated by 90 degrees about the origin: the right square turns with it, rigidly
    R = rot(np.pi / 2)
    x = arap_solve(data, v[c] @ R.T, 2, initial="rigid")
    np.testing.assert_allclose(x[right], v[right] @ R.T, atol=1e-6)


def test_bad_input(bar):
    mesh, _, _ = bar
    with pytest.raises(SketchError, match="distinct"):
        arap_precompute(mesh, [0, 0])
    with pytest.raises(SketchError, match="energy"):
        arap_precompute(mesh, [0], energy="x")
    data = arap_precompute(mesh, [0, 1])
    with pytest.raises(SketchError, match="shape"):
        arap_solve(data, np.zeros((3, 2)))


def sketch_shape():
    """A square ring shape with a hole and strokes along both boundaries."""
    outer, hole = rect(0, 0, 10, 10), rect(3, 3, 7, 7)[::-1]

    def ring(p, n=10):
        q = np.r_[p, p[:1]]
        return np.concatenate(
            [np.linspace(q[i], q[i + 1], n, endpoint=False) for i in range(len(p))] + [q[:1]]
        )

    return shape_from_polygons(outer, [hole], strokes=[ring(outer), ring(hole[::-1])])


def test_deform_sketch_full_and_filled():
    shape = sketch_shape()
    handles = [((10.0, 10.0), (12.0, 11.0))]
    fixed = [(0.0, 0.0), (10.0, 0.0)]
    full = deform_sketch(shape, handles, fixed, iterations=15)
    filled = deform_sketch(shape, handles, fixed, iterations=15, fill_holes=True)
    assert len(full.mesh.boundary_loops) == 2 and len(filled.mesh.boundary_loops) == 1
    for res in (full, filled):
        assert len(res.strokes) == 2
        for s, ids in zip(res.strokes, res.mesh.stroke_vertices):
            np.testing.assert_array_equal(s, res.vertices[ids])
        hv = res.handle_vertices[0]
        np.testing.assert_array_equal(res.vertices[hv], [12.0, 11.0])
        np.testing.assert_array_equal(res.vertices[res.fixed_vertices], [[0, 0], [10, 0]])
        assert np.all(np.diff(res.energies) <= 1e-12 * res.energies[0])
        assert res.shape.area > 0
    # with the hole filled, the hole's stroke moves with the solid; the full shape
    # deforms differently
    assert np.abs(full.strokes[1] - filled.strokes[1]).max() > 1e-3
    # a region radius constrains whole neighbourhoods
    reg = deform_sketch(shape, handles, fixed, iterations=5, radius=1.5)
    assert len(reg.handle_vertices) > 1
    with pytest.raises(SketchError, match="different targets"):
        deform_sketch(shape, [((0.0, 0.0), (1.0, 1.0))], [(0.0, 0.0)])
    with pytest.raises(SketchError, match="at least one handle"):
        deform_sketch(shape, [], fixed)


def test_handles_file_and_cli(tmp_path, capsys):
    f = tmp_path / "h.json"
    f.write_text(json.dumps({"fixed": [[0, 0]], "handles": [{"from": [1, 2], "to": [3, 4]}]}))
    h, fx, r = read_handles(f)
    np.testing.assert_array_equal(h, [[[1, 2], [3, 4]]])
    np.testing.assert_array_equal(fx, [[0, 0]])
    assert r is None
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"handles": [{"from": [1, 2]}]}))
    with pytest.raises(SketchError, match='"from" and "to"'):
        read_handles(bad)

    import alphacontours as ac

    th = np.linspace(0, 2 * np.pi, 80, endpoint=False)
    circle = np.c_[50 + 40 * np.cos(th), 50 + 40 * np.sin(th)]
    x = np.linspace(20.0, 80.0, 31)
    sk = tmp_path / "s.json"
    ac.Sketch.from_polylines(
        [circle, np.c_[x, np.full_like(x, 50.0)]], closed=[True, False]
    ).save_json(sk)
    f.write_text(json.dumps({"fixed": [[10, 50]], "handles": [{"from": [90, 50], "to": [95, 70]}]}))
    out = tmp_path / "d.svg"
    assert (
        main(
            [
                "deform",
                str(sk),
                "--handles",
                str(f),
                "-o",
                str(out),
                "--png",
                str(tmp_path / "d.png"),
                "--iterations",
                "5",
            ]
        )
        == 0
    )
    back = ac.load(out)
    assert back.n_strokes == 2
    assert (tmp_path / "d.png").stat().st_size > 1000
    with pytest.raises(SystemExit) as e:
        main(["deform", str(sk), "--handles", str(bad), "-o", str(out)])
    assert e.value.code == 2


def test_figure(bar, tmp_path):
    shape = sketch_shape()
    res = deform_sketch(shape, [((10.0, 10.0), (12.0, 11.0))], [(0.0, 0.0)], iterations=3)
    deform_figure(res, title="t").savefig(tmp_path / "f.png", dpi=40)
    assert (tmp_path / "f.png").stat().st_size > 1000


def fig22_handles(shape):
    """The gallery's Fig. 22 set-up: the topmost sample moved right by 0.15 x the
    diagonal, the bottommost fixed, regions of three sampling steps."""
    pts = np.concatenate([s for s in shape.strokes if len(s)])
    x0, y0, x1, y1 = shape.bbox
    diag = np.hypot(x1 - x0, y1 - y0)
    top, bottom = pts[np.argmin(pts[:, 1])], pts[np.argmax(pts[:, 1])]
    return [(top, top + np.array([0.15 * diag, 0.0]))], [bottom], 3.0 * shape.step, diag


@pytest.mark.shared
@pytest.mark.parametrize(
    "name, fills",
    [
        ("Koala.svg", (False,)),
        ("Penguin.svg", (True,)),
        ("fish.svg", (False,)),
        ("Rabbit_05.svg", (False, True)),
        ("Art_freeform_DR_05_norm_full.svg", (False,)),
    ],
)
def test_corpus_deformation(shared, name, fills):
    """Energy non-increasing (up to round-off of the sketch's scale), pieces without a
    handle carried along, strokes carried without flipped triangles."""
    shape = ac_load(shared / "sketches/alphacontours-paper" / name)
    handles, fixed, radius, diag = fig22_handles(shape)
    for fill in fills:
        res = deform_sketch(shape, handles, fixed, radius=radius, fill_holes=fill)
        E = res.energies
        assert np.all(np.diff(E) <= 1e-9 * E[0] + 1e-12 * diag**2), E
        t, x = res.mesh.triangles, res.vertices
        e1, e2 = x[t[:, 1]] - x[t[:, 0]], x[t[:, 2]] - x[t[:, 0]]
        flipped = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] <= 0
        assert res.flipped == int(flipped.sum()) == 0
        # every piece without a handle moved rigidly (same pairwise distances)
        if res.floating_pieces:
            data = arap_precompute(res.mesh, res.handle_vertices[:1])
            for piece in data.floating[:5]:
                if len(piece) > 1 and not np.isin(piece, res.handle_vertices).any():
                    p = res.mesh.vertices[piece]
                    q = x[piece]
                    d0 = np.hypot(*(p - p[0]).T)
                    np.testing.assert_allclose(np.hypot(*(q - q[0]).T), d0, atol=1e-6 * diag)


def side_handles(shape):
    """The leftmost stroke sample moved up by 0.2 x the diagonal, the rightmost fixed
    (``benches/arap_flips.py --rules side``)."""
    pts = np.concatenate([s for s in shape.strokes if len(s)])
    x0, y0, x1, y1 = shape.bbox
    diag = float(np.hypot(x1 - x0, y1 - y0))
    left, right = pts[np.argmin(pts[:, 0])], pts[np.argmax(pts[:, 0])]
    return [(left, left + np.array([0.0, -0.2 * diag]))], [right], 3.0 * shape.step


@pytest.mark.shared
@pytest.mark.parametrize(
    "path",
    [
        "alphacontours-paper/Rabbit_05.svg",
        "alphacontours-paper/Witch_08.svg",
        "alphacontours-paper/Kettle_simp.svg",
        "strokestrip-examples/lady_SA_cluster.scap",
        "tu-berlin/161.svg",
    ],
)
def test_no_flipped_triangles(shared, path):
    """Flipped triangles (signed area <= 0 after the deformation) on sketches that had
    them before the sub-resolution vertices were slaved (holes kept: 2, 6, 0, 8 and 22
    flips with the Fig. 22 handles; 1, 1, 6, 3 and 8 with the side handles): none with
    the Fig. 22 handles (holes kept and filled) and the side handles (holes kept; filled,
    Rabbit still folds 6 triangles in 50 iterations, none in 200: docs/operators.md);
    and the resolution=0 discretisation still flips there, so the count is not
    vacuous."""
    shape = ac_load(shared / "sketches" / path)
    handles, fixed, radius, _ = fig22_handles(shape)
    sides = side_handles(shape)
    runs = [(handles, fixed, radius, False), (handles, fixed, radius, True), (*sides, False)]
    for h, f, r, fill in runs:
        res = deform_sketch(shape, h, f, radius=r, fill_holes=fill)
        t, x = res.mesh.triangles, res.vertices
        e1, e2 = x[t[:, 1]] - x[t[:, 0]], x[t[:, 2]] - x[t[:, 0]]
        assert int(np.sum(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] <= 0)) == 0, (h, fill)
        for s, ids in zip(res.strokes, res.mesh.stroke_vertices):
            np.testing.assert_array_equal(s, x[ids])  # samples are mesh vertices
        E = res.energies
        assert np.all(np.diff(E) <= 1e-9 * E[0]) and E[-1] < 0.5 * E[0]
    plain = sum(
        deform_sketch(shape, h, f, radius=r, resolution=0, accelerate=0).flipped
        for h, f, r, _ in runs[::2]
    )
    assert plain > 0


def ac_load(path):
    import alphacontours as ac

    return ac.alpha_contours(ac.load(path))


def test_handles_are_checked(tmp_path, capsys):
    from alphacontours.domain import SnapWarning

    shape = sketch_shape()  # a 10 x 10 ring with a 4 x 4 hole, alpha NaN: 1% of the box
    with pytest.raises(SketchError, match="outside the sketch's bounding box"):
        deform_sketch(shape, [((99999.0, 99999.0), (0.0, 0.0))], [(0.0, 0.0)])
    with pytest.warns(SnapWarning, match="handle"):
        deform_sketch(shape, [((5.0, 5.0), (6.0, 5.0))], [(0.0, 0.0)])  # in the hole
