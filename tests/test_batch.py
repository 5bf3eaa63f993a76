"""Batch processing (``alphacontours.batch`` and ``alphacontours batch``).

A temporary folder of small generated sketches (JSON polylines and SVG files, in two
sub-folders, two of them sharing a stem) plus one broken file. The Dask tests need
``distributed`` (the ``dask`` extra) and are skipped without it; they start a
``LocalCluster`` on 127.0.0.1 only.
"""

from __future__ import annotations

import csv
import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac
from alphacontours.batch import JOURNAL, SUMMARY_CSV, SUMMARY_PARQUET, BatchResult

CONTRACT_KEYS = {"alpha", "step", "strokes", "contours", "gap_segments", "area", "timings"}
BROKEN = "b/broken.json"


# -- the test corpus ------------------------------------------------------------------------


def _wiggly_loop(rng: np.random.Generator, cx: float, cy: float, r: float, n: int = 90):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rr = r * (1 + 0.08 * np.sin(3 * t + rng.uniform(0, 6)))
    return np.stack([cx + rr * np.cos(t), cy + rr * np.sin(t)], axis=1)


def _hatching(x0: float, x1: float, y0: float, y1: float, gap: float):
    y = np.linspace(y0, y1, 25)
    return [np.stack([np.full_like(y, x), y], axis=1) for x in np.arange(x0, x1, gap)]


def _sketch(seed: int) -> tuple[list[np.ndarray], list[bool]]:
    rng = np.random.default_rng(seed)
    cx, cy, r = 50 + 10 * seed, 60.0, 30.0 + 5 * seed
    loop = _wiggly_loop(rng, cx, cy, r)
    hatch = _hatching(cx - 0.6 * r, cx + 0.6 * r, cy - 0.5 * r, cy + 0.5 * r, 0.18 * r)
    strokes = [loop, *[h + rng.normal(0, 0.3, h.shape) for h in hatch]]
    return strokes, [True] + [False] * len(hatch)


def _write_svg(path: Path, strokes: list[np.ndarray], closed: list[bool]) -> None:
    paths = []
    for s, c in zip(strokes, closed):
        d = "M " + " L ".join(f"{x:.4f} {y:.4f}" for x, y in s) + (" Z" if c else "")
        paths.append(f'<path d="{d}" fill="none" stroke="black"/>')
    path.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="300" height="200" '
        'viewBox="0 0 300 200">\n' + "\n".join(paths) + "\n</svg>\n"
    )


@pytest.fixture
def corpus(tmp_path: Path) -> Path:
    """``in/``: a/one.json, a/two.svg, b/three.json, b/three.svg (same stem), b/broken.json,
    and a text file that is not a sketch."""
    root = tmp_path / "in"
    (root / "a").mkdir(parents=True)
    (root / "b").mkdir()
    for name, seed in (("a/one.json", 0), ("b/three.json", 2)):
        strokes, closed = _sketch(seed)
        ac.Sketch.from_polylines(strokes, closed=closed).save_json(root / name)
    for name, seed in (("a/two.svg", 1), ("b/three.svg", 3)):
        _write_svg(root / name, *_sketch(seed))
    (root / BROKEN).write_text('{"strokes": [[[0, 0], [1, 1]], [[2, ')
    (root / "a" / "notes.txt").write_text("not a sketch")
    return root


EXPECTED_OUTPUTS = {
    "a/one.json": "a/one.json",
    "a/two.svg": "a/two.json",
    "b/three.json": "b/three__json.json",
    "b/three.svg": "b/three__svg.json",
}


def _json_without_timings(path: Path) -> dict:
    d = json.loads(path.read_text())
    d.pop("timings")
    if "operators" in d:
        d["operators"].pop("timings")
    return d


def _rows_without_times(rows) -> list[dict]:
    return [
        {k: v for k, v in r.items() if not (k.startswith("t_") or k == "wall_time")} for r in rows
    ]


def _read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# -- the API --------------------------------------------------------------------------------


def test_outputs_summary_and_broken_file(corpus: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    res = ac.batch(corpus, out, jobs=1)
    assert isinstance(res, BatchResult) and isinstance(res, list)
    assert [r["file"] for r in res] == sorted([*EXPECTED_OUTPUTS, BROKEN])
    assert (res.n_ok, res.n_error, res.n_cached, res.interrupted) == (4, 1, 0, False)
    for rel, out_rel in EXPECTED_OUTPUTS.items():
        row = next(r for r in res if r["file"] == rel)
        assert row["status"] == "ok" and row["error"] is None
        assert row["output"] == out_rel
        doc = json.loads((out / out_rel).read_text())
        assert set(doc) == CONTRACT_KEYS
        # exactly the document of `alphacontours shape -o X.json` (up to the timings)
        ref = ac.alpha_contours(ac.load(corpus / rel)).to_dict()
        assert doc["timings"].keys() == ref["timings"].keys()
        doc.pop("timings"), ref.pop("timings")
        assert doc == json.loads(json.dumps(ref))
        assert row["alpha"] == doc["alpha"] and row["area"] == doc["area"]
        assert row["samples"] == sum(len(s) for s in doc["strokes"])
        assert row["n_contours"] == len(doc["contours"]) == row["n_exterior"] + row["n_interior"]
        assert row["strokes"] == ac.load(corpus / rel).n_strokes
        assert row["t_total"] > 0 and row["wall_time"] >= row["t_total"]
    bad = next(r for r in res if r["file"] == BROKEN)
    assert bad["status"] == "error" and bad["output"] is None
    assert bad["error"].startswith("SketchError: b/broken.json: invalid JSON"), bad["error"]
    assert not (out / "b" / "broken.json").exists()
    assert not (out / "a" / "notes.json").exists()

    csv_rows = _read_csv(out / SUMMARY_CSV)
    assert [r["file"] for r in csv_rows] == [r["file"] for r in res]
    for col in ("strokes", "samples", "alpha", "area", "n_contours", "t_preprocess",
                "t_ball", "t_total", "wall_time", "status", "error"):  # fmt: skip
        assert col in csv_rows[0], col
    assert {r["file"]: r["status"] for r in csv_rows}[BROKEN] == "error"
    assert float(csv_rows[0]["alpha"]) == res[0]["alpha"]  # full precision
    assert res.summary_paths[0] == out / SUMMARY_CSV
    if len(res.summary_paths) > 1:
        import pyarrow.parquet as pq

        t = pq.read_table(out / SUMMARY_PARQUET)
        assert t.column_names == res.columns
        assert t.column("file").to_pylist() == [r["file"] for r in res]


def test_resume_skips_done_sketches(corpus: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    first = ac.batch(corpus, out, jobs=1)
    stamps = {p: p.stat().st_mtime_ns for p in out.rglob("*.json")}
    again = ac.batch(corpus, out, jobs=1)
    assert again.n_cached == 4 and again.n_error == 1  # the broken file is retried
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*.json")} == stamps  # not rewritten
    assert _rows_without_times(r for r in again if r["status"] == "ok") == [
        dict(r, cached=True) for r in _rows_without_times(first) if r["status"] == "ok"
    ]
    assert len(_read_csv(out / SUMMARY_CSV)) == 5  # the summary keeps the skipped rows

    # an input newer than its JSON is recomputed
    newer = (out / "a" / "two.json").stat().st_mtime_ns + 1000
    os.utime(corpus / "a" / "two.svg", ns=(newer, newer))
    third = ac.batch(corpus, out, jobs=1)
    assert [r["file"] for r in third if not r.get("cached")] == ["a/two.svg", BROKEN]

    # other options: recomputed (the old JSON holds another alpha)
    fourth = ac.batch(corpus, out, jobs=1, alpha=6.0)
    assert fourth.n_cached == 0
    assert all(r["alpha"] == 6.0 for r in fourth if r["status"] == "ok")

    # without the journal, the rows are rebuilt from the JSON files
    (out / JOURNAL).unlink()
    fifth = ac.batch(corpus, out, jobs=1, alpha=6.0)
    assert fifth.n_cached == 4
    for a, b in zip(fourth, fifth):
        for k in ("file", "output", "status", "strokes", "raw_samples", "samples", "alpha",
                  "area", "n_contours", "n_gap_segments", "t_total"):  # fmt: skip
            assert a.get(k) == b.get(k), k

    # force: everything again
    assert ac.batch(corpus, out, jobs=1, alpha=6.0, force=True).n_cached == 0


def test_jobs_1_and_2_give_identical_outputs(corpus: Path, tmp_path: Path) -> None:
    r1 = ac.batch(corpus, tmp_path / "o1", jobs=1)
    r2 = ac.batch(corpus, tmp_path / "o2", jobs=2)
    assert _rows_without_times(r1) == _rows_without_times(r2)
    for out_rel in EXPECTED_OUTPUTS.values():
        a = (tmp_path / "o1" / out_rel).read_text()
        b = (tmp_path / "o2" / out_rel).read_text()
        assert _json_without_timings(tmp_path / "o1" / out_rel) == _json_without_timings(
            tmp_path / "o2" / out_rel
        )
        # byte-identical apart from the timings object at the end
        assert a[: a.index('"timings"')] == b[: b.index('"timings"')]


def test_operators(corpus: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    res = ac.batch(corpus, out, jobs=1, operators=3, pattern="*.json")
    assert [r["file"] for r in res] == sorted(["a/one.json", "b/three.json", BROKEN])
    for r in res:
        if r["status"] != "ok":
            continue
        doc = json.loads((out / r["output"]).read_text())
        assert set(doc) == CONTRACT_KEYS | {"operators"}
        ops = doc["operators"]
        assert ops["k"] == 3 and len(ops["eigenvalues"]) == 3
        assert ops["mesh_vertices"] == r["mesh_vertices"] > r["samples"] / 2
        assert r["mesh_triangles"] > 0
        assert [r[f"eig_{i}"] for i in range(3)] == ops["eigenvalues"]
        assert ops["eigenvalues"] == sorted(ops["eigenvalues"])
        assert r["t_mesh"] > 0 and r["t_eigenpairs"] > 0
    assert "eig_2" in res.columns and "mesh_vertices" in res.columns
    # a later run without operators does not reuse these (other options)
    assert ac.batch(corpus, out, jobs=1, pattern="*.json").n_cached == 0


def test_patterns_collisions_and_out_dir_inside_input(corpus: Path) -> None:
    out = corpus / "shapes"  # inside the input folder: not searched
    res = ac.batch(corpus, out, jobs=1, pattern=["*.svg"])
    assert [(r["file"], r["output"]) for r in res] == [
        ("a/two.svg", "a/two.json"),
        ("b/three.svg", "b/three.json"),  # no collision among the selected files
    ]
    res = ac.batch(corpus, out, jobs=1, pattern="b/*")
    assert [r["file"] for r in res] == [BROKEN, "b/three.json", "b/three.svg"]
    assert ac.batch(corpus, out, jobs=1).n_ok == 4  # the outputs are not taken as inputs


def test_interrupt_writes_partial_summary_and_resumes(
    corpus: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    batch_mod = importlib.import_module("alphacontours.batch")  # the attribute is the function

    real = batch_mod._run_file
    calls = []

    def interrupting(task, opts):
        calls.append(task.rel)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(task, opts)

    monkeypatch.setattr(batch_mod, "_run_file", interrupting)
    out = tmp_path / "out"
    res = ac.batch(corpus, out, jobs=1)
    assert res.interrupted and len(res) == 2 and res.n_pending == 3
    assert len(_read_csv(out / SUMMARY_CSV)) == 2
    monkeypatch.setattr(batch_mod, "_run_file", real)
    again = ac.batch(corpus, out, jobs=1)
    assert not again.interrupted and len(again) == 5
    assert again.n_cached == sum(r["status"] == "ok" for r in res)


def _die_on_three(task, opts):
    """Worker for the pool-crash test: the process dies on b/three.*"""
    from alphacontours.batch import _run_file

    if "three" in task.rel:
        os._exit(3)
    return _run_file(task, opts)


def test_worker_crash_is_an_error_row(corpus: Path, tmp_path: Path) -> None:
    from alphacontours.batch import _Options, _Progress, _run_pool, _Task

    tasks = [
        _Task(i, str(corpus / r), r, str(tmp_path / "out" / o), o, 0)
        for i, (r, o) in enumerate(sorted(EXPECTED_OUTPUTS.items()))
    ]
    rows: list[dict] = []
    _run_pool(tasks, _Options(), 2, rows.append, _Progress(4, 0, False), worker=_die_on_three)
    status = {r["file"]: (r["status"], r.get("error")) for r in rows}
    assert sorted(status) == sorted(EXPECTED_OUTPUTS)
    assert status["a/one.json"][0] == status["a/two.svg"][0] == "ok"
    for f in ("b/three.json", "b/three.svg"):
        assert status[f] == ("error", "worker process died (crash or out of memory)")


def test_progress_bar_only_on_a_terminal(
    corpus: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    """No hand-written fallback: tqdm on a terminal, nothing when stderr is a file."""
    ac.batch(corpus, tmp_path / "out", jobs=1, progress=True)
    assert "alphacontours batch" not in capsys.readouterr().err  # captured: not a tty
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    ac.batch(corpus, tmp_path / "out2", jobs=1, progress=True)
    err = capsys.readouterr().err
    assert "alphacontours batch" in err and "5/5" in err and "errors=1" in err


def test_bad_arguments(corpus: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ac.SketchError, match="no such folder"):
        ac.batch(tmp_path / "nope", tmp_path / "out")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ac.SketchError, match="no sketch files"):
        ac.batch(tmp_path / "empty", tmp_path / "out")
    with pytest.raises(ac.SketchError, match="must differ"):
        ac.batch(corpus, corpus)
    for kw in ({"jobs": 0}, {"operators": -1}, {"alpha": -1.0}, {"summary_format": "xls"}):
        with pytest.raises(ac.SketchError):
            ac.batch(corpus, tmp_path / "out", **kw)
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if Dask were not installed
    with pytest.raises(ac.SketchError, match=r"pip install 'alphacontours\[dask\]'"):
        ac.batch(corpus, tmp_path / "out", scheduler="tcp://127.0.0.1:1")


# -- the command line -----------------------------------------------------------------------


def _cli(*args) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "alphacontours.cli", "batch", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_cli_batch(corpus: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = _cli(corpus, "-o", out, "--jobs", "2", "--no-progress")
    assert r.returncode == 3, r.stderr  # a sketch failed: 3, with the summary written
    assert "5 sketches: 4 ok (0 cached), 1 errors" in r.stdout
    assert "b/broken.json" in r.stderr and "Traceback" not in r.stderr
    rows = {row["file"]: row for row in _read_csv(out / SUMMARY_CSV)}
    assert rows[BROKEN]["status"] == "error" and "invalid JSON" in rows[BROKEN]["error"]
    r = _cli(corpus, "-o", out, "--no-progress", "--summary-format", "csv")
    assert r.returncode == 3 and "4 ok (4 cached)" in r.stdout
    r = _cli(corpus, "-o", tmp_path / "good", "--no-progress", "--pattern", "a/*.json")
    assert r.returncode == 0, r.stderr  # every sketch ok: 0
    assert not (out / SUMMARY_PARQUET).exists()


@pytest.mark.parametrize(
    "args, needle",
    [
        (("/nonexistent/in", "-o", "x"), "no such folder"),
        (("{in}", "-o", "{out}", "--jobs", "0"), "--jobs"),
        (("{in}", "-o", "{out}", "--alpha", "-2"), "--alpha"),
    ],
)
def test_cli_bad_input_exit_2(corpus: Path, tmp_path: Path, args, needle) -> None:
    r = _cli(*(a.format(**{"in": corpus, "out": tmp_path / "out"}) for a in args))
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("alphacontours: error: ") and needle in lines[0]


# -- Dask -----------------------------------------------------------------------------------


@pytest.mark.parametrize("processes", [False, True], ids=["threads", "processes"])
def test_dask_local_cluster_same_outputs(corpus: Path, tmp_path: Path, processes: bool) -> None:
    distributed = pytest.importorskip("distributed")
    local = ac.batch(corpus, tmp_path / "local", jobs=1)
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=processes,
        host="127.0.0.1",
        protocol="tcp",
        dashboard_address=None,
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        res = ac.batch(corpus, tmp_path / "dask", scheduler=address)
        assert _rows_without_times(res) == _rows_without_times(local)
        for out_rel in EXPECTED_OUTPUTS.values():
            assert _json_without_timings(tmp_path / "dask" / out_rel) == _json_without_timings(
                tmp_path / "local" / out_rel
            )
        # resuming works the same on the cluster
        assert ac.batch(corpus, tmp_path / "dask", scheduler=address).n_cached == 4
        if not processes:  # the CLI, on the same cluster
            r = _cli(corpus, "-o", tmp_path / "cli", "--scheduler", address, "--no-progress")
            assert r.returncode == 3, r.stderr  # broken.json failed
            assert "4 ok (0 cached), 1 errors" in r.stdout


def test_dask_unreachable_scheduler(
    corpus: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("distributed")
    import socket

    batch_mod = importlib.import_module("alphacontours.batch")  # the attribute is the function

    monkeypatch.setattr(batch_mod, "DASK_CONNECT_TIMEOUT", "1s")

    with socket.socket() as s:  # a free loopback port, nothing listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ac.SketchError, match="cannot connect to the Dask scheduler"):
        ac.batch(corpus, tmp_path / "out", scheduler=f"tcp://127.0.0.1:{port}")


def test_without_pyarrow_csv_only(
    corpus: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # as if pyarrow were not installed
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    res = ac.batch(corpus, tmp_path / "out", jobs=1, pattern="a/*")
    assert res.summary_paths == [tmp_path / "out" / SUMMARY_CSV]
    with pytest.raises(ac.SketchError, match="needs pyarrow"):
        ac.batch(corpus, tmp_path / "out", jobs=1, summary_format="parquet")


def test_a_ctrl_c_as_the_batch_winds_up_keeps_the_summary(
    corpus: Path, tmp_path: Path, monkeypatch
) -> None:
    """A real SIGINT delivered while the batch closes its progress bar (just after the last
    sketch, or after a first Ctrl-C stopped it): the summary is still written and the
    caller's SIGINT handler is back afterwards. Closing the bar and the journal used to run
    before SIGINT was ignored for the summary: the KeyboardInterrupt left ``batch`` with
    no summary written."""
    import signal
    import time

    batch_module = importlib.import_module("alphacontours.batch")  # (ac.batch: a function)
    close = batch_module._Progress.close

    def close_with_a_ctrl_c(self) -> None:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # the handler runs here, in the main thread, if SIGINT is handled
        close(self)

    monkeypatch.setattr(batch_module._Progress, "close", close_with_a_ctrl_c)
    before = signal.getsignal(signal.SIGINT)
    out = tmp_path / "out"
    try:
        res = ac.batch(corpus, out, jobs=1)
    except KeyboardInterrupt:
        pytest.fail("the Ctrl-C while the batch wound up left it with no summary")
    assert signal.getsignal(signal.SIGINT) is before
    assert (out / SUMMARY_CSV).exists()
    assert (res.n_ok, res.n_error, res.interrupted) == (4, 1, False)
