"""Start-up time of the command line against its reference, measured in the same run.

::

    python benches/startup.py [--repeat 7]

Times, in fresh interpreters (best of ``--repeat`` runs, wall clock):

- the reference ``python -c "import numpy, scipy.sparse"``;
- ``python -m alphacontours.cli --version`` and ``python -m alphacontours.cli info DEMO``;
- ``python -c "import alphacontours"``.

and prints each one's ratio to the reference. The target of issue 15: ``--version`` and
``info`` no slower than the reference (ratio <= 1.0). It also lists which heavy modules
(matplotlib, scipy.sparse.linalg, shapely, the applications) ``--version`` imports.
Exit status 0 always (a benchmark, not a test); ``--check`` exits 1 when a ratio of
``--version`` or ``info`` is above ``--limit`` (default 1.0).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

DEMO = Path(__file__).resolve().parents[1] / "python" / "alphacontours" / "data" / "demo_sketch.svg"
HEAVY = (
    "matplotlib",
    "scipy.sparse.linalg",
    "scipy.spatial",
    "shapely",
    "triangle",
    "alphacontours.steklov",
    "alphacontours.fmaps",
    "alphacontours.gallery",
    "alphacontours.commands.eigs",
)


def best_of(cmd: list[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--limit", type=float, default=1.0)
    args = ap.parse_args()
    py = sys.executable
    cases = {
        "reference: import numpy, scipy.sparse": [py, "-c", "import numpy, scipy.sparse"],
        "alphacontours --version": [py, "-m", "alphacontours.cli", "--version"],
        "alphacontours info DEMO": [py, "-m", "alphacontours.cli", "info", str(DEMO)],
        "import alphacontours": [py, "-c", "import alphacontours"],
    }
    times = {name: best_of(cmd, args.repeat) for name, cmd in cases.items()}
    ref = times["reference: import numpy, scipy.sparse"]
    print(f"best of {args.repeat} runs each, {py}")
    for name, t in times.items():
        print(f"{name:40s} {t * 1000:8.1f} ms   ratio {t / ref:5.2f}")
    probe = (
        "import sys, runpy\n"
        "sys.argv = ['alphacontours', '--version']\n"
        "try:\n    runpy.run_module('alphacontours.cli', run_name='__main__')\n"
        "except SystemExit:\n    pass\n"
        f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    r = subprocess.run([py, "-c", probe], capture_output=True, text=True)
    heavy = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else ""
    # the version line is printed first; the module list is the last line
    if heavy.startswith("alphacontours "):
        heavy = ""
    print(f"heavy modules imported by --version: {heavy or 'none'}")
    worst = max(times["alphacontours --version"], times["alphacontours info DEMO"]) / ref
    if args.check and worst > args.limit:
        print(f"FAIL: ratio {worst:.2f} > {args.limit}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
