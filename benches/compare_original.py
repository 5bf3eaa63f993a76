# ruff: noqa: E501  (report prose)
"""Agreement with the original code, tightness, sampling robustness and conservativeness
on the shared corpus; writes ``docs/original_differences.md`` and its pictures.

    python benches/compare_original.py            # needs ../shared and shapely

Sections:
1. IoU with the original binary's shape, on its own preprocessed curves and at its alpha
   (``reference/original_cpp/*.json``), for four configurations: our defaults, ours at the
   original's discretization (``gap_targets="samples"``), all of the original's options
   but its connectivity test, and all of them; area against the classical alpha shape
   (``peers_classical_alpha_shape_area``).
2. Pictures (ours | original) of every sketch where the IoU is below 0.95.
3. Convergence of the sample gap rule to the continuous one as the step shrinks.
4. Conservativeness (the paper's Table 1): on the cluster drawings, the share of
   same-cluster sample pairs on two different strokes, within alpha of each other, whose
   connecting segment leaves the shape, at alpha, 1.25 alpha and 2 alpha.
5. Robustness (Fig. 18): IoU between the shapes at alpha, 1.25 alpha, 2 alpha, and at
   steps h and h/4, on every corpus sketch.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("ALPHACONTOURS_SHARED", ROOT.parent / "shared"))
REF = SHARED / "reference" / "original_cpp"
DOCS = ROOT / "docs"
PICS = DOCS / "original_differences"

CONFIGS = {
    "default": {},
    "samples": {"gap_targets": "samples"},
    "paper connectivity": {
        "gap_targets": "samples",
        "gap_rule": "original",
        "ball_distance": "vertices",
    },
    "original": {
        "gap_targets": "samples",
        "gap_rule": "original",
        "ball_distance": "vertices",
        "connectivity": "original",
    },
}


def reference_files() -> list[Path]:
    files = sorted(REF.glob("*__*.json"))
    files += sorted((REF / "supplementary_sa_cluster").glob("*.json"))
    return [f for f in files if isinstance(json.loads(f.read_text()), dict)]


def picture(name: str, ours, ref: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from alphacontours.metrics import geometry_of, original_geometry

    fig = Figure(figsize=(12, 6))
    axs = fig.subplots(1, 2)
    curves = [np.asarray(c, float) for c in ref["curves"]]
    for ax, g, title, gaps in (
        (axs[0], geometry_of(ours), "ours (default options)", ours.gap_segments),
        (axs[1], original_geometry(ref["contours"]), "original", np.asarray(ref["gap_segments"])),
    ):
        for p in getattr(g, "geoms", [g]):
            if p.is_empty:
                continue
            xs, ys = p.exterior.xy
            ax.fill(xs, ys, color="#9ecae1", lw=0)
            for h in p.interiors:
                xs, ys = h.xy
                ax.fill(xs, ys, color="white", lw=0)
        for c in curves:
            ax.plot(c[:, 0], c[:, 1], "k-", lw=0.4)
        for s in np.asarray(gaps).reshape(-1, 2, 2):
            ax.plot(s[:, 0], s[:, 1], "-", color="#d62728", lw=0.3)
        ax.set_aspect("equal")
        ax.invert_yaxis()
        ax.set_title(f"{title}: area {g.area:.0f}")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(name)
    fig.savefig(out, dpi=72, bbox_inches="tight")


#: A chord that leaves the shape by at most this many alphas is a hairline separation.
HAIRLINE = 0.05


def close_pairs(pts: np.ndarray, curve: np.ndarray, cluster: np.ndarray, radius: float):
    """Across-the-strip pairs (a proxy of the paper's isoline pairs): each sample with its
    nearest sample on another curve of the same cluster, if within ``radius``."""
    from scipy.spatial import cKDTree

    pairs = []
    for c in np.unique(cluster):
        idx = np.flatnonzero(cluster == c)
        if len(idx) < 2:
            continue
        k = min(16, len(idx))
        d, nb = cKDTree(pts[idx]).query(pts[idx], k=k, distance_upper_bound=radius)
        for j in range(1, k):
            ok = np.isfinite(d[:, j])
            other = np.where(ok, idx[np.minimum(nb[:, j], len(idx) - 1)], -1)
            good = ok & (curve[np.maximum(other, 0)] != curve[idx])
            d[good, 1:] = np.inf  # keep the first such neighbour only
            pairs.extend(zip(idx[good], other[good]))
    return np.unique(np.sort(np.array(pairs, dtype=int).reshape(-1, 2), axis=1), axis=0)


def separation_depths(geom, a: np.ndarray, b: np.ndarray, n_probes: int = 15) -> np.ndarray:
    """For each chord ``a[i] b[i]``, how far it leaves the polygon ``geom`` (sketch
    units): the largest distance to ``geom`` over ``n_probes`` interior points (0: the
    chord stays inside, up to the probes)."""
    import shapely

    if len(a) == 0:
        return np.zeros(0)
    w = np.linspace(0.0, 1.0, n_probes + 2)[1:-1][None, :, None]
    probe = (a[:, None, :] * (1 - w) + b[:, None, :] * w).reshape(-1, 2)
    shapely.prepare(geom)
    inside = shapely.contains_xy(geom, probe[:, 0], probe[:, 1])
    depth = np.zeros(len(probe))
    out = np.flatnonzero(~inside)
    if len(out):
        depth[out] = shapely.distance(geom, shapely.points(probe[out]))
    return depth.reshape(len(a), n_probes).max(axis=1)


def conservativeness(ref: dict, scap: Path, factors=(1.0, 1.25, 2.0)) -> dict:
    """Separated close pairs on the original's curves of a cluster drawing, for our shape
    at ``factors`` x the original's alpha and for the original's shape at its alpha."""
    from scipy.spatial import cKDTree

    import alphacontours as ac
    from alphacontours.metrics import geometry_of, original_geometry

    sk = ac.load(scap)
    raw = np.concatenate(sk.strokes)
    raw_cluster = np.concatenate([np.full(len(s), c) for s, c in zip(sk.strokes, sk.clusters)])
    curves = [np.asarray(c, float) for c in ref["curves"]]
    pts = np.concatenate(curves)
    curve = np.concatenate([np.full(len(c), i) for i, c in enumerate(curves)])
    cluster = raw_cluster[cKDTree(raw).query(pts)[1]]
    alpha = float(ref["alpha"])
    pairs = close_pairs(pts, curve, cluster, alpha)
    a, b = pts[pairs[:, 0]], pts[pairs[:, 1]]
    res: dict = {"pairs": len(pairs), "alpha": alpha, "ours": [], "a": a, "b": b}
    for f in factors:
        shape = ac.alpha_contours(curves, alpha=f * alpha, preprocess=False)
        res["ours"].append(separation_depths(geometry_of(shape), a, b))
    res["original"] = (
        separation_depths(original_geometry(ref["contours"]), a, b)
        if ref["status"] == "ok"
        else None
    )
    return res


def _shares(depth: np.ndarray | None, alpha: float) -> str:
    if depth is None:
        return "—"
    genuine = np.mean(depth > HAIRLINE * alpha)
    hair = np.mean((depth > 0) & (depth <= HAIRLINE * alpha))
    return f"{100 * genuine:.2f}% ({100 * hair:.2f}%)"


def separation_picture(name: str, ref: dict, res: dict, out: Path) -> None:
    """Ours at alpha | original at alpha, the genuinely separated chords in red."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    import alphacontours as ac
    from alphacontours.metrics import geometry_of, original_geometry

    curves = [np.asarray(c, float) for c in ref["curves"]]
    ours = geometry_of(ac.alpha_contours(curves, alpha=ref["alpha"], preprocess=False))
    fig = Figure(figsize=(12, 6))
    axs = fig.subplots(1, 2)
    for ax, g, depth, title in (
        (axs[0], ours, res["ours"][0], "ours at alpha"),
        (axs[1], original_geometry(ref["contours"]), res["original"], "original at alpha"),
    ):
        for p in getattr(g, "geoms", [g]):
            if p.is_empty:
                continue
            ax.fill(*p.exterior.xy, color="#9ecae1", lw=0)
            for h in p.interiors:
                ax.fill(*h.xy, color="white", lw=0)
        for c in curves:
            ax.plot(c[:, 0], c[:, 1], "k-", lw=0.4)
        sel = depth > HAIRLINE * res["alpha"]
        segs = np.stack([res["a"][sel], res["b"][sel]], axis=1)
        ax.add_collection(LineCollection(list(segs), colors="#d62728", linewidths=1.2))
        ax.set_aspect("equal")
        ax.invert_yaxis()
        ax.set_title(
            f"{title}: {int(sel.sum())} of {len(sel)} pairs separated by > {HAIRLINE:g} alpha"
        )
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(name)
    fig.savefig(out, dpi=72, bbox_inches="tight")


PRETZEL_NOTE = (
    "**The remaining genuine cases.** *pretzel* (and to a lesser degree *lady*, "
    "*fairydenc*, *loop*): each loop of the pretzel is drawn as two or three long passes "
    "that run within alpha of each other in the middle and fan out at their ends. Gap "
    "segments start at stroke endpoints only, so nothing joins two passes along their "
    "middle: the strip between them is one face of the arrangement together with the "
    "fanned-out ends, and a face is kept or carved as a whole. Where the passes diverge "
    "the face holds an empty alpha-ball, so the whole face is carved, including its "
    "narrow part where the passes are closer than alpha, and the pairs across it are "
    "separated by a deep cut, not a hairline. This is the definition at work, not a "
    "numerical effect: the original's shape has the same cuts (more of them: its clearance "
    "to vertices overestimates the empty balls). The picture shows ours (left) and the "
    "original (right) at alpha, genuinely separated chords in red. At 1.25 alpha most of "
    "these strips close (the paper's remark on tight clusters leading to an "
    "underestimated radius)."
)


def connectivity_hops(ref: dict, shape) -> dict:
    """The original's gap segments that ours (with all of the original's options) does not
    make, classified by how their two ends are connected by the curves inside the
    endpoint's alpha-ball: 0 along one curve piece, 1 through one intersection, 2+ through
    more curves, "none" not connected (the definition's gap-segment candidates)."""
    from collections import deque

    import shapely
    from scipy.spatial import cKDTree

    alpha = float(ref["alpha"])
    curves = [np.asarray(c, float) for c in ref["curves"]]
    lines = [shapely.LineString(c) for c in curves if len(c) >= 2]
    tree = shapely.STRtree(lines)
    ours = shape.gap_segments.reshape(-1, 4)
    theirs = np.asarray(ref["gap_segments"], float).reshape(-1, 4)
    # the reference prints 6 significant digits: match within 1e-2 units
    d = cKDTree(np.vstack([ours, ours[:, [2, 3, 0, 1]]])).query(theirs)[0]
    missing = theirs[d >= 1e-2]
    d2 = cKDTree(np.vstack([theirs, theirs[:, [2, 3, 0, 1]]])).query(ours)[0]
    extra = int(np.sum(d2 >= 1e-2))
    ends = cKDTree(np.array([c[0] for c in curves] + [c[-1] for c in curves]))

    def hops(p: np.ndarray, q: np.ndarray) -> int:
        disk = shapely.Point(p).buffer(alpha * (1 + 1e-9), quad_segs=64)
        pieces = []
        for i in tree.query(disk):
            g = lines[i].intersection(disk)
            pieces += [x for x in getattr(g, "geoms", [g]) if x.geom_type == "LineString"]
        P, Q = shapely.Point(p), shapely.Point(q)
        src = [k for k, g in enumerate(pieces) if g.distance(P) < 1e-3]
        dst = {k for k, g in enumerate(pieces) if g.distance(Q) < 1e-3}
        dist = dict.fromkeys(src, 0)
        todo = deque(src)
        while todo:
            u = todo.popleft()
            if u in dst:
                return dist[u]
            for v in range(len(pieces)):
                if v not in dist and pieces[u].distance(pieces[v]) < 1e-9:
                    dist[v] = dist[u] + 1
                    todo.append(v)
        return 99

    counts = {"0": 0, "1": 0, "2+": 0, "none": 0}
    for sg in missing:
        a, b = sg[:2], sg[2:]
        h = [hops(x, y) for x, y in ((a, b), (b, a)) if ends.query(x)[0] < 1e-2]
        h = max(h) if h else 99
        counts["none" if h == 99 else "2+" if h >= 2 else str(h)] += 1
    return {
        "ours": len(ours),
        "original": len(theirs),
        "missing": len(missing),
        "extra": extra,
        **counts,
    }


CONNECTIVITY_NOTE = (
    "**The original's connectivity test** (`connectivity=\"original\"`, part of "
    "`ShapeOptions.original()`). The original code (`ballContainsShortestPathBetweenPoints` "
    "in `main.cpp`) calls an endpoint p of curve i and a sample q of curve j connected only "
    "along one curve (i = j and every sample between them within alpha of p), or through "
    "the first proper crossing X of i and j listed along i that lies within alpha of p "
    "(every sample of i between p and X and of j between q and X within alpha of p). A path "
    "through a third curve, a junction at a shared sample (no proper crossing: the original "
    "ignores crossings within 1e-10 of a segment's end), or a second crossing when the "
    "first fails do not count; and the stretch between p and X is read with X's fractional "
    "index *before* the crossings were inserted into the curves, on the curves *after* "
    "insertion, so it is shifted towards the curve's start by the number of earlier "
    "insertions. Each such miss lets the original add a gap segment between points the "
    "curves already connect inside the ball, which the definition (paper Sec. 4.1) "
    "excludes, and such segments close faces. `connectivity=\"original\"` reimplements "
    "that test, stale indices included, in the gap-candidate stage "
    "(`rust/src/connectivity.rs`); the default stays the definition. Column *paper "
    "connectivity* of the table in section 1 is all of the original's options but this one, "
    "column *original* all of them."
)

STALE_NOTE = (
    "The stale indices are part of the rule as the original runs it: with the crossings' "
    "indices after insertion instead (a one-line change, `stale_indices: false` in "
    "`OriginalConnectivity::new`, measured once on this corpus), the IoU with the "
    "original's shapes is lower on 46 of these 54 drawings and higher on none (mean 0.991 "
    "against 0.995; baobab 0.965 against 0.998)."
)

REMAINING_NOTE = (
    "**What remains.** On these drawings our gap segments are the original's (up to the "
    "few in the table), and the difference is a face that the original keeps and we carve. "
    "Its exact clearance (to the stroke and gap segments) is below alpha, so the definition "
    "keeps it: with the exact distance (`ball_distance=\"segments\"`, column *IoU, exact "
    "clearance*) we agree with the original. Its clearance to the nearest sketch *vertex*, "
    "which both the original and our `ball_distance=\"vertices\"` measure, exceeds alpha at "
    "some point of the face, and we evaluate it at the circumcentres of the Delaunay "
    "triangulation of the vertices (the vertices of their Voronoi diagram, where the "
    "vertex clearance has its maxima); the original evaluates it only at the vertices of "
    "the *segment* Voronoi diagram of the face's boundary (CGAL's segment Delaunay graph), "
    "which lie on the medial axis of the segments, where the vertex clearance is smaller, "
    "and there it stays below alpha. This is a difference of the empty-ball test's candidate "
    "centres, not of the connectivity; reproducing it would need the segment Voronoi "
    "diagram of every face."
)


def main() -> int:
    if not REF.is_dir():
        print(f"no reference data at {REF}: nothing to do")
        return 0
    import alphacontours as ac
    from alphacontours.metrics import iou, original_geometry

    PICS.mkdir(parents=True, exist_ok=True)
    lines = [
        "# Differences from the original code, tightness, sampling, conservativeness",
        "",
        f"Made by `python benches/compare_original.py` on {platform.node()} "
        f"({os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}); "
        f"alphacontours {ac.__version__}.",
        "",
        "## 1. IoU with the original's shape and area against the classical alpha shape",
        "",
        "On the original binary's own preprocessed curves (`curves` in "
        "`reference/original_cpp/*.json`) at its alpha. Configurations: **default** (our "
        "options), **samples** (ours, but gap segments end at samples only: "
        '`gap_targets="samples"`, '
        "the original's discretization), **paper connectivity** (additionally "
        '`gap_rule="original"`, `ball_distance="vertices"`: all of the original\'s options but '
        "its connectivity test), **original** (all of them, `ShapeOptions.original()` on "
        'these curves: additionally `connectivity="original"`). *ours/alpha shape*: our area (default) over the CGAL '
        "alpha shape's area of the same samples at the same alpha. Time: ours, in process, on "
        "these curves (default options); the original's wall time from the reference run.",
        "",
        "| sketch | samples | alpha | IoU default | IoU samples | IoU paper connectivity "
        "| IoU original | ours/alpha shape | ours s | original s | status |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    low = []
    ok_ious = []  # (id, ious) where the original ran
    ok_refs = []  # (reference, ious) where the original ran
    ratios = []
    for f in reference_files():
        ref = json.loads(f.read_text())
        curves = [np.asarray(c, float) for c in ref["curves"]]
        shapes = {}
        t = 0.0
        for k, kw in CONFIGS.items():
            t0 = time.perf_counter()
            shapes[k] = ac.alpha_contours(curves, alpha=ref["alpha"], preprocess=False, **kw)
            if k == "default":
                t = time.perf_counter() - t0
        ok = ref["status"] == "ok"
        orig = original_geometry(ref["contours"]) if ok else None
        ious = {k: (iou(s, orig) if ok else float("nan")) for k, s in shapes.items()}
        aa = ref.get("peers_classical_alpha_shape_area")
        ratio = shapes["default"].area / aa if aa else float("nan")
        if aa:
            ratios.append(ratio)
        n = sum(len(c) for c in curves)
        cell = lambda v: "—" if v != v else f"{v:.3f}"  # noqa: E731
        lines.append(
            f"| {ref['id']} | {n} | {ref['alpha']:.4g} | {cell(ious['default'])} | "
            f"{cell(ious['samples'])} | {cell(ious['paper connectivity'])} | "
            f"{cell(ious['original'])} | {cell(ratio)} | {t:.3f} | "
            f"{ref['wall_time_s']:.2f} | {ref['status']} |"
        )
        if ok:
            ok_ious.append((ref["id"], ious))
            ok_refs.append((ref, ious))
        if ok and min(ious.values()) < 0.95:
            low.append((ref, shapes["default"], ious))
        print(lines[-1], flush=True)
    r = np.array(ratios)
    lines += [
        "",
        f"Tightness: on all {len(r)} sketches our area is at most the classical alpha shape's "
        f"(max ratio {r.max():.3f}); mean reduction {100 * (1 - r.mean()):.1f}% "
        f"(min {100 * (1 - r.max()):.1f}%, max {100 * (1 - r.min()):.1f}%; "
        "the paper reports 8% to 41%, 23% on average).",
        "",
        "## 2. Where we differ by more than 5% IoU",
        "",
        "Why, in short (the tests in `tests/test_corpus_shape.py` hold a floor for each):",
        "",
        "* **Continuous gap targets (default).** The paper (and the original) let gap "
        "segments end at samples only, so where a stroke leaves the alpha-ball the chosen "
        "segment jumps from sample to sample with the sampling step. We add the points where strokes cross the "
        "ball's circle: the continuous limit of the same rule. Section 3 shows the sample rule "
        "converging to ours as the step shrinks, and away from the original's step-4 result; "
        'with `gap_targets="samples"` we agree with the original.',
        "* **Exact clearance.** The original measures a face's clearance to boundary *vertices*, "
        "which overestimates it by up to half a segment, and carves out faces that hold no "
        "empty disc of radius alpha. We measure to segments, refining each candidate centre "
        "by a local ascent.",
        "* **Alpha-connectivity.** The original calls an endpoint and a sample alpha-connected "
        "only along one stroke or through one direct intersection; we follow any path of the "
        "sketch inside the ball. It therefore adds gap segments between points already "
        "connected through a third stroke, closing small always-interior faces (baobab); "
        '`connectivity="original"` reproduces its test (below).',
        "* **Per-component gap rule.** The paper keeps the extreme-angle segments of each "
        "alpha-connected component of candidates; the original only two per endpoint. On the "
        "tiny tu-berlin shapes (mostly slivers and a few windows) a few small faces decide "
        "the IoU.",
        "",
    ]
    for ref, shape, ious in low:
        png = PICS / f"{ref['id']}.png"
        picture(ref["id"], shape, ref, png)
        lines += [
            f"### {ref['id']}",
            "",
            "IoU " + ", ".join(f"{k} {v:.3f}" for k, v in ious.items()),
            "",
            f"![{ref['id']}](original_differences/{png.name})",
            "",
        ]
    # 2b. the original's connectivity, and what remains with all of its options
    lines += ["### The original's connectivity test", "", CONNECTIVITY_NOTE, ""]
    if ok_ious:

        def n_ok(key: str) -> int:
            return sum(v[key] >= 0.95 for _, v in ok_ious)

        worst = min(ok_ious, key=lambda x: x[1]["original"])
        changed = [
            (k, v["paper connectivity"], v["original"])
            for k, v in ok_ious
            if v["paper connectivity"] < 0.95 or v["original"] < 0.95
        ]
        lines += [
            f"Of the {len(ok_ious)} drawings where the original ran, IoU >= 0.95 on "
            f"{n_ok('original')} with all of its options and on {n_ok('paper connectivity')} "
            "with all but its connectivity test; lowest with all of them "
            f"{worst[1]['original']:.3f} ({worst[0]}). Below 0.95 in either: "
            + "; ".join(f"{k} {a:.3f} -> {b:.3f}" for k, a, b in changed)
            + ". Change of the IoU from the paper's connectivity to the original's: from "
            f"{min(v['original'] - v['paper connectivity'] for _, v in ok_ious):+.3f} to "
            f"{max(v['original'] - v['paper connectivity'] for _, v in ok_ious):+.3f}.",
            "",
            STALE_NOTE,
            "",
        ]
    missing = [(r, ious) for r, _, ious in low if ious["original"] < 0.95]
    if missing:
        lines += [
            "### Remaining differences with all of the original's options (IoU original < 0.95)",
            "",
            "Gap segments of the original that ours (all of the original's options) does not "
            "make, by how their ends are connected by the curves inside the endpoint's "
            "alpha-ball (0: along one curve piece, 1: through one intersection, 2+: through "
            "more curves, none: not connected); ours that the original does not make; the IoU "
            'with all of the original\'s options but `ball_distance="segments"`.',
            "",
            "| sketch | IoU original | our segments | original's | original's not ours | "
            "connected: 0 | 1 | 2+ | none | ours not original's | IoU, exact clearance |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for ref, ious in missing:
            curves = [np.asarray(c, float) for c in ref["curves"]]
            kw = CONFIGS["original"]
            shape = ac.alpha_contours(curves, alpha=ref["alpha"], preprocess=False, **kw)
            exact = ac.alpha_contours(
                curves,
                alpha=ref["alpha"],
                preprocess=False,
                **{**kw, "ball_distance": "segments"},
            )
            h = connectivity_hops(ref, shape)
            lines.append(
                f"| {ref['id']} | {ious['original']:.3f} | {h['ours']} | {h['original']} | "
                f"{h['missing']} | {h['0']} | {h['1']} | {h['2+']} | {h['none']} | "
                f"{h['extra']} | {iou(exact, original_geometry(ref['contours'])):.3f} |"
            )
            print(lines[-1], flush=True)
        lines += ["", REMAINING_NOTE, ""]
    # the same test above 0.95: all of the original's options, exact clearance
    below = [(r, i) for r, i in ok_refs if i["original"] < 0.99]
    if below:
        cells = []
        for ref, ious in below:
            curves = [np.asarray(c, float) for c in ref["curves"]]
            kw = {**CONFIGS["original"], "ball_distance": "segments"}
            exact = ac.alpha_contours(curves, alpha=ref["alpha"], preprocess=False, **kw)
            v = iou(exact, original_geometry(ref["contours"]))
            cells.append(f"{ref['id']} {ious['original']:.3f} -> {v:.3f}")
        lines += [
            "The drawings with IoU original below 0.99, and the IoU with all of the "
            'original\'s options but `ball_distance="segments"` (the exact clearance): '
            + "; ".join(cells)
            + ".",
            "",
        ]
    # 3. convergence
    lines += [
        "## 3. The sample rule converges to the continuous one",
        "",
        "Area of our shape on the original's curves of three cluster drawings (same alpha) when "
        "the curves are resampled at a finer step, with sample targets and with continuous "
        "targets, and the IoU of each with the finest sample-target shape.",
        "",
        "| sketch | step | area (samples) | IoU | area (continuous) | IoU | original's area |",
        "|---|---|---|---|---|---|---|",
    ]
    for stem in ("dashed_SA_cluster", "pretzel_SA_cluster", "loop_SA_cluster"):
        f = REF / "supplementary_sa_cluster" / f"strokestrip-examples__{stem}.json"
        if not f.exists():
            continue
        ref = json.loads(f.read_text())
        sk = ac.Sketch.from_polylines([np.asarray(c, float) for c in ref["curves"]])
        res = {
            (h, t): ac.alpha_contours(sk, alpha=ref["alpha"], step=h, gap_targets=t)
            for h in (4.0, 2.0, 1.0, 0.5)
            for t in ("samples", "continuous")
        }
        fine = res[(0.5, "samples")]
        for h in (4.0, 2.0, 1.0, 0.5):
            s, c = res[(h, "samples")], res[(h, "continuous")]
            lines.append(
                f"| {stem} | {h} | {s.area:.1f} | {iou(s, fine):.3f} | {c.area:.1f} | "
                f"{iou(c, fine):.3f} | {original_geometry(ref['contours']).area:.1f} |"
            )
    # 4. conservativeness
    lines += [
        "",
        "## 4. Conservativeness on the cluster drawings (cf. the paper's Table 1)",
        "",
        "On the original's own preprocessed curves of each cluster drawing (`curves` in "
        "`reference/original_cpp/supplementary_sa_cluster/*.json`) and at its alpha, so that "
        "ours and the original's shape are judged on the same pairs: each sample with its "
        "nearest sample on another curve of the same cluster (cluster of the nearest raw "
        "sample), if within alpha. A pair is *separated* when its chord leaves the shape; "
        "we measure by how much (the largest distance to the shape over 15 points along "
        f"the chord) and count a separation as **genuine** when the chord leaves the shape by "
        f"more than {HAIRLINE:g} alpha, and as *hairline* (in brackets) when it leaves it by "
        f"less (a chord grazing the contour where it is tight to the strokes). Ours: default "
        "options at alpha, 1.25 alpha and 2 alpha; the original: its shape at alpha (it was "
        "run at the automatic alpha only; — where it crashed). The paper's pairs come from "
        "StrokeStrip isolines, so the figures are comparable in spirit only (paper: 0.8%, "
        "0.3%, 0.2% on average).",
        "",
        "| sketch | pairs | ours alpha | ours 1.25 alpha | ours 2 alpha | original alpha | "
        "median depth, ours at alpha (alpha) |",
        "|---|---|---|---|---|---|---|",
    ]
    rows = []
    for f in sorted((REF / "supplementary_sa_cluster").glob("*.json")):
        ref = json.loads(f.read_text())
        stem = ref["stem"]
        scap = next(iter(sorted(SHARED.glob(f"sketches/*/{stem}.scap"))), None)
        if scap is None:
            continue
        res = conservativeness(ref, scap)
        al = res["alpha"]
        d0 = res["ours"][0]
        sep = d0[d0 > 0]
        med = f"{np.median(sep) / al:.3f}" if len(sep) else "—"
        lines.append(
            f"| {stem} | {res['pairs']} | "
            + " | ".join(_shares(d, al) for d in res["ours"])
            + f" | {_shares(res['original'], al)} | {med} |"
        )
        rows.append(res)
        print(lines[-1], flush=True)
        if stem == "pretzel_SA_cluster" and res["original"] is not None:
            separation_picture(stem, ref, res, PICS / "separations_pretzel.png")
    if rows:

        def mean_share(get, hair=False):
            vals = []
            for r in rows:
                d = get(r)
                if d is None:
                    continue
                t = HAIRLINE * r["alpha"]
                vals.append(np.mean((d > 0) & (d <= t)) if hair else np.mean(d > t))
            return 100 * np.mean(vals), len(vals)

        cells = []
        for i in range(3):
            g, _ = mean_share(lambda r, i=i: r["ours"][i])
            h, _ = mean_share(lambda r, i=i: r["ours"][i], True)
            cells.append(f"**{g:.2f}% ({h:.2f}%)**")
        g, n = mean_share(lambda r: r["original"])
        h, _ = mean_share(lambda r: r["original"], True)
        lines.append(
            f"| **mean** | | {' | '.join(cells)} | **{g:.2f}% ({h:.2f}%)** ({n} drawings) | |"
        )
        both = [r for r in rows if r["original"] is not None]
        g1 = 100 * np.mean([np.mean(r["ours"][0] > HAIRLINE * r["alpha"]) for r in both])
        g2 = 100 * np.mean([np.mean(r["original"] > HAIRLINE * r["alpha"]) for r in both])
        lines += [
            "",
            f"On the {len(both)} drawings where the original ran: genuine separations at alpha "
            f"{g1:.2f}% (ours) vs {g2:.2f}% (original).",
            "",
            PRETZEL_NOTE,
            "",
            "![pretzel: genuinely separated pairs](original_differences/separations_pretzel.png)",
        ]
    # 5. robustness to alpha and to the sampling (Fig. 18)
    lines += [
        "",
        "## 5. Robustness to alpha and to a four-fold change of sampling (cf. Fig. 18)",
        "",
        "Default pipeline on every corpus sketch: IoU of the shape at the automatic alpha with "
        "the shapes at 1.25 alpha and 2 alpha (same step), and with the shape at the same alpha "
        "and a four times finer step h/4.",
        "",
        "| sketch | alpha | IoU(alpha, 1.25 alpha) | IoU(alpha, 2 alpha) | IoU(h, h/4) |",
        "|---|---|---|---|---|",
    ]
    rob = []
    for p in sorted(SHARED.glob("sketches/*/*.svg")) + sorted(SHARED.glob("sketches/*/*.scap")):
        sk = ac.load(p)
        s0 = ac.alpha_contours(sk)
        v = (
            iou(s0, ac.alpha_contours(sk, alpha=1.25 * s0.alpha, step=s0.step)),
            iou(s0, ac.alpha_contours(sk, alpha=2.0 * s0.alpha, step=s0.step)),
            iou(s0, ac.alpha_contours(sk, alpha=s0.alpha, step=s0.step / 4)),
        )
        rob.append(v)
        lines.append(
            f"| {p.parent.name}/{p.name} | {s0.alpha:.4g} | "
            + " | ".join(f"{x:.3f}" for x in v)
            + " |"
        )
        print(lines[-1], flush=True)
    if rob:
        r = np.array(rob)
        lines.append(
            "| **min / mean** | | "
            + " | ".join(f"**{r[:, k].min():.3f} / {r[:, k].mean():.3f}**" for k in range(3))
            + " |"
        )
    (DOCS / "original_differences.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {DOCS / 'original_differences.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
