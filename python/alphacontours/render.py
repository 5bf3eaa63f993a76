"""Pictures of sketches and sketch shapes: SVG text (no dependencies) and PNG files through
matplotlib's Agg canvas (no display, no pyplot state).

Pictures are drawn in the sketch's own frame with y pointing **down** (as SVG files and
screen-captured strokes are), so they look like the input drawing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ._files import save_figure
from ._typing import PathLike, ShapeLike

#: Default colours.
FILL = "#a6cee3"
OUTLINE = "#1f78b4"
STROKE = "#222222"
GAP = "#e6550d"


def _bbox(parts: Sequence[np.ndarray]) -> tuple[float, float, float, float]:
    parts = [np.asarray(p).reshape(-1, 2) for p in parts if len(p)]
    if not parts:
        return (0.0, 0.0, 1.0, 1.0)
    pts = np.concatenate(parts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def _fmt(v: float) -> str:
    return f"{v:.3f}".rstrip("0").rstrip(".")


def _path_d(points: np.ndarray, close: bool) -> str:
    """SVG path data ``M x y L x y ... [Z]``."""
    pts = np.asarray(points)
    if len(pts) == 0:
        return ""
    coords = [f"{_fmt(x)} {_fmt(y)}" for x, y in pts]
    return "M" + " L".join(coords) + (" Z" if close else "")


def _svg_open(
    parts: Sequence[np.ndarray], width: int, background: str | None
) -> tuple[list[str], float]:
    """The opening ``<svg>`` tag (``width`` pixels wide, the view box the bounding box of
    ``parts`` with a margin of 3 % of its diagonal) and the ``background`` rectangle:
    ``(lines, diagonal)``, the diagonal in sketch units (1 for an empty picture)."""
    x0, y0, x1, y1 = _bbox(parts)
    diag = math.hypot(x1 - x0, y1 - y0) or 1.0
    m = 0.03 * diag
    vx, vy, vw, vh = x0 - m, y0 - m, (x1 - x0) + 2 * m, (y1 - y0) + 2 * m
    height = max(1, round(width * vh / vw)) if vw > 0 else width
    out = [
        '<svg xmlns="http://www.w3.org/2000/svg" '
        f'width="{width}" height="{height}" '
        f'viewBox="{_fmt(vx)} {_fmt(vy)} {_fmt(vw)} {_fmt(vh)}">'
    ]
    if background:
        out.append(
            f'<rect x="{_fmt(vx)}" y="{_fmt(vy)}" width="{_fmt(vw)}" height="{_fmt(vh)}" '
            f'fill="{background}"/>'
        )
    return out, diag


def _svg(
    strokes: Sequence[np.ndarray],
    closed: Sequence[bool] | None,
    contours: Sequence[np.ndarray],
    gaps: np.ndarray | None,
    *,
    width: int,
    fill: str,
    outline: str,
    stroke: str,
    gap: str,
    stroke_width: float | None,
    background: str | None,
) -> str:
    out, diag = _svg_open(list(strokes) + list(contours), width, background)
    sw = stroke_width if stroke_width is not None else 0.0015 * diag
    if contours:
        d = " ".join(_path_d(c, True) for c in contours if len(c))
        out.append(
            f'<path id="shape" d="{d}" fill="{fill}" fill-rule="evenodd" '
            f'stroke="{outline}" stroke-width="{_fmt(sw)}" stroke-linejoin="round"/>'
        )
    if gaps is not None and len(gaps):
        out.append(f'<g id="gaps" stroke="{gap}" stroke-width="{_fmt(0.7 * sw)}">')
        for (ax, ay), (bx, by) in np.asarray(gaps).reshape(-1, 2, 2):
            out.append(f'<line x1="{_fmt(ax)}" y1="{_fmt(ay)}" x2="{_fmt(bx)}" y2="{_fmt(by)}"/>')
        out.append("</g>")
    if strokes:
        out.append(
            f'<g id="strokes" fill="none" stroke="{stroke}" stroke-width="{_fmt(sw)}" '
            'stroke-linecap="round" stroke-linejoin="round">'
        )
        flags = list(closed) if closed is not None else [False] * len(strokes)
        for s, c in zip(strokes, flags):
            if len(s):
                out.append(f'<path d="{_path_d(s, bool(c))}"/>')
        out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


def shape_svg(
    shape: ShapeLike,
    *,
    strokes: bool = True,
    gaps: bool = False,
    width: int = 800,
    fill: str = FILL,
    outline: str = OUTLINE,
    stroke: str = STROKE,
    gap: str = GAP,
    stroke_width: float | None = None,
    background: str | None = "white",
) -> str:
    """SVG text: the filled shape (``fill-rule="evenodd"`` cuts out the holes), optionally
    the gap segments, and the preprocessed strokes on top.

    Parameters
    ----------
    strokes, gaps : bool
        Draw the strokes / the gap segments.
    width : int
        Picture width in pixels (the height follows the aspect ratio).
    fill, outline, stroke, gap : str
        SVG colours.
    stroke_width : float, optional
        In sketch units; default 0.15 % of the bounding-box diagonal.
    background : str or None
        Background colour (None: transparent).
    """
    return _svg(
        shape.strokes if strokes else [],
        None,
        [c.points for c in shape.contours],
        shape.gap_segments if gaps else None,
        width=width,
        fill=fill,
        outline=outline,
        stroke=stroke,
        gap=gap,
        stroke_width=stroke_width,
        background=background,
    )


def strokes_svg(
    strokes: Sequence[np.ndarray],
    closed: Sequence[bool] | None = None,
    *,
    width: int = 800,
    stroke: str = STROKE,
    stroke_width: float | None = None,
    background: str | None = "white",
) -> str:
    """SVG text of bare strokes (each an ``(n, 2)`` array; closed ones end with ``Z``),
    y down. :func:`alphacontours.load` reads it back."""
    return _svg(
        list(strokes),
        closed,
        [],
        None,
        width=width,
        fill=FILL,
        outline=OUTLINE,
        stroke=stroke,
        gap=GAP,
        stroke_width=stroke_width,
        background=background,
    )


def mesh_svg(
    mesh: Any,
    *,
    width: int = 800,
    fill: str = FILL,
    edge: str = OUTLINE,
    stroke: str = STROKE,
    background: str | None = "white",
) -> str:
    """SVG text of a :class:`~alphacontours.SketchMesh`: the triangles (filled, thin
    edges) and the stroke vertex polylines on top, in the sketch's frame (y down)."""
    v = np.asarray(mesh.vertices, dtype=np.float64)
    t = np.asarray(mesh.triangles, dtype=np.int64)
    strokes = [v[np.asarray(ids, dtype=np.int64)] for ids in mesh.stroke_vertices]
    out, diag = _svg_open([v], width, background)
    sw = 0.0015 * diag
    if len(t):
        d = " ".join(_path_d(v[tri], True) for tri in t)
        out.append(
            f'<path id="triangles" d="{d}" fill="{fill}" stroke="{edge}" '
            f'stroke-width="{_fmt(0.4 * sw)}" stroke-linejoin="round"/>'
        )
    if strokes:
        out.append(
            f'<g id="strokes" fill="none" stroke="{stroke}" stroke-width="{_fmt(sw)}" '
            'stroke-linecap="round" stroke-linejoin="round">'
        )
        out.extend(f'<path d="{_path_d(s, False)}"/>' for s in strokes if len(s) >= 2)
        out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


def draw(
    ax: Any,
    shape: ShapeLike | None = None,
    strokes: Sequence[np.ndarray] | None = None,
    *,
    gaps: bool = False,
    fill: str = FILL,
    outline: str = OUTLINE,
    stroke: str = STROKE,
    gap: str = GAP,
    linewidth: float = 0.8,
    y_down: bool = True,
) -> None:
    """Draw a shape and/or strokes on a matplotlib ``Axes``.

    ``strokes`` defaults to ``shape.strokes``. With ``y_down`` (default) the y axis is
    inverted so the picture looks like the input drawing.
    """
    from matplotlib.collections import LineCollection
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    if strokes is None:
        strokes = shape.strokes if shape is not None else []
    if shape is not None and shape.contours:
        verts, codes = [], []
        for c in shape.contours:
            p = c.points
            if len(p) < 3:
                continue
            verts.extend(p.tolist())
            verts.append(p[0].tolist())
            codes.extend([Path.MOVETO] + [Path.LINETO] * (len(p) - 1) + [Path.CLOSEPOLY])
        if verts:
            ax.add_patch(
                PathPatch(
                    Path(verts, codes),
                    facecolor=fill,
                    edgecolor=outline,
                    linewidth=0.6 * linewidth,
                    zorder=1,
                )
            )
    if gaps and shape is not None and len(shape.gap_segments):
        ax.add_collection(
            LineCollection(
                list(shape.gap_segments), colors=gap, linewidths=0.5 * linewidth, zorder=2
            )
        )
    lines = [np.asarray(s) for s in strokes if len(s) > 1]
    if lines:
        ax.add_collection(
            LineCollection(lines, colors=stroke, linewidths=linewidth, capstyle="round", zorder=3)
        )
    parts = list(lines) + ([c.points for c in shape.contours] if shape is not None else [])
    x0, y0, x1, y1 = _bbox(parts)
    m = 0.03 * (math.hypot(x1 - x0, y1 - y0) or 1.0)
    ax.set_xlim(x0 - m, x1 + m)
    ax.set_ylim((y1 + m, y0 - m) if y_down else (y0 - m, y1 + m))
    ax.set_aspect("equal")
    ax.set_axis_off()


def literal_text(text: str) -> str:
    """``text`` for a matplotlib title or label, shown as written: every ``$`` escaped, so
    that a file name such as ``a$b$.svg`` is not read as mathtext (an unbalanced one is a
    parse error when the figure is drawn)."""
    return text.replace("$", r"\$")


def save_png(
    path: PathLike,
    shape: ShapeLike | None = None,
    strokes: Sequence[np.ndarray] | None = None,
    *,
    title: str | None = None,
    width_px: int = 1000,
    dpi: int = 150,
    **style: Any,
) -> None:
    """Render a shape and/or strokes (see :func:`draw`) to a PNG file with matplotlib's
    Agg canvas, written atomically. ``width_px`` sets the picture width; the height
    follows the aspect ratio. ``title`` is plain text (a ``$`` is shown as is)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    src = list(strokes if strokes is not None else (shape.strokes if shape is not None else []))
    parts = src + ([c.points for c in shape.contours] if shape is not None else [])
    x0, y0, x1, y1 = _bbox(parts)
    aspect = (y1 - y0) / (x1 - x0) if x1 > x0 else 1.0
    w_in = width_px / dpi
    h_in = max(1.0, w_in * min(aspect, 3.0)) + (0.35 if title else 0.0)
    fig = Figure(figsize=(w_in, h_in), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.01, 0.01, 0.98, 0.98 - (0.35 / h_in if title else 0.0)))
    draw(ax, shape, strokes, **style)
    if title:
        fig.suptitle(literal_text(title), fontsize=10, y=0.995, va="top")
    save_figure(fig, path, dpi=dpi, facecolor="white")
