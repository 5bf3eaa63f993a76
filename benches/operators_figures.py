"""Before/after pictures of the operators and applications on the paper's sketches,
with the numbers that would catch them failing (docs/operators.md).

"Before" is the plain cotangent Laplacian of the mesh with the necks as they are, point
values, as in the previous release; "after" the defaults. Writes docs/operators_*.png.

    python benches/operators_figures.py [OUT_DIR]
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from pathlib import Path

import numpy as np

import alphacontours as ac
from alphacontours.arap import deform_sketch
from alphacontours.commands.eigs import mesh_components
from alphacontours.domain import as_domain
from alphacontours.fields_plot import (
    deform_figure,
    eigenfunction_figure,
    harmonic_figure,
    heat_figure,
)
from alphacontours.harmonic import harmonic_interpolation
from alphacontours.heat import heat
from alphacontours.operators import eigenpairs
from alphacontours.operators import laplacian as laplacian_and_mass

ROOT = Path(__file__).resolve().parents[1]
SHARED = (
    Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
    / "sketches"
    / "alphacontours-paper"
)
OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs"
BEFORE = {"laplacian": "cotan"}  # the plain cotangent Laplacian, necks as they are


def shape_of(name: str):
    return ac.alpha_contours(ac.load(SHARED / name))


def save(fig, name: str) -> None:
    fig.savefig(OUT / name, dpi=90, facecolor="white")
    print(f"  wrote {OUT / name}")


def modes(name: str, k: int = 6) -> None:
    shape = shape_of(name)
    mesh = shape.triangulate()
    nc = mesh_components(mesh)
    for tag, kind in (("cotan", "cotan"), ("default", "intrinsic")):
        w, x = eigenpairs(mesh, nc + k, laplacian=kind)
        _, M = laplacian_and_mass(mesh, kind)
        m = M.diagonal()
        nz = np.flatnonzero(w > 0)[:k]
        e = m[:, None] * x[:, nz] ** 2
        share = e.max(axis=0) / e.sum(axis=0)
        print(
            f"{name} eigs ({tag}): lambda*A = {np.round(w[nz] * m.sum(), 3).tolist()}; "
            f"largest share of a mode's energy on one vertex {np.round(share, 3).tolist()}"
        )
        fig = eigenfunction_figure(
            mesh,
            x[:, nz],
            w[nz],
            strokes=shape.strokes,
            ncols=3,
            panel_size=3.2,
            invert_y=True,
            indices=nz,
            suptitle=f"{name}: first non-trivial Laplacian modes ({tag} Laplacian)",
        )
        save(fig, f"operators_eigs_{Path(name).stem}_{tag}.png")


def heat_pictures(name: str) -> None:
    shape = shape_of(name)
    mesh = shape.triangulate()
    x0, y0, x1, y1 = shape.bbox
    t = (0.1 * math.hypot(x1 - x0, y1 - y0)) ** 2
    pts = mesh.vertices[np.concatenate(mesh.stroke_vertices)]
    src = pts[np.argmin(pts[:, 0])]  # the leftmost stroke sample
    for tag, kind in (("cotan", "cotan"), ("default", "intrinsic")):
        res = heat(as_domain(mesh, laplacian=kind), src, t)
        u = np.concatenate(res.strokes)
        reached = float(np.mean(u > 1e-3 * u.max()))
        print(
            f"{name} heat ({tag}): min u = {res.u.min():.3g} (>= 0), total {res.total_heat:.9f}, "
            f"share of stroke samples above 1e-3 of the peak {reached:.3f}"
        )
        fig = heat_figure(res, strokes=shape.strokes, title=f"{name}: heat, {tag} Laplacian")
        save(fig, f"operators_heat_{Path(name).stem}_{tag}.png")


def harmonic_pictures(name: str) -> None:
    shape = shape_of(name)
    mesh = shape.triangulate()
    pts = np.concatenate([s for s in shape.strokes if len(s)])
    c = np.array([pts[np.argmin(pts[:, 1])], pts[np.argmax(pts[:, 1])]])  # top, bottom
    for tag, kw in (
        ("point_cotan", {"radius": 0.0, "laplacian": "cotan"}),
        ("disc_default", {}),
    ):
        dom_kw = {"laplacian": kw.pop("laplacian", "intrinsic")}
        dom = as_domain(mesh, **dom_kw)
        dom.info["alpha"] = shape.alpha
        res = harmonic_interpolation(dom, c, [0.0, 1.0], **kw)
        u = np.concatenate(res.strokes)
        u = u[np.isfinite(u)]
        q1, q3 = np.percentile(u, [25, 75])
        q5, q95 = np.percentile(u, [5, 95])
        print(
            f"{name} harmonic ({tag}): middle half of the stroke values in [{q1:.3f}, "
            f"{q3:.3f}], 90% in [{q5:.3f}, {q95:.3f}]; range [{u.min():.3g}, {u.max():.3g}]"
        )
        fig = harmonic_figure(res, strokes=shape.strokes, title=f"{name}: harmonic, {tag}")
        save(fig, f"operators_harmonic_{Path(name).stem}_{tag}.png")


def arap_pictures(name: str) -> None:
    shape = shape_of(name)
    pts = np.concatenate([s for s in shape.strokes if len(s)])
    x0, y0, x1, y1 = shape.bbox
    diag = math.hypot(x1 - x0, y1 - y0)
    top, bottom = pts[np.argmin(pts[:, 1])], pts[np.argmax(pts[:, 1])]
    handles = [(top, top + np.array([0.15 * diag, 0.0]))]
    for fill in (False, True):
        res = deform_sketch(shape, handles, [bottom], radius=3 * shape.step, fill_holes=fill)
        e = res.energies
        tag = "filled" if fill else "holes"
        print(
            f"{name} ARAP ({tag}): energy {e[0]:.4g} -> {e[-1]:.4g}, largest rise "
            f"{max(np.diff(e).max(), 0):.3g}, flipped {res.flipped}/{res.mesh.n_triangles}, "
            f"pieces without a handle {res.floating_pieces}, sub-resolution vertices "
            f"{res.carried_vertices}, {len(e) - 1} iterations"
        )
        save(
            deform_figure(res, title=f"{name}: ARAP ({tag})"),
            f"operators_arap_{Path(name).stem}_{tag}.png",
        )


if __name__ == "__main__":
    warnings.simplefilter("ignore")
    OUT.mkdir(exist_ok=True)
    if os.environ.get("ONLY") == "arap":  # ONLY=arap: the ARAP pictures alone
        arap_pictures("Rabbit_05.svg")
        arap_pictures("Witch_08.svg")
        sys.exit(0)
    modes("Art_freeform_DR_05_norm_full.svg")
    modes("fish.svg", k=3)
    heat_pictures("fish.svg")
    harmonic_pictures("Penguin.svg")
    arap_pictures("Rabbit_05.svg")
    arap_pictures("Witch_08.svg")
