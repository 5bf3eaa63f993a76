"""Differential operators on a triangulated sketch shape (paper Sec. 5.1).

Sign convention: :func:`cotan_laplacian` returns the *stiffness* matrix ``L``, positive
semi-definite, ``L @ 1 = 0``, ``f @ L @ f = integral of |grad f|^2`` for piecewise-linear
``f``. The Laplace operator is ``Delta ~ -M^{-1} L``; eigenpairs solve the generalised
problem ``L phi = lambda M phi`` with ``lambda >= 0`` (Neumann boundary by default).
Units: ``L`` is dimensionless, ``M`` is in sketch units squared, ``lambda`` in 1 / sketch
units squared.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from .errors import AlphaContoursError, SketchError
from .mesh import SketchMesh

__all__ = [
    "cotan_laplacian",
    "eigenpairs",
    "fiedler_vector",
    "mass_matrix",
    "restrict_to_strokes",
]


def _mesh_arrays(mesh: Any) -> tuple[np.ndarray, np.ndarray]:
    """Validated ``(vertices (V, 2) float64, triangles (F, 3) int64)`` of a mesh."""
    try:
        v = np.asarray(mesh.vertices, dtype=np.float64)
        t = np.asarray(mesh.triangles)
    except AttributeError as exc:
        raise SketchError(
            f"expected a SketchMesh (with .vertices and .triangles), got {type(mesh).__name__}"
        ) from exc
    if v.ndim != 2 or v.shape[1] != 2:
        raise SketchError(f"mesh.vertices: expected shape (V, 2), got {v.shape}")
    if t.ndim != 2 or t.shape[1] != 3:
        raise SketchError(f"mesh.triangles: expected shape (F, 3), got {t.shape}")
    if not np.issubdtype(t.dtype, np.integer):
        raise SketchError(f"mesh.triangles: expected integer indices, got dtype {t.dtype}")
    if t.size and (t.min() < 0 or t.max() >= len(v)):
        raise SketchError(
            f"mesh.triangles: indices must be in [0, {len(v)}), got [{t.min()}, {t.max()}]"
        )
    if not np.all(np.isfinite(v)):
        raise SketchError("mesh.vertices: contains NaN or infinite coordinates")
    return v, t.astype(np.int64)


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


def _smallest_pairs(
    L: sp.spmatrix, M: sp.spmatrix, k: int, sigma: float | None, tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """``k`` smallest pairs of ``L x = w M x`` for one connected block."""
    n = L.shape[0]
    if n <= max(200, 3 * k):
        w, x = sla.eigh(L.toarray(), M.toarray(), subset_by_index=[0, k - 1])
        return w, x
    if sigma is None:
        sigma = -1e-8 * L.diagonal().sum() / M.diagonal().sum()
    w, x = spla.eigsh(
        L.tocsc(),
        k=k,
        M=M.tocsc(),
        sigma=sigma,
        which="LM",
        tol=tol,
        ncv=min(n, max(2 * k + 1, 20)),
    )
    return w, x


def eigenpairs(
    mesh: SketchMesh,
    k: int = 10,
    *,
    boundary: str = "neumann",
    mass: str = "lumped",
    sigma: float | None = None,
    tol: float = 0.0,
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
        Shift of the shift-invert Lanczos iteration (ARPACK ``eigsh``), < 0 so that
        ``L - sigma M`` is positive definite. Default ``-1e-8 * trace(L) / trace(M)`` per
        connected component (a tiny fraction of the largest eigenvalue's scale).
    tol : float, default 0
        ARPACK relative tolerance (0: machine precision).

    Returns
    -------
    evals : (k,) float64 array
        Ascending, in 1 / sketch units squared. Non-negative up to round-off.
    evecs : (V, k) float64 array
        ``M``-orthonormal (``evecs.T @ M @ evecs = I``), each scaled so that its
        largest-magnitude entry is positive.

    Notes
    -----
    The matrices are block diagonal over the connected components of the mesh (of its
    interior vertices for Dirichlet), and each block is solved on its own (dense
    ``eigh`` for small blocks, shift-invert ``eigsh`` otherwise), then the ``k``
    smallest pairs are kept. This is exact and avoids ARPACK stalling on the zero
    eigenvalue of multiplicity "number of components" of a sketch with many islands;
    the zero modes come out as component indicators.
    """
    if boundary not in ("neumann", "dirichlet"):
        raise SketchError(f"boundary must be 'neumann' or 'dirichlet', got {boundary!r}")
    L = cotan_laplacian(mesh)
    M = mass_matrix(mesh, mass)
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
    # the problem is block diagonal over the connected components (of the free
    # vertices): solving each block separately keeps ARPACK away from the multiple
    # eigenvalue 0 of a many-component shape (one per component)
    n_comp, comp = connected_components(Lf, directed=False)
    order_c = np.argsort(comp, kind="stable")
    bounds = np.searchsorted(comp[order_c], np.arange(n_comp + 1))
    ws, xs = [], []
    for c in range(n_comp):
        sel = order_c[bounds[c] : bounds[c + 1]]
        wc, xc = _smallest_pairs(Lf[sel][:, sel], Mf[sel][:, sel], min(k, len(sel)), sigma, tol)
        ws.append(wc)
        x_full = np.zeros((nf, len(wc)))
        x_full[sel] = xc
        xs.append(x_full)
    w = np.concatenate(ws)
    x = np.concatenate(xs, axis=1)
    keep = np.argsort(w, kind="stable")[:k]
    w, x = w[keep], x[:, keep]
    if not np.all(np.isfinite(w)):
        raise AlphaContoursError("non-finite eigenvalues", stage="operators")
    order = np.argsort(w)
    w, x = w[order], x[:, order]
    # M-normalise and fix the sign
    norms = np.sqrt(np.einsum("ij,ij->j", x, Mf @ x))
    x = x / norms
    pick = np.argmax(np.abs(x), axis=0)
    x = x * np.sign(x[pick, np.arange(x.shape[1])])
    evecs = np.zeros((n, k))
    evecs[idx] = x
    return w, evecs


def fiedler_vector(mesh: SketchMesh, *, mass: str = "lumped") -> np.ndarray:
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
    return eigenpairs(mesh, 2, mass=mass)[1][:, 1]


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
