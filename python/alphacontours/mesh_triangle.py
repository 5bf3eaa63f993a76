"""The Triangle backend of :func:`alphacontours.mesh.triangulate_shape` (``backend="triangle"``).

As the design card describes it: the Rust core cleans the planar straight-line graph
(``_core.shape_pslg``: contour crossings inserted, near-duplicates merged, segments split
at the vertices on them, even-multiplicity segments dropped), then Python calls
Shewchuk's Triangle (the ``triangle`` package) ONCE per shape with ``p`` (PSLG), ``Q``
(quiet) and, for refinement, ``q<deg>``, ``a<area>`` and ``S<n>`` (the vertex budget).
Triangle meshes the convex hull of the graph; every resulting triangle lies entirely
inside or entirely outside the shape (the contour edges are constrained segments), so the
triangles are labelled by the shape's exact even-odd test (``_core.contains_points``) at
their centroids, and the outside ones are dropped. No hole seed points are guessed.

Triangle keeps its input vertices first and in order, so the PSLG's ``sample_vertex``
maps each stroke sample to its mesh vertex (checked after the call). File descriptors 1
and 2 are redirected while Triangle runs: anything its C code prints is kept and put in
the error message (or in ``info["triangle_output"]`` when the call succeeded).

Not provided by this backend (the spade backend has them): the conforming feet pass
(``conforming``), and ``min_area`` (Triangle refines every triangle for its angles,
which the vertex budget then stops on the manifold fix's slivers).
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from .errors import AlphaContoursError

__all__ = ["triangle_mesh_arrays"]


@contextmanager
def _captured_fds() -> Iterator[list[str]]:
    """Redirect file descriptors 1 and 2 (C-level stdout/stderr) to a temporary file;
    the yielded list receives the captured text on exit."""
    sys.stdout.flush()
    sys.stderr.flush()
    out: list[str] = []
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        saved = [os.dup(1), os.dup(2)]
        try:
            os.dup2(tmp.fileno(), 1)
            os.dup2(tmp.fileno(), 2)
            yield out
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))


def _number(x: float) -> str:
    """``x`` for a Triangle switch: positional notation (Triangle reads no exponent)."""
    return np.format_float_positional(float(x), trim="-")


def _refinement_complete(
    verts: np.ndarray,
    tris: np.ndarray,
    input_id: np.ndarray,
    segs: np.ndarray,
    min_angle: float | None,
    max_area: float | None,
    steiner_limit: int | None,
    n_steiner: int,
) -> bool:
    """Whether Triangle finished the refinement of the inside (``S`` did not stop it).

    Triangle may stop some Steiner points short of ``S`` when the budget runs out, so the
    result is checked instead: every triangle within ``max_area``, and every triangle under
    ``min_angle`` has its smallest angle at an input vertex where two or more segments
    meet (a small input angle, which Triangle leaves as it is).
    """
    if steiner_limit is None:
        return True
    p = verts[tris]
    if max_area is not None:
        e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
        area = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        if area.max() > max_area * (1 + 1e-9):
            return False
    if min_angle is not None:
        ang = np.empty((len(tris), 3))
        for k in range(3):
            a = p[:, (k + 1) % 3] - p[:, k]
            b = p[:, (k + 2) % 3] - p[:, k]
            c = np.einsum("ij,ij->i", a, b)
            c /= np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
            ang[:, k] = np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))
        bad = np.flatnonzero(ang.min(axis=1) < min_angle - 1e-6)
        if len(bad):
            degree = np.zeros(len(verts), dtype=np.int64)
            ends = input_id[segs.ravel()] if len(segs) else np.zeros(0, dtype=np.int64)
            np.add.at(degree, ends[ends >= 0], 1)
            apex = tris[bad, np.argmin(ang[bad], axis=1)]
            if np.any(degree[apex] < 2):
                return False
    return True


def boundary_loops_of(triangles: np.ndarray) -> list[np.ndarray]:
    """Closed loops of the directed boundary edges of a CCW triangle list (the edges
    whose reverse is not an edge); each loop has the mesh on its left. At a vertex where
    several loops touch, the loops are split there in any consistent way."""
    e = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    n = int(triangles.max()) + 1 if len(triangles) else 0
    key = e[:, 0] * n + e[:, 1]
    rev = e[:, 1] * n + e[:, 0]
    bnd = e[~np.isin(rev, key)]
    nxt: dict[int, list[int]] = {}
    for a, b in bnd.tolist():
        nxt.setdefault(a, []).append(b)
    loops = []
    for start in list(nxt):
        while nxt.get(start):
            loop = [start]
            v = nxt[start].pop()
            while v != start:
                loop.append(v)
                v = nxt[v].pop()
            loops.append(np.asarray(loop, dtype=np.int64))
    return loops


def triangle_mesh_arrays(
    contours: list[np.ndarray],
    strokes: list[np.ndarray],
    *,
    tol: float,
    min_angle: float | None,
    max_area: float | None,
    max_vertices: int | None,
) -> dict[str, Any]:
    """The mesh of a shape by one Triangle call (see the module docstring).

    Parameters
    ----------
    contours, strokes : lists of (n, 2) float64 arrays
        Contour rings (first point not repeated; inside by the even-odd rule) and strokes.
    tol : float
        PSLG merge tolerance, sketch units.
    min_angle : float, optional
        Minimum angle, degrees (Triangle's ``q``).
    max_area : float, optional
        Maximum triangle area, sketch units squared (Triangle's ``a``).
    max_vertices : int, optional
        Vertex budget (refinement only): Triangle's ``S`` is ``max_vertices`` minus the
        PSLG's points. Steiner points outside the shape count too.

    Returns
    -------
    dict
        Like ``_core.triangulate_shape``: ``vertices``, ``triangles`` (CCW, int64),
        ``sample_vertex`` (-1: the sample is in no inside triangle), ``loops``,
        ``loop_offsets``, ``info``.

    Raises
    ------
    AlphaContoursError
        ``stage="triangulate"``: Triangle failed (its message and any text it printed
        are in the error message) or returned an inconsistent mesh.
    """
    from . import _core

    try:
        import triangle
    except ImportError as exc:  # pragma: no cover - a declared dependency
        raise AlphaContoursError(
            f"backend='triangle' needs the triangle package ({exc})", stage="triangulate"
        ) from exc

    pslg = _core.shape_pslg(contours, strokes, float(tol))
    pts = np.ascontiguousarray(pslg["points"], dtype=np.float64)
    segs = np.ascontiguousarray(pslg["segments"], dtype=np.int32)
    opts = "pQ"
    steiner_limit = None
    if min_angle is not None:
        opts += "q" + _number(min_angle)
    if max_area is not None:
        opts += "a" + _number(max_area)
    if (min_angle is not None or max_area is not None) and max_vertices is not None:
        steiner_limit = max(int(max_vertices) - len(pts), 0)
        opts += f"S{steiner_limit}"
    tri_in: dict[str, np.ndarray] = {"vertices": pts}
    if len(segs):
        tri_in["segments"] = segs
    printed: list[str] = []
    try:
        with _captured_fds() as printed:
            out = triangle.triangulate(tri_in, opts)
    except Exception as exc:
        text = "".join(printed).strip()
        said = f"; it printed: {text[:300]!r}" if text else ""
        raise AlphaContoursError(
            f"Triangle ({opts!r}) failed on a PSLG of {len(pts)} points and {len(segs)} "
            f"segments: {type(exc).__name__}: {exc}{said}",
            stage="triangulate",
        ) from exc
    text = "".join(printed).strip()
    verts = np.asarray(out.get("vertices", np.zeros((0, 2))), dtype=np.float64)
    tris = np.asarray(out.get("triangles", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    if len(verts) < len(pts) or not np.array_equal(verts[: len(pts)], pts):
        said = f"; it printed: {text[:300]!r}" if text else ""
        raise AlphaContoursError(
            f"Triangle ({opts!r}) did not keep its {len(pts)} input vertices first and in "
            f"order (returned {len(verts)} vertices){said}",
            stage="triangulate",
        )
    n_steiner = len(verts) - len(pts)
    # label: every triangle lies entirely inside or outside (segments are constrained)
    cen = verts[tris].mean(axis=1)
    inside = _core.contains_points(contours, np.ascontiguousarray(cen), 0.0)
    tris = tris[np.asarray(inside, dtype=bool)]
    if len(tris) == 0:
        raise AlphaContoursError(
            f"Triangle ({opts!r}) gave no triangle inside the shape", stage="triangulate"
        )
    p = verts[tris]
    signed = 0.5 * (
        (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
        - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])
    )
    flip = signed < 0
    tris[flip] = tris[flip][:, [0, 2, 1]]
    # keep the used vertices only (outside Steiner points, samples outside the shape)
    used = np.zeros(len(verts), dtype=bool)
    used[tris.ravel()] = True
    new_id = np.full(len(verts), -1, dtype=np.int64)
    new_id[used] = np.arange(int(used.sum()))
    verts = np.ascontiguousarray(verts[used])
    tris = new_id[tris]
    sample_vertex = np.asarray(pslg["sample_vertex"], dtype=np.int64)
    sample_vertex = np.where(sample_vertex >= 0, new_id[np.maximum(sample_vertex, 0)], -1)
    complete = _refinement_complete(
        verts, tris, new_id[: len(pts)], segs, min_angle, max_area, steiner_limit, n_steiner
    )
    loops = boundary_loops_of(tris)
    flat = np.concatenate(loops) if loops else np.zeros(0, dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum([len(lp) for lp in loops])]).astype(np.int64)
    info: dict[str, Any] = dict(pslg["info"])
    info.update(
        backend="triangle",
        triangle_switches=opts,
        conforming_points=0,
        conforming_rounds=0,
        steiner_points=n_steiner,
        steiner_points_inside=int(used[len(pts) :].sum()),
        refinement_complete=complete,
    )
    if text:
        info["triangle_output"] = text
    return {
        "vertices": verts,
        "triangles": np.ascontiguousarray(tris),
        "sample_vertex": sample_vertex,
        "loops": flat,
        "loop_offsets": offsets,
        "info": info,
    }
