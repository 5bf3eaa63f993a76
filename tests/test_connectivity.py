"""The ``gaps.connectivity`` option: the paper's alpha-connectivity (any path of the
strokes inside the endpoint's ball, the default) or the original code's narrower test."""

from __future__ import annotations

import numpy as np
import pytest

import alphacontours as ac
from alphacontours.errors import SketchError
from alphacontours.options import CONNECTIVITIES, ShapeOptions
from conftest import SKETCH_SUFFIXES, corpus_params


def _junction() -> list[np.ndarray]:
    """A horizontal stroke with a short stroke starting on one of its samples (a
    junction: the two share a sample, they do not cross), and a third stroke far away."""
    return [
        np.array([[float(x), 0.0] for x in range(9)]),
        np.array([[4.0, 0.0], [4.0, 0.6]]),
        np.array([[0.0, 6.0], [8.0, 6.0]]),
    ]


def _third_stroke() -> list[np.ndarray]:
    """Stroke 0 ends at (0, 0.5) and crosses stroke 1, which crosses stroke 2: stroke 2's
    end near (0, 0.5) is connected to it only through stroke 1."""
    return [
        np.array([[0.0, 0.5], [0.0, -1.5]]),
        np.array([[-0.5, 0.0], [0.5, 0.0], [1.5, 0.0]]),
        np.array([[1.0, -0.5], [1.0, 0.5]]),
    ]


def _gaps(curves, alpha, connectivity):
    opts = ShapeOptions.original().replace(gaps={"connectivity": connectivity})
    s = ac.alpha_contours(curves, alpha=alpha, preprocess=False, options=opts)
    return {tuple(np.round(g.ravel(), 9)) for g in s.gap_segments.reshape(-1, 2, 2)}


def test_presets_and_values():
    assert CONNECTIVITIES == ("paper", "original")
    assert ShapeOptions().gaps.connectivity == "paper"
    assert ShapeOptions.original().gaps.connectivity == "original"
    back = ShapeOptions.from_dict(ShapeOptions.original().to_dict())
    assert back == ShapeOptions.original()
    with pytest.raises(SketchError, match="connectivity: expected 'paper' or 'original'"):
        ac.alpha_contours(_junction(), alpha=1.5, preprocess=False, connectivity="nope")
    with pytest.raises(SketchError, match=r"gaps\.connectivity"):
        opts = ShapeOptions().replace(gaps={"connectivity": "any"})
        ac.alpha_contours(_junction(), alpha=1.5, preprocess=False, options=opts)


@pytest.mark.parametrize(
    ("curves", "alpha", "tip"),
    [(_junction(), 1.5, (4.0, 0.6)), (_third_stroke(), 1.2, (0.0, 0.5))],
    ids=["junction", "third-stroke"],
)
def test_the_original_joins_points_the_paper_sees_connected(curves, alpha, tip):
    paper = _gaps(curves, alpha, "paper")
    original = _gaps(curves, alpha, "original")

    def from_tip(gaps):
        return [g for g in gaps if tip in (g[:2], g[2:])]

    assert from_tip(paper) == []
    assert len(from_tip(original)) >= 1
    # the original only adds segments here: every one of the paper's is kept
    assert paper <= original


def test_the_keyword_and_the_options_agree():
    curves = _junction()
    a = ac.alpha_contours(curves, alpha=1.5, preprocess=False, connectivity="original")
    opts = ShapeOptions().replace(gaps={"connectivity": "original"})
    b = ac.alpha_contours(curves, alpha=1.5, preprocess=False, options=opts)
    assert np.array_equal(a.gap_segments, b.gap_segments)
    c = ac.alpha_contours(curves, alpha=1.5, preprocess=False)
    assert len(a.gap_segments) > len(c.gap_segments)


def _same(a: ac.SketchShape, b: ac.SketchShape) -> bool:
    return (
        a.area == b.area
        and np.array_equal(a.gap_segments, b.gap_segments)
        and len(a.contours) == len(b.contours)
        and all(
            x.kind == y.kind and np.array_equal(x.points, y.points)
            for x, y in zip(a.contours, b.contours)
        )
    )


# every 9th sketch (the .m files repeat the .svg sketches)
@pytest.mark.parametrize("path", corpus_params(SKETCH_SUFFIXES)[::9])
def test_paper_is_the_default_bit_for_bit(path):
    sk = ac.load(path)
    default = ac.alpha_contours(sk)
    assert _same(default, ac.alpha_contours(sk, connectivity="paper"))
    opts = ShapeOptions().replace(gaps={"connectivity": "paper"})
    assert _same(default, ac.alpha_contours(sk, options=opts))
