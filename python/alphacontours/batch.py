"""Batch processing: the sketch shape of every sketch in a folder.

::

    import alphacontours as ac

    result = ac.batch("drawings/", "shapes/", jobs=2)             # local processes
    result = ac.batch("drawings/", "shapes/", scheduler="tcp://10.0.0.5:8786")  # Dask
    for row in result:                                            # one dict per sketch
        print(row["file"], row["status"], row["area"], row["error"])

For every sketch file under ``input_dir`` (recursively) :func:`batch` writes
``out_dir/<same sub-folder>/<stem>.json``, the contract JSON document of
:meth:`SketchShape.to_json` (with ``operators=k`` one extra key ``"operators"``: mesh size
and the first ``k`` Neumann Laplacian eigenvalues), and a summary table
``out_dir/summary.csv`` (plus ``summary.parquet`` when pyarrow is installed) with one row
per sketch: see :data:`BASE_COLUMNS`.

File names
    Sketches are the files matching ``pattern`` (default: every format :func:`load` reads,
    ``*.svg *.scap *.m *.json *.npz``, without the original code's ``*_contours.m`` /
    ``*_segments.m`` outputs). Hidden files and folders and ``out_dir`` itself are
    skipped. When two sketches of one folder share a stem (``Koala.svg``, ``Koala.scap``)
    their outputs are ``Koala__svg.json`` and ``Koala__scap.json``; any remaining clash
    (names differing only in case) gets a ``__2``, ``__3`` ... suffix.
Errors
    A sketch that fails (unreadable file, bad content, a stage error, anything) gets a row
    with ``status == "error"`` and a one-line ``error`` message, and no JSON; the others
    carry on.
Resuming
    A sketch whose JSON exists and is newer than the sketch file is skipped and keeps its
    row (``cached == True``), unless it was computed with other options (alpha, step,
    gap rule, ball distance, operators) or ``force=True``, or the JSON is no longer the
    file the journal recorded (its size and SHA-256 are in the journal: a truncated,
    edited or replaced output is computed again). The rows of finished sketches
    are appended as they arrive to ``out_dir/.alphacontours-batch.jsonl``, so resuming
    works after a crash or a kill too. Sketches that failed are retried. JSON files are
    written atomically (temporary file + rename): an interrupted write never leaves a
    truncated document behind.
Interruption
    Ctrl-C (``KeyboardInterrupt``) stops submitting work, lets the running sketches finish
    (a second Ctrl-C stops them too), writes the summary of what is done and returns a
    :class:`BatchResult` with ``interrupted == True``.
Parallelism
    ``jobs`` worker processes (``concurrent.futures.ProcessPoolExecutor``, ``spawn`` start
    method; default: the number of CPUs this process may use); each handles one sketch at
    a time, largest files first. ``jobs=1`` runs in this process. A worker process that
    dies (a crash, the out-of-memory killer) breaks the pool: it is restarted and the
    sketches that were running are retried one at a time, so the culprit ends up as an
    error row. With ``scheduler`` the sketches run on a Dask cluster instead
    (``dask.distributed.Client(scheduler)``; install ``alphacontours[dask]``): the
    sketch files are read here and sent to the workers, which return the JSON text, so the
    workers need alphacontours but no access to the folders. Outputs are the same either
    way (up to the timings, and Laplacian eigenvalues up to round-off). With
    ``timings=False`` / ``--no-timings`` two runs write byte-identical files.

Scripts that call :func:`batch` with ``jobs > 1`` must guard their entry point with
``if __name__ == "__main__":`` (the ``spawn`` start method imports the main module).
"""

from __future__ import annotations

import fnmatch
import hashlib
import json
import math
import multiprocessing
import operator
import os
import signal
import sys
import threading
import time
import uuid
from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path
from typing import Any, Callable

from ._checks import check_positive
from ._typing import PathLike
from .batch_summary import BASE_COLUMNS, STAGES, SUMMARY_CSV, SUMMARY_PARQUET
from .batch_summary import columns as _summary_columns
from .batch_summary import have_pyarrow as _have_pyarrow
from .batch_summary import write_atomic as _write_atomic
from .batch_summary import write_summary as _write_summary
from .batch_worker import (
    _error_message,
    _error_row,
    _one_line,
    _operator_fields,
    _Options,
    _run_bytes,
    _run_file,
    _shape_fields,
    _Task,
    _timing_fields,
    _worker_init,
    without_timings,
)
from .errors import SketchError

__all__ = [
    "BASE_COLUMNS",
    "DEFAULT_PATTERNS",
    "STAGES",
    "SUMMARY_CSV",
    "SUMMARY_PARQUET",
    "BatchResult",
    "batch",
]

#: Default ``pattern``: every format :func:`alphacontours.load` reads.
DEFAULT_PATTERNS = ("*.svg", "*.scap", "*.m", "*.json", "*.npz")
#: Files the default patterns leave out: outputs of the original code, not sketches.
EXCLUDED_SUFFIXES = ("_contours.m", "_segments.m")
#: The resume journal (in ``out_dir``); the summary files: :mod:`.batch_summary`.
JOURNAL = ".alphacontours-batch.jsonl"
SUMMARY_FORMATS = ("auto", "csv", "parquet")
#: How long to wait for the Dask scheduler to answer.
DASK_CONNECT_TIMEOUT = "20s"


class BatchResult(list):
    """The summary rows of a batch (a ``list`` of dicts, one per sketch, in file order).

    Attributes
    ----------
    out_dir : pathlib.Path
    columns : list of str
        The summary columns, in order.
    summary_paths : list of pathlib.Path
        ``summary.csv`` and, when written, ``summary.parquet``.
    interrupted : bool
        Ctrl-C stopped the batch; the rows are those finished.
    n_pending : int
        Sketches not processed because of the interruption.
    elapsed : float
        Wall time of the batch, seconds.
    """

    def __init__(
        self,
        rows: Iterable[dict[str, Any]],
        *,
        out_dir: Path,
        columns: list[str],
        summary_paths: list[Path],
        interrupted: bool,
        n_pending: int,
        elapsed: float,
    ) -> None:
        super().__init__(rows)
        self.out_dir = out_dir
        self.columns = columns
        self.summary_paths = summary_paths
        self.interrupted = interrupted
        self.n_pending = n_pending
        self.elapsed = elapsed

    @property
    def n_ok(self) -> int:
        """Rows with status ``"ok"`` (computed now or cached)."""
        return sum(r["status"] == "ok" for r in self)

    @property
    def n_error(self) -> int:
        """Rows with status ``"error"``."""
        return sum(r["status"] == "error" for r in self)

    @property
    def n_cached(self) -> int:
        """Rows taken over from an earlier run."""
        return sum(bool(r.get("cached")) for r in self)

    @property
    def errors(self) -> list[dict[str, Any]]:
        """The error rows."""
        return [r for r in self if r["status"] == "error"]

    def __repr__(self) -> str:
        extra = f", interrupted, {self.n_pending} pending" if self.interrupted else ""
        return (
            f"BatchResult({len(self)} sketches: {self.n_ok} ok ({self.n_cached} cached), "
            f"{self.n_error} errors{extra}; {self.elapsed:.3g} s)"
        )


# -- discovery, names, resuming ------------------------------------------------------------


def _matches(rel: str, name: str, patterns: Sequence[str], default: bool) -> bool:
    low_name, low_rel = name.lower(), rel.lower()
    if default and low_name.endswith(EXCLUDED_SUFFIXES):
        return False
    for p in patterns:
        p = p.lower()
        target = low_rel if "/" in p else low_name
        if fnmatch.fnmatchcase(target, p):
            return True
    return False


def _discover(input_dir: Path, out_dir: Path, patterns: Sequence[str], default: bool) -> list[str]:
    out_real = os.path.realpath(out_dir)
    found = []
    for root, dirs, files in os.walk(input_dir):
        dirs[:] = sorted(
            d
            for d in dirs
            if not d.startswith(".") and os.path.realpath(os.path.join(root, d)) != out_real
        )
        for name in files:
            if name.startswith("."):
                continue
            rel = Path(os.path.relpath(os.path.join(root, name), input_dir)).as_posix()
            if _matches(rel, name, patterns, default):
                found.append(rel)
    return sorted(found)


def _output_names(rels: Sequence[str]) -> list[str]:
    """Output path (relative, posix) of each input: ``<dir>/<stem>.json``, or
    ``<dir>/<stem>__<ext>.json`` when several inputs of one folder share a stem, made
    unique (case-insensitively) with ``__2``, ``__3``, ..."""
    paths = [Path(r) for r in rels]
    count: dict[tuple[str, str], int] = {}
    for p in paths:
        key = (p.parent.as_posix().lower(), p.stem.lower())
        count[key] = count.get(key, 0) + 1
    taken: set[str] = set()
    names = []
    for p in paths:
        stem = p.stem
        if count[(p.parent.as_posix().lower(), stem.lower())] > 1:
            ext = p.suffix.lstrip(".").lower()
            stem = f"{stem}__{ext}" if ext else stem
        cand, n = (p.parent / f"{stem}.json").as_posix(), 1
        while cand.lower() in taken:
            n += 1
            cand = (p.parent / f"{stem}__{n}.json").as_posix()
        taken.add(cand.lower())
        names.append(cand)
    return names


def _read_journal(path: Path) -> dict[str, dict[str, Any]]:
    entries: dict[str, dict[str, Any]] = {}
    try:
        with open(path, "rb") as f:  # bytes: a damaged line must not spoil the others
            for line in f:
                try:
                    e = json.loads(line.decode("utf-8"))
                    if isinstance(e, dict) and isinstance(e["row"], dict):
                        entries[e["row"]["file"]] = e
                except (ValueError, KeyError, TypeError):
                    continue  # a line cut short by a kill, or not UTF-8 / JSON at all
    except OSError:
        pass
    return entries


def _file_digest(path: str) -> dict[str, Any] | None:
    """``{"size": bytes, "sha256": hex}`` of a file, None when it cannot be read."""
    h = hashlib.sha256()
    size = 0
    try:
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
                size += len(chunk)
    except OSError:
        return None
    return {"size": size, "sha256": h.hexdigest()}


def _output_intact(path: str, digest: Any) -> bool:
    """The output at ``path`` is the file the journal recorded (same size, then the same
    SHA-256): not truncated, edited or replaced since."""
    if not isinstance(digest, dict):
        return False
    try:
        if os.stat(path).st_size != digest.get("size"):
            return False
    except OSError:
        return False
    now = _file_digest(path)
    return now is not None and now["sha256"] == digest.get("sha256")


def _newer(out: str, inp: str) -> bool:
    try:
        return os.stat(out).st_mtime_ns > os.stat(inp).st_mtime_ns
    except OSError:
        return False


def _row_from_json(task: _Task, opts: _Options) -> dict[str, Any] | None:
    """The row of an existing output without a journal entry (written by an earlier
    version, or the journal was deleted); None if the JSON is unreadable or lacks the
    operators asked for."""
    try:
        with open(task.out, encoding="utf-8") as f:
            d = json.load(f)
        ops = d.get("operators")
        if opts.operators and (
            not ops
            or ops.get("k") != opts.operators
            or ops.get("pieces", _Options().pieces()) != opts.pieces()
        ):
            return None
        row = {
            "file": task.rel,
            "output": task.out_rel,
            "status": "ok",
            "error": None,
            "strokes": None,
            "raw_samples": None,
            **_shape_fields(d["alpha"], d["step"], d["area"], d["contours"], d["strokes"]),
            "n_gap_segments": len(d["gap_segments"]),
            **_timing_fields(d["timings"]),
        }
        if opts.operators:
            row.update(_operator_fields(ops))
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    try:  # the raw counts are not in the JSON; reading the sketch is cheap
        from .io import load

        sk = load(task.path)
        row["strokes"], row["raw_samples"] = sk.n_strokes, sk.n_samples
    except Exception:
        pass
    row["cached"] = True
    return row


# -- progress --------------------------------------------------------------------------------


class _Progress:
    """The batch's tqdm bar on stderr (sketches done, errors as a postfix); drawn only
    when asked for and :func:`alphacontours._progress.bars_enabled` (not ``-q``, stderr
    a terminal)."""

    def __init__(self, total: int, initial: int, enabled: bool) -> None:
        from ._progress import bars_enabled

        self.errors = 0
        self.bar = None
        if not (enabled and bars_enabled()):
            return
        from tqdm.auto import tqdm

        self.bar = tqdm(
            total=total, initial=initial, unit="sketch", desc="alphacontours batch",
            file=sys.stderr, dynamic_ncols=True, smoothing=0.05,
        )  # fmt: skip

    def update(self, row: dict[str, Any]) -> None:
        self.errors += row.get("status") == "error"
        if self.bar is not None:
            if self.errors:
                self.bar.set_postfix(errors=self.errors, refresh=False)
            self.bar.update(1)

    def write(self, message: str) -> None:
        if self.bar is not None:
            self.bar.write(message, file=sys.stderr)
        else:
            print(message, file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


# -- runners -------------------------------------------------------------------------------


class _Interrupted(Exception):
    pass


OnRow = Callable[[dict[str, Any]], None]


def _run_inline(tasks: Sequence[_Task], opts: _Options, on_row: OnRow) -> None:
    for t in tasks:
        try:
            row = _run_file(t, opts)
        except KeyboardInterrupt:
            raise _Interrupted from None
        on_row(row)


def _terminate(ex: ProcessPoolExecutor) -> None:
    procs = getattr(ex, "_processes", None) or {}
    for p in list(procs.values()):
        try:
            p.terminate()
        except Exception:
            pass


def _sigint_handler() -> Any:
    """The current SIGINT handler, to give to :func:`_restore_sigint`."""
    return signal.getsignal(signal.SIGINT)


def _ignore_sigint() -> None:
    """SIGINT ignored from here on (in the main thread; elsewhere nothing to do)."""
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except (ValueError, OSError):  # not the main thread
        pass


def _restore_sigint(handler: Any) -> None:
    """SIGINT handled by ``handler`` again (from :func:`_sigint_handler`; ``None``, a
    handler not installed from Python, is left as it is)."""
    if handler is None:
        return
    try:
        signal.signal(signal.SIGINT, handler)
    except (ValueError, OSError):  # not the main thread
        pass


@contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored for a moment: worker processes spawned now start with SIGINT ignored
    (an ignored signal stays ignored across exec, and Python then installs no
    KeyboardInterrupt handler), so a Ctrl-C cannot kill them half-way through their
    start-up; the parent decides what stops."""
    handler = _sigint_handler()
    _ignore_sigint()
    try:
        yield
    finally:
        _restore_sigint(handler)


@contextmanager
def _sigint_deferred() -> Iterator[None]:
    """SIGINT held back for a moment (blocked in this thread, recorded if it arrives
    through another one) and delivered at the end: worker processes spawned now inherit
    the blocked signal, so a Ctrl-C cannot kill them half-way through their start-up
    (their initializer ignores SIGINT, then unblocks it), and the Ctrl-C itself is not
    lost: it raises KeyboardInterrupt here once the worker is started."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    hit: list[int] = []
    try:
        old = signal.signal(signal.SIGINT, lambda signum, frame: hit.append(signum))
    except (ValueError, OSError):
        yield
        return
    masked = hasattr(signal, "pthread_sigmask")
    if masked:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        if masked:  # a pending SIGINT is delivered now, to the recording handler
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        signal.signal(signal.SIGINT, old)
        if hit and old is signal.default_int_handler:
            raise KeyboardInterrupt
        if hit and callable(old):
            old(signal.SIGINT, None)


def _run_pool(
    tasks: Sequence[_Task],
    opts: _Options,
    jobs: int,
    on_row: OnRow,
    progress: _Progress,
    worker: Callable[[_Task, _Options], dict[str, Any]] = _run_file,
) -> None:
    ctx = multiprocessing.get_context("spawn")

    def new_pool() -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=jobs, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),)
        )

    def submit(t: _Task) -> None:
        with _sigint_deferred():
            inflight[ex.submit(worker, t, opts)] = t

    pending = deque(tasks)
    solo: deque[_Task] = deque()  # suspects of a broken pool, run one at a time
    tried_solo: set[int] = set()
    inflight: dict[Any, _Task] = {}
    interrupted = False
    ex = new_pool()
    try:
        while pending or solo or inflight:
            try:
                if not interrupted:
                    if solo:
                        if not inflight:
                            t = solo.popleft()
                            tried_solo.add(t.index)
                            submit(t)
                    else:
                        while pending and len(inflight) < 2 * jobs:
                            submit(pending.popleft())
                if not inflight:
                    break
                done, _ = wait(list(inflight), return_when=FIRST_COMPLETED)
                broken = []
                for f in done:
                    t = inflight.pop(f)
                    try:
                        row = f.result()
                    except BrokenProcessPool:
                        broken.append((f, t))
                        continue
                    except Exception as e:  # e.g. a task that could not be sent
                        row = _error_row(t, _error_message(e, t.path, t.rel))
                    on_row(row)
                if not broken:
                    continue
                # a worker died: every other running task fails too; the pool is replaced
                # and the tasks that were running are retried one at a time
                wait(list(inflight))
                broken += list(inflight.items())
                inflight.clear()
                for f, t in broken:
                    try:
                        row = f.result()
                    except BrokenProcessPool:
                        if t.index in tried_solo:
                            on_row(_error_row(t, "worker process died (crash or out of memory)"))
                        else:
                            solo.append(t)
                        continue
                    except Exception as e:
                        row = _error_row(t, _error_message(e, t.path, t.rel))
                    on_row(row)
                ex.shutdown(wait=False, cancel_futures=True)
                ex = new_pool()
            except KeyboardInterrupt:
                if interrupted:  # the second Ctrl-C: stop the running sketches too
                    raise _Interrupted from None
                interrupted = True
                pending.clear()
                solo.clear()
                for f in list(inflight):
                    if f.cancel():  # not started yet
                        del inflight[f]
                if inflight:
                    progress.write(
                        f"alphacontours batch: interrupted; waiting for {len(inflight)} running "
                        "sketches (Ctrl-C again to stop them)"
                    )
        if interrupted:
            raise _Interrupted
    finally:
        # Always a complete shutdown (the executor's thread joined): nothing is left for
        # the interpreter's exit to wait on, where a Ctrl-C would print a traceback. A
        # Ctrl-C now cannot cut it short either (the summary still has to be written).
        with _sigint_ignored():
            if interrupted:
                _terminate(ex)
            ex.shutdown(wait=True, cancel_futures=True)


def _dask_client(scheduler: Any) -> tuple[Any, bool]:
    _dask_client_available()
    from distributed import Client

    if isinstance(scheduler, Client):
        return scheduler, False
    try:
        return Client(scheduler, timeout=DASK_CONNECT_TIMEOUT, set_as_default=False), True
    except (OSError, TimeoutError, ValueError) as e:
        raise SketchError(
            f"cannot connect to the Dask scheduler at {scheduler!r}: {_one_line(e)}"
        ) from None


def _run_dask(
    tasks: Sequence[_Task], opts: _Options, scheduler: Any, on_row: OnRow, progress: _Progress
) -> None:
    from distributed import as_completed

    client, own = _dask_client(scheduler)
    run_id = uuid.uuid4().hex[:8]
    pending = deque(tasks)
    inflight: dict[Any, _Task] = {}
    try:
        threads = sum(client.nthreads().values()) or 1
        ac = as_completed(loop=client.loop)

        def submit() -> None:
            # a bounded number of tasks on the cluster: the file bytes travel with them
            while pending and len(inflight) < 2 * threads:
                t = pending.popleft()
                t0 = time.perf_counter()
                try:
                    data = Path(t.path).read_bytes()
                except OSError as e:
                    msg = _error_message(e, t.path, t.rel)
                    on_row(_error_row(t, msg, time.perf_counter() - t0))
                    continue
                f = client.submit(
                    _run_bytes, t, data, opts, key=f"alphacontours-{run_id}-{t.index}", pure=False
                )
                inflight[f] = t
                ac.add(f)

        submit()
        while inflight:
            f = next(ac)
            t = inflight.pop(f)
            try:
                row, text = f.result()
                if text is not None:
                    t1 = time.perf_counter()
                    _write_atomic(t.out, text)
                    row["t_write"] = time.perf_counter() - t1
                    row["wall_time"] = (row.get("wall_time") or 0.0) + row["t_write"]
            except Exception as e:  # the worker died, the task could not be sent, ...
                row = _error_row(t, _error_message(e, t.path, t.rel))
            f.release()
            on_row(row)
            submit()
    except KeyboardInterrupt:
        # the running tasks are cancelled (a cluster is shared: no waiting for them)
        try:
            client.cancel(list(inflight))
        except Exception:
            pass
        raise _Interrupted from None
    finally:
        if own:
            client.close()


# -- summary -------------------------------------------------------------------------------


def _default_jobs() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


# -- the entry point -------------------------------------------------------------------------


def _min_area_fields(value: float | str) -> dict[str, float]:
    """``min_area`` (sketch units squared) or ``"P%"`` as the two option fields."""
    text = str(value).strip()
    share = text.endswith("%")
    try:
        v = float(text[:-1] if share else text)
    except ValueError:
        v = float("nan")
    if not (math.isfinite(v) and v >= 0 and (not share or v <= 100)):
        raise SketchError(f"min_area: expected a number >= 0 or a percentage, got {value!r}")
    return {"min_area": 0.0, "min_area_share": v / 100} if share else {"min_area": v}


def batch(
    input_dir: PathLike,
    out_dir: PathLike,
    jobs: int | None = None,
    scheduler: Any = None,
    *,
    alpha: float | str | None = None,
    step: float | None = None,
    operators: int = 0,
    fill_holes: bool = False,
    keep: str = "all",
    min_area: float | str = 0.0,
    pattern: str | Sequence[str] | None = None,
    gap_rule: str = "paper",
    ball_distance: str = "segments",
    connectivity: str = "paper",
    summary_format: str = "auto",
    force: bool = False,
    progress: bool = False,
    preprocess: str = "paper",
    timings: bool = True,
) -> BatchResult:
    """The sketch shape of every sketch under ``input_dir``, written to ``out_dir``.

    Parameters
    ----------
    input_dir : str or os.PathLike
        Folder searched recursively for sketch files.
    out_dir : str or os.PathLike
        Output folder (created): one JSON per sketch mirroring the input folders, and
        ``summary.csv`` (+ ``summary.parquet``). May lie inside ``input_dir`` (it is not
        searched), must not be ``input_dir`` itself.
    jobs : int, optional
        Worker processes (default: the CPUs available); ``1`` runs in this process.
        Ignored with ``scheduler``.
    scheduler : str or distributed.Client or cluster, optional
        Run on Dask: a scheduler address (``"tcp://host:8786"``), a ``Client``, or a
        cluster object (``LocalCluster``). Needs ``dask[distributed]``.
    alpha, step, gap_rule, ball_distance, connectivity
        As in :func:`alphacontours.alpha_contours` (default: automatic alpha, step 0.5 %
        of the bounding-box diagonal).
    operators : int
        ``k > 0``: also mesh the shape and compute its first ``k`` Neumann Laplacian
        eigenvalues (:func:`alphacontours.eigenpairs`); written to the JSON under
        ``"operators"`` and to the summary (``mesh_vertices``, ``mesh_triangles``,
        ``eig_0`` ... ``eig_{k-1}``).
    fill_holes, keep, min_area
        The pieces the operators work on (:func:`alphacontours.pieces.select_pieces`);
        ``min_area`` may be a string ``"P%"``, a share of each shape's area.
    pattern : str or list of str, optional
        Glob(s) selecting the sketch files, matched case-insensitively against the file
        name, or against the path relative to ``input_dir`` when the pattern contains a
        ``/``. Default :data:`DEFAULT_PATTERNS`.
    summary_format : {"auto", "csv", "parquet"}
        ``summary.csv`` is always written; ``"auto"`` adds ``summary.parquet`` when
        pyarrow is installed, ``"parquet"`` requires it.
    force : bool
        Recompute every sketch, even those with an up-to-date JSON.
    progress : bool
        Show a tqdm progress bar on stderr (only when stderr is a terminal and the
        verbosity is not quiet, see :mod:`alphacontours._progress`).
    preprocess : {"paper", "original", "none"}
        The stroke preprocessing: ``preprocessing="paper"`` / ``"original"`` of
        :func:`alphacontours.alpha_contours`, or ``"none"`` (``preprocess=False``: the
        strokes are already preprocessed curves).
    timings : bool
        ``False``: no measured times anywhere, so that the outputs of two runs are
        byte-identical: each JSON has ``"timings": {"total": 0.0}`` (and the operators'
        ``{"mesh": 0.0, "eigenpairs": 0.0}``), the summary's ``t_*`` and ``wall_time``
        cells are empty. Part of the options a cached output must match.

    Returns
    -------
    BatchResult
        The summary rows (a list of dicts, in file order); ``status`` is ``"ok"`` or
        ``"error"`` (with the message in ``error``).

    Raises
    ------
    SketchError
        Bad arguments, a missing input folder, no sketch files, an unwritable output
        folder, Dask or pyarrow missing when asked for, an unreachable scheduler.
    """
    t_start = time.perf_counter()
    inp = Path(os.fspath(input_dir))
    out = Path(os.fspath(out_dir))
    if not inp.is_dir():
        raise SketchError(f"{inp}: {'not a folder' if inp.exists() else 'no such folder'}")
    if os.path.realpath(inp) == os.path.realpath(out):
        raise SketchError(f"{out}: the output folder must differ from the input folder")
    if alpha is None or (isinstance(alpha, str) and alpha == "auto"):
        alpha_v = None
    else:
        alpha_v = check_positive("alpha", alpha)
    opts = _Options(
        alpha=alpha_v,
        step=None if step is None else check_positive("step", step),
        gap_rule=str(gap_rule),
        ball_distance=str(ball_distance),
        connectivity=str(connectivity),
        operators=_check_count("operators", operators, minimum=0),
        preprocess=str(preprocess),
        fill_holes=bool(fill_holes),
        keep=str(keep),
        **_min_area_fields(min_area),
        timings=bool(timings),
    )
    if opts.preprocess not in ("paper", "original", "none"):
        raise SketchError(
            f"preprocess: expected 'paper', 'original' or 'none', got {preprocess!r}"
        )
    if opts.keep not in ("all", "largest"):
        raise SketchError(f"keep: expected 'all' or 'largest', got {keep!r}")
    if opts.gap_rule not in ("paper", "original"):
        raise SketchError(f"gap_rule: expected 'paper' or 'original', got {gap_rule!r}")
    if opts.connectivity not in ("paper", "original"):
        raise SketchError(
            f"connectivity: expected 'paper' or 'original', got {connectivity!r}"
        )
    if opts.ball_distance not in ("segments", "vertices"):
        raise SketchError(
            f"ball_distance: expected 'segments' or 'vertices', got {ball_distance!r}"
        )
    if jobs is not None:
        jobs = _check_count("jobs", jobs, minimum=1)
    if summary_format not in SUMMARY_FORMATS:
        raise SketchError(
            f"summary_format: expected one of {SUMMARY_FORMATS}, got {summary_format!r}"
        )
    parquet = summary_format != "csv" and _have_pyarrow()
    if summary_format == "parquet" and not parquet:
        raise SketchError("summary format parquet needs pyarrow: pip install pyarrow")
    if scheduler is not None:
        _dask_client_available()

    default_patterns = pattern is None
    patterns = list(DEFAULT_PATTERNS) if pattern is None else (
        [pattern] if isinstance(pattern, str) else list(pattern)
    )  # fmt: skip
    if not patterns or not all(isinstance(p, str) and p for p in patterns):
        raise SketchError(f"pattern: expected one or more glob strings, got {pattern!r}")
    rels = _discover(inp, out, patterns, default_patterns)
    if not rels:
        raise SketchError(f"{inp}: no sketch files matching {' '.join(patterns)}")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SketchError(f"{out}: cannot create the output folder: {e.strerror or e}") from None
    if not os.access(out, os.W_OK):
        raise SketchError(f"{out}: the output folder is not writable")

    outs = _output_names(rels)
    in_real = {os.path.realpath(inp / r) for r in rels}
    tasks = []
    for i, (r, o) in enumerate(zip(rels, outs)):
        p, q = inp / r, out / o
        if os.path.realpath(q) in in_real:
            raise SketchError(f"{q}: the output would overwrite an input sketch")
        try:
            size = p.stat().st_size
        except OSError:
            size = 0
        tasks.append(_Task(i, str(p), r, str(q), o, size))

    # resume
    journal_path = out / JOURNAL
    journal = {} if force else _read_journal(journal_path)
    signature = asdict(opts)
    if signature["connectivity"] == "paper":
        del signature["connectivity"]  # journals written before the option stay valid
    if opts.timings:  # the journals of earlier versions (always timed) stay valid
        del signature["timings"]
    rows: dict[int, dict[str, Any]] = {}
    todo: list[_Task] = []
    digests: dict[str, Any] = {}  # journal: size and SHA-256 of each output written
    for t in tasks:
        row = None
        if not force and _newer(t.out, t.path):
            e = journal.get(t.rel)
            if e is not None:
                # a journal row is trusted only while its output is the file it describes
                if (
                    e.get("options") == signature
                    and e["row"].get("output") == t.out_rel
                    and _output_intact(t.out, e.get("output_digest"))
                ):
                    row = dict(e["row"], cached=True)
                    digests[t.rel] = e["output_digest"]
            else:  # no journal entry: the JSON itself must be complete
                row = _row_from_json(t, opts)
                if row is not None:
                    digests[t.rel] = _file_digest(t.out)
        if row is None:
            todo.append(t)
        else:
            rows[t.index] = row if opts.timings else without_timings(row)
    todo.sort(key=lambda t: (-t.size, t.index))  # largest first: better load balance

    bar = _Progress(len(tasks), len(rows), progress)
    try:
        jf = open(journal_path, "a", encoding="utf-8")
    except OSError as e:
        bar.close()
        raise SketchError(f"{journal_path}: cannot write: {e.strerror or e}") from None
    index_of = {t.rel: t.index for t in tasks}
    out_of = {t.rel: t.out for t in tasks}

    def journal_line(row: dict[str, Any]) -> str:
        entry = {"options": signature, "row": row, "output_digest": digests.get(row["file"])}
        return json.dumps(entry, allow_nan=False) + "\n"

    def on_row(row: dict[str, Any]) -> None:
        if not opts.timings:
            row = without_timings(row)
        rows[index_of[row["file"]]] = row
        if row["status"] == "ok":
            digests[row["file"]] = _file_digest(out_of[row["file"]])
            jf.write(journal_line(row))
            jf.flush()
        bar.update(row)

    interrupted = False
    handler = _sigint_handler()
    try:
        try:
            if not todo:
                pass
            elif scheduler is not None:
                _run_dask(todo, opts, scheduler, on_row, bar)
            else:
                n = min(jobs or _default_jobs(), len(todo))
                if n == 1:
                    _run_inline(todo, opts, on_row)
                else:
                    _run_pool(todo, opts, n, on_row, bar)
        except (_Interrupted, KeyboardInterrupt):
            interrupted = True
        finally:
            # From the runner's end to the summary a Ctrl-C must not lose what was done:
            # SIGINT is ignored first thing (closing the progress bar and the journal and
            # ordering the rows used to run before, where a second Ctrl-C right after the
            # batch stopped raised out of here with no summary written).
            _ignore_sigint()
            jf.close()
            bar.close()
        ordered = [rows[i] for i in sorted(rows)]
        columns = _summary_columns(ordered, opts.operators)
        paths = _write_summary(out, ordered, columns, parquet)
        if not interrupted:  # compact the journal: the current ok rows only
            lines = [journal_line(r) for r in ordered if r["status"] == "ok"]
            _write_atomic(str(journal_path), "".join(lines))
    finally:
        _restore_sigint(handler)
    return BatchResult(
        ordered,
        out_dir=out,
        columns=columns,
        summary_paths=paths,
        interrupted=interrupted,
        n_pending=len(tasks) - len(ordered),
        elapsed=time.perf_counter() - t_start,
    )


def _dask_client_available() -> None:
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise SketchError(
            "--scheduler / scheduler=: Dask is not installed; "
            "pip install 'alphacontours[dask]' (dask[distributed])"
        ) from None


def _check_count(name: str, value: Any, *, minimum: int) -> int:
    try:
        if isinstance(value, bool):
            raise TypeError
        v = operator.index(value)
    except TypeError:
        raise SketchError(f"{name}: expected an integer >= {minimum}, got {value!r}") from None
    if v < minimum:
        raise SketchError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return int(v)
