"""``alphacontours heat``: heat flow from a point source on a sketch (paper Fig. 20).

::

    alphacontours heat SKETCH --source X,Y [--time T] [--steps N]
                       [--laplacian shape|alpha-shape|point-cloud|raster] -o OUT

OUT is ``.png`` (picture), ``.npz`` or ``.json`` (temperatures per node and per stroke
sample). This module also holds the output helpers the ``harmonic`` and ``deform``
subcommands share (point parsing, output checks).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .._files import atomic_open, atomic_write
from .._files import save_figure as _save_figure_atomic
from ..errors import SketchError
from ..render import literal_text
from ._args import add_sketch_arguments, load_shape, output_path, warnings_to_stderr
from ._args import positive_float as positive

LAPLACIANS = ("shape", "shape-cotan", "alpha-shape", "point-cloud", "raster")


def add_laplacian_argument(p: Any) -> None:
    """``--laplacian`` (one of :data:`LAPLACIANS`, default ``shape``), as ``heat`` and
    ``harmonic`` take it."""
    p.add_argument(
        "--laplacian",
        choices=LAPLACIANS,
        default="shape",
        help="discretisation: the sketch shape's mesh (default; shape-cotan: with the plain "
        "cotangent Laplacian) or a baseline",
    )


# -- shared helpers ----------------------------------------------------------------------


def numbers(count: int, what: str):
    """argparse type: ``count`` comma-separated finite numbers."""

    def parse(text: str) -> tuple[float, ...]:
        parts = text.split(",")
        try:
            vals = tuple(float(p) for p in parts)
        except ValueError:
            vals = ()
        if len(vals) != count or not all(math.isfinite(v) for v in vals):
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return vals

    return parse


def check_output(
    path: str, suffixes: tuple[str, ...], *, option: str = "-o", inputs: tuple[str, ...] = ()
) -> Path:
    """:func:`._args.output_path`: the suffix checked, missing folders created, before
    any work."""
    return output_path(path, suffixes, option=option, inputs=inputs)


def save_figure(fig: Any, out: Path, dpi: int = 110) -> None:
    try:
        _save_figure_atomic(fig, out, dpi=dpi, facecolor="white")
    except OSError as e:
        raise SketchError(f"{out}: cannot write: {e.strerror or e}") from None


def write_values(out: Path, arrays: dict[str, Any], strokes: list[np.ndarray]) -> None:
    """``.npz`` (arrays, ``strokes`` flattened with ``stroke_offsets``) or ``.json``."""
    try:
        if out.suffix.lower() == ".npz":
            flat = np.concatenate(strokes) if strokes else np.zeros(0)
            offs = np.cumsum([0] + [len(s) for s in strokes]).astype(np.int64)
            with atomic_open(out, "wb") as f:
                np.savez_compressed(f, strokes=flat, stroke_offsets=offs, **arrays)
        else:
            doc = {k: np.asarray(v).tolist() for k, v in arrays.items()}
            doc["strokes"] = [np.asarray(s).tolist() for s in strokes]
            atomic_write(out, json.dumps(doc, allow_nan=True))
    except OSError as e:
        raise SketchError(f"{out}: cannot write: {e.strerror or e}") from None


def build_domain(shape: Any, which: str, resolution: int = 512) -> Any:
    """The discretisation named ``which`` (one of :data:`LAPLACIANS`): ``"shape"`` the
    sketch shape's mesh with the default Laplacian (intrinsic, mollified, necks
    widened), ``"shape-cotan"`` with the plain cotangent one, or a baseline."""
    from .. import baselines
    from ..domain import as_domain

    if which in ("shape", "shape-cotan"):
        return as_domain(shape, laplacian="cotan" if which == "shape-cotan" else "intrinsic")
    if which == "alpha-shape":
        dom = baselines.classical_alpha_shape(shape)
    elif which == "point-cloud":
        try:
            dom = baselines.point_cloud_laplacian(shape)
        except ImportError as e:
            raise SketchError(str(e)) from None
    else:
        dom = baselines.raster_laplacian(shape, resolution=resolution)
    if np.isfinite(shape.alpha) and shape.alpha > 0:
        dom.info.setdefault("alpha", float(shape.alpha))  # the snapping distance
    return dom


# -- the subcommand ----------------------------------------------------------------------


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "heat",
        help="heat flow from a point source on the sketch (implicit Euler)",
        description="Heat flow from a unit point source (snapped to the nearest mesh vertex), "
        "implicit Euler time stepping with the sketch shape's cotangent Laplacian or a "
        "baseline. OUT: .png (picture), .npz or .json (temperatures).",
    )
    add_sketch_arguments(p)
    p.add_argument(
        "--source",
        type=numbers(2, "X,Y"),
        required=True,
        metavar="X,Y",
        help="source point in sketch coordinates (an error outside the sketch's bounding "
        "box; a warning when moved farther than alpha to reach the shape)",
    )
    p.add_argument(
        "--time",
        type=positive,
        default=None,
        metavar="T",
        help="final time in sketch units squared (heat spreads over ~sqrt(4 T)); "
        "default (0.1 bbox diagonal)^2",
    )
    p.add_argument("--steps", type=int, default=50, metavar="N", help="time steps (default 50)")
    add_laplacian_argument(p)
    p.add_argument(
        "--resolution",
        type=int,
        default=512,
        metavar="PX",
        help="raster baseline: pixels on the long side (default 512)",
    )
    p.add_argument("--linear", action="store_true", help="linear colour scale (default: log)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help=".png, .npz or .json")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..heat import heat, heat_figure

    out = check_output(args.output, (".png", ".npz", ".json"), inputs=(args.sketch,))
    if args.steps < 1:
        raise SketchError(f"--steps: expected a positive integer, got {args.steps}")
    shape = load_shape(args)
    domain = build_domain(shape, args.laplacian, args.resolution)
    x0, y0, x1, y1 = shape.bbox
    t = args.time if args.time is not None else (0.1 * math.hypot(x1 - x0, y1 - y0)) ** 2
    with warnings_to_stderr():
        res = heat(domain, args.source, t, args.steps)
    if out.suffix.lower() == ".png":
        fig = heat_figure(
            res,
            strokes=shape.strokes,
            log=not args.linear,
            title=f"{literal_text(Path(args.sketch).name)}: heat at t = {t:.4g} ({args.laplacian})",
        )
        save_figure(fig, out)
    else:
        write_values(
            out,
            {
                "u": res.u,
                "vertices": domain.vertices,
                "source_vertex": res.source_vertex,
                "t": res.t,
                "steps": res.steps,
            },
            res.strokes,
        )
    src = domain.vertices[res.source_vertex]
    print(
        f"{args.output}: heat on {domain.n_vertices} nodes ({args.laplacian}), source vertex "
        f"{res.source_vertex} at ({src[0]:.6g}, {src[1]:.6g}), t = {t:.6g}, {res.steps} steps, "
        f"total heat {res.total_heat:.6g}, factor {res.seconds['factor']:.3f} s, "
        f"steps {res.seconds['steps']:.3f} s"
    )
    return 0
