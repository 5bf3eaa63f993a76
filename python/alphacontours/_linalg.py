"""Sparse linear-algebra helpers shared by the operators and the applications (heat,
harmonic interpolation, ARAP): one factorisation routine, one connected-components
routine, so that every module solves and splits systems the same way."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components


def factorise_spd(A: sp.spmatrix) -> Callable[[np.ndarray], np.ndarray]:
    """A solver ``b -> x`` of ``A x = b`` for a sparse symmetric positive definite ``A``.

    SuperLU with a symmetric fill-reducing ordering (``MMD_AT_PLUS_A``) and no pivoting
    off the diagonal (``diag_pivot_thresh=0``): the factorisation of an SPD matrix, done
    once; each call of the returned function is two triangular solves. ``b`` may be
    ``(n,)`` or ``(n, k)``.
    """
    return spla.splu(
        sp.csc_matrix(A),
        permc_spec="MMD_AT_PLUS_A",
        diag_pivot_thresh=0.0,
        options={"SymmetricMode": True},
    ).solve


def graph_components(L: sp.spmatrix) -> tuple[int, np.ndarray]:
    """Connected components of the graph of the non-zero off-diagonal entries of ``L``.

    Returns ``(n_components, label)`` with ``label[i]`` in ``[0, n_components)`` for each
    row; an isolated row (a vertex in no triangle) is its own component. Entries that are
    exactly zero (``eliminate_zeros``) do not connect.
    """
    A = sp.csr_matrix(L, copy=True)
    A.data = np.abs(A.data)
    A.eliminate_zeros()
    n, label = connected_components(A, directed=False)
    return int(n), label


__all__ = ["factorise_spd", "graph_components"]


def single_threaded_blas() -> Any:
    """A context in which BLAS runs on one thread (``threadpoolctl``), restored after.

    For work made of many tiny dense products or one-vector triangular solves (ZoomOut,
    the Steklov extension), where waking BLAS threads costs more than the work on a busy
    machine (measured: 38 ms per ``fmap_from_pointwise`` call with 2 threads under a load
    of 10). No thread count is assumed anywhere else: BLAS keeps its own default.
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")
