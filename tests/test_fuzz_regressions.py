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


@lru_cache(maxsize=1)
def replay_all() -> dict[str, dict]:
    """Replay every corpus file; a crash marks the file in flight and the rest go on in a
    new subprocess."""
    todo = [str(p) for p in corpus_files()]
    results: dict[str, dict] = {}
    while todo:
        r = subprocess.run(
            [sys.executable, str(PYFUZZ), "--check", *todo],
            capture_output=True,
            text=True,
            timeout=600,
        )
        current = None
        for line in r.stdout.splitlines():
            msg = json.loads(line)
            if "begin" in msg:
                current = msg["begin"]
            else:
                results[msg["file"]] = msg
                current = None
        if current is not None:  # died on this one
            results[current] = {
                "file": current,
                "finding": "crash",
                "detail": f"exit status {r.returncode}: {r.stderr[-2000:]}",
            }
        elif r.returncode not in (0, 1):
            raise RuntimeError(f"pyfuzz --check failed: {r.returncode}: {r.stderr[-2000:]}")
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
