"""Flipped triangles of ARAP on sketches, with handles chosen by generic rules, holes
kept and filled.

Rules (``--rules``; default ``fig22``):

* ``fig22``: the gallery's Fig. 22 set-up: the topmost stroke sample moved right by
  0.15 x the diagonal, the bottommost fixed, regions of three sampling steps;
* ``side``: the leftmost sample moved up by 0.2 x the diagonal, the rightmost fixed;
* ``bend``: the topmost and bottommost samples fixed, the leftmost moved right by
  0.15 x the diagonal (three constraints: bending).

For each run: flipped triangles (signed area <= 0 after; every rest triangle is
counter-clockwise), the largest smallest angle among them, the energy's first and last
values and its largest rise, the time of ``deform_sketch`` (mesh, precompute, solve).

    python benches/arap_flips.py [SKETCH ...]         (names in ../shared/.../alphacontours-paper)
    python benches/arap_flips.py --corpus [--rules fig22,side,bend]
        (every .svg/.scap of ../shared/sketches: a summary line per run with a flip, and
        the totals)
"""

from __future__ import annotations

import argparse
import math
import os
import time
import warnings
from pathlib import Path

import numpy as np

import alphacontours as ac
from alphacontours.arap import deform_sketch

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
PAPER = SHARED / "sketches" / "alphacontours-paper"
DEFAULT = ("Rabbit_05.svg", "Witch_08.svg", "Koala.svg", "Penguin.svg", "fish.svg")
RULES = ("fig22", "side", "bend")


def smallest_angle(p: np.ndarray) -> float:
    out = math.pi
    for k in range(3):
        d1, d2 = p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]
        out = min(out, math.atan2(abs(d1[0] * d2[1] - d1[1] * d2[0]), float(d1 @ d2)))
    return out


def handles_of(shape: ac.SketchShape, rule: str) -> tuple[list, list]:
    """``(handles, fixed)`` of a rule (see the module docstring)."""
    pts = np.concatenate([s for s in shape.strokes if len(s)])
    x0, y0, x1, y1 = shape.bbox
    diag = math.hypot(x1 - x0, y1 - y0)
    top, bottom = pts[np.argmin(pts[:, 1])], pts[np.argmax(pts[:, 1])]
    left, right = pts[np.argmin(pts[:, 0])], pts[np.argmax(pts[:, 0])]
    if rule == "fig22":
        return [(top, top + np.array([0.15 * diag, 0.0]))], [bottom]
    if rule == "side":
        return [(left, left + np.array([0.0, -0.2 * diag]))], [right]
    if rule == "bend":
        return [(left, left + np.array([0.15 * diag, 0.0]))], [top, bottom]
    raise ValueError(rule)


def run(shape: ac.SketchShape, rule: str, fill: bool) -> dict:
    handles, fixed = handles_of(shape, rule)
    t0 = time.perf_counter()
    r = deform_sketch(shape, handles, fixed, radius=3 * shape.step, fill_holes=fill)
    seconds = time.perf_counter() - t0
    t, p, x = r.mesh.triangles, r.mesh.vertices, r.vertices
    e1, e2 = x[t[:, 1]] - x[t[:, 0]], x[t[:, 2]] - x[t[:, 0]]
    flipped = np.flatnonzero(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] <= 0)
    e = r.energies
    return {
        "flipped": len(flipped),
        "triangles": len(t),
        "worst": max((smallest_angle(p[t[f]]) for f in flipped), default=0.0),
        "e0": float(e[0]),
        "e1": float(e[-1]),
        "rise": float(max(np.diff(e).max(), 0.0)) if len(e) > 1 else 0.0,
        "scale": float(max(e[0], 1e-12 * (p.max(axis=0) - p.min(axis=0)) @ (p.max(0) - p.min(0)))),
        "floating": r.floating_pieces,
        "slaved": r.carried_vertices,
        "seconds": seconds,
    }


def line(name: str, rule: str, fill: bool, s: dict) -> str:
    return (
        f"{name} ({rule}, {'filled' if fill else 'holes'}): flipped {s['flipped']} of "
        f"{s['triangles']}, largest smallest angle among them "
        f"{math.degrees(s['worst']):.2g} deg; energy {s['e0']:.4g} -> {s['e1']:.4g}, "
        f"largest rise {s['rise']:.3g}; {s['floating']} pieces without a handle, "
        f"{s['slaved']} sub-resolution vertices; {s['seconds']:.2f} s"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("names", nargs="*")
    ap.add_argument("--corpus", action="store_true")
    ap.add_argument("--rules", default=None)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    if args.corpus:
        files = sorted(p for p in (SHARED / "sketches").rglob("*") if p.suffix in (".svg", ".scap"))
        rules = (args.rules or ",".join(RULES)).split(",")
    else:
        files = [PAPER / n for n in (args.names or DEFAULT)]
        rules = (args.rules or "fig22").split(",")
    runs = flips = worst_rise = 0
    seconds = 0.0
    for path in files:
        shape = ac.alpha_contours(ac.load(path))
        name = f"{path.parent.name}/{path.name}" if args.corpus else path.name
        for rule in rules:
            for fill in (False, True):
                s = run(shape, rule, fill)
                runs += 1
                flips += s["flipped"]
                seconds += s["seconds"]
                worst_rise = max(worst_rise, s["rise"] / s["scale"])
                if not args.corpus or s["flipped"]:
                    print(line(name, rule, fill, s), flush=True)
    print(
        f"{runs} runs on {len(files)} sketches: {flips} flipped triangles in all; largest "
        f"energy rise {worst_rise:.2g} of max(first energy, 1e-12 diagonal^2); "
        f"deform_sketch {seconds:.1f} s"
    )


if __name__ == "__main__":
    main()
