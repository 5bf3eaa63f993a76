"""Regression inputs found by fuzzing and by the property tests (``tests/fuzz_corpus/``).

Every file is replayed by ``fuzz/pyfuzz.py --check`` in a subprocess, so that an input
that crashes the interpreter (a signal, an abort) fails its test instead of killing
pytest. Formats by suffix: ``.svg``, ``.scap``, ``.m``, ``_curves.m`` (through
``alphacontours.load``, then the pipeline when small), ``.core`` (the byte encoding of
the ``core`` fuzz target) and ``.sketch.json`` (a sketch with options, and optionally a
translation / rotation under which the shape must be invariant; see
``pyfuzz.check_sketch_json``). A replay passes when the library gives a valid shape or a
clear error, as the fuzzer demands.

A ``.sketch.json`` with ``"xfail": true`` records a known bug (its ``"bug"`` says which):
it is expected to fail (strictly: drop the flag once the bug is fixed).

To add a finding: copy the file the fuzzer wrote (``fuzz/artifacts/py/...``) into the
folder of its format here, named for what it exercises.
"""

from __future__ import annotations

import json
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "tests" / "fuzz_corpus"
PYFUZZ = ROOT / "fuzz" / "pyfuzz.py"


def corpus_files() -> list[Path]:
    return sorted(p for p in CORPUS.rglob("*") if p.is_file() and not p.name.startswith("."))


#: Seconds without progress after which a replay counts as a hang.
HANG_SECONDS = 120.0


def _replay(files: list[str]) -> tuple[dict[str, dict], str | None, str]:
    """Replay ``files`` in one subprocess; returns (results, file in flight when it died or
    hung, why)."""
    import selectors
    import time

    p = subprocess.Popen(
        [sys.executable, str(PYFUZZ), "--check", *files],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stdout is not None
    results: dict[str, dict] = {}
    current = None
    sel = selectors.DefaultSelector()
    sel.register(p.stdout, selectors.EVENT_READ)
    try:
        while True:
            t0 = time.monotonic()
            if not sel.select(HANG_SECONDS):
                p.kill()
                p.wait()
                return results, current, f"no progress for {time.monotonic() - t0:.0f} s (a hang)"
            line = p.stdout.readline()
            if not line:
                break
            msg = json.loads(line)
            if "begin" in msg:
                current = msg["begin"]
            else:
                results[msg["file"]] = msg
                current = None
        p.wait()
        err = p.stderr.read() if p.stderr else ""
        return results, current, f"exit status {p.returncode}: {err[-2000:]}"
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


@lru_cache(maxsize=1)
def replay_all() -> dict[str, dict]:
    """Replay every corpus file; a crash or a hang marks the file in flight and the rest
    go on in a new subprocess."""
    todo = [str(p) for p in corpus_files()]
    results: dict[str, dict] = {}
    while todo:
        got, current, why = _replay(todo)
        results.update(got)
        if current is not None:
            kind = "hang" if "hang" in why else "crash"
            results[current] = {"file": current, "finding": kind, "detail": why}
        elif len(got) < len(todo) and not any(f in got for f in todo):
            raise RuntimeError(f"pyfuzz --check failed: {why}")
        todo = [f for f in todo if f not in results]
    return results


def _params() -> list:
    out = []
    for p in corpus_files():
        marks = []
        if p.name.endswith(".sketch.json"):
            doc = json.loads(p.read_text())
            if doc.get("xfail"):
                marks.append(pytest.mark.xfail(strict=True, reason=doc.get("bug", "known bug")))
        out.append(pytest.param(p, marks=marks, id=f"{p.parent.name}/{p.name}"))
    return out


@pytest.mark.parametrize("path", _params())
def test_fuzz_regression(path: Path) -> None:
    res = replay_all()[str(path)]
    assert "finding" not in res, f"{res['finding']}: {res.get('detail', '')}"


def test_corpus_is_small() -> None:
    files = corpus_files()
    assert files, "the regression corpus is empty"
    assert all(p.stat().st_size <= 64 * 1024 for p in files)
    assert sum(p.stat().st_size for p in files) <= 1024 * 1024


def test_fuzzer_smoke(tmp_path: Path) -> None:
    """The fuzzer itself: a short deterministic run finds nothing new."""
    r = subprocess.run(
        [
            sys.executable,
            str(PYFUZZ),
            "--seconds",
            "4",
            "--max-inputs",
            "150",
            "--seed",
            "3",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "pyfuzz: " in r.stdout and " inputs in " in r.stdout
