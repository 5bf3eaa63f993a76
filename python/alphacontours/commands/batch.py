"""``alphacontours batch``: the sketch shape of every sketch in a folder.

::

    alphacontours batch INPUT_DIR -o OUT_DIR [--jobs N] [--alpha auto|FLOAT] [--step FLOAT]
        [--operators K] [--pattern GLOB ...] [--scheduler ADDRESS]
        [--summary-format auto|csv|parquet] [--force] [--no-progress] [--no-timings]

One contract JSON per sketch (mirroring the folders of INPUT_DIR) and ``summary.csv``
(+ ``summary.parquet``) in OUT_DIR; see :mod:`alphacontours.batch`. Exit status: 0 when
every sketch succeeded; 3 (:data:`EXIT_SKETCHES_FAILED`) when any sketch failed, with the
summary still written (the failures are ``status = error`` rows, and listed on stderr);
2 on bad arguments (missing folder, no sketch files, Dask or pyarrow missing when asked
for, unreachable scheduler); 130 after Ctrl-C, with the partial summary written
(running the same command again resumes).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ._args import add_gap_arguments, add_preprocess_argument

#: Exit status of ``batch`` when at least one sketch failed (the summary is written).
EXIT_SKETCHES_FAILED = 3


def _count(minimum: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = minimum - 1
        if v < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}")
        return v

    return parse


def register(subparsers: Any) -> None:
    from ._args import add_piece_arguments
    from ._args import alpha_value as _alpha
    from ._args import positive_float as _positive

    p = subparsers.add_parser(
        "batch",
        help="compute the shape of every sketch in a folder (JSON per sketch + summary table)",
        description="Compute the sketch shape of every sketch file under INPUT_DIR: one JSON "
        "(the 'shape -o X.json' document) per sketch in OUT_DIR, mirroring the folders, and "
        "OUT_DIR/summary.csv (+ summary.parquet with pyarrow). Sketches whose JSON is newer "
        "than the sketch are skipped (resume); failures are rows with status 'error'. "
        f"Exit status {EXIT_SKETCHES_FAILED} when any sketch failed (the summary is "
        "written), 2 on bad arguments, 130 after Ctrl-C.",
    )
    p.add_argument("input_dir", metavar="INPUT_DIR", help="folder searched recursively")
    p.add_argument("-o", "--output", required=True, metavar="OUT_DIR", help="output folder")
    p.add_argument(
        "-j",
        "--jobs",
        type=_count(1),
        default=None,
        metavar="N",
        help="worker processes (default: the number of CPUs; 1: in this process)",
    )
    p.add_argument(
        "--alpha",
        type=_alpha,
        default=None,
        metavar="auto|FLOAT",
        help="alpha radius in sketch units (default: auto, per sketch)",
    )
    p.add_argument(
        "--step",
        type=_positive,
        default=None,
        metavar="FLOAT",
        help="absolute resampling step (default: 0.5%% of each sketch's bbox diagonal)",
    )
    add_preprocess_argument(p)
    add_gap_arguments(p)
    p.add_argument(
        "--operators",
        type=_count(1),
        default=0,
        metavar="K",
        help="also mesh each shape and compute its first K Laplacian eigenvalues",
    )
    add_piece_arguments(p)
    p.add_argument(
        "--pattern",
        action="append",
        default=None,
        metavar="GLOB",
        help="sketch files to take (repeatable; matched against the file name, or the path "
        "relative to INPUT_DIR if it contains '/'; default: *.svg *.scap *.m *.json *.npz)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask cluster (dask.distributed scheduler address, e.g. "
        "tcp://10.0.0.5:8786); needs alphacontours[dask]",
    )
    p.add_argument(
        "--summary-format",
        choices=("auto", "csv", "parquet"),
        default="auto",
        help="summary.csv is always written; auto (default) adds summary.parquet when "
        "pyarrow is installed, parquet requires it",
    )
    p.add_argument("--force", action="store_true", help="recompute every sketch (no resume)")
    p.add_argument(
        "--no-timings",
        action="store_true",
        help="no measured times in the JSONs and the summary, so that two runs write "
        "byte-identical files",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar (as -q)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..batch import batch
    from ..errors import escape_controls

    result = batch(
        args.input_dir,
        args.output,
        jobs=args.jobs,
        scheduler=args.scheduler,
        alpha=args.alpha,
        step=args.step,
        operators=args.operators,
        fill_holes=args.fill_holes,
        keep=args.keep,
        min_area=f"{100 * args.min_area[1]}%" if args.min_area[0] == "share" else args.min_area[1],
        pattern=args.pattern,
        gap_rule=args.gap_rule,
        connectivity=args.connectivity,
        ball_distance=args.ball_distance,
        preprocess=args.preprocess,
        summary_format=args.summary_format,
        force=args.force,
        progress=not args.no_progress,
        timings=not args.no_timings,
    )
    n_new = len(result) - result.n_cached
    rate = n_new / result.elapsed if result.elapsed > 0 else 0.0
    summary = ", ".join(str(p) for p in result.summary_paths)
    print(
        f"{len(result)} sketches: {result.n_ok} ok ({result.n_cached} cached), "
        f"{result.n_error} errors; {result.elapsed:.1f} s, {rate:.2f} sketches/s; "
        f"summary: {summary}"
    )
    for r in result.errors[:5]:
        name = escape_controls(r["file"])
        where = "" if name in r["error"] else f"{name}: "
        print(f"alphacontours: error: {where}{r['error']}", file=sys.stderr)
    if result.n_error > 5:
        print(
            f"alphacontours: error: ... and {result.n_error - 5} more (see the summary)",
            file=sys.stderr,
        )
    if result.interrupted:
        print(
            f"alphacontours: interrupted: {result.n_pending} sketches not processed; "
            "the summary holds the finished ones; run the same command again to resume",
            file=sys.stderr,
        )
        return 130
    return EXIT_SKETCHES_FAILED if result.n_error else 0
