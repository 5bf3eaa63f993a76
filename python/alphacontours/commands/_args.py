"""argparse value types, the sketch options and the output checks shared by the
subcommands."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from .._files import check_not_input
from ..errors import SketchError

#: ``--preprocess`` choices: the paper's preprocessing (default), the original code's, or
#: none (the strokes are already preprocessed curves, like ``preprocess=False``).
PREPROCESS_CHOICES = ("paper", "original", "none")


def positive_float(text: str) -> float:
    """argparse type: a positive finite number."""
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def positive_int(text: str) -> int:
    """argparse type: a positive integer."""
    try:
        v = int(text)
    except ValueError:
        v = 0
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def alpha_value(text: str) -> float | None:
    """argparse type: ``auto`` (None: the automatic alpha) or a positive number."""
    if text == "auto":
        return None
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected 'auto' or a positive number, got {text!r}")
    return v


def add_sketch_arguments(p: argparse.ArgumentParser) -> None:
    """SKETCH and the shape options (``--alpha``, ``--step``) and the piece options
    (:func:`add_piece_arguments`)."""
    p.add_argument("sketch", metavar="SKETCH", help="sketch file (.svg, .scap, .m, .json, .npz)")
    p.add_argument(
        "--alpha",
        type=alpha_value,
        default=None,
        metavar="auto|FLOAT",
        help="alpha radius in sketch units (default: auto)",
    )
    p.add_argument(
        "--step",
        type=positive_float,
        default=None,
        metavar="FLOAT",
        help="absolute resampling step in sketch units (default: 0.5%% of the bbox diagonal)",
    )
    add_piece_arguments(p)
    add_preprocess_argument(p)


def add_preprocess_argument(p: argparse.ArgumentParser) -> None:
    """``--preprocess paper|original|none`` (see :data:`PREPROCESS_CHOICES`)."""
    p.add_argument(
        "--preprocess",
        choices=PREPROCESS_CHOICES,
        default="paper",
        help="stroke preprocessing: the paper's (default), the original code's, or none "
        "(take the strokes as already preprocessed curves, e.g. the original code's "
        "X_curves.m files)",
    )


def add_gap_arguments(p: argparse.ArgumentParser) -> None:
    """``--gap-rule``, ``--connectivity`` and ``--ball-distance`` (``shape`` and
    ``batch``)."""
    p.add_argument(
        "--gap-rule",
        choices=("paper", "original"),
        default="paper",
        help="gap segments per stroke endpoint: 'paper' (default) the minimal- and "
        "maximal-angle ones of each alpha-connected component, 'original' only the "
        "minimal and maximal ones overall (the original code)",
    )
    p.add_argument(
        "--connectivity",
        choices=("paper", "original"),
        default="paper",
        help="when a gap-segment candidate is already connected to the stroke endpoint: "
        "'paper' (default) by any path of the strokes inside the endpoint's alpha-ball, "
        "'original' the original code's narrower test (along one curve, or through the "
        "first listed crossing of the two curves)",
    )
    p.add_argument(
        "--ball-distance",
        choices=("segments", "vertices"),
        default="segments",
        help="distance of the empty-ball test: to the stroke segments (default, exact) "
        "or to the stroke vertices only (the original code)",
    )


def preprocess_options(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments of :func:`alphacontours.alpha_contours` for ``--preprocess``."""
    choice = getattr(args, "preprocess", "paper") or "paper"
    if choice == "none":
        return {"preprocess": False}
    return {"preprocessing": choice}


def load_shape(args: argparse.Namespace) -> Any:
    """The sketch shape of ``args.sketch`` with ``args.alpha``, ``args.step`` and
    ``args.preprocess``, its warnings reported (:func:`report_warnings`), then the piece
    options applied (:func:`apply_piece_arguments`)."""
    from ..io import load
    from ..sketch import alpha_contours

    shape = alpha_contours(
        load(args.sketch), alpha=args.alpha, step=args.step, **preprocess_options(args)
    )
    report_warnings(shape.warnings)
    return apply_piece_arguments(shape, args)


def filled_exteriors(shape: Any) -> list[Any]:
    """See :func:`alphacontours.pieces.filled_exteriors` (kept here for older callers)."""
    from ..pieces import filled_exteriors as filled

    return filled(shape)


# -- messages ---------------------------------------------------------------------------

#: Warnings of the core that are information about an ordinary sketch (shown at ``-v``).
INFO_PREFIXES = ("sharp-angle split:",)
_MAX_WARNINGS = 5


def _one_line(message: object) -> str:
    return " ".join(str(message).split())


def is_information(message: str) -> bool:
    """True for core messages that describe normal processing rather than a problem
    (the sharp-angle split's count of dropped hooks): shown only at ``-v``."""
    text = _one_line(message)
    return any(text.startswith(p) for p in INFO_PREFIXES) or (
        "dropped after the sharp-angle split" in text and "exact repeats" in text
    )


def report_warnings(messages: Sequence[str], *, limit: int = _MAX_WARNINGS) -> None:
    """Print ``messages`` on stderr: information lines (:func:`is_information`) only at
    ``-v`` (as ``alphacontours: info: ...``), the others as ``alphacontours: warning:
    ...`` unless ``-q`` (at most ``limit``, then a count; all of them at ``-v``)."""
    from .._progress import info, verbosity

    level = verbosity()
    warnings_ = []
    for m in messages:
        if is_information(m):
            info(f"alphacontours: info: {_one_line(m)}")
        else:
            warnings_.append(_one_line(m))
    if level <= 0:
        return
    shown = warnings_ if level >= 2 else warnings_[:limit]
    import sys

    for w in shown:
        print(f"alphacontours: warning: {w}", file=sys.stderr)
    if len(warnings_) > len(shown):
        print(
            f"alphacontours: warning: ... and {len(warnings_) - len(shown)} more (-v: all)",
            file=sys.stderr,
        )


def say(message: str) -> None:
    """Print a result line on stdout (every verbosity: it is the command's output)."""
    print(message)


# -- outputs ----------------------------------------------------------------------------


def output_path(
    text: str,
    suffixes: Sequence[str],
    *,
    option: str = "-o",
    inputs: Sequence[str] = (),
    what: str = "output format",
) -> Path:
    """Check an output file name before any work and return it as a Path.

    The suffix must be one of ``suffixes``; missing parent folders are created; the
    folder must be writable; the file must not be a folder or one of ``inputs``.

    Raises
    ------
    SketchError
        With the file name and the problem (the CLI exits with status 2 at once).
    """
    out = Path(text)
    if out.suffix.lower() not in suffixes:
        raise SketchError(
            f"{text}: unknown {what} {out.suffix or '(no suffix)'!r} for {option} "
            f"(expected {', '.join(suffixes)})"
        )
    if out.is_dir():
        raise SketchError(f"{text}: is a folder, expected a file name for {option}")
    for src in inputs:
        try:
            if Path(src).resolve() == out.resolve():
                raise SketchError(f"{text}: {option} would overwrite the input sketch")
        except OSError:
            pass
    check_not_input(out, *inputs)  # also a hard link to an input
    output_folder(out.parent, option=option)
    return out


def output_folder(folder: str | os.PathLike[str], *, option: str = "-o") -> Path:
    """Create ``folder`` (and its parents) if missing and check it is writable.

    Raises
    ------
    SketchError
        It exists as a file, cannot be created, or is not writable.
    """
    d = Path(folder) if str(folder) else Path(".")
    if d.exists() and not d.is_dir():
        raise SketchError(f"{d}: cannot write {option}: exists and is not a folder")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SketchError(
            f"{d}: cannot create the folder for {option}: {e.strerror or e}"
        ) from None
    if not os.access(d, os.W_OK | os.X_OK):
        raise SketchError(f"{d}: cannot write {option}: the folder is not writable")
    return d


# -- pieces and holes (shared by every command that builds a mesh) -----------------------


def min_area_value(text: str) -> tuple[str, float]:
    """argparse type of ``--min-area``: ``A`` (sketch units squared) or ``P%`` (a share of
    the shape's area); returns ``("abs", A)`` or ``("share", P / 100)``."""
    from ..pieces import parse_min_area_text

    parsed = parse_min_area_text(text)
    if parsed is None:
        raise argparse.ArgumentTypeError(
            f"expected an area >= 0 in sketch units squared or a percentage like 1%, got {text!r}"
        )
    share, v = parsed
    return ("share", v / 100.0) if share else ("abs", v)


def add_piece_arguments(p: argparse.ArgumentParser, *, paper_holes: bool = False) -> None:
    """``--fill-holes``, ``--keep all|largest``, ``--min-area A|P%``: which pieces of the
    shape the command works on (:func:`alphacontours.pieces.select_pieces`).

    With ``paper_holes`` (``gallery``: the paper's setup fills the holes of some figures)
    ``args.fill_holes`` is ``None`` by default, ``True`` with ``--fill-holes`` and
    ``False`` with ``--no-fill-holes``."""
    g = p.add_argument_group("pieces and holes")
    if paper_holes:
        h = g.add_mutually_exclusive_group()
        h.add_argument(
            "--fill-holes",
            dest="fill_holes",
            action="store_const",
            const=True,
            default=None,
            help="fill every hole in every figure (default: the paper's setup, holes "
            "filled in Figs. 12 and 13)",
        )
        h.add_argument(
            "--no-fill-holes",
            dest="fill_holes",
            action="store_const",
            const=False,
            help="keep the holes in every figure, Figs. 12 and 13 included",
        )
    else:
        g.add_argument(
            "--fill-holes",
            action="store_true",
            help="fill every hole: the outer contours only (as in the paper's Fig. 12)",
        )
    g.add_argument(
        "--keep",
        choices=("all", "largest"),
        default="all",
        help="keep every connected piece of the shape (default) or only the largest",
    )
    g.add_argument(
        "--min-area",
        type=min_area_value,
        default=("abs", 0.0),
        metavar="A|P%",
        help="drop the pieces smaller than A sketch units squared, or than P%% of the "
        "shape's area (the largest piece is always kept)",
    )


def apply_piece_arguments(shape: Any, args: argparse.Namespace, *, announce: bool = True) -> Any:
    """``shape`` with ``args.fill_holes``, ``args.keep`` and ``args.min_area`` applied
    (with ``announce``, a note on stderr when pieces are dropped; it is also appended to
    ``shape.warnings``); the shape itself when the options are absent or neutral."""
    import sys

    from ..pieces import select_pieces

    kind, value = getattr(args, "min_area", ("abs", 0.0))
    min_area = value * max(shape.area, 0.0) if kind == "share" else value
    before = len(shape.warnings)
    out = select_pieces(
        shape,
        fill_holes=bool(getattr(args, "fill_holes", False)),
        keep=getattr(args, "keep", "all"),
        min_area=min_area,
    )
    for w in out.warnings[before:] if announce and out is not shape else []:
        print(f"alphacontours: {w}", file=sys.stderr)
    return out


@contextlib.contextmanager
def warnings_to_stderr() -> Iterator[None]:
    """Run the body recording Python warnings, then print each distinct one on one line,
    ``alphacontours: warning: ...`` (snapped points, dropped pieces, ...)."""
    import sys
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        finally:
            from .._progress import verbosity

            seen: set[str] = set()
            for w in caught if verbosity() > 0 else ():
                text = " ".join(str(w.message).split())
                if text not in seen:
                    seen.add(text)
                    print(f"alphacontours: warning: {text}", file=sys.stderr)
