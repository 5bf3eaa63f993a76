"""``alphacontours mesh``: the triangulated sketch shape as a mesh file.

::

    alphacontours mesh SKETCH -o OUT [--alpha auto|FLOAT] [--step FLOAT] [--fill-holes]
                       [--preprocess paper|original|none] [--quality DEGREES]
                       [--max-area A] [--sketch-frame]

OUT's suffix picks the format: ``.obj``, ``.ply``, ``.vtk``, ``.vtu``, ``.msh``, ``.off``,
``.stl`` or ``.npz`` (:func:`alphacontours.interop.write_mesh`). Every stroke sample is a
mesh vertex. Mesh files are upright: ``(x, -y, 0)`` (the sketch's y-down flipped, so the
drawing opens the right way up in viewers), faces counter-clockwise seen from ``+z``;
``--sketch-frame`` keeps the sketch's coordinates. ``.npz`` is always in sketch
coordinates (read back with :meth:`alphacontours.SketchMesh.load`).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from ._args import add_sketch_arguments, load_shape, output_path, positive_float, say

HELP = "triangulate the sketch shape and write a mesh file (.obj .ply .vtk .vtu .msh ...)"


def _angle(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (0.0 < v < 60.0):
        raise argparse.ArgumentTypeError(
            f"expected a minimum angle in (0, 60) degrees, got {text!r}"
        )
    return v


def register(subparsers: Any) -> None:
    from ..interop import MESH_SUFFIXES

    p = subparsers.add_parser(
        "mesh",
        help=HELP,
        description="Triangulate the sketch shape (constrained Delaunay, every stroke "
        "sample a vertex) and write it to OUT; the suffix picks the format. Mesh files are "
        "upright (y up: the sketch's y-down flipped) unless --sketch-frame; .npz keeps "
        "everything in sketch coordinates.",
    )
    add_sketch_arguments(p)
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help=f"mesh file: {', '.join(MESH_SUFFIXES)}",
    )
    p.add_argument(
        "--quality",
        type=_angle,
        default=None,
        metavar="DEGREES",
        help="refine to a minimum angle (Triangle's quality refinement, e.g. 20; adds "
        "Steiner vertices; default: none, the plain constrained Delaunay triangulation)",
    )
    p.add_argument(
        "--max-area",
        type=positive_float,
        default=None,
        metavar="A",
        help="refine to triangles of at most A sketch units squared",
    )
    p.add_argument(
        "--sketch-frame",
        action="store_true",
        help="write the sketch's own coordinates (y down for SVG) instead of the upright "
        "frame (x, -y)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..interop import MESH_SUFFIXES, write_mesh

    t0 = time.perf_counter()
    out = output_path(args.output, MESH_SUFFIXES, inputs=[args.sketch], what="mesh format")
    shape = load_shape(args)
    kw: dict[str, Any] = {}
    if args.quality is not None:
        kw["quality"] = args.quality
    if args.max_area is not None:
        kw["max_area"] = args.max_area
    mesh = shape.triangulate(**kw)
    write_mesh(mesh, out, sketch_frame=args.sketch_frame)
    frame = "sketch frame" if args.sketch_frame or out.suffix.lower() == ".npz" else "y up"
    say(
        f"{args.output}: {mesh.n_vertices} vertices, {mesh.n_triangles} triangles, "
        f"{len(mesh.boundary_loops)} boundary loops, area {mesh.area:.6g}, "
        f"alpha {shape.alpha:.6g} ({frame}); {time.perf_counter() - t0:.2f} s"
    )
    return 0
