"""Where the arrangement's vertices come from, per reference sketch: samples, gap-segment
ends inside stroke segments, crossings among gap segments; and where the gap segments end
up (on the contours or inside the shape).

    ALPHACONTOURS_SHARED=/work/shared python benches/arrangement_anatomy.py DR_05 Witch_08

Arguments: parts of the reference file names (``reference/original_cpp``); the original's
curves at its alpha, ``preprocess=False``. Needs shapely (crossing pairs with an STRtree;
pairs of gap segments that share an end are not crossings). The number of vertices of the
triangulation itself is printed by the core with ``ALPHACONTOURS_PROFILE=1``
(``arrangement: bulk load ..., N vertices``).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT / "python"))
SHARED = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
REF = SHARED / "reference" / "original_cpp"


def anatomy(path: Path) -> dict:
    import shapely

    import alphacontours as ac

    d = json.loads(path.read_text())
    curves = [np.asarray(c, dtype=np.float64) for c in d["curves"]]
    s = ac.alpha_contours(curves, alpha=d["alpha"], preprocess=False)
    g = s.gap_segments
    samples = np.concatenate(s.strokes)
    on_samples = set(map(tuple, samples))
    ends = {tuple(p) for p in g.reshape(-1, 2)}
    lines = shapely.linestrings(g)
    i, j = shapely.STRtree(lines).query(lines, predicate="intersects")
    keep = i < j
    i, j = i[keep], j[keep]
    share = np.array([(g[a][:, None, :] == g[b][None, :, :]).all(-1).any() for a, b in zip(i, j)])
    n_cross = int((~share).sum()) if len(share) else 0
    n_ends = sum(2 for c in s.strokes if not np.array_equal(c[0], c[-1]))
    mid = shapely.points((g[:, 0] + g[:, 1]) / 2)
    boundary = shapely.union_all([shapely.LinearRing(c.points) for c in s.contours])
    on_contour = shapely.distance(mid, boundary) < 1e-6
    inside = shapely.contains(s.to_shapely(), mid) & ~on_contour
    return {
        "sketch": d.get("stem", path.stem),
        "samples": len(samples),
        "distinct samples": len(np.unique(samples, axis=0)),
        "curves": len(s.strokes),
        "gap segments": len(g),
        "gaps per stroke end": len(g) / max(n_ends, 1),
        "gap ends inside segments": len(ends - on_samples),
        "gap-gap crossings": n_cross,
        "crossings per gap": 2 * n_cross / max(len(g), 1),
        "gaps on the contours": int(on_contour.sum()),
        "gaps inside the shape": int(inside.sum()),
    }


def main() -> int:
    names = sys.argv[1:] or ["DR_05"]
    rows = []
    for n in names:
        files = sorted(REF.glob(f"*{n}*.json"))
        if not files:
            print(f"no reference file matches {n!r} in {REF}", file=sys.stderr)
            return 2
        rows.append(anatomy(files[0]))
    keys = list(rows[0])
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        cells = [f"{v:.2f}" if isinstance(v, float) else str(v) for v in r.values()]
        print("| " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
