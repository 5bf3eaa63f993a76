"""The paper's Table 2 on the whole corpus: our times beside the original C++ and the peers.

Run (from the repository root; ~5 minutes on 2 cores)::

    python benches/table2.py [--repeat 3] [--only SUBSTRING] [--no-supplementary]
                             [-o docs/table2.md]

For every ``.svg`` / ``.scap`` sketch of ``../shared/sketches`` (or
``$ALPHACONTOURS_SHARED/sketches``):

* **ours (default)**: ``alpha_contours(load(file))``: our preprocessing (step 0.5 % of the
  bounding-box diagonal), automatic alpha; strokes, samples, alpha, the per-stage times of
  ``shape.timings`` and the wall time of the call, best of ``--repeat``.
* **ours (like for like)**: the original's exact preprocessed curves at its alpha,
  ``alpha_contours(ref["curves"], alpha=ref["alpha"], preprocess=False)`` (``ref`` =
  ``reference/original_cpp/<source>__<stem>.json``; for the runs where the original
  crashed its alpha is printed with 6 digits only, the peers' full-precision value of the
  same formula, ``peers_python_alpha``, is used). Same samples as the original and the
  peers, so the ratios are like for like.
* **original C++**: ``wall_time_s`` and ``status`` of that JSON (``/usr/bin/time`` wall
  time of the binary with OpenMP on 2 threads: file reading and writing included).
* **peers** (``reference/peers/<source>__<stem>.json`` → ``primary``): the classical alpha
  shape (CGAL ``Alpha_shape_2`` build + edges), Triangle plain Delaunay and scipy
  Delaunay of the same samples.

Ratios: speed-up = original wall time / ours; "/ Triangle" = ours (like for like) /
Triangle plain Delaunay. Writes ``docs/table2.md`` (with the machine: lscpu model name,
nproc, load average before and after) and prints it.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

from _corpus import SHARED, SKETCHES, sketch_files  # noqa: E402

import alphacontours as ac  # noqa: E402

REF = SHARED / "reference"
STAGES = ("preprocess", "alpha", "intersections", "snap", "gaps", "arrangement", "ball", "contours")

#: Paper Table 2 (i9-9900K 3.6 GHz), matched to our files by name and stroke count.
PAPER_TABLE2 = {
    "Hummingbird_11.svg": ("Hummingbird", 5),
    "Body_cage_upd.svg": ("Muscular", 4),
    "Letter_A.svg": ("A", 4),
    "Dragon4.svg": ("Dragon", 16),
    "Witch_08.svg": ("Witch", 12),
    "Art_freeform_DR_05_norm_full.svg": ("Girl with a blanket", 114),
    "Kettle_simp.svg": ("Kettle", 8),
    "Toucan.svg": ("Toucan", 3),
    "Fox_07.svg": ("Fox", 7),
    "Rabbit_05.svg": ("Rabbit", 3),
}


def machine() -> dict[str, str]:
    model = platform.processor() or "?"
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout
        for line in out.splitlines():
            if line.lower().startswith("model name"):
                model = line.split(":", 1)[1].strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return {"model": model, "nproc": str(os.cpu_count()), "python": platform.python_version()}


def loadavg() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"


def corpus(supplementary: bool) -> list[Path]:
    return [p for p in sketch_files() if supplementary or "_SA_cluster" not in p.name]


def reference(kind: str, path: Path) -> dict | None:
    """``reference/<kind>/[supplementary_sa_cluster/]<source>__<stem>[__<ext>].json``."""
    src, stem, ext = path.parent.name, path.stem, path.suffix.lstrip(".")
    for folder in (REF / kind, REF / kind / "supplementary_sa_cluster"):
        for name in (f"{src}__{stem}__{ext}.json", f"{src}__{stem}.json"):
            p = folder / name
            if p.exists():
                d = json.loads(p.read_text())
                if d.get("ext", f".{ext}") == f".{ext}":
                    return d
    return None


def best_of(n: int, fn):
    """(best wall time, result of the best run)."""
    best, res = float("inf"), None
    for _ in range(n):
        t0 = time.perf_counter()
        r = fn()
        dt = time.perf_counter() - t0
        if dt < best:
            best, res = dt, r
    return best, res


def measure(path: Path, repeat: int) -> dict:
    row: dict = {"source": path.parent.name, "file": path.name}
    sk = ac.load(path)
    row["strokes"] = sk.n_strokes
    try:
        t, shape = best_of(repeat, lambda: ac.alpha_contours(sk))
        row.update(
            samples=sum(len(s) for s in shape.strokes),
            alpha=shape.alpha,
            ours_s=t,
            stages={k: shape.timings.get(k) for k in STAGES},
        )
    except Exception as e:  # reported, not fatal
        row["ours_error"] = f"{type(e).__name__}: {e}"
    orig = reference("original_cpp", path)
    peers = reference("peers", path)
    if orig is not None:
        row["orig_s"] = orig.get("wall_time_s")
        row["orig_status"] = orig.get("status")
        row["orig_samples"] = orig.get("n_samples")
        alpha = orig.get("alpha") if orig.get("status") == "ok" else None
        alpha = alpha or orig.get("peers_python_alpha") or orig.get("alpha")
        curves = orig.get("curves") or []
        row["lfl_alpha"] = alpha
        if curves and alpha:
            try:
                t, shape = best_of(
                    repeat,
                    lambda: ac.alpha_contours(curves, alpha=alpha, preprocess=False),
                )
                row["lfl_s"] = t
                row["lfl_samples_in"] = sum(len(c) for c in curves)
                row["lfl_stages"] = {k: shape.timings.get(k) for k in STAGES}
            except Exception as e:
                row["lfl_error"] = f"{type(e).__name__}: {e}"
    if peers is not None:
        p = peers.get("primary", {})
        row["peer_n"] = p.get("n_samples")
        row["cgal_s"] = (p.get("cgal") or {}).get("t_alpha_shape_s")
        row["triangle_s"] = (p.get("triangle_plain") or {}).get("t_s")
        row["scipy_s"] = p.get("scipy_delaunay_s")
    return row


def best_row(a: dict, b: dict) -> dict:
    """``a`` with the faster of ``a``'s and ``b``'s default and like-for-like timings
    (each with its own stage times)."""
    out = dict(a)
    for t, fields in (("ours_s", ("ours_s", "stages")), ("lfl_s", ("lfl_s", "lfl_stages"))):
        if b.get(t) is not None and (a.get(t) is None or b[t] < a[t]):
            for k in fields:
                out[k] = b.get(k)
    return out


def ms(v) -> str:
    if v is None:
        return "–"
    v *= 1000
    return f"{v:.0f}" if v >= 100 else f"{v:.1f}" if v >= 1 else f"{v:.2f}"


def ratio(a, b, fmt="{:.0f}x") -> str:
    if a is None or b is None or b == 0:
        return "–"
    r = a / b
    return fmt.format(r) if r >= 10 else f"{r:.1f}x" if r >= 1 else f"{r:.2f}x"


def fx(v: float) -> str:
    return f"{v:.0f}x" if v >= 10 else f"{v:.1f}x" if v >= 1 else f"{v:.2f}x"


def render(rows: list[dict], info: dict, repeat: int, cmd: str) -> str:
    out = []
    w = out.append
    w("# Table 2: timings on the corpus\n")
    w(f"Generated by `{cmd}`.\n")
    w(
        f"Machine: `{info['model']}`, nproc {info['nproc']}, Python {info['python']}; "
        f"load average (1/5/15 min) {info['load_start']} at the start, {info['load_end']} at "
        "the end (the machine is shared: the load is other processes, our runs are "
        f"sequential and single-process). Times: best of {repeat}"
        + (
            f" in each of {info['passes']} passes over the corpus (each sketch's best pass kept)"
            if info.get("passes", 1) > 1
            else ""
        )
        + ". The original C++ and "
        "peer times are from `reference/` (measured on this kind of machine, nothing else "
        "running).\n"
    )
    w(
        "Columns: *strokes* = raw strokes of the file; *samples* / *alpha* = our "
        "preprocessing (step 0.5 % of the bbox diagonal) and automatic alpha; stage times "
        "in ms from `shape.timings`; *ours* = wall time of `alpha_contours(sketch)`. "
        "*ours LFL* = like for like: the original's exact preprocessed curves (*n* samples, "
        "also the peers' samples) at its alpha, `preprocess=False`. *orig* = wall time of "
        "the original binary (OpenMP, 2 threads). Speed-ups are orig / ours; *LFL / "
        "Triangle* = ours LFL / Triangle plain Delaunay of the same samples.\n"
    )
    # summary
    ok = [r for r in rows if r.get("orig_status") == "ok" and r.get("lfl_s")]
    sp_lfl = [r["orig_s"] / r["lfl_s"] for r in ok]
    sp_def = [r["orig_s"] / r["ours_s"] for r in ok if r.get("ours_s")]
    slow = [r for r in ok if r["orig_s"] >= 1.0]
    tri = [r["lfl_s"] / r["triangle_s"] for r in rows if r.get("lfl_s") and r.get("triangle_s")]
    w("## Summary\n")
    if sp_lfl:
        w(
            f"- Speed-up over the original, like for like ({len(ok)} sketches where the "
            f"original succeeded): min {fx(min(sp_lfl))}, median "
            f"{fx(statistics.median(sp_lfl))}, max {fx(max(sp_lfl))}; default pipeline "
            f"(our finer default sampling, more samples than the original's): min "
            f"{fx(min(sp_def))}, median {fx(statistics.median(sp_def))}, max "
            f"{fx(max(sp_def))}. (The original's wall times have 10 ms resolution: the "
            "smallest ratios and the largest are on sketches it did in 0.01-0.5 s.)"
        )
    if slow:
        s = [r["orig_s"] / r["lfl_s"] for r in slow]
        n50 = sum(v >= 50 for v in s)
        worst = min(slow, key=lambda r: r["orig_s"] / r["lfl_s"])
        w(
            f"- Stretch goal >= 50x wherever the original took >= 1 s: {n50} of {len(slow)} "
            f"sketches (like for like; min {fx(min(s))} on {worst['file']}, "
            f"{worst['orig_s']:.2f} s vs {worst['lfl_s'] * 1000:.0f} ms)."
        )
    if tri:
        n3 = sum(v <= 3 for v in tri)
        w(
            f"- Ours (like for like) / Triangle plain Delaunay of the same samples: min "
            f"{fx(min(tri))}, median {fx(statistics.median(tri))}, max {fx(max(tri))}; "
            f"stretch goal within 3x: {n3} of {len(tri)} sketches."
        )
    tot_o = sum(r["orig_s"] for r in ok)
    tot_l = sum(r["lfl_s"] for r in ok)
    w(
        f"- Totals over those {len(ok)} sketches: original {tot_o:.1f} s, ours like for like "
        f"{tot_l:.2f} s, ours default {sum(r.get('ours_s') or 0 for r in ok):.2f} s."
    )
    for key, label in (("stages", "default"), ("lfl_stages", "like for like")):
        sums = {k: sum((r.get(key) or {}).get(k) or 0.0 for r in rows) for k in STAGES}
        tot = sum(sums.values())
        if tot > 0:
            top = sorted(sums.items(), key=lambda kv: -kv[1])
            w(
                f"- Where our time goes ({label}, sum over all {len(rows)} sketches, "
                f"{tot:.2f} s): "
                + ", ".join(f"{k} {100 * v / tot:.0f} %" for k, v in top if v / tot >= 0.01)
                + "."
            )
    crashed = [r for r in rows if r.get("orig_status") not in (None, "ok")]
    if crashed:
        w(
            f"- The original crashed on {len(crashed)} sketches "
            f"({', '.join(r['file'] for r in crashed)}); ours: "
            + ", ".join("ok" if r.get("lfl_s") and r.get("ours_s") else "error" for r in crashed)
            + " (like for like and default)."
        )
    errs = [r for r in rows if r.get("ours_error") or r.get("lfl_error")]
    for r in errs:
        w(f"- Our error on {r['file']}: {r.get('ours_error') or r.get('lfl_error')}")
    paper = [r for r in rows if r["file"] in PAPER_TABLE2 and r["source"] == "alphacontours-paper"]
    if paper:
        w(
            "- Paper Table 2 (i9-9900K): "
            + "; ".join(
                f"{PAPER_TABLE2[r['file']][0]} {PAPER_TABLE2[r['file']][1]} s → ours "
                f"{ms(r.get('lfl_s'))} ms LFL"
                for r in paper
            )
            + "."
        )
    w("")

    for title, group in (
        ("Main corpus", [r for r in rows if "_SA_cluster" not in r["file"]]),
        ("Supplementary `*_SA_cluster.scap`", [r for r in rows if "_SA_cluster" in r["file"]]),
    ):
        if not group:
            continue
        w(f"## {title}: our pipeline (default preprocessing)\n")
        w(
            "| source | file | strokes | samples | α | "
            + " | ".join(f"{s} ms" for s in STAGES)
            + " | ours ms | orig s | speed-up |"
        )
        w("|---|---|---|---|---|" + "---|" * len(STAGES) + "---|---|---|")
        for r in group:
            st = r.get("stages") or {}
            alpha = f"{r['alpha']:.4g}" if r.get("alpha") else "–"
            orig = f"{r['orig_s']:.2f}" if r.get("orig_s") is not None else "–"
            if r.get("orig_status") not in (None, "ok"):
                orig += f" ({r['orig_status']})"
            sp = ratio(r.get("orig_s"), r.get("ours_s")) if r.get("orig_status") == "ok" else "–"
            w(
                f"| {r['source']} | {r['file']} | {r['strokes']} | {r.get('samples', '–')} | "
                f"{alpha} | "
                + " | ".join(ms(st.get(s)) for s in STAGES)
                + f" | {ms(r.get('ours_s'))} | {orig} | {sp} |"
            )
        w("")
        w(f"## {title}: like for like (the original's curves and alpha)\n")
        w(
            "| file | n | alpha | ours LFL ms | orig s | status | speed-up | CGAL α-shape ms "
            "| Triangle ms | scipy Delaunay ms | LFL / Triangle | LFL / CGAL |"
        )
        w("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in group:
            st = r.get("orig_status") or "–"
            sp = ratio(r.get("orig_s"), r.get("lfl_s")) if st == "ok" else "–"
            a = f"{r['lfl_alpha']:.4g}" if r.get("lfl_alpha") else "–"
            orig = f"{r['orig_s']:.2f}" if r.get("orig_s") is not None else "–"
            w(
                f"| {r['file']} | {r.get('lfl_samples_in', '–')} | {a} | {ms(r.get('lfl_s'))} | "
                f"{orig} | {st} | {sp} | {ms(r.get('cgal_s'))} | {ms(r.get('triangle_s'))} | "
                f"{ms(r.get('scipy_s'))} | "
                f"{ratio(r.get('lfl_s'), r.get('triangle_s'), '{:.0f}x')} | "
                f"{ratio(r.get('lfl_s'), r.get('cgal_s'), '{:.0f}x')} |"
            )
        w("")
    return "\n".join(out) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="best of N runs (default 3)")
    ap.add_argument(
        "--passes",
        type=int,
        default=1,
        help="measure the whole corpus P times and keep each sketch's best (the repeats of "
        "one sketch are then spread over the run, so a slow phase of a shared machine does "
        "not cover all of them; default 1)",
    )
    ap.add_argument("--only", default=None, help="only files whose name contains this")
    ap.add_argument("--no-supplementary", action="store_true", help="skip *_SA_cluster.scap")
    ap.add_argument("-o", "--output", default=str(ROOT / "docs" / "table2.md"))
    ap.add_argument("--json", default=None, help="also write the raw rows to this JSON file")
    ap.add_argument("--from-json", default=None, help="render the rows of an earlier --json")
    args = ap.parse_args()
    if args.from_json:
        d = json.loads(Path(args.from_json).read_text())
        text = render(d["rows"], d["machine"], d.get("repeat", 3), d["command"])
        Path(args.output).write_text(text)
        print(text)
        return 0
    if not SKETCHES.is_dir():
        print(f"table2: the corpus is not there ({SKETCHES})", file=sys.stderr)
        return 2
    files = corpus(not args.no_supplementary)
    if args.only:
        files = [f for f in files if args.only in f.name]
    info = machine()
    info["passes"] = args.passes
    info["load_start"] = loadavg()
    rows: list[dict] = []
    for k in range(args.passes):
        for i, f in enumerate(files, 1):
            t0 = time.perf_counter()
            row = measure(f, args.repeat)
            if k == 0:
                rows.append(row)
            else:
                rows[i - 1] = best_row(rows[i - 1], row)
            print(
                f"[pass {k + 1}/{args.passes}, {i}/{len(files)}] {f.parent.name}/{f.name}: "
                f"{time.perf_counter() - t0:.1f} s (load {loadavg()})",
                file=sys.stderr,
            )
    info["load_end"] = loadavg()
    cmd = "python benches/table2.py" + "".join(f" {a}" for a in sys.argv[1:])
    text = render(rows, info, args.repeat, cmd)
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text(text)
    if args.json:
        doc = {"machine": info, "rows": rows, "repeat": args.repeat, "command": cmd}
        Path(args.json).write_text(json.dumps(doc, indent=1))
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
