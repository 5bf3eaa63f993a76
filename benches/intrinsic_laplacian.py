"""The default (intrinsic) Laplacian: the Rust core against robust_laplacian.

Run (from the repository root)::

    PYTHONPATH=python python benches/intrinsic_laplacian.py [--repeat 5]
        [--cases DR_05,Witch_08,gen25k] [--mollify 1e-3]

For every case (``benches/operators_floor.py``'s shapes, meshed once), best of
``--repeat``, the two timed alternately in one process:

* ``robust``: ``laplacian(mesh, necks="keep", backend="robust_laplacian")`` (the package,
  plus the symmetrisation and exact row sums the package adds);
* ``rust``: ``laplacian(mesh, necks="keep", backend="rust")`` (the core and the CSR
  wrapping); ``core``: ``_core.intrinsic_laplacian`` alone;
* ``necks``: ``necks.neck_wires(mesh)`` (added by the default ``necks="widen"``).

Also printed: flips, ``max |L_rust - L_robust| / max |L|`` and whether ``M`` is equal.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
sys.path.insert(0, str(ROOT / "benches"))


def main() -> int:
    import numpy as np
    from operators_floor import make_shape

    from alphacontours import _core
    from alphacontours.necks import neck_wires
    from alphacontours.operators import laplacian

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cases", default="DR_05,Witch_08,gen25k")
    ap.add_argument("--mollify", type=float, default=1e-3)
    a = ap.parse_args()
    mf = a.mollify
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}")
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    print(f"\n## Intrinsic Laplacian, mollify_factor = {mf}, best of {a.repeat} (ms)\n")
    print("| case | V | F | flips | robust | rust | core | ratio | necks | dL / L | M equal |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for case in a.cases.split(","):
        mesh = make_shape(case)().triangulate()
        v = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
        t = np.ascontiguousarray(mesh.triangles, dtype=np.int64)
        runs = {
            "robust": partial(
                laplacian, mesh, mollify_factor=mf, necks="keep", backend="robust_laplacian"
            ),
            "rust": partial(laplacian, mesh, mollify_factor=mf, necks="keep", backend="rust"),
            "core": partial(_core.intrinsic_laplacian, v, t, mf),
            "necks": partial(neck_wires, mesh),
        }
        best = dict.fromkeys(runs, float("inf"))
        out = {}
        for _ in range(a.repeat):
            for name, f in runs.items():
                t0 = time.perf_counter()
                out[name] = f()
                best[name] = min(best[name], time.perf_counter() - t0)
        (L, M), (L0, M0) = out["rust"], out["robust"]
        err = abs(L - L0).max() / abs(L0).max()
        same_m = bool((M.diagonal() == M0.diagonal()).all())
        ms = {k: 1e3 * x for k, x in best.items()}
        print(
            f"| {case} | {len(v)} | {len(t)} | {out['core']['flips']} | {ms['robust']:.1f} | "
            f"{ms['rust']:.1f} | {ms['core']:.1f} | {best['robust'] / best['rust']:.1f} | "
            f"{ms['necks']:.1f} | {err:.1e} | {same_m} |",
            flush=True,
        )
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
