"""The boundary-element Steklov operator of real sketch shapes is positive semi-definite.

:func:`alphacontours.steklov.sketch_steklov` (regularization at 0.05 alpha, coarsening to
the element budget, refinement of near gaps, the radius raised while the operator is not
positive semi-definite; the ``alphacontours steklov`` default) followed by
:func:`steklov_eigenpairs`, with the default budget of 3000 elements: no NaN, no eigenvalue
below ``-1e-8`` times the largest computed one, the constants (one per connected
component) the only zero modes.

The whole corpus takes about 6 minutes on 2 cores (every build is ``O(N^3)`` with
``N ~ 2,700``; every sketch passes), so by default a fixed subset (:data:`SUBSET`) runs:
two sketches on which the requested radius gives an indefinite operator
(``Body_cage_upd``, ``Hummingbird_112``: the radius is raised), one that needs no change
(``Eye05``), a TU-Berlin sketch with manifold-fix slivers (``tu-berlin/162``) and
the one that needs the largest radius (``ring_SA_cluster``: 0.38 alpha, 6 builds; until
the radius grew by half at least per build, it crept up by 2 % per build and the
operator returned was indefinite).
``ALPHACONTOURS_FULL_CORPUS=1`` runs every ``.svg`` and ``.scap`` sketch. Skipped without
``../shared``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import alphacontours as ac
from alphacontours.steklov import sketch_steklov, steklov_eigenpairs
from conftest import sketch_params

SUBSET = (
    "alphacontours-paper/Body_cage_upd.svg",
    "alphacontours-paper/Hummingbird_112.svg",
    "alphacontours-paper/Eye05.svg",
    "tu-berlin/162.svg",
    "strokestrip-examples/ring_SA_cluster.scap",
)


@pytest.mark.parametrize("path", sketch_params(SUBSET))
def test_corpus_steklov_is_positive_semidefinite(path):
    shape = ac.alpha_contours(ac.load(path))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        built = sketch_steklov(shape)
        op = built.operator
        c = op.kernel.shape[1]
        k = min(op.n, c + 10)
        w, u = steklov_eigenpairs(op, k)
    messages = [str(x.message) for x in caught]
    assert not any("not positive semi-definite" in m for m in messages), messages
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(u))
    assert w.min() >= -1e-8 * w.max(), (w.min(), w.max())
    # the constants are the only zero modes; the spectrum above them is positive
    np.testing.assert_allclose(w[:c], 0.0, atol=1e-8 * w.max())
    assert np.all(w[c:] > 1e-8 * w.max())
    # the regularization kept the bulk of the shape (largest area changes on the corpus,
    # benches/steklov_corpus.py: -13 % on Kettle_simp, 65 components sharing the 3000
    # elements; +12 % on tu-berlin/81, where the closing fills narrow gaps)
    assert abs(built.domain.area / shape.area - 1) < 0.3
