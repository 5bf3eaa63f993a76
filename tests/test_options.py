"""The options of ``alpha_contours``: the frozen ``ShapeOptions`` and its presets, the
validation of option values in the bindings (once, with the allowed values in the
message), the flat keywords of earlier versions and ``preprocess=False``."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import alphacontours as ac
from alphacontours import _core
from alphacontours.errors import AlphaContoursError, SketchError
from alphacontours.options import (
    LEGACY_KEYWORDS,
    BallOptions,
    GapOptions,
    PreprocessOptions,
    ShapeOptions,
    resolve_options,
)


def _c_shape() -> list[np.ndarray]:
    """A circle of radius 10 with an opening of 2 units, sampled every ~0.5 unit, and a
    second stroke across it."""
    t = np.linspace(0.1, 2 * np.pi - 0.1, 120)
    return [np.c_[10 * np.cos(t), 10 * np.sin(t)], np.array([[-12.0, 0.0], [12.0, 0.3]])]


def test_default_options_are_the_paper_preset_of_the_core() -> None:
    # the dataclass defaults mirror the Rust ShapeOptions::paper()
    assert ShapeOptions() == ShapeOptions.paper() == ShapeOptions.preset("paper")
    orig = ShapeOptions.original()
    assert orig.gaps == GapOptions(rule="original", targets="samples", connectivity="original")
    assert orig.ball == BallOptions(distance="vertices", geometry="samples")
    assert orig.preprocess.step == 4.0 and orig.preprocess.corner_angle is None
    assert orig.preprocess.min_piece_edges == 2 and not orig.preprocess.respect_closed
    assert orig.manifold == ShapeOptions().manifold


def test_options_are_frozen_hashable_and_round_trip() -> None:
    opts = ShapeOptions().replace(gaps={"rule": "original"}, manifold={"eps": 0.0})
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.gaps = GapOptions()  # type: ignore[misc]
    assert len({opts, ShapeOptions.from_dict(opts.to_dict()), ShapeOptions()}) == 2
    assert ShapeOptions.from_dict(ShapeOptions.original().to_dict()) == ShapeOptions.original()
    with pytest.raises(TypeError, match="no group 'gap'"):
        ShapeOptions().replace(gap={"rule": "original"})


@pytest.mark.parametrize(
    "options, message",
    [
        ({"gaps": {"rule": "nope"}}, "gap_rule: expected 'paper' or 'original', got 'nope'"),
        ({"gaps": {"targets": 3}}, "gap_targets: expected 'continuous' or 'samples', got 3"),
        ({"ball": {"distance": "x"}}, "ball_distance: expected 'segments' or 'vertices'"),
        ({"ball": {"geometry": "chords"}}, "ball_geometry: expected 'input' or 'samples'"),
        ({"manifold": {"eps": -1.0}}, r"manifold_eps: expected a number >= 0, got -1"),
        ({"preprocess": {"densify": "yes"}}, "densify: expected True or False"),
        ({"preprocess": {"corner_angle": 200.0}}, r"corner_angle must be a number of degrees"),
    ],
)
def test_bad_option_values_are_sketch_errors_naming_the_allowed_values(options, message) -> None:
    opts = ShapeOptions().replace(**options)
    with pytest.raises(SketchError, match=message) as info:
        ac.alpha_contours(_c_shape(), alpha=3.0, options=opts)
    assert info.value.kind == "input"


def test_bad_preset_names_the_presets() -> None:
    with pytest.raises(SketchError, match="preset: expected 'paper' or 'original', got 'orig'"):
        ac.alpha_contours(_c_shape(), preset="orig")


def test_presets_and_options_give_the_preset_shapes() -> None:
    sk = _c_shape()
    a = ac.alpha_contours(sk, alpha=3.0, step=0.5, preset="original")
    b = ac.alpha_contours(sk, alpha=3.0, step=0.5, options=ShapeOptions.original())
    c = ac.alpha_contours(
        sk,
        alpha=3.0,
        step=0.5,
        preprocessing="original",
        gap_rule="original",
        gap_targets="samples",
        ball_distance="vertices",
        ball_geometry="samples",
    )
    assert a.area == b.area == c.area
    assert np.array_equal(a.gap_segments, c.gap_segments)
    paper = ac.alpha_contours(sk, alpha=3.0, step=0.5)
    assert len(paper.gap_segments) != len(a.gap_segments) or paper.area != a.area
    # the original preset's own step (4 units) unless one is given
    assert ac.alpha_contours(sk, alpha=6.0, preset="original").step == 4.0


def test_legacy_keywords_map_into_the_options() -> None:
    opts, pre = resolve_options(gap_rule="original", manifold_eps=0.0, corner_angle=False)
    assert pre and opts.gaps.rule == "original" and opts.manifold.eps == 0.0
    assert opts.preprocess.corner_angle is None
    opts, _ = resolve_options(corner_angle=None, preprocessing="original")
    assert opts.preprocess == ShapeOptions.original().preprocess
    assert set(LEGACY_KEYWORDS) >= {"gap_rule", "ball_distance", "step_frac", "manifold_eps"}
    with pytest.raises(TypeError, match="unexpected keyword argument 'gap_rules'"):
        ac.alpha_contours(_c_shape(), gap_rules="paper")


@pytest.mark.parametrize("flag", [False, "none"])
def test_preprocess_false_takes_the_strokes_as_curves(flag) -> None:
    sk = _c_shape()
    shape = ac.alpha_contours(sk, alpha=3.0, preprocess=flag)
    assert np.isnan(shape.step)
    # the strokes as given (plus the intersection samples), not resampled
    assert sum(len(s) for s in shape.strokes) < 130
    resampled = ac.alpha_contours(sk, alpha=3.0, step=0.1)
    assert sum(len(s) for s in resampled.strokes) > 500
    assert ac.alpha_contours(sk, alpha=3.0, preprocess="original").step == 4.0


def test_preprocess_uses_the_same_names() -> None:
    sk = ac.Sketch.from_polylines(_c_shape())
    a = sk.preprocess(0.5)
    b = sk.preprocess(options=ShapeOptions().replace(preprocess={"step": 0.5}))
    assert a.step == b.step == 0.5
    assert all(np.array_equal(x, y) for x, y in zip(a.curves, b.curves))
    curves, step, _ = _core.preprocess(sk.strokes, step=0.5)
    assert step == 0.5 and len(curves) == len(a.curves)
    assert isinstance(PreprocessOptions(), PreprocessOptions)


def test_errors_carry_their_kind() -> None:
    with pytest.raises(AlphaContoursError) as info:
        _core._panic_for_tests("boom", in_stage="manifold")
    assert (info.value.stage, info.value.kind) == ("manifold", "internal")
    assert _core.STAGES[-2:] == ("contours", "manifold")
    with pytest.raises(SketchError) as bad:
        ac.alpha_contours([np.array([[0.0, 0.0], [np.nan, 1.0]])])
    assert bad.value.kind == "input" and bad.value.stage is None
