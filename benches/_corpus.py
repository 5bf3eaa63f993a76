"""What the corpus benchmarks share: the sketch files, the mesher run with its output
captured, and the mesh measures.

The corpus (``../shared/sketches`` or ``$ALPHACONTOURS_SHARED/sketches``) and the measures
the corpus tests use are defined once, in ``tests/conftest.py``; this module re-exports
them (``tests`` is appended to ``sys.path``) and adds what only the benchmarks need. It
does not touch the path of the package: each script says which build it runs.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "tests") not in sys.path:
    sys.path.append(str(ROOT / "tests"))

from conftest import (  # noqa: E402
    NOT_SKETCHES,
    SHARED,
    SKETCH_SUFFIXES,
    SKETCHES,
    corpus_files,
    input_samples,
    min_angles,
    refined_triangles,
)

__all__ = [
    "NOT_SKETCHES",
    "SHARED",
    "SKETCHES",
    "CaptureFds",
    "corpus_files",
    "input_samples",
    "min_angles",
    "refined_triangles",
    "sketch_files",
    "triangulate_captured",
]


def sketch_files(only: str = "") -> list[Path]:
    """The ``.svg`` and ``.scap`` sketches (the ``.m`` files are the same drawings), or
    those whose stem or name is in the comma-separated ``only``."""
    files = corpus_files(SKETCH_SUFFIXES)
    if only:
        keep = set(only.split(","))
        files = [p for p in files if p.stem in keep or p.name in keep]
    return files


class CaptureFds:
    """Capture what is written to file descriptors 1 and 2 (C code included)."""

    def __enter__(self) -> CaptureFds:
        sys.stdout.flush()
        sys.stderr.flush()
        self.tmp = tempfile.TemporaryFile(mode="w+b")
        self.saved = [os.dup(1), os.dup(2)]
        os.dup2(self.tmp.fileno(), 1)
        os.dup2(self.tmp.fileno(), 2)
        return self

    def __exit__(self, *exc: object) -> None:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(self.saved[0], 1)
        os.dup2(self.saved[1], 2)
        for fd in self.saved:
            os.close(fd)
        self.tmp.seek(0)
        self.text = self.tmp.read().decode(errors="replace")
        self.tmp.close()


def triangulate_captured(shape, kw: dict, limit: int = 200) -> tuple[object | None, dict]:
    """``shape.triangulate(**kw)`` with fds 1 and 2 captured: ``(mesh or None, record)``,
    the record with ``seconds`` (wall time), ``error`` (``"Type: message"`` or ``None``)
    and ``printed`` (the captured text or ``None``), both cut to ``limit`` characters."""
    with CaptureFds() as cap:
        t = time.perf_counter()
        try:
            mesh = shape.triangulate(**kw)
            err = None
        except Exception as e:
            mesh, err = None, f"{type(e).__name__}: {e}"[:limit]
        dt = time.perf_counter() - t
    return mesh, {"seconds": dt, "error": err, "printed": cap.text.strip()[:limit] or None}
