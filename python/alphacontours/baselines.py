"""Baselines the paper compares the sketch shape against (Secs. 6 and 7, Figs. 14, 17, 20).

Every discretisation here is a :class:`LaplacianDomain`: nodes, a stiffness Laplacian
``L`` (symmetric positive semi-definite, ``L @ 1 = 0``), a diagonal mass matrix ``M`` and
the node of every stroke sample, the same conventions as
:func:`~alphacontours.operators.cotan_laplacian` / :func:`~alphacontours.operators.mass_matrix`.
The applications (:func:`~alphacontours.heat.heat`,
:func:`~alphacontours.harmonic.harmonic_interpolation`) accept any of them, so the same
experiment runs on the sketch shape and on each baseline.

* :func:`classical_alpha_shape`: the alpha shape of the samples (Edelsbrunner et al.
  1983): the Delaunay triangles whose circumradius is at most ``alpha`` (scipy's Qhull),
  or CGAL's ``Alpha_shape_2`` in ``REGULARIZED`` mode when asked for and installed.
* :func:`point_cloud_laplacian`: the point-cloud Laplacian of Sharp and Crane (2020), the
  ``robust-laplacian`` package (optional: ``pip install alphacontours[peers]``).
* :func:`raster_laplacian`: the graph Laplacian of the pixels whose centre lies within
  ``alpha`` of a stroke segment (the rasterised sketch dilated by alpha).
* :func:`crust`: the Crust of Amenta, Bern and Eppstein (1998), a boundary (curve)
  reconstruction from the samples alone (Fig. 17).

Coordinates are the sketch's own, as everywhere in the package.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.spatial import Delaunay, cKDTree

from .domain import LaplacianDomain, _as_xy, as_domain
from .errors import AlphaContoursError, SketchError

__all__ = [
    "AlphaShape",
    "LaplacianDomain",
    "as_domain",
    "classical_alpha_shape",
    "crust",
    "point_cloud_laplacian",
    "raster_laplacian",
]


@dataclass(repr=False)
class AlphaShape(LaplacianDomain):
    """The classical alpha shape of a point set, as a triangle mesh.

    Attributes (besides :class:`LaplacianDomain`'s)
    ------------------------------------------------
    alpha : float
        The radius, in sketch units (CGAL's parameter is ``alpha**2``).
    backend : {"scipy", "cgal"}
    """

    alpha: float = float("nan")
    backend: str = "scipy"

    @property
    def area(self) -> float:
        """Sum of the triangle areas (sketch units squared)."""
        return float(_double_areas(self.vertices, self.triangles).sum() / 2.0)

    @property
    def boundary_edges(self) -> np.ndarray:
        """Directed boundary edges ``(E, 2)`` with the shape on the left (the regular
        edges of the REGULARIZED alpha shape: singular edges and isolated vertices are not
        part of it)."""
        return _boundary_edges(self.triangles)


def _double_areas(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    e1 = v[t[:, 1]] - v[t[:, 0]]
    e2 = v[t[:, 2]] - v[t[:, 0]]
    return e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]


def _boundary_edges(t: np.ndarray) -> np.ndarray:
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    key = np.sort(e, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return e[cnt[inv.ravel()] == 1]


def _baseline_alpha(samples: Any, alpha: float | None, who: str) -> float:
    """``alpha`` checked (positive, finite), or the shape's own when ``samples`` is a
    :class:`~alphacontours.SketchShape` with one and ``alpha`` is ``None``."""
    from .shape import SketchShape

    if alpha is None:
        if isinstance(samples, SketchShape) and math.isfinite(samples.alpha):
            alpha = samples.alpha
        else:
            raise SketchError(f"{who}: alpha is needed (no shape alpha)")
    alpha = float(alpha)
    if not (math.isfinite(alpha) and alpha > 0):
        raise SketchError(f"alpha: expected a positive number, got {alpha!r}")
    return alpha


def _components_of_strokes(obj: Any) -> tuple[list[np.ndarray], bool]:
    """``(strokes, has_strokes)``: the sample arrays of a shape / preprocessed sketch /
    list of polylines, or one array of bare points (``has_strokes=False``)."""
    from .shape import SketchShape
    from .sketch import Preprocessed, Sketch

    if isinstance(obj, SketchShape):
        if not obj.strokes:
            raise SketchError("the shape has no strokes (it was built from polygons)")
        return [np.asarray(s, dtype=np.float64) for s in obj.strokes], True
    if isinstance(obj, Preprocessed):
        return [np.asarray(c, dtype=np.float64) for c in obj.curves], True
    if isinstance(obj, Sketch):
        return [np.asarray(s, dtype=np.float64) for s in obj.strokes], True
    if isinstance(obj, np.ndarray) and obj.ndim == 2:
        return [_as_xy(obj, "points")], False
    try:
        items = list(obj)
    except TypeError:
        raise SketchError(
            f"expected points (N, 2), a list of strokes or a SketchShape, got {type(obj).__name__}"
        ) from None
    if items and np.ndim(items[0]) == 1:  # a list of (x, y) pairs
        return [_as_xy(items, "points")], False
    return [_as_xy(s, f"strokes[{i}]") for i, s in enumerate(items)], True


def _unique_points(strokes: list[np.ndarray]) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
    """Exact duplicates removed, first appearance order: ``(points, stroke_ids, first)``
    with ``first[k]`` the index in the stacked input of unique point ``k``."""
    stacked = np.concatenate(strokes) if strokes else np.zeros((0, 2))
    if len(stacked) == 0:
        raise SketchError("no samples")
    _, first, inv = np.unique(stacked, axis=0, return_index=True, return_inverse=True)
    inv = inv.ravel()
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    ids = rank[inv].astype(np.int64)
    pts = stacked[first[order]]
    offs = np.cumsum([0] + [len(s) for s in strokes])
    return pts, [ids[offs[i] : offs[i + 1]] for i in range(len(strokes))], first[order]


# --------------------------------------------------------------------------------------
# Classical alpha shape
# --------------------------------------------------------------------------------------


def _alpha_triangles_scipy(p: np.ndarray, alpha: float) -> np.ndarray:
    if len(p) < 3:
        return np.zeros((0, 3), dtype=np.int64)
    try:
        tri = Delaunay(p).simplices.astype(np.int64)
    except Exception as e:  # QhullError: all points collinear, ...
        if "QH6154" in str(e) or "initial simplex is flat" in str(e):
            return np.zeros((0, 3), dtype=np.int64)
        raise AlphaContoursError(f"Delaunay triangulation failed: {e}", stage="baseline") from e
    a = np.linalg.norm(p[tri[:, 1]] - p[tri[:, 2]], axis=1)
    b = np.linalg.norm(p[tri[:, 0]] - p[tri[:, 2]], axis=1)
    c = np.linalg.norm(p[tri[:, 0]] - p[tri[:, 1]], axis=1)
    a2 = np.abs(_double_areas(p, tri))
    with np.errstate(divide="ignore", invalid="ignore"):
        r = a * b * c / (2.0 * a2)  # abc / (4 area)
    return tri[(a2 > 0) & (r <= alpha)]


def _alpha_triangles_cgal(p: np.ndarray, alpha: float) -> np.ndarray:
    try:
        from CGAL import CGAL_Alpha_shape_2 as A
        from CGAL.CGAL_Kernel import Point_2
    except ImportError as e:
        raise ImportError(
            "backend='cgal' needs the CGAL Python bindings: pip install cgal "
            "(or alphacontours[peers])"
        ) from e
    index = {(float(x), float(y)): i for i, (x, y) in enumerate(p)}
    shape = A.Alpha_shape_2()
    shape.make_alpha_shape([Point_2(float(x), float(y)) for x, y in p])
    shape.set_alpha(float(alpha) ** 2)  # CGAL's alpha is the squared radius
    # The mode enum is GENERAL = 0 / REGULARIZED = 1; REGULAR (= 2) is an edge label and
    # set_mode(REGULAR) silently gives GENERAL (singular edges in the boundary).
    shape.set_mode(A.REGULARIZED)
    if shape.get_mode() != A.REGULARIZED:
        raise AlphaContoursError("CGAL Alpha_shape_2 did not switch to REGULARIZED mode")
    out = []
    for f in shape.finite_faces():
        if shape.classify(f) == A.INTERIOR:
            out.append(
                [index[(f.vertex(k).point().x(), f.vertex(k).point().y())] for k in range(3)]
            )
    return np.asarray(out, dtype=np.int64).reshape(-1, 3)


def classical_alpha_shape(
    samples: Any, alpha: float | None = None, *, backend: str = "scipy", mass: str = "lumped"
) -> AlphaShape:
    """The classical alpha shape of the samples (the paper's Fig. 14 comparison).

    Parameters
    ----------
    samples : SketchShape, list of (n_i, 2) arrays, or (N, 2) array
        A shape's (preprocessed) strokes, polylines, or bare points. Exact duplicates
        are merged.
    alpha : float, optional
        Radius in sketch units; default ``samples.alpha`` for a shape.
    backend : {"scipy", "cgal"}
        ``"scipy"``: the Delaunay triangles (Qhull) with circumradius ``abc / (4 A) <=
        alpha``; ``"cgal"``: CGAL's ``Alpha_shape_2`` at ``alpha**2`` in ``REGULARIZED``
        mode, its ``INTERIOR`` faces (needs ``pip install cgal``). Both give the same
        triangles up to ties at exactly ``alpha``.
    mass : {"lumped", "full"}
        Mass matrix of the returned domain.

    Returns
    -------
    AlphaShape
        A :class:`LaplacianDomain` (cotangent Laplacian of the triangles) with ``area``
        and ``boundary_edges``. Vertices are all unique samples; samples in no triangle
        are isolated vertices (zero mass, zero Laplacian row).
    """
    from .operators import cotan_laplacian, mass_matrix

    alpha = _baseline_alpha(samples, alpha, "classical_alpha_shape")
    if backend not in ("scipy", "cgal"):
        raise SketchError(f"backend must be 'scipy' or 'cgal', got {backend!r}")
    strokes, has_strokes = _components_of_strokes(samples)
    p, ids, _ = _unique_points(strokes)
    if backend == "scipy":
        t = _alpha_triangles_scipy(p, alpha)
    else:
        t = _alpha_triangles_cgal(p, alpha)
    if len(t):
        t = np.where((_double_areas(p, t) < 0)[:, None], t[:, [0, 2, 1]], t)

    class _Mesh:  # what the operators need
        vertices = p
        triangles = t

    n = len(p)
    if len(t):
        L = cotan_laplacian(_Mesh)
        M = mass_matrix(_Mesh, mass)
    else:
        L = sp.csr_matrix((n, n))
        M = sp.csr_matrix((n, n))
    used = np.zeros(n, dtype=bool)
    used[t.ravel()] = True
    return AlphaShape(
        kind="alpha_shape",
        vertices=p,
        L=L,
        M=M,
        stroke_vertices=ids if has_strokes else [],
        triangles=t,
        info={"isolated_vertices": int(n - used.sum()), "mass": mass},
        alpha=alpha,
        backend=backend,
    )


# --------------------------------------------------------------------------------------
# Point-cloud Laplacian (Sharp and Crane 2020)
# --------------------------------------------------------------------------------------


def point_cloud_laplacian(
    samples: Any, *, n_neighbors: int = 30, mollify_factor: float = 1e-5
) -> LaplacianDomain:
    """The point-cloud Laplacian of Sharp and Crane (2020) on the samples.

    ``robust_laplacian.point_cloud_laplacian`` on the unique samples (``z = 0``):
    ``L`` is its weak Laplacian (PSD, our sign convention), ``M`` its lumped mass. Needs
    the optional ``robust-laplacian`` package (``pip install alphacontours[peers]``).

    Parameters
    ----------
    samples : SketchShape, list of (n_i, 2) arrays, or (N, 2) array
    n_neighbors, mollify_factor : the package's parameters (its defaults).
    """
    try:
        import robust_laplacian
    except ImportError as e:
        raise ImportError(
            "point_cloud_laplacian needs the robust-laplacian package: "
            "pip install robust-laplacian (or alphacontours[peers])"
        ) from e
    strokes, has_strokes = _components_of_strokes(samples)
    p, ids, _ = _unique_points(strokes)
    k = int(min(n_neighbors, max(len(p) - 1, 1)))
    L, M = robust_laplacian.point_cloud_laplacian(
        np.c_[p, np.zeros(len(p))], mollify_factor=float(mollify_factor), n_neighbors=k
    )
    return LaplacianDomain(
        kind="point_cloud",
        vertices=p,
        L=sp.csr_matrix(L),
        M=sp.csr_matrix(M),
        stroke_vertices=ids if has_strokes else [],
        info={"n_neighbors": k, "mollify_factor": float(mollify_factor)},
    )


# --------------------------------------------------------------------------------------
# Raster (pixel graph) Laplacian
# --------------------------------------------------------------------------------------


def _split_long_segments(a: np.ndarray, b: np.ndarray, max_len: float):
    length = np.hypot(*(b - a).T)
    k = np.maximum(1, np.ceil(length / max_len)).astype(np.int64)
    rep = np.repeat(np.arange(len(a)), k)
    j = np.arange(len(rep)) - np.repeat(np.cumsum(k) - k, k)
    t0 = (j / k[rep])[:, None]
    t1 = ((j + 1) / k[rep])[:, None]
    d = (b - a)[rep]
    return a[rep] + t0 * d, a[rep] + t1 * d


def _pixels_near_segments(
    a: np.ndarray, b: np.ndarray, r: float, x0: float, y0: float, h: float, nx: int, ny: int
) -> np.ndarray:
    """Flat indices ``iy * nx + ix`` of the pixels whose centre is within ``r`` of a
    segment ``a_k b_k`` (exact point-segment distances)."""
    lo = np.minimum(a, b) - r
    hi = np.maximum(a, b) + r
    ix0 = np.clip(np.ceil((lo[:, 0] - x0) / h - 0.5), 0, nx - 1).astype(np.int64)
    ix1 = np.clip(np.floor((hi[:, 0] - x0) / h - 0.5), -1, nx - 1).astype(np.int64)
    iy0 = np.clip(np.ceil((lo[:, 1] - y0) / h - 0.5), 0, ny - 1).astype(np.int64)
    iy1 = np.clip(np.floor((hi[:, 1] - y0) / h - 0.5), -1, ny - 1).astype(np.int64)
    wx = np.maximum(ix1 - ix0 + 1, 0)
    wy = np.maximum(iy1 - iy0 + 1, 0)
    count = wx * wy
    hits = []
    chunk = 2_000_000
    start = 0
    csum = np.cumsum(count)
    while start < len(a):
        base = csum[start - 1] if start else 0
        stop = int(np.searchsorted(csum, base + chunk, side="right"))
        stop = max(stop, start + 1)
        sl = slice(start, stop)
        c = count[sl]
        seg = np.repeat(np.arange(start, stop), c)
        local = np.arange(int(c.sum())) - np.repeat(np.cumsum(c) - c, c)
        ix = ix0[seg] + local % wx[seg]
        iy = iy0[seg] + local // np.maximum(wx[seg], 1)
        px = x0 + (ix + 0.5) * h
        py = y0 + (iy + 0.5) * h
        ax, ay = a[seg, 0], a[seg, 1]
        dx, dy = b[seg, 0] - ax, b[seg, 1] - ay
        ll = dx * dx + dy * dy
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(ll > 0, ((px - ax) * dx + (py - ay) * dy) / ll, 0.0)
        t = np.clip(t, 0.0, 1.0)
        d2 = (px - ax - t * dx) ** 2 + (py - ay - t * dy) ** 2
        keep = d2 <= r * r
        hits.append(np.unique(iy[keep] * nx + ix[keep]))
        start = stop
    return np.unique(np.concatenate(hits)) if hits else np.zeros(0, dtype=np.int64)


def raster_laplacian(
    samples: Any,
    alpha: float | None = None,
    *,
    resolution: int = 512,
    pixel_size: float | None = None,
    connectivity: int = 4,
) -> LaplacianDomain:
    """Graph Laplacian of the rasterised sketch dilated by ``alpha`` (the paper's bitmap
    baseline, Fig. 20).

    The pixels are the cells of a square grid over the bounding box of the samples grown
    by ``alpha``; a pixel belongs to the domain when its centre is within ``alpha`` of a
    stroke segment (exact point-segment distance). Nodes are the pixel centres.

    Parameters
    ----------
    samples : SketchShape or list of (n_i, 2) polylines
        The strokes (``shape.strokes``); the segments between consecutive samples are
        rasterised (a one-sample stroke is a disk).
    alpha : float, optional
        Dilation radius in sketch units; default ``samples.alpha`` for a shape.
    resolution : int, default 512
        Pixels on the long side of the grid (ignored when ``pixel_size`` is given).
    pixel_size : float, optional
        Pixel size ``h`` in sketch units.
    connectivity : {4, 8}
        4: unit weights on the axis neighbours (the 5-point finite-difference Laplacian);
        8: weights 2/3 (axis) and 1/6 (diagonal), the isotropic 9-point stencil. Both are
        consistent: ``u @ L @ u`` approximates the Dirichlet energy with ``M = h^2 I``.

    Returns
    -------
    LaplacianDomain
        ``kind="raster"``; ``info["grid"] = (x0, y0, h, nx, ny)`` (pixel ``(ix, iy)`` has
        centre ``(x0 + (ix + 1/2) h, y0 + (iy + 1/2) h)``) and ``info["pixels"]``. Each
        stroke sample maps to the nearest pixel of the domain.
    """
    alpha = _baseline_alpha(samples, alpha, "raster_laplacian")
    if connectivity not in (4, 8):
        raise SketchError(f"connectivity must be 4 or 8, got {connectivity!r}")
    strokes, has_strokes = _components_of_strokes(samples)
    if not has_strokes:
        raise SketchError("raster_laplacian needs strokes (polylines), not bare points")
    pts = np.concatenate(strokes)
    lo = pts.min(axis=0) - alpha
    hi = pts.max(axis=0) + alpha
    if pixel_size is None:
        if int(resolution) < 2:
            raise SketchError(f"resolution must be >= 2, got {resolution!r}")
        h = float(max(hi - lo)) / int(resolution)
    else:
        h = float(pixel_size)
    if not (math.isfinite(h) and h > 0):
        raise SketchError(f"pixel size must be positive, got {h!r}")
    nx = max(1, math.ceil((hi[0] - lo[0]) / h))
    ny = max(1, math.ceil((hi[1] - lo[1]) / h))
    x0 = float(lo[0] - 0.5 * (nx * h - (hi[0] - lo[0])))
    y0 = float(lo[1] - 0.5 * (ny * h - (hi[1] - lo[1])))
    a = np.concatenate([s[:-1] if len(s) > 1 else s for s in strokes])
    b = np.concatenate([s[1:] if len(s) > 1 else s for s in strokes])
    a, b = _split_long_segments(a, b, max(alpha, h))
    flat = _pixels_near_segments(a, b, alpha, x0, y0, h, nx, ny)
    if len(flat) == 0:
        raise SketchError("raster_laplacian: no pixel centre within alpha of the strokes")
    ix, iy = flat % nx, flat // nx
    node = np.full(nx * ny, -1, dtype=np.int64)
    node[flat] = np.arange(len(flat))
    grid = node.reshape(ny, nx)
    if connectivity == 4:
        offsets = [((1, 0), 1.0), ((0, 1), 1.0)]
    else:
        offsets = [((1, 0), 2 / 3), ((0, 1), 2 / 3), ((1, 1), 1 / 6), ((1, -1), 1 / 6)]
    rows, cols, vals = [], [], []
    for (dx, dy), w in offsets:
        jx, jy = ix + dx, iy + dy
        ok = (jx >= 0) & (jx < nx) & (jy >= 0) & (jy < ny)
        nb = np.full(len(flat), -1, dtype=np.int64)
        nb[ok] = grid[jy[ok], jx[ok]]
        ok = nb >= 0
        i, j = np.flatnonzero(ok), nb[ok]
        rows += [i, j]
        cols += [j, i]
        vals += [np.full(len(i), -w), np.full(len(i), -w)]
    n = len(flat)
    off = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    ).tocsr()
    L = (off - sp.diags(np.asarray(off.sum(axis=1)).ravel())).tocsr()
    M = sp.diags(np.full(n, h * h)).tocsr()
    centres = np.c_[x0 + (ix + 0.5) * h, y0 + (iy + 0.5) * h]
    tree = cKDTree(centres)
    stroke_vertices = [tree.query(s)[1].astype(np.int64) for s in strokes]
    return LaplacianDomain(
        kind="raster",
        vertices=centres,
        L=L,
        M=M,
        stroke_vertices=stroke_vertices,
        info={
            "grid": (x0, y0, h, nx, ny),
            "pixels": np.c_[ix, iy],
            "alpha": alpha,
            "connectivity": connectivity,
        },
    )


# --------------------------------------------------------------------------------------
# Crust (Amenta, Bern and Eppstein 1998)
# --------------------------------------------------------------------------------------


def crust(samples: Any, *, far: float = 10.0) -> np.ndarray:
    """The Crust of Amenta, Bern and Eppstein (1998): a curve reconstruction from the
    samples alone, the paper's Fig. 17 boundary baseline.

    The Delaunay triangulation of the samples together with their Voronoi vertices (the
    circumcentres of the samples' Delaunay triangles); the crust is every Delaunay edge
    between two original samples. It is correct for curves sampled densely enough (an
    ``r < 0.252`` local-feature-size sample of a 1-manifold), which sketches with
    overdrawn strokes are not.

    Parameters
    ----------
    samples : SketchShape, list of (n_i, 2) polylines or (N, 2) array
        Exact duplicates are merged.
    far : float, default 10
        Voronoi vertices farther than ``far`` bounding-box diagonals from the centre of
        the samples (circumcentres of nearly flat hull triangles) are left out: they
        only affect hull edges and would ruin Qhull's precision.

    Returns
    -------
    (E, 2) int64 array
        Edges as index pairs ``i < j`` into the stacked input samples (a duplicated
        point is represented by its first occurrence), rows sorted.
    """
    strokes, _ = _components_of_strokes(samples)
    p, _, first = _unique_points(strokes)
    n = len(p)
    if n < 2:
        return np.zeros((0, 2), dtype=np.int64)
    if n == 2:
        return np.array([[first[0], first[1]]], dtype=np.int64)
    try:
        tri = Delaunay(p)
    except Exception:  # collinear: consecutive points along the line
        order = np.lexsort((p[:, 1], p[:, 0]))
        e = np.stack([order[:-1], order[1:]], axis=1)
        return np.unique(np.sort(first[e], axis=1), axis=0).astype(np.int64)
    s = tri.simplices
    a, b, c = p[s[:, 0]], p[s[:, 1]], p[s[:, 2]]
    d = 2.0 * (
        (a[:, 0] * (b[:, 1] - c[:, 1]) + b[:, 0] * (c[:, 1] - a[:, 1]))
        + c[:, 0] * (a[:, 1] - b[:, 1])
    )
    sa, sb, sc = (a * a).sum(1), (b * b).sum(1), (c * c).sum(1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ux = (sa * (b[:, 1] - c[:, 1]) + sb * (c[:, 1] - a[:, 1]) + sc * (a[:, 1] - b[:, 1])) / d
        uy = (sa * (c[:, 0] - b[:, 0]) + sb * (a[:, 0] - c[:, 0]) + sc * (b[:, 0] - a[:, 0])) / d
    vor = np.c_[ux, uy]
    centre = 0.5 * (p.min(0) + p.max(0))
    diag = float(np.hypot(*(p.max(0) - p.min(0)))) or 1.0
    ok = np.all(np.isfinite(vor), axis=1) & (np.hypot(*(vor - centre).T) <= far * diag)
    vor = np.unique(vor[ok], axis=0)
    if len(vor):  # a circumcentre exactly on a sample would be a duplicate point
        vor = vor[cKDTree(p).query(vor)[0] > 0]
    both = np.concatenate([p, vor])
    s2 = Delaunay(both).simplices
    e = np.concatenate([s2[:, [0, 1]], s2[:, [1, 2]], s2[:, [2, 0]]])
    e = e[(e < n).all(axis=1)]
    return np.unique(np.sort(first[e], axis=1), axis=0).astype(np.int64)
