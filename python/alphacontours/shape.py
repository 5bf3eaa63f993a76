"""The sketch shape: contours of a 2-manifold region with holes.

Conventions
-----------
Coordinates are the sketch's own (SVG: y down). Orientation is stated in the x-right,
y-up frame: exterior contours are counter-clockwise (positive signed area), holes
clockwise, so the shape is on the left of every contour. Contours do not repeat their
first point.
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _core
from ._checks import as_points as _as_points
from ._files import atomic_write
from ._typing import PathLike
from .errors import AlphaContoursError, SketchError

if TYPE_CHECKING:
    from .mesh import SketchMesh


@dataclass(frozen=True)
class Contour:
    """One closed boundary curve.

    Attributes
    ----------
    kind : {"exterior", "interior"}
        ``"exterior"``: outer boundary of a component; ``"interior"``: boundary of a hole.
    points : (n, 2) float64 array
        Vertices, first not repeated, oriented with the shape on the left in the
        x-right, y-up frame: exterior contours are counter-clockwise (positive signed
        area), holes clockwise. (In an SVG's y-down display this looks mirrored.)
    """

    kind: str
    points: np.ndarray

    @property
    def signed_area(self) -> float:
        """Shoelace signed area (positive for exterior, negative for interior)."""
        p = self.points
        if len(p) < 3:
            return 0.0
        q = p - p[0]
        return 0.5 * float(np.sum(q[:-1, 0] * q[1:, 1] - q[1:, 0] * q[:-1, 1]))


@dataclass
class SketchShape:
    """A sketch shape.

    Attributes
    ----------
    alpha : float
        The alpha radius, in sketch units.
    contours : list of Contour
    strokes : list of (n_i, 2) float64 arrays
        The preprocessed stroke samples the shape was built on (empty for shapes made
        from polygons).
    gap_segments : (m, 2, 2) float64 array
    step : float
        Resampling step in sketch units (NaN when not applicable).
    timings : dict of str to float
        Seconds per stage, ``"total"`` included.
    warnings : list of str
        Notes from preprocessing (dropped strokes, ...).
    work : dict of str to int or float
        Diagnostics of the computation, independent of the machine's load (not in the
        JSON): ``alpha_used``, the radius the stages ran at (``alpha``, or the cap of
        ``2 (diagonal + deviation)`` beyond which the shape no longer changes, sketch
        units), and the gap stage's counts: ``gap_endpoints``, ``gap_ball_vertices``
        (vertices within alpha of an endpoint, summed), ``gap_candidates``,
        ``gap_visibility_tests``, ``gap_segments_examined`` (stroke segments tested by
        them). Empty for shapes read from JSON.
    """

    alpha: float
    contours: list[Contour]
    strokes: list[np.ndarray] = field(default_factory=list)
    gap_segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    step: float = float("nan")
    timings: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    work: dict[str, Any] = field(default_factory=dict)

    # -- construction -------------------------------------------------------------------

    @classmethod
    def from_core(cls, d: dict[str, Any]) -> SketchShape:
        """Build from the dict returned by ``alphacontours._core.alpha_contours``."""
        return cls(
            alpha=float(d["alpha"]),
            contours=[
                Contour(kind, np.asarray(pts, dtype=np.float64)) for kind, pts in d["contours"]
            ],
            strokes=[np.asarray(s, dtype=np.float64) for s in d["strokes"]],
            gap_segments=np.asarray(d["gap_segments"], dtype=np.float64).reshape(-1, 2, 2),
            step=float(d["step"]),
            timings={str(k): float(v) for k, v in d["timings"].items()},
            warnings=[str(w) for w in d.get("warnings", [])],
            work=dict(d.get("work", {})),
        )

    @classmethod
    def from_json(cls, path: PathLike) -> SketchShape:
        """Read a shape written by :meth:`to_json` (``alphacontours shape -o OUT.json``)."""
        name = os.fspath(path)
        try:
            with open(name, "rb") as f:  # json detects UTF-8 (BOM or not), UTF-16, UTF-32
                d = json.loads(f.read())
            step = d.get("step")
            return cls(
                alpha=float(d["alpha"]),
                contours=[
                    Contour(c["kind"], np.asarray(c["points"], dtype=np.float64).reshape(-1, 2))
                    for c in d["contours"]
                ],
                strokes=[np.asarray(s, dtype=np.float64).reshape(-1, 2) for s in d["strokes"]],
                gap_segments=np.asarray(d.get("gap_segments", []), dtype=np.float64).reshape(
                    -1, 2, 2
                ),
                step=float("nan") if step is None else float(step),
                timings={str(k): float(v) for k, v in d.get("timings", {}).items()},
            )
        except FileNotFoundError:
            raise SketchError(f"{name}: no such file") from None
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise SketchError(f"{name}: not a sketch-shape JSON file ({e!r})") from None

    # -- simple properties ----------------------------------------------------------------

    @property
    def area(self) -> float:
        """Exterior areas minus hole areas (sketch units squared)."""
        return float(sum(c.signed_area for c in self.contours))

    @property
    def exteriors(self) -> list[Contour]:
        """The exterior contours."""
        return [c for c in self.contours if c.kind == "exterior"]

    @property
    def interiors(self) -> list[Contour]:
        """The interior contours (hole boundaries)."""
        return [c for c in self.contours if c.kind == "interior"]

    @property
    def bbox(self) -> tuple[float, float, float, float]:
        """Bounding box ``(xmin, ymin, xmax, ymax)`` of the contours and strokes."""
        parts = [c.points for c in self.contours] + list(self.strokes)
        parts = [p for p in parts if len(p)]
        if not parts:
            nan = float("nan")
            return (nan, nan, nan, nan)
        pts = np.concatenate(parts)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    def _diagonal(self) -> float:
        x0, y0, x1, y1 = self.bbox
        d = math.hypot(x1 - x0, y1 - y0)
        return d if math.isfinite(d) and d > 0 else 1.0

    def _default_tol(self) -> float:
        """1e-9 of the diagonal, or 8 units in the last place of the coordinates when
        those are coarser (a small sketch far from the origin), as the core's checks."""
        x0, y0, x1, y1 = self.bbox
        far = max((abs(v) for v in (x0, y0, x1, y1) if math.isfinite(v)), default=0.0)
        return max(1e-9 * self._diagonal(), 8.0 * sys.float_info.epsilon * far)

    def __repr__(self) -> str:
        return (
            f"SketchShape(alpha={self.alpha:.6g}, exteriors={len(self.exteriors)}, "
            f"interiors={len(self.interiors)}, area={self.area:.6g}, "
            f"strokes={len(self.strokes)})"
        )

    # -- geometry -------------------------------------------------------------------------

    def _contour_arrays(self, contours: list[Contour] | None = None) -> list[np.ndarray]:
        cs = self.contours if contours is None else contours
        return [np.ascontiguousarray(c.points, dtype=np.float64) for c in cs]

    def contains(self, points: Any, *, tol: float | None = None) -> np.ndarray:
        """Which points lie in the shape (holes excluded).

        Even-odd test over all contours at once (exact orientation predicates, an R-tree
        of the contour edges; in Rust, vectorised over the points). Points within
        distance ``tol`` of a contour (on the boundary) count as inside.

        Parameters
        ----------
        points : array_like, shape (N, 2) or (2,)
            Query points in sketch units.
        tol : float, optional
            Boundary tolerance in sketch units; default ``1e-9`` times the diagonal of the
            shape's bounding box, or 8 units in the last place of its coordinates when
            those are coarser.

        Returns
        -------
        (N,) bool array (a bool for a single point)
        """
        pts = np.asarray(points, dtype=np.float64)
        single = pts.shape == (2,)
        if single:
            pts = pts.reshape(1, 2)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise SketchError(f"points: expected an (N, 2) array, got shape {np.shape(points)}")
        t = self._default_tol() if tol is None else float(tol)
        inside = _core.contains_points(self._contour_arrays(), np.ascontiguousarray(pts), t)
        return bool(inside[0]) if single else inside

    def polygons(self) -> list[tuple[np.ndarray, list[np.ndarray]]]:
        """The shape as polygons with holes: ``[(exterior, [hole, ...]), ...]``.

        Each hole is assigned to the smallest exterior contour that contains it (most of
        its vertices). Holes inside no exterior (only in invalid shapes) are dropped.
        Rings are ``(n, 2)`` arrays without the closing point, oriented as the contours.
        """
        exteriors, interiors = self.exteriors, self.interiors
        holes: list[list[np.ndarray]] = [[] for _ in exteriors]
        if not interiors or not exteriors:
            return [(ext.points, hs) for ext, hs in zip(exteriors, holes)]
        probes = [h.points[:: max(1, len(h.points) // 16)] for h in interiors]
        probe_of = np.repeat(np.arange(len(interiors)), [len(p) for p in probes])
        n_probes = np.bincount(probe_of, minlength=len(interiors))
        all_probes = np.ascontiguousarray(np.concatenate(probes), dtype=np.float64)
        best = np.full(len(interiors), -1)
        best_area = np.full(len(interiors), np.inf)
        for k, ext in enumerate(exteriors):
            inside = _core.contains_points(self._contour_arrays([ext]), all_probes, 0.0)
            hits = np.bincount(probe_of, weights=inside, minlength=len(interiors))
            area = abs(ext.signed_area)
            better = (hits > 0.5 * n_probes) & (area < best_area)
            best[better], best_area[better] = k, area
        for h, k in zip(interiors, best):
            if k >= 0:
                holes[k].append(h.points)
        return [(ext.points, hs) for ext, hs in zip(exteriors, holes)]

    def validate(self, *, tol: float | None = None) -> None:
        """Check that the shape is a valid 2-manifold region containing its strokes.

        Every contour must be simple (no two of its edges meet, except consecutive edges
        at their shared vertex), no two contours may meet, every contour has at least 3
        vertices and is oriented as its kind says, and every stroke sample lies inside
        the shape or within ``tol`` of its boundary. Exact orientation predicates and an
        R-tree of the edges (the core's validator, in Rust).

        Parameters
        ----------
        tol : float, optional
            Boundary tolerance in sketch units; default ``1e-9`` times the bounding-box
            diagonal, or 8 units in the last place of the coordinates when those are
            coarser.

        Raises
        ------
        AlphaContoursError
            With ``stage="validate"`` and a one-line summary of what is wrong.
        """
        for k, c in enumerate(self.contours):
            if c.kind not in ("exterior", "interior"):
                raise AlphaContoursError(
                    f"invalid sketch shape: contour {k} has kind {c.kind!r} "
                    "(expected 'exterior' or 'interior')",
                    stage="validate",
                )
        t = self._default_tol() if tol is None else float(tol)
        report = _core.validate_shape(
            self._contour_arrays(),
            [c.kind == "exterior" for c in self.contours],
            [np.ascontiguousarray(s, dtype=np.float64) for s in self.strokes],
            t,
        )
        if not report["valid"]:
            raise AlphaContoursError(f"invalid sketch shape: {report['summary']}", stage="validate")

    # -- export -------------------------------------------------------------------------

    def to_dict(self, *, timings: bool = True) -> dict[str, Any]:
        """The contract JSON document as a dict (see :meth:`to_json`); ``timings=False``
        writes ``{"total": 0.0}`` instead of the measured seconds."""
        if timings:
            timings_d = dict(self.timings)
            timings_d.setdefault("total", float(sum(timings_d.values())))
        else:
            timings_d = {"total": 0.0}
        return {
            "alpha": _num(self.alpha),
            "step": _num(self.step),
            "strokes": [np.asarray(s).tolist() for s in self.strokes],
            "contours": [{"kind": c.kind, "points": c.points.tolist()} for c in self.contours],
            "gap_segments": np.asarray(self.gap_segments).reshape(-1, 2, 2).tolist(),
            "area": _num(self.area),
            "timings": {k: _num(v) for k, v in timings_d.items()},
        }

    def to_json(self, path: PathLike | None = None, *, timings: bool = True) -> str:
        """The shape as the contract JSON document.

        Keys: ``alpha``, ``step`` (``null`` when not applicable), ``strokes`` (preprocessed
        samples), ``contours`` (``[{"kind", "points"}]``), ``gap_segments``, ``area``,
        ``timings`` (seconds; ``total`` always present). Written to ``path`` if given
        (atomically: a temporary file in the same folder, then renamed).

        Everything but ``timings`` is the same, byte for byte, on every run;
        ``timings=False`` writes ``"timings": {"total": 0.0}`` (not measured), so that the
        whole document is.
        """
        text = json.dumps(self.to_dict(timings=timings), allow_nan=False)
        if path is not None:
            atomic_write(path, text)
        return text

    def to_geojson(self, path: PathLike | None = None) -> str:
        """The shape as a GeoJSON FeatureCollection with one MultiPolygon Feature.

        Coordinates are raw sketch coordinates (no geographic meaning); rings are closed
        and follow RFC 7946 orientation in the x-right, y-up frame (exterior
        counter-clockwise). Properties: ``alpha``, ``step``, ``area``.
        """

        def ring(p: np.ndarray) -> list:
            return np.vstack([p, p[:1]]).tolist()

        geometry = {
            "type": "MultiPolygon",
            "coordinates": [[ring(e)] + [ring(h) for h in hs] for e, hs in self.polygons()],
        }
        doc = {
            "type": "FeatureCollection",
            "features": [
                {
                    "type": "Feature",
                    "geometry": geometry,
                    "properties": {
                        "alpha": _num(self.alpha),
                        "step": _num(self.step),
                        "area": _num(self.area),
                    },
                }
            ],
        }
        text = json.dumps(doc, allow_nan=False)
        if path is not None:
            atomic_write(path, text)
        return text

    def to_shapely(self) -> Any:
        """The shape as a ``shapely.MultiPolygon`` (holes assigned by containment, see
        :meth:`polygons`). Needs shapely (``pip install shapely``)."""
        try:
            import shapely
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("SketchShape.to_shapely needs shapely: pip install shapely") from e
        return shapely.MultiPolygon([shapely.Polygon(e, hs) for e, hs in self.polygons()])

    def to_svg(self, path: PathLike | None = None, **style: Any) -> str:
        """An SVG picture: the strokes over the filled shape (holes cut out with
        ``fill-rule="evenodd"``), in the sketch's coordinates (y down).

        Keyword arguments are passed to :func:`alphacontours.render.shape_svg` (colours,
        ``gaps=True`` to draw the gap segments, ``width`` in pixels). Written to ``path``
        if given.
        """
        from .render import shape_svg

        text = shape_svg(self, **style)
        if path is not None:
            atomic_write(path, text)
        return text

    def _repr_svg_(self) -> str:
        return self.to_svg(width=480)

    def save_png(self, path: PathLike, **style: Any) -> None:
        """Render to a PNG file with matplotlib (Agg; no display needed). Keyword arguments
        go to :func:`alphacontours.render.save_png`."""
        from .render import save_png

        save_png(path, shape=self, **style)

    # -- meshing ------------------------------------------------------------------------

    def triangulate(self, **kw: Any) -> SketchMesh:
        """A triangle mesh of the shape whose vertices include every stroke sample; see
        :func:`alphacontours.mesh.triangulate_shape` for the options."""
        from .mesh import triangulate_shape

        return triangulate_shape(self, **kw)


# -- polygons -> SketchShape ----------------------------------------------------------------


def _as_ring(obj: Any, what: str) -> np.ndarray:
    """An ``(n, 2)`` float array of a closed ring, the repeated last point removed."""
    coords = getattr(obj, "coords", obj)
    try:
        arr = np.asarray(coords, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise SketchError(f"{what}: expected an (n, 2) array of floats ({exc})") from exc
    if arr.ndim != 2 or arr.shape[1] < 2:
        raise SketchError(f"{what}: expected an (n, 2) array, got shape {arr.shape}")
    arr = np.ascontiguousarray(arr[:, :2])
    if not np.all(np.isfinite(arr)):
        raise SketchError(f"{what}: contains NaN or infinite coordinates")
    if len(arr) >= 2 and np.array_equal(arr[0], arr[-1]):
        arr = arr[:-1]
    if len(arr) < 3:
        raise SketchError(f"{what}: a ring needs at least 3 distinct points, got {len(arr)}")
    return arr


def _is_polygon_like(obj: Any) -> bool:
    return hasattr(obj, "exterior") and hasattr(obj, "interiors")


def shape_from_polygons(
    exteriors: Any,
    holes: Sequence[Any] | None = None,
    *,
    strokes: Sequence[Any] | None = None,
    alpha: float = float("nan"),
) -> SketchShape:
    """Build a :class:`SketchShape` from any polygon-with-holes domain.

    Parameters
    ----------
    exteriors : array, sequence of arrays, or shapely-like polygon(s)
        One ``(n, 2)`` ring, a sequence of rings, or objects with ``.exterior`` and
        ``.interiors`` (shapely ``Polygon``), or with ``.geoms`` (``MultiPolygon``); the
        interiors of such polygons become holes. A repeated closing point is dropped.
    holes : sequence of arrays, or of sequences of arrays, optional
        Hole rings (flat, or grouped per exterior; the grouping is not needed because a
        sketch shape is a flat list of contours).
    strokes : sequence of (n_i, 2) arrays, optional
        Polylines to attach as ``shape.strokes`` (their samples become mesh vertices);
        default none.
    alpha : float, optional
        Stored as ``shape.alpha`` (NaN by default: not an alpha-contours result).

    Returns
    -------
    SketchShape
        Exterior contours counter-clockwise, holes clockwise (orientation normalised
        whatever the input orientation).

    Raises
    ------
    SketchError
        Malformed rings (wrong shape, NaN, fewer than 3 points, zero area).
    """
    ext_rings: list[np.ndarray] = []
    hole_rings: list[np.ndarray] = []

    def add_polygon(poly: Any, label: str) -> None:
        ext_rings.append(_as_ring(poly.exterior, f"{label}.exterior"))
        for j, ring in enumerate(poly.interiors):
            hole_rings.append(_as_ring(ring, f"{label}.interiors[{j}]"))

    if hasattr(exteriors, "geoms"):
        exteriors = list(exteriors.geoms)
    if _is_polygon_like(exteriors):
        add_polygon(exteriors, "polygon")
    elif isinstance(exteriors, np.ndarray) and exteriors.ndim == 2:
        ext_rings.append(_as_ring(exteriors, "exterior"))
    else:
        items = list(exteriors)
        if items and not _is_polygon_like(items[0]) and np.ndim(items[0]) == 1:
            ext_rings.append(_as_ring(items, "exterior"))  # a single ring given as a list
        else:
            for i, item in enumerate(items):
                if _is_polygon_like(item):
                    add_polygon(item, f"polygons[{i}]")
                else:
                    ext_rings.append(_as_ring(item, f"exteriors[{i}]"))
    for i, h in enumerate(holes or []):
        if (isinstance(h, np.ndarray) and h.ndim == 2) or (len(h) and np.ndim(h[0]) == 1):
            hole_rings.append(_as_ring(h, f"holes[{i}]"))
        else:
            for j, hh in enumerate(h):
                hole_rings.append(_as_ring(hh, f"holes[{i}][{j}]"))
    if not ext_rings:
        raise SketchError("shape_from_polygons: no exterior ring given")

    contours = []
    for kind, rings in (("exterior", ext_rings), ("interior", hole_rings)):
        for ring in rings:
            c = Contour(kind, ring)
            a = c.signed_area
            if a == 0.0:
                raise SketchError(f"shape_from_polygons: an {kind} ring has zero area")
            if (a < 0) == (kind == "exterior"):
                c = Contour(kind, np.ascontiguousarray(ring[::-1]))
            contours.append(c)
    stroke_list = [_as_points(s, f"strokes[{i}]") for i, s in enumerate(strokes or [])]
    return SketchShape(alpha=float(alpha), contours=contours, strokes=stroke_list)


# -- helpers ------------------------------------------------------------------------------


def _num(v: float) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None
