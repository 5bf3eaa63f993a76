"""The demo: a sketchy cartoon house, generated deterministically, and its sketch shape.

The drawing has what makes rough sketches hard: outlines overdrawn with two or three
jittered open passes that overshoot or stop short of each other at the junctions, a
hatched roof and chimney, siding lines on the walls, a scribbled tree crown, and closed
windows, a round attic window and a door whose insides become holes of the shape.

``python -m alphacontours.demo --write-data`` regenerates the shipped copy
``alphacontours/data/demo_sketch.svg`` (SVG user units, y down).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ._files import atomic_write
from ._typing import PathLike
from .sketch import Sketch

#: The shipped copy of the demo sketch (written by :func:`write_demo_svg`).
DEMO_SVG = Path(__file__).with_name("data") / "demo_sketch.svg"

_SEED = 20231104


def _resample(poly: np.ndarray, spacing: float) -> np.ndarray:
    """Points every ~``spacing`` along a polyline (its vertices are kept)."""
    out = [poly[:1]]
    for a, b in zip(poly[:-1], poly[1:]):
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / spacing))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


def _wobble(
    rng: np.random.RandomState, pts: np.ndarray, amplitude: float, closed: bool = False
) -> np.ndarray:
    """Offset a dense polyline along its normals by a smooth random function of arc
    length (plus a constant offset, so that passes drawn over each other separate)."""
    d = np.gradient(pts, axis=0)
    n = np.stack([-d[:, 1], d[:, 0]], axis=1)
    n /= np.maximum(np.hypot(n[:, 0], n[:, 1]), 1e-12)[:, None]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    length = max(float(s[-1]), 1e-9)
    off = np.full(len(pts), rng.normal(0.0, 0.6 * amplitude))
    for _ in range(3):
        cycles = rng.randint(1, 4) if closed else rng.uniform(0.3, 2.5)
        phase = rng.uniform(0, 2 * math.pi)
        off += (amplitude / 2.5) * np.sin(2 * math.pi * cycles * s / length + phase)
    if closed:
        off -= np.linspace(0, off[-1] - off[0], len(off))  # close up smoothly
    return pts + off[:, None] * n


def _extend(rng: np.random.RandomState, pts: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Move both ends along the tangent by a random amount in ``[lo, hi]`` (negative:
    stop short, positive: overshoot)."""
    pts = pts.copy()
    for end, nxt in ((0, 1), (-1, -2)):
        t = pts[end] - pts[nxt]
        t /= max(float(np.hypot(*t)), 1e-12)
        pts[end] = pts[end] + rng.uniform(lo, hi) * t
    return pts


def _sketchy(
    rng: np.random.RandomState,
    path: list[tuple[float, float]],
    passes: int = 2,
    jitter: float = 1.3,
    ends: tuple[float, float] = (-3.0, 3.5),
) -> list[np.ndarray]:
    """``passes`` jittered open strokes along the polyline ``path``."""
    base = _resample(np.asarray(path, dtype=float), 2.5)
    return [_extend(rng, _wobble(rng, base, jitter), *ends) for _ in range(passes)]


def _hatch(polygon: np.ndarray, direction: float, spacing: float, inset: float) -> list[np.ndarray]:
    """Straight hatching lines at angle ``direction`` (radians) clipped to a convex
    ``polygon`` shrunk by ``inset`` at each end."""
    u = np.array([math.cos(direction), math.sin(direction)])
    v = np.array([-u[1], u[0]])
    offs = polygon @ v
    lines = []
    for c in np.arange(offs.min() + spacing / 2, offs.max(), spacing):
        # Intersect the line {p . v = c} with the polygon edges.
        ts = []
        for a, b in zip(polygon, np.roll(polygon, -1, axis=0)):
            da, db = a @ v - c, b @ v - c
            if da * db < 0:
                p = a + (b - a) * (da / (da - db))
                ts.append(p @ u)
        if len(ts) >= 2:
            t0, t1 = min(ts) + inset, max(ts) - inset
            if t1 - t0 > 2 * inset:
                lines.append(np.array([c * v + t0 * u, c * v + t1 * u]))
    return lines


def _clip_away(
    line: np.ndarray, boxes: list[tuple[float, float, float, float]]
) -> list[np.ndarray]:
    """Split a horizontal segment so that it avoids the x-ranges of the boxes it meets."""
    (x0, y), (x1, _) = line
    pieces = [(x0, x1)]
    for bx0, by0, bx1, by1 in boxes:
        if not (by0 <= y <= by1):
            continue
        new = []
        for a, b in pieces:
            if b <= bx0 or a >= bx1:
                new.append((a, b))
                continue
            if bx0 - a > 4:
                new.append((a, bx0))
            if b - bx1 > 4:
                new.append((bx1, b))
        pieces = new
    return [np.array([[a, y], [b, y]]) for a, b in pieces]


def _quick_line(rng: np.random.RandomState, seg: np.ndarray, jitter: float = 0.7) -> np.ndarray:
    """A quickly drawn single-pass line (hatching, siding): slight bow and wobble."""
    pts = _resample(seg, 2.5)
    return _extend(rng, _wobble(rng, pts, jitter), -1.5, 1.5)


def demo_strokes() -> tuple[list[np.ndarray], list[bool]]:
    """The demo drawing: ``(strokes, closed)`` in SVG coordinates (y down), about 420 x 320
    units. Deterministic (a fixed seed of numpy's legacy ``RandomState``, whose streams
    never change)."""
    rng = np.random.RandomState(_SEED)
    strokes: list[np.ndarray] = []
    closed: list[bool] = []

    def add(ss: list[np.ndarray], is_closed: bool = False) -> None:
        strokes.extend(ss)
        closed.extend([is_closed] * len(ss))

    ground_y, wall_top = 360.0, 208.0
    wl, wr = 80.0, 320.0
    apex, eave_l, eave_r = (200.0, 85.0), (55.0, wall_top), (345.0, wall_top)

    # Ground, walls, roof: overdrawn outlines.
    add(
        _sketchy(
            rng, [(20, ground_y + 1), (140, ground_y - 1), (260, ground_y + 1), (405, ground_y)]
        )
    )
    add(_sketchy(rng, [(wl, wall_top), (wl, ground_y)]))
    add(_sketchy(rng, [(wr, wall_top), (wr, ground_y)]))
    add(_sketchy(rng, [eave_l, apex], passes=3))
    add(_sketchy(rng, [apex, eave_r], passes=3))
    add(_sketchy(rng, [eave_l, eave_r]))

    # Chimney on the right slope, hatched.
    def slope_y(x: float) -> float:
        return apex[1] + (x - apex[0]) * (eave_r[1] - apex[1]) / (eave_r[0] - apex[0])

    cx0, cx1, ctop = 252.0, 278.0, 104.0
    add(
        _sketchy(
            rng, [(cx0, slope_y(cx0)), (cx0, ctop), (cx1, ctop), (cx1, slope_y(cx1))], ends=(-1, 3)
        )
    )
    for x in np.arange(cx0 + 6, cx1 - 2, 6.5):
        add([_quick_line(rng, np.array([[x, ctop + 3], [x, slope_y(x) - 2]]))])

    # Round attic window: a closed stroke, plus a second open pass.
    attic_c, attic_r = np.array([200.0, 162.0]), 19.0
    t = np.linspace(0, 2 * math.pi, 48, endpoint=False)
    circle = attic_c + attic_r * np.stack([np.cos(t), np.sin(t)], axis=1)
    add([_wobble(rng, circle, 0.8, closed=True)], is_closed=True)
    arc = attic_c + (attic_r + 1.5) * np.stack([np.cos(t[:40] + 1), np.sin(t[:40] + 1)], axis=1)
    add([_wobble(rng, arc, 0.6)])

    # Roof hatching (around the attic window).
    roof = np.array([eave_l, apex, eave_r]) + np.array([[9, -4], [0, 9], [-9, -4]])
    for seg in _hatch(roof, math.radians(62), 9.0, 1.0):
        p = _resample(seg, 1.0)
        keep = np.hypot(*(p - attic_c).T) > attic_r + 4
        runs = np.split(np.arange(len(p)), np.flatnonzero(np.diff(keep.astype(int))) + 1)
        for run in runs:
            if keep[run[0]] and len(run) > 6:
                add([_quick_line(rng, p[run][[0, -1]], 0.5)])

    # Windows (closed strokes) with sills, and the door (open, overdrawn).
    windows = [(108.0, 230.0, 162.0, 284.0), (238.0, 230.0, 292.0, 284.0)]
    for x0, y0, x1, y1 in windows:
        corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]], dtype=float)
        sq = _resample(corners, 2.5)[:-1]  # the closing edge sampled too
        add([_wobble(rng, sq, 0.7, closed=True)], is_closed=True)
        add(_sketchy(rng, [(x0 - 5, y1 + 5), (x1 + 5, y1 + 5)], passes=1, ends=(-1, 2)))
    door = (180.0, 292.0, 220.0)
    add(
        _sketchy(
            rng, [(door[0], ground_y), (door[0], door[1]), (door[2], door[1]), (door[2], ground_y)]
        )
    )

    # Siding: horizontal single-pass lines on the walls, interrupted by windows and door.
    holes = [(x0 - 3, y0 - 3, x1 + 3, y1 + 9) for x0, y0, x1, y1 in windows]
    holes.append((door[0] - 3, door[1] - 3, door[2] + 3, ground_y))
    for y in np.arange(wall_top + 13, ground_y - 4, 13.0):
        for seg in _clip_away(np.array([[wl + 2, y], [wr - 2, y]]), holes):
            add([_quick_line(rng, seg, 0.6)])

    # A tree: trunk and a scribbled crown.
    add(_sketchy(rng, [(365, ground_y), (367, 300)], ends=(-1, 1.5)))
    add(_sketchy(rng, [(380, ground_y), (378, 300)], ends=(-1, 1.5)))
    centre, radius = np.array([372.0, 262.0]), 34.0
    s = np.linspace(0.0, 1.0, 1400)
    theta = 2 * np.pi * 2.0 * s  # the scribble's centre circles twice, spiralling in
    rho = radius * (0.72 - 0.5 * s)
    phi = 2 * np.pi * 55 * s  # while the pen draws small loops
    crown = centre + np.stack(
        [rho * np.cos(theta) + 10 * np.cos(phi), rho * np.sin(theta) + 10 * np.sin(phi)], axis=1
    )
    crown += rng.normal(0, 0.4, crown.shape)
    for part in np.array_split(crown, 3):
        add([part])
    return strokes, closed


def demo_sketch() -> Sketch:
    """The demo drawing as a :class:`Sketch` (no file involved)."""
    strokes, closed = demo_strokes()
    return Sketch(strokes, closed=closed, source=None)


def write_demo_svg(path: PathLike = DEMO_SVG) -> Path:
    """Write the demo drawing as an SVG file (one ``<path>`` per stroke)."""
    from .render import strokes_svg

    strokes, closed = demo_strokes()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(p, strokes_svg(strokes, closed, width=840, stroke_width=1.2, background=None))
    return p


def run_demo(out_dir: PathLike = "out") -> list[Path]:
    """Compute the demo sketch's shape and write ``demo_shape.png`` (strokes over the
    filled shape) and ``demo_shape.svg`` into ``out_dir`` (created if missing); returns
    the two paths."""
    from . import render
    from .sketch import alpha_contours

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sketch = demo_sketch()
    png, svg = out / "demo_shape.png", out / "demo_shape.svg"
    shape = alpha_contours(sketch)
    title = (
        f"{sketch.n_strokes} strokes, alpha = {shape.alpha:.3g}: "
        f"{len(shape.exteriors)} exterior / {len(shape.interiors)} interior contours"
    )
    render.save_png(png, shape=shape, title=title)
    shape.to_svg(svg)
    return [png, svg]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args == ["--write-data"]:
        print(write_demo_svg())
        return 0
    print("usage: python -m alphacontours.demo --write-data   (or: alphacontours demo)")
    return 2


if __name__ == "__main__":
    sys.exit(main())
