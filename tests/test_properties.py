"""Property-based tests of the whole pipeline on random sketches (hypothesis).

Sketches are random polylines, most of them on a small integer grid, with planted exact
degeneracies: copies and reversed copies of strokes, strokes starting at another stroke's
vertex or at the exact midpoint of one of its segments (T-junctions), collinear pieces
overlapping a segment. For each sketch, with alpha and step given explicitly:

- the invariants: ``shape.validate()`` passes (every stroke sample inside or on, contours
  simple and disjoint, kinds consistent with the orientation), or a ``SketchError``
  (input with nothing to draw); never a panic or a stage failure;
- determinism: the same input gives byte-identical ``to_json()`` (the ``timings`` aside);
- invariance: translating by integers, scaling by powers of 2 and rotating by 90 degrees
  (alpha and step transformed alike) gives the same shape, transformed: areas equal to
  1e-9 relative, IoU > 0.999 (:func:`alphacontours.metrics.iou`).

Runs in well under a minute. In CI (``CI=true``) the examples are derandomized (the same
every run) and no example database is written.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import alphacontours as ac
from alphacontours import AlphaContoursError, Contour, SketchError, SketchShape
from alphacontours.metrics import iou

IN_CI = os.environ.get("CI", "").lower() == "true"
#: ``ALPHACONTOURS_HYPOTHESIS_RANDOM=1``: new random examples each run (to hunt for bugs,
#: with ``ALPHACONTOURS_PROPERTY_EXAMPLES=10`` for ten times as many); otherwise the
#: examples are derandomized (the same every run, locally as in CI).
RANDOM = os.environ.get("ALPHACONTOURS_HYPOTHESIS_RANDOM", "") not in ("", "0") and not IN_CI

settings.register_profile(
    "alphacontours-properties",
    deadline=None,
    derandomize=not RANDOM,
    database=settings.default.database if RANDOM else None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    print_blob=True,
)
BASE = settings.get_profile("alphacontours-properties")


def examples(n: int) -> settings:
    """The profile with ``n`` examples (``ALPHACONTOURS_PROPERTY_EXAMPLES`` scales it)."""
    factor = float(os.environ.get("ALPHACONTOURS_PROPERTY_EXAMPLES", "1"))
    return settings(BASE, max_examples=max(1, int(n * factor)))


# -- strategies ----------------------------------------------------------------------------

GRID = st.integers(0, 12).map(float)
FREE = st.floats(-20, 20, allow_nan=False, allow_infinity=False).map(lambda v: round(v, 3))
#: Multiples of 1/8: translations by integers stay exact.
EIGHTHS = st.integers(-160, 160).map(lambda k: k / 8.0)
#: Exact binary fractions of a segment (collinear overlaps stay exactly on the line).
FRACTIONS = st.sampled_from([-1.0, -0.5, 0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0])


@st.composite
def sketches(draw, exact: bool = False) -> tuple[list[np.ndarray], list[bool]]:
    """Random sketches; ``exact``: every coordinate a multiple of 1/8 (exact under
    translation by integers)."""
    coord = draw(st.sampled_from([GRID, GRID, GRID, EIGHTHS if exact else FREE]))
    point = st.tuples(coord, coord)
    strokes: list[list[tuple[float, float]]] = []
    for _ in range(draw(st.integers(1, 5))):
        kind = "free"
        if strokes:
            kind = draw(
                st.sampled_from(
                    ["free", "copy", "reverse", "from-vertex", "t-junction", "collinear"]
                )
            )
        if kind == "free":
            pts = draw(st.lists(point, min_size=2, max_size=6))
        else:
            s = draw(st.sampled_from(strokes))
            if kind == "copy":
                pts = list(s)
            elif kind == "reverse":
                pts = s[::-1]
            elif kind == "from-vertex":
                pts = [draw(st.sampled_from(s)), *draw(st.lists(point, min_size=1, max_size=4))]
            else:
                k = draw(st.integers(0, len(s) - 2))
                a, b = np.array(s[k]), np.array(s[k + 1])
                if kind == "t-junction":
                    pts = [tuple((a + b) / 2), *draw(st.lists(point, min_size=1, max_size=3))]
                else:
                    t, u = draw(FRACTIONS), draw(FRACTIONS)
                    pts = [tuple(a + t * (b - a)), tuple(a + u * (b - a))]
        strokes.append([(float(x), float(y)) for x, y in pts])
    closed = [draw(st.booleans()) and len(s) >= 3 for s in strokes]
    return [np.array(s, dtype=float) for s in strokes], closed


ALPHAS = st.sampled_from([0.6, 1.5, 3.0, 7.0])
STEPS = st.sampled_from([0.25, 0.5, 1.0])


#: Known bugs (fuzz/known_findings.txt, shared with the fuzzer; each has a strict-xfail
#: regression test in tests/test_fuzz_regressions.py): a failure whose message contains
#: one of these is taken as a known failure, so that the properties go on looking for
#: other bugs. Remove the line from that file once its bug is fixed.
KNOWN_FINDINGS = [
    ln.strip()
    for ln in (Path(__file__).resolve().parents[1] / "fuzz" / "known_findings.txt")
    .read_text(encoding="utf-8")
    .splitlines()
    if ln.strip() and not ln.lstrip().startswith("#")
]


def _known(message: str) -> bool:
    return any(k in message for k in KNOWN_FINDINGS)


#: The SketchError messages of a sketch with nothing to draw (every stroke one point).
NOTHING_TO_DRAW = (
    "no stroke with at least 2 distinct points",
    "no stroke with two or more samples",
    "the sketch has no strokes",
)

#: Returned by :func:`shape_or_none` for a known stage failure.
KNOWN = "known stage failure"


def shape_or_none(strokes, closed, alpha, step) -> SketchShape | str | None:
    """The shape, validated; None for a sketch with nothing to draw (SketchError),
    :data:`KNOWN` for a known stage failure."""
    try:
        sk = ac.Sketch(strokes, closed=closed)
        shape = ac.alpha_contours(sk, alpha=alpha, step=step)
    except SketchError as e:
        # the only bad input a generated sketch can be: no stroke longer than a point
        if not any(m in str(e) for m in NOTHING_TO_DRAW):
            pytest.fail(f"valid input reported as bad input: {e}")
        return None
    except AlphaContoursError as e:  # a stage failure or a panic: a bug
        if _known(str(e)):
            return KNOWN
        pytest.fail(f"{type(e).__name__} (stage {e.stage}): {e}")
    shape.validate()
    assert np.isfinite(shape.area) and shape.area > 0
    for c in shape.contours:
        assert np.isfinite(c.points).all()
    # validate() checks the preprocessed strokes; the input strokes must be covered too,
    # up to what preprocessing may drop (hooks shorter than step / 2 at sharp turns)
    dense = _dense(strokes, closed)
    x0, y0, x1, y1 = shape.bbox
    tol = 0.5 * shape.step + 1e-9 * float(np.hypot(x1 - x0, y1 - y0))
    inside = shape.contains(dense, tol=tol)
    if not inside.all():
        message = f"input stroke points outside the shape: {dense[~inside][:5].tolist()}"
        if _known(message):
            return KNOWN
        pytest.fail(message)
    return shape


def _dense(strokes, closed) -> np.ndarray:
    """Points along the input strokes (closing segments included), except zero-length
    strokes (dropped, with a warning, as documented)."""
    t = np.linspace(0.0, 1.0, 9)[:, None]
    parts = [np.asarray(p, dtype=float).reshape(-1, 2) for p in strokes]
    keep = [bool((p != p[0]).any()) for p in parts]
    parts = [p for p, k in zip(parts, keep) if k]
    closed = [c for c, k in zip(closed, keep) if k]
    for p, c in zip(list(parts), closed):
        q = np.vstack([p, p[:1]]) if c else p
        parts += [a + t * (b - a) for a, b in zip(q[:-1], q[1:])]
    return np.concatenate(parts)


def transformed(shape: SketchShape, f) -> SketchShape:
    return SketchShape(
        alpha=shape.alpha, contours=[Contour(c.kind, f(c.points)) for c in shape.contours]
    )


def assert_same_shape(a, b, f, what: str, rel: float = 1e-9, slivers: bool = True) -> None:
    """``b`` is ``a`` mapped by ``f``: the same area (to ``rel``, relative) and
    IoU > 0.999. ``slivers=False``: for shapes made of slivers only (area below 1e-4 of
    the squared diagonal: the thin regions of the manifold fix around isolated strokes),
    only check that both are such."""
    if KNOWN in (a, b):
        return
    assert (a is None) == (b is None), f"{what}: one of the two is an error"
    if a is None or b is None:
        return
    fa = transformed(a, f)
    if not slivers:
        x0, y0, x1, y1 = b.bbox
        tiny = 1e-4 * ((x1 - x0) ** 2 + (y1 - y0) ** 2)
        if fa.area < tiny or b.area < tiny:
            assert fa.area < 2 * tiny and b.area < 2 * tiny, what
            return
    # Rounding the output coordinates (at the resolution of the larger ones) moves each
    # vertex by up to a few ulps: the area by at most the perimeter times that.
    x0, y0, x1, y1 = b.bbox
    far = max(abs(x0), abs(y0), abs(x1), abs(y1))
    perimeter = sum(
        float(np.linalg.norm(np.diff(np.vstack([c.points, c.points[:1]]), axis=0), axis=1).sum())
        for c in b.contours
    )
    rounding = perimeter * 8.0 * np.finfo(float).eps * far
    assert b.area == pytest.approx(fa.area, rel=rel, abs=rounding), what
    assert iou(fa, b) > 0.999, what


# -- properties -----------------------------------------------------------------------------


@examples(120)
@given(sketches(), ALPHAS, STEPS)
def test_invariants(sk, alpha, step) -> None:
    strokes, closed = sk
    shape_or_none(strokes, closed, alpha, step)


@examples(40)
@given(sketches(), ALPHAS, STEPS)
def test_automatic_alpha_invariants(sk, alpha, step) -> None:
    strokes, closed = sk
    shape_or_none(strokes, closed, None, step)


def _json_without_timings(shape: SketchShape) -> str:
    d = json.loads(shape.to_json())
    d.pop("timings")
    return json.dumps(d)


@examples(40)
@given(sketches(), ALPHAS, STEPS)
def test_determinism(sk, alpha, step) -> None:
    strokes, closed = sk
    a = shape_or_none(strokes, closed, alpha, step)
    b = shape_or_none([s.copy() for s in strokes], list(closed), alpha, step)
    if isinstance(a, SketchShape) and isinstance(b, SketchShape):
        assert _json_without_timings(a) == _json_without_timings(b)
    else:
        assert a == b  # the same error (None or KNOWN)


def _translate(sk, alpha, step, dx, dy, rel, slivers=True) -> None:
    strokes, closed = sk
    d = np.array([dx, dy], dtype=float)
    a = shape_or_none(strokes, closed, alpha, step)
    b = shape_or_none([s + d for s in strokes], closed, alpha, step)
    assert_same_shape(
        a, b, lambda p: p + d, f"translation by ({dx}, {dy})", rel=rel, slivers=slivers
    )


@examples(50)
@given(sketches(exact=True), ALPHAS, STEPS, st.integers(-1000, 1000), st.integers(-1000, 1000))
def test_translation_by_integers(sk, alpha, step, dx, dy) -> None:
    """Exactly translated input (coordinates multiples of 1/8): areas to 1e-9. Holds
    because the pipeline computes relative to a rounded frame origin that translates
    with the input (frame.rs, ``frame_origin``), and exact copies are dropped."""
    _translate(sk, alpha, step, dx, dy, rel=1e-9)


@examples(50)
@given(sketches(), ALPHAS, STEPS, st.integers(-1000, 1000), st.integers(-1000, 1000))
def test_translation_by_integers_approximately(sk, alpha, step, dx, dy) -> None:
    """What holds today: areas to 1e-3 relative, IoU > 0.999, except for shapes made
    of slivers only."""
    _translate(sk, alpha, step, dx, dy, rel=1e-3, slivers=False)


@examples(50)
@given(sketches(), ALPHAS, STEPS, st.integers(-4, 4).filter(bool))
def test_scaling_by_powers_of_two(sk, alpha, step, k) -> None:
    strokes, closed = sk
    s = 2.0**k
    a = shape_or_none(strokes, closed, alpha, step)
    b = shape_or_none([p * s for p in strokes], closed, alpha * s, step * s)
    assert_same_shape(a, b, lambda p: p * s, f"scaling by 2^{k}")


@examples(50)
@given(sketches(), ALPHAS, STEPS, st.integers(1, 3))
def test_rotation_by_90_degrees(sk, alpha, step, quarter_turns) -> None:
    strokes, closed = sk

    def rot(p: np.ndarray) -> np.ndarray:
        for _ in range(quarter_turns):
            p = np.stack([-p[:, 1], p[:, 0]], axis=1)
        return p

    a = shape_or_none(strokes, closed, alpha, step)
    b = shape_or_none([rot(p) for p in strokes], closed, alpha, step)
    assert_same_shape(a, b, rot, f"rotation by {90 * quarter_turns} degrees")
