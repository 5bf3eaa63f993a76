"""Heat flow from a point source on a sketch (paper Sec. 7, Fig. 20).

The heat equation ``du/dt = Delta u`` with the natural (Neumann, insulated) boundary
condition, discretised in space by a Laplacian ``L`` and mass matrix ``M`` (the
triangulated sketch shape's cotangent Laplacian by default, or any baseline of
:mod:`alphacontours.baselines`) and in time by implicit (backward) Euler:

    (M + dt L) u_{k+1} = M u_k,        k = 0 .. steps - 1,   dt = t / steps.

The initial condition is a unit point source at one node ``s``: its load vector is
``e_s`` (``M u_0 = e_s``, so ``u_0 = e_s / M_ss`` with a lumped mass). ``M + dt L`` is
factorised once and every step is one pair of triangular solves ("factor once, solve many
times").

Properties (exact, up to round-off): total heat ``1 @ M @ u_k = 1`` at every step
(``1 @ L = 0``); with a lumped mass and an M-matrix ``L`` (non-negative weights: a
Delaunay mesh without obtuse boundary angles, the graph Laplacians) ``M + dt L`` is an
M-matrix, so ``u_k > 0`` on the source's connected component and ``u_k = 0`` elsewhere;
as ``t -> inf``, ``u`` tends to ``1 / area`` of the source's component.

Units: ``t`` in sketch units squared (a point source spreads over a distance of about
``sqrt(4 t)``); ``u`` in 1 / sketch units squared.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from ._linalg import factorise_spd as _factorise
from .baselines import LaplacianDomain, as_domain
from .errors import SketchError

__all__ = ["HeatResult", "HeatSolver", "heat", "heat_figure", "resolve_vertex"]


def resolve_vertex(domain: LaplacianDomain, source: Any, what: str = "source") -> int:
    """A node index from a vertex index (an integer) or a point ``(x, y)`` (snapped to
    the nearest node)."""
    if isinstance(source, (int, np.integer)):
        i = int(source)
        if not 0 <= i < domain.n_vertices:
            raise SketchError(f"{what}: vertex index {i} out of range [0, {domain.n_vertices})")
        return i
    p = np.asarray(source, dtype=np.float64)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise SketchError(
            f"{what}: expected a vertex index or a finite point (x, y), got {source!r}"
        )
    return int(domain.nearest_vertex(p)[0])


class HeatSolver:
    """Implicit Euler steps of the heat equation with a fixed time step.

    ``M + dt L`` is factorised once at construction; :meth:`step` and :meth:`run` only do
    triangular solves. Nodes without mass (samples in no triangle of an alpha shape) get
    unit mass: their Laplacian row is zero, so they keep their value.

    Parameters
    ----------
    domain : LaplacianDomain, SketchMesh or SketchShape
    dt : float
        Time step, sketch units squared.
    mass : {"lumped", "full"}
        Used when ``domain`` is a mesh or a shape.
    """

    def __init__(self, domain: Any, dt: float, *, mass: str = "lumped") -> None:
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0):
            raise SketchError(f"dt: expected a positive time step, got {dt!r}")
        self.domain = as_domain(domain, mass=mass)
        self.dt = dt
        M = sp.csr_matrix(self.domain.M)
        m = np.asarray(M.sum(axis=1)).ravel()
        self.inactive = m <= 0
        if self.inactive.any():
            M = (M + sp.diags(self.inactive.astype(np.float64))).tocsr()
            m = np.asarray(M.sum(axis=1)).ravel()
        self.M = M
        self.lumped_mass = m
        t0 = time.perf_counter()
        self._solve = _factorise(M + dt * self.domain.L)
        self.factor_seconds = time.perf_counter() - t0

    def step(self, u: np.ndarray, *, load: np.ndarray | None = None) -> np.ndarray:
        """One step from ``u`` (or from the load vector ``M u`` when given)."""
        rhs = self.M @ u if load is None else load
        return self._solve(np.asarray(rhs, dtype=np.float64))

    def point_source(self, vertex: int) -> tuple[np.ndarray, np.ndarray]:
        """``(u0, load0)`` of a unit point source: load ``e_s``, ``u0 = e_s / m_s`` (exact
        for a lumped mass; the first step uses the load, so it is exact for both)."""
        load = np.zeros(self.domain.n_vertices)
        load[vertex] = 1.0
        return load / self.lumped_mass, load

    def run(
        self, u0: np.ndarray, steps: int, *, load0: np.ndarray | None = None, keep: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """``steps`` steps from ``u0``; returns the last state and, with ``keep``, all
        states ``(steps + 1, V)``."""
        u = np.asarray(u0, dtype=np.float64)
        hist = [u] if keep else None
        for k in range(steps):
            u = self.step(u, load=load0 if k == 0 else None)
            if hist is not None:
                hist.append(u)
        return u, (np.stack(hist) if hist is not None else None)


@dataclass
class HeatResult:
    """Result of :func:`heat`.

    Attributes
    ----------
    u : (V,) float64 array
        Temperature at every node (mesh vertex) at time ``t``, 1 / sketch units squared.
    strokes : list of (n_i,) float64 arrays
        Temperature at every stroke sample (``u`` at ``domain.stroke_vertices``).
    source_vertex : int
        The node of the point source.
    t, dt : float
        Final time and time step, sketch units squared.
    steps : int
    domain : LaplacianDomain
        The discretisation (``domain.info["mesh"]`` is the :class:`SketchMesh` when it
        was built from a shape).
    history : (steps + 1, V) float64 array or None
        Every state, with ``keep_history=True`` (``history[0]`` is the point source).
    seconds : dict of str to float
        ``"factor"`` and ``"steps"``.
    """

    u: np.ndarray
    strokes: list[np.ndarray]
    source_vertex: int
    t: float
    dt: float
    steps: int
    domain: LaplacianDomain
    history: np.ndarray | None = None
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def total_heat(self) -> float:
        """``1 @ M @ u`` (1 for a unit source, at every time)."""
        m = np.asarray(self.domain.M.sum(axis=0)).ravel()
        return float(np.where(m > 0, m, 1.0) @ self.u)  # massless nodes: unit mass

    @property
    def mesh(self) -> Any:
        """The mesh the domain was built from, if any."""
        return self.domain.info.get("mesh")


def heat(
    shape_or_mesh: Any,
    source: Any,
    t: float,
    steps: int = 50,
    *,
    mass: str = "lumped",
    keep_history: bool = False,
    mesh_kw: dict | None = None,
) -> HeatResult:
    """Heat flow from a point source, implicit Euler (paper Fig. 20).

    Parameters
    ----------
    shape_or_mesh : SketchShape, SketchMesh or LaplacianDomain
        A shape is triangulated (``mesh_kw`` are the options of
        :func:`~alphacontours.mesh.triangulate_shape`); any baseline of
        :mod:`alphacontours.baselines` works too.
    source : int or (x, y)
        A node index, or a point snapped to the nearest node (mesh vertex).
    t : float
        Final time, sketch units squared (heat spreads over about ``sqrt(4 t)``).
    steps : int, default 50
        Number of implicit Euler steps, ``dt = t / steps``.
    mass : {"lumped", "full"}
        Mass matrix (for a mesh or shape). Only the lumped one gives a guaranteed
        positive solution.
    keep_history : bool
        Keep every state in ``result.history``.

    Returns
    -------
    HeatResult
        ``u`` per node, ``strokes`` per stroke sample, the source node, the domain.
    """
    t = float(t)
    if not (math.isfinite(t) and t > 0):
        raise SketchError(f"t: expected a positive time, got {t!r}")
    if not isinstance(steps, (int, np.integer)) or steps < 1:
        raise SketchError(f"steps: expected a positive integer, got {steps!r}")
    domain = as_domain(shape_or_mesh, mass=mass, mesh_kw=mesh_kw)
    s = resolve_vertex(domain, source)
    solver = HeatSolver(domain, t / steps)
    u0, load0 = solver.point_source(s)
    t0 = time.perf_counter()
    u, hist = solver.run(u0, int(steps), load0=load0, keep=keep_history)
    return HeatResult(
        u=u,
        strokes=domain.restrict_to_strokes(u),
        source_vertex=s,
        t=t,
        dt=t / steps,
        steps=int(steps),
        domain=domain,
        history=hist,
        seconds={"factor": solver.factor_seconds, "steps": time.perf_counter() - t0},
    )


# --------------------------------------------------------------------------------------
# Pictures
# --------------------------------------------------------------------------------------


def draw_domain_function(
    domain: LaplacianDomain,
    f: np.ndarray,
    ax: Any,
    *,
    cmap: str = "inferno",
    norm: Any = None,
    alpha: float = 1.0,
) -> Any:
    """Draw a node function on a domain's own support: ``tripcolor`` on a mesh or an
    alpha shape, the pixels of a raster, dots for a point cloud. Returns the artist."""
    from matplotlib.tri import Triangulation

    v = domain.vertices
    f = np.asarray(f, dtype=np.float64)
    if domain.kind == "raster":
        x0, y0, h, nx, ny = domain.info["grid"]
        img = np.full((ny, nx), np.nan)
        pix = domain.info["pixels"]
        img[pix[:, 1], pix[:, 0]] = f
        return ax.imshow(
            img,
            origin="lower",
            extent=(x0, x0 + nx * h, y0, y0 + ny * h),
            cmap=cmap,
            norm=norm,
            interpolation="nearest",
            alpha=alpha,
        )
    if domain.triangles is not None and len(domain.triangles):
        tri = Triangulation(v[:, 0], v[:, 1], domain.triangles)
        return ax.tripcolor(tri, f, cmap=cmap, norm=norm, shading="gouraud", alpha=alpha)
    return ax.scatter(v[:, 0], v[:, 1], c=f, s=2, cmap=cmap, norm=norm, alpha=alpha, lw=0)


def heat_figure(
    result: HeatResult,
    *,
    strokes: list[np.ndarray] | None = None,
    log: bool = True,
    decades: float = 4.0,
    title: str | None = None,
    invert_y: bool = True,
    width: float = 6.0,
    cmap: str = "plasma",
    linewidth: float = 1.5,
) -> Any:
    """A picture of a heat flow: the temperature on the domain (faint) and on the strokes
    (thick), the source marked by a cyan star; values below the colour range are grey.

    Parameters
    ----------
    result : HeatResult
    strokes : list of (n_i, 2) arrays
        The stroke samples (``shape.strokes``); default: read off the domain nodes.
    log : bool
        Logarithmic colour scale over ``decades`` decades below the maximum (heat from a
        point source spans many orders of magnitude); linear otherwise.
    invert_y : bool
        y down, as SVG sketches are drawn.

    Returns
    -------
    matplotlib.figure.Figure (save with ``fig.savefig(path, dpi=...)``)
    """
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.colors import LogNorm, Normalize
    from matplotlib.figure import Figure

    dom = result.domain
    u = result.u
    top = float(np.max(u)) if u.size and np.max(u) > 0 else 1.0
    bottom = top * 10.0 ** (-decades) if log else 0.0
    norm = LogNorm(vmin=bottom, vmax=top) if log else Normalize(0.0, top)
    floor = 0.5 * bottom if log else -1.0  # below the colour range: drawn grey
    base = colormaps[cmap]
    v = dom.vertices
    lo, hi = v.min(axis=0), v.max(axis=0)
    aspect = float((hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-300))
    fig = Figure(figsize=(width, max(2.0, width * min(aspect, 2.0)) + 0.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    shown = np.where(u > bottom, u, floor) if log else u
    draw_domain_function(
        dom, shown, ax, cmap=base.with_extremes(under="0.9"), norm=norm, alpha=0.45
    )
    if strokes is None:
        strokes = [v[np.asarray(ids)] for ids in dom.stroke_vertices]
    segs, vals = [], []
    for s, f in zip(strokes, result.strokes):
        s = np.asarray(s)
        f = np.asarray(f, dtype=np.float64)
        if len(s) < 2:
            continue
        segs.append(np.stack([s[:-1], s[1:]], axis=1))
        vals.append(0.5 * (f[:-1] + f[1:]))
    if segs:
        val = np.concatenate(vals)
        if log:
            val = np.where(val > bottom, val, floor)
        lc = LineCollection(
            list(np.concatenate(segs)),
            cmap=base.with_extremes(under="0.55"),
            norm=norm,
            linewidths=linewidth,
            capstyle="round",
        )
        lc.set_array(val)
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, shrink=0.7, label="temperature", extend="min" if log else None)
    sp_ = v[result.source_vertex]
    ax.plot([sp_[0]], [sp_[1]], marker="*", color="cyan", ms=12, mec="k", mew=0.6)
    ax.set_aspect("equal")
    ax.autoscale_view()
    if invert_y:
        ax.invert_yaxis()
    ax.set_axis_off()
    ax.set_title(
        title or f"heat, t = {result.t:.4g} ({result.steps} implicit steps, {dom.kind})",
        fontsize=9,
    )
    return fig
