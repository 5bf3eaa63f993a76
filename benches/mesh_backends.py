"""The two mesh backends (``spade``, ``triangle``) side by side on the corpus.

Run (from the repository root)::

    PYTHONPATH=python python benches/mesh_backends.py [--only DR_05,Witch_08] [--json out.json]

For each ``.svg`` / ``.scap`` sketch of ``../shared/sketches`` (its default shape, and
the same shape with its holes filled, ``select_pieces(shape, fill_holes=True)``), each
backend and each setting (``default``; ``quality=20``; ``max_area=area/2000``): success,
whether every stroke sample is a vertex at its position, whether C code printed anything
on fds 1/2, vertices per input sample (``max(stroke samples, contour points)``, the
budget's unit: 10), the minimum angle, the share of triangles under 20 degrees among
those above ``(1e-3 diagonal)^2 / 2`` (spade's ``min_area`` default), whether the
refinement completed, the boundary edges with an obtuse opposite angle (negative
cotangent weights; in the JSON), and the time. The last lines sum up, per backend, the runs that
break one of the criteria for the default backend.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
import _corpus  # noqa: E402

SETTINGS = ("default", "quality=20", "max_area=area/2000")


def run(shape, backend: str, setting: str, n_ref: int) -> dict:
    kw: dict = {"backend": backend}
    if setting == "quality=20":
        kw["quality"] = 20.0
    elif setting.startswith("max_area"):
        kw["max_area"] = shape.area / 2000.0
    mesh, r = _corpus.triangulate_captured(shape, kw, limit=160)
    if mesh is None:
        return r
    v = mesh.vertices
    tol = 1e-9 * float(np.ptp(v))
    ok = all(
        len(ids) == len(s) and np.all(ids >= 0) and np.abs(v[ids] - s).max(initial=0) <= tol
        for s, ids in zip(shape.strokes, mesh.stroke_vertices)
    )
    ang = _corpus.min_angles(v, mesh.triangles)
    big = _corpus.refined_triangles(mesh)  # above the spade min_area default
    r.update(
        under20_big=float(np.mean(ang[big] < 20.0 - 1e-9)),
        V=mesh.n_vertices,
        per_sample=mesh.n_vertices / n_ref,
        min_angle=float(ang.min()),
        complete=mesh.info.get("refinement_complete"),
        boundary_edges_obtuse=obtuse_boundary_edges(mesh),
        samples_ok=bool(ok),
        area_rel=abs(mesh.area / shape.area - 1.0),
    )
    return r


def obtuse_boundary_edges(mesh) -> tuple[int, int]:
    """(boundary edges, those with an obtuse opposite angle: a negative cotan weight)."""
    t = mesh.triangles
    e = np.concatenate([t[:, [0, 1, 2]], t[:, [1, 2, 0]], t[:, [2, 0, 1]]])  # a, b, apex
    n = len(mesh.vertices)
    bnd = ~np.isin(e[:, 1] * n + e[:, 0], e[:, 0] * n + e[:, 1])
    be = e[bnd]
    u = mesh.vertices[be[:, 0]] - mesh.vertices[be[:, 2]]
    w = mesh.vertices[be[:, 1]] - mesh.vertices[be[:, 2]]
    return len(be), int(np.sum(np.einsum("ij,ij->i", u, w) < 0))


def problems(r: dict) -> list[str]:
    out = []
    if r["error"]:
        out.append(r["error"])
    if r["printed"]:
        out.append(f"printed {r['printed']!r}")
    if r.get("samples_ok") is False:
        out.append("a stroke sample is not a vertex")
    if r.get("per_sample", 0.0) > 10.0:
        out.append(f"{r['per_sample']:.1f} vertices per sample")
    return out


def main() -> int:
    import alphacontours as ac

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    files = _corpus.sketch_files(a.only)
    rows = []
    print(
        "| sketch | holes | setting | backend | s | V | V/n | min angle | <20 deg (big) "
        "| complete | problems |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for p in files:
        name = f"{p.parent.name}/{p.name}"
        shape = ac.alpha_contours(ac.load(p))
        filled = ac.select_pieces(shape, fill_holes=True)
        for holes, sh in (("kept", shape), ("filled", filled)):
            n_ref = _corpus.input_samples(sh)
            for setting in SETTINGS:
                for backend in ("spade", "triangle"):
                    r = run(sh, backend, setting, n_ref)
                    r.update(sketch=name, holes=holes, setting=setting, backend=backend)
                    rows.append(r)
                    pr = "; ".join(problems(r))
                    print(
                        f"| {name} | {holes} | {setting} | {backend} | {r['seconds']:.3f} | "
                        f"{r.get('V', '-')} | {r.get('per_sample', float('nan')):.2f} | "
                        f"{r.get('min_angle', float('nan')):.2f} | "
                        f"{100 * r.get('under20_big', float('nan')):.2f} % | "
                        f"{r.get('complete')} | {pr} |",
                        flush=True,
                    )
    print()
    for backend in ("spade", "triangle"):
        mine = [r for r in rows if r["backend"] == backend]
        bad = [r for r in mine if problems(r)]
        inc = [r for r in mine if r.get("complete") is False]
        print(
            f"{backend}: {len(mine) - len(bad)} / {len(mine)} runs meet the criteria; "
            f"{len(inc)} refinements stopped by the vertex budget; slowest "
            f"{max(r['seconds'] for r in mine):.2f} s"
        )
        for r in bad:
            print(f"  {r['sketch']} ({r['holes']}, {r['setting']}): {'; '.join(problems(r))}")
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
