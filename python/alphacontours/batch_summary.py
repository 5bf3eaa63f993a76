"""The summary table of :func:`alphacontours.batch.batch`: its columns, the CSV and
Parquet writers, and the atomic text writer the batch uses for every output."""

from __future__ import annotations

import csv
import io
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import _core

#: Summary file names (in ``out_dir``).
SUMMARY_CSV = "summary.csv"
SUMMARY_PARQUET = "summary.parquet"

#: Summary columns before the timings: ``file`` and ``output`` are paths relative to
#: ``input_dir`` / ``out_dir``; ``strokes`` / ``raw_samples`` count the file's strokes and
#: samples, ``samples`` the preprocessed samples the shape was built on.
BASE_COLUMNS = (
    "file",
    "output",
    "status",
    "error",
    "strokes",
    "raw_samples",
    "samples",
    "alpha",
    "step",
    "area",
    "n_contours",
    "n_exterior",
    "n_interior",
    "n_gap_segments",
)
#: Pipeline stages in their order (``shape.timings``); columns ``t_<stage>``, seconds.
#: ``t_load`` is the file reading, ``t_total`` the pipeline total, ``t_mesh`` /
#: ``t_eigenpairs`` the operators, ``t_write`` the JSON writing and ``wall_time``
#: everything for that sketch.
STAGES: tuple[str, ...] = _core.STAGES



def write_atomic(path: str, text: str, encoding: str = "utf-8") -> None:
    d = os.path.dirname(path)
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=".part")
    try:
        with os.fdopen(fd, "w", encoding=encoding, newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def columns(rows: Sequence[dict[str, Any]], operators: int) -> list[str]:
    """The summary columns, in order, for ``rows`` (stages in pipeline order)."""
    seen_stages: list[str] = []
    for r in rows:
        for k in r:
            if k.startswith("t_") and k not in ("t_load", "t_total", "t_write", "t_mesh",
                                                "t_eigenpairs"):  # fmt: skip
                s = k[2:]
                if s not in seen_stages:
                    seen_stages.append(s)
    stages = [s for s in STAGES if s in seen_stages] + [s for s in seen_stages if s not in STAGES]
    if not stages:
        stages = list(STAGES)
    cols = list(BASE_COLUMNS)
    if operators:
        cols += ["mesh_vertices", "mesh_triangles"]
        cols += [f"eig_{i}" for i in range(operators)]
    cols += ["t_load", *(f"t_{s}" for s in stages), "t_total"]
    if operators:
        cols += ["t_mesh", "t_eigenpairs"]
    cols += ["t_write", "wall_time", "cached"]
    return cols


def csv_value(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return v


def write_summary(
    out_dir: Path, rows: Sequence[dict[str, Any]], columns: list[str], parquet: bool
) -> list[Path]:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([csv_value(r.get(c)) for c in columns])
    paths = [out_dir / SUMMARY_CSV]
    write_atomic(str(paths[0]), buf.getvalue())
    if parquet:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table({c: [r.get(c) for r in rows] for c in columns})
        p = out_dir / SUMMARY_PARQUET
        d = str(out_dir)
        fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=".part")
        os.close(fd)
        try:
            pq.write_table(table, tmp)
            os.replace(tmp, p)
        except BaseException:
            try:
                os.unlink(tmp)
            except OSError:
                pass
            raise
        paths.append(p)
    else:  # a summary.parquet of an earlier run would no longer match summary.csv
        try:
            (out_dir / SUMMARY_PARQUET).unlink()
        except OSError:
            pass
    return paths


def have_pyarrow() -> bool:
    try:
        import pyarrow
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True
