"""Sketch shapes of pre-clustered sketches (paper Sec. 6, "Cluster Drawings", Fig. 15c).

When the strokes carry cluster ids (StrokeAggregator's ``.scap`` files do:
:attr:`Sketch.clusters`), the shape of each cluster is computed on its own, at a common
alpha and resampling step, and the union of these shapes is the sketch shape. This is
more precise where the direct algorithm joins stroke ends that belong to different
clusters (the dancer's fingers in Fig. 15).

The union (shapely) is buffered outwards by a tiny ``eps`` (``1e-7`` of the bounding-box
diagonal by default) so that pieces that touch at single points (the union of
2-manifold shapes need not be a 2-manifold) merge into one region and holes that touch
an outer boundary at a point come off it: the contours of the result are simple and
pairwise disjoint, and :meth:`SketchShape.validate` passes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ._checks import check_positive
from .errors import AlphaContoursError, SketchError
from .options import BALL_DISTANCES, CONNECTIVITIES, GAP_RULES
from .shape import Contour, SketchShape
from .sketch import (
    DEFAULT_STEP_FRACTION,
    Sketch,
    alpha_contours,
    as_sketch,
)

__all__ = ["cluster_groups", "clustered_shape", "union_of_shapes"]


def cluster_groups(sketch: Sketch) -> dict[int, list[int]]:
    """Stroke indices per cluster id, in order of first appearance. Strokes with an
    unknown cluster (``-1``) form one group of their own, id ``-1``."""
    groups: dict[int, list[int]] = {}
    for i, c in enumerate(sketch.clusters):
        groups.setdefault(int(c) if c >= 0 else -1, []).append(i)
    return groups


def _shapely() -> Any:
    try:
        import shapely
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise AlphaContoursError(
            "clustered_shape needs shapely: pip install shapely (or '.[test]')"
        ) from e
    return shapely


def _polygons_of(geom: Any) -> list[Any]:
    if geom.is_empty:
        return []
    if geom.geom_type == "Polygon":
        return [geom]
    if geom.geom_type == "MultiPolygon":
        return list(geom.geoms)
    out: list[Any] = []
    for g in getattr(geom, "geoms", []):
        out.extend(_polygons_of(g))
    return out


def _ring(coords: Any) -> np.ndarray:
    p = np.asarray(coords, dtype=np.float64)[:, :2]
    if len(p) >= 2 and np.array_equal(p[0], p[-1]):
        p = p[:-1]
    return np.ascontiguousarray(p)


def _signed_area(p: np.ndarray) -> float:
    q = p - p[0]
    return 0.5 * float(np.sum(q[:-1, 0] * q[1:, 1] - q[1:, 0] * q[:-1, 1]))


def _contours_of(geom: Any) -> list[Contour]:
    """Exterior rings counter-clockwise, holes clockwise (x-right, y-up frame)."""
    out: list[Contour] = []
    for poly in _polygons_of(geom):
        rings = [("exterior", poly.exterior.coords)] + [
            ("interior", r.coords) for r in poly.interiors
        ]
        for kind, coords in rings:
            p = _ring(coords)
            if len(p) < 3:
                continue
            a = _signed_area(p)
            if a == 0.0:
                continue
            if (a > 0) != (kind == "exterior"):
                p = np.ascontiguousarray(p[::-1])
            out.append(Contour(kind, p))
    return out


def union_of_shapes(shapes: Sequence[SketchShape], *, eps: float = 0.0) -> SketchShape:
    """The union of sketch shapes as one sketch shape (shapely).

    Each shape's region is the even-odd combination of its contours (islands in holes
    included). ``eps`` (sketch units) buffers the union outwards (mitred joins, so
    almost no vertices are added): pieces touching at single points merge and holes
    touching an outer boundary at a point come off it, so the contours are simple and
    disjoint. The strokes and gap segments of all shapes are concatenated; ``alpha`` and
    ``step`` are the first shape's.
    """
    shp = _shapely()
    from .metrics import geometry_of

    eps = float(eps)
    if not (math.isfinite(eps) and eps >= 0):
        raise SketchError(f"eps: expected a number >= 0 (sketch units), got {eps!r}")
    geoms = []
    for piece in shapes:
        if not piece.contours:
            continue
        g = geometry_of(piece)
        if not g.is_valid:
            g = shp.make_valid(g)
        geoms.append(g)
    union = shp.union_all(geoms) if geoms else shp.Polygon()
    if eps > 0 and not union.is_empty:
        union = union.buffer(eps, quad_segs=1, join_style="mitre", mitre_limit=2.0)
    strokes = [s for piece in shapes for s in piece.strokes]
    gaps = [piece.gap_segments for piece in shapes if len(piece.gap_segments)]
    first = shapes[0] if len(shapes) else None
    return SketchShape(
        alpha=float("nan") if first is None else first.alpha,
        contours=_contours_of(union),
        strokes=strokes,
        gap_segments=np.concatenate(gaps).reshape(-1, 2, 2) if gaps else np.zeros((0, 2, 2)),
        step=float("nan") if first is None else first.step,
    )


def clustered_shape(
    sketch: Sketch | Sequence[object],
    alpha: float | None = None,
    *,
    step: float | None = None,
    clusters: Sequence[int] | None = None,
    eps: float = 1e-7,
    **options: Any,
) -> SketchShape:
    """The sketch shape of a pre-clustered sketch: the union of per-cluster shapes.

    Parameters
    ----------
    sketch : Sketch or sequence of (n_i, 2) arrays
        Its :attr:`~Sketch.clusters` give the cluster of each stroke (strokes with
        ``-1`` form one more cluster; with no ids at all the result is the direct shape,
        up to the union's cleaning).
    alpha : float, optional
        The common alpha, in sketch units; default the automatic alpha of the whole
        sketch (at the common step).
    step : float, optional
        The common resampling step, in sketch units; default 0.5 % of the whole sketch's
        bounding-box diagonal (as the direct computation would use).
    clusters : sequence of int, optional
        Cluster ids overriding ``sketch.clusters``.
    eps : float
        Outward buffer of the union as a fraction of the whole bounding-box diagonal
        (``1e-7``); it merges pieces that touch at points. ``0``: no buffer (the result
        may then fail :meth:`~SketchShape.validate`).
    **options
        Passed to :func:`alpha_contours` for every cluster (``gap_rule``,
        ``ball_distance``, ...). ``manifold_eps`` is a fraction of the whole sketch's
        diagonal here (default ``1e-5``), rescaled for each cluster so that the
        manifold-fix offset is the same in sketch units.

    Returns
    -------
    SketchShape
        Contours of the union (exterior counter-clockwise, holes clockwise), ``strokes``
        all clusters' preprocessed strokes, ``gap_segments`` all clusters' gap segments,
        ``alpha`` and ``step`` the common values, ``timings`` with ``"clusters"`` (the
        per-cluster runs), ``"union"`` and ``"total"``; ``warnings`` from preprocessing,
        with the cluster id, and for clusters that could not be processed.

    Raises
    ------
    SketchError
        Bad input (the sketch, ``clusters`` of the wrong length, a bad option).
    AlphaContoursError
        No cluster gave a shape.
    """
    _shapely()
    t_start = time.perf_counter()
    sk = as_sketch(sketch)
    if clusters is not None:
        sk = Sketch(sk.strokes, closed=sk.closed, clusters=clusters, source=sk.source)
    eps = float(eps)
    if not (math.isfinite(eps) and eps >= 0):
        raise SketchError(f"eps: expected a number >= 0, got {eps!r}")
    diag = sk.bbox_diagonal
    if not (math.isfinite(diag) and diag > 0):
        raise SketchError(f"{sk.source or 'sketch'}: the bounding box is degenerate")
    step_v = DEFAULT_STEP_FRACTION * diag if step is None else check_positive("step", step)
    alpha_v = sk.automatic_alpha(step_v) if alpha is None else check_positive("alpha", alpha)
    manifold_eps = float(options.pop("manifold_eps", 1e-5))
    if not (math.isfinite(manifold_eps) and manifold_eps >= 0):
        raise SketchError(f"manifold_eps: expected a number >= 0, got {manifold_eps!r}")
    for name, allowed in (
        ("gap_rule", GAP_RULES),
        ("connectivity", CONNECTIVITIES),
        ("ball_distance", BALL_DISTANCES),
        ("gap_targets", ("continuous", "samples")),
    ):
        if name in options and options[name] not in allowed:
            raise SketchError(f"{name}: expected one of {allowed}, got {options[name]!r}")

    groups = cluster_groups(sk)
    pieces: list[SketchShape] = []
    strokes: list[np.ndarray] = []
    gaps: list[np.ndarray] = []
    warnings: list[str] = []
    t0 = time.perf_counter()
    for cid, idx in groups.items():
        sub = Sketch(
            [sk.strokes[i] for i in idx],
            closed=[sk.closed[i] for i in idx],
            clusters=[sk.clusters[i] for i in idx],
        )
        sub_diag = sub.bbox_diagonal
        # same absolute manifold-fix offset as the direct computation
        m_eps = manifold_eps * diag / sub_diag if sub_diag > 0 else manifold_eps
        try:
            piece = alpha_contours(sub, alpha=alpha_v, step=step_v, manifold_eps=m_eps, **options)
        except AlphaContoursError as e:
            warnings.append(f"cluster {cid}: skipped ({e})")
            continue
        warnings.extend(f"cluster {cid}: {w}" for w in piece.warnings)
        if not piece.contours:
            warnings.append(f"cluster {cid}: no contours")
        pieces.append(piece)
        strokes.extend(piece.strokes)
        if len(piece.gap_segments):
            gaps.append(piece.gap_segments)
    t1 = time.perf_counter()
    if not pieces:
        raise AlphaContoursError(
            "clustered_shape: no cluster gave a shape: " + "; ".join(warnings), stage="clusters"
        )

    contours = union_of_shapes(pieces, eps=eps * diag).contours
    t2 = time.perf_counter()
    timings = {
        "clusters": t1 - t0,
        "union": t2 - t1,
        "total": time.perf_counter() - t_start,
    }
    return SketchShape(
        alpha=float(alpha_v),
        contours=contours,
        strokes=strokes,
        gap_segments=np.concatenate(gaps) if gaps else np.zeros((0, 2, 2)),
        step=float(step_v),
        timings=timings,
        warnings=warnings,
    )
