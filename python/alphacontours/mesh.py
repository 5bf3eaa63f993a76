"""Triangulating a sketch shape (paper Sec. 5.1).

The mesh is a constrained Delaunay triangulation (CDT) whose constrained segments are
the contour edges and whose vertices include every stroke sample, so that a function on
the mesh restricts to the strokes by indexing (``SketchMesh.stroke_vertices``).

:func:`triangulate_shape` validates its input here and makes one call into the Rust core
(``rust/src/mesh``), which does the rest with exact predicates and prints nothing:

1. A clean planar straight-line graph (PSLG): contour crossings inserted as vertices,
   points closer than ``merge_tol`` times the bounding-box diagonal merged (contour
   points win, stroke samples map to the merged vertex), every contour edge split at
   the vertices lying that close to it (a stroke sample on the boundary, a touching
   contour, a collinear overlap), edges that then occur an even number of times
   (overlaps traversed twice, zero-width "antennas") removed, since they do not change
   the region. Only contour edges are constraints; stroke samples are free vertices
   unless they split a segment.
2. The CDT of that graph (spade), every triangle labelled by the even-odd rule,
   combinatorially: triangles connected without crossing a segment share a label, the
   parity flips across every segment, starting from 0 outside the convex hull. No
   geometric point-in-polygon test and no guessed hole seeds are involved.
3. Thin slivers (Sec. 4.2 of the paper: contours that run at ~1e-5 bbox from an
   isolated stroke): see :func:`triangulate_shape`, parameter ``conforming``. Each
   round splits the boundary edges with an obtuse opposite angle at the apex's foot.
4. Optionally (``quality``, ``max_area``) Delaunay refinement of the inside, within a
   vertex budget, then step 3 again.

Conventions: x right, y up; triangles counter-clockwise (positive signed area);
boundary loops oriented with the shape on their left, like the contours.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from ._checks import as_points as _as_points
from ._checks import check_finite_points as _check_finite
from ._typing import ShapeLike
from .errors import SketchError

__all__ = ["SketchMesh", "triangulate_shape"]


# --------------------------------------------------------------------------------------
# The mesh
# --------------------------------------------------------------------------------------


@dataclass
class SketchMesh:
    """A triangle mesh of a sketch shape.

    Attributes
    ----------
    vertices : (V, 2) float64 array
        Vertex positions in the sketch's coordinates and units (SVG sketches: y down).
        ``V, F = mesh`` unpacks ``(vertices, triangles)``.
    triangles : (F, 3) int64 array
        Vertex indices, counter-clockwise (every triangle has positive signed area).
    stroke_vertices : list of (n_i,) int64 arrays
        For stroke ``i`` of ``shape.strokes``, the mesh vertex of each of its samples
        (near-duplicate samples share a vertex).
    boundary_loops : list of (m_j,) int64 arrays
        Closed boundary vertex loops, first vertex not repeated, oriented with the mesh
        on the left (exterior loops counter-clockwise, hole loops clockwise).
    info : dict
        Diagnostics of the meshing run: ``"merged_points"``, ``"split_segments"``,
        ``"crossings"``, ``"dropped_segments"`` (PSLG clean-up), ``"conforming_points"``,
        ``"conforming_rounds"``, ``"obtuse_boundary_edges"`` (left at the end: needle
        tips where the foot would fall on a vertex), ``"steiner_points"`` and
        ``"refinement_complete"`` (False when the vertex budget stopped the quality
        refinement), ``"outside_samples"``, ``"seconds"``.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    stroke_vertices: list[np.ndarray] = field(default_factory=list)
    boundary_loops: list[np.ndarray] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def n_vertices(self) -> int:
        """Number of vertices ``V``."""
        return len(self.vertices)

    @property
    def n_triangles(self) -> int:
        """Number of triangles ``F``."""
        return len(self.triangles)

    def triangle_areas(self) -> np.ndarray:
        """Signed triangle areas, ``(F,)``, sketch units squared (positive: CCW)."""
        p = self.vertices
        t = self.triangles
        e1 = p[t[:, 1]] - p[t[:, 0]]
        e2 = p[t[:, 2]] - p[t[:, 0]]
        return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])

    @property
    def area(self) -> float:
        """Total area, sketch units squared."""
        return float(self.triangle_areas().sum())

    @property
    def boundary_edges(self) -> np.ndarray:
        """Directed boundary edges ``(E_b, 2)`` (mesh on the left), in loop order."""
        if not self.boundary_loops:
            return np.zeros((0, 2), dtype=np.int64)
        return np.concatenate(
            [np.stack([lp, np.roll(lp, -1)], axis=1) for lp in self.boundary_loops]
        )

    @property
    def boundary_vertices(self) -> np.ndarray:
        """Sorted unique indices of the vertices on the boundary."""
        if not self.boundary_loops:
            return np.zeros(0, dtype=np.int64)
        return np.unique(np.concatenate(self.boundary_loops))

    # ---------------------------------------------------------------- conveniences

    def __iter__(self) -> Iterator[np.ndarray]:
        """``V, F = mesh``: the vertices and the triangles (libigl style)."""
        return iter((self.vertices, self.triangles))

    @property
    def VF(self) -> tuple[np.ndarray, np.ndarray]:
        """``(vertices, triangles)``, the arrays of libigl and robust_laplacian."""
        return self.vertices, self.triangles

    def __repr__(self) -> str:
        n_loops = len(self.boundary_loops)
        return (
            f"SketchMesh(n_vertices={self.n_vertices}, n_triangles={self.n_triangles}, "
            f"strokes={len(self.stroke_vertices)}, boundary_loops={n_loops}, "
            f"area={self.area:.6g})"
        )

    def _repr_svg_(self) -> str:
        from .render import mesh_svg

        return mesh_svg(self, width=480)

    def to_meshio(self, *, sketch_frame: bool = False) -> Any:
        """A :class:`meshio.Mesh`, upright (y up) unless ``sketch_frame``; see
        :func:`alphacontours.interop.to_meshio`."""
        from .interop import to_meshio

        return to_meshio(self, sketch_frame=sketch_frame)

    def to_trimesh(self, *, sketch_frame: bool = False) -> Any:
        """A :class:`trimesh.Trimesh`, upright (y up) unless ``sketch_frame``; see
        :func:`alphacontours.interop.to_trimesh`."""
        from .interop import to_trimesh

        return to_trimesh(self, sketch_frame=sketch_frame)

    # ---------------------------------------------------------------- export / import

    def save(self, path: str | Path, *, sketch_frame: bool = False) -> None:
        """Write the mesh; the suffix picks the format: ``.obj``, ``.ply``, ``.vtk``,
        ``.vtu``, ``.msh``, ``.off``, ``.stl`` or ``.npz`` (everything, lossless, sketch
        coordinates; read back with :meth:`load`).

        Mesh files are upright (``(x, -y, 0)``: the sketch's y-down flipped, so the
        drawing opens the right way up in mesh viewers; faces counter-clockwise seen from
        ``+z``) unless ``sketch_frame=True``; the frame is stated in the header of
        ``.obj``, ``.ply`` and ``.off`` files. See :mod:`alphacontours.interop`.
        """
        from .interop import write_mesh

        write_mesh(self, path, sketch_frame=sketch_frame)

    @classmethod
    def load(cls, path: str | Path) -> SketchMesh:
        """Read a mesh written by :meth:`save` to ``.npz``."""
        path = Path(path)
        if path.suffix.lower() != ".npz":
            raise SketchError(f"{path}: SketchMesh.load reads .npz files only")
        with np.load(path) as z:

            def split(flat: np.ndarray, off: np.ndarray) -> list[np.ndarray]:
                return [flat[off[i] : off[i + 1]].copy() for i in range(len(off) - 1)]

            return cls(
                vertices=z["vertices"].astype(np.float64),
                triangles=z["triangles"].astype(np.int64),
                stroke_vertices=split(z["stroke_vertices"], z["stroke_offsets"]),
                boundary_loops=split(z["boundary_loops"], z["boundary_offsets"]),
            )


# --------------------------------------------------------------------------------------


@dataclass
class _Pslg:
    points: np.ndarray  # (P, 2)
    segments: np.ndarray  # (E, 2), every one a boundary edge (odd multiplicity), oriented
    stroke_ids: list[np.ndarray]  # per stroke, index into points
    info: dict[str, Any]


def clean_pslg(contours: list[np.ndarray], strokes: list[np.ndarray], tol: float) -> _Pslg:
    """The cleaned planar straight-line graph of ``contours`` (rings) and the stroke
    samples at tolerance ``tol`` (sketch units), built by the Rust core (step 1 of
    :func:`triangulate_shape`): contour crossings inserted, points closer than ``tol``
    merged (earlier points win), segments split at the vertices within ``tol`` of them,
    segments of even multiplicity removed."""
    from . import _core

    out = _core.shape_pslg(
        [np.ascontiguousarray(c, dtype=np.float64) for c in contours],
        [np.ascontiguousarray(s, dtype=np.float64) for s in strokes],
        float(tol),
    )
    sizes = [len(s) for s in strokes]
    sv = out["sample_vertex"]
    stroke_ids = np.split(sv, np.cumsum(sizes)[:-1]) if strokes else []
    return _Pslg(out["points"], out["segments"], stroke_ids, dict(out["info"]))


# --------------------------------------------------------------------------------------
# Public entry point
# --------------------------------------------------------------------------------------

#: Default vertex budget of the quality refinement, per input sample.
_VERTICES_PER_SAMPLE = 10
#: Default smallest face refined for its angles: (this fraction of the diagonal)^2 / 2.
_MIN_REFINED_FEATURE = 1e-3


def triangulate_shape(
    shape: ShapeLike,
    *,
    quality: float | bool | None = None,
    max_area: float | None = None,
    conforming: bool = True,
    merge_tol: float = 1e-12,
    outside: str = "raise",
    max_conforming_rounds: int = 12,
    min_area: float | None = None,
    max_vertices: int | None = None,
    backend: str = "spade",
) -> SketchMesh:
    """Constrained Delaunay triangulation of a sketch shape, in one call of the Rust core
    (``backend="spade"``, default) or of Triangle (``backend="triangle"``).

    Parameters
    ----------
    shape : SketchShape
        Contours (any orientation: inside is decided by the even-odd rule over all
        contours) and strokes (every sample becomes a mesh vertex).
    quality : float or bool, optional
        Minimum angle in degrees for Delaunay refinement (``True``: 20); ``None``
        (default): no refinement, the plain CDT of the contour points and stroke samples,
        as in the paper. Refinement inserts Steiner vertices, also on the contour edges.
        Angles above ~30 may not be reached everywhere (the vertex budget stops it).
        Triangles smaller than ``min_area`` and small input angles are left as they are.
    max_area : float, optional
        Maximum triangle area in sketch units squared (implies refinement).
    conforming : bool, default True
        Split boundary edges whose opposite angle is obtuse at the foot of the apex,
        until no boundary angle exceeds 90 degrees (at most ``max_conforming_rounds``
        rounds). Together with the Delaunay property of the interior edges this makes
        every cotangent weight non-negative (see Notes).
    merge_tol : float, default 1e-12
        Points closer than ``merge_tol`` times the bounding-box diagonal are merged, and
        a vertex that close to a contour edge splits it (never less than 1000 units in
        the last place of the largest coordinate). It must stay below the thinnest
        feature of the shape: the manifold fix caps its offset at a quarter of the local
        feature size, so a stroke ending 1e-9 of the diagonal after its previous sample
        sits at the tip of a spike about that wide; merging its two sides would cancel
        the spike and leave the sample outside the mesh (1e-9 did so on 7 of the 58
        corpus sketches).
    outside : {"raise", "nearest"}
        What to do with a stroke sample that is not in the meshed region: raise a
        :class:`SketchError` (default) or map it to the nearest mesh vertex (counted in
        ``mesh.info["outside_samples"]``).
    max_conforming_rounds : int, default 12
    min_area : float, optional
        Refinement only: triangles below this area (sketch units squared) are not
        refined for their angles (``max_area`` still applies). Default
        ``(1e-3 diagonal)^2 / 2``: features below a thousandth of the sketch, such as
        the manifold fix's slivers (~1e-5 wide), keep their triangles instead of being
        resolved by ~1e5 Steiner points per stroke.
    max_vertices : int, optional
        Refinement only: vertex budget of the mesh. Default 10 vertices per stroke sample
        (per contour point when there are more of those), raised to what ``max_area``
        needs (4 x area / max_area) when it is given. When the budget stops the
        refinement, ``mesh.info["refinement_complete"]`` is False.
    backend : {"spade", "triangle"}, default "spade"
        ``"spade"``: everything in the Rust core (see Notes). ``"triangle"``: the Rust
        core's PSLG (``_core.shape_pslg``) and one call of Shewchuk's Triangle (``pQ``,
        ``q<quality>``, ``a<max_area>``, ``S<max_vertices - PSLG points>``), triangles
        labelled by the exact even-odd test at their centroids
        (:mod:`alphacontours.mesh_triangle`). It has no conforming feet (``conforming``
        is ignored) and no ``min_area``; docs/mesh.md compares the two on the corpus.

    Returns
    -------
    SketchMesh

    Raises
    ------
    SketchError
        NaN/inf or malformed arrays; contours enclosing no area; a stroke sample outside
        the shape (with ``outside="raise"``); bad options.
    AlphaContoursError
        With ``.stage == "triangulate"``: the contours are too degenerate for a
        consistent even-odd labelling or the triangulation failed.

    Notes
    -----
    Steps (all in the Rust core, ``alphacontours._core.triangulate_shape``, exact
    predicates, nothing printed): the planar straight-line graph of the contours and the
    stroke samples is cleaned (:func:`clean_pslg`); its constrained Delaunay
    triangulation (spade) is labelled inside/outside by the even-odd rule,
    combinatorially (the parity flips across every contour edge, starting from 0 outside
    the convex hull: no point-in-polygon test, no hole seeds); the conforming feet are
    inserted; optionally the inside is refined (Ruppert/Chew), and the feet pass runs
    again.

    *Thin slivers.* The manifold fix leaves contours running ~1e-5 bbox on either side
    of isolated strokes. A plain CDT there has triangles made of a contour edge (length
    ~ the sampling step h) and a stroke sample at distance w ~ 1e-5 bbox: the angle at
    the sample is close to 180 degrees and the cotangent weight of the boundary edge is
    ~ -h / (4 w), hugely negative. Interior edges of a CDT are already Delaunay, and
    boundary edges cannot be flipped. Minimum-angle refinement would fix it but needs
    elements of size ~w along the whole sliver (~ L/w = 10^5 triangles per stroke).
    Instead ``conforming=True`` inserts, on each boundary edge with an obtuse opposite
    angle, the orthogonal projection of the apex: the two new triangles have a right
    angle at the foot, so every boundary angle is at most 90 degrees (maximum angle
    condition) for the cost of about one vertex per sample per side. With all cotangent
    weights >= 0 the Laplacian is an M-matrix; it is positive semi-definite in any case,
    and no weight is infinite because no triangle is degenerate.
    """
    from . import _core

    t0 = time.perf_counter()
    if not (hasattr(shape, "contours") and hasattr(shape, "strokes")):
        raise SketchError(f"triangulate_shape: expected a SketchShape, got {type(shape).__name__}")
    if outside not in ("raise", "nearest"):
        raise SketchError(f"outside must be 'raise' or 'nearest', got {outside!r}")
    if quality is True:
        quality = 20.0
    elif quality is False:
        quality = None
    if quality is not None and not (0.0 < float(quality) < 60.0):
        raise SketchError(f"quality is a minimum angle in degrees in (0, 60), got {quality}")
    if max_area is not None and not (np.isfinite(max_area) and max_area > 0):
        raise SketchError(f"max_area must be a positive finite number, got {max_area}")
    if min_area is not None and not (np.isfinite(min_area) and min_area >= 0):
        raise SketchError(f"min_area must be a non-negative finite number, got {min_area}")
    if max_vertices is not None and not (
        isinstance(max_vertices, (int, np.integer)) and max_vertices > 0
    ):
        raise SketchError(f"max_vertices must be a positive integer, got {max_vertices!r}")
    if not (np.isfinite(merge_tol) and 0 <= merge_tol < 1e-3):
        raise SketchError(f"merge_tol must be a finite number in [0, 1e-3), got {merge_tol}")
    if not isinstance(max_conforming_rounds, (int, np.integer)) or max_conforming_rounds < 0:
        raise SketchError(
            f"max_conforming_rounds must be a non-negative integer, got {max_conforming_rounds!r}"
        )
    if backend not in ("spade", "triangle"):
        raise SketchError(f"backend must be 'spade' or 'triangle', got {backend!r}")
    if not shape.contours:
        raise SketchError("the shape has no contours: nothing to triangulate")
    contours = []
    for i, c in enumerate(shape.contours):
        p = _as_points(c.points, f"contour {i} ({c.kind})", min_points=1)
        if len(p) >= 2 and np.array_equal(p[0], p[-1]):
            p = p[:-1]
        contours.append(p)
    strokes = [
        _as_points(s, f"stroke {i}", check_finite=False) for i, s in enumerate(shape.strokes)
    ]
    sizes = np.array([len(s) for s in strokes], dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(sizes)])
    if strokes and not np.isfinite(np.concatenate(strokes)).all():
        for i, st in enumerate(strokes):
            _check_finite(st, f"stroke {i}")
    allpts = np.concatenate(contours)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    diag = float(np.hypot(*(hi - lo)))
    if diag == 0.0:
        raise SketchError("the contours enclose no area: all contour points coincide")
    refine = quality is not None or max_area is not None
    budget = None
    if refine:
        if min_area is None:
            min_area = 0.5 * (_MIN_REFINED_FEATURE * diag) ** 2
        if max_vertices is None:
            n_samples = max(sum(len(s) for s in strokes), len(allpts))
            budget = _VERTICES_PER_SAMPLE * n_samples
            if max_area is not None:
                area = abs(sum(_ring_area(c) for c in contours))
                budget = max(budget, len(allpts) + int(np.ceil(4.0 * area / max_area)))
        else:
            budget = int(max_vertices)
    if backend == "triangle":
        from .mesh_triangle import triangle_mesh_arrays

        scale = float(np.abs(allpts).max())
        out = triangle_mesh_arrays(
            contours,
            strokes,
            tol=_core.mesh_tolerance(diag, scale, float(merge_tol)),
            min_angle=None if quality is None else float(quality),
            max_area=None if max_area is None else float(max_area),
            max_vertices=budget,
        )
    else:
        out = _core.triangulate_shape(
            contours,
            strokes,
            merge_tol=float(merge_tol),
            conforming=bool(conforming),
            max_conforming_rounds=int(max_conforming_rounds),
            min_angle=None if quality is None else float(quality),
            max_area=None if max_area is None else float(max_area),
            min_area=None if not refine else float(min_area),
            max_vertices=budget,
        )
    verts = out["vertices"]
    tris = out["triangles"]
    info = dict(out["info"])
    info.setdefault("backend", backend)
    sample_vertex = out["sample_vertex"]
    n_out = 0
    bad_all = np.flatnonzero(sample_vertex < 0)
    if len(bad_all):
        owner = np.searchsorted(starts, bad_all, side="right") - 1
        if outside == "raise":
            i = int(owner[0])
            j = int(bad_all[0] - starts[i])
            n_bad = int(np.sum(owner == i))
            raise SketchError(
                f"stroke {i} sample {j} at {strokes[i][j].tolist()} lies outside the "
                f"shape ({n_bad} sample(s) of this stroke do); a sketch shape must "
                "contain its strokes (use outside='nearest' to snap them)"
            )
        samples = np.concatenate(strokes)
        sample_vertex = sample_vertex.copy()
        sample_vertex[bad_all] = cKDTree(verts).query(samples[bad_all])[1]
        n_out = len(bad_all)
    stroke_vertices = [sample_vertex[a:b] for a, b in zip(starts[:-1], starts[1:])]
    info["outside_samples"] = n_out
    off = out["loop_offsets"]
    flat = out["loops"]
    loops = [flat[off[k] : off[k + 1]] for k in range(len(off) - 1)]
    info["seconds"] = time.perf_counter() - t0
    return SketchMesh(
        vertices=verts,
        triangles=tris,
        stroke_vertices=stroke_vertices,
        boundary_loops=loops,
        info=info,
    )


def _ring_area(p: np.ndarray) -> float:
    """Signed area of a ring (shoelace, relative to its first point)."""
    q = p - p[0]
    return 0.5 * float(np.sum(q[:-1, 0] * q[1:, 1] - q[1:, 0] * q[:-1, 1]))


def __getattr__(name: str) -> Any:
    # Deprecated location, kept for one release: shape_from_polygons builds a SketchShape
    # and now lives in alphacontours.shape (mesh does not import shape).
    if name == "shape_from_polygons":
        import warnings

        from .shape import shape_from_polygons

        warnings.warn(
            "alphacontours.mesh.shape_from_polygons moved to alphacontours.shape "
            "(or use alphacontours.shape_from_polygons)",
            DeprecationWarning,
            stacklevel=2,
        )
        return shape_from_polygons
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
