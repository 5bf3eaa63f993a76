"""The shape does not depend on the number of threads the core uses.

The stages split large inputs over ``ALPHACONTOURS_THREADS`` (default: the machine's
available parallelism) contiguous chunks and put the results together in a fixed order, so
one thread and several must give the same bits. DR_05 (40k samples, 21k gap segments) is
large enough for every parallel path (gap search, noding of the gap segments, snapping, the
concurrent triangulations). The mesher's point queries (merging, splitting) use the same
thread count: a 40,000-point ring is large enough for them. The core reads the variable
once per process, so the runs with a set thread count are subprocesses; each reports
``_core._helper_threads_started()``, so that one thread is seen to start no helper.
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
         kinds=[c.kind for c in s.contours], *[c.points for c in s.contours],
         helpers=ac._core._helper_threads_started())
"""

MESH_CHILD = """
import sys
import numpy as np
import alphacontours as ac
from alphacontours.shape import shape_from_polygons
t = np.linspace(0, 2 * np.pi, 40000, endpoint=False)
r = 1 + 0.3 * np.sin(7 * t)
outer = np.c_[r * np.cos(t), r * np.sin(t)]
samples = [outer[::7] * (1 + 1e-15), 0.5 * outer[:5000]]  # on the boundary, inside
shape = shape_from_polygons([outer], strokes=samples)
m = shape.triangulate()
np.savez(sys.argv[1], v=m.vertices, t=m.triangles, merged=m.info["merged_points"],
         helpers=ac._core._helper_threads_started(), max_threads=ac._core.max_threads())
"""


def run_child(code: str, args: list[str], threads: str) -> None:
    """``code`` in a fresh interpreter with ``ALPHACONTOURS_THREADS=threads``, importing the
    package the tests import."""
    env = dict(os.environ, ALPHACONTOURS_THREADS=threads)
    pkg_parent = str(Path(ac.__file__).resolve().parents[1])  # installed or in the checkout
    env["PYTHONPATH"] = os.pathsep.join([pkg_parent, env.get("PYTHONPATH", "")])
    subprocess.run([sys.executable, "-c", code, *args], env=env, check=True)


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
    run_child(CHILD, [str(ref), str(out)], "1")
    one = np.load(out)
    assert int(one["helpers"]) == 0, "one thread: no helper thread started"
    assert float(one["area"]) == many.area
    assert np.array_equal(one["gaps"], many.gap_segments)
    assert list(one["kinds"]) == [c.kind for c in many.contours]
    for k, c in enumerate(many.contours):
        assert np.array_equal(one[f"arr_{k}"], c.points), f"contour {k}"


def test_the_mesher_uses_the_thread_count_and_gives_the_same_mesh(tmp_path: Path) -> None:
    out = {n: tmp_path / f"mesh{n}.npz" for n in ("1", "2")}
    for n, path in out.items():
        run_child(MESH_CHILD, [str(path)], n)
    one, two = (np.load(out[n]) for n in ("1", "2"))
    assert (int(one["max_threads"]), int(two["max_threads"])) == (1, 2)
    assert int(one["helpers"]) == 0, "ALPHACONTOURS_THREADS=1: no helper thread"
    assert int(two["helpers"]) > 0, "ALPHACONTOURS_THREADS=2: the queries are split"
    assert int(one["merged"]) > 0  # the merge query found the samples on the boundary
    assert np.array_equal(one["v"], two["v"])
    assert np.array_equal(one["t"], two["t"])
