"""From shape to operators, against the shape itself (issue 17, items 2 and 3).

Run (from the repository root)::

    PYTHONPATH=python python benches/operators_floor.py [--repeat 3] [--k 50]
        [--cases DR_05,Witch_08,gen25k] [--big 200000] [--json out.json]

For every case, in the same process and run, best of ``--repeat``:

* ``shape``: ``alpha_contours`` (corpus sketches: their defaults; generated drawings:
  ``preprocess=False`` at alpha = 10 sample spacings, as ``benches/scaling.py``);
* ``mesh``: ``shape.triangulate()`` (the default mesh);
* ``L``: ``cotan_laplacian(mesh)``, and ``laplacian(mesh)`` (the operators' default) when
  the package has one, timed apart;
* ``M``: ``mass_matrix(mesh)`` (lumped);
* ``eigs``: ``eigenpairs(mesh, k)`` (it builds its own matrices).

Prints per-step times and ``ratio = (mesh + L + M + eigs) / shape`` (target <= 1). The
25k-sample drawing (``gen25k``) is ``benches/scaling.py``'s generator at 25,000 samples
(seeded). ``--big N`` adds one run of N generated samples from shape to 20 eigenpairs in a
fresh subprocess, with its time per step and peak resident memory (``os.wait4``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
sys.path.insert(0, str(ROOT / "benches"))

SKETCHES = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared")) / "sketches"
CORPUS = {
    "DR_05": "alphacontours-paper/Art_freeform_DR_05_norm_full.svg",
    "Witch_08": "alphacontours-paper/Witch_08.svg",
}


def make_shape(case: str):
    """A function computing the case's shape."""
    import alphacontours as ac

    if case in CORPUS:
        sk = ac.load(SKETCHES / CORPUS[case])
        return lambda: ac.alpha_contours(sk)
    if case.startswith("gen"):
        from scaling import SPACING, generate

        n = int(case[3:].replace("k", "000"))
        curves = generate(n)
        return lambda: ac.alpha_contours(curves, alpha=10 * SPACING, preprocess=False)
    raise SystemExit(f"unknown case {case!r}")


def best(f, repeat: int):
    """``(best time, last result)`` of ``repeat`` calls."""
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


def run_case(case: str, repeat: int, k: int) -> dict:
    from alphacontours import operators as ops

    shape_of = make_shape(case)
    t_shape, shape = best(shape_of, repeat)
    t_mesh, mesh = best(shape.triangulate, repeat)
    t_cot, _ = best(lambda: ops.cotan_laplacian(mesh), repeat)
    default = getattr(ops, "laplacian", None)
    t_def = best(lambda: default(mesh), repeat)[0] if default is not None else None
    t_mass, _ = best(lambda: ops.mass_matrix(mesh), repeat)
    t_eigs, (w, _) = best(lambda: ops.eigenpairs(mesh, k), repeat)
    n_samples = int(sum(len(s) for s in shape.strokes))
    total = t_mesh + t_cot + t_mass + t_eigs
    return {
        "case": case,
        "samples": n_samples,
        "vertices": mesh.n_vertices,
        "triangles": mesh.n_triangles,
        "shape": t_shape,
        "mesh": t_mesh,
        "cotan_L": t_cot,
        "default_L": t_def,
        "M": t_mass,
        "eigs": t_eigs,
        "total": total,
        "ratio": total / t_shape,
        "lambda_max": float(w.max()),
    }


def big_child(n: int, k: int) -> None:
    import resource

    from scaling import SPACING, generate

    import alphacontours as ac
    from alphacontours import operators as ops

    out: dict = {"n": n, "k": k}
    curves = generate(n)
    out["rss_after_generate_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t = time.perf_counter()
    shape = ac.alpha_contours(curves, alpha=10 * SPACING, preprocess=False)
    out["shape"] = time.perf_counter() - t
    out["rss_after_shape_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t = time.perf_counter()
    mesh = shape.triangulate()
    out["mesh"] = time.perf_counter() - t
    out["rss_after_mesh_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t = time.perf_counter()
    ops.cotan_laplacian(mesh)
    ops.mass_matrix(mesh)
    out["L_M"] = time.perf_counter() - t
    t = time.perf_counter()
    ops.eigenpairs(mesh, k)
    out["eigs"] = time.perf_counter() - t
    out["samples"] = int(sum(len(s) for s in shape.strokes))
    out["vertices"] = mesh.n_vertices
    print(json.dumps(out))


def run_big(n: int, k: int) -> dict:
    cmd = [sys.executable, __file__, "--big-child", str(n), "--k", str(k)]
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    text = p.stdout.read() if p.stdout else ""
    err = p.stderr.read() if p.stderr else ""
    if os.waitstatus_to_exitcode(status) != 0:
        return {"n": n, "error": (err.strip().splitlines() or ["failed"])[-1]}
    d = json.loads(text.strip().splitlines()[-1])
    d["wall_process"] = wall
    d["peak_rss_mb"] = ru.ru_maxrss / 1024
    return d


def fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--k", type=int, default=50)
    ap.add_argument("--cases", default="DR_05,Witch_08,gen25k")
    ap.add_argument("--big", type=int, default=0, help="samples of the big run (0: none)")
    ap.add_argument("--big-k", type=int, default=20)
    ap.add_argument("--big-child", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    if a.big_child:
        big_child(a.big_child, a.k)
        return 0
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}")
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    print(f"\n## Shape to operators, best of {a.repeat}, k = {a.k} eigenpairs (seconds)\n")
    print("| case | samples | V | shape | mesh | cotan L | default L | M | eigs | total | ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for case in a.cases.split(","):
        r = run_case(case, a.repeat, a.k)
        rows.append(r)
        print(
            f"| {case} | {r['samples']} | {r['vertices']} | {fmt(r['shape'])} | "
            f"{fmt(r['mesh'])} | {fmt(r['cotan_L'])} | {fmt(r['default_L'])} | "
            f"{fmt(r['M'])} | {fmt(r['eigs'])} | {fmt(r['total'])} | {r['ratio']:.2f} |",
            flush=True,
        )
    big = None
    if a.big:
        big = run_big(a.big, a.big_k)
        print(f"\n## {a.big} generated samples, shape to {a.big_k} eigenpairs\n")
        print(json.dumps(big, indent=1))
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")
    if a.json:
        a.json.write_text(json.dumps({"rows": rows, "big": big}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
