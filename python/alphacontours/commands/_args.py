"""argparse value types and the sketch options shared by the subcommands."""

from __future__ import annotations

import argparse
import contextlib
import math
from collections.abc import Iterator
from typing import Any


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


def load_shape(args: argparse.Namespace) -> Any:
    """The sketch shape of ``args.sketch`` with ``args.alpha`` and ``args.step``, then the
    piece options applied (:func:`apply_piece_arguments`)."""
    from ..io import load
    from ..sketch import alpha_contours

    shape = alpha_contours(load(args.sketch), alpha=args.alpha, step=args.step)
    return apply_piece_arguments(shape, args)


def filled_exteriors(shape: Any) -> list[Any]:
    """See :func:`alphacontours.pieces.filled_exteriors` (kept here for older callers)."""
    from ..pieces import filled_exteriors as filled

    return filled(shape)


# -- pieces and holes (shared by every command that builds a mesh) -----------------------


def min_area_value(text: str) -> tuple[str, float]:
    """argparse type of ``--min-area``: ``A`` (sketch units squared) or ``P%`` (a share of
    the shape's area); returns ``("abs", A)`` or ``("share", P / 100)``."""
    t = text.strip()
    share = t.endswith("%")
    try:
        v = float(t[:-1] if share else t)
    except ValueError:
        v = float("nan")
    if not (math.isfinite(v) and v >= 0 and (not share or v <= 100)):
        raise argparse.ArgumentTypeError(
            f"expected an area >= 0 in sketch units squared or a percentage like 1%, got {text!r}"
        )
    return ("share", v / 100.0) if share else ("abs", v)


def add_piece_arguments(p: argparse.ArgumentParser) -> None:
    """``--fill-holes``, ``--keep all|largest``, ``--min-area A|P%``: which pieces of the
    shape the command works on (:func:`alphacontours.pieces.select_pieces`)."""
    g = p.add_argument_group("pieces and holes")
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
            seen: set[str] = set()
            for w in caught:
                text = " ".join(str(w.message).split())
                if text not in seen:
                    seen.add(text)
                    print(f"alphacontours: warning: {text}", file=sys.stderr)
