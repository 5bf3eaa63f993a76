"""Connected pieces and holes of a sketch shape, as choices for the applications.

A sketch shape is a set of connected *pieces* (one per exterior contour, with the holes
inside it; an island inside a hole is a piece of its own). The operators see every piece
as a separate block (one exact Neumann zero mode per piece, see
:func:`~alphacontours.operators.eigenpairs`). Most drawings have one large piece and a
few small ones (a dot, a detached stroke); the applications can choose:

* ``fill_holes=True``: every hole filled (the paper's Fig. 12 setup: the exterior
  contours only; an island inside a hole is absorbed by the piece around it);
* ``keep="largest"``: only the piece of largest area;
* ``min_area=A``: drop the pieces of area below ``A`` (sketch units squared).

The strokes whose samples lie in a dropped piece are dropped with it (a stroke is a
connected polyline inside the shape, so it lies in exactly one piece).

Necks
-----
Parts of one piece that are joined only through the thin strips of the manifold fix
(Sec. 4.2; ~2e-5 of the bounding box wide: an isolated stroke bridging two regions, an
inflated touching point) stay one piece here; the operators widen those necks
(:mod:`alphacontours.necks`, docs/operators.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import SketchError
from .shape import Contour, SketchShape

__all__ = ["Piece", "describe_pieces", "pieces", "resolve_min_area", "select_pieces"]

_KEEP = ("all", "largest")


@dataclass(frozen=True)
class Piece:
    """One connected piece of a sketch shape.

    Attributes
    ----------
    exterior : (n, 2) float64 array
        Counter-clockwise outer ring (x right, y up).
    holes : list of (m_i, 2) float64 arrays
        Clockwise hole rings.
    area : float
        Exterior area minus the hole areas, sketch units squared.
    """

    exterior: np.ndarray
    holes: list[np.ndarray]
    area: float


def _ring_area(p: np.ndarray) -> float:
    return abs(Contour("exterior", p).signed_area)


def pieces(shape: SketchShape, *, fill_holes: bool = False) -> list[Piece]:
    """The connected pieces of ``shape``, largest area first.

    Parameters
    ----------
    shape : SketchShape
    fill_holes : bool
        Fill every hole first: the pieces are then the connected parts of the union of
        the regions bounded by the exterior contours (an island inside a hole merges
        with the piece around it).

    Returns
    -------
    list of Piece
    """
    if not isinstance(shape, SketchShape):
        raise SketchError(f"expected a SketchShape, got {type(shape).__name__}")
    out: list[Piece] = []
    if fill_holes:
        for poly in filled_exteriors(shape):
            ring = np.asarray(poly.exterior.coords, dtype=np.float64)[:-1]
            if len(ring) >= 3:
                out.append(Piece(_orient(ring, ccw=True), [], _ring_area(ring)))
    else:
        for ext, holes in shape.polygons():
            area = _ring_area(ext) - sum(_ring_area(h) for h in holes)
            out.append(Piece(ext, list(holes), float(area)))
    out.sort(key=lambda p: -p.area)
    return out


def _orient(ring: np.ndarray, *, ccw: bool) -> np.ndarray:
    a = Contour("exterior", ring).signed_area
    return np.ascontiguousarray(ring if (a > 0) == ccw else ring[::-1])


def filled_exteriors(shape: SketchShape) -> list:
    """The shape with every hole filled, as shapely polygons without interiors: the union
    of the regions bounded by the exterior contours (an island inside a hole is absorbed
    by the piece around it instead of becoming a hole of it)."""
    import shapely

    polys = [shapely.Polygon(c.points) for c in shape.exteriors]
    geom = shapely.union_all([shapely.make_valid(p) for p in polys])
    filled: list = []
    for _ in range(4):  # unions of filled polygons can enclose new holes: fill them too
        parts = [g for g in getattr(geom, "geoms", [geom]) if g.geom_type == "Polygon"]
        filled = [shapely.Polygon(p.exterior) for p in parts if not p.is_empty]
        if not any(len(p.interiors) for p in parts):
            return filled
        geom = shapely.union_all(filled)
    return filled


def parse_min_area_text(text: str) -> tuple[bool, float] | None:
    """``"A"`` or ``"P%"`` as ``(is_share, value)`` (``value`` in percent for a share), or
    ``None`` when it is not a number >= 0 or a percentage in ``[0, 100]``."""
    t = text.strip()
    share = t.endswith("%")
    try:
        v = float(t[:-1] if share else t)
    except ValueError:
        return None
    if not (np.isfinite(v) and v >= 0 and (not share or v <= 100)):
        return None
    return share, v


def resolve_min_area(min_area: float | str, area: float) -> float:
    """``min_area`` in sketch units squared: a number as it is, a string ``"P%"`` as
    ``P`` percent of ``area`` (the shape's area; ``0 <= P <= 100``).

    Raises
    ------
    SketchError
        Not a number >= 0 or a percentage.
    """
    if isinstance(min_area, str):
        parsed = parse_min_area_text(min_area)
        if parsed is None:
            raise SketchError(
                f"min_area: expected a number >= 0 or a percentage like '1%', got {min_area!r}"
            )
        share, v = parsed
        return v / 100.0 * max(float(area), 0.0) if share else v
    try:
        v = float(min_area)
    except (TypeError, ValueError):
        v = float("nan")
    if not (np.isfinite(v) and v >= 0):
        raise SketchError(f"min_area must be a number >= 0, got {min_area!r}")
    return v


def select_pieces(
    shape: SketchShape,
    *,
    fill_holes: bool = False,
    keep: str = "all",
    min_area: float | str = 0.0,
) -> SketchShape:
    """The shape restricted to the chosen pieces, optionally with its holes filled.

    Parameters
    ----------
    shape : SketchShape
    fill_holes : bool, default False
        Fill every hole (the outer contours only, as in the paper's Fig. 12 and the
        "solid" setting of Fig. 22).
    keep : {"all", "largest"}, default "all"
        Keep every piece, or only the one of largest area.
    min_area : float or str, default 0
        Drop the pieces whose area is below this (sketch units squared; a string
        ``"P%"``: ``P`` percent of the shape's area). The largest piece is always kept,
        so the result is never empty.

    Returns
    -------
    SketchShape
        A new shape (the input is not modified) with the same ``alpha``, ``step`` and
        ``timings``; its ``strokes`` are those of the kept pieces, ``gap_segments`` those
        with both ends in a kept piece. When pieces were dropped, ``warnings`` gains a
        line saying how many and what share of the area they had. The input itself is
        returned when nothing changes.

    Raises
    ------
    SketchError
        An unknown ``keep``, a negative or non-finite ``min_area``, a shape without
        pieces.
    """
    if keep not in _KEEP:
        raise SketchError(f"keep must be one of {_KEEP}, got {keep!r}")
    min_area = resolve_min_area(min_area, shape.area if isinstance(min_area, str) else 0.0)
    if not fill_holes and keep == "all" and min_area == 0.0:
        return shape
    if fill_holes and not shape.interiors and keep == "all" and min_area == 0.0:
        return shape
    ps = pieces(shape, fill_holes=fill_holes)
    if not ps:
        raise SketchError("the shape has no pieces (no exterior contour)")
    kept = ps[:1] if keep == "largest" else [ps[0]] + [p for p in ps[1:] if p.area >= min_area]
    contours = [Contour("exterior", p.exterior) for p in kept]
    contours += [Contour("interior", _orient(h, ccw=False)) for p in kept for h in p.holes]
    out = SketchShape(
        alpha=shape.alpha,
        contours=contours,
        strokes=[],
        step=shape.step,
        timings=dict(shape.timings),
        warnings=list(shape.warnings),
    )
    strokes = [np.asarray(s, dtype=np.float64) for s in shape.strokes]
    if len(kept) < len(ps):
        # a stroke lies in one piece: keep it when most of its samples are in the kept ones
        if strokes:
            inside = out.contains(np.concatenate(strokes))
            offs = np.cumsum([0] + [len(s) for s in strokes])
            strokes = [
                s
                for s, a, b in zip(strokes, offs[:-1], offs[1:])
                if len(s) and inside[a:b].mean() >= 0.5
            ]
        dropped = len(ps) - len(kept)
        total = sum(p.area for p in ps)
        share = total - sum(p.area for p in kept)
        out.warnings.append(
            f"pieces: kept {len(kept)} of {len(ps)} pieces; the {dropped} dropped had "
            f"{100 * share / total:.3g}% of the area"
        )
    out.strokes = strokes
    g = np.asarray(shape.gap_segments, dtype=np.float64).reshape(-1, 2, 2)
    if len(g) and len(kept) < len(ps):
        ok = out.contains(g.reshape(-1, 2)).reshape(-1, 2).all(axis=1)
        g = g[ok]
    out.gap_segments = g
    return out


def describe_pieces(shape: SketchShape, *, fill_holes: bool = False) -> str:
    """One line: the number of pieces and holes, and the largest piece's share of the
    area (e.g. ``"39 pieces, 41 holes; the largest has 99.1% of the area"``)."""
    ps = pieces(shape, fill_holes=fill_holes)
    total = sum(p.area for p in ps)
    holes = sum(len(p.holes) for p in ps)
    share = 100 * ps[0].area / total if ps and total > 0 else float("nan")
    return (
        f"{len(ps)} piece{'s' if len(ps) != 1 else ''}, {holes} hole{'s' if holes != 1 else ''}; "
        f"the largest has {share:.3g}% of the area"
    )
