"""Comparing sketch shapes: areas, intersection over union, and the original code's
output as a geometry.

These helpers need `shapely <https://shapely.readthedocs.io>`_ (``pip install shapely``,
part of the ``test`` extra); everything else in the package works without it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from .errors import AlphaContoursError


def _shapely() -> Any:
    try:
        import shapely
        from shapely import geometry, ops, validation  # noqa: F401
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise AlphaContoursError(
            "this function needs shapely: pip install shapely (or '.[test]')"
        ) from e
    return shapely


def geometry_of(shape: Any) -> Any:
    """A shapely (Multi)Polygon for a :class:`~alphacontours.SketchShape` (or a shapely
    geometry, returned as is).

    The region is the even-odd combination of all contours (a point is inside when it is
    inside an odd number of them): exact for the disjoint, nested contours that
    :func:`alpha_contours` produces, including islands inside holes.
    """
    shp = _shapely()
    if isinstance(shape, shp.geometry.base.BaseGeometry):
        return shape
    from shapely.geometry import Polygon

    g = shp.Polygon()
    # nested contours: symmetric differences from the largest to the smallest ring
    rings = sorted((c.points for c in shape.contours), key=lambda p: -abs(_ring_area(p)))
    for r in rings:
        if len(r) >= 3:
            g = g.symmetric_difference(Polygon(r))
    return _polygonal(g)


def _ring_area(p: np.ndarray) -> float:
    q = np.asarray(p, float)
    q = q - q[0]
    return 0.5 * float(np.sum(q[:-1, 0] * q[1:, 1] - q[1:, 0] * q[:-1, 1]))


def rings_even_odd(rings: Iterable[np.ndarray]) -> Any:
    """Even-odd combination of closed rings (a point is inside when it is inside an odd
    number of them). Each ring is made valid first, so self-touching or spiky rings (as
    the original code writes them: zero-width antennas along isolated strokes) are
    accepted and their zero-area parts vanish."""
    shp = _shapely()
    from shapely.geometry import Polygon
    from shapely.validation import make_valid

    polys = []
    for r in rings:
        r = np.asarray(r, dtype=float)
        if len(r) >= 3:
            polys.append(_polygonal(make_valid(Polygon(r))))
    polys.sort(key=lambda p: -p.area)
    g = shp.Polygon()
    for p in polys:
        g = g.symmetric_difference(p)
    return _polygonal(g)


def _polygonal(g: Any) -> Any:
    """Keep only the polygonal parts of a geometry collection."""
    shp = _shapely()
    if g.geom_type in ("Polygon", "MultiPolygon"):
        return g
    parts = [p for p in getattr(g, "geoms", []) if p.geom_type in ("Polygon", "MultiPolygon")]
    return shp.union_all(parts) if parts else shp.Polygon()


def iou(a: Any, b: Any) -> float:
    """Intersection over union of two shapes (SketchShape or shapely geometries); 1 for
    two empty shapes."""
    ga, gb = geometry_of(a), geometry_of(b)
    u = ga.union(gb).area
    if u == 0:
        return 1.0
    return float(ga.intersection(gb).area / u)


def original_geometry(contours: Sequence[dict]) -> Any:
    """The original code's shape from its contour list (``[{"kind": "exterior" | "inner",
    "points": [[x, y], ...]}, ...]``, first vertex repeated, as in the reference JSON
    files): the even-odd combination of all rings, each made valid. (The original writes
    islands inside holes as further exterior rings, so exterior-minus-holes would be
    wrong.)"""
    return rings_even_odd(np.asarray(c["points"], float) for c in contours)
