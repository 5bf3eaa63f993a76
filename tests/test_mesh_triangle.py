"""The Triangle backend of ``triangulate_shape`` (``backend="triangle"``) against spade.

Both backends mesh the same cleaned PSLG, so they must agree on the region (area to 1e-9
relative, the same boundary), both keep every stroke sample as a vertex, and neither
prints anything (fds 1 and 2 captured by ``capfd``). Triangle's failures must come out
as ``AlphaContoursError(stage="triangulate")`` with whatever it printed in the message.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import alphacontours as ac
from alphacontours.errors import AlphaContoursError, SketchError
from alphacontours.mesh import shape_from_polygons, triangulate_shape
from conftest import HAVE_SHARED, NO_SHARED, SKETCHES, input_samples, min_angles
from test_corpus_operators import check_mesh
from test_mesh import check_invariants, circle, square

BACKENDS = ("spade", "triangle")


def holed_square() -> ac.SketchShape:
    rng = np.random.default_rng(1)
    strokes = [
        np.c_[np.linspace(-1.5, 1.5, 40), np.full(40, 1.2)],
        rng.uniform(-1.9, -1.1, (30, 2)),
        circle(25, 1.0),  # around the hole
    ]
    return shape_from_polygons([square(10, -2, 2)], holes=[circle(60, 0.7)], strokes=strokes)


@pytest.mark.parametrize("kw", [{}, {"quality": 25.0}, {"max_area": 0.01}], ids=str)
def test_square_with_hole_both_backends(kw, capfd):
    shape = holed_square()
    capfd.readouterr()
    meshes = {b: triangulate_shape(shape, backend=b, **kw) for b in BACKENDS}
    printed = capfd.readouterr()
    assert printed.out == "" and printed.err == ""
    for b, mesh in meshes.items():
        check_invariants(mesh, shape)
        assert mesh.info["backend"] == b
        assert len(mesh.boundary_loops) == 2
        assert mesh.info["outside_samples"] == 0
    tri = meshes["triangle"]
    assert tri.area == pytest.approx(meshes["spade"].area, rel=1e-9)
    assert tri.area == pytest.approx(16.0 + shape.interiors[0].signed_area, rel=1e-9)
    if kw:
        assert tri.info["refinement_complete"]
        assert tri.info["steiner_points"] > 0
    if "quality" in kw:
        assert min_angles(tri.vertices, tri.triangles).min() >= kw["quality"] - 1e-6
    if "max_area" in kw:
        assert tri.triangle_areas().max() <= kw["max_area"] * (1 + 1e-9)


@pytest.mark.parametrize("kw", [{"max_area": 1e-3}, {"quality": 33.0}], ids=str)
def test_triangle_budget_stops_refinement(kw):
    shape = shape_from_polygons([circle(80, 2.0)], strokes=[circle(25, 1.2)])
    mesh = triangulate_shape(shape, backend="triangle", max_vertices=150, **kw)
    check_invariants(mesh, shape)
    assert "S45" in mesh.info["triangle_switches"]  # the budget minus the 105 PSLG points
    assert not mesh.info["refinement_complete"]
    assert 0 < mesh.info["steiner_points"] <= 150 - 105
    full = triangulate_shape(shape, backend="triangle", **kw)
    assert full.info["refinement_complete"]
    if "quality" in kw:
        assert min_angles(full.vertices, full.triangles).min() >= 33.0 - 1e-6


def test_triangle_failure_is_an_alphacontours_error(monkeypatch, capfd):
    import triangle

    def failing(tri, opts=""):
        os.write(1, b"Internal error in segmentintersection():\n  Topological inconsistency\n")
        raise RuntimeError("Triangle exited")

    monkeypatch.setattr(triangle, "triangulate", failing)
    capfd.readouterr()
    with pytest.raises(AlphaContoursError) as ei:
        triangulate_shape(holed_square(), backend="triangle", quality=20)
    printed = capfd.readouterr()
    assert printed.out == "" and printed.err == "", "Triangle's text is kept, not printed"
    assert ei.value.stage == "triangulate"
    assert not isinstance(ei.value, SketchError)
    assert "RuntimeError: Triangle exited" in str(ei.value)
    assert "Topological inconsistency" in str(ei.value)
    assert "pQq20S" in str(ei.value)


def test_bad_backend():
    with pytest.raises(SketchError, match="backend"):
        triangulate_shape(holed_square(), backend="cgal")


CORPUS = ("alphacontours-paper/Witch_08.svg", "tu-berlin/1.svg")


@pytest.fixture(scope="module", params=CORPUS)
def corpus_shapes(request):
    if not HAVE_SHARED:
        pytest.skip(NO_SHARED)
    shape = ac.alpha_contours(ac.load(SKETCHES / request.param))
    return shape, ac.select_pieces(shape, fill_holes=True)


@pytest.mark.parametrize("setting", ["default", "max_area"])
@pytest.mark.parametrize("holes", ["kept", "filled"])
def test_corpus_both_backends(corpus_shapes, holes, setting, capfd):
    shape = corpus_shapes[0] if holes == "kept" else corpus_shapes[1]
    kw = {"max_area": shape.area / 2000} if setting == "max_area" else {}
    n_ref = input_samples(shape)
    capfd.readouterr()
    meshes = {b: shape.triangulate(backend=b, **kw) for b in BACKENDS}
    printed = capfd.readouterr()
    assert printed.out == "" and printed.err == ""
    for mesh in meshes.values():
        check_mesh(mesh, shape)  # area, CCW, every stroke sample a vertex at its place
        assert mesh.info["outside_samples"] == 0
        assert mesh.n_vertices <= 10 * n_ref
    assert meshes["triangle"].area == pytest.approx(meshes["spade"].area, rel=1e-9)
    if kw:
        # Triangle refines the whole convex hull, outside too, within the same budget:
        # it may stop short (tu-berlin/1), and must then say so
        tri = meshes["triangle"]
        met = tri.triangle_areas().max() <= kw["max_area"] * (1 + 1e-9)
        assert tri.info["refinement_complete"] == met
        assert meshes["spade"].info["refinement_complete"]
