"""argparse value types and the sketch options shared by the subcommands."""

from __future__ import annotations

import argparse
import math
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
    """SKETCH and the shape options (``--alpha``, ``--step``, ``--fill-holes``)."""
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
    p.add_argument(
        "--fill-holes",
        action="store_true",
        help="use the outer contours only, holes filled (as in the paper's Fig. 12)",
    )


def load_shape(args: argparse.Namespace) -> Any:
    """The sketch shape of ``args.sketch`` with ``args.alpha`` and ``args.step``; with
    ``args.fill_holes`` every hole is filled (:func:`filled_exteriors`), the resampling
    step kept."""
    from ..io import load
    from ..shape import shape_from_polygons
    from ..sketch import alpha_contours

    shape = alpha_contours(load(args.sketch), alpha=args.alpha, step=args.step)
    if getattr(args, "fill_holes", False) and shape.interiors:
        step = shape.step
        shape = shape_from_polygons(
            filled_exteriors(shape), strokes=shape.strokes, alpha=shape.alpha
        )
        shape.step = step
    return shape


def filled_exteriors(shape: Any) -> list[Any]:
    """The shape with every hole filled, as shapely polygons without interiors: the union
    of the regions bounded by the exterior contours (an island inside a hole is absorbed
    by the component around it instead of becoming a hole of it)."""
    import shapely

    polys = [shapely.Polygon(c.points) for c in shape.exteriors]
    geom = shapely.union_all([shapely.make_valid(p) for p in polys])
    for _ in range(4):  # unions of filled polygons can enclose new holes: fill them too
        parts = [g for g in getattr(geom, "geoms", [geom]) if g.geom_type == "Polygon"]
        filled = [shapely.Polygon(p.exterior) for p in parts if not p.is_empty]
        if not any(len(p.interiors) for p in parts):
            return filled
        geom = shapely.union_all(filled)
    return filled
