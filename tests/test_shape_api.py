"""SketchShape methods on a hand-made shape, and on the real pipeline."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import alphacontours as ac
from alphacontours import AlphaContoursError, Contour, SketchError, SketchShape, _core

CONTRACT_KEYS = {"alpha", "step", "strokes", "contours", "gap_segments", "area", "timings"}


def square(x0: float, y0: float, x1: float, y1: float, kind: str = "exterior") -> Contour:
    """An axis-aligned square contour oriented for its kind."""
    p = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)
    return Contour(kind, p if kind == "exterior" else p[::-1].copy())


# -- containment ----------------------------------------------------------------------------


def test_area(square_with_hole: SketchShape) -> None:
    assert square_with_hole.area == pytest.approx(100 - 16)
    assert len(square_with_hole.exteriors) == 1 and len(square_with_hole.interiors) == 1


def test_contains(square_with_hole: SketchShape) -> None:
    pts = [[1, 1], [5, 5], [20, 5], [-0.1, 5], [8.5, 2], [6.9, 6.9], [7.1, 7.1]]
    got = square_with_hole.contains(pts)
    assert got.dtype == bool and got.shape == (7,)
    assert got.tolist() == [True, False, False, False, True, False, True]


def test_boundary_counts_as_inside(square_with_hole: SketchShape) -> None:
    boundary = [[0, 5], [10, 10], [5, 0], [3, 5], [7, 3], [5, 7]]
    assert square_with_hole.contains(boundary).all()
    # Tolerance: default 1e-9 of the diagonal; explicit values widen it.
    assert not square_with_hole.contains([10.001, 5])
    assert square_with_hole.contains([10.001, 5], tol=0.01)
    assert square_with_hole.contains([5, 6.999], tol=0.01)  # near the hole's boundary


def test_contains_single_point_and_bad_shape(square_with_hole: SketchShape) -> None:
    assert square_with_hole.contains([1.0, 1.0]) is True
    assert square_with_hole.contains(np.empty((0, 2))).shape == (0,)
    with pytest.raises(SketchError, match=r"expected an \(N, 2\) array, got shape \(2, 3\)"):
        square_with_hole.contains(np.zeros((2, 3)))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-2, 12), st.floats(-2, 12)), min_size=1, max_size=50))
def test_contains_agrees_with_shapely(pts) -> None:
    shapely = pytest.importorskip("shapely")
    shape = SketchShape(
        alpha=1.0,
        contours=[
            square(0, 0, 10, 10),
            square(3, 3, 7, 7, "interior"),
            Contour("exterior", np.array([[4.0, 4.0], [6.0, 4.0], [5.0, 6.0]])),
        ],
    )
    pts = np.array(pts, dtype=float)
    geom = shape.to_shapely()
    assert geom.is_valid
    far = shapely.distance(geom.boundary, shapely.points(pts)) > 1e-6
    ours = shape.contains(pts)
    theirs = shapely.contains_xy(geom, pts[:, 0], pts[:, 1])
    assert (ours[far] == theirs[far]).all()


# -- export ------------------------------------------------------------------------------------


def test_to_json_is_the_contract(square_with_hole: SketchShape, tmp_path: Path) -> None:
    text = square_with_hole.to_json()
    d = json.loads(text)
    assert set(d) == CONTRACT_KEYS
    assert d["alpha"] == 1.5 and d["step"] == 0.5 and d["area"] == pytest.approx(84)
    assert d["timings"] == {"total": 0.001}
    assert [c["kind"] for c in d["contours"]] == ["exterior", "interior"]
    assert d["contours"][0]["points"] == [[0, 0], [10, 0], [10, 10], [0, 10]]
    assert d["gap_segments"] == [[[1.0, 1.0], [0.0, 0.0]]]
    assert d["strokes"][2] == [[1, 1], [2, 2], [1, 8.5]]
    p = tmp_path / "s.json"
    assert square_with_hole.to_json(p) == text and p.read_text() == text
    back = SketchShape.from_json(p)
    assert back.area == pytest.approx(84) and back.alpha == 1.5
    assert len(back.strokes) == 3 and back.gap_segments.shape == (1, 2, 2)


def test_to_json_without_timings_or_step() -> None:
    shape = SketchShape(alpha=2.0, contours=[square(0, 0, 1, 1)])
    d = json.loads(shape.to_json())
    assert d["step"] is None and d["timings"] == {"total": 0.0}
    assert d["strokes"] == [] and d["gap_segments"] == []


def test_to_svg(square_with_hole: SketchShape, tmp_path: Path) -> None:
    text = square_with_hole.to_svg(tmp_path / "s.svg", gaps=True)
    assert (tmp_path / "s.svg").read_text() == text
    root = ET.fromstring(text)
    ns = {"svg": "http://www.w3.org/2000/svg"}
    shape_path = root.find("svg:path[@id='shape']", ns)
    assert shape_path is not None and shape_path.get("fill-rule") == "evenodd"
    assert shape_path.get("d").count("M") == 2 and shape_path.get("d").count("Z") == 2
    strokes = root.find("svg:g[@id='strokes']", ns)
    assert len(strokes) == 3
    assert len(root.find("svg:g[@id='gaps']", ns)) == 1
    assert square_with_hole._repr_svg_().startswith("<svg")


def test_to_geojson(square_with_hole: SketchShape) -> None:
    doc = json.loads(square_with_hole.to_geojson())
    geom = doc["features"][0]["geometry"]
    assert geom["type"] == "MultiPolygon"
    (poly,) = geom["coordinates"]
    assert len(poly) == 2  # exterior + one hole
    for ring in poly:
        assert ring[0] == ring[-1] and len(ring) == 5
    assert doc["features"][0]["properties"]["area"] == pytest.approx(84)


def test_to_shapely(square_with_hole: SketchShape) -> None:
    pytest.importorskip("shapely")
    g = square_with_hole.to_shapely()
    assert g.geom_type == "MultiPolygon" and g.is_valid
    assert g.area == pytest.approx(84)
    assert len(g.geoms) == 1 and len(g.geoms[0].interiors) == 1


def test_holes_go_to_the_smallest_enclosing_exterior() -> None:
    # A square with a hole, an island in the hole, and a hole in the island.
    shape = SketchShape(
        alpha=1.0,
        contours=[
            square(0, 0, 10, 10),
            square(2, 2, 8, 8, "interior"),
            square(3, 3, 7, 7),
            square(4, 4, 6, 6, "interior"),
        ],
    )
    polys = shape.polygons()
    assert [len(hs) for _, hs in polys] == [1, 1]
    np.testing.assert_array_equal(polys[1][1][0], shape.contours[3].points)
    assert shape.area == pytest.approx(100 - 36 + 16 - 4)
    assert shape.contains([[1, 1], [2.5, 2.5], [3.5, 3.5], [5, 5]]).tolist() == [
        True,
        False,
        True,
        False,
    ]


def test_save_png(square_with_hole: SketchShape, tmp_path: Path) -> None:
    p = tmp_path / "s.png"
    square_with_hole.save_png(p, title="square")
    assert p.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


# -- validation ----------------------------------------------------------------------------------


def test_validate_accepts_a_valid_shape(square_with_hole: SketchShape) -> None:
    square_with_hole.validate()


@pytest.mark.parametrize(
    "contours, strokes, problem",
    [
        ([Contour("exterior", np.array([[0.0, 0], [2, 2], [2, 0], [0, 2]]))], [], "edges meet"),
        ([square(0, 0, 2, 2), square(1, 1, 3, 3)], [], "edges meet"),
        ([square(0, 0, 1, 1), square(1, 0, 2, 1)], [], "edges meet"),  # touching
        ([Contour("interior", square(0, 0, 2, 2).points)], [], "wrongly oriented"),
        ([square(0, 0, 2, 2)], [np.array([[1.0, 1.0], [3.0, 1.0]])], "outside the shape"),
        ([Contour("hole", square(0, 0, 2, 2).points)], [], "kind 'hole'"),
    ],
    ids=["bow-tie", "overlapping", "touching", "orientation", "sample-outside", "bad-kind"],
)
def test_validate_rejects(contours, strokes, problem: str) -> None:
    shape = SketchShape(alpha=1.0, contours=contours, strokes=strokes)
    with pytest.raises(AlphaContoursError, match=problem) as info:
        shape.validate()
    assert info.value.stage == "validate"


# -- errors from the core -------------------------------------------------------------------------


def test_a_rust_panic_becomes_an_alphacontours_error() -> None:
    with pytest.raises(AlphaContoursError, match=r"internal error in stage 'test': boom") as info:
        _core._panic_for_tests("boom")
    assert info.value.stage == "test" and not isinstance(info.value, SketchError)


def test_core_input_errors_are_sketch_errors() -> None:
    with pytest.raises(SketchError, match=r"stroke 0: expected an \(n, 2\) array"):
        _core.preprocess([np.zeros((3, 3))])
    with pytest.raises(SketchError, match="gap_rule: expected 'paper' or 'original'"):
        _core.alpha_contours(
            [np.zeros((3, 2))], options=ac.ShapeOptions().replace(gaps={"rule": "nope"})
        )


@pytest.mark.parametrize(
    "kwargs, problem",
    [
        ({"alpha": -1.0}, "alpha"),
        ({"alpha": float("nan")}, "alpha"),
        ({"alpha": "big"}, "alpha"),
        ({"step": 0.0}, "step"),
        ({"gap_rule": "nope"}, "gap_rule"),
        ({"ball_distance": "nope"}, "ball_distance"),
        ({"manifold_eps": -1.0}, "manifold_eps"),
    ],
)
def test_bad_options(kwargs: dict, problem: str) -> None:
    with pytest.raises(SketchError, match=problem):
        ac.alpha_contours([np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])], **kwargs)


# -- the real pipeline ----------------------------------------------------------------------


def _ring_with_hatching() -> list[np.ndarray]:
    t = np.linspace(0, 2 * np.pi, 200)
    outer = np.stack([50 + 40 * np.cos(t), 50 + 40 * np.sin(t)], axis=1)
    hatch = []  # vertical lines 4 apart, each stopping 1 unit short of the circle
    for x in np.arange(14.0, 88.0, 4.0):
        h = math.sqrt(40**2 - (x - 50) ** 2) - 1.0
        y = np.linspace(50 - h, 50 + h, 40)
        hatch.append(np.stack([np.full_like(y, x), y], axis=1))
    return [outer, *hatch]


def _check_real_shape(shape: SketchShape) -> None:
    assert shape.contours and shape.alpha > 0 and shape.step > 0
    assert shape.area > 0
    assert "total" in shape.timings
    shape.validate()
    samples = np.concatenate(shape.strokes)
    assert shape.contains(samples).all()
    d = json.loads(shape.to_json())
    assert set(d) == CONTRACT_KEYS


def test_pipeline_on_hand_made_strokes() -> None:
    sk = ac.Sketch.from_polylines(_ring_with_hatching())
    shape = ac.alpha_contours(sk, alpha=6.0)
    _check_real_shape(shape)
    # Hatching 4 apart fills the disc at alpha 6: no hole, about the disc's area.
    assert len(shape.exteriors) == 1 and not shape.interiors
    assert shape.area == pytest.approx(math.pi * 40**2, rel=0.05)
    # A list of arrays works as well as a Sketch.
    shape2 = ac.alpha_contours(_ring_with_hatching(), alpha=6.0)
    assert shape2.area == pytest.approx(shape.area)


def test_pipeline_makes_a_hole_of_an_empty_loop() -> None:
    t = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    loop = np.stack([40 * np.cos(t), 40 * np.sin(t)], axis=1)
    shape = ac.alpha_contours([loop], alpha=5.0, step=2.0)
    _check_real_shape(shape)
    assert len(shape.interiors) == 1  # a thin ring around the empty disc
    assert not shape.contains([0.0, 0.0])


def test_automatic_alpha() -> None:
    sk = ac.Sketch.from_polylines(_ring_with_hatching())
    alpha = sk.automatic_alpha()
    assert math.isfinite(alpha) and 0 < alpha < sk.bbox_diagonal
    shape = ac.alpha_contours(sk)
    assert shape.alpha == pytest.approx(alpha)
    _check_real_shape(shape)


def test_demo_sketch_shape() -> None:
    from alphacontours.demo import demo_sketch

    sk = demo_sketch()
    shape = ac.alpha_contours(sk, alpha=10.0)
    _check_real_shape(shape)
    # The house is one piece; two windows, the attic window and the door are holes.
    assert len(shape.exteriors) == 1 and len(shape.interiors) == 4


@pytest.mark.shared
@pytest.mark.parametrize(
    "name, alpha, n_ext, n_int, area",
    [
        # Reference values: the original code on its own _curves.m exports
        # (shared/reference/original_cpp/SUMMARY.md, verification table).
        ("Letter_A_curves.m", 4.73035137002102, 4, 2, 11281.463),
        ("Flower_fig4_curves.m", 14.4407261624519, 1, 7, 38372.067),
    ],
)
def test_pipeline_on_reference_sketches(
    shared: Path, name: str, alpha: float, n_ext: int, n_int: int, area: float
) -> None:
    sk = ac.load(shared / "sketches/alphacontours-paper" / name)
    # at the original's discretization (gap segments end at samples), as in
    # test_corpus_shape.py: the continuous targets are the limit of that rule as the step
    # goes to 0; on Flower_fig4 the gap segments of petal ends whose tangent ray meets the
    # centre circle then reduce to one segment each, and one petal is no longer joined to
    # the centre (2 exteriors, 4 holes; docs/sampling.md)
    shape = ac.alpha_contours(sk, alpha=alpha, step=4.0, gap_targets="samples")
    _check_real_shape(shape)
    assert (len(shape.exteriors), len(shape.interiors)) == (n_ext, n_int)
    assert shape.area == pytest.approx(area, rel=0.03)


def test_triangulate_calls_the_mesher(square_with_hole: SketchShape) -> None:
    mesh = square_with_hole.triangulate()
    assert mesh.vertices.shape[1] == 2 and mesh.triangles.shape[1] == 3
    assert mesh.area == pytest.approx(square_with_hole.area, rel=1e-12)  # 10^2 - 4^2
    for stroke, ids in zip(square_with_hole.strokes, mesh.stroke_vertices):
        np.testing.assert_array_equal(mesh.vertices[ids], stroke)


def _circle(r: float, n: int) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def test_a_face_is_decided_on_the_input_stroke_not_its_chords() -> None:
    # A circle of radius 10 (2000 input points) resampled at step 7: a 9-gon of inradius
    # 10 cos(20 deg) = 9.397. At alpha 9.7 the chords hold no empty disc of radius alpha,
    # the drawn circle does: exterior with the input geometry (the default), interior
    # (the 9-gon's area, 289.3) with the samples only.
    sk = ac.Sketch.from_polylines([_circle(10.0, 2000)], closed=[True])
    on_input = ac.alpha_contours(sk, alpha=9.7, step=7.0)
    on_samples = ac.alpha_contours(sk, alpha=9.7, step=7.0, ball_geometry="samples")
    assert on_samples.area == pytest.approx(4.5 * 100 * math.sin(2 * math.pi / 9), rel=1e-3)
    assert on_input.area < 1.0
    # beyond the circle's radius both are interior
    assert ac.alpha_contours(sk, alpha=10.2, step=7.0).area == pytest.approx(on_samples.area)
    with pytest.raises(SketchError):
        ac.alpha_contours(sk, ball_geometry="chords")


def test_corner_preserving_resampling_keeps_an_octagons_corners() -> None:
    # An octagon of side 10 (turns of 45 degrees, none sharp) drawn as one closed stroke
    # with 50 input points per side, step 4: every corner is a sample with the default
    # corner rule, most are cut with corner_angle=False.
    k, side = 8, 10.0
    corners = [np.zeros(2)]
    for i in range(k - 1):
        t = 2 * np.pi * i / k
        corners.append(corners[-1] + side * np.array([np.cos(t), np.sin(t)]))
    ring = [*corners, corners[0]]
    pts = np.concatenate([np.linspace(a, b, 50, endpoint=False) for a, b in zip(ring, ring[1:])])
    sk = ac.Sketch.from_polylines([pts], closed=[True])

    def kept(curves) -> int:
        s = np.concatenate(curves)
        return sum(bool((np.hypot(*(s - c).T) < 1e-9).any()) for c in corners)

    assert kept(sk.preprocess(step=4.0).curves) == 8
    assert kept(sk.preprocess(step=4.0, corner_angle=False).curves) < 8
    assert kept(sk.preprocess(step=4.0, corner_angle=50).curves) < 8
    # the original preprocessing has no corner rule
    orig = sk.preprocess(step=4.0, preprocessing="original", insert_intersections=False)
    assert kept(orig.curves) < 8
    with pytest.raises(SketchError):
        sk.preprocess(corner_angle=200)
