"""``alphacontours harmonic``: harmonic interpolation of values at points (paper Fig. 21).

::

    alphacontours harmonic SKETCH --value X,Y,V --value X,Y,V [...] -o OUT

Each point is snapped to the nearest mesh vertex. OUT is ``.png`` (picture), ``.npz`` or
``.json`` (values per mesh vertex and per stroke sample; NaN on parts of the shape with
no prescribed value).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from ._args import add_sketch_arguments, load_shape
from .heat import (
    LAPLACIANS,
    build_domain,
    check_output,
    numbers,
    save_figure,
    write_values,
)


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
        type=numbers(3, "X,Y,V"),
        action="append",
        required=True,
        metavar="X,Y,V",
        help="a prescribed value V at the point (X, Y); repeat for more",
    )
    p.add_argument(
        "--laplacian",
        choices=LAPLACIANS,
        default="shape",
        help="discretisation: the sketch shape's mesh (default) or a baseline",
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT", help=".png, .npz or .json")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..harmonic import harmonic_figure, harmonic_interpolation

    out = check_output(args.output, (".png", ".npz", ".json"), inputs=(args.sketch,))
    vals = np.asarray(args.value, dtype=np.float64)
    shape = load_shape(args)
    domain = build_domain(shape, args.laplacian)
    res = harmonic_interpolation(domain, vals[:, :2], vals[:, 2])
    if out.suffix.lower() == ".png":
        fig = harmonic_figure(
            res, strokes=shape.strokes, title=f"{Path(args.sketch).name}: harmonic interpolation"
        )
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
    print(
        f"{args.output}: harmonic interpolation of {len(res.values)} values on "
        f"{domain.n_vertices} nodes ({args.laplacian}){note}, "
        f"factor {res.seconds['factor']:.3f} s"
    )
    return 0
