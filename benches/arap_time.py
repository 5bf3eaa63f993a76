"""Same-run timing of deform_sketch in the Fig. 22 set-up on DR_05 and Witch_08, two
versions of the package interleaved (best of 2 rounds x 2 runs each).

    git archive REV python | tar -x -C /tmp/base   (and copy the _core extension in)
    python benches/arap_time.py /tmp/base/python python
"""

import json
import os
import subprocess
import sys

code = r"""
SHARED = %r
import sys, time, warnings, math, json
import numpy as np
import alphacontours as ac
from alphacontours.arap import deform_sketch
warnings.simplefilter("ignore")
out = {}
for name in ("Art_freeform_DR_05_norm_full.svg", "Witch_08.svg"):
    sh = ac.alpha_contours(ac.load(SHARED + "/sketches/alphacontours-paper/" + name))
    pts = np.concatenate([s for s in sh.strokes if len(s)])
    x0, y0, x1, y1 = sh.bbox; diag = math.hypot(x1 - x0, y1 - y0)
    top, bottom = pts[np.argmin(pts[:, 1])], pts[np.argmax(pts[:, 1])]
    for fill in (False, True):
        best = None
        for rep in range(2):
            t0 = time.perf_counter()
            h = [(top, top + np.array([0.15 * diag, 0.0]))]
            r = deform_sketch(sh, h, [bottom], radius=3 * sh.step, fill_holes=fill)
            dt = time.perf_counter() - t0
            if best is None or dt < best[0]:
                best = (dt, dict(r.seconds), r.flipped, len(r.energies) - 1)
        out[f"{name} {'filled' if fill else 'holes'}"] = best
print(json.dumps(out))
"""
shared = os.environ.get(
    "ALPHACONTOURS_SHARED", os.path.join(os.path.dirname(__file__), "..", "..", "shared")
)
code = code % os.path.abspath(shared)
res = {}
for _ in range(2):
    for tag, path in (("before", sys.argv[1]), ("after", sys.argv[2])):
        o = subprocess.run(
            [sys.executable, "-c", code],
            env={**os.environ, "PYTHONPATH": os.path.abspath(path)},
            capture_output=True,
            text=True,
        )
        d = json.loads(o.stdout)
        for k, v in d.items():
            prev = res.get((tag, k))
            if prev is None or v[0] < prev[0]:
                res[(tag, k)] = v


def fmt(v):
    t = v[1]
    return (
        f"{v[0]:.2f} s ({v[3]} it; mesh {t['mesh']:.2f}, precompute {t['precompute']:.2f}, "
        f"solve {t['solve']:.2f}; flips {v[2]})"
    )


for k in sorted({k for _, k in res}):
    b, a = res[("before", k)], res[("after", k)]
    print(f"{k}: before {fmt(b)}, after {fmt(a)}, ratio {a[0] / b[0]:.2f}")
