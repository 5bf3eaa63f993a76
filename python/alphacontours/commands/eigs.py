"""``alphacontours eigs``: Laplacian eigenfunctions of the sketch shape, drawn on the
strokes (paper Fig. 12 top) or on the mesh; ``--fiedler`` for the Fiedler vector alone
(Fig. 13).

::

    alphacontours eigs SKETCH [-k 10] [--alpha auto|FLOAT] [--step FLOAT] [--fill-holes]
                       [--on strokes|mesh] [--fiedler] [--boundary neumann|dirichlet]
                       [--mass lumped|full] [--laplacian intrinsic|cotan] [--skip S]
                       [--with-constant] [--keep all|largest] [--min-area A|P%] [--npz OUT.npz]
                       -o OUT.png

The shape is triangulated (every stroke sample a vertex), the ``k`` smallest eigenpairs
of ``L phi = lambda M phi`` (the default Laplacian of :func:`alphacontours.operators.
laplacian`: intrinsic Delaunay, mollified, necks widened; ``--laplacian cotan`` for the
plain cotangent one; Neumann boundary by default) are computed
and each eigenfunction is drawn in its own panel, restricted to the strokes,
with a shared colour bar (each function scaled by its largest magnitude) and its
eigenvalue in the title (1 / sketch units squared). The constant eigenfunctions
(eigenvalue 0, one per connected component of the shape) are skipped unless
``--with-constant``. This module also holds the helpers the ``steklov`` subcommand
shares.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .._files import atomic_open
from .._files import save_figure as _save_figure_atomic
from .._progress import stage
from ..errors import SketchError
from ..render import literal_text
from ._args import (
    add_sketch_arguments,
    load_shape,
    output_path,
    positive_int,
    report_warnings,
)

#: Picture formats of ``-o`` (matplotlib).
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


# -- helpers shared with the steklov subcommand ---------------------------------------


def add_skip_argument(p: argparse.ArgumentParser) -> None:
    """``--skip S``: leave out the S lowest non-constant eigenfunctions (default 0;
    checked by :func:`check_skip`)."""
    p.add_argument(
        "--skip",
        type=int,
        default=0,
        metavar="S",
        help="skip the S lowest non-constant eigenfunctions (default 0)",
    )


def check_skip(args: argparse.Namespace) -> None:
    """``--skip`` is at least 0 (else a :class:`SketchError`: exit status 2)."""
    if args.skip < 0:
        raise SketchError(f"--skip: expected a number >= 0, got {args.skip}")


def add_shape_arguments(p: argparse.ArgumentParser) -> None:
    """SKETCH, ``--alpha``, ``--step``, ``--fill-holes`` (:func:`._args.add_sketch_arguments`),
    ``-k``, ``--on``, ``-o``, ``--npz``, ``--dpi``."""
    add_sketch_arguments(p)
    p.add_argument(
        "-k",
        type=positive_int,
        default=10,
        metavar="K",
        help="number of eigenfunctions drawn (default 10)",
    )
    p.add_argument(
        "--on",
        choices=("strokes", "mesh"),
        default="strokes",
        help="draw on the stroke samples (default) or over the whole triangulated shape",
    )
    p.add_argument(
        "-o",
        "--output",
        metavar="OUT",
        default=None,
        help="picture: .png, .svg or .pdf (a grid of K panels, one colour bar)",
    )
    p.add_argument(
        "--npz",
        metavar="OUT.npz",
        default=None,
        help="also save the eigenvalues (evals), the eigenfunctions (evecs; boundary_values "
        "for steklov) and their values at the stroke samples (stroke_values, with "
        "strokes and stroke_offsets)",
    )
    p.add_argument("--dpi", type=positive_int, default=120, help="PNG resolution (default 120)")


def check_outputs(args: argparse.Namespace) -> tuple[Path | None, Path | None]:
    """Validate ``-o`` / ``--npz`` before any work (missing folders are created);
    SketchError on a bad name."""
    if args.output is None and args.npz is None:
        raise SketchError("nothing to write: give -o OUT.png and/or --npz OUT.npz")
    inputs = [args.sketch]
    out = npz = None
    if args.output is not None:
        out = output_path(args.output, FIGURE_SUFFIXES, inputs=inputs, what="picture format")
    if args.npz is not None:
        npz = output_path(args.npz, (".npz",), option="--npz", inputs=inputs)
    return out, npz


def save_figure(fig: Any, out: Path, dpi: int) -> None:
    try:
        _save_figure_atomic(fig, out, dpi=dpi, facecolor="white")
    except OSError as e:
        raise SketchError(f"{out}: cannot write: {e.strerror or e}") from None


def save_npz(path: Path, strokes: list[np.ndarray], **arrays: Any) -> None:
    """``arrays`` plus the strokes flattened: ``strokes`` (N, 2), ``stroke_offsets``."""
    flat = np.concatenate(strokes) if strokes else np.zeros((0, 2))
    offs = np.cumsum([0] + [len(s) for s in strokes]).astype(np.int64)
    try:
        with atomic_open(path, "wb") as f:
            np.savez_compressed(f, strokes=flat, stroke_offsets=offs, **arrays)
    except OSError as e:
        raise SketchError(f"{path}: cannot write: {e.strerror or e}") from None


def print_warnings(caught: list[warnings.WarningMessage]) -> None:
    """Report caught Python warnings once each (:func:`._args.report_warnings`)."""
    seen: dict[str, None] = {}
    for w in caught:
        seen.setdefault(" ".join(str(w.message).split()), None)
    report_warnings(list(seen))


def print_summary(
    out: Path | None,
    npz: Path | None,
    what: str,
    evals: np.ndarray,
    details: str,
    seconds: float,
) -> None:
    """The closing line of ``eigs`` and ``steklov``: ``OUT: n <what>, lambda = l1, ...;
    <details>; <seconds> s`` (the first four eigenvalues drawn)."""
    shown = ", ".join(f"{v:.4g}" for v in evals[:4])
    more = ", ..." if len(evals) > 4 else ""
    targets = " and ".join(str(p) for p in (out, npz) if p is not None)
    print(f"{targets}: {len(evals)} {what}, lambda = {shown}{more}; {details}; {seconds:.2f} s")


def mesh_components(mesh: Any) -> int:
    """Number of connected components of a mesh (through shared vertices)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    t = np.asarray(mesh.triangles)
    n = len(mesh.vertices)
    r = np.concatenate([t[:, 0], t[:, 1], t[:, 2]])
    c = np.concatenate([t[:, 1], t[:, 2], t[:, 0]])
    g = sp.coo_matrix((np.ones(len(r)), (r, c)), shape=(n, n))
    return int(connected_components(g, directed=False)[0])


# -- the subcommand --------------------------------------------------------------------


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "eigs",
        help="Laplacian eigenfunctions of the sketch shape, drawn on the strokes",
        description=(
            "Triangulate the sketch shape, compute the smallest eigenpairs of its "
            "cotangent Laplacian (L phi = lambda M phi) and draw the eigenfunctions "
            "restricted to the strokes (paper Figs. 12 and 13)."
        ),
    )
    add_shape_arguments(p)
    p.add_argument(
        "--fiedler",
        action="store_true",
        help="draw only the Fiedler vector (the eigenvector of the second smallest "
        "eigenvalue) of a connected shape; on a shape of several pieces, of the largest "
        "piece (said on stderr)",
    )
    p.add_argument(
        "--boundary",
        choices=("neumann", "dirichlet"),
        default="neumann",
        help="boundary condition (default neumann: free boundary)",
    )
    p.add_argument(
        "--mass",
        choices=("lumped", "full"),
        default="lumped",
        help="mass matrix (default lumped)",
    )
    p.add_argument(
        "--laplacian",
        choices=("intrinsic", "cotan"),
        default="intrinsic",
        help="intrinsic Delaunay, mollified, necks widened (default; well conditioned) or "
        "the plain cotangent Laplacian of the mesh (the paper's)",
    )
    add_skip_argument(p)
    p.add_argument(
        "--with-constant",
        action="store_true",
        help="also draw the constant eigenfunctions (Neumann eigenvalue 0, one per "
        "connected component)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..fields_plot import eigenfunction_figure
    from ..operators import eigenpairs

    t0 = time.perf_counter()
    out, npz = check_outputs(args)
    check_skip(args)
    shape = load_shape(args)
    if args.fiedler and len(shape.exteriors) > 1:
        from ..pieces import describe_pieces, select_pieces

        note = describe_pieces(shape)
        shape = select_pieces(shape, keep="largest")
        print(
            f"alphacontours: --fiedler: the shape has {note}: the Fiedler vector of the "
            "largest piece",
            file=sys.stderr,
        )
    with stage("eigs: mesh"):
        mesh = shape.triangulate()
    neumann = args.boundary == "neumann"
    n_zero = mesh_components(mesh) if neumann else 0
    skip = neumann and (args.fiedler or not args.with_constant)
    want = 1 if args.fiedler else args.k
    k_solve = want + args.skip + (n_zero if skip else 0)
    n_unknowns = mesh.n_vertices - (len(mesh.boundary_vertices) if not neumann else 0)
    if k_solve > n_unknowns:
        raise SketchError(
            f"-k {args.k}: the mesh has only {n_unknowns} unknowns"
            + (f" ({n_zero} of them constant modes)" if skip else "")
        )
    with stage(f"eigs: {k_solve} eigenpairs on {mesh.n_vertices} vertices"):
        evals, evecs = eigenpairs(
            mesh, k_solve, boundary=args.boundary, mass=args.mass, laplacian=args.laplacian
        )
    chosen = np.arange(len(evals))
    if skip:
        chosen = chosen[evals > 0.0]  # the constants come out as exact zeros
    chosen = chosen[args.skip : args.skip + want]
    name = literal_text(Path(args.sketch).name)
    if args.fiedler:
        what = "Fiedler vector"
    else:
        what = "Laplacian eigenfunctions"
    where = "on the strokes" if args.on == "strokes" else "on the shape"
    bc = args.boundary.capitalize()
    suptitle = (
        f"{name}: {what} {where}\n"
        f"{bc}, alpha = {shape.alpha:.3g}, {mesh.n_vertices} vertices; "
        f"$\\lambda$ in 1/units$^2$"
    )
    if out is not None:
        with stage("eigs: drawing"):
            fig = eigenfunction_figure(
                mesh,
                evecs[:, chosen],
                evals[chosen],
                strokes=shape.strokes,
                on=args.on,
                ncols=None,
                panel_size=6.0 if args.fiedler else 3.2,
                invert_y=True,
                indices=chosen,
                suptitle=suptitle,
            )
            save_figure(fig, out, args.dpi)
    if npz is not None:
        stroke_values = (
            np.concatenate([evecs[np.asarray(ids)][:, chosen] for ids in mesh.stroke_vertices])
            if mesh.stroke_vertices
            else np.zeros((0, len(chosen)))
        )
        save_npz(
            npz,
            shape.strokes,
            evals=evals[chosen],
            evecs=evecs[:, chosen],
            indices=chosen,
            all_evals=evals,
            vertices=mesh.vertices,
            triangles=mesh.triangles,
            stroke_values=stroke_values,
            alpha=np.float64(shape.alpha),
        )
    print_summary(
        out,
        npz,
        "eigenfunction(s)",
        evals[chosen],
        f"mesh {mesh.n_vertices} vertices, {mesh.n_triangles} triangles, "
        f"{n_zero if neumann else 0} component(s)",
        time.perf_counter() - t0,
    )
    return 0
