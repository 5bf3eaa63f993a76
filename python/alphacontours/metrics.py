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

    Exterior contours are unioned, then hole contours are subtracted; with the valid,
    disjoint, correctly nested contours that :func:`alpha_contours` produces this is the
    exact shape.
    """
    shp = _shapely()
    if isinstance(shape, shp.geometry.base.BaseGeometry):
        return shape
    ext = [c.points for c in shape.contours if c.kind == "exterior"]
    holes = [c.points for c in shape.contours if c.kind != "exterior"]
    return polygons_even_odd(ext, holes)


def polygons_even_odd(exteriors: Iterable[np.ndarray], holes: Iterable[np.ndarray]) -> Any:
    """Union of the ``exteriors`` minus the union of the ``holes``, each ring made valid
    first (so self-touching or spiky rings, as the original code writes, are accepted:
    their zero-area parts vanish)."""
    shp = _shapely()
    from shapely.geometry import Polygon
    from shapely.validation import make_valid

    def polys(rings: Iterable[np.ndarray]) -> list:
        out = []
        for r in rings:
            r = np.asarray(r, dtype=float)
            if len(r) < 3:
                continue
            g = make_valid(Polygon(r))
            out.append(g)
        return out

    e = shp.union_all(polys(exteriors)) if exteriors is not None else shp.Polygon()
    h = polys(holes)
    if h:
        e = e.difference(shp.union_all(h))
    return _polygonal(e)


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
    files): exterior rings minus inner rings, each made valid."""
    ext = [np.asarray(c["points"], float) for c in contours if c["kind"] == "exterior"]
    inner = [np.asarray(c["points"], float) for c in contours if c["kind"] != "exterior"]
    return polygons_even_odd(ext, inner)
