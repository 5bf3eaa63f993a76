"""The shape against the Delaunay floor: our like-for-like shape time over Triangle's plain
Delaunay triangulation of the same samples, per reference sketch.

Run (from the repository root; needs ../shared and the ``triangle`` package)::

    python benches/delaunay_floor.py [--repeat 3] [--only DR_05] [--json out.json]

For every reference sketch of the original code (``reference/original_cpp/*.json`` and
``supplementary_sa_cluster/*.json``: their ``curves`` at their ``alpha``), in the same
process and interleaved (shape, Delaunay, shape, Delaunay, ...), the best of ``--repeat``
runs of

- ``alpha_contours(curves, alpha=alpha, preprocess=False)`` (default options), and
- ``triangle.triangulate({"vertices": unique_pts}, "Q")``, ``unique_pts`` the distinct
  input samples (``np.unique(..., axis=0)``; the array is built outside the timing).

Prints, per sketch, the samples, both times, their ratio and the shape's per-stage
``timings`` of its best run; then the median and the maximum ratio, against the targets
of issue 17 (median <= 4, every sketch <= 6). The load average is printed at the start and
the end: the machine is shared, so only the ratios of one run are comparable. On a loaded
machine the wall-clock ratio is biased against the shape: a 2 ms Delaunay often runs within
one time slice, a 50 ms shape is preempted many times; so the ratio of CPU times
(``time.process_time``: every thread of the process, so the shape's helper threads count
too and its parallelism does not help it) is printed as well.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT / "python"))  # after PYTHONPATH: another build can be timed
SHARED = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
REF = SHARED / "reference" / "original_cpp"
STAGES = ("alpha", "intersections", "snap", "gaps", "arrangement", "ball", "contours")
TARGET_MEDIAN, TARGET_MAX = 4.0, 6.0


def reference_files() -> list[Path]:
    """The reference JSONs that carry curves and an alpha."""
    files = sorted(REF.glob("*__*.json")) + sorted(
        (REF / "supplementary_sa_cluster").glob("*.json")
    )
    out = []
    for f in files:
        d = json.loads(f.read_text())
        if isinstance(d, dict) and d.get("curves") and d.get("alpha"):
            out.append(f)
    return out


def loadavg() -> str:
    return " ".join(f"{v:.1f}" for v in os.getloadavg())


def measure(path: Path, repeat: int) -> dict:
    """Best-of-``repeat`` times (s) of the shape and of Triangle's Delaunay, interleaved."""
    import triangle

    import alphacontours as ac

    ref = json.loads(path.read_text())
    curves = [np.asarray(c, dtype=np.float64) for c in ref["curves"]]
    alpha = float(ref["alpha"])
    unique_pts = np.unique(np.concatenate(curves), axis=0)
    best_shape, best_tri, best_timings = float("inf"), float("inf"), {}
    cpu_shape, cpu_tri = float("inf"), float("inf")
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        shape = ac.alpha_contours(curves, alpha=alpha, preprocess=False)
        t, c = time.perf_counter() - t0, time.process_time() - c0
        cpu_shape = min(cpu_shape, c)
        if t < best_shape:
            best_shape, best_timings = t, dict(shape.timings)
        c0, t0 = time.process_time(), time.perf_counter()
        tri = triangle.triangulate({"vertices": unique_pts}, "Q")
        best_tri = min(best_tri, time.perf_counter() - t0)
        cpu_tri = min(cpu_tri, time.process_time() - c0)
    return {
        "sketch": ref.get("id", path.stem),
        "samples": int(sum(len(c) for c in curves)),
        "unique": len(unique_pts),
        "triangles": len(tri["triangles"]),
        "alpha": alpha,
        "t_shape": best_shape,
        "t_delaunay": best_tri,
        "ratio": best_shape / best_tri,
        "cpu_shape": cpu_shape,
        "cpu_delaunay": cpu_tri,
        "cpu_ratio": cpu_shape / max(cpu_tri, 1e-6),
        "timings": best_timings,
        "area": shape.area,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="best of N (default 3)")
    ap.add_argument("--only", default=None, help="only sketches whose name contains this")
    ap.add_argument("--json", default=None, help="also write the rows to this JSON file")
    ap.add_argument(
        "--dump-curves",
        default=None,
        metavar="DIR",
        help="write each sketch's curves as DIR/<name>_curves.m (the original's format, for "
        "`cargo run --release --example profile -- DIR/<name>_curves.m ALPHA`) and exit",
    )
    args = ap.parse_args()
    if not REF.is_dir():
        print(f"no reference data at {REF}: nothing to do")
        return 0
    files = reference_files()
    if args.only:
        files = [f for f in files if args.only in f.name]
    if args.dump_curves:
        out = Path(args.dump_curves)
        out.mkdir(parents=True, exist_ok=True)
        for f in files:
            ref = json.loads(f.read_text())
            name = f.stem.split("__")[-1]
            lines = [f"nCurves\n{len(ref['curves'])}\n"]
            for i, c in enumerate(ref["curves"]):
                flat = " ".join(repr(float(v)) for p in c for v in p)
                lines.append(f"curve{i + 1}\n{len(c)}\n{flat}\n")
            (out / f"{name}_curves.m").write_text("".join(lines))
            print(f"{out / name}_curves.m  alpha {float(ref['alpha'])!r}")
        return 0
    load0 = loadavg()
    cmd = "python benches/delaunay_floor.py" + "".join(f" {a}" for a in sys.argv[1:])
    print(
        f"`{cmd}` on {platform.node()} ({platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs); load average {load0} at the start\n"
    )
    print("| sketch | samples | shape ms | Delaunay ms | ratio | " + " | ".join(STAGES) + " |")
    print("|---|---|---|---|---|" + "---|" * len(STAGES))
    rows = []
    for f in files:
        r = measure(f, args.repeat)
        rows.append(r)
        tm = r["timings"]
        print(
            f"| {r['sketch']} | {r['samples']} | {1e3 * r['t_shape']:.1f} | "
            f"{1e3 * r['t_delaunay']:.1f} | {r['ratio']:.2f} | {r['cpu_ratio']:.2f} | "
            + " | ".join(f"{1e3 * tm.get(s, float('nan')):.1f}" for s in STAGES)
            + " |",
            flush=True,
        )
    ratios = [r["ratio"] for r in rows]
    med, mx = statistics.median(ratios), max(ratios)
    worst = max(rows, key=lambda r: r["ratio"])["sketch"]
    print(f"\n{len(rows)} sketches; load average {loadavg()} at the end (start {load0})")
    print(
        f"median ratio {med:.2f} (target <= {TARGET_MEDIAN:g}: "
        f"{'met' if med <= TARGET_MEDIAN else 'NOT met'})"
    )
    print(
        f"max ratio {mx:.2f} on {worst} (target <= {TARGET_MAX:g}: "
        f"{'met' if mx <= TARGET_MAX else 'NOT met'})"
    )
    cpu = [r["cpu_ratio"] for r in rows]
    print(
        f"CPU-time ratio (process_time, all threads; immune to preemption but counts the "
        f"shape's helper threads): median {statistics.median(cpu):.2f}, max {max(cpu):.2f}"
    )
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {"load": [load0, loadavg()], "median": med, "max": mx, "rows": rows}, indent=1
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
