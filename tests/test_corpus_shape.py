"""The sketch shape on the shared corpus (skipped without ../shared): the invariants on
every sketch, agreement with the original code on its own preprocessed curves, tightness
against the classical alpha shape, and robustness to the sampling step."""

from __future__ import annotations

import json
from functools import cache

import numpy as np
import pytest

import alphacontours as ac
from conftest import SHARED, corpus_params

shapely = pytest.importorskip("shapely")
from alphacontours.metrics import geometry_of, iou, original_geometry  # noqa: E402

REFERENCE = SHARED / "reference" / "original_cpp"


def reference_params() -> list:
    files = sorted(REFERENCE.glob("*.json"))
    files += sorted((REFERENCE / "supplementary_sa_cluster").glob("*.json"))
    files = [f for f in files if f.name != "reference_m_check.json"]
    if not files:
        return [pytest.param(None, marks=pytest.mark.skip(reason="no reference data"), id="none")]
    return [pytest.param(f, id=f.stem) for f in files]


@cache
def reference(path) -> dict:
    return json.loads(path.read_text())


@cache
def shape_on_reference_curves(path) -> ac.SketchShape:
    """Our shape on the original's exact input curves, at its alpha."""
    ref = reference(path)
    curves = [np.asarray(c, dtype=float) for c in ref["curves"]]
    return ac.alpha_contours(curves, alpha=ref["alpha"], preprocess=False)


def check_valid(shape: ac.SketchShape) -> None:
    shape.validate()  # containment, simple and disjoint contours, kinds
    g = geometry_of(shape)
    assert g.is_valid, shapely.validation.explain_validity(g)
    assert g.area == pytest.approx(shape.area, rel=1e-9)


@pytest.mark.parametrize("path", corpus_params())
def test_invariants_on_every_sketch(path):
    if path.suffix == ".m":
        pytest.skip("the .m files repeat the .svg sketches")
    shape = ac.alpha_contours(ac.load(path))
    check_valid(shape)
    # every preprocessed sample is inside or on the shape
    pts = np.concatenate(shape.strokes)
    assert shape.contains(pts).all()


@pytest.mark.parametrize("path", reference_params())
def test_agreement_with_the_original(path):
    ref = reference(path)
    shape = shape_on_reference_curves(path)
    check_valid(shape)
    if ref["status"] != "ok":
        return  # the original crashed here; ours must simply be valid
    assert iou(shape, original_geometry(ref["contours"])) >= 0.95


@pytest.mark.parametrize("path", reference_params())
def test_tighter_than_the_classical_alpha_shape(path):
    ref = reference(path)
    area_alpha_shape = ref.get("peers_classical_alpha_shape_area")
    if area_alpha_shape is None:
        pytest.skip("no classical alpha shape area for this sketch")
    shape = shape_on_reference_curves(path)
    assert shape.area <= area_alpha_shape


@pytest.mark.parametrize("path", corpus_params())
def test_robust_to_a_fourfold_finer_sampling(path):
    if path.suffix == ".m":
        pytest.skip("the .m files repeat the .svg sketches")
    sk = ac.load(path)
    coarse = ac.alpha_contours(sk)
    fine = ac.alpha_contours(sk, alpha=coarse.alpha, step=coarse.step / 4)
    assert iou(coarse, fine) >= 0.97
