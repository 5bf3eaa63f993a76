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

import os

import numpy as np
import pytest

import alphacontours as ac
from conftest import corpus_params
from test_corpus_operators import check_mesh

SUBSET = (
    "alphacontours-paper/Witch_08.svg",
    "alphacontours-paper/dancer2.svg",
    "alphacontours-paper/Eye05.svg",
    "strokestrip-examples/pretzel_SA_cluster.scap",
    "tu-berlin/1.svg",
)
FULL = os.environ.get("ALPHACONTOURS_FULL_CORPUS", "") not in ("", "0")


def params() -> list:
    out = []
    for p in corpus_params():
        path = p.values[0]
        if path is not None and path.suffix == ".m":
            continue  # the original code's files: the same sketches are there as .svg
        if path is not None and not FULL and p.id not in SUBSET:
            p = pytest.param(
                path, marks=pytest.mark.skip(reason="ALPHACONTOURS_FULL_CORPUS=1"), id=p.id
            )
        out.append(p)
    return out


def min_angles(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Smallest angle of every triangle, degrees."""
    out = np.full(len(t), 180.0)
    for k in range(3):
        a = v[t[:, (k + 1) % 3]] - v[t[:, k]]
        b = v[t[:, (k + 2) % 3]] - v[t[:, k]]
        c = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        out = np.minimum(out, np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
    return out


@pytest.mark.parametrize("path", params())
def test_corpus_refined_meshes(path, capfd):
    shape = ac.alpha_contours(ac.load(path))
    n_ref = max(sum(len(s) for s in shape.strokes), sum(len(c.points) for c in shape.contours))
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
    diag = float(np.hypot(*np.ptp(mesh.vertices, axis=0)))
    refined = mesh.triangle_areas() >= 0.5 * (1e-3 * diag) ** 2
    assert refined.mean() > 0.05
    # (spade, like Triangle, leaves the triangles at small input angles as they are)
    under_q = min_angles(mesh.vertices, mesh.triangles)[refined] < q - 1e-6
    under_q_plain = min_angles(plain.vertices, plain.triangles) < q - 1e-6
    assert under_q.mean() <= 0.005 < 0.1 <= under_q_plain.mean()
    assert area_mesh.triangle_areas().max() <= max_area * (1 + 1e-9)

