"""Heat leakage across empty space: the sketch shape's Laplacian against the baselines
(paper Sec. 7, Fig. 20).

Run (from the repository root)::

    PYTHONPATH=python python benches/heat_leakage.py [--out docs] [--no-pictures]

For each sketch (seven of the shared corpus when ``../shared`` is there, and a generated
spiral) a unit point source sits in turn at the middle sample of each of the 8 longest
strokes (8 evenly spaced samples of the spiral's single stroke), and the heat equation
runs to ``t = (0.1 d)^2`` (``d`` the bounding-box diagonal; heat spreads over about
``sqrt(4 t) = 0.2 d``) in 50 implicit Euler steps (``M + dt L`` factorised once per
method, one run per source) on

* the triangulated sketch shape (cotangent Laplacian, lumped mass), automatic alpha
  (the spiral: ``alpha = 0.6`` times its turn spacing, so that ``2 alpha`` exceeds the
  spacing; a lone stroke's automatic alpha is about its sampling step);
* the classical alpha shape of the same samples at the same alpha;
* the point-cloud Laplacian of Sharp and Crane 2020 (when ``robust-laplacian`` is
  installed);
* the raster graph Laplacian of the pixels within alpha of the strokes (512 px on the
  long side, 4-neighbour).

*Far* stroke samples are those not alpha-connected to the source: in another connected
component of the sketch shape, or with a geodesic distance inside the shape (Dijkstra
over the mesh edges) more than 3 times their Euclidean distance to the source, and more
than alpha away from it. The table gives the share of the heat on the strokes (each
sample weighted by its arc length) that sits on far samples at time ``t``: heat that
leaked through empty space, mean and maximum over the sources. The same samples are used
for every method, so the shares are comparable. The pictures show the first source.
Writes ``OUT/heat_leakage.md`` and ``OUT/heat_leakage_<sketch>.png``.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

import alphacontours as ac  # noqa: E402
from alphacontours.baselines import (  # noqa: E402
    as_domain,
    classical_alpha_shape,
    point_cloud_laplacian,
    raster_laplacian,
)
from alphacontours.heat import HeatResult, HeatSolver, draw_domain_function  # noqa: E402

SHARED = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
CORPUS = [
    "alphacontours-paper/hand.svg",
    "alphacontours-paper/Flower_fig4.svg",
    "alphacontours-paper/fish.svg",
    "alphacontours-paper/Snail_more_pts.svg",
    "alphacontours-paper/Koala.svg",
    "alphacontours-paper/bear.svg",
    "alphacontours-paper/dancer2.svg",
]
STEPS = 50
GEO_FACTOR = 3.0
N_SOURCES = 8


SPIRAL_GAP = 8.0
SPIRAL_ALPHA = 0.6 * SPIRAL_GAP


def spiral_sketch() -> ac.Sketch:
    """An Archimedean spiral stroke, 4 turns ``SPIRAL_GAP`` = 8 units apart, sampled every
    unit: the turns are close in the plane but far along the stroke."""
    b = SPIRAL_GAP / (2 * np.pi)
    th = np.linspace(2 * np.pi, 10 * np.pi, 20000)
    p = np.c_[b * th * np.cos(th), b * th * np.sin(th)]
    seg = np.r_[0.0, np.cumsum(np.hypot(*np.diff(p, axis=0).T))]
    s = np.arange(0.0, seg[-1], 1.0)
    pts = np.c_[np.interp(s, seg, p[:, 0]), np.interp(s, seg, p[:, 1])]
    return ac.Sketch.from_polylines([pts])


def source_points(shape: ac.SketchShape, k: int) -> np.ndarray:
    """The middle samples of the ``k`` longest strokes (longest first); for a single
    stroke, ``k`` samples evenly spaced along it."""
    lengths = [
        float(np.hypot(*np.diff(s, axis=0).T).sum()) if len(s) > 1 else 0.0 for s in shape.strokes
    ]
    order = np.argsort(lengths, kind="stable")[::-1]
    if len(shape.strokes) == 1:
        s = shape.strokes[0]
        return s[((2 * np.arange(k) + 1) * len(s)) // (2 * k)]
    return np.array([shape.strokes[i][len(shape.strokes[i]) // 2] for i in order[:k]])


def sample_weights(strokes: list[np.ndarray]) -> list[np.ndarray]:
    """Arc length per sample: half of each adjacent segment."""
    out = []
    for s in strokes:
        seg = np.hypot(*np.diff(s, axis=0).T) if len(s) > 1 else np.zeros(0)
        w = np.zeros(len(s))
        w[:-1] += 0.5 * seg
        w[1:] += 0.5 * seg
        out.append(w)
    return out


def far_samples(mesh: ac.SketchMesh, source: int, alpha: float) -> list[np.ndarray]:
    """Per stroke, the samples not alpha-connected to the source vertex."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    v, t = mesh.vertices, mesh.triangles
    e = np.unique(
        np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0
    )
    w = np.hypot(*(v[e[:, 0]] - v[e[:, 1]]).T)
    g = sp.coo_matrix((w, (e[:, 0], e[:, 1])), shape=(len(v), len(v))).tocsr()
    geo = dijkstra(g, directed=False, indices=source)
    euc = np.hypot(*(v - v[source]).T)
    far = ~np.isfinite(geo) | ((geo > GEO_FACTOR * euc) & (euc > alpha))
    return [far[np.asarray(ids)] for ids in mesh.stroke_vertices]


def leakage(strokes_u: list[np.ndarray], far: list[np.ndarray], w: list[np.ndarray]) -> float:
    tot = sum(float(np.sum(np.maximum(u, 0) * ww)) for u, ww in zip(strokes_u, w))
    leak = sum(float(np.sum(np.maximum(u, 0) * ww * f)) for u, f, ww in zip(strokes_u, far, w))
    return leak / tot if tot > 0 else float("nan")


def picture(path: Path, name: str, shape, results, far, decades: float = 4.0) -> None:
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    k = len(results)
    x0, y0, x1, y1 = shape.bbox
    aspect = (y1 - y0) / max(x1 - x0, 1e-300)
    pw = 2.6
    fig = Figure(figsize=(pw * k, pw * min(max(aspect, 0.5), 1.6) + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, k, squeeze=False)[0]
    cmap = colormaps["plasma"]
    for ax, (label, res, share) in zip(axes, results):
        top = float(np.max(res.u))
        bottom = top * 10.0**-decades
        norm = LogNorm(bottom, top)
        u = np.where(res.u > bottom, res.u, 0.5 * bottom)
        draw_domain_function(
            res.domain, u, ax, cmap=cmap.with_extremes(under="0.92"), norm=norm, alpha=0.45
        )
        segs, vals, fsegs = [], [], []
        for s, f, fr in zip(shape.strokes, res.strokes, far):
            if len(s) < 2:
                continue
            segs.append(np.stack([s[:-1], s[1:]], axis=1))
            vals.append(0.5 * (f[:-1] + f[1:]))
            fsegs.append(fr[:-1] & fr[1:])
        seg = np.concatenate(segs)
        val = np.concatenate(vals)
        lc = LineCollection(
            list(seg), cmap=cmap.with_extremes(under="0.6"), norm=norm, linewidths=0.9
        )
        lc.set_array(np.where(val > bottom, val, 0.5 * bottom))
        ax.add_collection(lc)
        src = res.domain.vertices[res.source_vertex]
        ax.plot([src[0]], [src[1]], "*", color="cyan", ms=9, mec="k", mew=0.5)
        ax.set_aspect("equal")
        ax.set_xlim(x0, x1)
        ax.set_ylim(y1, y0)  # y down, as drawn
        ax.set_axis_off()
        ax.set_title(f"{label}: {100 * share:.2f}% leaked", fontsize=8)
    fig.suptitle(f"{name}: heat at t = (0.1 d)^2, log scale over {decades:g} decades", fontsize=8)
    fig.savefig(path, dpi=72, facecolor="white")


def run_one(name: str, sketch: ac.Sketch, out: Path | None, alpha: float | None = None) -> dict:
    t0 = time.perf_counter()
    shape = ac.alpha_contours(sketch, alpha=alpha)
    mesh = shape.triangulate()
    t_shape = time.perf_counter() - t0
    x0, y0, x1, y1 = shape.bbox
    d = float(np.hypot(x1 - x0, y1 - y0))
    t = (0.1 * d) ** 2
    pts = source_points(shape, N_SOURCES)
    ours = as_domain(mesh)
    w = sample_weights(shape.strokes)
    fars = [far_samples(mesh, int(ours.nearest_vertex(p)[0]), shape.alpha) for p in pts]
    total_w = sum(float(np.sum(ww)) for ww in w)
    row: dict = {
        "name": name,
        "samples": int(sum(len(s) for s in shape.strokes)),
        "alpha": shape.alpha,
        "sources": len(pts),
        "far": float(
            np.mean([sum(float(np.sum(ww * f)) for ww, f in zip(w, far)) / total_w for far in fars])
        ),
        "t": t,
        "V": mesh.n_vertices,
        "shape_s": t_shape,
    }
    domains = [
        ("alpha contours", lambda: ours),
        ("alpha shape", lambda: classical_alpha_shape(shape)),
    ]
    try:
        import robust_laplacian  # noqa: F401

        domains.append(("point cloud", lambda: point_cloud_laplacian(shape)))
    except ImportError:
        pass
    domains.append(("raster", lambda: raster_laplacian(shape, resolution=512)))
    results = []
    for label, make in domains:
        t1 = time.perf_counter()
        dom = make()
        solver = HeatSolver(dom, t / STEPS)  # factor once, one run per source
        shares = []
        for k, (p, far) in enumerate(zip(pts, fars)):
            s = int(dom.nearest_vertex(p)[0])
            u0, load0 = solver.point_source(s)
            u, _ = solver.run(u0, STEPS, load0=load0)
            strokes_u = dom.restrict_to_strokes(u)
            shares.append(leakage(strokes_u, far, w))
            if k == 0:
                first = HeatResult(u, strokes_u, s, t, t / STEPS, STEPS, dom)
        row[label] = float(np.mean(shares))
        row[label + " max"] = float(np.max(shares))
        row[label + " s"] = time.perf_counter() - t1
        row[label + " n"] = dom.n_vertices
        results.append((label, first, shares[0]))
    if out is not None:
        stem = name.split(" ")[0].replace("/", "_").rsplit(".", 1)[0]
        picture(out / f"heat_leakage_{stem}.png", name, shape, results, fars[0])
        row["png"] = f"heat_leakage_{stem}.png"
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs"), help="output folder (default docs/)")
    ap.add_argument("--no-pictures", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cases: list = []
    if (SHARED / "sketches").is_dir():
        cases += [(n, ac.load(SHARED / "sketches" / n)) for n in CORPUS]
    else:
        print(f"(the shared corpus is not there: {SHARED / 'sketches'}; spiral only)")
    cases = [(n, sk, None) for n, sk in cases]
    cases.append((f"spiral (generated, alpha {SPIRAL_ALPHA:g})", spiral_sketch(), SPIRAL_ALPHA))
    rows = []
    for name, sk, alpha in cases:
        r = run_one(name, sk, None if args.no_pictures else out, alpha)
        rows.append(r)
        print(
            f"{name}: "
            + ", ".join(
                f"{k} {100 * r[k]:.2f}%"
                for k in r
                if k in ("alpha contours", "alpha shape", "point cloud", "raster")
            ),
            flush=True,
        )
    methods = [
        m for m in ("alpha contours", "alpha shape", "point cloud", "raster") if m in rows[0]
    ]
    lines = [
        "# Heat leakage across empty space (paper Fig. 20)",
        "",
        "Generated by `PYTHONPATH=python python benches/heat_leakage.py` "
        f"({platform.python_version()}, {platform.machine()}).",
        "",
        f"Unit point source at the middle sample of each of the {N_SOURCES} longest strokes "
        f"(spiral: {N_SOURCES} samples along it), one at a time; heat equation to "
        f"t = (0.1 d)^2 (d: bbox diagonal) in {STEPS} implicit Euler steps. *Far* samples: "
        "not alpha-connected to the source (another component of the sketch shape, or "
        f"geodesic distance in the shape > {GEO_FACTOR:g} x Euclidean distance and more than "
        "alpha away). Columns: share of the heat on the strokes (arc-length weighted) that "
        "is on far samples, i.e. leaked through empty space (mean / max over the sources); "
        "lower is better. "
        "Raster: 512 px on the long side, 4-neighbour graph, pixels within alpha of a "
        "stroke. Alpha: our automatic alpha (spiral: 0.6 x its turn spacing), used by every "
        "method. Pictures: the first source.",
        "",
        "| sketch | samples | alpha | far samples (arc length) | "
        + " | ".join(f"{m} leak (mean / max)" for m in methods)
        + " | nodes (ours / "
        + " / ".join(methods[1:])
        + ") | seconds ("
        + " / ".join(methods)
        + ") |",
        "|---|---|---|---|" + "---|" * len(methods) + "---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['name']} | {r['samples']} | {r['alpha']:.4g} | {100 * r['far']:.1f}% | "
            + " | ".join(f"{100 * r[m]:.2f}% / {100 * r[m + ' max']:.2f}%" for m in methods)
            + " | "
            + " / ".join(str(r[m + " n"]) for m in methods)
            + " | "
            + " / ".join(f"{r[m + ' s']:.2f}" for m in methods)
            + " |"
        )
    if not args.no_pictures:
        lines += ["", "Pictures (log colour scale; grey: below 1e-4 of the maximum):", ""]
        lines += [f"![{r['name']}]({r['png']})" for r in rows]
    text = "\n".join(lines) + "\n"
    (out / "heat_leakage.md").write_text(text)
    print()
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
