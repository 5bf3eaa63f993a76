"""``alphacontours fmap``: functional map and stroke correspondence between two sketches
(paper Sec. 7, Figs. 1 and 19).

::

    alphacontours fmap A B [-o MAP.png] [--out-correspondence CORR.json|CORR.npz]
                       [-k K] [--n-alphas N | --alphas A1,A2,... | --alpha auto|FLOAT]
                       [--step FLOAT] [--unidirectional]

The alpha line search samples ``[alpha', 2 alpha']`` (``alpha'``: each sketch's automatic
alpha) and keeps the alpha with the smallest Laplacian-commutativity energy; see
:func:`alphacontours.fmaps.fmap_sketches`. ``-o`` draws corresponding samples in the same
colour side by side; ``--out-correspondence`` writes, for every stroke sample of A, the
index of its stroke sample of B (and the samples, the map, the energies).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from ..errors import SketchError
from ._args import alpha_value as _alpha_value
from ._args import output_path, report_warnings
from ._args import positive_float as _positive_float
from ._args import positive_int as _positive_int


def _alphas(text: str) -> list[float]:
    try:
        vals = [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        vals = []
    if not vals or not all(math.isfinite(v) and v > 0 for v in vals):
        raise argparse.ArgumentTypeError(f"expected comma-separated positive numbers, got {text!r}")
    return vals


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "fmap",
        help="functional map and stroke correspondence between two sketches (Fig. 19)",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("sketch1", metavar="A", help="first sketch file")
    p.add_argument("sketch2", metavar="B", help="second sketch file")
    p.add_argument("-o", "--output", metavar="MAP.png", help="picture of the correspondence")
    p.add_argument(
        "--out-correspondence",
        metavar="CORR",
        help="write the correspondence: .json or .npz",
    )
    p.add_argument(
        "-k", "--k", dest="k", type=_positive_int, default=None, metavar="K",
        help="size of the map (default 20)",
    )  # fmt: skip
    p.add_argument(
        "--step",
        type=_positive_float,
        default=None,
        metavar="FLOAT",
        help="absolute resampling step of both sketches in sketch units (default: 0.5%% of "
        "each bbox diagonal)",
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--n-alphas",
        type=_positive_int,
        default=None,
        help="alphas of the line search over [alpha', 2 alpha'] (default 5)",
    )
    g.add_argument(
        "--alphas",
        type=_alphas,
        default=None,
        metavar="A1,A2,...",
        help="absolute alphas to try (both sketches), instead of the line search",
    )
    g.add_argument(
        "--alpha",
        type=_alpha_value,
        default=False,
        metavar="auto|FLOAT",
        help="one alpha, no line search: FLOAT (both sketches, sketch units) or auto (each "
        "sketch's automatic alpha)",
    )
    p.add_argument(
        "--unidirectional",
        action="store_true",
        help="plain one-directional ZoomOut (default: bidirectional with bijectivity)",
    )
    p.add_argument(
        "--quiet",
        action="store_true",
        help="no per-alpha lines (they are shown at -v; kept for compatibility)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .._progress import stage, verbosity
    from ..fmaps import correspondence_figure, fmap_sketches, save_correspondence
    from ..io import load

    if not args.output and not args.out_correspondence:
        raise SketchError("nothing to write: give -o MAP.png and/or --out-correspondence FILE")
    inputs = (args.sketch1, args.sketch2)
    outs = []
    if args.output:
        output_path(args.output, (".png", ".svg", ".pdf"), inputs=inputs, what="picture format")
        outs.append(args.output)
    if args.out_correspondence:
        output_path(
            args.out_correspondence, (".json", ".npz"), option="--out-correspondence",
            inputs=inputs, what="correspondence format",
        )  # fmt: skip
    sk1, sk2 = load(args.sketch1), load(args.sketch2)
    kw: dict[str, Any] = {
        "verbose": not args.quiet and verbosity() >= 2,  # per-alpha lines at -v
        "bijective": not args.unidirectional,
    }
    if args.k is not None:
        kw["k"] = args.k
    if args.step is not None:
        kw["sketch_step"] = args.step
    if args.alpha is not False:  # --alpha given: one alpha (pair), no line search
        if args.alpha is None:
            kw["alphas"] = [(sk1.automatic_alpha(args.step), sk2.automatic_alpha(args.step))]
        else:
            kw["alphas"] = [args.alpha]
    elif args.alphas is not None:
        kw["alphas"] = args.alphas
    elif args.n_alphas is not None:
        kw["n_alphas"] = args.n_alphas
    with stage("fmap: alpha line search and ZoomOut"):
        res = fmap_sketches(sk1, sk2, **kw)
    report_warnings(res.warnings)
    try:
        if args.output:
            fig = correspondence_figure(
                res, titles=(Path(args.sketch1).name, Path(args.sketch2).name)
            )
            fig.savefig(args.output, dpi=110, facecolor="white")
        if args.out_correspondence:
            save_correspondence(res, args.out_correspondence)
    except OSError as e:
        raise SketchError(f"cannot write: {e.strerror or e} ({e.filename})") from None
    f = "" if res.factor is None else f" ({res.factor:g} x automatic)"
    print(
        f"alpha {res.alpha[0]:.6g} / {res.alpha[1]:.6g}{f}, energy "
        f"{res.energy[res.best_index]:.6g}, k {res.k}, {len(res.correspondence)} -> "
        f"{len(res.points2)} samples, {res.timings['total']:.2f} s"
    )
    for p in [*outs, args.out_correspondence]:
        if p:
            print(f"wrote {p}")
    return 0
