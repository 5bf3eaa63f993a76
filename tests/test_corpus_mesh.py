"""Refined meshes of real sketch shapes: ``triangulate(quality=...)`` and ``max_area``.

On a subset of the corpus by default (every ``.svg`` / ``.scap`` sketch with
``ALPHACONTOURS_FULL_CORPUS=1``; figures for all of them: ``benches/mesh_corpus.py``):

* the refinement succeeds, prints nothing (file descriptors 1 and 2 are captured, so
  text written by C code would be seen), keeps every stroke sample as a vertex and the
  shape's area, and stays proportionate (at most 10 vertices per input sample);
* ``quality=q``: of the triangles the refinement is asked to improve (area above the
  ``min_area`` default), at most 0.5 % keep an angle below q (those at small input
  angles; the plain mesh has 10 % or more); ``max_area=a``: every triangle has area
  <= a.
"""

from __future__ import annotations

import pytest

import alphacontours as ac
from conftest import input_samples, min_angles, refined_triangles, sketch_params
from test_corpus_operators import check_mesh

SUBSET = (
    "alphacontours-paper/Witch_08.svg",
    "alphacontours-paper/dancer2.svg",
    "alphacontours-paper/Eye05.svg",
    "strokestrip-examples/pretzel_SA_cluster.scap",
    "tu-berlin/1.svg",
)


@pytest.mark.parametrize("path", sketch_params(SUBSET))
def test_corpus_refined_meshes(path, capfd):
    shape = ac.alpha_contours(ac.load(path))
    n_ref = input_samples(shape)
    capfd.readouterr()
    q = 20.0
    mesh = shape.triangulate(quality=q)
    max_area = shape.area / 2000
    area_mesh = shape.triangulate(max_area=max_area)
    printed = capfd.readouterr()
    assert printed.out == "" and printed.err == "", "nothing printed by the mesher"
    for m in (mesh, area_mesh):
        check_mesh(m, shape)
        assert m.info["outside_samples"] == 0
        assert m.info["refinement_complete"]
        assert m.n_vertices <= 10 * n_ref
    plain = shape.triangulate()
    assert mesh.info["steiner_points"] > 0 and mesh.n_vertices > plain.n_vertices
    refined = refined_triangles(mesh)
    assert refined.mean() > 0.05
    # (spade, like Triangle, leaves the triangles at small input angles as they are)
    under_q = min_angles(mesh.vertices, mesh.triangles)[refined] < q - 1e-6
    under_q_plain = min_angles(plain.vertices, plain.triangles) < q - 1e-6
    assert under_q.mean() <= 0.005 < 0.1 <= under_q_plain.mean()
    assert area_mesh.triangle_areas().max() <= max_area * (1 + 1e-9)
