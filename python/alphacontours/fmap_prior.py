"""Pieces, frames and landmarks for the functional maps (helpers of :mod:`.fmaps`).

* :func:`main_pieces`: the connected pieces of a mesh that carry a share of its area. Each
  piece of a shape adds a (near-)zero Laplacian eigenvalue, so a shape whose tiny crumbs
  are kept has a spectrum that starts with several zeros; Eq. 1's energy is then
  trivially small at alphas where pieces appear (the smallest alpha always won) and the
  map spends basis functions on crumbs. The functional map is computed on the kept
  pieces; stroke samples on dropped pieces follow their nearest kept vertex.
* :func:`frame_features`: the positions of the vertices in a common frame, the
  descriptor-free prior of the maps: bounding boxes of the stroke samples mapped onto each
  other (two drawings of one subject are drawn in the same frame), or the transform that
  best maps the user's landmarks of sketch 1 onto those of sketch 2.
* :func:`map_quality`: the two numbers that catch a collapsed or scrambled map (the share
  of target samples hit, the median deviation from the frame position).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .errors import SketchError

__all__ = [
    "Pieces",
    "align_frames",
    "fit_landmark_transform",
    "frame_features",
    "interior_points",
    "main_pieces",
    "map_quality",
    "parse_landmarks",
]

#: Pieces with less than this share of the mesh area are dropped by default.
DEFAULT_MIN_PIECE_SHARE = 0.01


@dataclass
class Pieces:
    """The kept part of a mesh (:func:`main_pieces`).

    Attributes
    ----------
    mesh : SketchMesh
        The kept pieces as a mesh of their own (vertices renumbered).
    kept : (V_kept,) int64
        For each vertex of ``mesh``, its index in the full mesh.
    vertex_map : (V,) int64
        For each vertex of the full mesh, a vertex of ``mesh``: itself when kept, else
        the nearest kept vertex (Euclidean).
    n_pieces : int
        Number of connected pieces of the full mesh.
    n_kept : int
        Number of pieces kept.
    dropped_area_share : float
        Share of the full area in the dropped pieces (0 to 1).
    """

    mesh: Any
    kept: np.ndarray
    vertex_map: np.ndarray
    n_pieces: int
    n_kept: int
    dropped_area_share: float


def main_pieces(mesh: Any, min_area_share: float = DEFAULT_MIN_PIECE_SHARE) -> Pieces:
    """The connected pieces of ``mesh`` with at least ``min_area_share`` of its area.

    Pieces are the connected components of the triangles' vertex graph. The largest piece
    is always kept. ``min_area_share = 0`` keeps every piece.

    Parameters
    ----------
    mesh : SketchMesh
    min_area_share : float
        In ``[0, 1]``, a share of the total mesh area.

    Returns
    -------
    Pieces
    """
    from .mesh import SketchMesh

    if not (0.0 <= float(min_area_share) <= 1.0):
        raise SketchError(f"min_area_share must be in [0, 1], got {min_area_share}")
    tris = np.asarray(mesh.triangles, dtype=np.int64)
    n = len(mesh.vertices)
    rows = tris[:, [0, 1, 2]].ravel()
    cols = tris[:, [1, 2, 0]].ravel()
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    n_comp, label = connected_components(graph, directed=False)
    areas = np.bincount(label[tris[:, 0]], weights=mesh.triangle_areas(), minlength=n_comp)
    total = float(areas.sum())
    keep_comp = areas >= float(min_area_share) * total
    keep_comp[int(np.argmax(areas))] = True
    if keep_comp.all():
        return Pieces(mesh, np.arange(n), np.arange(n), int(n_comp), int(n_comp), 0.0)
    kept_tri = keep_comp[label[tris[:, 0]]]
    used = np.zeros(n, dtype=bool)
    used[tris[kept_tri].ravel()] = True
    kept = np.flatnonzero(used)
    remap = np.full(n, -1, dtype=np.int64)
    remap[kept] = np.arange(len(kept))
    verts = np.asarray(mesh.vertices, dtype=np.float64)
    vertex_map = remap.copy()
    lost = vertex_map < 0
    if lost.any():
        vertex_map[lost] = cKDTree(verts[kept]).query(verts[lost])[1]
    sub = SketchMesh(
        vertices=np.ascontiguousarray(verts[kept]),
        triangles=np.ascontiguousarray(remap[tris[kept_tri]]),
        stroke_vertices=[vertex_map[np.asarray(s, dtype=np.int64)] for s in mesh.stroke_vertices],
        boundary_loops=[remap[b] for b in mesh.boundary_loops if used[b].all()],
        info=dict(mesh.info),
    )
    return Pieces(
        mesh=sub,
        kept=kept,
        vertex_map=vertex_map,
        n_pieces=int(n_comp),
        n_kept=int(keep_comp.sum()),
        dropped_area_share=float(areas[~keep_comp].sum() / total) if total > 0 else 0.0,
    )


def parse_landmarks(landmarks: Any) -> np.ndarray:
    """Landmark pairs as an ``(m, 2, 2)`` array ``[[x1, y1], [x2, y2]]`` per pair.

    Accepts ``(m, 4)`` rows ``x1, y1, x2, y2`` or ``(m, 2, 2)``; sketch units of each
    sketch (the input frame of the files, y down for SVG).
    """
    try:
        arr = np.asarray(landmarks, dtype=np.float64)
    except (TypeError, ValueError):
        raise SketchError(f"landmarks: expected numbers, got {landmarks!r}") from None
    if arr.ndim == 2 and arr.shape[1] == 4:
        arr = arr.reshape(-1, 2, 2)
    if arr.ndim != 3 or arr.shape[1:] != (2, 2) or len(arr) == 0:
        raise SketchError(
            f"landmarks: expected rows x1,y1,x2,y2 (a point of sketch 1 and its image on "
            f"sketch 2), got an array of shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise SketchError("landmarks: NaN or infinite coordinates")
    return arr


def _bbox(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = points.min(axis=0), points.max(axis=0)
    return lo, np.where(hi > lo, hi - lo, 1.0)


def fit_landmark_transform(
    landmarks: np.ndarray, samples1: np.ndarray, samples2: np.ndarray
) -> np.ndarray:
    """The affine map ``x2 ~ A @ [x1, 1]`` (a ``(2, 3)`` matrix) fitted to landmark pairs.

    One pair: the bounding-box scaling of sketch 1 onto sketch 2, translated so that the
    landmark lands on its image. Two pairs: the similarity (rotation, uniform scale,
    translation) through both. Three or more: least-squares affine. A degenerate fit
    (coincident or collinear landmarks) falls back to the next simpler one.
    """
    lm = parse_landmarks(landmarks)
    x1, x2 = lm[:, 0], lm[:, 1]
    ext1 = _bbox(samples1)[1]
    ext2 = _bbox(samples2)[1]
    if len(lm) >= 3:
        X = np.hstack([x1, np.ones((len(x1), 1))])
        if np.linalg.matrix_rank(X - X.mean(axis=0) * [1, 1, 0], tol=1e-9 * ext1.max()) >= 3:
            sol, *_ = np.linalg.lstsq(X, x2, rcond=None)
            return sol.T
    if len(lm) >= 2:
        z1 = (x1[:, 0] - x1[:, 0].mean()) + 1j * (x1[:, 1] - x1[:, 1].mean())
        z2 = (x2[:, 0] - x2[:, 0].mean()) + 1j * (x2[:, 1] - x2[:, 1].mean())
        den = np.vdot(z1, z1).real
        if den > (1e-9 * ext1.max()) ** 2:
            a = np.vdot(z1, z2) / den  # rotation + scale, least squares
            R = np.array([[a.real, -a.imag], [a.imag, a.real]])
            t = x2.mean(axis=0) - R @ x1.mean(axis=0)
            return np.hstack([R, t[:, None]])
    S = np.diag(ext2 / ext1)
    t = x2.mean(axis=0) - S @ x1.mean(axis=0)
    return np.hstack([S, t[:, None]])


def _similarity_fit(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least-squares similarity ``y ~ s R x + t`` (no reflection) as a (2, 3) matrix."""
    mx, my = x.mean(axis=0), y.mean(axis=0)
    zx = (x[:, 0] - mx[0]) + 1j * (x[:, 1] - mx[1])
    zy = (y[:, 0] - my[0]) + 1j * (y[:, 1] - my[1])
    den = np.vdot(zx, zx).real
    a = np.vdot(zx, zy) / den if den > 0 else 1.0 + 0j
    R = np.array([[a.real, -a.imag], [a.imag, a.real]])
    return np.hstack([R, (my - R @ mx)[:, None]])


def _apply(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    return x @ A[:, :2].T + A[:, 2]


def align_frames(
    samples1: np.ndarray,
    samples2: np.ndarray,
    *,
    n_rotations: int = 12,
    icp_iterations: int = 15,
    max_points: int = 1500,
    box_margin: float = 0.25,
) -> tuple[np.ndarray, dict[str, float]]:
    """The affine map that lays sketch 1's samples onto sketch 2's (the frame prior).

    Candidates: the bounding-box map (per-axis scale and translation: two drawings of one
    subject in the same frame) and, from ``n_rotations`` starting angles, similarities
    (rotation, uniform scale, translation; never a reflection) refined by ICP
    (nearest-neighbour pairs, :func:`_similarity_fit`). The candidate with the smallest
    symmetric mean nearest-neighbour distance wins, but a similarity must beat the
    bounding-box map by ``box_margin`` (25 %), so that pairs drawn in one frame keep it.
    Pass area samples (:func:`interior_points`) rather than stroke samples: dense hatching
    makes stroke samples a poor measure of fit.

    Returns
    -------
    A : (2, 3) float64
        ``x2 ~ A @ [x1, 1]``.
    info : dict
        ``"rotation_deg"`` (0 for the box map), ``"chamfer"`` (the winner's distance over
        sketch 2's bounding-box diagonal), ``"box_chamfer"``.
    """
    p1 = np.asarray(samples1, dtype=np.float64)
    p2 = np.asarray(samples2, dtype=np.float64)
    rng = np.random.default_rng(0)
    if len(p1) > max_points:
        p1 = p1[rng.choice(len(p1), max_points, replace=False)]
    if len(p2) > max_points:
        p2 = p2[rng.choice(len(p2), max_points, replace=False)]
    tree2 = cKDTree(p2)
    lo2, ext2 = _bbox(p2)
    diag2 = float(np.hypot(*ext2))

    def chamfer(A: np.ndarray) -> float:
        q = _apply(A, p1)
        return 0.5 * (tree2.query(q)[0].mean() + cKDTree(q).query(p2)[0].mean()) / diag2

    lo1, ext1 = _bbox(p1)
    S = np.diag(ext2 / ext1)
    box = np.hstack([S, (lo2 - S @ lo1)[:, None]])
    best, best_score, best_rot = box, chamfer(box), 0.0
    box_score = best_score
    c1, c2 = p1.mean(axis=0), p2.mean(axis=0)
    r1 = np.sqrt(np.mean(np.sum((p1 - c1) ** 2, axis=1)))
    r2 = np.sqrt(np.mean(np.sum((p2 - c2) ** 2, axis=1)))
    for j in range(int(n_rotations)):
        th = 2 * np.pi * j / n_rotations
        R = (r2 / r1) * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        A = np.hstack([R, (c2 - R @ c1)[:, None]])
        for _ in range(icp_iterations):
            nn = tree2.query(_apply(A, p1))[1]
            A = _similarity_fit(p1, p2[nn])
        score = chamfer(A)
        if score < (1.0 - box_margin) * box_score and score < best_score:
            best, best_score = A, score
            best_rot = float(np.degrees(np.arctan2(A[1, 0], A[0, 0])))
    return best, {"rotation_deg": best_rot, "chamfer": best_score, "box_chamfer": box_score}


def interior_points(shape: Any, n: int = 2500, max_grid: int = 40) -> np.ndarray:
    """About ``n`` points of a square grid inside ``shape`` (holes excluded): the area
    that :func:`align_frames` lays onto each other. Hatching and overdrawn strokes weigh
    by the area they cover, not by their number of samples.

    The grid has at most ``max_grid * n`` nodes over the bounding box, so that a thin
    shape (strokes with slivers around them, a tiny area in a large box) does not ask for
    millions of containment tests; when fewer than ``n / 4`` nodes fall inside, the
    stroke samples are added."""
    x0, y0, x1, y1 = shape.bbox
    area = float(shape.area)
    box = max((x1 - x0) * (y1 - y0), 0.0)
    if not (area > 0):
        raise SketchError("interior_points: the shape has no area")
    h = max(math.sqrt(area / max(int(n), 1)), math.sqrt(box / (max_grid * max(int(n), 1))))
    xs = np.arange(x0 + 0.5 * h, x1, h)
    ys = np.arange(y0 + 0.5 * h, y1, h)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    pts = grid[np.asarray(shape.contains(grid), dtype=bool)] if len(grid) else grid
    if len(pts) < max(3, n // 4) and shape.strokes:
        pts = np.concatenate([pts, *shape.strokes])
    return pts if len(pts) >= 3 else grid


def frame_features(
    vertices1: np.ndarray,
    vertices2: np.ndarray,
    samples1: np.ndarray,
    samples2: np.ndarray,
    landmarks: np.ndarray | None = None,
    alignment: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Vertex positions of two meshes in a common frame: the frame prior of the maps.

    Sketch 1 is mapped onto sketch 2 by :func:`align_frames` (without landmarks: the
    bounding-box map, or a rotated similarity when it fits much better) or by
    :func:`fit_landmark_transform`, then both are normalised by the bounding box of
    sketch 2's stroke samples (``(p - lo) / (hi - lo)``, per axis). For unrotated pairs
    this is each sketch normalised by its own box. ``alignment`` (a (2, 3) affine map of
    sketch 1 onto sketch 2, e.g. from :func:`align_frames` on :func:`interior_points`)
    replaces the automatic one.

    Returns
    -------
    (V1, 2), (V2, 2) float64
        Dimensionless positions (about ``[0, 1]``).
    """
    v1 = np.asarray(vertices1, dtype=np.float64)
    v2 = np.asarray(vertices2, dtype=np.float64)
    s1 = np.asarray(samples1, dtype=np.float64)
    s2 = np.asarray(samples2, dtype=np.float64)
    lo2, ext2 = _bbox(s2)
    if landmarks is not None:
        A = fit_landmark_transform(landmarks, s1, s2)
    elif alignment is not None:
        A = np.asarray(alignment, dtype=np.float64).reshape(2, 3)
    else:
        A = align_frames(s1, s2)[0]
    return (_apply(A, v1) - lo2) / ext2, (v2 - lo2) / ext2


def map_quality(
    points1: np.ndarray, points2: np.ndarray, correspondence: np.ndarray
) -> dict[str, float]:
    """Numbers that catch a collapsed or scrambled sample correspondence.

    Parameters
    ----------
    points1, points2 : (N1, 2), (N2, 2)
        Stroke samples of the two sketches.
    correspondence : (N1,) int
        For each sample of 1 the index of its image among ``points2``.

    Returns
    -------
    dict
        ``"hit_share"``: share of the samples of 2 that are the image of at least one
        sample of 1 (0 to 1; a collapsed map has a small one). ``"median_deviation"`` and
        ``"p90_deviation"``: median / 90th percentile over the samples of 1 of the distance
        between the sample and its image, both in their bounding-box-normalised positions
        (units of the box: 0 is the same relative position, ~0.5 the other side).
    """
    p1 = np.asarray(points1, dtype=np.float64)
    p2 = np.asarray(points2, dtype=np.float64)
    c = np.asarray(correspondence, dtype=np.int64)
    lo1, e1 = _bbox(p1)
    lo2, e2 = _bbox(p2)
    dev = np.linalg.norm((p1 - lo1) / e1 - (p2[c] - lo2) / e2, axis=1)
    return {
        "hit_share": float(len(np.unique(c)) / max(len(p2), 1)),
        "median_deviation": float(np.median(dev)) if len(dev) else float("nan"),
        "p90_deviation": float(np.quantile(dev, 0.9)) if len(dev) else float("nan"),
    }


def landmark_rows(text: Sequence[str]) -> np.ndarray:
    """CLI helper: ``["x1,y1,x2,y2", ...]`` to an ``(m, 2, 2)`` landmark array."""
    rows = []
    for t in text:
        try:
            vals = [float(v) for v in t.split(",")]
        except ValueError:
            vals = []
        if len(vals) != 4:
            raise SketchError(f"--landmark: expected X1,Y1,X2,Y2, got {t!r}")
        rows.append(vals)
    return parse_landmarks(rows)
