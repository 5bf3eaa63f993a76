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
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import cKDTree

from ._linalg import single_threaded_blas
from .errors import AlphaContoursError, SketchError

if TYPE_CHECKING:
    from .mesh import SketchMesh

__all__ = [
    "FunctionalMap",
    "SpectralBasis",
    "commutativity_energy",
    "fmap_from_pointwise",
    "functional_map",
    "nearest_both_ways",
    "nearest_rows",
    "pointwise_map",
    "relative_commutativity_energy",
    "sign_candidates",
    "spectral_basis",
    "zoomout",
]

#: Default number of eigenfunctions of the final map.
DEFAULT_K = 30
#: Default weight of the frame prior in the pointwise maps (see :func:`fmap_sketches`).
DEFAULT_PRIOR_WEIGHT = 1.0
#: A map hitting a smaller share of the target's samples is degenerate.
DEFAULT_MIN_HIT_SHARE = 0.2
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
    area = float(mesh.area)
    if not (math.isfinite(area) and area > 0):
        raise AlphaContoursError(f"mesh area is {area}", stage="fmap")
    # the default Laplacian (intrinsic) and the mass the eigenvectors are orthonormal
    # in, built once (eigenpairs would otherwise build them a second time)
    L, M = laplacian(mesh)
    evals, evecs = eigenpairs(mesh, k_eff, _operators=(L, M))
    mass = np.asarray(M.diagonal(), dtype=np.float64)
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
    feat1: np.ndarray | None = None,
    feat2: np.ndarray | None = None,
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
    feat1, feat2 : (n1, d), (n2, d) arrays, optional
        Features of the rows (already weighted; e.g. the frame prior's positions times
        its weight): the term ``|feat1[i] - feat2[j]|^2`` is added to the distance.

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
    if feat1 is not None and feat2 is not None:
        target = np.hstack([target, np.asarray(feat1, dtype=np.float64)])
        query = np.hstack([query, np.asarray(feat2, dtype=np.float64)])
    return nearest_rows(target, query)


def nearest_rows(target: np.ndarray, query: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """For each row of ``query`` the index of the nearest row of ``target`` (Euclidean).

    A k-d tree in low dimensions; above 12 columns (spectral embeddings, where k-d trees
    degrade to a slow linear scan) a brute-force search: :func:`scipy.spatial.distance.cdist`
    for small sets (ZoomOut's working sets: no BLAS thread start-up), else blocked matrix
    products ``|t|^2 - 2 q.t`` (float64: float32 misorders near ties, e.g. a shape's
    self-map), ``chunk`` query rows at a time.
    """
    t = np.ascontiguousarray(target, dtype=np.float64)
    q = np.ascontiguousarray(query, dtype=np.float64)
    if t.shape[1] <= 12:
        return np.asarray(cKDTree(t).query(q)[1], dtype=np.int64)
    if len(t) * len(q) <= 2_000_000:
        from scipy.spatial.distance import cdist

        return np.argmin(cdist(q, t, "sqeuclidean"), axis=1).astype(np.int64)
    # |t|^2 - 2 q.t = [-2 q, 1] . [t, |t|^2]: one matrix product per block, in place
    qa = np.hstack([-2.0 * q, np.ones((len(q), 1))])
    tt = np.ascontiguousarray(np.hstack([t, np.einsum("ij,ij->i", t, t)[:, None]]).T)
    out = np.empty(len(q), dtype=np.int64)
    buf = np.empty((min(chunk, len(q)), len(t)))
    for a in range(0, len(q), chunk):
        d = buf[: len(qa[a : a + chunk])]
        np.matmul(qa[a : a + chunk], tt, out=d)
        out[a : a + chunk] = np.argmin(d, axis=1)
    return out


def nearest_both_ways(
    a: np.ndarray, b: np.ndarray, chunk: int = 2048
) -> tuple[np.ndarray, np.ndarray]:
    """For each row of ``a`` the nearest row of ``b``, and for each row of ``b`` the
    nearest row of ``a`` (Euclidean), from one distance computation.

    The bijective pointwise maps of both directions compare the same pairs: ``T12`` and
    ``T21`` of :func:`pointwise_map` with ``C21`` are the row and column minima of one
    distance matrix between ``a = [Phi1 C21, Phi1, f1]`` and ``b = [Phi2, Phi2 C12, f2]``
    (the terms of the two directions are the same, in another order). k-d trees up to
    12 columns, else blocked matrix products (``chunk`` rows of ``a`` at a time; twice as
    fast as :func:`scipy.spatial.distance.cdist` on ZoomOut's 600-sample sets); ties go
    to the first index.

    Returns
    -------
    (len(a),) int64, (len(b),) int64
    """
    x = np.ascontiguousarray(a, dtype=np.float64)
    y = np.ascontiguousarray(b, dtype=np.float64)
    if x.shape[1] != y.shape[1]:
        raise SketchError(f"nearest_both_ways: {x.shape[1]} and {y.shape[1]} columns")
    if x.shape[1] <= 12:
        return (
            np.asarray(cKDTree(y).query(x)[1], dtype=np.int64),
            np.asarray(cKDTree(x).query(y)[1], dtype=np.int64),
        )
    # |x - y|^2 = [-2 x, |x|^2, 1] . [y, 1, |y|^2]: one matrix product per block, no
    # element-wise passes over the (chunk, len(y)) block
    ones_x, ones_y = np.ones((len(x), 1)), np.ones((len(y), 1))
    xa = np.hstack([-2.0 * x, np.einsum("ij,ij->i", x, x)[:, None], ones_x])
    yt = np.ascontiguousarray(np.hstack([y, ones_y, np.einsum("ij,ij->i", y, y)[:, None]]).T)
    to_b = np.empty(len(x), dtype=np.int64)
    to_a = np.zeros(len(y), dtype=np.int64)
    best = np.full(len(y), np.inf)
    if len(x) <= chunk:  # one block (ZoomOut's sets): plain minima both ways
        d = xa @ yt
        return np.argmin(d, axis=1).astype(np.int64), np.argmin(d, axis=0).astype(np.int64)
    buf = np.empty((chunk, len(y)))
    for s in range(0, len(x), chunk):
        xs = xa[s : s + chunk]
        d = buf[: len(xs)]
        np.matmul(xs, yt, out=d)
        to_b[s : s + len(xs)] = np.argmin(d, axis=1)
        # column minima; their first row from the positions equal to the minimum (an
        # argmin along axis 0 copies the block transposed, several times slower)
        m = d.min(axis=0)
        better = m < best
        if better.any():
            r, c = np.nonzero(d == m)  # row-major: the first row of a column comes first
            keep = better[c]
            r, c = r[keep], c[keep]
            to_a[c[::-1]] = r[::-1] + s  # the last assignment (the first row) wins
            best[better] = m[better]
    return to_b, to_a


def _bijective_embeddings(
    C12: np.ndarray,
    C21: np.ndarray,
    phi1: np.ndarray,
    phi2: np.ndarray,
    feat1: np.ndarray | None,
    feat2: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """``[Phi1 C21, Phi1, f1]`` and ``[Phi2, Phi2 C12, f2]``: the rows whose distances
    are those of both bijective pointwise maps (:func:`nearest_both_ways`)."""
    k2, k1 = C12.shape
    p1, p2 = phi1[:, :k1], phi2[:, :k2]
    a = [p1 @ C21, p1]
    b = [p2, p2 @ C12]
    if feat1 is not None and feat2 is not None:
        a.append(np.asarray(feat1, dtype=np.float64))
        b.append(np.asarray(feat2, dtype=np.float64))
    return np.hstack(a), np.hstack(b)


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
    # one contiguous array per coordinate and preallocated buffers: a reduction over the
    # (m, 2) rows per chosen point cost ~0.4 s per mesh (5 alphas x 2 meshes per search)
    x, y = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
    cx, cy = x.mean(), y.mean()
    first = int(np.argmax((x - cx) ** 2 + (y - cy) ** 2))
    chosen = np.empty(n, dtype=np.int64)
    chosen[0] = first
    d = (x - x[first]) ** 2 + (y - y[first]) ** 2
    dx, dy = np.empty_like(x), np.empty_like(y)
    for i in range(1, n):
        j = int(np.argmax(d))
        chosen[i] = j
        np.subtract(x, x[j], out=dx)
        np.multiply(dx, dx, out=dx)
        np.subtract(y, y[j], out=dy)
        np.multiply(dy, dy, out=dy)
        dx += dy
        np.minimum(d, dx, out=d)
    return chosen


@dataclass
class _Sampled:
    """A subsample of a basis with quadrature weights (ZoomOut's working set)."""

    idx: np.ndarray  # vertex indices
    phi: np.ndarray  # evecs[idx]
    weights: np.ndarray  # unit-area mass gathered at each sample
    feat: np.ndarray | None = None  # weighted prior features at the samples


def _subsample(
    basis: SpectralBasis, n_samples: int | None, feat: np.ndarray | None = None
) -> _Sampled:
    v = np.asarray(basis.mesh.vertices, dtype=np.float64)
    if n_samples is None or n_samples >= len(v):
        idx = np.arange(len(v))
        w = basis.mass.copy()
    else:
        idx = _farthest_points(v, int(n_samples))
        _, owner = cKDTree(v[idx]).query(v)
        w = np.bincount(owner, weights=basis.mass, minlength=len(idx))
    return _Sampled(
        idx=idx, phi=basis.evecs[idx], weights=w, feat=None if feat is None else feat[idx]
    )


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
    D0: np.ndarray | None = None,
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
    D0 : (k0, k0) array, optional
        Initial map from 2 to 1 (default ``C0.T``).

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
    D = C.T.copy() if D0 is None else np.asarray(D0, dtype=np.float64)
    if D.shape != C.shape:
        raise SketchError(f"zoomout: D0 must be {C.shape}, got {D.shape}")
    kc = C.shape[0]
    f1, f2 = s1.feat, s2.feat
    with single_threaded_blas():
        return _zoomout_loop(C, D, kc, k, step, bijective, return_c21, s1, s2, f1, f2)


def _zoomout_loop(
    C: np.ndarray,
    D: np.ndarray,
    kc: int,
    k: int,
    step: int,
    bijective: bool,
    return_c21: bool,
    s1: _Sampled,
    s2: _Sampled,
    f1: np.ndarray | None,
    f2: np.ndarray | None,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    while True:
        kn = min(kc + step, k)
        if bijective:  # both directions from one distance matrix
            T12, T21 = nearest_both_ways(*_bijective_embeddings(C, D, s1.phi, s2.phi, f1, f2))
            C, D = (
                fmap_from_pointwise(T21, s1.phi, s2.phi, s2.weights, kn, kn),
                fmap_from_pointwise(T12, s2.phi, s1.phi, s1.weights, kn, kn),
            )
        else:
            T21 = pointwise_map(C, s1.phi, s2.phi, None, f1, f2)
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
        Each initial map: ``{"signs", "screen_energy", "energy"}`` (``energy`` only for
        those refined up to ``k``; ``signs`` is ``"prior"`` for the frame prior's map).
    bijective : bool
    feat1, feat2 : (V_i, d) float64 or None
        The prior's features of every vertex, already multiplied by its weight (see
        :func:`functional_map`); they take part in the pointwise maps.
    """

    C: np.ndarray
    C21: np.ndarray
    energy: float
    basis1: SpectralBasis
    basis2: SpectralBasis
    candidates: list[dict[str, Any]] = field(default_factory=list)
    bijective: bool = True
    feat1: np.ndarray | None = None
    feat2: np.ndarray | None = None

    @property
    def k(self) -> int:
        """Size of the map."""
        return int(self.C.shape[0])

    @property
    def relative_energy(self) -> float:
        """:func:`relative_commutativity_energy` of ``C`` (dimensionless, 0 to 2)."""
        return relative_commutativity_energy(self.C, self.basis1.evals, self.basis2.evals)

    def _feats(
        self, idx1: np.ndarray | None, idx2: np.ndarray | None
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        if self.feat1 is None or self.feat2 is None:
            return None, None
        f1 = self.feat1 if idx1 is None else self.feat1[idx1]
        f2 = self.feat2 if idx2 is None else self.feat2[idx2]
        return f1, f2

    def pointwise21(
        self, idx1: np.ndarray | None = None, idx2: np.ndarray | None = None
    ) -> np.ndarray:
        """``T21``: for each vertex ``idx2[j]`` of mesh 2, a position in ``idx1`` (default:
        every vertex)."""
        p1 = self.basis1.evecs if idx1 is None else self.basis1.evecs[idx1]
        p2 = self.basis2.evecs if idx2 is None else self.basis2.evecs[idx2]
        f1, f2 = self._feats(idx1, idx2)
        return pointwise_map(self.C, p1, p2, self.C21 if self.bijective else None, f1, f2)

    def pointwise12(
        self, idx1: np.ndarray | None = None, idx2: np.ndarray | None = None
    ) -> np.ndarray:
        """``T12``: for each vertex ``idx1[i]`` of mesh 1, a position in ``idx2`` (default:
        every vertex)."""
        p1 = self.basis1.evecs if idx1 is None else self.basis1.evecs[idx1]
        p2 = self.basis2.evecs if idx2 is None else self.basis2.evecs[idx2]
        f1, f2 = self._feats(idx1, idx2)
        return pointwise_map(self.C21, p2, p1, self.C if self.bijective else None, f2, f1)

    def pointwise_both(
        self, idx1: np.ndarray | None = None, idx2: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(T12, T21)`` of :meth:`pointwise12` and :meth:`pointwise21`; for a bijective
        map from one distance computation (:func:`nearest_both_ways`)."""
        if not self.bijective:
            return self.pointwise12(idx1, idx2), self.pointwise21(idx1, idx2)
        n1, n2 = len(self.basis1.evecs), len(self.basis2.evecs)
        i1 = np.arange(n1) if idx1 is None else np.asarray(idx1, dtype=np.int64)
        i2 = np.arange(n2) if idx2 is None else np.asarray(idx2, dtype=np.int64)
        # stroke samples share vertices (crossings, overdrawn strokes): search each vertex
        # once; a repeated vertex answers, and is answered by, its first position
        u1, first1, inv1 = np.unique(i1, return_index=True, return_inverse=True)
        u2, first2, inv2 = np.unique(i2, return_index=True, return_inverse=True)
        f1, f2 = self._feats(u1, u2)
        a, b = _bijective_embeddings(
            self.C, self.C21, self.basis1.evecs[u1], self.basis2.evecs[u2], f1, f2
        )
        t12, t21 = nearest_both_ways(a, b)
        return first2[t12][inv1.ravel()], first1[t21][inv2.ravel()]


def relative_commutativity_energy(C12: np.ndarray, evals1: np.ndarray, evals2: np.ndarray) -> float:
    """Eq. 1 relative to the spectra: ``||C L1 - L2 C||^2 / (||C L1||^2 + ||L2 C||^2)``.

    Dimensionless, in ``[0, 2]`` (0: ``C`` commutes with the Laplacians; about 1: no
    relation). Unlike :func:`commutativity_energy` it does not grow with the eigenvalues,
    which grow with alpha and with the number of thin parts, so it compares maps at
    different alphas; and extra (near-)zero eigenvalues of pieces do not make it small.
    """
    C = np.asarray(C12, dtype=np.float64)
    k2, k1 = C.shape
    l1 = np.asarray(evals1, dtype=np.float64)[:k1]
    l2 = np.asarray(evals2, dtype=np.float64)[:k2]
    a = C * l1[None, :]
    b = l2[:, None] * C
    den = float(np.sum(a**2) + np.sum(b**2))
    return float(np.sum((a - b) ** 2) / den) if den > 0 else 0.0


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
    prior: tuple[np.ndarray, np.ndarray] | None = None,
    prior_weight: float = 1.0,
) -> FunctionalMap:
    """A functional map between two meshes without descriptors.

    Two ways to start:

    * ``prior`` given (what :func:`fmap_sketches` does): features of every vertex of both
      meshes in a common space, e.g. their positions in a common frame
      (:func:`~alphacontours.fmap_prior.frame_features`). The initial pointwise maps are
      the nearest neighbours in that space, their functional maps (size ``k0``) are
      refined by :func:`zoomout`, and every pointwise step of the refinement (and of
      :meth:`FunctionalMap.pointwise12`) adds ``prior_weight^2 |f1 - f2|^2`` to the
      spectral distance. ``prior_weight = 0`` uses the prior for the start only.
    * no prior: candidate initial maps ``diag(s)`` on the first ``k0`` eigenfunctions,
      ``s`` a sign pattern (the constant first function keeps its sign): with
      ``signs="auto"`` those allowed by :func:`sign_candidates` (a sign is fixed when the
      value distributions clearly say which), with ``signs="all"`` all ``2 ** (k0 - 1)``.
      Each is refined by :func:`zoomout` up to ``k_screen``; the ``n_keep`` with the
      smallest commutativity energy are refined on up to ``k``, and the one with the
      smallest final energy is returned. (The energy alone cannot pick signs: it is the
      same for every ``diag(s)``, and after refinement it often prefers a map that swaps
      the ends of the shape; hence the sign criterion. On the paper's fox pair the
      smallest-energy candidate swaps head and tail.)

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
    prior : ((V1, d), (V2, d)) arrays, optional
    prior_weight : float
        Weight of the prior's features in the pointwise maps (>= 0; features in units of
        the bounding box against eigenfunctions of unit RMS).
    """
    if signs not in ("auto", "all"):
        raise SketchError(f"signs must be 'auto' or 'all', got {signs!r}")
    b1, b2 = _as_basis(mesh1, k), _as_basis(mesh2, k)
    k = int(min(k, b1.k, b2.k))
    k0 = int(max(1, min(k0, k)))
    k_screen = int(max(k0, min(k_screen, k)))
    if prior is not None:
        return _prior_map(b1, b2, k, k0, step, n_samples, bijective, prior, prior_weight)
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


def _prior_map(
    b1: SpectralBasis,
    b2: SpectralBasis,
    k: int,
    k0: int,
    step: int,
    n_samples: int | None,
    bijective: bool,
    prior: tuple[np.ndarray, np.ndarray],
    prior_weight: float,
) -> FunctionalMap:
    """:func:`functional_map` started from the nearest neighbours of a prior."""
    w = float(prior_weight)
    if not (math.isfinite(w) and w >= 0):
        raise SketchError(f"prior_weight must be a finite number >= 0, got {prior_weight}")
    g1, g2 = (np.asarray(p, dtype=np.float64) for p in prior)
    if g1.ndim != 2 or g2.ndim != 2 or g1.shape[1] != g2.shape[1]:
        raise SketchError(f"prior: expected (V1, d) and (V2, d) arrays, got {g1.shape}, {g2.shape}")
    if len(g1) != len(b1.evecs) or len(g2) != len(b2.evecs):
        raise SketchError(
            f"prior: {len(g1)} / {len(g2)} rows for meshes of {len(b1.evecs)} / "
            f"{len(b2.evecs)} vertices"
        )
    s1, s2 = _subsample(b1, n_samples, w * g1), _subsample(b2, n_samples, w * g2)
    T21 = cKDTree(g1[s1.idx]).query(g2[s2.idx])[1]
    T12 = cKDTree(g2[s2.idx]).query(g1[s1.idx])[1]
    C0 = fmap_from_pointwise(T21, s1.phi, s2.phi, s2.weights, k0, k0)
    D0 = fmap_from_pointwise(T12, s2.phi, s1.phi, s1.weights, k0, k0)
    if not bijective:
        D0 = C0.T.copy()
    C, D = zoomout(
        b1, b2, C0, k, step=step, bijective=bijective, return_c21=True, D0=D0, _samples=(s1, s2)
    )
    e = commutativity_energy(C, b1.evals, b2.evals)
    return FunctionalMap(
        C=C,
        C21=D,
        energy=e,
        basis1=b1,
        basis2=b2,
        candidates=[{"signs": "prior", "screen_energy": float("nan"), "energy": e}],
        bijective=bool(bijective),
        feat1=w * g1,
        feat2=w * g2,
    )


#: Names defined in the sketch-level modules and reachable here too (loaded on first use,
#: so that those modules can import this one without a cycle).
_FORWARDED = {
    "correspondence_colors": "fmap_output",
    "correspondence_figure": "fmap_output",
    "save_correspondence": "fmap_output",
    "save_figure": "fmap_output",
    "FmapResult": "fmap_search",
    "fmap_sketches": "fmap_search",
}


def __getattr__(name: str) -> Any:
    module = _FORWARDED.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f".{module}", __package__), name)
