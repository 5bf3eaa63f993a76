"""Picture of the default and the refined mesh of a corpus sketch (docs/mesh.png).

Run (from the repository root)::

    PYTHONPATH=python python benches/mesh_figure.py [--sketch alphacontours-paper/Witch_08.svg]
        [--quality 20] [--zoom 0.25] [-o docs/mesh.png]

Left: the whole shape's default mesh (plain CDT with the conforming feet); middle and
right: a zoomed window (``--zoom`` of the bounding box, around the densest part) of the
default and of the ``quality=Q`` mesh, triangles with an angle under 5 degrees in red,
stroke samples as dots.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
sys.path.insert(0, str(ROOT / "benches"))
from _corpus import SKETCHES, min_angles  # noqa: E402


def main() -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    import alphacontours as ac

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sketch", default="alphacontours-paper/Witch_08.svg")
    ap.add_argument("--quality", type=float, default=20.0)
    ap.add_argument("--zoom", type=float, default=0.2)
    ap.add_argument("-o", "--out", type=Path, default=ROOT / "docs" / "mesh.png")
    a = ap.parse_args()
    shape = ac.alpha_contours(ac.load(SKETCHES / a.sketch))
    plain = shape.triangulate()
    fine = shape.triangulate(quality=a.quality)
    x0, y0, x1, y1 = shape.bbox
    w = a.zoom * max(x1 - x0, y1 - y0)
    pts = np.concatenate(shape.strokes)
    # the window around the sample with the most samples within w / 2
    from scipy.spatial import cKDTree

    probe = pts[:: max(1, len(pts) // 2000)]
    counts = cKDTree(pts).query_ball_point(probe, w / 2, return_length=True)
    c = probe[int(np.argmax(counts))]
    window = (c[0] - w / 2, c[0] + w / 2, c[1] - w / 2, c[1] + w / 2)
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.2))
    for ax, mesh, title, win in (
        (axes[0], plain, f"default: {plain.n_vertices} vertices", None),
        (axes[1], plain, "default (zoom)", window),
        (axes[2], fine, f"quality={a.quality:g}: {fine.n_vertices} vertices (zoom)", window),
    ):
        v, t = mesh.vertices, mesh.triangles
        bad = min_angles(v, t) < 5.0
        colors = np.where(bad[:, None], [[0.9, 0.3, 0.3, 0.9]], [[0.75, 0.85, 1.0, 1.0]])
        pc = PolyCollection(v[t], facecolors=colors, edgecolors="0.3", linewidths=0.15)
        ax.add_collection(pc)
        ax.plot(pts[:, 0], pts[:, 1], ".", ms=0.8 if win is None else 2.0, color="k")
        if win is None:
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
        else:
            ax.set_xlim(win[0], win[1])
            ax.set_ylim(win[2], win[3])
        ax.set_aspect("equal")
        if a.sketch.endswith(".svg"):
            ax.invert_yaxis()  # SVG coordinates are y-down
        ax.set_title(f"{title}; {100 * bad.mean():.1f} % of triangles < 5 deg (red)", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(f"{a.sketch}: {sum(len(s) for s in shape.strokes)} stroke samples", fontsize=10)
    fig.tight_layout()
    a.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = a.out.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=130)
    tmp.replace(a.out)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
