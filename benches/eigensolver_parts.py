"""Where the time of ``eigenpairs(mesh, 50)`` goes, before and after the Lanczos solver
(issue 17, item 2).

Run (from the repository root)::

    PYTHONPATH=python python benches/eigensolver_parts.py [--k 50] [--repeat 2]
        [--cases DR_05,Witch_08,gen25k]

For the largest piece of each case's default operators (``laplacian(mesh)``), CPU time
(``time.process_time``, less sensitive to other jobs than wall time), best of
``--repeat``, single-threaded BLAS as in ``eigenpairs``:

* ``factor``: SuperLU of ``L - sigma M`` (the ``L D L^T`` of both solvers) and the size of
  its ``L``;
* ``arpack``: the previous solver, ARPACK's ``eigsh`` on ``M^1/2 (L - sigma M)^-1 M^1/2``
  (``ncv = 2 k + 1``, ``tol = 0``), split into its SuperLU solves and ARPACK's own work
  (Lanczos steps, re-orthogonalisation, implicit restarts, Ritz vectors);
* ``lanczos``: ``_eigensolver.largest_eigenpairs`` (``tol = 1e-12``), split into its solves
  (``_core.LdlFactor``) and the rest (Gram-Schmidt in the ``M`` inner product, Ritz
  values and vectors);
* the largest eigenvalue difference and subspace angle between the two.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
sys.path.insert(0, str(ROOT / "benches"))


def best_cpu(f, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t = time.process_time()
        out = f()
        times.append(time.process_time() - t)
    return min(times), out


def run_case(case: str, k: int, repeat: int) -> dict:
    import numpy as np
    import scipy.linalg as sla
    import scipy.sparse.linalg as spla
    from operators_floor import make_shape
    from scipy.sparse.csgraph import connected_components

    from alphacontours import operators as ops
    from alphacontours._eigensolver import LDLFactor, largest_eigenpairs
    from alphacontours._linalg import single_threaded_blas

    mesh = make_shape(case)().triangulate()
    L, M = ops.laplacian(mesh)
    n_comp, comp = connected_components(L, directed=False)
    big = np.flatnonzero(comp == np.argmax(np.bincount(comp)))
    Lb, Mb = L[big][:, big].tocsc(), M[big][:, big].tocsc()
    n = len(big)
    kk = max(1, k - n_comp)  # non-zero pairs the largest piece needs (as eigenpairs)
    sigma = -0.1 / float(Mb.sum())
    H = (Lb - sigma * Mb).tocsc()
    m = Mb.diagonal()
    out = {"case": case, "V": L.shape[0], "nnz_L": L.nnz, "pieces": n_comp, "n": n, "k": kk}
    with single_threaded_blas():
        t_fact, F = best_cpu(lambda: LDLFactor(H), repeat)
        out["factor"], out["nnz_factor"] = t_fact, F.nnz
        # ARPACK (the previous solver) on the standard form, SuperLU solves
        s = np.sqrt(m)
        u = s / np.linalg.norm(s)
        solve_t = [0.0]

        def matvec(y):
            t = time.process_time()
            y = np.ravel(y)
            y = y - u * (u @ y)
            z = s * F._lu.solve(s * y)
            z -= u * (u @ z)
            solve_t[0] += time.process_time() - t
            return z

        op = spla.LinearOperator((n, n), matvec=matvec, dtype=np.float64)

        def arpack():
            solve_t[0] = 0.0
            return spla.eigsh(op, k=kk, which="LA", ncv=2 * kk + 1, tol=0)

        t_ar, (mu0, y0) = best_cpu(arpack, repeat)
        out["arpack"], out["arpack_solves"] = t_ar, solve_t[0]
        # the Lanczos solver, in the factor's order as in eigenpairs
        q = F.order
        md = m[q][:, None]
        one = np.ones((n, 1))
        w1 = (md * one)[:, 0] / float(m.sum())
        lz_t = [0.0]

        def apply(X):
            t = time.process_time()
            Y = F.solve_ordered(md * X)
            lz_t[0] += time.process_time() - t
            return Y

        def lanczos():
            lz_t[0] = 0.0
            return largest_eigenpairs(
                apply, lambda X: md * X, n, kk, project=lambda X: X - one * (w1 @ X)
            )

        t_lz, (mu1, xq) = best_cpu(lanczos, repeat)
        out["lanczos"], out["lanczos_solves"] = t_lz, lz_t[0]
    x1 = np.empty_like(xq)
    x1[q] = xq
    lam0 = np.sort(sigma + 1 / mu0)
    lam1 = np.sort(sigma + 1 / mu1)
    out["dlam"] = float(np.max(np.abs(lam1 - lam0) / lam0))
    x0 = y0 / s[:, None]
    out["angle"] = float(np.max(sla.subspace_angles(s[:, None] * x0, s[:, None] * x1)))
    return out


def main() -> int:
    import os
    import platform

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--cases", default="DR_05,Witch_08,gen25k")
    a = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}")
    print(f"load average before: {os.getloadavg()[0]:.2f}\n")
    print(f"CPU seconds, best of {a.repeat}, largest piece, k = {a.k} requested\n")
    print(
        "| case | V | nnz(L) | pieces | piece n | pairs | nnz(factor) | factor "
        "| ARPACK (solves + own) | Lanczos (solves + rest) | speed-up | max rel dlam | angle |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for case in a.cases.split(","):
        r = run_case(case, a.k, a.repeat)
        ar, lz = r["arpack"], r["lanczos"]
        print(
            f"| {case} | {r['V']} | {r['nnz_L']} | {r['pieces']} | {r['n']} | {r['k']} | "
            f"{r['nnz_factor']} | {r['factor']:.3f} | {ar:.3f} ({r['arpack_solves']:.3f} + "
            f"{ar - r['arpack_solves']:.3f}) | {lz:.3f} ({r['lanczos_solves']:.3f} + "
            f"{lz - r['lanczos_solves']:.3f}) | {ar / lz:.2f} | {r['dlam']:.1e} | "
            f"{r['angle']:.1e} |",
            flush=True,
        )
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
