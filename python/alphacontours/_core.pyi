"""Type stub of the compiled module ``alphacontours._core`` (Rust, PyO3).

Private: use the public API in :mod:`alphacontours`. Arrays going in are read in place
(zero-copy) and must be ``(n, 2)`` float64 numpy arrays (any strides); arrays coming out are
new float64 arrays owned by numpy. Errors: ``SketchError`` for bad input, ``AlphaContoursError``
(``.stage`` set) for stage failures and for Rust panics ("internal error in stage ...").
"""

from os import PathLike
from typing import Any, Literal, TypedDict

import numpy as np
import numpy.typing as npt

from .options import ShapeOptions

__version__: str
#: The pipeline stages in the order they run (the keys of ``timings`` and ``.stage`` of errors).
STAGES: tuple[str, ...]
#: The core's relative tolerances by name (``snap``, ``intersection_merge``, ``on_stroke``,
#: ``validation``, ``validation_ulps``, ``mesh_merge``, ``mesh_ulps``); see docs/architecture.md.
TOLERANCES: dict[str, float]

def mesh_tolerance(diag: float, scale: float, merge_tol: float = 1e-12) -> float:
    """The mesher's point-merging tolerance (sketch units): ``merge_tol * diag``, at least
    1e3 units in the last place of ``scale`` (the largest coordinate magnitude)."""

_Points = npt.NDArray[np.float64]  # shape (n, 2)
_StrokeLists = tuple[list[_Points], list[bool], list[int]]

class ShapeDict(TypedDict):
    alpha: float
    step: float
    strokes: list[_Points]
    contours: list[tuple[Literal["exterior", "interior"], _Points]]
    gap_segments: npt.NDArray[np.float64]  # shape (m, 2, 2)
    area: float
    timings: dict[str, float]  # seconds per stage, "total" last
    warnings: list[str]
    work: dict[str, float]  # "alpha_used" (float) and the gap stage's counts (int)

def read_sketch(path: str | PathLike[str]) -> _StrokeLists:
    """Read ``.svg``, ``.scap``, ``.m`` or ``_curves.m``: (strokes, closed, clusters)."""

def read_svg_str(text: str, file: str = "") -> _StrokeLists:
    """Parse SVG text; ``file`` names the source in error messages."""

def read_scap_str(text: str, file: str = "") -> _StrokeLists:
    """Parse ``.scap`` text; ``file`` names the source in error messages."""

def preprocess(
    strokes: list[_Points],
    closed: list[bool] | None = None,
    clusters: list[int] | None = None,
    *,
    step: float | None = None,
    options: ShapeOptions | None = None,
) -> tuple[list[_Points], float, list[str]]:
    """(curves, absolute step, warnings) with ``options.preprocess`` (default: the paper
    preset) and the absolute ``step`` when given; closed curves repeat their first point."""

def shape_options_preset(name: Literal["paper", "original"]) -> dict[str, dict[str, Any]]:
    """The options of a preset as nested dicts (``ShapeOptions.from_dict``)."""

def automatic_alpha(curves: list[_Points]) -> float:
    """The original code's automatic alpha of preprocessed curves."""

def alpha_contours(
    strokes: list[_Points],
    closed: list[bool] | None = None,
    clusters: list[int] | None = None,
    *,
    alpha: float | None = None,
    step: float | None = None,
    options: ShapeOptions | None = None,
    preprocess: bool = True,
) -> ShapeDict:
    """The whole pipeline. ``alpha=None``: automatic; ``step``: absolute step or None (the
    options'); ``options``: default the paper preset; ``preprocess=False``: the strokes
    are preprocessed curves."""

def contains_points(
    contours: list[_Points], points: _Points, tol: float, exterior: list[bool] | None = None
) -> npt.NDArray[np.bool_]:
    """Even-odd containment; points within ``tol`` of a contour count as inside."""

class ValidationDict(TypedDict):
    valid: bool
    summary: str
    intersecting_edges: list[tuple[int, int, int, int]]  # (contour, edge, contour, edge)
    outside_samples: list[tuple[int, int]]  # (stroke, sample)
    bad_contours: list[int]

def validate_shape(
    contours: list[_Points], exterior: list[bool], strokes: list[_Points], tol: float
) -> ValidationDict:
    """The core's checks of a shape's invariants."""

def max_threads() -> int:
    """The most threads the core uses: ``ALPHACONTOURS_THREADS`` if it is a positive integer
    (read once per process), else the machine's available parallelism."""

def _helper_threads_started() -> int:
    """Helper threads the core has started in this process (0 with
    ``ALPHACONTOURS_THREADS=1``); for tests."""

def _load_numpy_api() -> int:
    """Fetch numpy's C API now (the command line does it while Ctrl-C is still quiet);
    returns 0."""

def layer_potentials(
    nodes: _Points,
    end: npt.NDArray[np.int64],
    targets: _Points,
    self_targets: bool = False,
    threads: int = 1,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Exact single- and double-layer integrals of unit densities over the straight
    elements ``nodes[j] -> nodes[end[j]]`` at ``targets``: ``(V, K)``, each a flat array of
    ``m * n`` entries in column-major order (``.reshape(m, n, order="F")``).
    ``self_targets``: targets are the element midpoints, ``K[i, i] = 0``."""

def triangulate_shape(
    contours: list[_Points],
    strokes: list[_Points],
    merge_tol: float = 1e-12,
    conforming: bool = True,
    max_conforming_rounds: int = 12,
    min_angle: float | None = None,
    max_area: float | None = None,
    min_area: float | None = None,
    max_vertices: int | None = None,
) -> dict[str, Any]:
    """The mesh of a shape (``rust/src/mesh``): ``vertices`` (V, 2), ``triangles`` (F, 3)
    int64 counter-clockwise, ``sample_vertex`` (int64, -1 outside the shape), ``loops`` and
    ``loop_offsets`` (the boundary loops concatenated), ``info``."""

def intrinsic_laplacian(
    vertices: _Points, triangles: npt.NDArray[np.int64], mollify_factor: float
) -> dict[str, Any]:
    """The intrinsic Delaunay Laplacian with intrinsic mollification (``rust/src/operators``,
    robust_laplacian's tufted Laplacian): ``indptr``, ``indices`` (int32, or int64 when
    needed), ``data`` of ``L`` in CSR form (symmetric, diagonal = minus the off-diagonal row
    sum), ``mass`` (V,) the lumped mass (sketch units squared), ``flips``, ``mollify_eps``
    (sketch units), ``cover_edges``; or only ``unsupported`` (the reason) for a mesh the core
    does not handle. ``SketchError`` for out-of-range indices, non-finite coordinates or a
    negative ``mollify_factor``."""

def shape_pslg(contours: list[_Points], strokes: list[_Points], tol: float) -> dict[str, Any]:
    """The cleaned planar straight-line graph at ``tol`` (sketch units): ``points``,
    ``segments`` (E, 2) int64, ``sample_vertex``, ``info``."""

def _panic_for_tests(message: str, helper: bool = False, in_stage: str | None = None) -> None:
    """Panic inside a guarded call (raises AlphaContoursError)."""

class LdlFactor:
    """A sparse ``L D L^T`` factor (``rust/src/sparse.rs``): ``L`` unit lower triangular in
    CSC form (``indptr``, ``indices``: int64; ``data``: float64; entries on or above the
    diagonal are ignored), ``D = diag(d)``. Checked once here (``SketchError``)."""

    def __init__(
        self,
        indptr: npt.NDArray[np.int64],
        indices: npt.NDArray[np.int64],
        data: npt.NDArray[np.float64],
        d: npt.NDArray[np.float64],
    ) -> None: ...
    @staticmethod
    def factorize(
        indptr: npt.NDArray[np.int64],
        indices: npt.NDArray[np.int64],
        data: npt.NDArray[np.float64],
        perm: npt.NDArray[np.int64],
    ) -> LdlFactor:
        """``A[perm][:, perm] = L D L^T`` of a symmetric positive definite ``A`` in CSC form
        (both triangles stored; ``perm[new] = old``). ``SketchError`` for inconsistent
        arrays or a pivot that is not positive."""
    @property
    def nnz(self) -> int:
        """Stored entries of ``L``."""
    @property
    def n(self) -> int:
        """The order."""
    def solve(self, b: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """``(L D L^T)^-1 b`` for an ``(n, m)`` float64 array (a new C-ordered array; the
        columns are solved together, on several threads for large blocks, each column's
        result independent of the block)."""

def minimum_degree_order(
    indptr: npt.NDArray[np.int64], indices: npt.NDArray[np.int64], n: int
) -> npt.NDArray[np.int64]:
    """SuperLU's ``MMD_AT_PLUS_A`` order of the ``n x n`` CSC pattern ``(indptr, indices)``
    (``rust/src/sparse/order.rs``: Liu's multiple minimum degree on ``A^T + A``, ported
    from SuperLU): ``order[k]`` is the row and column eliminated ``k``-th, equal to
    ``numpy.argsort(spilu(A, permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode":
    True}).perm_c)`` for a canonical pattern (sorted indices, no duplicates).
    ``SketchError`` for an inconsistent pattern."""
