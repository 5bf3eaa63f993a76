"""Strokes meeting at one point (spokes) and near one point (a fan of ends within alpha of
each other): wall time of ``alpha_contours`` and the number of gap segments.

Run: ``python benches/junction_fan.py [--sizes 25,50,100] [--near-sizes 25,50]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import alphacontours as ac


def spokes(n: int, jitter: float = 0.0, seed: int = 0) -> list[np.ndarray]:
    """``n`` strokes of length ~10 around the origin; ``jitter = 0``: all start exactly at
    the origin (a junction), else at radius 0.3 with x jittered by ``+-jitter``."""
    rng = np.random.default_rng(seed)
    t = 2 * np.pi * np.arange(n) / n
    if jitter == 0.0:
        return [np.array([[0.0, 0.0], [10 * np.cos(a), 10 * np.sin(a)]]) for a in t]
    return [
        np.array(
            [
                [0.3 * np.cos(a) + rng.uniform(-jitter, jitter), 0.3 * np.sin(a)],
                [10 * np.cos(a), 10 * np.sin(a)],
            ]
        )
        for a in t
    ]


def run(kind: str, strokes: list[np.ndarray]) -> None:
    t0 = time.perf_counter()
    shape = ac.alpha_contours(strokes)
    dt = time.perf_counter() - t0
    stages = ", ".join(f"{k} {v:.3f}" for k, v in shape.timings.items() if v >= 0.01)
    print(
        f"{kind:>12} n={len(strokes):5d}  {dt:8.3f} s  gap segments {len(shape.gap_segments):6d}"
        f"  ({stages})",
        flush=True,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", default="25,100,400,1000")
    ap.add_argument("--near-sizes", default="25,50,100")
    a = ap.parse_args()
    for n in map(int, a.sizes.split(",")):
        run("junction", spokes(n))
    for n in map(int, a.near_sizes.split(",")):
        run("near-point", spokes(n, jitter=0.05))


if __name__ == "__main__":
    main()
