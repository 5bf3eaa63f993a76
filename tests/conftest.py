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
#: Every sketch file; the original code's ``.m`` files are the same drawings as the
#: ``.svg`` ones, so the tests that run the whole pipeline take only :data:`SKETCH_SUFFIXES`.
CORPUS_SUFFIXES = (".svg", ".scap", ".m")
SKETCH_SUFFIXES = (".svg", ".scap")
#: ``ALPHACONTOURS_FULL_CORPUS=1``: the corpus tests run every sketch, not their subset.
FULL_CORPUS = os.environ.get("ALPHACONTOURS_FULL_CORPUS", "") not in ("", "0")


def corpus_files(suffixes: tuple[str, ...] = CORPUS_SUFFIXES) -> list[Path]:
    """Every sketch file of the shared corpus with one of ``suffixes``, sorted (empty when
    the corpus is absent). The benchmarks use it too (``benches/_corpus.py``)."""
    if not HAVE_SHARED:
        return []
    return sorted(
        p for p in SKETCHES.rglob("*") if p.suffix in suffixes and not p.name.endswith(NOT_SKETCHES)
    )


def corpus_params(suffixes: tuple[str, ...] = CORPUS_SUFFIXES) -> list:
    """``corpus_files(suffixes)`` as pytest params named by ``source/file``; one skipped
    param when the corpus is absent, so the test shows up as skipped rather than vanishing."""
    files = corpus_files(suffixes)
    if not files:
        return [pytest.param(None, marks=pytest.mark.skip(reason=NO_SHARED), id="no-corpus")]
    return [pytest.param(p, id=f"{p.parent.name}/{p.name}") for p in files]


def sketch_params(subset: tuple[str, ...] | None = None, *, drop_others: bool = False) -> list:
    """The ``.svg`` and ``.scap`` sketches as pytest params (:func:`corpus_params`). With
    ``subset`` (param ids, ``source/file``) and without ``ALPHACONTOURS_FULL_CORPUS=1``, the
    other sketches are skipped (so the full run is visible), or left out with
    ``drop_others``."""
    out = []
    for p in corpus_params(SKETCH_SUFFIXES):
        if p.values[0] is not None and subset is not None and not FULL_CORPUS:
            if p.id not in subset:
                if drop_others:
                    continue
                reason = "ALPHACONTOURS_FULL_CORPUS=1"
                p = pytest.param(p.values[0], marks=pytest.mark.skip(reason=reason), id=p.id)
        out.append(p)
    return out


def input_samples(shape) -> int:
    """The unit of the mesher's vertex budget: ``max(stroke samples, contour points)``."""
    return max(sum(len(s) for s in shape.strokes), sum(len(c.points) for c in shape.contours))


def min_angles(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Smallest angle of every triangle (vertices ``v``, triangles ``t``), degrees."""
    out = np.full(len(t), 180.0)
    for k in range(3):
        a = v[t[:, (k + 1) % 3]] - v[t[:, k]]
        b = v[t[:, (k + 2) % 3]] - v[t[:, k]]
        c = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        out = np.minimum(out, np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
    return out


def refined_triangles(mesh) -> np.ndarray:
    """The triangles the quality refinement is asked to improve: area at least
    ``(1e-3 diagonal)^2 / 2`` (the mesher's ``min_area`` default), a boolean mask."""
    diag = float(np.hypot(*np.ptp(mesh.vertices, axis=0)))
    return mesh.triangle_areas() >= 0.5 * (1e-3 * diag) ** 2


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
