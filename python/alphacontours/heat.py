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
from .domain import LaplacianDomain, as_domain, snap_points
from .errors import SketchError

__all__ = ["HeatResult", "HeatSolver", "heat", "heat_figure", "resolve_vertex"]


def resolve_vertex(domain: LaplacianDomain, source: Any, what: str = "source") -> int:
    """A node index from a vertex index (an integer) or a point ``(x, y)`` snapped to the
    nearest node (:func:`~alphacontours.domain.snap_points`: an error outside the
    sketch's bounding box, a :class:`~alphacontours.domain.SnapWarning` when moved
    farther than alpha)."""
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
    return int(snap_points(domain, p, what)[0][0])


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
        A node index, or a point snapped to the nearest node (mesh vertex); a point
        outside the sketch's bounding box is a :class:`SketchError`, one moved farther
        than alpha gives a :class:`~alphacontours.domain.SnapWarning`.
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
# Pictures (in alphacontours.fields_plot; these names stay for existing callers)
# --------------------------------------------------------------------------------------


def draw_domain_function(domain: LaplacianDomain, f: np.ndarray, ax: Any, **kw: Any) -> Any:
    """See :func:`alphacontours.fields_plot.draw_domain_function`."""
    from .fields_plot import draw_domain_function as draw

    return draw(domain, f, ax, **kw)


def heat_figure(result: HeatResult, **kw: Any) -> Any:
    """See :func:`alphacontours.fields_plot.heat_figure`."""
    from .fields_plot import heat_figure as figure

    return figure(result, **kw)
