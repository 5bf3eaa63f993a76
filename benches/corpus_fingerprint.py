"""A fingerprint of the shape of every corpus sketch, to check that a change (a speed-up)
leaves the outputs bit-identical.

    python benches/corpus_fingerprint.py out.json          # write
    python benches/corpus_fingerprint.py new.json --compare old.json

Two sets, each keyed by name:

- ``corpus/<source>/<file>``: every sketch file of the shared corpus (``.svg``, ``.scap``,
  ``.m`` under ``sketches/``, as ``tests/conftest.py::corpus_files``), loaded and run with
  the default options;
- ``lfl/<id>``: the original code's preprocessed curves at its alpha
  (``reference/original_cpp``), ``preprocess=False`` (what ``delaunay_floor.py`` times).

Per sketch: the area (``repr`` of the float, so every bit counts), the alpha, the number of
contours and the point count of each, the number of gap segments, and SHA-256 digests of the
contour coordinates and of the gap segments (float64 bytes, in output order). ``--compare``
prints every key that differs and exits 1 if any does.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT / "python"))  # after PYTHONPATH: another build can be timed
from _corpus import SHARED, corpus_files  # noqa: E402


def fingerprint(shape) -> dict:
    """Area, counts and digests of one shape."""
    h = hashlib.sha256()
    for c in shape.contours:
        h.update(c.kind.encode())
        h.update(np.ascontiguousarray(c.points, dtype=np.float64).tobytes())
    g = np.ascontiguousarray(shape.gap_segments, dtype=np.float64)
    return {
        "area": repr(float(shape.area)),
        "alpha": repr(float(shape.alpha)),
        "n_contours": len(shape.contours),
        "contour_points": [len(c.points) for c in shape.contours],
        "n_gap_segments": len(g),
        "contours_sha256": h.hexdigest(),
        "gaps_sha256": hashlib.sha256(g.tobytes()).hexdigest(),
    }


def collect() -> dict:
    import alphacontours as ac

    out: dict = {}
    for p in corpus_files():
        key = f"corpus/{p.parent.name}/{p.name}"
        try:
            out[key] = fingerprint(ac.alpha_contours(ac.load(p)))
        except Exception as e:  # an input error is part of the fingerprint
            out[key] = {"error": f"{type(e).__name__}: {e}"}
        print(key, out[key].get("area", out[key].get("error")), file=sys.stderr, flush=True)
    ref = SHARED / "reference" / "original_cpp"
    for f in sorted(ref.glob("*__*.json")) + sorted(
        (ref / "supplementary_sa_cluster").glob("*.json")
    ):
        d = json.loads(f.read_text())
        if not (isinstance(d, dict) and d.get("curves") and d.get("alpha")):
            continue
        curves = [np.asarray(c, dtype=np.float64) for c in d["curves"]]
        key = f"lfl/{d.get('id', f.stem)}"
        out[key] = fingerprint(ac.alpha_contours(curves, alpha=float(d["alpha"]), preprocess=False))
        print(key, out[key]["area"], file=sys.stderr, flush=True)
    return out


def compare(new: dict, old: dict) -> int:
    bad = 0
    for k in sorted(set(new) | set(old)):
        if new.get(k) != old.get(k):
            bad += 1
            a, b = old.get(k) or {}, new.get(k) or {}
            diff = {f: (a.get(f), b.get(f)) for f in set(a) | set(b) if a.get(f) != b.get(f)}
            print(f"DIFFERENT {k}: {diff}")
    print(f"{len(new)} sketches, {bad} different")
    return 1 if bad else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="JSON file to write")
    ap.add_argument("--compare", default=None, help="a previous output to compare with")
    args = ap.parse_args()
    new = collect()
    Path(args.out).write_text(json.dumps(new, indent=1, sort_keys=True))
    if args.compare:
        return compare(new, json.loads(Path(args.compare).read_text()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
