"""What the viewer computes, and the caches that keep it responsive.

One :class:`SketchSession` per sketch named on the command line. It computes, through the
library's public functions only, the shape at an alpha (:func:`alpha_contours`), its mesh
(:meth:`SketchShape.triangulate`), heat flow (:class:`~alphacontours.heat.HeatSolver` on
the shape's cotangent Laplacian or on the point-cloud baseline), an ARAP deformation of
the strokes (:func:`arap_precompute` / :func:`arap_solve`) and, across two sessions, the
functional-map correspondence (:func:`fmap_sketches`). Results are kept in small LRU
caches keyed by ``(step, alpha, ...)``: shapes, meshes, Laplacian domains, heat
factorisations (one per time step ``dt``) and ARAP factorisations (one per handle set),
so that moving the alpha slider back, clicking again for heat or dragging a handle only
pays for what changed.

Everything returned is JSON-ready; arrays go as base64 (:func:`packed`). Coordinates are the
sketch's own (SVG: y down); ``t`` is in sketch units squared.
"""

from __future__ import annotations

import base64
import math
import threading
import time
from collections import OrderedDict
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..arap import arap_precompute, arap_solve
from ..baselines import as_domain, point_cloud_laplacian
from ..errors import SketchError
from ..heat import HeatSolver
from ..io import load
from ..shape import SketchShape
from ..sketch import alpha_contours

#: Implicit Euler steps of a heat request (``dt = t / HEAT_STEPS``).
HEAT_STEPS = 20
#: Local-global iterations per ARAP drag step (warm-started from the previous pose).
ARAP_ITERATIONS = 3
#: Iterations when the handle is released (``final``): the pose converges.
ARAP_FINAL_ITERATIONS = 20
#: ARAP iterations of the first request of a handle set (from the harmonic guess).
ARAP_FIRST_ITERATIONS = 20
#: Allowed resampling steps, as fractions of the bounding-box diagonal.
STEP_RANGE = (1e-4, 0.1)


class RequestError(ValueError):
    """A bad request: answered with HTTP ``status`` and ``message`` (shown on the page)."""

    def __init__(self, message: str, status: int = 400) -> None:
        super().__init__(message)
        self.status = status


_DTYPES = {"f64": "<f8", "f32": "<f4", "i32": "<i4", "u8": "u1"}


def flat(a: Any) -> list[float]:
    """A flat list of the array's numbers."""
    return np.asarray(a, dtype=np.float64).ravel().tolist()


def packed(a: Any, dtype: str = "f64") -> dict[str, Any]:
    """An array for the page: ``{"dtype", "b64"}``, its numbers flattened (row by row),
    little-endian, base64-encoded (``dtype`` one of ``f64``, ``f32``, ``i32``, ``u8``).
    Twenty times faster than a JSON list of floats, and exact for ``f64``."""
    arr = np.ascontiguousarray(np.asarray(a).ravel(), dtype=_DTYPES[dtype])
    return {"dtype": dtype, "b64": base64.b64encode(arr.tobytes()).decode("ascii")}


def packed_ragged(arrays: list[np.ndarray]) -> dict[str, Any]:
    """A list of ``(n_i, 2)`` point arrays as one :func:`packed` array plus ``offsets``
    (``n + 1`` point indices: array ``i`` is points ``offsets[i]:offsets[i + 1]``)."""
    sizes = [len(a) for a in arrays]
    allp = (
        np.concatenate([np.asarray(a, dtype=np.float64).reshape(-1, 2) for a in arrays])
        if arrays
        else np.zeros((0, 2))
    )
    doc = packed(allp)
    doc["offsets"] = np.concatenate([[0], np.cumsum(sizes)]).astype(int).tolist()
    return doc


class LRU:
    """A small thread-safe least-recently-used cache with one lock per key being
    computed (two requests for the same key compute it once)."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._d: OrderedDict[Any, Any] = OrderedDict()
        self._lock = threading.Lock()
        self._key_locks: dict[Any, threading.Lock] = {}

    def get(self, key: Any, make: Callable[[], Any]) -> Any:
        """The cached value of ``key``, computed with ``make()`` when missing."""
        with self._lock:
            if key in self._d:
                self._d.move_to_end(key)
                return self._d[key]
            klock = self._key_locks.setdefault(key, threading.Lock())
        with klock:
            with self._lock:
                if key in self._d:
                    return self._d[key]
            try:
                value = make()
                self.put(key, value)
            finally:  # also when make() failed: the next request tries again
                with self._lock:
                    self._key_locks.pop(key, None)
            return value

    def peek(self, key: Any) -> Any:
        with self._lock:
            return self._d.get(key)

    def put(self, key: Any, value: Any) -> None:
        with self._lock:
            self._d[key] = value
            self._d.move_to_end(key)
            while len(self._d) > self.size:
                self._d.popitem(last=False)

    def __len__(self) -> int:
        return len(self._d)


class SketchSession:
    """One sketch and its caches.

    Parameters
    ----------
    path : str or Path
        The sketch file (any format :func:`alphacontours.load` reads).
    index : int
        Its position on the command line (0 or 1).
    preprocess : {"paper", "original", "none"}
        The stroke preprocessing of every shape (:func:`alpha_contours`); with ``"none"``
        the strokes are taken as preprocessed curves and the step is not used.
    """

    def __init__(self, path: str | Path, index: int, preprocess: str = "paper") -> None:
        if preprocess not in ("paper", "original", "none"):
            raise SketchError(
                f"preprocess: expected 'paper', 'original' or 'none', got {preprocess!r}"
            )
        self.path = Path(path)
        self.index = index
        self.preprocess = preprocess
        self.sketch = load(self.path)
        self.name = self.path.name
        self.raw = self.path.read_bytes()
        self.bbox = tuple(float(v) for v in self.sketch.bbox)
        self.diagonal = float(self.sketch.bbox_diagonal) or 1.0
        pre = "paper" if preprocess == "none" else preprocess  # "none": a nominal step
        self.default_step = float(self.sketch.preprocess(None, preprocessing=pre).step)
        self._auto = LRU(16)
        self._strokes = LRU(16)
        self._shapes = LRU(48)
        self._meshes = LRU(6)
        self._domains = LRU(6)
        self._solvers = LRU(8)
        self._arap = LRU(4)
        self._seq_lock = threading.Lock()
        self._latest: dict[tuple[str, str], int] = {}

    # -- request bookkeeping ------------------------------------------------------------

    def note_seq(self, kind: str, seq: int | None, client: str = "") -> bool:
        """Record request number ``seq`` of ``kind`` from page ``client``; False when a
        newer one of that page was seen (each page numbers its own requests)."""
        if seq is None:
            return True
        key = (kind, client)
        with self._seq_lock:
            latest = self._latest.get(key, -1)
            if seq < latest:
                return False
            self._latest[key] = seq
            if len(self._latest) > 256:  # forget the oldest pages
                for k in list(self._latest)[:128]:
                    del self._latest[k]
            return True

    def is_current(self, kind: str, seq: int | None, client: str = "") -> bool:
        """Whether request ``seq`` of ``kind`` is still the newest one of its page."""
        if seq is None:
            return True
        with self._seq_lock:
            return seq >= self._latest.get((kind, client), -1)

    # -- parameters ---------------------------------------------------------------------

    def check_step(self, step: float | None) -> float:
        """The resampling step to use (sketch units); ``None``: the default one."""
        if step is None:
            return self.default_step
        lo, hi = STEP_RANGE[0] * self.diagonal, STEP_RANGE[1] * self.diagonal
        if not lo <= step <= hi:
            raise RequestError(
                f"step: {step:.6g} is outside the allowed range [{lo:.4g}, {hi:.4g}] "
                f"(0.01% to 10% of the bounding-box diagonal {self.diagonal:.4g})"
            )
        return float(step)

    def check_point(self, x: float, y: float) -> None:
        """A :class:`RequestError` unless ``(x, y)`` is in the sketch's box (a margin of 5%
        of the diagonal around the bounding box)."""
        x0, y0, x1, y1 = self.bbox
        m = 0.05 * self.diagonal
        if not (x0 - m <= x <= x1 + m and y0 - m <= y <= y1 + m):
            raise RequestError(
                f"point ({x:.6g}, {y:.6g}) is outside the sketch's box "
                f"x {x0 - m:.6g} .. {x1 + m:.6g}, y {y0 - m:.6g} .. {y1 + m:.6g}"
            )

    # -- computations -------------------------------------------------------------------

    def automatic_alpha(self, step: float) -> float:
        from ..fmap_search import automatic_alpha

        return self._auto.get(
            step, lambda: automatic_alpha(self.sketch, step, preprocess=self.preprocess)
        )

    def shape(self, step: float, alpha: float) -> SketchShape:
        """The sketch shape at ``alpha`` (cached), with the session's preprocessing."""
        return self._shapes.get(
            (step, alpha),
            lambda: alpha_contours(self.sketch, alpha=alpha, step=step, preprocess=self.preprocess),
        )

    def strokes(self, step: float) -> list[np.ndarray]:
        """The preprocessed strokes at ``step`` (those of the shape at the automatic
        alpha; they do not depend on alpha)."""
        return self._strokes.get(step, lambda: self.shape(step, self.automatic_alpha(step)).strokes)

    def mesh(self, step: float, alpha: float) -> Any:
        """The triangulated shape (cached). A stroke sample the mesher finds outside the
        shape is mapped to its nearest vertex rather than failing the request."""

        def make() -> Any:
            shape = self.shape(step, alpha)
            try:
                return shape.triangulate()
            except SketchError:
                return shape.triangulate(outside="nearest")

        return self._meshes.get((step, alpha), make)

    def domain(self, step: float, alpha: float, laplacian: str) -> Any:
        """The Laplacian domain: ``"shape"`` (cotangent Laplacian of the mesh) or
        ``"point-cloud"`` (Sharp and Crane's, on the stroke samples; independent of
        alpha)."""
        if laplacian == "shape":
            return self._domains.get(
                ("shape", step, alpha), lambda: as_domain(self.mesh(step, alpha))
            )
        if laplacian == "point-cloud":

            def make() -> Any:
                try:
                    return point_cloud_laplacian(self.strokes(step))
                except ImportError as e:
                    raise RequestError(str(e), status=501) from None

            return self._domains.get(("point-cloud", step), make)
        raise RequestError(f"laplacian: expected 'shape' or 'point-cloud', got {laplacian!r}")

    def shape_doc(self, step: float, alpha: float) -> dict[str, Any]:
        """The shape at ``alpha`` for the page: contours (flat ``x, y`` lists), the piece
        (polygon) of each contour, gap segments, area, pieces, holes."""
        t0 = time.perf_counter()
        shape = self.shape(step, alpha)
        t_shape = time.perf_counter() - t0
        piece_of: dict[int, int] = {}
        for k, (ext, holes) in enumerate(shape.polygons()):
            piece_of[id(ext)] = k
            for h in holes:
                piece_of[id(h)] = k
        contours = [
            {
                "kind": c.kind,
                "piece": piece_of.get(id(c.points), -1),
                "points": packed(c.points),
            }
            for c in shape.contours
        ]
        doc: dict[str, Any] = {
            "sketch": self.index,
            "alpha": shape.alpha,
            "step": step,
            "area": shape.area,
            "pieces": len(shape.exteriors),
            "holes": len(shape.interiors),
            "contours": contours,
            "gap_segments": packed(shape.gap_segments),
            "shape_seconds": t_shape,
            "core_seconds": shape.timings.get("total", float("nan")),
            "warnings": list(shape.warnings)[:5],
        }
        base = self.strokes(step)
        same = len(base) == len(shape.strokes) and all(
            a.shape == b.shape and np.array_equal(a, b) for a, b in zip(base, shape.strokes)
        )
        if not same:
            doc["strokes"] = packed_ragged(shape.strokes)
        return doc

    def strokes_doc(self, step: float) -> dict[str, Any]:
        strokes = self.strokes(step)
        return {
            "sketch": self.index,
            "step": step,
            "automatic_alpha": self.automatic_alpha(step),
            "n_samples": int(sum(len(s) for s in strokes)),
            "strokes": packed_ragged(strokes),
        }

    def info_doc(self) -> dict[str, Any]:
        doc = {
            "index": self.index,
            "name": self.name,
            "n_strokes": self.sketch.n_strokes,
            "bbox": list(self.bbox),
            "diagonal": self.diagonal,
            "default_step": self.default_step,
            "step_range": [STEP_RANGE[0] * self.diagonal, STEP_RANGE[1] * self.diagonal],
        }
        doc.update(self.strokes_doc(self.default_step))
        return doc

    def mesh_id(self, step: float, alpha: float) -> str:
        return f"{self.index}:{step!r}:{alpha!r}"

    def heat_doc(
        self,
        step: float,
        alpha: float,
        x: float,
        y: float,
        t: float,
        laplacian: str = "shape",
        have_mesh: str | None = None,
    ) -> dict[str, Any]:
        """Heat at time ``t`` from a unit point source at the node nearest ``(x, y)``.

        Values are sent normalised by their maximum (``umax``, 1 / sketch units
        squared; float32), per node (``u``) and per stroke sample (``strokes_u``,
        flattened in stroke order). For ``laplacian="shape"`` the mesh (vertices, triangles) is
        included unless the page already has it (``have_mesh`` equals ``mesh_id``).
        """
        t0 = time.perf_counter()
        self.check_point(x, y)
        if not (math.isfinite(t) and t > 0):
            raise RequestError(f"t: expected a positive time, got {t!r}")
        domain = self.domain(step, alpha, laplacian)
        dt = t / HEAT_STEPS
        key = (laplacian, step, alpha if laplacian == "shape" else None, dt)
        solver = self._solvers.get(key, lambda: HeatSolver(domain, dt))
        source = int(domain.nearest_vertex(np.array([x, y]))[0])
        u0, load0 = solver.point_source(source)
        u, _ = solver.run(u0, HEAT_STEPS, load0=load0)
        u = np.maximum(u, 0.0)
        umax = float(u.max()) or 1.0
        su = domain.restrict_to_strokes(u)
        su_flat = np.concatenate(su) if su else np.zeros(0)
        doc: dict[str, Any] = {
            "sketch": self.index,
            "laplacian": laplacian,
            "t": t,
            "source": flat(domain.vertices[source]),
            "umax": umax,
            "u": packed(u / umax, "f32"),
            "strokes_u": packed(su_flat / umax, "f32"),
        }
        if laplacian == "shape":
            mid = self.mesh_id(step, alpha)
            doc["mesh_id"] = mid
            if have_mesh != mid:
                doc["vertices"] = packed(domain.vertices)
                doc["triangles"] = packed(domain.triangles, "i32")
        else:
            doc["vertices"] = packed(domain.vertices)
        doc["seconds"] = time.perf_counter() - t0
        return doc

    def arap_doc(
        self,
        step: float,
        alpha: float,
        handles: np.ndarray,
        seq: int | None = None,
        final: bool = False,
        client: str = "",
    ) -> dict[str, Any]:
        """ARAP deformation of the strokes with handle regions dragged.

        ``handles`` is ``(h, 4)``: rest point ``(x, y)`` and target ``(x', y')`` of each
        handle. Every mesh vertex within three resampling steps of a handle's rest point
        moves with it (a region, so thin strips around lone strokes do not spike). The
        factorisation is cached per handle set and each request starts from the previous
        pose of that set: a few iterations per drag step, more with ``final`` (the
        handle released).
        """
        t0 = time.perf_counter()
        h = np.asarray(handles, dtype=np.float64).reshape(-1, 4)
        if len(h) == 0:
            raise RequestError("handles: at least one handle is needed")
        if len(h) > 32:
            raise RequestError(f"handles: at most 32 handles, got {len(h)}")
        for x, y in h[:, :2]:
            self.check_point(float(x), float(y))
        if not np.all(np.isfinite(h)):
            raise RequestError("handles: contain NaN or infinite coordinates")
        mesh = self.mesh(step, alpha)
        key = (step, alpha, tuple(np.round(h[:, :2], 12).ravel().tolist()))

        def make() -> dict[str, Any]:
            from scipy.spatial import cKDTree

            tree = cKDTree(mesh.vertices)
            near = tree.query(h[:, :2])[1]
            balls = tree.query_ball_point(h[:, :2], 3.0 * step)
            owner: dict[int, int] = {}
            for k, (i, b) in enumerate(zip(near, balls)):
                for v in [int(i), *map(int, b)]:
                    owner.setdefault(v, k)  # overlapping regions: the first handle wins
            verts = np.fromiter(owner.keys(), dtype=np.int64)
            which = np.fromiter(owner.values(), dtype=np.int64)
            t1 = time.perf_counter()
            data = arap_precompute(mesh, verts)
            return {
                "data": data,
                "which": which,
                "x": None,
                "lock": threading.Lock(),
                "precompute": time.perf_counter() - t1,
            }

        state = self._arap.get(key, make)
        first = state["x"] is None
        with state["lock"]:
            if not self.is_current("arap", seq, client):
                raise RequestError("superseded by a newer drag step", status=409)
            data = state["data"]
            shift = (h[:, 2:] - h[:, :2])[state["which"]]
            targets = data.rest[data.constrained] + shift
            initial = "harmonic" if state["x"] is None else state["x"]
            if state["x"] is None:
                iters = ARAP_FIRST_ITERATIONS
            else:
                iters = ARAP_FINAL_ITERATIONS if final else ARAP_ITERATIONS
            x, energies = arap_solve(data, targets, iters, initial=initial, return_energies=True)
            state["x"] = x
        strokes = [x[np.asarray(ids)] for ids in mesh.stroke_vertices]
        contours = []
        for lp in mesh.boundary_loops:
            p = mesh.vertices[lp]
            q = p - p[0]
            sa = 0.5 * float(np.sum(q[:-1, 0] * q[1:, 1] - q[1:, 0] * q[:-1, 1]))
            contours.append({"kind": "exterior" if sa > 0 else "interior", "points": packed(x[lp])})
        return {
            "sketch": self.index,
            "strokes": packed_ragged(strokes),
            "contours": contours,
            "energy": float(energies[-1]),
            "iterations": len(energies) - 1,
            "first": first,
            "constrained": len(state["which"]),
            "seconds": time.perf_counter() - t0,
        }

    def warm(self, step: float, alpha: float, t: float | None) -> None:
        """Build the mesh, its Laplacian and the heat factorisation for time ``t`` ahead of
        a click (run in a background thread after the page settles on an alpha)."""
        try:
            domain = self.domain(step, alpha, "shape")
            if t is not None and math.isfinite(t) and t > 0:
                dt = t / HEAT_STEPS
                self._solvers.get(("shape", step, alpha, dt), lambda: HeatSolver(domain, dt))
        except Exception:  # a failure here shows up again, with its message, on a click
            pass

    def download(self, step: float, alpha: float, fmt: str) -> tuple[bytes, str, str]:
        """``(body, content type, file name)`` of the shape (``svg``, ``json``,
        ``geojson``) or its mesh (``obj``, ``ply``)."""
        import tempfile

        stem = f"{self.path.stem}_alpha{alpha:.4g}"
        if fmt in ("svg", "json", "geojson"):
            shape = self.shape(step, alpha)
            if fmt == "svg":
                return shape.to_svg(gaps=True).encode(), "image/svg+xml", f"{stem}.svg"
            if fmt == "json":
                return shape.to_json().encode(), "application/json", f"{stem}.json"
            return shape.to_geojson().encode(), "application/geo+json", f"{stem}.geojson"
        if fmt in ("obj", "ply"):
            mesh = self.mesh(step, alpha)
            with tempfile.TemporaryDirectory() as d:
                out = Path(d) / f"mesh.{fmt}"
                mesh.save(out)
                return out.read_bytes(), "text/plain", f"{stem}_mesh.{fmt}"
        raise RequestError(f"format: expected one of svg, json, geojson, obj, ply, got {fmt!r}")


def fmap_doc(
    a: SketchSession,
    b: SketchSession,
    step_a: float,
    alpha_a: float,
    step_b: float,
    alpha_b: float,
    search: bool = False,
) -> dict[str, Any]:
    """The functional-map correspondence between two sketches, as colours per stroke
    sample: the samples of sketch A coloured by position (hue from x, value from y, as the
    paper's Fig. 19), those of sketch B with the colour of their corresponding sample of A.

    At the given alphas (:func:`fmap_sketches` with that one alpha pair), or, with
    ``search``, at the pair chosen by the paper's line search (factors 1 to 2 of each
    sketch's automatic alpha, least relative commutativity energy among the maps that
    are not degenerate); ``alpha`` in the answer is the pair used, ``energy`` the relative
    energy of that pair (what the search ranks by), ``eq1_energy`` its Eq. 1 energy,
    ``hit_share`` the share of B's samples its correspondence hits. Both sketches use
    ``a``'s preprocessing."""
    from ..fmaps import correspondence_colors, fmap_sketches

    t0 = time.perf_counter()
    steps = (step_a, step_b)
    alphas = None if search else [(alpha_a, alpha_b)]
    r = fmap_sketches(a.sketch, b.sketch, alphas=alphas, sketch_step=steps, preprocess=a.preprocess)
    c1 = correspondence_colors(r.points1)
    c2 = c1[r.correspondence21]
    best = r.best_index
    return {
        "alpha": [float(r.alpha[0]), float(r.alpha[1])],
        "energy": float(r.relative_energy[best]),
        "eq1_energy": float(r.energy[best]),
        "hit_share": float(r.quality.get("hit_share", float("nan"))),
        "strokes": [
            packed_ragged(np.split(r.points1, r.stroke_offsets1[1:-1])),
            packed_ragged(np.split(r.points2, r.stroke_offsets2[1:-1])),
        ],
        "colors": [packed(np.round(c * 255), "u8") for c in (c1, c2)],
        "seconds": time.perf_counter() - t0,
    }
