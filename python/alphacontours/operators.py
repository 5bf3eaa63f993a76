"""Differential operators on a triangulated sketch shape (paper Sec. 5.1).

Two Laplacians (:func:`laplacian`):

* ``kind="intrinsic"`` (the default of every application): the intrinsic Delaunay
  Laplacian with intrinsic mollification of Sharp and Crane 2020 ("A Laplacian for
  Nonmanifold Triangle Meshes"), built by the Rust core (``rust/src/operators``: the
  intrinsic tufted cover, intrinsic Delaunay flips), which reproduces their
  ``robust-laplacian`` package (geometry-central's ``buildTuftedLaplacian``) to round-off,
  5 to 10 times faster; ``robust-laplacian`` itself builds it for the meshes the core does
  not handle (an edge with more than two triangles), and on request (``backend``). The meshes of
  real sketches have needle triangles (the manifold fix's slivers, near-duplicate
  samples) whose cotangent weights reach 1e6 to 5e8 times the median diagonal entry;
  mollification lengthens every edge by the same small ``delta`` (just enough that every
  triangle satisfies the triangle inequality with a slack of ``mollify_factor`` times
  the mean edge length) and the intrinsic edge flips make every weight non-negative.
  On the corpus the largest diagonal entry is then 130 to 800 times the median
  (``mollify_factor=1e-3``, docs/operators.md). On a mesh without needles (a quality
  mesh) nothing is mollified and no edge is flipped: the matrix *is* the cotangent one.
* ``kind="cotan"``: the plain cotangent Laplacian of the mesh (:func:`cotan_laplacian`),
  as in the paper.

Sign convention: :func:`cotan_laplacian` (and :func:`laplacian` of either kind) returns
the *stiffness* matrix ``L``: ``L = -igl.cotmatrix(V, F)``, the sign of
``robust_laplacian.mesh_laplacian``, positive semi-definite, ``L @ 1 = 0``,
``f @ L @ f = integral of |grad f|^2`` for piecewise-linear
``f``. The Laplace operator is ``Delta ~ -M^{-1} L``; eigenpairs solve the generalised
problem ``L phi = lambda M phi`` with ``lambda >= 0`` (Neumann boundary by default).
Units: ``L`` is dimensionless, ``M`` is in sketch units squared, ``lambda`` in 1 / sketch
units squared.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from ._checks import mesh_arrays as _mesh_arrays
from ._eigensolver import LanczosBreakdown, LDLFactor, largest_eigenpairs
from ._linalg import single_threaded_blas
from .errors import AlphaContoursError, SketchError
from .mesh import SketchMesh

__all__ = [
    "DEFAULT_MOLLIFY_FACTOR",
    "INTRINSIC_BACKENDS",
    "LAPLACIAN_KINDS",
    "cotan_laplacian",
    "eigenpairs",
    "fiedler_vector",
    "laplacian",
    "laplacian_matrix",
    "mass_matrix",
    "restrict_to_strokes",
]

#: The Laplacians of :func:`laplacian`.
LAPLACIAN_KINDS = ("intrinsic", "cotan")
#: Implementations of the intrinsic Laplacian (:func:`laplacian`'s ``backend``).
INTRINSIC_BACKENDS = ("auto", "rust", "robust_laplacian")
#: Intrinsic mollification of the default Laplacian, relative to the mean edge length:
#: the largest diagonal entry is ~0.6 / factor times the median on the corpus meshes
#: (1e-5, the package's default, leaves 2e4 to 6e4; 1e-3 gives 130 to 800).
DEFAULT_MOLLIFY_FACTOR = 1e-3


def _double_areas(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    e1 = v[t[:, 1]] - v[t[:, 0]]
    e2 = v[t[:, 2]] - v[t[:, 0]]
    a2 = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    if np.any(a2 <= 0):
        n = int(np.sum(a2 <= 0))
        raise AlphaContoursError(
            f"{n} triangle(s) with non-positive signed area: the mesh must be "
            "counter-clockwise and non-degenerate",
            stage="operators",
        )
    return a2


def cotan_laplacian(mesh: SketchMesh) -> sp.csr_matrix:
    """Cotangent Laplacian (P1 finite-element stiffness matrix).

    Parameters
    ----------
    mesh : SketchMesh
        Counter-clockwise, non-degenerate triangles.

    Returns
    -------
    L : scipy.sparse.csr_matrix, (V, V), float64
        Symmetric positive semi-definite: ``L[i, j] = -(cot a_ij + cot b_ij) / 2`` for an
        edge ``ij`` (angles opposite the edge; one term on a boundary edge),
        ``L[i, i] = -sum_j L[i, j]``, so ``L @ 1 = 0``. Dimensionless (invariant under
        scaling of the sketch).

    Notes
    -----
    ``L`` is PSD for every non-degenerate triangulation. Off-diagonal entries are
    <= 0 (an M-matrix, discrete maximum principle) when every interior edge is Delaunay
    and no boundary angle is obtuse, which :func:`~alphacontours.mesh.triangulate_shape`
    ensures by default (``conforming=True``).
    """
    v, t = _mesh_arrays(mesh)
    a2 = _double_areas(v, t)
    rows, cols, vals = [], [], []
    for k in range(3):
        i, j, o = t[:, (k + 1) % 3], t[:, (k + 2) % 3], t[:, k]
        a = v[i] - v[o]
        b = v[j] - v[o]
        cot = np.einsum("ij,ij->i", a, b) / a2  # cot of the angle at o, opposite edge ij
        rows += [i, j]
        cols += [j, i]
        vals += [-0.5 * cot, -0.5 * cot]
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    w = np.concatenate(vals)
    n = len(v)
    off = sp.coo_matrix((w, (r, c)), shape=(n, n)).tocsr()
    diag = -np.asarray(off.sum(axis=1)).ravel()
    return (off + sp.diags(diag)).tocsr()


def _robust_laplacian(
    v: np.ndarray, t: np.ndarray, mollify_factor: float
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """The reference: ``robust_laplacian.mesh_laplacian`` (the authors' package)."""
    try:
        import robust_laplacian
    except ImportError:  # pragma: no cover - a declared dependency
        raise AlphaContoursError(
            "the intrinsic Laplacian of this mesh needs the robust-laplacian package: "
            "pip install robust-laplacian (or use kind='cotan')",
            stage="operators",
        ) from None
    v3 = np.ascontiguousarray(np.c_[v, np.zeros(len(v))])
    L, M = robust_laplacian.mesh_laplacian(
        v3, np.ascontiguousarray(t), mollify_factor=mollify_factor
    )
    L = sp.csr_matrix(L, dtype=np.float64)
    L = 0.5 * (L + L.T)
    # exact zero row sums (L @ 1 = 0) whatever the round-off of the package
    off = L - sp.diags(L.diagonal())
    L = (off - sp.diags(np.asarray(off.sum(axis=1)).ravel())).tocsr()
    return L, sp.csr_matrix(M, dtype=np.float64)


def _intrinsic(
    mesh: SketchMesh, mollify_factor: float, backend: str = "auto"
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """``(L, M)`` of the intrinsic Delaunay Laplacian (see :func:`laplacian`)."""
    if backend not in INTRINSIC_BACKENDS:
        raise SketchError(
            f"laplacian: backend must be one of {INTRINSIC_BACKENDS}, got {backend!r}"
        )
    v, t = _mesh_arrays(mesh)
    _double_areas(v, t)  # same validation as the cotangent Laplacian
    mf = float(mollify_factor)
    if not (np.isfinite(mf) and mf >= 0):
        raise SketchError(f"mollify_factor: expected a number >= 0, got {mollify_factor!r}")
    if backend == "robust_laplacian":
        return _robust_laplacian(v, t, mf)
    from . import _core

    out = _core.intrinsic_laplacian(
        np.ascontiguousarray(v), np.ascontiguousarray(t, dtype=np.int64), mf
    )
    if "unsupported" in out:
        if backend == "rust":
            raise AlphaContoursError(
                f"the Rust intrinsic Laplacian does not handle this mesh: {out['unsupported']} "
                "(use backend='auto' or 'robust_laplacian')",
                stage="operators",
            )
        return _robust_laplacian(v, t, mf)
    n = len(v)
    L = sp.csr_matrix((out["data"], out["indices"], out["indptr"]), shape=(n, n))
    M = sp.diags(out["mass"]).tocsr()
    return L, M


_NECKS = ("widen", "keep")


def _check_kind(kind: str, necks: str | None) -> str:
    if kind not in LAPLACIAN_KINDS:
        raise SketchError(f"laplacian: kind must be one of {LAPLACIAN_KINDS}, got {kind!r}")
    if necks is None:
        return "widen" if kind == "intrinsic" else "keep"
    if necks not in _NECKS:
        raise SketchError(f"laplacian: necks must be one of {_NECKS}, got {necks!r}")
    return necks


def laplacian_matrix(
    mesh: SketchMesh,
    kind: str = "intrinsic",
    *,
    mollify_factor: float = DEFAULT_MOLLIFY_FACTOR,
    necks: str | None = None,
    backend: str = "auto",
) -> sp.csr_matrix:
    """The stiffness Laplacian the applications use.

    Parameters
    ----------
    mesh : SketchMesh
        Counter-clockwise, non-degenerate triangles.
    kind : {"intrinsic", "cotan"}, default "intrinsic"
        The intrinsic Delaunay Laplacian with mollification (Sharp and Crane 2020;
        well conditioned on the needle triangles of sketch meshes) or the plain cotangent
        Laplacian (:func:`cotan_laplacian`, the paper's).
    mollify_factor : float, default :data:`DEFAULT_MOLLIFY_FACTOR`
        ``"intrinsic"`` only: every edge is lengthened by the smallest ``delta`` with
        which each triangle satisfies the triangle inequality with a slack of
        ``mollify_factor`` times the mean edge length (0: no mollification).
    necks : {"widen", "keep"}, optional
        ``"widen"`` (default for ``"intrinsic"``): add the wires of
        :func:`alphacontours.necks.neck_wires` along the strokes in the manifold fix's
        thin strips, so that regions joined by one stroke are joined as by a band one
        sampling step wide; ``"keep"`` (default for ``"cotan"``): the mesh as it is.
    backend : {"auto", "rust", "robust_laplacian"}, default "auto"
        ``"intrinsic"`` only: who builds it. ``"rust"``: the package's own implementation
        (``rust/src/operators``; ``AlphaContoursError`` on a mesh it does not handle: an
        edge with more than two triangles or two triangles on one side of an edge);
        ``"robust_laplacian"``: the authors' package, the reference (the same matrices to
        round-off, 5 to 10 times slower); ``"auto"``: ``"rust"``, or
        ``"robust_laplacian"`` for the meshes ``"rust"`` does not handle.

    Returns
    -------
    L : scipy.sparse.csr_matrix, (V, V), float64
        Symmetric positive semi-definite (``-igl.cotmatrix`` for plain ``"cotan"``),
        ``L @ 1 = 0``, dimensionless. For ``"intrinsic"`` every off-diagonal entry is
        <= 0 (an M-matrix: discrete maximum principle) and the sparsity pattern may
        connect vertices that share no mesh edge (flipped, intrinsic edges); on a mesh
        that is already Delaunay without needles or strips it equals the cotangent
        Laplacian.
    """
    return laplacian(
        mesh,
        kind,
        "lumped",
        mollify_factor=mollify_factor,
        necks=necks,
        backend=backend,
        _mass=False,
    )[0]


def laplacian(
    mesh: SketchMesh,
    kind: str = "intrinsic",
    mass: str = "lumped",
    *,
    mollify_factor: float = DEFAULT_MOLLIFY_FACTOR,
    necks: str | None = None,
    backend: str = "auto",
    _mass: bool = True,
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """The stiffness Laplacian and the mass matrix that goes with it, ``(L, M)``, like
    ``robust_laplacian.mesh_laplacian(V, F)`` (the same sign: ``L = -igl.cotmatrix``).
    :func:`laplacian_matrix` returns ``L`` alone.

    ``"intrinsic"`` with the lumped mass returns the intrinsic (mollified) triangles'
    lumped mass (a third of the incident intrinsic areas; its total exceeds the mesh
    area by the mollification, 0.2 % on the densest corpus sketch); with ``mass="full"``
    the consistent mass of the mesh's own triangles (:func:`mass_matrix`). ``"cotan"``
    returns :func:`cotan_laplacian` and :func:`mass_matrix` of kind ``mass``. The neck
    wires (``necks="widen"``) add no mass. ``backend``: see :func:`laplacian_matrix`.
    """
    necks = _check_kind(kind, necks)
    if backend not in INTRINSIC_BACKENDS:
        raise SketchError(
            f"laplacian: backend must be one of {INTRINSIC_BACKENDS}, got {backend!r}"
        )
    if mass not in ("lumped", "full"):
        raise SketchError(f"mass_matrix: kind must be 'lumped' or 'full', got {mass!r}")
    if kind == "cotan":
        L = cotan_laplacian(mesh)
        M = mass_matrix(mesh, mass) if _mass else None
    else:
        L, M = _intrinsic(mesh, mollify_factor, backend)
        if mass == "full" and _mass:
            M = mass_matrix(mesh, "full")
    if necks == "widen":
        from .necks import neck_wires

        L = (L + neck_wires(mesh)).tocsr()
    return L, M  # type: ignore[return-value]


#: :func:`laplacian` under a name that parameters called ``laplacian`` do not shadow.
_laplacian_and_mass = laplacian


def mass_matrix(mesh: SketchMesh, kind: str = "lumped") -> sp.csr_matrix:
    """Finite-element mass matrix.

    Parameters
    ----------
    mesh : SketchMesh
    kind : {"lumped", "full"}
        ``"lumped"``: diagonal, a third of the area of the incident triangles
        (barycentric lumping); ``"full"``: the consistent P1 mass matrix
        (``area / 12 * [[2, 1, 1], [1, 2, 1], [1, 1, 2]]`` per triangle).

    Returns
    -------
    M : scipy.sparse.csr_matrix, (V, V), sketch units squared
        Symmetric positive definite on vertices that belong to a triangle;
        ``1 @ M @ 1`` is the mesh area.
    """
    v, t = _mesh_arrays(mesh)
    area = 0.5 * _double_areas(v, t)
    n = len(v)
    if kind == "lumped":
        d = np.bincount(t.ravel(), weights=np.repeat(area / 3.0, 3), minlength=n)
        return sp.diags(d).tocsr()
    if kind == "full":
        rows = np.repeat(t, 3, axis=1).ravel()
        cols = np.tile(t, (1, 3)).ravel()
        local = np.array([2.0, 1, 1, 1, 2, 1, 1, 1, 2]) / 12.0
        vals = (area[:, None] * local[None, :]).ravel()
        return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
    raise SketchError(f"mass_matrix: kind must be 'lumped' or 'full', got {kind!r}")


def _boundary_vertex_mask(mesh: SketchMesh, n: int) -> np.ndarray:
    mask = np.zeros(n, dtype=bool)
    loops = getattr(mesh, "boundary_loops", None)
    if loops:
        mask[np.concatenate(loops)] = True
    else:  # recompute from the triangles
        _, t = _mesh_arrays(mesh)
        e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
        uniq, cnt = np.unique(e, axis=0, return_counts=True)
        mask[uniq[cnt == 1].ravel()] = True
    return mask


#: Shift of the shift-invert iteration, as a multiple of ``-1 / area`` of each block (the
#: Neumann eigenvalues of a domain of area ``A`` start at ``lambda_1 <= 10.65 / A``,
#: Szegő-Weinberger): far enough from 0 that ``L - sigma M`` stays well conditioned on
#: the meshes of real sketches (masses spanning 15 orders of magnitude), close enough
#: that the low eigenvalues are well separated after the inversion.
_SIGMA_PER_AREA = 0.1
#: Blocks up to this size (or 4 k) are solved densely.
_DENSE_MAX = 400


def _block_sigma(M: sp.spmatrix, sigma: float | None) -> float:
    if sigma is not None:
        return float(sigma)
    area = float(M.sum())
    return -_SIGMA_PER_AREA / area


def _dense_block(
    L: sp.spmatrix, M: sp.spmatrix, k: int, sigma: float, deflate: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """``k`` smallest pairs of one block by dense shift-invert: with ``L - sigma M = R^T R``
    (Cholesky), the eigenvalues of ``C = R^-T M R^-1`` are ``1 / (lambda - sigma)``."""
    n = L.shape[0]
    Ld, Md = L.toarray(), M.toarray()
    R = None
    for _ in range(6):
        try:
            R = sla.cholesky(Ld - sigma * Md, lower=False, check_finite=False)
            break
        except sla.LinAlgError:
            sigma *= 10.0  # round-off made L - sigma M indefinite: shift further
    if R is None:
        raise AlphaContoursError(
            "the Laplacian block is not positive semi-definite (Cholesky failed)",
            stage="operators",
        )
    Rinv = sla.solve_triangular(R, np.eye(n), lower=False, check_finite=False)
    C = Rinv.T @ (Md @ Rinv)
    if deflate is not None:  # project R @ 1 out: the exact zero mode, handled by the caller
        y0 = R @ deflate
        y0 /= np.linalg.norm(y0)
        Cy = C @ y0
        C -= np.outer(Cy, y0) + np.outer(y0, Cy) - (y0 @ Cy) * np.outer(y0, y0)
    C = 0.5 * (C + C.T)
    mu, y = sla.eigh(C, subset_by_index=[n - k, n - 1], check_finite=False)
    mu, y = mu[::-1], y[:, ::-1]
    return sigma + 1.0 / mu, Rinv @ y


def _sparse_block(
    L: sp.spmatrix,
    M: sp.spmatrix,
    k: int,
    sigma: float,
    deflate: np.ndarray | None,
    lumped: bool,
    tol: float,
) -> tuple[np.ndarray, np.ndarray]:
    """``k`` smallest pairs of one block by shift-invert Lanczos: ``(L - sigma M)^-1 M`` is
    self-adjoint in the ``M`` inner product, its largest eigenvalues are ``1 / (lambda -
    sigma)``. One sparse ``L D L^T`` factorisation of ``L - sigma M`` (SPD), solved by the
    compiled core (:class:`~alphacontours._eigensolver.LDLFactor`); the Lanczos iteration
    with full re-orthogonalisation and thick restarts of
    :func:`~alphacontours._eigensolver.largest_eigenpairs`. ARPACK (the same operator)
    when that iteration breaks down."""
    n = L.shape[0]
    factor = LDLFactor((L - sigma * M).tocsc())
    q = factor.order  # run the iteration in the factor's order: no permutation per solve
    if q is None:
        q = np.arange(n)
        solve_q = factor.solve
    else:
        solve_q = factor.solve_ordered
    if lumped:
        md = np.asarray(M.diagonal(), dtype=np.float64)[q][:, None]

        def mul_m(X: np.ndarray) -> np.ndarray:
            return md * X

    else:
        Mc = M.tocsr()[q][:, q].tocsr()

        def mul_m(X: np.ndarray) -> np.ndarray:
            return Mc @ X

    def apply(X: np.ndarray) -> np.ndarray:
        return solve_q(mul_m(X))

    project = None
    if deflate is not None:  # M-orthogonal projection off the constant (exact zero mode)
        u = deflate[q][:, None]
        mu_ = mul_m(u)[:, 0] / float(u[:, 0] @ mul_m(u)[:, 0])

        def project(X: np.ndarray) -> np.ndarray:
            return X - u * (mu_ @ X)

    try:
        theta, xq = largest_eigenpairs(
            apply, mul_m, n, k, project=project, tol=tol if tol > 0 else 1e-12
        )
        x = np.empty_like(xq)
        x[q] = xq
        return sigma + 1.0 / theta, x
    except LanczosBreakdown:
        pass
    # ARPACK's shift-invert mode on the same operator, OP = P (L - sigma M)^-1 M
    ncv = min(n, max(2 * k + 1, 20))

    def solve(b: np.ndarray) -> np.ndarray:
        z = solve_q(np.ravel(b)[:, None])
        return (z if project is None else project(z))[:, 0]

    opinv = spla.LinearOperator((n, n), matvec=solve, dtype=np.float64)
    Mop = sp.diags(md[:, 0]).tocsr() if lumped else Mc
    Lq = L.tocsr()[q][:, q].tocsc()
    # a fixed start vector (ARPACK's default is random): the same result on every run
    v0 = np.random.default_rng(0).standard_normal(n)
    w, xq = spla.eigsh(
        Lq, k=k, M=Mop, sigma=sigma, which="LM", OPinv=opinv, ncv=ncv, tol=tol, v0=v0
    )
    x = np.empty_like(xq)
    x[q] = xq
    return w, x


def _rayleigh_ritz(
    L: sp.spmatrix, M: sp.spmatrix, x: np.ndarray, *, neumann: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Rayleigh-Ritz on the span of ``x``: the eigenpairs of ``(x^T L x, x^T M x)``.

    ``x^T L x`` is assembled edge by edge, ``sum_ij w_ij (x_i - x_j)^2`` (plus, for a
    Dirichlet block, the diagonal left by the eliminated boundary vertices), which has
    no cancellation: on meshes with cotangent weights up to ~1e7 and masses spanning 15
    orders of magnitude the shift-inverted ``sigma + 1 / mu`` is accurate to ~1e-3 for
    the smallest eigenvalues, these Rayleigh quotients to ~1e-5 (they agree across
    shifts), and they are >= 0 whenever the weights are (conforming meshes).
    """
    Lc = L.tocoo()
    upper = Lc.row < Lc.col
    r, c, wgt = Lc.row[upper], Lc.col[upper], -Lc.data[upper]
    d = x[r] - x[c]
    d *= np.sqrt(np.abs(wgt))[:, None]
    neg = wgt < 0  # (cotangent weights of non-Delaunay edges)
    if neg.any():
        dn = d[neg]
        d = d[~neg]
        K = d.T @ d - dn.T @ dn
    else:
        K = d.T @ d  # one symmetric rank-k update
    if not neumann:  # couplings to the removed (boundary) vertices
        rest = L.diagonal() - np.bincount(np.r_[r, c], weights=np.r_[wgt, wgt], minlength=len(x))
        K += (x * rest[:, None]).T @ x
    B = x.T @ (M @ x)
    K, B = 0.5 * (K + K.T), 0.5 * (B + B.T)
    try:
        w, y = sla.eigh(K, B, check_finite=False)
    except (sla.LinAlgError, ValueError):  # x rank deficient: keep the pairs as they are
        num = np.einsum("ij,ji->i", x.T, L @ x)
        return num / np.einsum("ij,ji->i", x.T, M @ x), x
    return w, x @ y


def _smallest_pairs(
    L: sp.spmatrix,
    M: sp.spmatrix,
    k: int,
    sigma: float | None,
    tol: float,
    *,
    neumann: bool,
    lumped: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """``k`` smallest pairs of ``L x = w M x`` for one connected block.

    With ``neumann``, the block's constant is an exact eigenvector (``L 1 = 0``): it is
    returned with the eigenvalue 0 exactly, and the other pairs are computed in its
    M-orthogonal complement (so they cannot come out as spurious near-zero copies).
    """
    n = L.shape[0]
    sig = _block_sigma(M, sigma)
    ws, xs = [], []
    if neumann:
        one = np.ones(n)
        ws.append(np.zeros(1))
        xs.append((one / np.sqrt(float(one @ (M @ one))))[:, None])
        k = min(k - 1, n - 1)
        deflate = one
    else:
        k = min(k, n)
        deflate = None
    if k > 0:
        m = n - (1 if neumann else 0)  # rank of the (deflated) operator
        if n <= max(_DENSE_MAX, 4 * k) or k >= m:
            w, x = _dense_block(L, M, k, sig, deflate)
        else:
            try:
                w, x = _sparse_block(L, M, k, sig, deflate, lumped, tol)
            except spla.ArpackNoConvergence:
                if n > 4000:
                    raise AlphaContoursError(
                        f"the eigensolver did not converge on a block of {n} vertices",
                        stage="operators",
                    ) from None
                w, x = _dense_block(L, M, k, sig, deflate)
        w, x = _rayleigh_ritz(L, M, x, neumann=neumann)
        ws.append(w)
        xs.append(x)
    return np.concatenate(ws), np.concatenate(xs, axis=1)


def eigenpairs(
    mesh: SketchMesh,
    k: int = 10,
    *,
    boundary: str = "neumann",
    mass: str = "lumped",
    sigma: float | None = None,
    tol: float = 0.0,
    laplacian: str = "intrinsic",
    mollify_factor: float = DEFAULT_MOLLIFY_FACTOR,
    necks: str | None = None,
    _operators: tuple[sp.spmatrix, sp.spmatrix] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Smallest eigenpairs of the Laplacian, ``L phi = lambda M phi``.

    Parameters
    ----------
    mesh : SketchMesh
    k : int, default 10
        Number of eigenpairs (all of them, with a dense solver, when ``k`` is close to the
        number of unknowns).
    boundary : {"neumann", "dirichlet"}
        ``"neumann"`` (natural, free boundary: the first eigenvalue is 0 with a constant
        eigenvector, one per connected component) or ``"dirichlet"`` (``phi = 0`` on the
        boundary vertices; the returned eigenvectors are 0 there).
    mass : {"lumped", "full"}
        Mass matrix, see :func:`mass_matrix`.
    sigma : float, optional
        Shift of the shift-invert iteration, < 0 so that ``L - sigma M`` is positive
        definite. Default ``-0.1 / area`` per connected component (the first non-zero
        Neumann eigenvalue of a domain of area ``A`` is at most ``10.65 / A``).
    tol : float, default 0
        Relative residual tolerance of the Lanczos iteration, ``||(L - sigma M)^-1 M x -
        mu x||_M <= tol * mu`` (0: 1e-12; the eigenvalues then agree with ARPACK's at
        machine precision to ~1e-14).
    laplacian : {"intrinsic", "cotan"}, default "intrinsic"
        Which Laplacian and mass (:func:`laplacian`).
    mollify_factor : float
        See :func:`laplacian`.
    necks : {"widen", "keep"}, optional
        See :func:`laplacian` (default: widen with the intrinsic Laplacian).
    _operators : (L, M), optional
        Private: :func:`laplacian` of ``mesh`` with these options, when the caller has
        built it already (:func:`alphacontours.fmaps.spectral_basis` needs ``M`` too).

    Returns
    -------
    evals : (k,) float64 array
        Ascending, in 1 / sketch units squared. Neumann: exactly 0 once per connected
        component, then positive.
    evecs : (V, k) float64 array
        ``M``-orthonormal (``evecs.T @ M @ evecs = I``), each scaled so that its
        largest-magnitude entry is positive.

    Notes
    -----
    The matrices are block diagonal over the connected components of the mesh (of its
    interior vertices for Dirichlet), and each block is solved on its own, then the
    ``k`` smallest pairs are kept. This is exact and keeps the iteration away from the
    zero eigenvalue of multiplicity "number of components" of a sketch with many islands;
    the zero modes come out as component indicators.

    Every block is solved by *shift-invert*, ``(L - sigma M)^-1 M x = x / (lambda -
    sigma)``, densely (Cholesky) for small blocks and otherwise by a Lanczos iteration
    in the ``M`` inner product (full re-orthogonalisation, seeded start: the same pairs
    on every call) on one sparse ``L D L^T`` factorisation of ``L - sigma M``
    (:mod:`alphacontours._eigensolver`; ARPACK if it breaks down). Meshes of real
    sketches have masses spanning 10 to 15 orders of magnitude (the manifold fix's
    slivers, stroke ends at needle tips) and cotangent weights up to ~1e7, where a
    direct dense ``eigh(L, M)`` (which factorises ``M``) returns garbage, including
    negative eigenvalues; the factorisation of the well-conditioned ``L - sigma M`` does
    not. For Neumann the constant of each block is an exact eigenvector (``L 1 = 0``):
    it is returned with eigenvalue 0 and the other pairs are computed in its
    M-orthogonal complement.
    """
    if boundary not in ("neumann", "dirichlet"):
        raise SketchError(f"boundary must be 'neumann' or 'dirichlet', got {boundary!r}")
    from ._progress import progress, stage

    if _operators is not None:  # (L, M) of these options, already built by the caller
        L, M = _operators
    else:
        with stage(f"Laplacian ({laplacian})"):
            L, M = _laplacian_and_mass(
                mesh, laplacian, mass, mollify_factor=mollify_factor, necks=necks
            )
    n = L.shape[0]
    if boundary == "dirichlet":
        free = ~_boundary_vertex_mask(mesh, n)
    else:
        free = np.ones(n, dtype=bool)
    idx = np.flatnonzero(free)
    Lf = L[idx][:, idx].tocsr()
    Mf = M[idx][:, idx].tocsr()
    nf = len(idx)
    if not isinstance(k, (int, np.integer)) or k < 1:
        raise SketchError(f"k must be a positive integer, got {k!r}")
    if k > nf:
        raise SketchError(f"k = {k} eigenpairs asked for, but there are only {nf} unknowns")
    if sigma is not None and not sigma < 0:
        raise SketchError(f"sigma must be negative (L - sigma M positive definite), got {sigma}")
    if mass == "lumped":
        lonely = np.flatnonzero(Mf.diagonal() <= 0)
        if len(lonely):
            raise SketchError(
                f"{len(lonely)} mesh vertices belong to no triangle (vertex {int(idx[lonely[0]])})"
            )
    # the problem is block diagonal over the connected components (of the free
    # vertices): solving each block separately keeps ARPACK away from the multiple
    # eigenvalue 0 of a many-component shape (one per component)
    n_comp, comp = connected_components(Lf, directed=False)
    order_c = np.argsort(comp, kind="stable")
    bounds = np.searchsorted(comp[order_c], np.arange(n_comp + 1))
    Lp = Lf[order_c][:, order_c].tocsr()  # blocks are contiguous after this permutation
    Mp = Mf[order_c][:, order_c].tocsr()
    neumann = boundary == "neumann"
    # largest components first (their zero modes win ties); with Neumann boundaries each
    # block has one exact zero, so only k - n_comp non-zero pairs are needed overall
    sizes = np.diff(bounds)
    block_order = np.argsort(-sizes, kind="stable")
    wanted = k - n_comp + 1 if neumann else k  # per block, the zero included
    blocks = []
    with single_threaded_blas():  # small dense blocks and sparse solves
        for c in progress(block_order, desc="eigenpairs per piece", total=len(block_order)):
            b0, b1 = int(bounds[c]), int(bounds[c + 1])
            wc, xc = _smallest_pairs(
                Lp[b0:b1, b0:b1],
                Mp[b0:b1, b0:b1],
                max(1, wanted),
                sigma,
                tol,
                neumann=neumann,
                lumped=mass == "lumped",
            )
            blocks.append((b0, b1, wc, xc))
    w_all = np.concatenate([b[2] for b in blocks])
    owner = np.concatenate([np.full(len(b[2]), i) for i, b in enumerate(blocks)])
    column = np.concatenate([np.arange(len(b[2])) for b in blocks])
    if not np.all(np.isfinite(w_all)):
        raise AlphaContoursError("non-finite eigenvalues", stage="operators")
    keep = np.argsort(w_all, kind="stable")[:k]
    w = w_all[keep]
    xp = np.zeros((nf, k))
    for j, (i, col) in enumerate(zip(owner[keep], column[keep])):
        b0, b1, _, xc = blocks[i]
        xp[b0:b1, j] = xc[:, col]
    x = np.empty_like(xp)
    x[order_c] = xp
    # M-normalise and fix the sign
    norms = np.sqrt(np.einsum("ij,ij->j", x, Mf @ x))
    x = x / norms
    pick = np.argmax(np.abs(x), axis=0)
    x = x * np.sign(x[pick, np.arange(x.shape[1])])
    evecs = np.zeros((n, k))
    evecs[idx] = x
    return w, evecs


def fiedler_vector(
    mesh: SketchMesh, *, mass: str = "lumped", laplacian: str = "intrinsic"
) -> np.ndarray:
    """Fiedler vector: the eigenvector of the second smallest Neumann eigenvalue.

    Parameters
    ----------
    mesh : SketchMesh
    mass : {"lumped", "full"}

    Returns
    -------
    (V,) float64 array
        ``M``-normalised, largest-magnitude entry positive. On a shape with several
        connected components the second eigenvalue is 0 too and the vector is piecewise
        constant (it separates components), as for graphs.
    """
    return eigenpairs(mesh, 2, mass=mass, laplacian=laplacian)[1][:, 1]


def restrict_to_strokes(mesh: SketchMesh, f: np.ndarray) -> list[np.ndarray]:
    """Restrict a vertex function to the strokes (paper: functions on the sketch).

    Parameters
    ----------
    mesh : SketchMesh
    f : (V,) or (V, m) array
        Values at the mesh vertices.

    Returns
    -------
    list of (n_i,) or (n_i, m) arrays
        ``f`` at the samples of each stroke of the shape the mesh was built from.
    """
    f = np.asarray(f)
    n = len(mesh.vertices)
    if f.ndim not in (1, 2) or f.shape[0] != n:
        raise SketchError(
            f"restrict_to_strokes: expected f of shape ({n},) or ({n}, m), got {f.shape}"
        )
    return [f[np.asarray(ids)] for ids in mesh.stroke_vertices]
