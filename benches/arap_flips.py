"""Flipped triangles of ARAP on the paper's sketches in the gallery's Fig. 22 set-up
(the topmost stroke sample moved right by 0.15 x the diagonal, the bottommost fixed,
regions of three sampling steps), with the holes kept and filled; for each, the largest
smallest angle among the flipped triangles (needles flip under any non-affine map).

    python benches/arap_flips.py [SKETCH ...]   (names in ../shared/.../alphacontours-paper)
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from pathlib import Path

import numpy as np

import alphacontours as ac
from alphacontours.arap import deform_sketch

ROOT = Path(__file__).resolve().parents[1]
PAPER = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
PAPER = PAPER / "sketches" / "alphacontours-paper"
DEFAULT = ("Rabbit_05.svg", "Witch_08.svg", "Koala.svg", "Penguin.svg", "fish.svg")


def smallest_angle(p: np.ndarray) -> float:
    out = math.pi
    for k in range(3):
        d1, d2 = p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]
        out = min(out, math.atan2(abs(d1[0] * d2[1] - d1[1] * d2[0]), float(d1 @ d2)))
    return out


def main(names: list[str]) -> None:
    warnings.simplefilter("ignore")
    for name in names:
        sh = ac.alpha_contours(ac.load(PAPER / name))
        pts = np.concatenate([s for s in sh.strokes if len(s)])
        x0, y0, x1, y1 = sh.bbox
        diag = math.hypot(x1 - x0, y1 - y0)
        top, bottom = pts[np.argmin(pts[:, 1])], pts[np.argmax(pts[:, 1])]
        for fill in (False, True):
            r = deform_sketch(
                sh,
                [(top, top + np.array([0.15 * diag, 0.0]))],
                [bottom],
                radius=3 * sh.step,
                fill_holes=fill,
            )
            t, p, x = r.mesh.triangles, r.mesh.vertices, r.vertices
            e1, e2 = x[t[:, 1]] - x[t[:, 0]], x[t[:, 2]] - x[t[:, 0]]
            flipped = np.flatnonzero(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] <= 0)
            worst = max((smallest_angle(p[t[f]]) for f in flipped), default=0.0)
            e = r.energies
            print(
                f"{name} ({'filled' if fill else 'holes'}): flipped {len(flipped)} of "
                f"{len(t)}, largest smallest angle among them {math.degrees(worst):.2g} deg; "
                f"energy {e[0]:.4g} -> {e[-1]:.4g}, largest rise {max(np.diff(e).max(), 0):.3g}; "
                f"{r.floating_pieces} pieces without a handle"
            )


if __name__ == "__main__":
    main(sys.argv[1:] or list(DEFAULT))
