"""The floor of ``eigenpairs(mesh, 50)``: what its parts cost, one by one (issue 17, item 2).

Run (from the repository root)::

    PYTHONPATH=python python benches/eigensolver_floor.py [--k 50] [--repeat 5]
        [--cases gen25k,Witch_08,DR_05]

For each case's mesh (``benches/operators_floor.py``'s cases), wall time, best of
``--repeat``, single-threaded BLAS as in ``eigenpairs``:

* ``shape`` and ``mesh + cotan L + M`` (the rest of the issue's ratio), ``budget`` =
  ``shape`` minus that rest: what ``eigs`` may cost for a ratio of 1;
* ``lap``: the default (intrinsic) ``laplacian(mesh)``, which ``eigenpairs`` builds;
* on the largest piece (``L - sigma M``, as ``eigenpairs``): ``factor``
  (``_eigensolver.LDLFactor``: the ordering and the ``L D L^T``), ``solve`` (one
  right-hand side, ms), and the Lanczos iteration for the pairs that piece needs:
  ``solves`` and its time split into solves, Gram-Schmidt (``GS``) and the Ritz step
  (``_eigensolver.STATS``);
* ``floor`` = ``factor + solves x solve``: the iteration cannot do with fewer solves at
  this tolerance, nor without the factor; ``floor + lap`` is that plus building the
  default Laplacian, to compare with ``budget``;
* ``RR``: the final Rayleigh-Ritz of ``eigenpairs`` on the piece, and ``eigs``:
  ``eigenpairs(mesh, k)`` end to end (all pieces, its own Laplacian).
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


def best(f, repeat: int):
    """``(best time, the result of the fastest call)``."""
    runs = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        runs.append((time.perf_counter() - t, out))
    return min(runs, key=lambda r: r[0])


def run_case(case: str, k: int, repeat: int) -> dict:
    import numpy as np
    from operators_floor import make_shape
    from scipy.sparse.csgraph import connected_components

    from alphacontours import _eigensolver as es
    from alphacontours import operators as ops
    from alphacontours._linalg import single_threaded_blas

    out: dict = {"case": case}
    shape_of = make_shape(case)
    out["shape"], shape = best(shape_of, repeat)
    t_mesh, mesh = best(shape.triangulate, repeat)
    t_cot = best(lambda: ops.cotan_laplacian(mesh), repeat)[0]
    t_m = best(lambda: ops.mass_matrix(mesh), repeat)[0]
    out["rest"] = t_mesh + t_cot + t_m
    out["budget"] = out["shape"] - out["rest"]
    out["lap"], (L, M) = best(lambda: ops.laplacian(mesh), repeat)
    n_comp, comp = connected_components(L, directed=False)
    big = np.flatnonzero(comp == np.argmax(np.bincount(comp)))
    Lb, Mb = L[big][:, big].tocsc(), M[big][:, big].tocsc()
    n = len(big)
    kk = max(1, k - n_comp)
    sigma = -0.1 / float(Mb.sum())
    H = (Lb - sigma * Mb).tocsc()
    out.update(V=L.shape[0], n=n, pairs=kk)
    with single_threaded_blas():
        out["factor"], F = best(lambda: es.LDLFactor(H), repeat)
        out["nnz_factor"] = F.nnz
        q = F.order
        md = Mb.diagonal()[q][:, None]
        b1 = np.random.default_rng(1).standard_normal((n, 1))
        out["solve"] = best(lambda: F.solve_ordered(b1), 4 * repeat)[0]
        one = np.ones((n, 1))
        w1 = md[:, 0] / float(md.sum())

        def run():
            _, xq = es.largest_eigenpairs(
                lambda X: F.solve_ordered(md * X),
                lambda X: md * X,
                n,
                kk,
                project=lambda X: X - one * (w1 @ X),
            )
            return xq, dict(es.STATS)

        out["lanczos"], (xq, out["stats"]) = best(run, repeat)
        x = np.empty_like(xq)
        x[q] = xq
        out["rr"] = best(lambda: ops._rayleigh_ritz(Lb, Mb, x, neumann=True), repeat)[0]
    out["floor"] = out["factor"] + out["stats"]["solves"] * out["solve"]
    out["eigs"] = best(lambda: ops.eigenpairs(mesh, k), repeat)[0]
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cases", default="gen25k,Witch_08,DR_05")
    a = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}")
    print(f"load average before: {os.getloadavg()[0]:.2f}\n")
    print(f"wall seconds, best of {a.repeat}, k = {a.k}; Lanczos on the largest piece\n")
    print(
        "| case | V | piece n | pairs | shape | mesh+L+M | budget | lap | factor | solve (ms) "
        "| solves | floor | floor+lap | Lanczos (solves/GS/Ritz) | RR | eigs |"
    )
    print("|" + "---|" * 16)
    for case in a.cases.split(","):
        r = run_case(case, a.k, a.repeat)
        st = r["stats"]
        print(
            f"| {case} | {r['V']} | {r['n']} | {r['pairs']} | {r['shape']:.3f} | "
            f"{r['rest']:.3f} | {r['budget']:.3f} | {r['lap']:.3f} | {r['factor']:.3f} | "
            f"{1e3 * r['solve']:.2f} | {st['solves']} | {r['floor']:.3f} | "
            f"{r['floor'] + r['lap']:.3f} | {r['lanczos']:.3f} ({st['t_solve']:.3f}/"
            f"{st['t_orth']:.3f}/{st['t_ritz']:.3f}) | {r['rr']:.3f} | {r['eigs']:.3f} |",
            flush=True,
        )
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
