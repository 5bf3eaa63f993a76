"""Peak memory of one sketch end to end, in a fresh subprocess.

Run (from the repository root)::

    python benches/memory.py [SKETCH] [--k 10]

Default SKETCH: ``../shared/sketches/alphacontours-paper/Art_freeform_DR_05_norm_full.svg``
(the corpus' largest). The child process imports alphacontours, then loads the sketch,
computes its shape (defaults: automatic alpha, step 0.5 % of the bbox diagonal), meshes
it, builds the cotangent Laplacian and mass matrix, and computes ``k`` eigenpairs; after
each phase it records its peak RSS so far (``ru_maxrss``) and its current RSS
(``/proc/self/statm``). The parent reports the child's overall peak from ``os.wait4``.
Target: < 300 MB.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
SHARED = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
DEFAULT = SHARED / "sketches" / "alphacontours-paper" / "Art_freeform_DR_05_norm_full.svg"


def _rss_now_mb() -> float:
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError):
        return float("nan")


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux


def child(path: str, k: int) -> None:
    phases = []

    def mark(name: str, t0: float, **extra) -> None:
        phases.append(
            {"phase": name, "s": time.perf_counter() - t0, "peak_mb": _peak_mb(),
             "rss_mb": _rss_now_mb(), **extra}
        )  # fmt: skip

    t = time.perf_counter()
    import alphacontours as ac

    mark("python + import alphacontours", t)
    t = time.perf_counter()
    sk = ac.load(path)
    mark("load", t, strokes=sk.n_strokes, raw_samples=sk.n_samples)
    t = time.perf_counter()
    shape = ac.alpha_contours(sk)
    mark("alpha_contours", t, samples=sum(len(s) for s in shape.strokes), alpha=shape.alpha)
    t = time.perf_counter()
    try:
        mesh = shape.triangulate()
        note = "default"
    except ac.SketchError as e:  # a stroke sample outside the shape: measured anyway
        print(f"memory: triangulate(): {e}; retrying with outside='nearest'", file=sys.stderr)
        mesh = shape.triangulate(outside="nearest")
        note = "outside='nearest' (the default raised)"
    mark("triangulate", t, vertices=len(mesh.vertices), triangles=len(mesh.triangles), mode=note)
    t = time.perf_counter()
    L, M = ac.cotan_laplacian(mesh), ac.mass_matrix(mesh)
    mark("cotan_laplacian + mass_matrix", t, nnz=int(L.nnz), mass=float(M.sum()))
    t = time.perf_counter()
    evals, _ = ac.eigenpairs(mesh, k)
    mark(f"eigenpairs (k={k})", t, first=[float(v) for v in evals[:3]])
    print(json.dumps(phases))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sketch", nargs="?", default=str(DEFAULT))
    ap.add_argument("--k", type=int, default=10)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.sketch, args.k)
        return 0
    if not Path(args.sketch).exists():
        print(f"memory: no such sketch {args.sketch}", file=sys.stderr)
        return 2
    load0 = " ".join(Path("/proc/loadavg").read_text().split()[:3])
    t0 = time.perf_counter()
    cmd = [sys.executable, __file__, "--child", args.sketch, "--k", str(args.k)]
    with tempfile.TemporaryFile("w+") as fo, tempfile.TemporaryFile("w+") as fe:
        p = subprocess.Popen(cmd, stdout=fo, stderr=fe, text=True)
        _, status, ru = os.wait4(p.pid, 0)  # reaps the child: its own rusage
        p.returncode = os.waitstatus_to_exitcode(status)
        fo.seek(0), fe.seek(0)
        out, err = fo.read(), fe.read()
    wall = time.perf_counter() - t0
    if err.strip():
        print(err.strip(), file=sys.stderr)
    if os.waitstatus_to_exitcode(status) != 0:
        return 1
    phases = json.loads(out.strip().splitlines()[-1])
    peak = ru.ru_maxrss / 1024
    print(f"`python benches/memory.py{''.join(' ' + a for a in sys.argv[1:])}`: "
          f"{Path(args.sketch).name}, load average {load0}\n")  # fmt: skip
    print("| phase | s | peak RSS so far MB | RSS now MB | details |")
    print("|---|---|---|---|---|")
    for ph in phases:
        extra = {k: v for k, v in ph.items() if k not in ("phase", "s", "peak_mb", "rss_mb")}
        det = ", ".join(
            f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in extra.items()
        )
        print(
            f"| {ph['phase']} | {ph['s']:.3f} | {ph['peak_mb']:.0f} | {ph['rss_mb']:.0f} | {det} |"
        )
    base = phases[0]["peak_mb"]
    print(
        f"\npeak RSS of the process (os.wait4): {peak:.0f} MB (target < 300 MB); "
        f"{peak - base:.0f} MB above the interpreter with alphacontours imported "
        f"({base:.0f} MB); wall time {wall:.1f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
