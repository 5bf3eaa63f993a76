"""Meshes of every corpus sketch: default, quality and max_area, with their figures.

Run (from the repository root)::

    PYTHONPATH=python python benches/mesh_corpus.py [--quality 20] [--area-div 2000]
        [--only NAME,NAME] [--json out.json]

For each ``.svg`` / ``.scap`` sketch of ``../shared/sketches`` (the original code's
``.m`` files are the same drawings): the shape at its defaults, then

* ``default``: ``shape.triangulate()``;
* ``quality``: ``shape.triangulate(quality=Q)``;
* ``area``: ``shape.triangulate(max_area=shape.area / D)``;

and per mesh: vertices over stroke samples, the minimum angle, the share of triangles
under 5 degrees (and, for ``quality``, under Q among the triangles refined: area above
the ``min_area`` default), whether the refinement completed within its vertex budget,
the time, and any failure (an exception, or text printed on stdout/stderr by C code,
caught at the file-descriptor level).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
from _corpus import (  # noqa: E402
    input_samples,
    min_angles,
    refined_triangles,
    sketch_files,
    triangulate_captured,
)


def measure(shape, n_ref: int, q: float | None, **kw) -> dict:
    mesh, out = triangulate_captured(shape, kw)
    if mesh is None:
        return out
    ang = min_angles(mesh.vertices, mesh.triangles)
    out.update(
        V=mesh.n_vertices,
        F=mesh.n_triangles,
        ratio=mesh.n_vertices / n_ref,
        min_angle=float(ang.min()),
        under5=float(np.mean(ang < 5.0)),
        complete=mesh.info.get("refinement_complete"),
        area_rel=abs(mesh.area / shape.area - 1.0),
        outside=mesh.info.get("outside_samples"),
    )
    if q is not None:
        out["under_q_refined"] = float(np.mean(ang[refined_triangles(mesh)] < q - 1e-9))
    return out


def main() -> int:
    import alphacontours as ac

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quality", type=float, default=20.0)
    ap.add_argument("--area-div", type=float, default=2000.0)
    ap.add_argument("--only", default="")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    files = sketch_files(a.only)
    rows = []
    print(
        "| sketch | samples | default V/n, min angle, <5deg | "
        f"quality={a.quality:g}: V/n, min angle, <{a.quality:g} (refined), complete, s | "
        f"area/{a.area_div:g}: V/n, s | failures |"
    )
    print("|---|---|---|---|---|---|")
    for p in files:
        name = f"{p.parent.name}/{p.name}"
        try:
            shape = ac.alpha_contours(ac.load(p))
        except Exception as e:
            print(f"| {name} | shape failed: {e} |")
            continue
        n_s = int(sum(len(s) for s in shape.strokes))
        n_c = int(sum(len(c.points) for c in shape.contours))
        n_ref = input_samples(shape)
        d = measure(shape, n_ref, None)
        qm = measure(shape, n_ref, a.quality, quality=a.quality)
        am = measure(shape, n_ref, None, max_area=shape.area / a.area_div)
        fails = [
            f"{k}: {m['error'] or 'printed ' + repr(m['printed'])}"
            for k, m in (("default", d), ("quality", qm), ("area", am))
            if m["error"] or m["printed"]
        ]
        rows.append(
            {
                "sketch": name,
                "samples": n_s,
                "contour_points": n_c,
                "default": d,
                "quality": qm,
                "area": am,
            }
        )

        def cell(m: dict, *keys: str) -> str:
            if m.get("V") is None:
                return "FAILED"
            parts = []
            for k in keys:
                x = m[k]
                if k in ("under5", "under_q_refined"):
                    parts.append(f"{100 * x:.2f}%")
                elif isinstance(x, float):
                    parts.append(f"{x:.2f}")
                else:
                    parts.append(str(x))
            return ", ".join(parts)

        print(
            f"| {name} | {n_s} | {cell(d, 'ratio', 'min_angle', 'under5')} | "
            f"{cell(qm, 'ratio', 'min_angle', 'under_q_refined', 'complete', 'seconds')} | "
            f"{cell(am, 'ratio', 'seconds')} | {'; '.join(fails) or '-'} |",
            flush=True,
        )
    ok = [r for r in rows if all(r[k].get("V") for k in ("default", "quality", "area"))]
    printed = sum(bool(r[k]["printed"]) for r in rows for k in ("default", "quality", "area"))
    print(
        f"\n{len(ok)} of {len(rows)} sketches meshed in all three settings; "
        f"{printed} runs printed something"
    )
    for k in ("default", "quality", "area"):
        rs = [r[k]["ratio"] for r in ok]
        if rs:
            print(
                f"{k}: vertices / samples median {np.median(rs):.2f}, max {max(rs):.2f}; "
                f"min angle min {min(r[k]['min_angle'] for r in ok):.3g} deg; "
                f"time max {max(r[k]['seconds'] for r in ok):.2f} s"
            )
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
