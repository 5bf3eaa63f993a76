"""``alphacontours harmonic``: harmonic interpolation of values at points (paper Fig. 21).

::

    alphacontours harmonic SKETCH --value X,Y,V[,R] --value X,Y,V[,R] [...]
                           [--region disc|circle] [--laplacian ...] -o OUT

Each value V is prescribed on the mesh vertices within R of (X, Y) (default R: the
shape's alpha; ``--region circle``: on the circle of radius R; R = 0: the nearest vertex
only), as in the paper's Fig. 21. A point outside the sketch's bounding box is an error
(exit 2); one farther than alpha from the shape is moved with a warning. OUT is ``.png``
(picture), ``.npz`` or ``.json`` (values per mesh vertex and per stroke sample; NaN on
parts of the shape with no prescribed value).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SketchError
from ..render import literal_text
from ._args import add_sketch_arguments, load_shape, warnings_to_stderr
from .heat import (
    add_laplacian_argument,
    build_domain,
    check_output,
    save_figure,
    write_values,
)


def value_spec(text: str) -> tuple[float, ...]:
    """argparse type of ``--value``: ``X,Y,V`` or ``X,Y,V,R`` (finite numbers, R >= 0)."""
    parts = text.split(",")
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) not in (3, 4) or not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"expected X,Y,V or X,Y,V,R, got {text!r}")
    if len(vals) == 4 and vals[3] < 0:
        raise argparse.ArgumentTypeError(f"the radius R must be >= 0, got {text!r}")
    return vals


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "harmonic",
        help="harmonic interpolation of values prescribed at points",
        description="Harmonic interpolation (Laplace equation, Dirichlet values at the "
        "given points snapped to the nearest mesh vertices, free boundary elsewhere). "
        "OUT: .png (picture), .npz or .json (values).",
    )
    add_sketch_arguments(p)
    p.add_argument(
        "--value",
        type=value_spec,
        action="append",
        required=True,
        metavar="X,Y,V[,R]",
        help="a value V prescribed within R of the point (X, Y) (default R: alpha; 0: the "
        "nearest vertex); repeat for more",
    )
    p.add_argument(
        "--region",
        choices=("disc", "circle"),
        default="disc",
        help="each value on the disc of radius R (default) or on its circle",
    )
    add_laplacian_argument(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT", help=".png, .npz or .json")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..harmonic import harmonic_figure, harmonic_interpolation

    out = check_output(args.output, (".png", ".npz", ".json"), inputs=(args.sketch,))
    shape = load_shape(args)
    domain = build_domain(shape, args.laplacian)
    alpha = float(shape.alpha) if np.isfinite(shape.alpha) else None
    centres = np.array([v[:2] for v in args.value], dtype=np.float64)
    values = np.array([v[2] for v in args.value], dtype=np.float64)
    radii = np.array(
        [v[3] if len(v) == 4 else (alpha if alpha is not None else np.nan) for v in args.value]
    )
    if np.isnan(radii).any():
        from ..domain import snap_distance

        radii = np.where(np.isnan(radii), snap_distance(domain), radii)
    if not len(values):
        raise SketchError("no --value given")
    with warnings_to_stderr():
        res = harmonic_interpolation(domain, centres, values, radius=radii, region=args.region)
    if out.suffix.lower() == ".png":
        name = literal_text(Path(args.sketch).name)
        fig = harmonic_figure(res, strokes=shape.strokes, title=f"{name}: harmonic interpolation")
        save_figure(fig, out)
    else:
        write_values(
            out,
            {
                "u": res.u,
                "vertices": domain.vertices,
                "constrained_vertices": res.vertices,
                "values": res.values,
            },
            res.strokes,
        )
    n_nan = int(np.isnan(res.u).sum())
    note = f", {n_nan} vertices undetermined (no value on their component)" if n_nan else ""
    finite = res.u[np.isfinite(res.u)]
    q1, q3 = np.percentile(finite, [25, 75]) if finite.size else (np.nan, np.nan)
    sizes = "/".join(str(len(r)) for r in res.regions)
    print(
        f"{args.output}: harmonic interpolation of {len(values)} values ({args.region}s of "
        f"{sizes} vertices) on {domain.n_vertices} nodes ({args.laplacian}){note}; middle "
        f"half of the values in [{q1:.4g}, {q3:.4g}]; factor {res.seconds['factor']:.3f} s"
    )
    return 0
