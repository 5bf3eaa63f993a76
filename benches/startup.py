"""Start-up time of the package and the command line, against importing numpy and
scipy.sparse, measured in the same run (issue 15, item 6: ``import alphacontours``,
``alphacontours --version`` and ``alphacontours info`` no slower than
``python -c "import numpy, scipy.sparse"``).

Each command runs in a fresh interpreter; the runs are interleaved (one of each per
round, so a phase of slow running on a shared machine hits all of them) and the best of
``--repeat`` rounds is reported with the ratio to the reference. Exit status 1 when a
ratio is above ``--max-ratio`` (default 1.0), so the script can gate CI.

    python benches/startup.py [--repeat 9] [--max-ratio 1.0]

For what a command imports: ``python -X importtime -c "import alphacontours"``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "python" / "alphacontours" / "data" / "demo_sketch.svg"
CLI = "import sys; from alphacontours.cli import main; sys.exit(main(sys.argv[1:]))"

COMMANDS: dict[str, list[str]] = {
    "reference: import numpy, scipy.sparse": ["-c", "import numpy, scipy.sparse"],
    "import alphacontours": ["-c", "import alphacontours"],
    "alphacontours --version": ["-c", CLI, "--version"],
    "alphacontours info demo_sketch.svg": ["-c", CLI, "info", str(DEMO)],
}


def _run_once(args: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, *args],
        env=env,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=9, help="rounds (best of; default 9)")
    p.add_argument(
        "--max-ratio", type=float, default=1.0, help="fail above this ratio (default 1.0)"
    )
    args = p.parse_args(argv)

    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT / "python"), *filter(None, [env.get("PYTHONPATH")])]
    )
    env.setdefault("PYTHONDONTWRITEBYTECODE", "1")
    for cmd in COMMANDS.values():  # warm the file cache and the bytecode caches
        _run_once(cmd, env)
    best = {name: float("inf") for name in COMMANDS}
    for _ in range(args.repeat):
        for name, cmd in COMMANDS.items():
            best[name] = min(best[name], _run_once(cmd, env))

    ref_name = next(iter(COMMANDS))
    ref = best[ref_name]
    width = max(map(len, COMMANDS))
    print(f"best of {args.repeat} interleaved rounds, {sys.executable}")
    failed = False
    for name, t in best.items():
        ratio = t / ref
        flag = ""
        if name != ref_name and ratio > args.max_ratio:
            flag, failed = f"  > {args.max_ratio:g}", True
        print(f"{name:<{width}}  {t * 1e3:7.1f} ms  ratio {ratio:4.2f}{flag}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
