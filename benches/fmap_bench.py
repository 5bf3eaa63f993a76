"""Timing of the functional-map alpha line search (paper Sec. 7) and the pre-clustered
shapes vs the direct ones (Sec. 6, Fig. 15).

Run (from the repository root)::

    PYTHONPATH=python python benches/fmap_bench.py [--quick] [--only fmap|clusters]
                                                   [--out DIR] [--n-alphas N] [--k K]

Prints markdown tables:

* per sketch pair (Witch_08 / Witch_082, Fox_07 / Fox_072, Hummingbird_11 /
  Hummingbird_112): the quality of the default map (:func:`alphacontours.fmap_prior.map_quality`:
  median deviation of each sample's image from its bounding-box-normalised position,
  target <= 0.10 of the box; share of the target's samples hit, target >= 20 %), the
  total time of :func:`alphacontours.fmaps.fmap_sketches` with its breakdown (target
  under 60 s each; the paper reports minutes to hours for this search), the chosen alpha
  and the relative energy and hit share per alpha (``-``: an alpha ranked after the
  chosen one, whose correspondence the search does not compute); with ``--out`` the
  correspondence pictures are written there;
* per sketch of a few more drawings: the map onto its own deformed copy (a smooth warp,
  a rotation by 20 degrees, scaling, jittered samples, strokes in reverse order), with the
  error against the known warp (mean over the samples, units of the copy's bbox diagonal)
  besides the two quality numbers;
* per ``*_SA_cluster.scap`` drawing of the corpus: the direct shape vs
  :func:`alphacontours.clusters.clustered_shape` (area, time, contours, validity).

Needs the shared corpus (``../shared`` or ``$ALPHACONTOURS_SHARED``); exits quietly
without it.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

import alphacontours as ac  # noqa: E402
from alphacontours.clusters import clustered_shape  # noqa: E402
from alphacontours.fmap_prior import map_quality  # noqa: E402
from alphacontours.fmaps import correspondence_figure, fmap_sketches  # noqa: E402

SHARED = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
PAPER = SHARED / "sketches" / "alphacontours-paper"
PAIRS = [
    ("Witch_08", "Witch_082", 60.0),
    ("Fox_07", "Fox_072", 60.0),
    ("Hummingbird_11", "Hummingbird_112", 60.0),
]
#: Drawings mapped onto their own deformed copy.
SELF_PAIRS = ["Penguin", "Koala", "bear", "dancer2", "Rabbit_05"]
MAX_DEV, MIN_HIT = 0.10, 0.20


def deform(points: np.ndarray, lo: np.ndarray, diag: float, rng) -> np.ndarray:
    """The deformed copy's warp of (n, 2) points: smooth bumps, rotation, scale, and (with
    ``rng``) a jitter of a fifth of the stroke's median point spacing (so that densely
    sampled strokes do not turn into zig-zags)."""
    q = (points - lo) / diag
    q = q + 0.03 * np.stack([np.sin(4.0 * q[:, 1] + 0.3), np.sin(3.0 * q[:, 0] + 1.1)], axis=1)
    th = np.radians(20.0)
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    out = (q @ R.T) * 1.2 * diag + lo + 0.5 * diag
    if rng is None or len(out) < 2:
        return out
    spacing = float(np.median(np.linalg.norm(np.diff(out, axis=0), axis=1)))
    return out + rng.normal(scale=0.2 * spacing, size=out.shape)


def fmap_table(pairs, out: Path | None, n_alphas: int | None, k: int | None) -> None:
    print("\n## Functional maps: alpha line search over [alpha', 2 alpha']\n")
    print(
        "| pair | samples | median deviation (<= 0.10) | hits (>= 20 %) | total s | target | "
        "shapes s | meshes s | bases s | maps s | corr. s | chosen alpha (factor) | "
        "relative energy per alpha | hits per alpha |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    kw = {}
    if n_alphas is not None:
        kw["n_alphas"] = n_alphas
    if k is not None:
        kw["k"] = k
    for a, b, target in pairs:
        s1, s2 = ac.load(PAPER / f"{a}.svg"), ac.load(PAPER / f"{b}.svg")
        t0 = time.perf_counter()
        r = fmap_sketches(s1, s2, **kw)
        total = time.perf_counter() - t0
        t = r.timings
        q = map_quality(r.points1, r.points2, r.correspondence)
        es = ", ".join("-" if not np.isfinite(x) else f"{x:.3g}" for x in r.relative_energy)
        hs = ", ".join("-" if not np.isfinite(x) else f"{100 * x:.0f}" for x in r.hit_share)
        dev, hit = q["median_deviation"], q["hit_share"]
        print(
            f"| {a} / {b} | {len(r.points1)} / {len(r.points2)} | {dev:.3f} "
            f"{'ok' if dev <= MAX_DEV else 'FAIL'} | {100 * hit:.1f} % "
            f"{'ok' if hit >= MIN_HIT else 'FAIL'} | {total:.1f} | "
            f"< {target:g} {'ok' if total < target else 'SLOW'} | {t['shapes']:.1f} | "
            f"{t['meshes']:.1f} | {t['bases']:.1f} | {t['maps']:.1f} | {t['correspondence']:.1f} | "
            f"{r.alpha[0]:.4g} / {r.alpha[1]:.4g} (x{r.factor:g}) | {es} | {hs} |",
            flush=True,
        )
        for w in r.warnings:
            if "degenerate" in w or "rotated" in w:
                print(f"|   warning: {w} |")
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            fig = correspondence_figure(r, titles=(a, b))
            fig.savefig(out / f"fmap_{a}__{b}.png", dpi=110, facecolor="white")
    print(f"\nk = {r.k}; defaults of fmap_sketches otherwise ({len(r.alphas)} alphas).")


def self_table(names: list[str], out: Path | None) -> None:
    print("\n## Functional maps onto a deformed copy (known ground truth)\n")
    print(
        "| drawing | samples | error vs warp (mean, of diag) | median deviation | hits | "
        "total s | chosen factor | frame rotation found |"
    )
    print("|---|---|---|---|---|---|---|---|")
    rng = np.random.default_rng(1)
    for name in names:
        files = sorted(PAPER.glob(f"{name}.svg")) or sorted(PAPER.glob(f"{name}.*"))
        if not files:
            continue
        sk = ac.load(files[0])
        pts = np.concatenate(sk.strokes)
        lo, diag = pts.min(axis=0), float(np.hypot(*np.ptp(pts, axis=0)))
        copy = ac.Sketch([deform(s, lo, diag, rng)[::-1] for s in sk.strokes][::-1])
        t0 = time.perf_counter()
        r = fmap_sketches(sk, copy)
        total = time.perf_counter() - t0
        err = np.linalg.norm(
            deform(r.points1, lo, diag, None) - r.points2[r.correspondence], axis=1
        ) / (1.2 * diag)
        q = map_quality(r.points1, r.points2, r.correspondence)
        rot = next(
            (w.split("rotated by ")[1].split(" ")[0] for w in r.warnings if "rotated by" in w), "0"
        )
        print(
            f"| {files[0].name} | {len(r.points1)} / {len(r.points2)} | {err.mean():.4f} | "
            f"{q['median_deviation']:.3f} | {100 * q['hit_share']:.1f} % | {total:.1f} | "
            f"x{r.factor:g} | {rot} deg (true 20) |",
            flush=True,
        )
        if out is not None:
            fig = correspondence_figure(r, titles=(name, f"{name}, deformed copy"))
            fig.savefig(out / f"fmap_{name}__deformed.png", dpi=80, facecolor="white")


def cluster_table(files: list[Path]) -> None:
    print("\n## Pre-clustered (union of per-cluster shapes) vs direct\n")
    print(
        "| drawing | strokes | clusters | alpha | direct area | clustered area | ratio | "
        "direct s | clustered s | contours (direct / clustered) | valid |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    ratios = []
    for f in files:
        sk = ac.load(f)
        t0 = time.perf_counter()
        d = ac.alpha_contours(sk)
        td = time.perf_counter() - t0
        t0 = time.perf_counter()
        c = clustered_shape(sk)
        tc = time.perf_counter() - t0
        try:
            c.validate()
            valid = "yes"
        except ac.AlphaContoursError as e:
            valid = f"NO: {str(e)[:60]}"
        ratio = c.area / d.area if d.area else float("nan")
        ratios.append(ratio)
        print(
            f"| {f.parent.name}/{f.name} | {sk.n_strokes} | {len(set(sk.clusters))} | "
            f"{d.alpha:.4g} | {d.area:.5g} | {c.area:.5g} | {ratio:.3f} | {td:.2f} | {tc:.2f} | "
            f"{len(d.contours)} / {len(c.contours)} | {valid} |",
            flush=True,
        )
    if ratios:
        print(
            f"\nMean area ratio clustered / direct: {np.nanmean(ratios):.3f} over {len(ratios)} "
            "drawings (the clusters come with the files: StrokeAggregator's time is not included)."
        )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the fox pair and three drawings only")
    ap.add_argument("--only", choices=("fmap", "self", "clusters"))
    ap.add_argument("--out", type=Path, default=None, help="write the correspondence pictures")
    ap.add_argument("--n-alphas", type=int, default=None)
    ap.add_argument("--k", type=int, default=None)
    args = ap.parse_args()
    if not PAPER.is_dir():
        print(f"skipped: the shared corpus is not there ({PAPER})")
        return 0
    print(
        f"# fmap / clusters bench ({platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores, alphacontours {ac.__version__})"
    )
    if args.only in (None, "fmap"):
        pairs = [p for p in PAIRS if p[0] == "Fox_07"] if args.quick else PAIRS
        fmap_table(pairs, args.out, args.n_alphas, args.k)
    if args.only in (None, "self"):
        self_table(SELF_PAIRS[:2] if args.quick else SELF_PAIRS, args.out)
    if args.only in (None, "clusters"):
        files = sorted(SHARED.glob("sketches/*/*_SA_cluster.scap"))
        if args.quick:
            files = [f for f in files if f.name.startswith(("Koala", "dancer2", "lady"))]
        cluster_table(files)
    return 0


if __name__ == "__main__":
    sys.exit(main())
