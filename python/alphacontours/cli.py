"""The ``alphacontours`` command line.

::

    alphacontours --version
    alphacontours info SKETCH [--step FLOAT] [--json]
    alphacontours shape SKETCH [--alpha auto|FLOAT] [--step FLOAT] -o OUT
    alphacontours demo [-o DIR]

``shape`` picks the output format from the suffix of OUT: ``.json`` (the contract
document), ``.svg`` (strokes over the filled shape), ``.png``, ``.geojson``.

Exit status: 0 on success; 2 on bad input (unreadable or malformed sketch, bad option
value, unwritable output) with one line ``alphacontours: error: <file>: <problem>`` on
stderr; 1 on an internal error, with one line ``alphacontours: internal error: ...``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import NoReturn

from . import __version__
from ._files import check_not_input
from .commands._args import alpha_value, positive_float
from .errors import AlphaContoursError, SketchError, escape_controls
from .io import SUFFIXES, load
from .sketch import alpha_contours

#: Output formats of ``shape -o OUT``, by suffix.
OUTPUT_FORMATS = (".json", ".svg", ".png", ".geojson")
_MAX_WARNINGS = 5


def _one_line(message: object) -> str:
    return " ".join(escape_controls(str(message)).split())


def _fail(status: int, message: object, *, internal: bool = False) -> NoReturn:
    kind = "internal error" if internal else "error"
    print(f"alphacontours: {kind}: {_one_line(message)}", file=sys.stderr)
    raise SystemExit(status)


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors reported on one line (exit status 2)."""

    def error(self, message: str) -> NoReturn:
        _fail(2, f"{message} (see '{self.prog} --help')")


def _warn(warnings: list[str]) -> None:
    for w in warnings[:_MAX_WARNINGS]:
        print(f"alphacontours: warning: {_one_line(w)}", file=sys.stderr)
    if len(warnings) > _MAX_WARNINGS:
        print(
            f"alphacontours: warning: ... and {len(warnings) - _MAX_WARNINGS} more",
            file=sys.stderr,
        )


def _num(v: float) -> float | None:
    return v if math.isfinite(v) else None


def _cmd_info(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    sketch = load(args.sketch)
    pre = sketch.preprocess(args.step)
    alpha = sketch.automatic_alpha(args.step)
    x0, y0, x1, y1 = sketch.bbox
    info = {
        "file": args.sketch,
        "strokes": sketch.n_strokes,
        "closed_strokes": int(sum(sketch.closed)),
        "raw_samples": sketch.n_samples,
        "bbox": [x0, y0, x1, y1],
        "bbox_diagonal": sketch.bbox_diagonal,
        "curves": len(pre.curves),
        "samples": pre.n_samples,
        "step": pre.step,
        "automatic_alpha": _num(alpha),
        "warnings": pre.warnings,
        "time": time.perf_counter() - t0,
    }
    if args.json:
        print(json.dumps(info))
        return 0
    print(f"sketch:           {args.sketch}")
    print(
        f"strokes:          {sketch.n_strokes} ({info['closed_strokes']} closed), "
        f"{sketch.n_samples} raw samples"
    )
    print(
        f"bounding box:     x {x0:.6g} .. {x1:.6g}, y {y0:.6g} .. {y1:.6g} "
        f"(diagonal {sketch.bbox_diagonal:.6g})"
    )
    print(
        f"preprocessed:     {len(pre.curves)} curves, {pre.n_samples} samples, step {pre.step:.6g}"
    )
    print(f"automatic alpha:  {alpha:.6g}")
    print(f"time:             {info['time']:.3f} s")
    _warn(pre.warnings)
    return 0


def _corner_angle_arg(text: str) -> float | bool:
    """``--corner-angle``: degrees in [0, 180), or ``off``."""
    if text.strip().lower() == "off":
        return False
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected degrees or 'off', got {text!r}") from None
    if not (0.0 <= v < 180.0):
        raise argparse.ArgumentTypeError(f"expected degrees in [0, 180), got {text!r}")
    return v


def _cmd_shape(args: argparse.Namespace) -> int:
    out = Path(args.output)
    suffix = out.suffix.lower()
    if suffix not in OUTPUT_FORMATS:
        raise SketchError(
            f"{args.output}: unknown output format {out.suffix or '(no suffix)'!r} "
            f"(expected {', '.join(OUTPUT_FORMATS)})"
        )
    check_not_input(out, args.sketch)
    sketch = load(args.sketch)
    shape = alpha_contours(
        sketch,
        alpha=args.alpha,
        step=args.step,
        gap_rule=args.gap_rule,
        ball_distance=args.ball_distance,
        corner_angle=args.corner_angle,
        ball_geometry=args.ball_geometry,
    )
    if args.validate:
        shape.validate()
    try:
        if suffix == ".json":
            shape.to_json(out, timings=not args.no_timings)
        elif suffix == ".svg":
            shape.to_svg(out)
        elif suffix == ".geojson":
            shape.to_geojson(out)
        else:
            shape.save_png(out, title=f"{Path(args.sketch).name}: alpha = {shape.alpha:.4g}")
    except OSError as e:
        raise SketchError(f"{args.output}: cannot write: {e.strerror or e}") from None
    _warn(shape.warnings)
    print(
        f"{args.output}: {len(shape.exteriors)} exterior and {len(shape.interiors)} interior "
        f"contours, area {shape.area:.6g}, alpha {shape.alpha:.6g}, "
        f"{shape.timings.get('total', float('nan')):.3f} s"
    )
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    for p in run_demo(args.output):
        print(f"wrote {p}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``alphacontours`` command."""
    formats = ", ".join(SUFFIXES)
    p = _Parser(
        prog="alphacontours",
        description="Alpha Contours: the 2D shape of a rough vector sketch.",
        epilog=f"Sketch formats: {formats}. Exit status 2 on bad input, 1 on internal errors.",
    )
    p.add_argument("--version", action="version", version=f"alphacontours {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    info = sub.add_parser("info", help="statistics of a sketch and its automatic alpha")
    info.add_argument("sketch", metavar="SKETCH", help=f"sketch file ({formats})")
    info.add_argument(
        "--step", type=positive_float, default=None, help="absolute resampling step (sketch units)"
    )
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(func=_cmd_info)

    shape = sub.add_parser("shape", help="compute the sketch shape and write it to OUT")
    shape.add_argument("sketch", metavar="SKETCH", help=f"sketch file ({formats})")
    shape.add_argument(
        "--alpha",
        type=alpha_value,
        default=None,
        metavar="auto|FLOAT",
        help="alpha radius in sketch units (default: auto)",
    )
    shape.add_argument(
        "--step",
        type=positive_float,
        default=None,
        metavar="FLOAT",
        help="absolute resampling step in sketch units (default: 0.5%% of the bbox diagonal; "
        "4.0 is the original code's)",
    )
    shape.add_argument("--gap-rule", choices=("paper", "original"), default="paper")
    shape.add_argument("--ball-distance", choices=("segments", "vertices"), default="segments")
    shape.add_argument(
        "--corner-angle",
        type=_corner_angle_arg,
        default=None,
        metavar="DEGREES|off",
        help="resampling keeps input corners turning more than this (default 25; 'off': "
        "uniform resampling, as the original code)",
    )
    shape.add_argument(
        "--ball-geometry",
        choices=("input", "samples"),
        default="input",
        help="near-threshold faces of the empty-ball test measured on the input strokes "
        "(default) or on the resampled ones",
    )
    shape.add_argument(
        "--validate", action="store_true", help="check the result (simple, disjoint contours)"
    )
    shape.add_argument(
        "--no-timings",
        action="store_true",
        help="JSON output: write timings as {\"total\": 0.0}, so that two runs give "
        "byte-identical files",
    )
    shape.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help="output file: .json, .svg, .png or .geojson",
    )
    shape.set_defaults(func=_cmd_shape)

    demo = sub.add_parser("demo", help="run on the bundled demo sketch and draw the result")
    demo.add_argument(
        "-o", "--output", default="out", metavar="DIR", help="output folder (default: ./out)"
    )
    demo.set_defaults(func=_cmd_demo)

    from .commands import register_all

    register_all(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except SketchError as e:
        _fail(2, e)
    except OSError as e:  # FileNotFoundError, PermissionError, IsADirectoryError, ...
        where = f"{e.filename}: " if e.filename else ""
        _fail(2, f"{where}{e.strerror or e}")
    except AlphaContoursError as e:
        _fail(1, e, internal=True)
    except KeyboardInterrupt:
        print("alphacontours: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # never a traceback
        _fail(1, f"{type(e).__name__}: {e}", internal=True)


if __name__ == "__main__":
    sys.exit(main())
