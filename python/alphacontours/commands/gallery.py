"""``alphacontours gallery``: the paper's figure types on sketches.

::

    alphacontours gallery OUTDIR [SKETCH ...] [--figures 12,13,...] [-k K]
                          [--steklov bem] [--fmap-k K] [--n-alphas N]
                          [--fill-holes | --no-fill-holes] [--keep all|largest]
                          [--min-area A|P%] [--preprocess paper|original|none]

Without sketches, the bundled demo sketch. Fig. 19 (functional maps) pairs the sketches
in order (1st with 2nd, ...). ``OUTDIR/index.html`` and ``OUTDIR/README.md`` list the
pictures; figures whose module is missing are skipped with a note. As in the paper,
Figs. 12 and 13 are drawn with every hole filled; ``--fill-holes`` fills them in every
figure, ``--no-fill-holes`` keeps them everywhere; ``--keep`` and ``--min-area`` choose
the pieces of every figure, as for the other commands.
"""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import SketchError
from ._args import add_piece_arguments, add_preprocess_argument
from ._args import positive_int as _positive_int


def register(subparsers: Any) -> None:
    from ..gallery import FIGURES

    p = subparsers.add_parser(
        "gallery",
        help="render the paper's figure types (12-14, 18-22) into a folder",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("out_dir", metavar="OUTDIR", help="output folder (created)")
    p.add_argument("sketches", metavar="SKETCH", nargs="*", help="sketch files (default: demo)")
    p.add_argument(
        "--figures",
        default=",".join(FIGURES),
        metavar="LIST",
        help=f"comma-separated figure numbers (default: {','.join(FIGURES)})",
    )
    p.add_argument(
        "-k", "--k", dest="k", type=_positive_int, default=8, metavar="K",
        help="eigenfunctions drawn (default 8)",
    )  # fmt: skip
    p.add_argument(
        "--steklov",
        choices=("bem",),
        default="bem",
        help="Steklov operator of Fig. 12: the positive semi-definite boundary elements "
        "of the steklov command (the only choice)",
    )
    p.add_argument(
        "--fmap-k", type=_positive_int, default=None, metavar="K", help="size of the maps (30)"
    )
    p.add_argument(
        "--n-alphas",
        type=_positive_int,
        default=None,
        metavar="N",
        help="alphas of the fmap search (5)",
    )
    add_piece_arguments(p, paper_holes=True)
    add_preprocess_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..gallery import run_gallery
    from ._args import output_folder

    figures = [f.strip() for f in args.figures.split(",") if f.strip()]
    if not figures:
        raise SketchError("--figures: empty list")
    output_folder(args.out_dir, option="OUTDIR")
    res = run_gallery(
        args.out_dir,
        args.sketches,
        figures=figures,
        k=args.k,
        steklov=args.steklov,
        fmap_k=args.fmap_k,
        n_alphas=args.n_alphas,
        fill_holes=args.fill_holes,
        keep=args.keep,
        preprocess=args.preprocess,
        min_area=args.min_area[1] if args.min_area[0] == "abs" else f"{100 * args.min_area[1]!r}%",
    )
    print(f"wrote {res.index_html} and {res.readme}: {len(res.entries)} pictures")
    return 0
