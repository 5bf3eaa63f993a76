"""The sketch shape: contours of a 2-manifold region with holes.

(Core data model; rendering, containment and export methods are added by the shape
module's owners.)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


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
    """

    alpha: float
    contours: list[Contour]
    strokes: list[np.ndarray] = field(default_factory=list)
    gap_segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    step: float = float("nan")
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def area(self) -> float:
        """Exterior areas minus hole areas (sketch units squared)."""
        return float(sum(c.signed_area for c in self.contours))
