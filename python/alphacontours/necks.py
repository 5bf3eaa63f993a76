"""Widening the necks of a sketch mesh for the operators.

The manifold fix (paper Sec. 4.2) leaves every isolated stroke inside a strip about
``2 eps`` wide (``eps = 1e-5`` of the bounding-box diagonal), and so do inflated
touching points. Where such a strip joins two regions (a pupil hanging in an eye by one
stroke, the outline of a fish made of overdrawn bands joined by single strokes), the
region beyond it is joined through a conductance of ``~2 eps / length`` (1e-3 and
less): the operators see it as an almost separate piece, and the low spectrum of a
drawing becomes the list of its bridged parts (each such mode is nearly constant on one
part, with ``lambda * area ~ 1e-3`` of a genuine mode); heat does not cross; ARAP's
linear systems are nearly singular.

The default Laplacian (:func:`~alphacontours.operators.laplacian`) *widens* these necks:
along every stroke edge that lies in a strip (an endpoint in thin triangles only) it adds
the conductance of a wire of width ``w`` (default: the median stroke edge length, i.e.
the resampling step), ``w / max(|e|, w)``; the masses are not changed (the strip's
area stays the shape's). A stroke then conducts like a band one sampling step wide, as a
stroke is drawn, and the strips' own 1D modes move up the spectrum (a strip vertex has
almost no mass but now a unit stiffness). Shapes without strokes or without thin
triangles (quality meshes, the analytic tests) are unchanged.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

__all__ = ["NECK_WIDTH", "neck_wires", "strip_vertices", "thin_triangles"]

#: Triangles lower than this fraction of the bounding-box diagonal (height over their
#: longest edge) are *thin*: 4 times the manifold fix's offset, twice the strips' width.
NECK_WIDTH = 4e-5


def thin_triangles(mesh: Any, neck_width: float | None = None) -> np.ndarray:
    """``(F,)`` bool: the triangles whose height over their longest edge is below
    ``neck_width`` (sketch units; default :data:`NECK_WIDTH` times the bounding-box
    diagonal of the vertices)."""
    v = np.asarray(mesh.vertices, dtype=np.float64)
    t = np.asarray(mesh.triangles, dtype=np.int64)
    if len(t) == 0:
        return np.zeros(0, dtype=bool)
    x, y = v[:, 0], v[:, 1]
    if neck_width is None:
        neck_width = NECK_WIDTH * float(np.hypot(x.max() - x.min(), y.max() - y.min()))
    # the corners' coordinates, (3, F) each (np.take on one axis: much faster than v[t])
    X, Y = np.take(x, t.T), np.take(y, t.T)
    longest = np.hypot(X[2] - X[1], Y[2] - Y[1])  # edge k is opposite corner k
    longest = np.maximum(longest, np.hypot(X[0] - X[2], Y[0] - Y[2]))
    longest = np.maximum(longest, np.hypot(X[1] - X[0], Y[1] - Y[0]))
    e1x, e1y, e2x, e2y = X[1] - X[0], Y[1] - Y[0], X[2] - X[0], Y[2] - Y[0]
    a2 = np.abs(e1x * e2y - e1y * e2x)
    return a2 / np.maximum(longest, 1e-300) < float(neck_width)


def _stroke_edges(mesh: Any) -> np.ndarray:
    """``(E, 2)`` int64: the consecutive vertex pairs of every stroke, in stroke order
    (one concatenation instead of one array per stroke)."""
    strokes = getattr(mesh, "stroke_vertices", [])
    if len(strokes) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    sizes = np.fromiter((len(s) for s in strokes), dtype=np.int64, count=len(strokes))
    ids = np.concatenate(strokes, dtype=np.int64, casting="unsafe")
    if len(ids) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    inside = np.ones(len(ids) - 1, dtype=bool)
    starts = np.cumsum(sizes)[:-1]  # the first vertex of every stroke but the first
    inside[starts[(starts > 0) & (starts < len(ids))] - 1] = False  # pairs across strokes
    return np.stack([ids[:-1], ids[1:]], axis=1)[inside]


def strip_vertices(mesh: Any, thin: np.ndarray | None = None) -> np.ndarray:
    """``(V,)`` bool: the vertices that belong to thin triangles only (the inside of the
    strips and necks)."""
    t = np.asarray(mesh.triangles, dtype=np.int64)
    if thin is None:
        thin = thin_triangles(mesh)
    n = len(mesh.vertices)
    in_thin = np.zeros(n, dtype=bool)
    in_thick = np.zeros(n, dtype=bool)
    in_thin[t[thin].ravel()] = True
    in_thick[t[~thin].ravel()] = True
    return in_thin & ~in_thick


def neck_wires(
    mesh: Any, *, width: float | None = None, neck_width: float | None = None
) -> sp.csr_matrix:
    """The Laplacian of the wires that widen the necks (added to the stiffness matrix).

    Parameters
    ----------
    mesh : SketchMesh
        With ``stroke_vertices`` (no strokes: no wires).
    width : float, optional
        Wire width, sketch units; default the median length of the stroke edges.
    neck_width : float, optional
        See :func:`thin_triangles`.

    Returns
    -------
    W : scipy.sparse.csr_matrix, (V, V)
        A graph Laplacian (symmetric positive semi-definite, ``W @ 1 = 0``, off-diagonal
        entries <= 0, dimensionless): weight ``width / max(|e|, width)`` on each stroke
        edge ``e`` with an endpoint in :func:`strip_vertices`, once per vertex pair.
    """
    n = len(mesh.vertices)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    e = _stroke_edges(mesh)
    if len(e) == 0:
        return sp.csr_matrix((n, n))
    e = e[e[:, 0] != e[:, 1]]
    lengths = np.hypot(*(v[e[:, 0]] - v[e[:, 1]]).T)
    if width is None:
        width = float(np.median(lengths)) if len(lengths) else 0.0
    strip = strip_vertices(mesh, thin_triangles(mesh, neck_width))
    keep = strip[e[:, 0]] | strip[e[:, 1]]
    e = np.sort(e[keep], axis=1)
    # unique vertex pairs, first occurrences (as np.unique(e, axis=0), on one int64 key)
    _, first = np.unique(e[:, 0] * np.int64(n + 1) + e[:, 1], return_index=True)
    e = e[first]
    if len(e) == 0 or not width > 0:
        return sp.csr_matrix((n, n))
    w = float(width) / np.maximum(lengths[keep][first], float(width))
    r = np.r_[e[:, 0], e[:, 1]]
    c = np.r_[e[:, 1], e[:, 0]]
    off = sp.coo_matrix((-np.r_[w, w], (r, c)), shape=(n, n)).tocsr()
    return (off - sp.diags(np.asarray(off.sum(axis=1)).ravel())).tocsr()
