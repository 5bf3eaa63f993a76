"""``alphacontours fmap``: functional map and stroke correspondence between two sketches
(paper Sec. 7, Figs. 1 and 19).

::

    alphacontours fmap A B [-o MAP.png] [--out-correspondence CORR.json|CORR.npz]
                       [-k K] [--n-alphas N | --alphas A1,A2,... | --alpha A[,A2]]
                       [--step H] [--landmark X1,Y1,X2,Y2 ...] [--init frame|signs]
                       [--prior-weight W] [--min-piece-share S] [--unidirectional]
                       [--preprocess paper|original|none]
                       [--fill-holes] [--keep all|largest] [--min-area A|P%]

The alpha line search samples ``[alpha', 2 alpha']`` (``alpha'``: each sketch's automatic
alpha) and keeps the alpha with the smallest relative Laplacian-commutativity energy
among the maps that are not degenerate; see :func:`alphacontours.fmaps.fmap_sketches`.
``-o`` draws corresponding samples in the same colour side by side;
``--out-correspondence`` writes, for every stroke sample of A, the index of its stroke
sample of B (``points1``, ``points2``, ``correspondence``; and the map, the energies, the
quality numbers). A warning (standard error) says when the map hits few of B's samples.
``--fill-holes``, ``--keep`` and ``--min-area`` choose the pieces of both shapes at every
alpha, as for the other commands (``--min-area`` in each sketch's own units, or a share
of each shape's area); ``--preprocess`` the stroke preprocessing of both sketches.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from .._files import save_figure
from ..errors import SketchError
from ..render import literal_text
from ._args import (
    add_piece_arguments,
    add_preprocess_argument,
    output_path,
    report_warnings,
)
from ._args import positive_int as _positive_int


def _alphas(text: str) -> list[float]:
    try:
        vals = [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        vals = []
    if not vals or not all(math.isfinite(v) and v > 0 for v in vals):
        raise argparse.ArgumentTypeError(f"expected comma-separated positive numbers, got {text!r}")
    return vals


def _alpha_pair(text: str) -> list[float]:
    if text.strip() == "auto":
        return []  # each sketch's automatic alpha
    vals = _alphas(text)
    if len(vals) > 2:
        raise argparse.ArgumentTypeError(f"expected A or A1,A2, got {text!r}")
    return vals


def _share(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (0.0 <= v <= 1.0):
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {text!r}")
    return v


def _weight(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return v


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
        "-k",
        "--k",
        dest="k",
        type=_positive_int,
        default=None,
        metavar="K",
        help="size of the functional map (default 30)",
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
        type=_alpha_pair,
        default=None,
        metavar="auto|A[,A2]",
        help="one alpha (both sketches) or one per sketch, or auto (each sketch's "
        "automatic alpha): no line search",
    )
    p.add_argument(
        "--step",
        type=_alphas,
        default=None,
        metavar="H[,H2]",
        help="resampling step in sketch units, one or one per sketch "
        "(default: 0.5%% of each bbox diagonal)",
    )
    p.add_argument(
        "--landmark",
        action="append",
        default=None,
        metavar="X1,Y1,X2,Y2",
        help="a point of A and its image on B (file coordinates); repeat for more. "
        "They set the common frame of the sketches",
    )
    p.add_argument(
        "--init",
        choices=("frame", "signs"),
        default="frame",
        help="start from the sketches' common frame (default) or the intrinsic sign search",
    )
    p.add_argument(
        "--prior-weight",
        type=_weight,
        default=None,
        metavar="W",
        help="weight of the frame positions in the pointwise maps (default 1; 0: start only)",
    )
    p.add_argument(
        "--min-piece-share",
        type=_share,
        default=None,
        metavar="S",
        help="leave out pieces under this share of the area (default 0.01; 0 keeps all)",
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
    add_preprocess_argument(p)
    add_piece_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .._progress import stage, verbosity
    from ..fmap_prior import landmark_rows
    from ..fmaps import correspondence_figure, fmap_sketches, save_correspondence
    from ..io import load

    if not args.output and not args.out_correspondence:
        raise SketchError("nothing to write: give -o MAP.png and/or --out-correspondence FILE")
    inputs = (args.sketch1, args.sketch2)
    if args.output:
        output_path(args.output, (".png", ".svg", ".pdf"), inputs=inputs, what="picture format")
    if args.out_correspondence:
        output_path(
            args.out_correspondence, (".json", ".npz"), option="--out-correspondence",
            inputs=inputs, what="correspondence format",
        )  # fmt: skip
    landmarks = landmark_rows(args.landmark) if args.landmark else None
    if args.step is not None and len(args.step) > 2:
        raise SketchError(f"--step: expected H or H1,H2, got {len(args.step)} numbers")
    sk1, sk2 = load(args.sketch1), load(args.sketch2)
    kind, value = args.min_area
    kw: dict[str, Any] = {
        "verbose": not args.quiet and verbosity() >= 2,  # per-alpha lines at -v
        "bijective": not args.unidirectional,
        "init": args.init,
        "preprocess": args.preprocess,
        "fill_holes": args.fill_holes,
        "keep": args.keep,
        "min_area": f"{100 * value!r}%" if kind == "share" else value,
    }
    if args.k is not None:
        kw["k"] = args.k
    if args.alphas is not None:
        kw["alphas"] = args.alphas
    elif args.alpha is not None:
        a = args.alpha
        # auto: one alpha pair, 1 x each sketch's automatic alpha (of its preprocessing)
        kw["alphas"] = 1 if not a else [(a[0], a[-1])]
    elif args.n_alphas is not None:
        kw["n_alphas"] = args.n_alphas
    if args.step is not None:
        kw["sketch_step"] = (args.step[0], args.step[-1])
    if landmarks is not None:
        kw["landmarks"] = landmarks
    if args.prior_weight is not None:
        kw["prior_weight"] = args.prior_weight
    if args.min_piece_share is not None:
        kw["min_piece_share"] = args.min_piece_share
    with stage("fmap: alpha line search and ZoomOut"):
        res = fmap_sketches(sk1, sk2, **kw)
    report_warnings(res.warnings)
    try:
        if args.output:
            names = (Path(args.sketch1).name, Path(args.sketch2).name)
            fig = correspondence_figure(res, titles=tuple(literal_text(n) for n in names))
            save_figure(fig, args.output, dpi=110, facecolor="white")
        if args.out_correspondence:
            save_correspondence(res, args.out_correspondence)
    except OSError as e:
        raise SketchError(f"cannot write: {e.strerror or e} ({e.filename})") from None
    f = "" if res.factor is None else f" ({res.factor:g} x automatic)"
    q = res.quality
    print(
        f"alpha {res.alpha[0]:.6g} / {res.alpha[1]:.6g}{f}, relative energy "
        f"{res.relative_energy[res.best_index]:.4g}, k {res.k}, {len(res.correspondence)} -> "
        f"{len(res.points2)} samples, hits {100 * q['hit_share']:.1f} %, median deviation "
        f"{q['median_deviation']:.3f} of the box, {res.timings['total']:.2f} s"
    )
    for p in [args.output, args.out_correspondence]:
        if p:
            print(f"wrote {p}")
    return 0
