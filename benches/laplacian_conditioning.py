"""Conditioning of the Laplacians on every corpus sketch (issue 12; docs/operators.md).

For each sketch: the default mesh's vertex count and, for the plain cotangent Laplacian
and the default one (intrinsic Delaunay, mollified, necks widened), the largest diagonal
entry over the median one; also the smallest eigenvalue times the area of the first
non-trivial Neumann mode with both (``lambda * A``; ~1e-3 and below: a part hanging by
one stroke) and the largest share of that mode's energy on a single vertex.

    python benches/laplacian_conditioning.py [--no-eigs] > table.md
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from _corpus import sketch_files

import alphacontours as ac
from alphacontours.operators import eigenpairs, laplacian


def first_mode(mesh, kind: str) -> tuple[float, float]:
    from alphacontours.commands.eigs import mesh_components

    M = laplacian(mesh, kind)[1]
    nc = mesh_components(mesh)
    w, x = eigenpairs(mesh, nc + 1, laplacian=kind)
    j = int(np.flatnonzero(w > 0)[0])
    m = M.diagonal()
    e = m * x[:, j] ** 2
    return float(w[j] * m.sum()), float(e.max() / e.sum())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--no-eigs", action="store_true")
    args = ap.parse_args()
    print("| sketch | vertices | cotan max/median | default max/median |", end="")
    print(
        ""
        if args.no_eigs
        else " lambda*A cotan | lambda*A default | top vertex share cotan | default |"
    )
    print("|---|---:|---:|---:|" + ("" if args.no_eigs else "---:|---:|---:|---:|"))
    worst = 0.0
    for p in sketch_files():
        t0 = time.perf_counter()
        mesh = ac.alpha_contours(ac.load(p)).triangulate()
        r = []
        for kind in ("cotan", "intrinsic"):
            d = laplacian(mesh, kind)[0].diagonal()
            r.append(d.max() / np.median(d))
        worst = max(worst, r[1])
        row = f"| {p.parent.name}/{p.name} | {mesh.n_vertices} | {r[0]:.3g} | {r[1]:.3g} |"
        if not args.no_eigs:
            (a0, s0), (a1, s1) = first_mode(mesh, "cotan"), first_mode(mesh, "intrinsic")
            row += f" {a0:.3g} | {a1:.3g} | {s0:.3g} | {s1:.3g} |"
        print(row, flush=True)
        print(f"  {p.name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    print(f"\nlargest default ratio: {worst:.3g}")


if __name__ == "__main__":
    main()
