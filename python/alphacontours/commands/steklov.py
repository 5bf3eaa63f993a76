"""``alphacontours steklov``: Steklov eigenfunctions of the sketch shape, harmonically
extended to the stroke samples (paper Fig. 12 bottom).

::

    alphacontours steklov SKETCH [-k 10] [--alpha auto|FLOAT] [--step FLOAT] [--fill-holes]
                          [--on strokes|mesh] [--regularize R] [--max-elements N]
                          [--skip S]
                          [--npz OUT.npz] -o OUT.png

The Dirichlet-to-Neumann operator of the shape's contours is built with boundary
elements (:func:`alphacontours.steklov.steklov`), its smallest eigenpairs
``du/dn = lambda u`` are computed, and each eigenfunction is extended harmonically into
the shape (``u = V du/dn - K u``) and evaluated at the stroke samples (or at the mesh
vertices with ``--on mesh``). The constants (eigenvalue 0, one per connected component)
are skipped.

By default the shape is first regularized at the scale ``0.1 alpha`` (``--regularize
0.05``: a morphological opening and closing with radius ``0.05 alpha``,
:func:`alphacontours.steklov.regularize_shape`): the manifold fix leaves slivers ~1e-5
of the diagonal wide around isolated strokes and pinches as narrow; a sliver of width
``w`` and length ``l`` has Steklov eigenvalues from ``w (pi / l)^2 / 2`` up, so without
this the lowest tens of eigenfunctions all live on slivers, and boundaries that close
make the collocation operator indefinite. Samples in removed parts take the value of
the nearest boundary point. ``--regularize 0`` keeps the shape as it is. Contours with
more than ``0.6 * max_elements`` vertices are first coarsened
(Douglas-Peucker, topology preserved), since the boundary-element solve is ``O(N^3)``;
samples within the coarsening tolerance of the boundary get the boundary values.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .._progress import stage
from ..errors import SketchError
from ..render import literal_text
from ._args import load_shape, positive_int
from .eigs import (
    add_shape_arguments,
    add_skip_argument,
    check_outputs,
    check_skip,
    print_summary,
    print_warnings,
    save_figure,
    save_npz,
)


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "steklov",
        help="Steklov eigenfunctions of the sketch shape, extended to the strokes",
        description=(
            "Compute the smallest eigenpairs of the sketch shape's Steklov "
            "(Dirichlet-to-Neumann) operator with boundary elements and draw the "
            "eigenfunctions harmonically extended to the stroke samples (paper Fig. 12)."
        ),
    )
    add_shape_arguments(p)
    p.add_argument(
        "--max-elements",
        type=positive_int,
        default=3000,
        metavar="N",
        help="boundary-element budget (default 3000; time ~ N^3, memory ~ 40 N^2 bytes)",
    )
    p.add_argument(
        "--regularize",
        type=float,
        default=0.05,
        metavar="R",
        help="first remove the parts thinner, and fill the gaps narrower, than 2 R alpha "
        "(morphological opening and closing; default 0.05: the manifold fix's slivers and "
        "pinches, whose tiny Steklov eigenvalues otherwise fill the low spectrum and "
        "which no affordable element size resolves); 0 keeps the shape as it is",
    )
    add_skip_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..fields_plot import _colorbar_label, function_grid_figure
    from ..steklov import harmonic_extension, sketch_steklov, steklov_eigenpairs

    t0 = time.perf_counter()
    out, npz = check_outputs(args)
    check_skip(args)
    if args.max_elements < 16:
        raise SketchError(f"--max-elements: expected at least 16, got {args.max_elements}")
    if not (np.isfinite(args.regularize) and args.regularize >= 0):
        raise SketchError(f"--regularize: expected a number >= 0, got {args.regularize}")
    shape = load_shape(args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with stage("steklov: boundary-element operator"):
            built = sketch_steklov(
                shape, regularize=args.regularize, max_elements=args.max_elements
            )
        op, domain, coarse = built.operator, built.domain, built.boundary
        radius, tol = built.radius, built.tolerance
        n_zero = op.kernel.shape[1]
        k_solve = n_zero + args.skip + args.k
        if k_solve > op.n:
            raise SketchError(
                f"-k {args.k}: the boundary has only {op.n} elements ({n_zero} constant modes)"
            )
        while True:
            with stage(f"steklov: {k_solve} eigenpairs of {op.n} elements"):
                evals, evecs = steklov_eigenpairs(op, k_solve)
            # skip the constants (0) and, should the operator be indefinite (warned
            # about), the spurious negative modes
            positive = np.flatnonzero(evals > 1e-9 * np.abs(evals).max())
            chosen = positive[args.skip : args.skip + args.k]
            if len(chosen) == args.k or k_solve == op.n:
                break
            k_solve = min(op.n, 2 * k_solve)
    if len(chosen) == 0:
        raise SketchError("the Steklov operator has no positive eigenvalue to draw")
    diag = float(np.hypot(*np.ptp(op.elements.nodes, axis=0)))
    btol = max(2.0 * tol, 1e-9 * diag)
    area_change = domain.area / shape.area - 1.0 if shape.area else 0.0
    u = evecs[:, chosen]
    mesh = None
    if args.on == "mesh":
        mesh = shape.triangulate()
        with stage(f"steklov: harmonic extension to {mesh.n_vertices} vertices"):
            values = harmonic_extension(op, u, mesh.vertices, boundary_tol=btol, outside="nearest")
        panels: list[Any] = [values[:, j] for j in range(len(chosen))]
        stroke_values = (
            np.concatenate([values[np.asarray(ids)] for ids in mesh.stroke_vertices])
            if mesh.stroke_vertices
            else np.zeros((0, len(chosen)))
        )
    else:
        pts = np.concatenate(shape.strokes) if shape.strokes else np.zeros((0, 2))
        with stage(f"steklov: harmonic extension to {len(pts)} samples"):
            stroke_values = harmonic_extension(op, u, pts, boundary_tol=btol, outside="nearest")
        offs = np.cumsum([0] + [len(s) for s in shape.strokes])
        panels = [
            [stroke_values[offs[i] : offs[i + 1], j] for i in range(len(shape.strokes))]
            for j in range(len(chosen))
        ]
    name = literal_text(Path(args.sketch).name)
    where = "on the strokes" if args.on == "strokes" else "on the shape"
    opened = (
        f", regularized at {2 * radius / shape.alpha:.3g} alpha (area {100 * area_change:+.2g} %)"
        if radius > 0
        else ""
    )
    suptitle = (
        f"{name}: Steklov eigenfunctions, harmonic extension {where}\n"
        f"alpha = {shape.alpha:.3g}, {op.n} boundary elements{opened}; "
        f"$\\lambda$ in 1/units"
    )
    titles = [rf"$\lambda_{{{int(i)}}}$ = {float(evals[i]):.4g}" for i in chosen]
    if out is not None:
        outline = [c.points for c in coarse.contours] if mesh is None else None
        fig = function_grid_figure(  # drawing takes ~1 s
            panels,
            strokes=shape.strokes,
            mesh=mesh,
            outline=outline,
            titles=titles,
            suptitle=suptitle,
            panel_size=3.2,
            invert_y=True,
            colorbar_label=_colorbar_label(0.99, "u"),
        )
        save_figure(fig, out, args.dpi)
    if npz is not None:
        save_npz(
            npz,
            shape.strokes,
            evals=evals[chosen],
            indices=chosen,
            all_evals=evals,
            boundary_values=u,
            midpoints=op.elements.midpoints,
            element_lengths=op.elements.lengths,
            stroke_values=stroke_values,
            alpha=np.float64(shape.alpha),
        )
    print_warnings(caught)
    print_summary(
        out,
        npz,
        "Steklov eigenfunction(s)",
        evals[chosen],
        f"{op.n} boundary elements, {n_zero} component(s), asymmetry {op.asymmetry:.2g}",
        time.perf_counter() - t0,
    )
    return 0
