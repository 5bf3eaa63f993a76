"""Functional maps between two sketches (paper Sec. 7, Figs. 1 and 19).

Pipeline of :func:`fmap_sketches`
---------------------------------
1. For every alpha of a line search (default: ``n_alphas`` factors in ``[1, 2]`` of each
   sketch's automatic alpha, the paper's interval ``[alpha', 2 alpha']``), both sketch
   shapes are computed, triangulated and given a Laplacian eigenbasis
   (:func:`spectral_basis`: ``L phi = lambda M phi`` with the lumped mass, each shape
   rescaled to unit area so that spectra of different shapes are comparable).
2. A functional map ``C12`` (``k x k``, maps coefficients of a function on shape 1 to the
   coefficients of its transfer on shape 2) is found without descriptors by
   :func:`functional_map`: candidate initial maps ``diag(s)`` on the first ``k0``
   eigenfunctions (sign patterns ``s``; a sign is fixed when the mass-weighted value
   distributions of the two eigenfunctions clearly prefer it, :func:`sign_candidates`)
   are refined by ZoomOut (Melzi et al. 2019, :func:`zoomout`; by default in both
   directions with the bijectivity coupling of Ren et al. 2021, the method the paper
   uses) up to ``k_screen``; the best ``n_keep`` by the Laplacian-commutativity energy go
   on to ``k``, and the best final map is kept.
3. The energy of the paper's Eq. 1, ``E = ||C12 L1 - L2 C12||_F^2`` (``L_i`` the diagonal
   matrices of the unit-area eigenvalues), is recorded per alpha; the alpha with the
   smallest energy wins.
4. For that alpha, the pointwise correspondence between the stroke samples of the two
   sketches is read off the spectral embedding (:func:`pointwise_map`, nearest
   neighbours with :class:`scipy.spatial.cKDTree`).

ZoomOut works on a farthest-point subsample of each mesh (``n_samples`` = 600 vertices)
with quadrature weights (the lumped mass of the vertices nearest to each sample; the
functional maps are weighted least-squares fits, :func:`fmap_from_pointwise`), so that
its cost does not depend on the mesh size; the final stroke correspondence uses all
samples. Defaults: ``k = 20``, ``k0 = 4``, 5 alphas.

Limitations: the commutativity energy is blind to the sign of each eigenfunction (every
``diag(s)`` has the same energy), hence the sign criterion; and on pairs of different
drawings the alpha of smallest energy is not always the one whose map looks best (it
scales with the eigenvalues, which usually grow with alpha, so small alphas are favoured).

Conventions
-----------
``C12`` maps functions on 1 to functions on 2: ``Phi2 @ C12 ~ Pi21 @ Phi1`` where
``Pi21`` is the pointwise map from the vertices of 2 to those of 1 (``f2 = f1[T21]``).
Hence ``T21`` (a vertex of 1 for each vertex of 2) is the nearest neighbour of
``Phi2[j] @ C12`` among the rows of ``Phi1`` (with the bijectivity term: of
``[Phi2[j] @ C12, Phi2[j]]`` among the rows of ``[Phi1, Phi1 @ C21]``), and ``T12``
symmetrically with ``C21``.

"Stroke samples" are the preprocessed samples of the shapes (``shape.strokes``, flattened
in stroke order: :attr:`FmapResult.points1` / ``points2``), which are mesh vertices.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import cKDTree

from ._typing import PathLike
from .errors import AlphaContoursError, SketchError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .mesh import SketchMesh
    from .sketch import Sketch

__all__ = [
    "FmapResult",
    "FunctionalMap",
    "SpectralBasis",
    "commutativity_energy",
    "correspondence_colors",
    "correspondence_figure",
    "fmap_from_pointwise",
    "fmap_sketches",
    "functional_map",
    "pointwise_map",
    "save_correspondence",
    "sign_candidates",
    "spectral_basis",
    "zoomout",
]

#: Default number of eigenfunctions of the final map.
DEFAULT_K = 20
#: Default number of alphas of the line search over [alpha', 2 alpha'].
DEFAULT_N_ALPHAS = 5


# --------------------------------------------------------------------------------------
# Spectral bases
# --------------------------------------------------------------------------------------


@dataclass
class SpectralBasis:
    """Laplacian eigenbasis of a mesh, rescaled to unit area.

    Attributes
    ----------
    mesh : SketchMesh
    evals : (k,) float64
        Eigenvalues of ``L phi = lambda M phi`` (lumped mass) times the mesh area (so they
        are those of the shape scaled to unit area; dimensionless), clamped at 0.
    evecs : (V, k) float64
        Eigenvectors times ``sqrt(area)``: orthonormal for the unit-area mass ``mass``.
    mass : (V,) float64
        Lumped mass divided by the area (sums to 1).
    area : float
        Mesh area in sketch units squared.
    """

    mesh: Any
    evals: np.ndarray
    evecs: np.ndarray
    mass: np.ndarray
    area: float

    @property
    def k(self) -> int:
        """Number of eigenpairs."""
        return len(self.evals)


def spectral_basis(mesh: SketchMesh, k: int = DEFAULT_K) -> SpectralBasis:
    """The ``k`` smallest Neumann eigenpairs of ``mesh`` (lumped mass), at unit area.

    Uses :func:`alphacontours.eigenpairs`; eigenvalues below zero (round-off on tiny
    components) are clamped at 0.
    """
    from .operators import eigenpairs, laplacian

    n = len(mesh.vertices)
    k_eff = int(min(k, n))
    if k_eff < 1:
        raise SketchError("spectral_basis: the mesh has no vertices")
    evals, evecs = eigenpairs(mesh, k_eff)
    area = float(mesh.area)
    if not (math.isfinite(area) and area > 0):
        raise AlphaContoursError(f"mesh area is {area}", stage="fmap")
    # the mass the eigenvectors are orthonormal in (the default Laplacian's, intrinsic)
    mass = np.asarray(laplacian(mesh)[1].diagonal(), dtype=np.float64)
    area = float(mass.sum())
    mass = mass / area
    return SpectralBasis(
        mesh=mesh,
        evals=np.maximum(np.asarray(evals, dtype=np.float64), 0.0) * area,
        evecs=np.asarray(evecs, dtype=np.float64) * math.sqrt(area),
        mass=mass,
        area=area,
    )


# --------------------------------------------------------------------------------------
# Maps
# --------------------------------------------------------------------------------------


def commutativity_energy(C12: np.ndarray, evals1: np.ndarray, evals2: np.ndarray) -> float:
    """The paper's Eq. 1: ``||C12 diag(evals1) - diag(evals2) C12||_F^2``.

    ``C12`` is ``(k2, k1)``; the first ``k1`` / ``k2`` eigenvalues are used.
    """
    C = np.asarray(C12, dtype=np.float64)
    k2, k1 = C.shape
    l1 = np.asarray(evals1, dtype=np.float64)[:k1]
    l2 = np.asarray(evals2, dtype=np.float64)[:k2]
    if len(l1) < k1 or len(l2) < k2:
        raise SketchError(
            f"commutativity_energy: C is {C.shape} but only {len(l2)} / {len(l1)} eigenvalues"
        )
    return float(np.sum((C * l1[None, :] - l2[:, None] * C) ** 2))


def pointwise_map(
    C12: np.ndarray,
    phi1: np.ndarray,
    phi2: np.ndarray,
    C21: np.ndarray | None = None,
) -> np.ndarray:
    """The pointwise map ``T21`` encoded by a functional map ``C12``.

    Parameters
    ----------
    C12 : (k2, k1) array
        Functional map from 1 to 2 (``Phi2 @ C12 ~ Phi1[T21]``).
    phi1 : (n1, >= k1) array
        Eigenvectors of shape 1 at the candidate target points (rows).
    phi2 : (n2, >= k2) array
        Eigenvectors of shape 2 at the query points (rows).
    C21 : (k1, k2) array, optional
        The map from 2 to 1. When given, the map is also asked to invert the pointwise
        map of ``C21`` (bijectivity, Ren et al. 2021): ``T21[j]`` minimises
        ``|Phi1[i] - Phi2[j] C12|^2 + |Phi1[i] C21 - Phi2[j]|^2``.

    Returns
    -------
    (n2,) int64
        For each row of ``phi2``, the index of the nearest row of ``phi1`` in the spectral
        embedding (:class:`scipy.spatial.cKDTree`). For the other direction (``T12``)
        pass ``(C21, phi2, phi1, C12)``, or ``(C12.T, phi2, phi1)`` for the adjoint.
    """
    C = np.asarray(C12, dtype=np.float64)
    k2, k1 = C.shape
    p1 = np.asarray(phi1, dtype=np.float64)
    p2 = np.asarray(phi2, dtype=np.float64)
    if p1.shape[1] < k1 or p2.shape[1] < k2:
        raise SketchError(
            f"pointwise_map: C12 is {C.shape}, the embeddings have {p2.shape[1]} / "
            f"{p1.shape[1]} columns"
        )
    target = p1[:, :k1]
    query = p2[:, :k2] @ C
    if C21 is not None:
        D = np.asarray(C21, dtype=np.float64)
        if D.shape != (k1, k2):
            raise SketchError(f"pointwise_map: C21 must be {(k1, k2)}, got {D.shape}")
        target = np.hstack([target, target @ D])
        query = np.hstack([query, p2[:, :k2]])
    _, idx = cKDTree(target).query(query)
    return np.asarray(idx, dtype=np.int64)


def fmap_from_pointwise(
    T21: np.ndarray,
    phi1: np.ndarray,
    phi2: np.ndarray,
    weights2: np.ndarray,
    k1: int,
    k2: int,
) -> np.ndarray:
    """The functional map ``C12`` (``k2 x k1``) of a pointwise map ``T21``.

    The weighted least-squares fit of ``Phi2 @ C12 ~ Phi1[T21]`` with the quadrature
    weights ``W2`` of the rows of ``phi2``: ``C12 = (Phi2^T W2 Phi2)^{-1} Phi2^T W2
    Phi1[T21]``. With every vertex and the mass as weights ``Phi2^T W2 Phi2 = I`` and this
    is the projection ``Phi2^T M2 Phi1[T21]``; on a subsample the normalisation makes the
    identity map give ``C = I`` exactly.
    """
    A = np.asarray(phi2)[:, :k2]
    B = np.asarray(phi1)[np.asarray(T21), :k1]
    WA = np.asarray(weights2)[:, None] * A
    G = A.T @ WA
    G[np.diag_indices_from(G)] += 1e-12 * max(float(np.trace(G)), 1e-300)
    return np.linalg.solve(G, WA.T @ B)


def _farthest_points(points: np.ndarray, n: int) -> np.ndarray:
    """``n`` indices of a farthest-point sampling of ``points`` (deterministic: it starts
    from the point farthest from the centroid)."""
    m = len(points)
    if n >= m:
        return np.arange(m)
    pts = np.asarray(points, dtype=np.float64)
    first = int(np.argmax(np.sum((pts - pts.mean(axis=0)) ** 2, axis=1)))
    chosen = np.empty(n, dtype=np.int64)
    chosen[0] = first
    d = np.sum((pts - pts[first]) ** 2, axis=1)
    for i in range(1, n):
        j = int(np.argmax(d))
        chosen[i] = j
        np.minimum(d, np.sum((pts - pts[j]) ** 2, axis=1), out=d)
    return chosen


@dataclass
class _Sampled:
    """A subsample of a basis with quadrature weights (ZoomOut's working set)."""

    idx: np.ndarray  # vertex indices
    phi: np.ndarray  # evecs[idx]
    weights: np.ndarray  # unit-area mass gathered at each sample


def _subsample(basis: SpectralBasis, n_samples: int | None) -> _Sampled:
    v = np.asarray(basis.mesh.vertices, dtype=np.float64)
    if n_samples is None or n_samples >= len(v):
        idx = np.arange(len(v))
        w = basis.mass.copy()
    else:
        idx = _farthest_points(v, int(n_samples))
        _, owner = cKDTree(v[idx]).query(v)
        w = np.bincount(owner, weights=basis.mass, minlength=len(idx))
    return _Sampled(idx=idx, phi=basis.evecs[idx], weights=w)


def zoomout(
    basis1: SpectralBasis,
    basis2: SpectralBasis,
    C0: np.ndarray,
    k: int,
    *,
    step: int = 1,
    n_samples: int | None = 600,
    bijective: bool = True,
    return_c21: bool = False,
    _samples: tuple[_Sampled, _Sampled] | None = None,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """ZoomOut refinement (Melzi et al. 2019) of an initial functional map.

    Alternates the pointwise map in the spectral embedding (nearest neighbours,
    :func:`pointwise_map`) and the functional map of that pointwise map
    (:func:`fmap_from_pointwise`), growing the basis by ``step`` each time, from the size
    of ``C0`` up to ``k``, then once more at ``k``.

    Parameters
    ----------
    basis1, basis2 : SpectralBasis
    C0 : (k0, k0) array
        Initial map from 1 to 2.
    k : int
        Final size (at most the number of eigenpairs of both bases).
    step : int
        Basis growth per iteration.
    n_samples : int or None
        Work on this many farthest-point samples of each mesh (None: every vertex).
    bijective : bool
        Refine both directions together (``C12`` from ``T21``, ``C21`` from ``T12``),
        each pointwise map also asked to invert the other one (the bijectivity term of
        Ren et al. 2021, which the paper uses); ``False``: plain one-directional ZoomOut
        (``C21`` is then the adjoint ``C12.T``).
    return_c21 : bool
        Also return ``C21``.

    Returns
    -------
    C12 : (k, k) float64
        The refined map from 1 to 2; ``(C12, C21)`` with ``return_c21``.
    """
    C = np.asarray(C0, dtype=np.float64)
    k = int(min(k, basis1.k, basis2.k))
    if C.ndim != 2 or C.shape[0] != C.shape[1]:
        raise SketchError(f"zoomout: C0 must be square, got shape {C.shape}")
    if C.shape[0] > k:
        raise SketchError(f"zoomout: C0 is {C.shape} but k = {k}")
    if step < 1:
        raise SketchError(f"zoomout: step must be >= 1, got {step}")
    s1, s2 = (
        _samples
        if _samples is not None
        else (
            _subsample(basis1, n_samples),
            _subsample(basis2, n_samples),
        )
    )
    D = C.T.copy()
    kc = C.shape[0]
    while True:
        kn = min(kc + step, k)
        if bijective:
            T21 = pointwise_map(C, s1.phi, s2.phi, D)
            T12 = pointwise_map(D, s2.phi, s1.phi, C)
            C, D = (
                fmap_from_pointwise(T21, s1.phi, s2.phi, s2.weights, kn, kn),
                fmap_from_pointwise(T12, s2.phi, s1.phi, s1.weights, kn, kn),
            )
        else:
            T21 = pointwise_map(C, s1.phi, s2.phi)
            C = fmap_from_pointwise(T21, s1.phi, s2.phi, s2.weights, kn, kn)
            D = C.T.copy()
        if kc >= k:
            return (C, D) if return_c21 else C
        kc = kn


def sign_candidates(
    basis1: SpectralBasis, basis2: SpectralBasis, k0: int = 4, ratio: float = 0.8
) -> list[np.ndarray]:
    """Candidate sign patterns ``s`` for the initial map ``diag(s)`` on ``k0`` functions.

    The cheap criterion: for each eigenfunction ``i >= 1`` the distribution of its values
    (weighted by the mass; an isometry invariant that sees the sign) is compared with
    that of ``+phi2_i`` and ``-phi2_i`` by the 1-Wasserstein distance. When one sign is
    clearly closer (distance below ``ratio`` times the other one) it is fixed, otherwise
    both are tried. The constant first function keeps its sign.

    Returns
    -------
    list of (k0,) arrays of +-1, at most ``2 ** (k0 - 1)``.
    """
    from scipy.stats import wasserstein_distance

    choices: list[tuple[float, ...]] = [(1.0,)]
    for i in range(1, k0):
        f1, f2 = basis1.evecs[:, i], basis2.evecs[:, i]
        dp = wasserstein_distance(f1, f2, basis1.mass, basis2.mass)
        dm = wasserstein_distance(f1, -f2, basis1.mass, basis2.mass)
        if dp < ratio * dm:
            choices.append((1.0,))
        elif dm < ratio * dp:
            choices.append((-1.0,))
        else:
            choices.append((1.0, -1.0))
    return [np.array(s) for s in itertools.product(*choices)]


@dataclass
class FunctionalMap:
    """Result of :func:`functional_map`.

    Attributes
    ----------
    C : (k, k) float64
        The map from shape 1 to shape 2 (``Phi2 @ C ~ Phi1[T21]``).
    C21 : (k, k) float64
        The map from shape 2 to shape 1 (refined together with ``C`` when bijective,
        else ``C.T``).
    energy : float
        Laplacian-commutativity energy of ``C`` (unit-area eigenvalues, Eq. 1).
    basis1, basis2 : SpectralBasis
    candidates : list of dict
        Each initial sign pattern: ``{"signs", "screen_energy", "energy"}`` (``energy``
        only for those refined up to ``k``).
    bijective : bool
    """

    C: np.ndarray
    C21: np.ndarray
    energy: float
    basis1: SpectralBasis
    basis2: SpectralBasis
    candidates: list[dict[str, Any]] = field(default_factory=list)
    bijective: bool = True

    @property
    def k(self) -> int:
        """Size of the map."""
        return int(self.C.shape[0])

    def pointwise21(
        self, idx1: np.ndarray | None = None, idx2: np.ndarray | None = None
    ) -> np.ndarray:
        """``T21``: for each vertex ``idx2[j]`` of mesh 2, a position in ``idx1`` (default:
        every vertex)."""
        p1 = self.basis1.evecs if idx1 is None else self.basis1.evecs[idx1]
        p2 = self.basis2.evecs if idx2 is None else self.basis2.evecs[idx2]
        return pointwise_map(self.C, p1, p2, self.C21 if self.bijective else None)

    def pointwise12(
        self, idx1: np.ndarray | None = None, idx2: np.ndarray | None = None
    ) -> np.ndarray:
        """``T12``: for each vertex ``idx1[i]`` of mesh 1, a position in ``idx2`` (default:
        every vertex)."""
        p1 = self.basis1.evecs if idx1 is None else self.basis1.evecs[idx1]
        p2 = self.basis2.evecs if idx2 is None else self.basis2.evecs[idx2]
        return pointwise_map(self.C21, p2, p1, self.C if self.bijective else None)


def _as_basis(obj: Any, k: int) -> SpectralBasis:
    if isinstance(obj, SpectralBasis):
        return obj
    return spectral_basis(obj, k)


def functional_map(
    mesh1: SketchMesh | SpectralBasis,
    mesh2: SketchMesh | SpectralBasis,
    k: int = DEFAULT_K,
    *,
    k0: int = 4,
    k_screen: int = 10,
    n_keep: int = 2,
    step: int = 1,
    n_samples: int | None = 600,
    bijective: bool = True,
    signs: str = "auto",
    sign_ratio: float = 0.8,
) -> FunctionalMap:
    """A functional map between two meshes without descriptors.

    Candidate initial maps are ``diag(s)`` on the first ``k0`` eigenfunctions, ``s`` a
    sign pattern (the constant first function keeps its sign): with ``signs="auto"``
    those allowed by :func:`sign_candidates` (a sign is fixed when the value
    distributions clearly say which), with ``signs="all"`` all ``2 ** (k0 - 1)``. Each
    is refined by :func:`zoomout` up to ``k_screen``; the ``n_keep`` with the smallest
    commutativity energy are refined on up to ``k``, and the one with the smallest final
    energy is returned. (The energy alone cannot pick signs: it is the same for every
    ``diag(s)``, and after refinement it often prefers a map that swaps the ends of the
    shape; hence the sign criterion.)

    Parameters
    ----------
    mesh1, mesh2 : SketchMesh or SpectralBasis
        Meshes (their bases are computed with ``k`` eigenpairs) or prebuilt bases.
    k : int
        Size of the final map (20).
    k0, k_screen, n_keep, step, n_samples, bijective
        See above and :func:`zoomout`.
    signs : {"auto", "all"}
    sign_ratio : float
        See :func:`sign_candidates`.
    """
    if signs not in ("auto", "all"):
        raise SketchError(f"signs must be 'auto' or 'all', got {signs!r}")
    b1, b2 = _as_basis(mesh1, k), _as_basis(mesh2, k)
    k = int(min(k, b1.k, b2.k))
    k0 = int(max(1, min(k0, k)))
    k_screen = int(max(k0, min(k_screen, k)))
    samples = (_subsample(b1, n_samples), _subsample(b2, n_samples))
    if signs == "auto":
        patterns = sign_candidates(b1, b2, k0, sign_ratio)
    else:
        patterns = [np.array((1.0, *t)) for t in itertools.product((1.0, -1.0), repeat=k0 - 1)]
    opts = {"step": step, "bijective": bijective, "return_c21": True, "_samples": samples}
    cands: list[dict[str, Any]] = []
    for s in patterns:
        if len(patterns) > max(1, n_keep):
            C, D = zoomout(b1, b2, np.diag(s), k_screen, **opts)
            e = commutativity_energy(C, b1.evals, b2.evals)
        else:  # no screening needed
            C, D, e = np.diag(s), np.diag(s), float("nan")
        cands.append({"signs": s.astype(int).tolist(), "screen_energy": e, "_C": (C, D)})
    order = sorted(range(len(cands)), key=lambda i: np.nan_to_num(cands[i]["screen_energy"]))
    best: tuple[float, np.ndarray, np.ndarray] | None = None
    for i in order[: max(1, n_keep)]:
        C, D = cands[i]["_C"]
        if k > C.shape[0] or np.isnan(cands[i]["screen_energy"]):
            C, D = zoomout(b1, b2, C, k, **opts)
        e = commutativity_energy(C, b1.evals, b2.evals)
        cands[i]["energy"] = e
        if best is None or e < best[0]:
            best = (e, C, D)
    for c in cands:
        del c["_C"]
    assert best is not None
    return FunctionalMap(
        C=best[1],
        C21=best[2],
        energy=best[0],
        basis1=b1,
        basis2=b2,
        candidates=cands,
        bijective=bool(bijective),
    )


# --------------------------------------------------------------------------------------
# Sketches
# --------------------------------------------------------------------------------------


@dataclass
class FmapResult:
    """Result of :func:`fmap_sketches`.

    Attributes
    ----------
    alpha : (float, float)
        The chosen alphas of sketch 1 and sketch 2 (sketch units).
    factor : float or None
        The chosen alpha as a multiple of the automatic alphas (None when absolute alphas
        were given).
    alphas : list of (float, float)
        Every alpha pair of the line search.
    energy : (n_alphas,) float64
        Commutativity energy per alpha pair (NaN where the shapes could not be built).
    C : (k, k) float64
        Functional map from sketch 1 to sketch 2 at the chosen alpha.
    correspondence : (N1,) int64
        For each stroke sample of sketch 1 (``points1``), the index of a stroke sample of
        sketch 2 (into ``points2``).
    correspondence21 : (N2,) int64
        For each stroke sample of sketch 2, the index of a stroke sample of sketch 1.
    points1, points2 : (N_i, 2) float64
        The (preprocessed) stroke samples, flattened in stroke order.
    stroke_offsets1, stroke_offsets2 : (n_i + 1,) int64
        Stroke ``s`` of sketch ``i`` is ``points_i[offsets[s]:offsets[s + 1]]``.
    shape1, shape2 : SketchShape
    fmap : FunctionalMap
        The map at the chosen alpha (bases, candidates).
    automatic_alpha : (float, float)
    k : int
    timings : dict of str to float
        Seconds: ``"shapes"``, ``"meshes"``, ``"bases"``, ``"maps"``, ``"correspondence"``,
        ``"total"``.
    warnings : list of str
    """

    alpha: tuple[float, float]
    factor: float | None
    alphas: list[tuple[float, float]]
    energy: np.ndarray
    C: np.ndarray
    correspondence: np.ndarray
    correspondence21: np.ndarray
    points1: np.ndarray
    points2: np.ndarray
    stroke_offsets1: np.ndarray
    stroke_offsets2: np.ndarray
    shape1: Any
    shape2: Any
    fmap: FunctionalMap
    automatic_alpha: tuple[float, float]
    k: int
    timings: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    @property
    def best_index(self) -> int:
        """Index of the chosen alpha in :attr:`alphas`."""
        return int(np.nanargmin(self.energy))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (see :func:`save_correspondence`)."""

        def num(v: float) -> float | None:
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "alpha": [float(a) for a in self.alpha],
            "factor": None if self.factor is None else float(self.factor),
            "automatic_alpha": [float(a) for a in self.automatic_alpha],
            "k": int(self.k),
            "alphas": [[float(a), float(b)] for a, b in self.alphas],
            "energies": [num(e) for e in self.energy],
            "energy": num(self.energy[self.best_index]),
            "points1": self.points1.tolist(),
            "points2": self.points2.tolist(),
            "stroke_offsets1": self.stroke_offsets1.tolist(),
            "stroke_offsets2": self.stroke_offsets2.tolist(),
            "correspondence": self.correspondence.tolist(),
            "correspondence21": self.correspondence21.tolist(),
            "C": self.C.tolist(),
            "timings": {k: float(v) for k, v in self.timings.items()},
        }


def _flatten(strokes: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    sizes = [len(s) for s in strokes]
    pts = (
        np.concatenate([np.asarray(s, dtype=np.float64) for s in strokes])
        if strokes
        else (np.zeros((0, 2)))
    )
    return pts, np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)


def _alpha_pairs(
    alphas: int | Sequence[float] | Sequence[Sequence[float]] | None,
    n_alphas: int,
    auto: tuple[float, float],
) -> tuple[list[tuple[float, float]], list[float] | None]:
    if alphas is None or isinstance(alphas, (int, np.integer)):
        n = int(n_alphas if alphas is None else alphas)
        if n < 1:
            raise SketchError(f"n_alphas must be >= 1, got {n}")
        factors = [1.0] if n == 1 else np.linspace(1.0, 2.0, n).tolist()
        return [(f * auto[0], f * auto[1]) for f in factors], factors
    pairs = []
    for a in alphas:
        if np.ndim(a) == 0:
            pair = (float(a), float(a))
        else:
            vals = [float(x) for x in a]
            if len(vals) != 2:
                raise SketchError(f"alphas: expected numbers or pairs, got {a!r}")
            pair = (vals[0], vals[1])
        if not all(math.isfinite(x) and x > 0 for x in pair):
            raise SketchError(f"alphas: expected positive numbers, got {a!r}")
        pairs.append(pair)
    if not pairs:
        raise SketchError("alphas: empty list")
    return pairs, None


def fmap_sketches(
    sketch1: Sketch | Sequence[object],
    sketch2: Sketch | Sequence[object],
    alphas: int | Sequence[float] | Sequence[Sequence[float]] | None = None,
    *,
    n_alphas: int = DEFAULT_N_ALPHAS,
    k: int = DEFAULT_K,
    k0: int = 4,
    k_screen: int = 10,
    n_keep: int = 2,
    step: int = 1,
    n_samples: int | None = 600,
    bijective: bool = True,
    signs: str = "auto",
    sketch_step: float | tuple[float | None, float | None] | None = None,
    verbose: bool = False,
) -> FmapResult:
    """Functional map and stroke-sample correspondence between two sketches, with the
    paper's alpha line search (Sec. 7, Eq. 1).

    Parameters
    ----------
    sketch1, sketch2 : Sketch or sequences of (n_i, 2) arrays
    alphas : None, int, sequence of floats, or sequence of (alpha1, alpha2) pairs
        ``None`` / an int ``n``: ``n_alphas`` / ``n`` factors evenly spaced in ``[1, 2]``
        times each sketch's own automatic alpha (the paper's ``[alpha', 2 alpha']``;
        per-sketch, so the search does not depend on the sketches' units). A sequence of
        floats: those absolute alphas, used for both sketches; of pairs: one alpha per
        sketch.
    n_alphas : int
        Number of alphas when ``alphas`` is None (5).
    k : int
        Size of the functional map (20).
    k0, k_screen, n_keep, step, n_samples, bijective, signs
        See :func:`functional_map` and :func:`zoomout`.
    sketch_step : float or pair, optional
        Resampling step(s) of the sketches in sketch units (default: 0.5 % of each
        bounding-box diagonal).
    verbose : bool
        Print one line per alpha.

    Returns
    -------
    FmapResult
        ``.alpha`` (the chosen pair), ``.C``, ``.correspondence`` (for each stroke sample
        of sketch 1 the index of a stroke sample of sketch 2), ``.energy`` (per alpha).

    Raises
    ------
    SketchError
        Bad input.
    AlphaContoursError
        No alpha of the search gave two usable shapes.
    """
    from .sketch import alpha_contours
    from .sketch import as_sketch as _as_sketch

    t_start = time.perf_counter()
    sk1, sk2 = _as_sketch(sketch1), _as_sketch(sketch2)
    if not isinstance(k, (int, np.integer)) or k < 1:
        raise SketchError(f"k must be a positive integer, got {k!r}")
    steps = sketch_step if isinstance(sketch_step, tuple) else (sketch_step, sketch_step)
    auto = (sk1.automatic_alpha(steps[0]), sk2.automatic_alpha(steps[1]))
    pairs, factors = _alpha_pairs(alphas, n_alphas, auto)
    timings = dict.fromkeys(("shapes", "meshes", "bases", "maps"), 0.0)
    warnings: list[str] = []
    energies = np.full(len(pairs), np.nan)
    best: dict[str, Any] | None = None
    for i, (a1, a2) in enumerate(pairs):
        try:
            t0 = time.perf_counter()
            shapes = [
                alpha_contours(sk, alpha=a, step=st)
                for sk, a, st in ((sk1, a1, steps[0]), (sk2, a2, steps[1]))
            ]
            t1 = time.perf_counter()
            meshes = [s.triangulate(outside="nearest") for s in shapes]
            t2 = time.perf_counter()
            bases = [spectral_basis(m, k) for m in meshes]
            t3 = time.perf_counter()
            fm = functional_map(
                bases[0],
                bases[1],
                k,
                k0=k0,
                k_screen=k_screen,
                n_keep=n_keep,
                step=step,
                n_samples=n_samples,
                bijective=bijective,
                signs=signs,
            )
            t4 = time.perf_counter()
        except AlphaContoursError as e:
            warnings.append(f"alpha ({a1:.6g}, {a2:.6g}): skipped ({e})")
            continue
        timings["shapes"] += t1 - t0
        timings["meshes"] += t2 - t1
        timings["bases"] += t3 - t2
        timings["maps"] += t4 - t3
        for j, m in enumerate(meshes):
            n_out = m.info.get("outside_samples", 0)
            if n_out:
                warnings.append(
                    f"alpha ({a1:.6g}, {a2:.6g}): {n_out} stroke sample(s) of sketch {j + 1} "
                    "outside the meshed shape, snapped to the nearest vertex"
                )
        energies[i] = fm.energy
        if verbose:
            f = "" if factors is None else f" (x{factors[i]:.3g})"
            print(
                f"alpha {a1:.6g} / {a2:.6g}{f}: energy {fm.energy:.6g}, "
                f"{meshes[0].n_vertices} / {meshes[1].n_vertices} vertices, {t4 - t0:.2f} s"
            )
        if best is None or fm.energy < best["fmap"].energy:
            best = {"i": i, "shapes": shapes, "meshes": meshes, "fmap": fm}
    if best is None:
        raise AlphaContoursError(
            "fmap_sketches: no alpha gave two usable shapes: " + "; ".join(warnings),
            stage="fmap",
        )
    t0 = time.perf_counter()
    fm = best["fmap"]
    shape1, shape2 = best["shapes"]
    mesh1, mesh2 = best["meshes"]
    p1, off1 = _flatten(shape1.strokes)
    p2, off2 = _flatten(shape2.strokes)
    v1 = np.concatenate(mesh1.stroke_vertices).astype(np.int64)
    v2 = np.concatenate(mesh2.stroke_vertices).astype(np.int64)
    corr12 = fm.pointwise12(v1, v2)
    corr21 = fm.pointwise21(v1, v2)
    timings["correspondence"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - t_start
    i = best["i"]
    return FmapResult(
        alpha=pairs[i],
        factor=None if factors is None else float(factors[i]),
        alphas=pairs,
        energy=energies,
        C=fm.C,
        correspondence=corr12,
        correspondence21=corr21,
        points1=p1,
        points2=p2,
        stroke_offsets1=off1,
        stroke_offsets2=off2,
        shape1=shape1,
        shape2=shape2,
        fmap=fm,
        automatic_alpha=(float(auto[0]), float(auto[1])),
        k=int(fm.C.shape[0]),
        timings=timings,
        warnings=warnings,
    )


# --------------------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------------------


def save_correspondence(result: FmapResult, path: PathLike) -> None:
    """Write the correspondence: ``.json`` (see :meth:`FmapResult.to_dict`) or ``.npz``
    (the same keys as arrays; ``alphas`` ``(n, 2)``, ``energies`` with NaN)."""
    name = os.fspath(path)
    suffix = os.path.splitext(name)[1].lower()
    if suffix == ".json":
        with open(name, "w", encoding="utf-8") as f:
            json.dump(result.to_dict(), f, allow_nan=False)
    elif suffix == ".npz":
        np.savez_compressed(
            name,
            alpha=np.asarray(result.alpha, dtype=np.float64),
            factor=np.float64(np.nan if result.factor is None else result.factor),
            automatic_alpha=np.asarray(result.automatic_alpha, dtype=np.float64),
            k=np.int64(result.k),
            alphas=np.asarray(result.alphas, dtype=np.float64).reshape(-1, 2),
            energies=np.asarray(result.energy, dtype=np.float64),
            points1=result.points1,
            points2=result.points2,
            stroke_offsets1=result.stroke_offsets1,
            stroke_offsets2=result.stroke_offsets2,
            correspondence=result.correspondence,
            correspondence21=result.correspondence21,
            C=result.C,
        )
    else:
        raise SketchError(
            f"{name}: unknown correspondence format {suffix!r} (expected .json or .npz)"
        )


def correspondence_colors(points: np.ndarray) -> np.ndarray:
    """RGB colours ``(N, 3)`` that vary smoothly with position: hue from the normalised x
    coordinate, value from the normalised y coordinate (HSV)."""
    from matplotlib.colors import hsv_to_rgb

    p = np.asarray(points, dtype=np.float64)
    lo, hi = p.min(axis=0), p.max(axis=0)
    u = (p - lo) / np.where(hi > lo, hi - lo, 1.0)
    hsv = np.stack([0.85 * u[:, 0], np.full(len(p), 0.9), 0.35 + 0.65 * u[:, 1]], axis=1)
    return hsv_to_rgb(hsv)


def _draw_colored(
    ax: Any,
    shape: Any,
    points: np.ndarray,
    offsets: np.ndarray,
    colors: np.ndarray,
    y_down: bool,
    lw: float,
) -> None:
    from matplotlib.collections import LineCollection

    from .render import draw

    draw(ax, shape, strokes=[], y_down=y_down, fill="#eeeeee", outline="#bbbbbb")
    segs, cols = [], []
    for s in range(len(offsets) - 1):
        a, b = int(offsets[s]), int(offsets[s + 1])
        if b - a >= 2:
            segs.append(np.stack([points[a : b - 1], points[a + 1 : b]], axis=1))
            cols.append(0.5 * (colors[a : b - 1] + colors[a + 1 : b]))
    if segs:
        ax.add_collection(
            LineCollection(
                list(np.concatenate(segs)),
                colors=np.concatenate(cols),
                linewidths=lw,
                capstyle="round",
                zorder=3,
            )
        )


def correspondence_figure(
    result: FmapResult,
    *,
    titles: tuple[str, str] | None = None,
    y_down: bool = True,
    panel_size: float = 5.0,
    linewidth: float = 1.6,
) -> Figure:
    """Side-by-side picture of a correspondence (paper Figs. 1, 19): sketch 1 coloured by a
    smooth function of position (:func:`correspondence_colors`), sketch 2 coloured by the
    colour of its corresponding sample of sketch 1 (``correspondence21``). The sketches'
    shapes are drawn in light grey underneath. ``y_down``: y axis pointing down (SVG)."""
    from matplotlib.figure import Figure

    c1 = correspondence_colors(result.points1)
    c2 = c1[result.correspondence21]
    fig = Figure(figsize=(2 * panel_size, panel_size + 0.5), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    _draw_colored(ax1, result.shape1, result.points1, result.stroke_offsets1, c1, y_down, linewidth)
    _draw_colored(ax2, result.shape2, result.points2, result.stroke_offsets2, c2, y_down, linewidth)
    t1, t2 = titles or ("sketch 1", "sketch 2")
    ax1.set_title(f"{t1} (alpha {result.alpha[0]:.4g})", fontsize=9)
    ax2.set_title(f"{t2} (alpha {result.alpha[1]:.4g})", fontsize=9)
    e = result.energy[result.best_index]
    f = "" if result.factor is None else f", {result.factor:.3g} x automatic alpha"
    fig.suptitle(f"functional map, k = {result.k}{f}, energy {e:.4g}", fontsize=10)
    return fig
