"""A large alpha (issue 13, item 8): beyond the cap the shape does not change, and the
work of the gap stage does not grow with alpha (counts, not times)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import alphacontours as ac
from alphacontours import SketchError
from conftest import SKETCHES, corpus_files

#: Corpus sketches quick to shape at a large alpha (0.02 to 0.65 s each here).
SMALL = (
    "Eye05.svg", "Flower_fig4.svg", "daisy_dashed.svg", "daisy_dashed2.svg", "hand.svg",
    "BowTie01_SA_cluster.scap", "dashed_SA_cluster.scap", "loop_SA_cluster.scap", "1.svg",
    "161.svg", "162.svg", "81.svg", "84.svg",
)  # fmt: skip


def _small_corpus() -> list:
    files = [p for p in corpus_files() if p.name in SMALL]
    return [pytest.param(p, id=f"{p.parent.name}/{p.name}") for p in files] or [
        pytest.param(None, marks=pytest.mark.skip(reason=f"no corpus at {SKETCHES}"))
    ]


def _doc(shape: ac.SketchShape) -> dict:
    """The JSON document without the requested alpha (the only field allowed to differ)."""
    d = json.loads(shape.to_json(timings=False))
    del d["alpha"]
    return d


def _strokes(n: int = 12, seed: int = 3) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        c = rng.uniform(0, 100, 2)
        t = np.linspace(0, 1, 6)[:, None]
        out.append(c + t * rng.uniform(-12, 12, 2) + np.sin(4 * t) * rng.uniform(-3, 3, 2))
    return out


def _shape(strokes, alpha: float) -> ac.SketchShape:
    return ac.alpha_contours(strokes, alpha=alpha, step=1.0)


def _cap(strokes) -> float:
    return _shape(strokes, 1e300).work["alpha_used"]


def test_the_cap_is_twice_the_diagonal() -> None:
    strokes = _strokes()
    s = _shape(strokes, 1e6)
    pts = np.concatenate(s.strokes)
    diag = float(np.linalg.norm(pts.max(0) - pts.min(0)))
    # twice the diagonal of the resampled strokes, plus twice their deviation from the input
    assert 2 * diag <= s.work["alpha_used"] <= 2 * diag * 1.01
    assert s.alpha == 1e6  # the requested alpha is reported
    small = _shape(strokes, 20.0)
    assert small.work["alpha_used"] == 20.0


@pytest.mark.parametrize("big", [1e3, 1e6, 1e300, 1.7976931348623157e308])
def test_beyond_the_cap_outputs_are_bit_identical(big: float) -> None:
    strokes = _strokes()
    cap = _cap(strokes)
    at_cap = _shape(strokes, cap)
    s = _shape(strokes, big * cap if big < 1e300 else big)
    assert _doc(s) == _doc(at_cap)
    assert s.work == at_cap.work
    assert len(at_cap.gap_segments) > 100


def test_from_the_diagonal_on_only_rounding_changes() -> None:
    # the claim behind the cap, below it (where nothing is clamped): the same gap
    # segments and contours at 0.51 and 1 times the cap, to rounding
    strokes = _strokes()
    cap = _cap(strokes)
    a, b = _shape(strokes, 0.51 * cap), _shape(strokes, cap)
    assert a.work["alpha_used"] == 0.51 * cap
    assert a.gap_segments.shape == b.gap_segments.shape
    np.testing.assert_allclose(a.gap_segments, b.gap_segments, rtol=0, atol=1e-12 * cap)
    assert [c.kind for c in a.contours] == [c.kind for c in b.contours]
    assert a.area == pytest.approx(b.area, rel=1e-12)


def test_gap_work_stops_growing_at_the_cap() -> None:
    # not a timed test: the gap stage's counts grow with alpha up to the cap, then stay;
    # each visibility test examines a few stroke segments, not the whole sketch (the
    # one-box test of a segment as long as the sketch examined most of it: Letter_A took
    # 12 s at alpha 1e3)
    strokes = _strokes(20)
    works = [_shape(strokes, a).work for a in (5.0, 50.0, 1e4, 1e8)]
    balls = [w["gap_ball_vertices"] for w in works]
    assert balls[0] < balls[1] < balls[2] == balls[3]
    n_vertices = sum(len(s) for s in _shape(strokes, 5.0).strokes)
    assert balls[3] <= works[3]["gap_endpoints"] * n_vertices
    for w in works[2:]:
        assert w["gap_segments_examined"] <= 4 * w["gap_visibility_tests"], w


@pytest.mark.shared
@pytest.mark.parametrize("path", _small_corpus())
def test_corpus_beyond_the_cap_is_bit_identical(path) -> None:
    sk = ac.load(path)
    far = ac.alpha_contours(sk, alpha=1e300)
    at_cap = ac.alpha_contours(sk, alpha=far.work["alpha_used"])
    assert _doc(far) == _doc(at_cap)
    assert far.work == at_cap.work
    w = far.work
    assert w["gap_segments_examined"] <= 4 * w["gap_visibility_tests"], w


@pytest.mark.shared
def test_letter_a_work_at_a_large_alpha() -> None:
    path = SKETCHES / "alphacontours-paper" / "Letter_A.svg"
    if not path.exists():
        pytest.skip(f"{path} is not there")
    sk = ac.load(path)
    w3, w6 = (ac.alpha_contours(sk, alpha=a).work for a in (1e3, 1e6))
    assert w3 == w6
    # measured: 1.28e6 tests examining 1.50e6 segments (one box per test: ~5e3 each)
    assert w6["gap_segments_examined"] <= 2 * w6["gap_visibility_tests"], w6


@pytest.mark.parametrize("alpha", [float("inf"), float("-inf"), -1.0, 0.0, float("nan"), True])
def test_non_positive_or_infinite_alpha_is_an_input_error(alpha: float) -> None:
    with pytest.raises(SketchError, match="alpha"):
        ac.alpha_contours(_strokes(5), alpha=alpha)


def test_a_subnormal_alpha_gives_a_shape_and_a_short_warning() -> None:
    s = ac.alpha_contours(_strokes(5), alpha=5e-324)
    s.validate()
    assert s.work["alpha_used"] == 5e-324 and s.work["gap_ball_vertices"] == 0
    (w,) = [w for w in s.warnings if "sample spacing" in w]
    assert "alpha = 5e-324 is not larger" in w and len(w) < 300, w
