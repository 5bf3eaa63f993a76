"""The sketch shape on the shared corpus (skipped without ../shared): the invariants on
every sketch, agreement with the original code on its own preprocessed curves, tightness
against the classical alpha shape, and robustness to the sampling step."""

from __future__ import annotations

import json
from functools import cache

import numpy as np
import pytest

import alphacontours as ac
from conftest import SHARED, sketch_params

shapely = pytest.importorskip("shapely")
from alphacontours.metrics import geometry_of, iou, original_geometry  # noqa: E402

REFERENCE = SHARED / "reference" / "original_cpp"

#: Agreement with the original is measured at its own discretization (gap segments end at
#: samples: ``gap_targets="samples"``), with our other rules (exact clearance, per-component
#: gap rule) and with all of the original's options. Our default ``gap_targets=
#: "continuous"`` is the limit of the sample rule as the step goes to 0 (see
#: docs/original_differences.md): it agrees with the sample rule at a fine step, not with
#: the original's coarse one.
CONFIGS = {
    "ours": dict(gap_targets="samples"),
    "original": dict(
        gap_targets="samples",
        gap_rule="original",
        ball_distance="vertices",
        connectivity="original",
    ),
}

#: Sketches where we differ by more than 5 % IoU, with the lowest IoU accepted (measured
#: IoU in parentheses). Pictures and explanations: docs/original_differences.md.
KNOWN_DIFFERENCES = {
    "ours": {
        # the original calls points alpha-connected only along one stroke or through one
        # direct intersection, so it adds gap segments between points already connected
        # through a third stroke; they close small always-interior faces (0.946)
        "strokestrip-examples__baobab": 0.92,
        # tiny shapes (slivers and a few small windows) where a few small faces decide the
        # IoU: the per-component gap rule closes windows that the two-per-endpoint rule
        # leaves open (0.941, 0.790, 0.950)
        "tu-berlin__1": 0.90,
        "tu-berlin__4": 0.75,
        "tu-berlin__81": 0.92,
        "strokestrip-examples__LbkSmart03_SA_cluster": 0.92,  # same (0.948)
    },
    "original": {
        # the same gap segments as the original; one face of 532 units^2 is carved: its
        # clearance to the stroke vertices exceeds alpha at a point-Voronoi vertex (our
        # ball_distance="vertices"), but not at the vertices of the segment Voronoi
        # diagram, where the original measures it (the exact clearance is 0.98 alpha)
        # (0.947)
        "alphacontours-paper__dancer2_SA_cluster": 0.92,
    },
}

#: Sketches whose shape changes by more than 3 % IoU when the step is divided by 4 (at the
#: same alpha), with the lowest IoU accepted. None left: dancer2.svg (0.920) and
#: tu-berlin/1.svg (0.960) were fixed by deciding near-threshold faces on the input strokes
#: and by the corner-preserving resampling (docs/sampling.md). Kept, empty, so that a new
#: exception has to be written down here.
SAMPLING_EXCEPTIONS: dict[str, float] = {}


def reference_params() -> list:
    files = sorted(REFERENCE.glob("*.json"))
    files += sorted((REFERENCE / "supplementary_sa_cluster").glob("*.json"))
    files = [f for f in files if f.name.count("__") >= 1]
    if not files:
        return [pytest.param(None, marks=pytest.mark.skip(reason="no reference data"), id="none")]
    return [pytest.param(f, id=f.stem) for f in files]


@cache
def reference(path) -> dict:
    return json.loads(path.read_text())


@cache
def shape_on_reference_curves(path, config: str = "default") -> ac.SketchShape:
    """Our shape on the original's exact input curves, at its alpha (default options, or
    one of ``CONFIGS``)."""
    ref = reference(path)
    curves = [np.asarray(c, dtype=float) for c in ref["curves"]]
    kw = CONFIGS.get(config, {})
    return ac.alpha_contours(curves, alpha=ref["alpha"], preprocess=False, **kw)


def check_valid(shape: ac.SketchShape) -> None:
    shape.validate()  # containment, simple and disjoint contours, kinds
    g = geometry_of(shape)
    assert g.is_valid, shapely.validation.explain_validity(g)
    assert g.area == pytest.approx(shape.area, rel=1e-9)


@pytest.mark.parametrize("path", sketch_params())  # the .m files repeat the .svg ones
def test_invariants_on_every_sketch(path):
    shape = ac.alpha_contours(ac.load(path))
    check_valid(shape)
    # every preprocessed sample is inside or on the shape
    pts = np.concatenate(shape.strokes)
    assert shape.contains(pts).all()


@pytest.mark.parametrize("config", list(CONFIGS))
@pytest.mark.parametrize("path", reference_params())
def test_agreement_with_the_original(path, config):
    ref = reference(path)
    shape = shape_on_reference_curves(path, config)
    check_valid(shape)
    if ref["status"] != "ok":
        return  # the original crashed here; ours must simply be valid
    floor = KNOWN_DIFFERENCES[config].get(path.stem, 0.95)
    assert iou(shape, original_geometry(ref["contours"])) >= floor


@pytest.mark.parametrize("path", reference_params())
def test_tighter_than_the_classical_alpha_shape(path):
    ref = reference(path)
    area_alpha_shape = ref.get("peers_classical_alpha_shape_area")
    if area_alpha_shape is None:
        pytest.skip("no classical alpha shape area for this sketch")
    shape = shape_on_reference_curves(path)
    assert shape.area <= area_alpha_shape


@pytest.mark.parametrize("path", sketch_params())  # the .m files repeat the .svg ones
def test_robust_to_a_fourfold_finer_sampling(path):
    sk = ac.load(path)
    coarse = ac.alpha_contours(sk)
    fine = ac.alpha_contours(sk, alpha=coarse.alpha, step=coarse.step / 4)
    assert iou(coarse, fine) >= SAMPLING_EXCEPTIONS.get(path.name, 0.97)


@pytest.mark.parametrize("stem", ["Letter_A", "Flower_fig4", "Toucan"])
def test_original_preprocessing_is_reproduced(shared, stem):
    folder = shared / "sketches" / "alphacontours-paper"
    pp = ac.load(folder / f"{stem}.m").preprocess(
        step=4.0, insert_intersections=False, preprocessing="original"
    )
    ref = ac.load(folder / f"{stem}_curves.m").strokes
    assert len(pp.curves) == len(ref)
    assert all(a.shape == b.shape for a, b in zip(pp.curves, ref))
    assert max(float(np.abs(a - b).max()) for a, b in zip(pp.curves, ref)) < 1e-9
