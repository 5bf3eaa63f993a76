"""Scaling: time and peak memory from ~1k to 1M samples, on generated sketches.

Run (from the repository root)::

    python benches/scaling.py [--sizes 1000,3000,...,1000000] [--full 1000000]
                              [--plot docs/scaling.png] [--json out.json]

The sketches are generated, deterministically (seeded): random wiggly strokes (smooth
random turning, 80-300 samples each) and hatching groups (5-12 short parallel strokes),
sampled every 1 unit, spread over a square whose area grows with the sample count (a
constant density of about 0.15 samples per unit squared, so the local structure of the
drawing does not change with its size). ~70 % of the samples are in wiggly strokes.

Each size runs in a fresh subprocess (``--child``); its peak resident memory is the
``ru_maxrss`` of that child (``os.wait4``), which includes the interpreter, numpy and the
generated input (the child's RSS after the imports and after the generation are printed
too). The pipeline runs with ``preprocess=False`` on the generated curves (exactly N
input samples; the intersection points are still inserted) at a fixed alpha of 10
sample spacings (``--alpha``; the automatic alpha grows with the canvas, which would change
the local structure with the size). ``--full N``
adds one run through the whole pipeline: the same strokes 4x denser (3 points inserted on
every segment), resampled by our preprocessing at step 1.0, so that it sees about the same
N samples.

Prints a markdown table and the log-log slope of time vs samples (least squares over the
sizes >= 10k), and draws ``docs/scaling.png``. Target: 1M samples in < 15 s and < 2 GB.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT / "python"))  # after PYTHONPATH: another build can be timed

DENSITY = 0.15  # samples per unit squared
SPACING = 1.0  # sample spacing of the generated curves
DEFAULT_SIZES = (1_000, 3_000, 10_000, 30_000, 100_000, 300_000, 1_000_000)


def generate(n_target: int, seed: int = 0) -> list:
    """Curves (list of (n_i, 2) float arrays) with exactly ``n_target`` samples in total,
    sampled every ``SPACING`` units."""
    import numpy as np

    rng = np.random.default_rng(seed)
    side = math.sqrt(n_target / DENSITY) * SPACING
    curves: list = []
    total = 0

    def add(points: np.ndarray) -> None:
        nonlocal total
        take = min(len(points), n_target - total)
        if take >= 2:
            curves.append(np.ascontiguousarray(points[:take]))
            total += take

    while n_target - total >= 2:
        start = rng.uniform(0, side, 2)
        if rng.random() < 0.7:  # a wiggly stroke
            m = int(rng.integers(80, 301))
            turn = np.convolve(rng.normal(0, 0.08, m), np.ones(15) / 15, mode="same")
            heading = rng.uniform(0, 2 * np.pi) + np.cumsum(turn)
            steps = np.stack([np.cos(heading), np.sin(heading)], axis=1) * SPACING
            add(start + np.cumsum(steps, axis=0))
        else:  # hatching: parallel short strokes
            k = int(rng.integers(5, 13))
            theta = rng.uniform(0, np.pi)
            d = np.array([np.cos(theta), np.sin(theta)])
            nrm = np.array([-d[1], d[0]])
            for j in range(k):
                m = int(rng.integers(20, 61))
                t = np.arange(m) * SPACING
                base = start + nrm * (3.0 * j + rng.normal(0, 0.3)) + d * rng.normal(0, 2.0)
                add(base + t[:, None] * d + rng.normal(0, 0.05, (m, 2)))
                if n_target - total < 2:
                    break
    if total < n_target:  # one sample short: extend the last curve by one step
        c = curves[-1]
        curves[-1] = np.vstack([c, 2 * c[-1] - c[-2]])
    return curves


def densify(curves: list, factor: int) -> list:
    """The same polylines with ``factor - 1`` points inserted on every segment."""
    import numpy as np

    out = []
    for c in curves:
        t = np.arange((len(c) - 1) * factor + 1) / factor
        i = np.minimum(t.astype(int), len(c) - 2)
        f = (t - i)[:, None]
        out.append(c[i] * (1 - f) + c[i + 1] * f)
    return out


def rss_kb() -> int:
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def child(n: int, mode: str, alpha: float | None) -> None:
    import numpy as np  # noqa: F401

    import alphacontours as ac

    rss_import = rss_kb()
    t0 = time.perf_counter()
    strokes = generate(n)
    if mode == "full":
        strokes = densify(strokes, 4)
    t_gen = time.perf_counter() - t0
    rss_gen = rss_kb()
    n_in = int(sum(len(c) for c in strokes))
    t0 = time.perf_counter()
    if mode == "full":
        shape = ac.alpha_contours(ac.Sketch.from_polylines(strokes), alpha=alpha, step=SPACING)
    else:
        shape = ac.alpha_contours(strokes, alpha=alpha, preprocess=False)
    t_call = time.perf_counter() - t0
    print(
        json.dumps(
            {
                "n": n,
                "mode": mode,
                "n_input": n_in,
                "n_curves": len(strokes),
                "samples": int(sum(len(s) for s in shape.strokes)),
                "alpha": shape.alpha,
                "n_contours": len(shape.contours),
                "t_generate": t_gen,
                "t_call": t_call,
                "timings": shape.timings,
                "rss_import_kb": rss_import,
                "rss_generated_kb": rss_gen,
            }
        )
    )


def run_child_wait4(n: int, mode: str, alpha: str, timeout: float) -> dict:
    """One size in a fresh subprocess: its report and its exact peak RSS (``os.wait4``)."""
    cmd = [sys.executable, __file__, "--child", str(n), "--mode", mode, "--alpha", alpha]
    t0 = time.perf_counter()
    out_path = Path(f"/tmp/alphacontours-scaling-{os.getpid()}-{n}-{mode}.json")
    with open(out_path, "w") as out_f:
        p = subprocess.Popen(cmd, stdout=out_f, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + timeout
        while True:
            pid, status, ru = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() > deadline:
                p.kill()
                os.wait4(p.pid, 0)
                return {"n": n, "mode": mode, "error": f"timeout after {timeout:.0f} s"}
            time.sleep(0.05)
    p.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - t0
    err = p.stderr.read() if p.stderr else ""
    text = out_path.read_text()
    out_path.unlink(missing_ok=True)
    if p.returncode != 0:
        lines = err.strip().splitlines()
        return {"n": n, "mode": mode, "error": lines[-1] if lines else f"exit {p.returncode}"}
    d = json.loads(text.strip().splitlines()[-1])
    d["wall_process"] = wall
    d["peak_rss_kb"] = int(ru.ru_maxrss)
    return d


def slope(xs: list[float], ys: list[float]) -> float:
    lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    num = sum((a - mx) * (b - my) for a, b in zip(lx, ly))
    den = sum((a - mx) ** 2 for a in lx)
    return num / den if den else float("nan")


def plot(rows: list[dict], full: list[dict], path: Path, fit: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if "error" not in r]
    x = [r["samples"] for r in ok]
    t = [r["t_call"] for r in ok]
    m = [r["peak_rss_kb"] / 1024 for r in ok]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.loglog(x, t, "o-", label="alpha_contours (preprocess=False)")
    if full:
        a1.loglog(
            [r["samples"] for r in full], [r["t_call"] for r in full], "s", label="full pipeline"
        )
    if len(x) >= 2:
        ref = [t[-1] * (xi / x[-1]) for xi in x]
        a1.loglog(x, ref, ":", color="gray", label="slope 1")
    a1.axhline(15, color="red", lw=0.8, ls="--", label="target 15 s")
    a1.set_xlabel("samples (after intersection insertion)")
    a1.set_ylabel("time (s)")
    a1.set_title(f"time, log-log slope {fit:.2f} (>= 10k)")
    a1.legend(fontsize=8)
    a1.grid(True, which="both", alpha=0.3)
    a2.loglog(x, m, "o-", label="peak RSS of the process")
    if full:
        a2.loglog(
            [r["samples"] for r in full],
            [r["peak_rss_kb"] / 1024 for r in full],
            "s",
            label="full pipeline",
        )
    a2.axhline(2048, color="red", lw=0.8, ls="--", label="target 2 GB")
    a2.set_xlabel("samples")
    a2.set_ylabel("peak RSS (MB)")
    a2.set_title("peak memory")
    a2.legend(fontsize=8)
    a2.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def loadavg() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--mode", default="lfl", help=argparse.SUPPRESS)
    ap.add_argument("--sizes", default=",".join(map(str, DEFAULT_SIZES)))
    ap.add_argument("--full", default="1000000", help="sizes for the full-pipeline run ('' none)")
    ap.add_argument("--plot", default=str(ROOT / "docs" / "scaling.png"))
    ap.add_argument("--json", default=None)
    ap.add_argument("--timeout", type=float, default=900)
    ap.add_argument(
        "--dump",
        default=None,
        metavar="N:PATH",
        help="write the generated sketch of N samples as an original-style X_curves.m file "
        "(for `cargo run --release --example profile -- PATH 10`) and exit",
    )
    ap.add_argument(
        "--alpha",
        default="10",
        help="alpha radius (default 10 = 10 sample spacings, the automatic alpha of the "
        "small sizes; 'auto': automatic, which grows with the canvas since its rays are "
        "3%% of the bbox diagonal)",
    )
    args = ap.parse_args()
    if args.dump:
        n, path = args.dump.split(":", 1)
        curves = generate(int(n))
        with open(path, "w") as f:
            f.write(f"nCurves\n{len(curves)}\n")
            for i, c in enumerate(curves):
                flat = " ".join(repr(float(v)) for v in c.reshape(-1))
                f.write(f"curve{i + 1}\n{len(c)}\n{flat}\n")
        return 0
    if args.child is not None:
        child(args.child, args.mode, None if args.alpha == "auto" else float(args.alpha))
        return 0
    sizes = [int(s) for s in args.sizes.split(",") if s]
    fulls = [int(s) for s in args.full.split(",") if s]
    rows, full = [], []
    load0 = loadavg()
    for n in sizes:
        r = run_child_wait4(n, "lfl", args.alpha, args.timeout)
        r["load"] = loadavg()
        rows.append(r)
        print(
            f"scaling: {n}: {r.get('t_call', r.get('error'))} (load {r['load']})", file=sys.stderr
        )
    for n in fulls:
        r = run_child_wait4(n, "full", args.alpha, args.timeout)
        r["load"] = loadavg()
        full.append(r)
        print(f"scaling full: {n}: {r.get('t_call', r.get('error'))}", file=sys.stderr)
    ok = [r for r in rows if "error" not in r]
    big = [r for r in ok if r["samples"] >= 10_000] or ok
    fit = slope([r["samples"] for r in big], [r["t_call"] for r in big]) if len(big) >= 2 else 0
    fit_all = slope([r["samples"] for r in ok], [r["t_call"] for r in ok]) if len(ok) >= 2 else 0
    stages = ("preprocess", "alpha", "intersections", "snap", "gaps", "arrangement", "ball",
              "contours", "manifold")  # fmt: skip
    cmd = "python benches/scaling.py" + "".join(f" {a}" for a in sys.argv[1:])
    print(f"\n`{cmd}`; load average {load0} at the start, {loadavg()} at the end.\n")
    print(
        "| mode | input samples | samples | alpha | time s | "
        + " | ".join(stages)
        + " | peak RSS MB | RSS after import / input MB | load |"
    )
    print("|---|---|---|---|---|" + "---|" * len(stages) + "---|---|---|")
    for r in rows + full:
        if "error" in r:
            print(f"| {r['mode']} | {r['n']} | error: {r['error']} |")
            continue
        tm = r["timings"]
        print(
            f"| {'preprocess=False' if r['mode'] == 'lfl' else 'full pipeline'} | "
            f"{r['n_input']} | {r['samples']} | {r['alpha']:.3g} | {r['t_call']:.3f} | "
            + " | ".join(f"{tm.get(s, float('nan')):.3f}" for s in stages)
            + f" | {r['peak_rss_kb'] / 1024:.0f} | {r['rss_import_kb'] / 1024:.0f} / "
            f"{r['rss_generated_kb'] / 1024:.0f} | {r['load']} |"
        )
    print(f"\nlog-log slope of time vs samples: {fit:.3f} (sizes >= 10k), {fit_all:.3f} (all)")
    if args.plot and ok:
        plot(ok, [r for r in full if "error" not in r], Path(args.plot), fit)
        print(f"plot: {args.plot}")
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": rows, "full": full, "slope": fit}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
