"""The eigensolver's fill-reducing order alone: SuperLU's (``spilu``'s ``perm_c``, as
``LDLFactor(ordering="superlu")``) against the core's port of it
(``_core.minimum_degree_order``, the default), on the matrices ``eigenpairs`` factorises
(issue 17, item 2).

Run (from the repository root)::

    PYTHONPATH=python python benches/ordering.py [--repeat 7] [--cases gen25k,Witch_08,DR_05]

For each case's mesh (``benches/operators_floor.py``'s cases), on the largest piece's
``L - sigma M`` (as ``eigenpairs``: the default Laplacian, lumped mass), best of
``--repeat`` wall times, the two measured alternately in one loop:

* ``spilu``: the ILU that drops every entry, then ``argsort(perm_c)`` (what the eigensolver
  ran before); ``core``: ``sum_duplicates`` then ``_core.minimum_degree_order``;
* ``factor``: ``LDLFactor`` with either order (the order plus the numeric ``L D L^T``);
* ``same``: whether the two orders are the same permutation (they must be).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
sys.path.insert(0, str(ROOT / "benches"))


def shifted_matrix(case: str):
    """The largest piece's ``L - sigma M`` of the case's default mesh (as
    ``benches/eigensolver_floor.py``)."""
    import numpy as np
    from operators_floor import make_shape
    from scipy.sparse.csgraph import connected_components

    from alphacontours import operators as ops

    mesh = make_shape(case)().triangulate()
    L, M = ops.laplacian(mesh)
    _, comp = connected_components(L, directed=False)
    big = np.flatnonzero(comp == np.argmax(np.bincount(comp)))
    Lb, Mb = L[big][:, big].tocsc(), M[big][:, big].tocsc()
    sigma = -0.1 / float(Mb.sum())
    return (Lb - sigma * Mb).tocsc()


def run_case(case: str, repeat: int) -> dict:
    import numpy as np
    import scipy.sparse as sp

    from alphacontours import _eigensolver as es

    H = shifted_matrix(case)

    def canonical():
        A = sp.csc_matrix(H, copy=True)
        A.sum_duplicates()
        return A

    def spilu_order():
        return es.minimum_degree_order(canonical(), "superlu")

    def core_order():
        return es.minimum_degree_order(canonical(), "core")

    runs = {
        "spilu": spilu_order,
        "core": core_order,
        "factor_spilu": lambda: es.LDLFactor(H.copy(), ordering="superlu"),
        "factor_core": lambda: es.LDLFactor(H.copy(), ordering="core"),
    }
    best = {name: float("inf") for name in runs}
    out = {}
    for _ in range(repeat):  # alternate: the machine is shared and noisy
        for name, f in runs.items():
            t = time.perf_counter()
            out[name] = f()
            best[name] = min(best[name], time.perf_counter() - t)
    best.update(case=case, n=H.shape[0], nnz=H.nnz)
    best["same"] = bool(np.array_equal(out["spilu"], out["core"]))
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--cases", default="gen25k,Witch_08,DR_05")
    a = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}")
    print(f"load average before: {os.getloadavg()[0]:.2f}\n")
    print(f"wall ms, best of {a.repeat}, on the largest piece's L - sigma M\n")
    print(
        "| case | n | nnz | spilu order | core order | ratio | LDLFactor spilu | LDLFactor core "
        "| ratio | same |"
    )
    print("|" + "---|" * 10)
    for case in a.cases.split(","):
        r = run_case(case, a.repeat)
        ms = {k: 1e3 * r[k] for k in ("spilu", "core", "factor_spilu", "factor_core")}
        print(
            f"| {case} | {r['n']} | {r['nnz']} | {ms['spilu']:.1f} | {ms['core']:.1f} "
            f"| {r['spilu'] / r['core']:.1f}x | {ms['factor_spilu']:.1f} | {ms['factor_core']:.1f} "
            f"| {r['factor_spilu'] / r['factor_core']:.2f}x | {'yes' if r['same'] else 'NO'} |",
            flush=True,
        )
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
