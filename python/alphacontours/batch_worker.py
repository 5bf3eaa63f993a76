"""What :func:`alphacontours.batch.batch` runs on one sketch, in a worker process or on a
Dask worker: the options and task records, the computation and its summary row (errors
become error rows), and the worker's start-up (SIGINT ignored, exit with the parent).
"""

from __future__ import annotations

import json
import math
import os
import signal
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from typing import Any

from .batch_summary import write_atomic as _write_atomic
from .errors import AlphaContoursError, SketchError, escape_controls

_MAX_MESSAGE = 500


# -- options and tasks ----------------------------------------------------------------------


@dataclass(frozen=True)
class _Options:
    alpha: float | None = None
    step: float | None = None
    gap_rule: str = "paper"
    ball_distance: str = "segments"
    connectivity: str = "paper"
    operators: int = 0
    preprocess: str = "paper"
    # pieces of the shape the operators work on (alphacontours.pieces.select_pieces);
    # min_area_share is a share of the shape's area, applied per sketch
    fill_holes: bool = False
    keep: str = "all"
    min_area: float = 0.0
    min_area_share: float = 0.0
    # False: no measured times in the JSONs and the summary (byte-identical outputs)
    timings: bool = True

    def pieces(self) -> dict[str, Any]:
        return {
            "fill_holes": self.fill_holes,
            "keep": self.keep,
            "min_area": self.min_area,
            "min_area_share": self.min_area_share,
        }


@dataclass(frozen=True)
class _Task:
    index: int
    path: str  # absolute input path
    rel: str  # input path relative to input_dir (posix)
    out: str  # absolute output path
    out_rel: str  # output path relative to out_dir (posix)
    size: int  # input size in bytes (largest first)


# -- the work on one sketch (runs in a worker) -----------------------------------------------


def _one_line(message: object, limit: int = _MAX_MESSAGE) -> str:
    text = " ".join(escape_controls(str(message)).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _error_message(e: BaseException, path: str, rel: str) -> str:
    msg = str(e).replace(path, rel) if path else str(e)
    if isinstance(e, AlphaContoursError) and not isinstance(e, SketchError) and e.stage:
        kind = f"{type(e).__name__} (stage {e.stage})"
    else:
        kind = type(e).__name__
    return _one_line(f"{kind}: {msg}" if msg else kind)


def _error_row(task: _Task, message: str, wall: float | None = None) -> dict[str, Any]:
    return {
        "file": task.rel,
        "output": None,
        "status": "error",
        "error": message,
        "wall_time": wall,
        "cached": False,
    }


def _compute(path: str, task: _Task, opts: _Options) -> tuple[dict[str, Any], str]:
    """Load, shape and (optionally) operators of one sketch: the summary row (without
    ``t_write`` and ``wall_time``) and the JSON text."""
    from .io import load
    from .sketch import alpha_contours

    t0 = time.perf_counter()
    sketch = load(path)
    t_load = time.perf_counter() - t0
    pre: dict[str, Any] = (
        {"preprocess": False}
        if opts.preprocess == "none"
        else {"preprocessing": opts.preprocess}
    )
    shape = alpha_contours(
        sketch,
        alpha=opts.alpha,
        step=opts.step,
        gap_rule=opts.gap_rule,
        ball_distance=opts.ball_distance,
        connectivity=opts.connectivity,
        **pre,
    )
    row: dict[str, Any] = {
        "file": task.rel,
        "output": task.out_rel,
        "status": "ok",
        "error": None,
        "strokes": sketch.n_strokes,
        "raw_samples": sketch.n_samples,
        **_shape_fields(shape.alpha, shape.step, shape.area, shape.contours, shape.strokes),
        "n_gap_segments": len(shape.gap_segments),
        "t_load": t_load,
        **_timing_fields(shape.timings),
    }
    if opts.operators:
        from .operators import eigenpairs
        from .pieces import select_pieces

        t1 = time.perf_counter()
        chosen = select_pieces(
            shape,
            fill_holes=opts.fill_holes,
            keep=opts.keep,
            min_area=max(opts.min_area, opts.min_area_share * max(shape.area, 0.0)),
        )
        mesh = chosen.triangulate()
        t2 = time.perf_counter()
        evals, _ = eigenpairs(mesh, opts.operators)
        t3 = time.perf_counter()
        ops = {
            "k": opts.operators,
            "boundary": "neumann",
            "mass": "lumped",
            "mesh_vertices": len(mesh.vertices),
            "mesh_triangles": len(mesh.triangles),
            "eigenvalues": [float(v) for v in evals],
            "pieces": opts.pieces(),
            "timings": {"mesh": t2 - t1, "eigenpairs": t3 - t2},
        }
        if not opts.timings:
            ops["timings"] = {"mesh": 0.0, "eigenpairs": 0.0}
        doc = shape.to_dict(timings=opts.timings)
        doc["operators"] = ops
        text = json.dumps(doc, allow_nan=False)
        row.update(_operator_fields(ops))
    else:
        text = shape.to_json(timings=opts.timings)
    return row, text


def _shape_fields(alpha, step, area, contours, strokes) -> dict[str, Any]:
    kinds = [c.kind if hasattr(c, "kind") else c["kind"] for c in contours]
    return {
        "samples": int(sum(len(s) for s in strokes)),
        "alpha": _num(alpha),
        "step": _num(step),
        "area": _num(area),
        "n_contours": len(kinds),
        "n_exterior": kinds.count("exterior"),
        "n_interior": kinds.count("interior"),
    }


def _timing_fields(timings: dict[str, Any]) -> dict[str, Any]:
    out = {f"t_{k}": _num(v) for k, v in timings.items() if k != "total"}
    total = timings.get("total")
    if total is None:
        total = sum(v for v in timings.values() if v is not None)
    out["t_total"] = _num(total)
    return out


def without_timings(row: dict[str, Any]) -> dict[str, Any]:
    """``row`` with its measured times (``t_*``, ``wall_time``) blanked (``None``)."""
    return {k: None if k.startswith("t_") or k == "wall_time" else v for k, v in row.items()}


def _operator_fields(ops: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {
        "mesh_vertices": ops.get("mesh_vertices"),
        "mesh_triangles": ops.get("mesh_triangles"),
    }
    for i, v in enumerate(ops.get("eigenvalues", [])):
        out[f"eig_{i}"] = v
    t = ops.get("timings", {})
    out["t_mesh"] = t.get("mesh")
    out["t_eigenpairs"] = t.get("eigenpairs")
    return out


def _num(v: Any) -> float | None:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _run_file(task: _Task, opts: _Options) -> dict[str, Any]:
    """One sketch in a local worker: compute and write its JSON; never raises (except
    ``KeyboardInterrupt``), a failure is an error row."""
    t0 = time.perf_counter()
    try:
        row, text = _compute(task.path, task, opts)
        t1 = time.perf_counter()
        _write_atomic(task.out, text)
        row["t_write"] = time.perf_counter() - t1
    except Exception as e:
        return _error_row(task, _error_message(e, task.path, task.rel), time.perf_counter() - t0)
    row["wall_time"] = time.perf_counter() - t0
    row["cached"] = False
    return row


def _run_bytes(task: _Task, data: bytes, opts: _Options) -> tuple[dict[str, Any], str | None]:
    """One sketch on a Dask worker, from the file's bytes: the row and the JSON text (None
    for an error row). The caller writes the file."""
    t0 = time.perf_counter()
    name = os.path.basename(task.rel)
    try:
        with tempfile.TemporaryDirectory(prefix="alphacontours-") as d:
            path = os.path.join(d, name)
            with open(path, "wb") as f:
                f.write(data)
            try:
                row, text = _compute(path, task, opts)
            except Exception as e:
                return _error_row(
                    task, _error_message(e, path, task.rel), time.perf_counter() - t0
                ), None
    except Exception as e:  # the temporary file
        return _error_row(task, _error_message(e, "", task.rel), time.perf_counter() - t0), None
    row["wall_time"] = time.perf_counter() - t0
    row["cached"] = False
    return row, text


#: ``prctl`` option: the signal a process gets when its parent dies (Linux).
_PR_SET_PDEATHSIG = 1
#: How often a worker checks that its parent is alive where ``prctl`` is not available.
_PARENT_POLL_SECONDS = 1.0


def _exit_with_parent(parent_pid: int | None) -> None:
    """Make this worker process end when the batch process dies (``kill -9``, a crash):
    on Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)``, elsewhere a daemon thread that polls
    the parent process id. Without this, the workers of a killed batch would wait forever
    on their task pipe (they hold its write end themselves)."""
    if parent_pid is None:
        return
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0:
                if os.getppid() != parent_pid:  # the parent died before prctl
                    os._exit(1)
                return
        except (OSError, AttributeError):
            pass

    def watch() -> None:
        while True:
            time.sleep(_PARENT_POLL_SECONDS)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="alphacontours-parent-watch", daemon=True).start()


def _worker_init(parent_pid: int | None = None) -> None:
    # Ctrl-C goes to the whole process group: the parent decides what stops. The worker
    # started with SIGINT blocked (see _sigint_deferred): ignored from now on, unblocked.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    _exit_with_parent(parent_pid)
