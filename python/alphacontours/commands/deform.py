"""``alphacontours deform``: As-Rigid-As-Possible deformation of a sketch (paper Fig. 22).

::

    alphacontours deform SKETCH --handles handles.json [--fill-holes] -o deformed.svg

The handles file (JSON, sketch coordinates; points are snapped to the nearest mesh
vertices: a point outside the sketch's bounding box is an error, one moved farther than
alpha a warning)::

    {"fixed": [[x, y], ...],
     "handles": [{"from": [x, y], "to": [x, y]}, ...],
     "radius": r}

``"fixed"`` and ``"radius"`` are optional. With a radius (or ``--radius``), every mesh
vertex within ``r`` of a point is constrained (a handle region moves by ``to - from``);
without, only the nearest vertex.

Pieces of the shape without a handle or fixed point move rigidly with the deformed part
nearest to them (``--keep largest`` drops them instead). OUT is ``.svg`` (the deformed
strokes; ``--with-shape`` adds the deformed sketch shape
underneath; :func:`alphacontours.load` reads the strokes back), ``.json`` (the deformed
strokes as a sketch JSON file) or ``.png`` (rest and deformed side by side). ``--png``
writes the picture in addition.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from .._files import atomic_write
from ..errors import SketchError
from ..render import literal_text
from ._args import add_sketch_arguments, load_shape, warnings_to_stderr
from .heat import check_output, save_figure


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "deform",
        help="As-Rigid-As-Possible deformation of the sketch by handles",
        description="ARAP deformation (Sorkine and Alexa 2007) of the triangulated sketch "
        "shape; the strokes are read off the deformed mesh. Handles file: "
        '{"fixed": [[x, y], ...], "handles": [{"from": [x, y], "to": [x, y]}, ...]} '
        "in sketch coordinates, points snapped to the nearest mesh vertices. "
        "OUT: .svg (deformed strokes), .json (deformed strokes as a sketch) or .png.",
    )
    add_sketch_arguments(p)
    p.add_argument("--handles", required=True, metavar="JSON", help="handles file (see above)")
    p.add_argument(
        "--iterations",
        type=int,
        default=50,
        metavar="N",
        help="local-global iterations, Anderson-accelerated (default 50)",
    )
    p.add_argument(
        "--energy",
        choices=("spokes", "elements"),
        default="spokes",
        help="rotation per vertex one-ring (Sorkine-Alexa, default) or per triangle",
    )
    p.add_argument(
        "--radius",
        type=float,
        default=None,
        metavar="R",
        help="constrain every mesh vertex within R of each point (default: the nearest one; "
        "overrides the file's radius)",
    )
    p.add_argument(
        "--with-shape", action="store_true", help="SVG output: draw the deformed shape too"
    )
    p.add_argument("--png", metavar="PNG", default=None, help="also write a picture")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help=".svg, .json or .png")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..arap import deform_figure, deform_sketch, read_handles
    from ..render import strokes_svg

    inputs = (args.sketch, args.handles)
    out = check_output(args.output, (".svg", ".json", ".png"), inputs=inputs)
    png = check_output(args.png, (".png",), option="--png", inputs=inputs) if args.png else None
    if args.iterations < 0:
        raise SketchError(f"--iterations: expected an integer >= 0, got {args.iterations}")
    handles, fixed, radius = read_handles(args.handles)
    if args.radius is not None:
        if not args.radius >= 0:
            raise SketchError(f"--radius: expected a number >= 0, got {args.radius}")
        radius = args.radius
    if len(handles) == 0:
        raise SketchError(f"{args.handles}: no handles")
    shape = load_shape(args)
    with warnings_to_stderr():
        res = deform_sketch(
            shape,
            handles,
            fixed,
            iterations=args.iterations,
            energy=args.energy,
            radius=radius,
        )
    suffix = out.suffix.lower()
    filled = ", holes filled" if args.fill_holes else ""
    title = f"{literal_text(Path(args.sketch).name)}: ARAP ({args.energy}{filled})"
    try:
        if suffix == ".svg":
            text = res.shape.to_svg() if args.with_shape else strokes_svg(res.strokes)
            atomic_write(out, text)
        elif suffix == ".json":
            atomic_write(out, json.dumps({"strokes": [s.tolist() for s in res.strokes]}))
        else:
            save_figure(deform_figure(res, title=title), out)
        if png is not None:
            save_figure(deform_figure(res, title=title), png)
    except OSError as e:
        raise SketchError(f"{e.filename or args.output}: cannot write: {e.strerror or e}") from None
    t = res.seconds
    print(
        f"{args.output}: {len(res.strokes)} strokes deformed, mesh {res.mesh.n_vertices} "
        f"vertices / {res.mesh.n_triangles} triangles, {len(res.handle_vertices)} handle and "
        f"{len(res.fixed_vertices)} fixed vertices, "
        f"energy {res.energies[0]:.4g} -> {res.energies[-1]:.4g}, {res.flipped} flipped "
        f"triangles, {res.floating_pieces} pieces without a handle moved with their "
        f"surroundings; "
        f"mesh {t['mesh']:.3f} s, precompute {t['precompute']:.3f} s, "
        f"solve {t['solve']:.3f} s ({len(res.energies) - 1} iterations)"
    )
    return 0
