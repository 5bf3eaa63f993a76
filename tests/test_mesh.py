"""Tests of alphacontours.mesh: PSLG cleaning, even-odd classification, invariants."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely

from alphacontours.errors import AlphaContoursError, SketchError
from alphacontours.mesh import SketchMesh, triangulate_shape
from alphacontours.shape import Contour, SketchShape, shape_from_polygons
from conftest import SHARED

REFERENCE = SHARED / "reference" / "original_cpp"


def circle(n: int, r: float = 1.0, c: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.c_[c[0] + r * np.cos(t), c[1] + r * np.sin(t)]


def square(n: int, lo: float, hi: float) -> np.ndarray:
    """Counter-clockwise square [lo, hi]^2 with n points per side."""
    t = lo + (hi - lo) * np.arange(n) / n
    u = hi - (t - lo)
    z, o = np.full(n, lo), np.full(n, hi)
    return np.concatenate([np.c_[t, z], np.c_[o, t], np.c_[u, o], np.c_[z, u]])


def polygon_of(shape: SketchShape) -> shapely.Geometry:
    """The shape as a shapely geometry by the even-odd rule."""
    g = shapely.Polygon()
    for c in shape.contours:
        g = shapely.symmetric_difference(g, shapely.Polygon(c.points))
    return g


def check_invariants(mesh: SketchMesh, shape: SketchShape, area_rtol: float = 1e-9) -> None:
    v, t = mesh.vertices, mesh.triangles
    assert v.shape[1] == 2 and t.shape[1] == 3
    assert np.all(np.isfinite(v))
    areas = mesh.triangle_areas()
    assert np.all(areas > 0), "every triangle counter-clockwise with positive area"
    assert mesh.area == pytest.approx(shape.area, rel=area_rtol)
    # every triangle inside the shape
    geom = polygon_of(shape)
    cen = v[t].mean(axis=1)
    assert np.all(shapely.contains_xy(shapely.buffer(geom, 1e-9 * np.ptp(v)), cen[:, 0], cen[:, 1]))
    # manifold with boundary: each undirected edge in <= 2 triangles, directed in <= 1
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    assert len(np.unique(e, axis=0)) == len(e)
    und, cnt = np.unique(np.sort(e, axis=1), axis=0, return_counts=True)
    assert cnt.max() <= 2
    # boundary edges = the edges in one triangle; they form the loops, which lie on contours
    bnd = und[cnt == 1]
    loops_e = np.sort(mesh.boundary_edges, axis=1)
    assert len(loops_e) == len(bnd)
    assert set(map(tuple, loops_e)) == set(map(tuple, bnd))
    boundary = shapely.MultiLineString([np.r_[c.points, c.points[:1]] for c in shape.contours])
    mids = 0.5 * (v[bnd[:, 0]] + v[bnd[:, 1]])
    d = shapely.distance(shapely.points(mids), boundary)
    assert d.max() <= 1e-9 * np.ptp(v)
    # loops have the mesh on their left: their signed areas add up to the area
    loop_area = 0.0
    for lp in mesh.boundary_loops:
        p = v[lp]
        q = np.roll(p, -1, axis=0)
        loop_area += 0.5 * np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1])
    assert loop_area == pytest.approx(mesh.area, rel=1e-9)
    # stroke samples are vertices
    assert len(mesh.stroke_vertices) == len(shape.strokes)
    for s, ids in zip(shape.strokes, mesh.stroke_vertices):
        assert len(ids) == len(s)
        assert np.abs(v[ids] - s).max() <= 1e-9 * np.ptp(v)


def test_square_with_hole_and_strokes():
    rng = np.random.default_rng(1)
    strokes = [
        np.c_[np.linspace(-1.5, 1.5, 40), np.full(40, 1.2)],
        rng.uniform(-1.9, -1.1, (30, 2)),
    ]
    shape = shape_from_polygons([square(10, -2, 2)], holes=[circle(60, 0.7)], strokes=strokes)
    mesh = triangulate_shape(shape)
    check_invariants(mesh, shape)
    assert len(mesh.boundary_loops) == 2
    assert mesh.info["obtuse_boundary_edges"] == 0


@pytest.mark.parametrize("quality, max_area", [(30.0, None), (25.0, 0.01), (None, 0.02)])
def test_quality_refinement(quality, max_area):
    shape = shape_from_polygons(
        [circle(80, 2.0)], holes=[circle(30, 0.5, (0.5, 0.2))], strokes=[circle(25, 1.2)]
    )
    mesh = triangulate_shape(shape, quality=quality, max_area=max_area)
    check_invariants(mesh, shape)
    if max_area is not None:
        assert mesh.triangle_areas().max() <= max_area * (1 + 1e-9)
    if quality is not None:
        v, t = mesh.vertices, mesh.triangles
        ang = []
        for k in range(3):
            a = v[t[:, (k + 1) % 3]] - v[t[:, k]]
            b = v[t[:, (k + 2) % 3]] - v[t[:, k]]
            cos = np.einsum("ij,ij->i", a, b)
            cos /= np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
            ang.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
        assert np.min(ang) >= quality - 1e-6


def test_several_components_and_orientation_normalised():
    # clockwise exterior given on purpose, a shapely polygon with a hole, a multipolygon
    poly = shapely.Polygon(square(4, 3, 5), [circle(20, 0.4, (4, 4))])
    multi = shapely.MultiPolygon([shapely.Polygon(circle(24, 0.5, (7, 7)))])
    s1 = shape_from_polygons([circle(40)[::-1], poly])
    s2 = shape_from_polygons(multi)
    for shape in (s1, s2):
        for c in shape.contours:
            assert (c.signed_area > 0) == (c.kind == "exterior")
        check_invariants(triangulate_shape(shape), shape)
    assert [c.kind for c in s1.contours] == ["exterior", "exterior", "interior"]


def test_duplicates_are_merged_and_strokes_mapped():
    ring = circle(50)
    ring = np.insert(ring, 10, ring[10] + 1e-13, axis=0)  # near duplicate
    ring = np.insert(ring, 20, ring[20], axis=0)  # exact duplicate (zero-length edge)
    stroke = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.0], [0.1 + 1e-14, 0.0], [0.2, 0.1]])
    shape = SketchShape(alpha=1.0, contours=[Contour("exterior", ring)], strokes=[stroke])
    mesh = triangulate_shape(shape)
    check_invariants(mesh, shape)
    ids = mesh.stroke_vertices[0]
    assert ids[1] == ids[2] == ids[3] != ids[0]
    assert mesh.info["merged_points"] >= 4


def test_stroke_samples_on_contour_edges_split_them():
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    # samples exactly on the bottom edge and on a vertex, plus interior ones
    stroke = np.array([[0.25, 0.0], [0.5, 0.0], [0.5, 0.5], [1.0, 1.0], [0.5, 1e-15]])
    shape = shape_from_polygons(sq, strokes=[stroke])
    mesh = triangulate_shape(shape)
    check_invariants(mesh, shape)
    assert mesh.info["split_segments"] >= 2
    on_boundary = set(mesh.boundary_vertices.tolist())
    ids = mesh.stroke_vertices[0]
    assert {int(ids[0]), int(ids[1]), int(ids[3])} <= on_boundary


def test_collinear_overlapping_contours_do_not_crash_triangle():
    # two squares sharing part of an edge, once exactly and once 1e-13 apart: the classic
    # "Topological inconsistency after splitting a segment" input
    a = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    for eps in (0.0, 1e-13, -1e-13):
        b = np.array([[1.0 + eps, 0.5], [2.0, 0.5], [2.0, 1.5], [1.0 - eps, 1.5]])
        shape = shape_from_polygons([a, b])
        mesh = triangulate_shape(shape)
        assert mesh.area == pytest.approx(2.0, rel=1e-9)
        assert np.all(mesh.triangle_areas() > 0)
    # nearly collinear overlap along a long edge, slightly tilted
    c = np.array([[0.2, 1e-12], [0.8, -1e-12], [0.8, -0.5], [0.2, -0.5]])
    shape = shape_from_polygons([a, c])
    mesh = triangulate_shape(shape)
    assert mesh.area == pytest.approx(shape.area, rel=1e-9)


def test_crossing_contours_even_odd():
    a = square(3, 0.0, 2.0)
    b = square(3, 1.0, 3.0)
    shape = shape_from_polygons([a, b])  # overlapping exteriors: even-odd keeps the XOR
    mesh = triangulate_shape(shape)
    assert mesh.info["crossings"] == 2
    assert mesh.area == pytest.approx(polygon_of(shape).area, rel=1e-9)
    assert mesh.area == pytest.approx(6.0, rel=1e-9)


def test_antenna_edges_are_dropped():
    # a contour that runs out along a zero-width antenna and back
    ring = np.array([[0, 0], [1, 0], [1, 0.5], [2, 0.5], [1, 0.5], [1, 1], [0, 1.0]])
    shape = SketchShape(alpha=1.0, contours=[Contour("exterior", ring)])
    mesh = triangulate_shape(shape)
    assert mesh.info["dropped_segments"] == 2
    assert mesh.area == pytest.approx(1.0, rel=1e-12)
    assert 2.0 not in mesh.vertices[:, 0]


def test_outside_samples():
    shape = shape_from_polygons(circle(30), strokes=[np.array([[0.0, 0.0], [5.0, 5.0]])])
    with pytest.raises(SketchError, match="stroke 0 sample 1"):
        triangulate_shape(shape)
    mesh = triangulate_shape(shape, outside="nearest")
    assert mesh.info["outside_samples"] == 1
    assert np.linalg.norm(mesh.vertices[mesh.stroke_vertices[0][1]] - [5, 5]) < 6.1


@pytest.mark.parametrize(
    "contours, strokes, message",
    [
        ([Contour("exterior", np.array([[0, 0], [1, np.nan], [0, 1.0]]))], [], "NaN"),
        ([Contour("exterior", np.array([[0, 0], [1, np.inf], [0, 1.0]]))], [], "NaN"),
        ([Contour("exterior", np.zeros((4, 3)))], [], r"expected an \(n, 2\) array"),
        ([Contour("exterior", np.array([[0, 0], [1, 1], [2, 2.0]]))], [], "no area"),
        ([Contour("exterior", np.array([[0, 0], [0, 0], [0, 0.0]]))], [], "no area"),
        ([], [], "no contours"),
        ([Contour("exterior", circle(10))], [np.array([[0.0, np.nan]])], "stroke 0"),
    ],
)
def test_bad_input_raises_sketch_error(contours, strokes, message):
    shape = SketchShape(alpha=1.0, contours=contours, strokes=strokes)
    with pytest.raises(SketchError, match=message):
        triangulate_shape(shape)


def test_bad_options():
    shape = shape_from_polygons(circle(10))
    with pytest.raises(SketchError, match="quality"):
        triangulate_shape(shape, quality=75)
    with pytest.raises(SketchError, match="max_area"):
        triangulate_shape(shape, max_area=-1.0)
    with pytest.raises(SketchError, match="outside"):
        triangulate_shape(shape, outside="drop")
    with pytest.raises(SketchError):
        shape_from_polygons([np.array([[0, 0], [1, 0.0]])])
    assert issubclass(SketchError, AlphaContoursError)


def test_export_roundtrip(tmp_path):
    shape = shape_from_polygons(
        [square(5, 0, 1)],
        holes=[circle(12, 0.2, (0.5, 0.5))],
        strokes=[np.array([[0.1, 0.1], [0.2, 0.15], [0.25, 0.1]])],
    )
    mesh = triangulate_shape(shape)
    mesh.save(tmp_path / "m.npz")
    back = SketchMesh.load(tmp_path / "m.npz")
    np.testing.assert_array_equal(back.vertices, mesh.vertices)
    np.testing.assert_array_equal(back.triangles, mesh.triangles)
    assert all(np.array_equal(a, b) for a, b in zip(back.stroke_vertices, mesh.stroke_vertices))
    assert all(np.array_equal(a, b) for a, b in zip(back.boundary_loops, mesh.boundary_loops))
    mesh.save(tmp_path / "m.obj")
    lines = (tmp_path / "m.obj").read_text().splitlines()
    assert sum(ln.startswith("v ") for ln in lines) == mesh.n_vertices
    assert sum(ln.startswith("f ") for ln in lines) == mesh.n_triangles
    faces = np.array([ln.split()[1:] for ln in lines if ln.startswith("f ")], dtype=int) - 1
    # mesh files are upright (y flipped), so each triangle's vertex order is reversed
    np.testing.assert_array_equal(faces, mesh.triangles[:, ::-1])
    mesh.save(tmp_path / "m.obj", sketch_frame=True)
    lines = (tmp_path / "m.obj").read_text().splitlines()
    faces = np.array([ln.split()[1:] for ln in lines if ln.startswith("f ")], dtype=int) - 1
    np.testing.assert_array_equal(faces, mesh.triangles)
    mesh.save(tmp_path / "m.ply")
    text = (tmp_path / "m.ply").read_text()
    assert f"element vertex {mesh.n_vertices}" in text
    assert f"element face {mesh.n_triangles}" in text
    with pytest.raises(SketchError, match="unknown mesh format"):
        mesh.save(tmp_path / "m.gltf")


def sliver_shape() -> SketchShape:
    """A unit disk with an isolated stroke's sliver (width 2e-5 bbox) attached to it."""
    length, h_contour, h_stroke = 1.0, 0.02, 0.03
    eps = 1e-5 * np.hypot(2.0 + length, 2.0)
    th0 = np.arcsin(eps)
    th = np.linspace(th0, 2 * np.pi - th0, 160)
    disk = np.c_[np.cos(th), np.sin(th)]
    x = np.arange(np.cos(th0) + h_contour, 1 + length - h_contour / 2, h_contour)
    phi = np.linspace(-np.pi / 2, np.pi / 2, 7)
    tip = np.c_[1 + length + eps * np.cos(phi), eps * np.sin(phi)]
    ring = np.concatenate(
        [disk, np.c_[x, np.full_like(x, -eps)], tip, np.c_[x[::-1], np.full_like(x, eps)]]
    )
    xs = np.arange(0.5, 1 + length + 1e-9, h_stroke)
    return shape_from_polygons([ring], strokes=[np.c_[xs, np.zeros_like(xs)]])


def test_sliver_mesh_is_conforming():
    shape = sliver_shape()
    plain = triangulate_shape(shape, conforming=False)
    mesh = triangulate_shape(shape)
    for m in (plain, mesh):
        check_invariants(m, shape)
    assert mesh.info["obtuse_boundary_edges"] == 0
    # about one projection per stroke sample and side, not a refinement of the sliver
    assert mesh.info["conforming_points"] <= 2 * len(shape.strokes[0]) + 10
    assert mesh.n_vertices < 2 * plain.n_vertices


def load_reference(name: str) -> tuple[SketchShape, dict]:
    d = json.loads((REFERENCE / name).read_text())
    flip = np.array([1.0, -1.0])  # the reference files are y-down
    contours = [
        Contour(
            "exterior" if c["kind"] == "exterior" else "interior",
            np.asarray(c["points"], dtype=float)[:-1] * flip,
        )
        for c in d["contours"]
    ]
    strokes = [np.asarray(c, dtype=float) * flip for c in d["curves"]]
    return SketchShape(alpha=d["alpha"], contours=contours, strokes=strokes), d


@pytest.mark.skipif(not REFERENCE.is_dir(), reason="shared reference data not available")
@pytest.mark.parametrize(
    "name", ["alphacontours-paper__Letter_A.json", "alphacontours-paper__fish__svg.json"]
)
def test_reference_shapes(name):
    """Contours of the original C++ (before the manifold fix: zero-width antennas)."""
    shape, d = load_reference(name)
    mesh = triangulate_shape(shape, outside="nearest")
    assert mesh.area == pytest.approx(d["area"], rel=1e-9)
    assert np.all(mesh.triangle_areas() > 0)
    e = np.sort(
        np.concatenate(
            [mesh.triangles[:, [0, 1]], mesh.triangles[:, [1, 2]], mesh.triangles[:, [2, 0]]]
        ),
        axis=1,
    )
    assert np.unique(e, axis=0, return_counts=True)[1].max() <= 2
    # samples off the meshed region are those on zero-width antennas of the contours
    assert mesh.info["outside_samples"] < 0.2 * d["n_samples"]


def test_needle_spike_narrower_than_1e9_keeps_its_stroke_samples():
    """The manifold fix caps its offset at a quarter of the local feature size, so a
    stroke whose last two samples are close sits at the tip of a spike ~1e-10 of the
    diagonal wide (seen on 7 corpus sketches). Merging the spike's two sides would cancel
    it and leave the samples outside the mesh."""
    half = 2e-10 * np.hypot(12.0, 10.0)  # half-width at the base
    ring = np.array([[0, 0], [10, 0], [10, 5 - half], [12, 5], [10, 5 + half], [10, 10], [0, 10.0]])
    xs = np.array([8.0, 9.0, 10.0, 10.5, 11.0, 11.9, 12.0])
    stroke = np.c_[xs, np.full_like(xs, 5.0)]
    shape = shape_from_polygons(ring, strokes=[stroke])
    mesh = triangulate_shape(shape)
    check_invariants(mesh, shape)
    assert mesh.info["outside_samples"] == 0
    assert mesh.area == pytest.approx(100.0 + 2 * half, rel=1e-12)
    # the old tolerance (1e-9 of the diagonal) cancels the spike
    with pytest.raises(SketchError, match="lies outside the shape"):
        triangulate_shape(shape, merge_tol=1e-9)


def test_holes_kept_or_filled():
    """A sample in a hole is outside the holed mesh and a vertex of the filled one (the
    exteriors alone, as ``deform_sketch(fill_holes=True)`` meshes them)."""
    stroke = np.array([[0.0, 0.0], [1.5, 0.0], [-1.5, 1.5]])
    shape = shape_from_polygons([square(10, -2, 2)], holes=[circle(40, 0.7)], strokes=[stroke])
    holed = triangulate_shape(shape, outside="nearest")
    assert holed.info["outside_samples"] == 1
    assert holed.area == pytest.approx(16.0 + shape.interiors[0].signed_area, rel=1e-12)  # cw < 0
    filled_shape = shape_from_polygons([c.points for c in shape.exteriors], strokes=shape.strokes)
    filled = triangulate_shape(filled_shape)
    check_invariants(filled, filled_shape)
    assert filled.area == pytest.approx(16.0, rel=1e-12)
    assert filled.info["outside_samples"] == 0
    assert np.array_equal(filled.vertices[filled.stroke_vertices[0]], stroke)
    assert len(filled.boundary_loops) == 1 and len(holed.boundary_loops) == 2
