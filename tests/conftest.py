"""Shared fixtures.

The sketch corpus lives outside the project, in ``../shared`` beside the checkout (or
where ``ALPHACONTOURS_SHARED`` points). Tests that need it use the ``shared`` fixture or
the ``shared`` marker and are skipped cleanly when it is absent.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
SKETCHES = SHARED / "sketches"
HAVE_SHARED = SKETCHES.is_dir()
NO_SHARED = f"the shared corpus is not there ({SKETCHES})"

#: Outputs of the original code that sit beside the sketches; not sketches themselves.
NOT_SKETCHES = ("_contours.m", "_segments.m")


def corpus_files() -> list[Path]:
    """Every sketch file of the shared corpus (empty when it is absent)."""
    if not HAVE_SHARED:
        return []
    return sorted(
        p
        for p in SKETCHES.rglob("*")
        if p.suffix in (".svg", ".scap", ".m") and not p.name.endswith(NOT_SKETCHES)
    )


def corpus_params() -> list:
    """``corpus_files()`` as pytest params named by ``source/file``; one skipped param when
    the corpus is absent, so the test shows up as skipped rather than vanishing."""
    files = corpus_files()
    if not files:
        return [pytest.param(None, marks=pytest.mark.skip(reason=NO_SHARED), id="no-corpus")]
    return [pytest.param(p, id=f"{p.parent.name}/{p.name}") for p in files]


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if HAVE_SHARED:
        return
    skip = pytest.mark.skip(reason=NO_SHARED)
    for item in items:
        if "shared" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def shared() -> Path:
    """The shared folder (``../shared``); skips the test when it is absent."""
    if not HAVE_SHARED:
        pytest.skip(NO_SHARED)
    return SHARED


@pytest.fixture
def square_with_hole():
    """A hand-made SketchShape: the square [0, 10]^2 with the square hole [3, 7]^2, and a
    few stroke samples inside it."""
    from alphacontours import Contour, SketchShape

    outer = Contour("exterior", np.array([[0, 0], [10, 0], [10, 10], [0, 10]], dtype=float))
    hole = Contour("interior", np.array([[3, 3], [3, 7], [7, 7], [7, 3]], dtype=float))
    strokes = [
        np.array([[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]], dtype=float),
        np.array([[3, 3], [3, 7], [7, 7], [7, 3], [3, 3]], dtype=float),
        np.array([[1, 1], [2, 2], [1, 8.5]], dtype=float),
    ]
    return SketchShape(
        alpha=1.5,
        contours=[outer, hole],
        strokes=strokes,
        gap_segments=np.array([[[1.0, 1.0], [0.0, 0.0]]]),
        step=0.5,
        timings={"total": 0.001},
    )
