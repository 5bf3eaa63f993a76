"""The shape does not depend on the number of threads the core uses.

The stages split large inputs over ``ALPHACONTOURS_THREADS`` (default: the machine's
available parallelism) contiguous chunks and put the results together in a fixed order, so
one thread and several must give the same bits. DR_05 (40k samples, 21k gap segments) is
large enough for every parallel path (gap search, noding of the gap segments, snapping, the
concurrent triangulations). The core reads the variable once per process, so the one-thread
run is a subprocess.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import alphacontours as ac

ROOT = Path(__file__).resolve().parents[1]
NAME = "alphacontours-paper__Art_freeform_DR_05_norm_full.json"

CHILD = """
import json, sys
import numpy as np
import alphacontours as ac
d = json.load(open(sys.argv[1]))
s = ac.alpha_contours([np.asarray(c, float) for c in d["curves"]], alpha=d["alpha"],
                      preprocess=False)
np.savez(sys.argv[2], area=s.area, gaps=s.gap_segments,
         kinds=[c.kind for c in s.contours], *[c.points for c in s.contours])
"""


@pytest.mark.shared
def test_one_thread_and_many_give_the_same_shape(shared: Path, tmp_path: Path) -> None:
    ref = shared / "reference" / "original_cpp" / NAME
    if not ref.is_file():
        pytest.skip(f"{ref} is absent")
    d = json.loads(ref.read_text())
    many = ac.alpha_contours(
        [np.asarray(c, float) for c in d["curves"]], alpha=d["alpha"], preprocess=False
    )
    out = tmp_path / "one.npz"
    env = dict(os.environ, ALPHACONTOURS_THREADS="1")
    pkg_parent = str(Path(ac.__file__).resolve().parents[1])  # installed or in the checkout
    env["PYTHONPATH"] = os.pathsep.join([pkg_parent, env.get("PYTHONPATH", "")])
    subprocess.run([sys.executable, "-c", CHILD, str(ref), str(out)], env=env, check=True)
    one = np.load(out)
    assert float(one["area"]) == many.area
    assert np.array_equal(one["gaps"], many.gap_segments)
    assert list(one["kinds"]) == [c.kind for c in many.contours]
    for k, c in enumerate(many.contours):
        assert np.array_equal(one[f"arr_{k}"], c.points), f"contour {k}"
