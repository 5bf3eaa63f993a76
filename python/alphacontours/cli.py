"""The ``alphacontours`` command line.

::

    alphacontours [-q | -v] --version
    alphacontours [-q | -v] info SKETCH [--step FLOAT] [--json]
    alphacontours [-q | -v] shape SKETCH [--alpha auto|FLOAT] [--step FLOAT]
                  [--preprocess paper|original|none] -o OUT
    alphacontours [-q | -v] demo [-o DIR]
    alphacontours [-q | -v] COMMAND ...   (mesh, eigs, steklov, heat, harmonic, deform,
                                           fmap, gallery, batch, view:
                                           alphacontours.commands)

``shape`` picks the output format from the suffix of OUT: ``.json`` (the contract
document), ``.svg`` (strokes over the filled shape), ``.png``, ``.geojson``.

Global options: ``-q/--quiet`` (no progress bars, warnings or information lines; the
result lines on stdout stay), ``-v/--verbose`` (also information lines, e.g. the
sharp-angle split's count of dropped hooks, and every warning). Progress bars are drawn
on stderr only when it is a terminal.

Outputs are checked before any work: a bad suffix, an output that is a folder or the
input sketch is refused at once (status 2); missing output folders are created.

Exit status: 0 on success; 2 on bad input (unreadable or malformed sketch, bad option
value, unwritable output) with one line ``alphacontours: error: <file>: <problem>`` on
stderr; 1 on an internal error, with one line ``alphacontours: internal error: ...``;
``batch``: 3 when any sketch failed (the summary is still written); 130 after Ctrl-C.

Start-up: the subcommand modules (and through them scipy, matplotlib and the
applications) are imported only for the subcommand that runs; ``--version`` and
``--help`` import none of them.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any, NoReturn

from . import _core, _progress, _signals
from ._core import __version__
from .commands._args import (
    add_gap_arguments,
    add_piece_arguments,
    add_preprocess_argument,
    alpha_value,
    apply_piece_arguments,
    output_path,
    positive_float,
    preprocess_options,
    report_warnings,
)
from .errors import AlphaContoursError, SketchError, escape_controls
from .render import literal_text

#: Output formats of ``shape -o OUT``, by suffix.
OUTPUT_FORMATS = (".json", ".svg", ".png", ".geojson")

#: Sketch file suffixes (as :data:`alphacontours.io.SUFFIXES`; kept here so that the
#: parser is built without importing the readers).
SKETCH_FORMATS = (".svg", ".scap", ".m", ".json", ".npz")

#: The subcommands in :mod:`alphacontours.commands`, with their one-line help: the
#: top-level parser lists them without importing the modules (``tests/test_cli_ux.py``
#: checks that each module's own help is the same).
COMMANDS: dict[str, str] = {
    "batch": "compute the shape of every sketch in a folder (JSON per sketch + summary table)",
    "deform": "As-Rigid-As-Possible deformation of the sketch by handles",
    "eigs": "Laplacian eigenfunctions of the sketch shape, drawn on the strokes",
    "fmap": "functional map and stroke correspondence between two sketches (Fig. 19)",
    "gallery": "render the paper's figure types (12-14, 18-22) into a folder",
    "harmonic": "harmonic interpolation of values prescribed at points",
    "heat": "heat flow from a point source on the sketch (implicit Euler)",
    "mesh": "triangulate the sketch shape and write a mesh file (.obj .ply .vtk .vtu .msh ...)",
    "steklov": "Steklov eigenfunctions of the sketch shape, extended to the strokes",
    "view": "interactive viewer in the browser (alpha slider, heat, ARAP, fmap)",
}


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


def _num(v: float) -> float | None:
    return v if math.isfinite(v) else None


def _cmd_info(args: argparse.Namespace) -> int:
    from .io import load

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
    report_warnings(pre.warnings)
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
    from .interop import atomic_path
    from .io import load
    from .sketch import alpha_contours

    out = output_path(args.output, OUTPUT_FORMATS, inputs=[args.sketch])
    suffix = out.suffix.lower()
    sketch = load(args.sketch)
    shape = alpha_contours(
        sketch,
        alpha=args.alpha,
        step=args.step,
        gap_rule=args.gap_rule,
        connectivity=args.connectivity,
        ball_distance=args.ball_distance,
        corner_angle=args.corner_angle,
        ball_geometry=args.ball_geometry,
        **preprocess_options(args),
    )
    shape = apply_piece_arguments(shape, args, announce=False)
    if args.validate:
        shape.validate()
    try:
        with atomic_path(out) as tmp:
            if suffix == ".json":
                shape.to_json(tmp, timings=not args.no_timings)
            elif suffix == ".svg":
                shape.to_svg(tmp)
            elif suffix == ".geojson":
                shape.to_geojson(tmp)
            else:
                name = literal_text(Path(args.sketch).name)
                shape.save_png(tmp, title=f"{name}: alpha = {shape.alpha:.4g}")
    except OSError as e:
        raise SketchError(f"{args.output}: cannot write: {e.strerror or e}") from None
    report_warnings(shape.warnings)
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


def _add_builtin(sub: Any, name: str) -> None:
    """The parsers of ``info``, ``shape`` and ``demo`` (defined in this module)."""
    formats = ", ".join(SKETCH_FORMATS)
    if name == "info":
        info = sub.add_parser("info", help="statistics of a sketch and its automatic alpha")
        info.add_argument("sketch", metavar="SKETCH", help=f"sketch file ({formats})")
        info.add_argument(
            "--step",
            type=positive_float,
            default=None,
            metavar="FLOAT",
            help="absolute resampling step (sketch units)",
        )
        info.add_argument("--json", action="store_true", help="print one JSON object")
        info.set_defaults(func=_cmd_info)
    elif name == "shape":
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
            help="absolute resampling step in sketch units (default: 0.5%% of the bbox "
            "diagonal; 4.0 is the original code's)",
        )
        add_preprocess_argument(shape)
        add_gap_arguments(shape)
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
        add_piece_arguments(shape)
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
    else:
        demo = sub.add_parser("demo", help="run on the bundled demo sketch and draw the result")
        demo.add_argument(
            "-o", "--output", default="out", metavar="DIR", help="output folder (default: ./out)"
        )
        demo.set_defaults(func=_cmd_demo)


_BUILTIN = ("info", "shape", "demo")


def _command_in(argv: list[str]) -> str | None:
    """The subcommand named in ``argv``: the first argument not starting with ``-``
    (the global options take no value)."""
    for a in argv:
        if a == "--":
            return None
        if not a.startswith("-"):
            return a
    return None


def build_parser(argv: list[str] | None = None, *, full: bool = False) -> argparse.ArgumentParser:
    """The argument parser of the ``alphacontours`` command.

    Only the subcommand named in ``argv`` is imported and gets its full parser; the
    others are listed with their help line (``full=True``: all of them in full, for
    documentation and tests).
    """
    formats = ", ".join(SKETCH_FORMATS)
    p = _Parser(
        prog="alphacontours",
        description="Alpha Contours: the 2D shape of a rough vector sketch.",
        epilog=f"Sketch formats: {formats}. Exit status 2 on bad input, 1 on internal errors "
        "(batch: 3 when any sketch failed). Progress bars on stderr when it is a terminal.",
    )
    p.add_argument("--version", action="version", version=f"alphacontours {__version__}")
    loud = p.add_mutually_exclusive_group()
    loud.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress bars, warnings or information lines (results and errors only)",
    )
    loud.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="also information lines (e.g. the sharp-angle split) and every warning",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    wanted = None if full else _command_in(sys.argv[1:] if argv is None else argv)
    names = sorted([*_BUILTIN, *COMMANDS], key=lambda n: (n not in _BUILTIN, n))
    for name in names:
        if not full and name != wanted:
            sub.add_parser(name, help=COMMANDS.get(name) or _BUILTIN_HELP[name], add_help=False)
        elif name in _BUILTIN:
            _add_builtin(sub, name)
        else:
            import importlib

            importlib.import_module(f"{__package__}.commands.{name}").register(sub)
    return p


_BUILTIN_HELP = {
    "info": "statistics of a sketch and its automatic alpha",
    "shape": "compute the sketch shape and write it to OUT",
    "demo": "run on the bundled demo sketch and draw the result",
}


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    args = build_parser(argv).parse_args(argv)
    before = _progress.verbosity()
    _progress.set_verbosity(0 if args.quiet else 2 if args.verbose else 1)
    try:
        # numpy's C API for the core's arrays, fetched while a Ctrl-C still ends the
        # command quietly (the fetch runs Python code: an interrupt there would be a panic)
        _core._load_numpy_api()
        _signals.interruptible()  # a Ctrl-C is a KeyboardInterrupt while the command runs
        out = sys.stdout
        sys.stdout = _EscapedText(out)  # result lines quote file names
        try:
            return _run(args)
        finally:
            sys.stdout = out
    finally:
        _signals.quiet()
        _progress.set_verbosity(before)


class _EscapedText:
    """A text stream that passes on what is written with the control and format
    characters of each line escaped (:func:`~alphacontours.errors.escape_controls`):
    file names in result lines cannot rewrite the terminal."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        self._stream.write("\n".join(escape_controls(t) for t in text.split("\n")))
        return len(text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _run(args: argparse.Namespace) -> int:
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
        _signals.quiet()  # one line, even if a second Ctrl-C follows
        print(_signals.INTERRUPTED, file=sys.stderr)
        return _signals.EXIT_INTERRUPTED
    except Exception as e:  # never a traceback
        _fail(1, f"{type(e).__name__}: {e}", internal=True)


if __name__ == "__main__":
    sys.exit(main())
