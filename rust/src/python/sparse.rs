//! `_core.LdlFactor`: the bindings of [`crate::sparse::LdlFactor`] (a sparse `L D L^T`
//! factor solved for blocks of right-hand sides; used by the package's `_eigensolver`),
//! and `_core.minimum_degree_order` ([`crate::sparse::order`], SuperLU's
//! `MMD_AT_PLUS_A` order).

use numpy::PyUntypedArrayMethods;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use super::errors::{sketch_error, to_pyerr};
use super::guarded;
use crate::sparse::factor::ldl_numeric;
use crate::sparse::order::minimum_degree_order;
use crate::sparse::LdlFactor;

/// The stage named by errors of these calls.
const STAGE: &str = "operators";

fn indices(py: Python<'_>, name: &str, a: &PyReadonlyArray1<'_, i64>) -> PyResult<Vec<usize>> {
    a.as_array()
        .iter()
        .map(|&v| usize::try_from(v))
        .collect::<Result<Vec<usize>, _>>()
        .map_err(|_| sketch_error(py, format!("{name} has a negative entry")))
}

/// SuperLU's `MMD_AT_PLUS_A` elimination order of the `n x n` matrix with compressed
/// sparse column pattern `indptr`, `indices` (int64; canonical: sorted row indices, no
/// duplicates, as SciPy's `spilu` makes it): `order[k]` is the row and column eliminated
/// `k`-th, `numpy.argsort(perm_c)` of `spilu(A, permc_spec="MMD_AT_PLUS_A",
/// options={"SymmetricMode": True}).perm_c`. `SketchError` for an inconsistent pattern
/// (checked before anything is allocated for it).
#[pyfunction]
#[pyo3(name = "minimum_degree_order")]
pub(super) fn py_minimum_degree_order<'py>(
    py: Python<'py>,
    indptr: PyReadonlyArray1<'py, i64>,
    indices_: PyReadonlyArray1<'py, i64>,
    n: usize,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    if indptr.len() != n.saturating_add(1) {
        return Err(sketch_error(
            py,
            format!(
                "minimum_degree_order: indptr has {} entries, expected n + 1 = {}",
                indptr.len(),
                n.saturating_add(1)
            ),
        ));
    }
    let p = indices(py, "minimum_degree_order: indptr", &indptr)?;
    let i = indices(py, "minimum_degree_order: indices", &indices_)?;
    let result = py.detach(move || guarded(STAGE, || minimum_degree_order(n, &p, &i)));
    let order = result.map_err(|f| to_pyerr(py, f))?;
    Ok(PyArray1::from_vec(
        py,
        order.into_iter().map(|v| v as i64).collect(),
    ))
}

/// A CSC matrix's arrays as the core takes them: `indptr` and `indices` checked
/// non-negative, `data` copied.
fn csc_arrays(
    py: Python<'_>,
    indptr: &PyReadonlyArray1<'_, i64>,
    indices_: &PyReadonlyArray1<'_, i64>,
    data: &PyReadonlyArray1<'_, f64>,
) -> PyResult<(Vec<usize>, Vec<usize>, Vec<f64>)> {
    Ok((
        indices(py, "LdlFactor: indptr", indptr)?,
        indices(py, "LdlFactor: indices", indices_)?,
        data.as_array().to_vec(),
    ))
}

/// A sparse `L D L^T` factor: `L` unit lower triangular in CSC form (`indptr`,
/// `indices`, `data`; entries on or above the diagonal are ignored), `D = diag(d)`.
#[pyclass(name = "LdlFactor", module = "alphacontours._core", frozen)]
pub(super) struct PyLdlFactor {
    inner: LdlFactor,
}

#[pymethods]
impl PyLdlFactor {
    #[new]
    fn new(
        py: Python<'_>,
        indptr: PyReadonlyArray1<'_, i64>,
        indices_: PyReadonlyArray1<'_, i64>,
        data: PyReadonlyArray1<'_, f64>,
        d: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Self> {
        let (p, i, x) = csc_arrays(py, &indptr, &indices_, &data)?;
        let d = d.as_array().to_vec();
        let inner = LdlFactor::new(p, i, x, d)
            .map_err(|e| to_pyerr(py, super::errors::Failure::Core(e)))?;
        Ok(PyLdlFactor { inner })
    }

    /// The factor of `A[perm][:, perm] = L D L^T` for a symmetric positive definite `A`
    /// in CSC form with both triangles stored (`indptr`, `indices`, `perm` int64, `data`
    /// float64; `perm[new] = old`). `SketchError` for inconsistent arrays or a pivot that
    /// is not positive.
    #[staticmethod]
    fn factorize(
        py: Python<'_>,
        indptr: PyReadonlyArray1<'_, i64>,
        indices_: PyReadonlyArray1<'_, i64>,
        data: PyReadonlyArray1<'_, f64>,
        perm: PyReadonlyArray1<'_, i64>,
    ) -> PyResult<Self> {
        let (p, i, x) = csc_arrays(py, &indptr, &indices_, &data)?;
        let q = indices(py, "LdlFactor: perm", &perm)?;
        let n = q.len();
        let result = py.detach(move || guarded(STAGE, || ldl_numeric(n, &p, &i, &x, &q)));
        let inner = result.map_err(|f| to_pyerr(py, f))?;
        Ok(PyLdlFactor { inner })
    }

    /// Stored entries of `L`.
    #[getter]
    fn nnz(&self) -> usize {
        self.inner.nnz()
    }

    /// The order `n`.
    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }

    /// `(L D L^T)^-1 B` for an `(n, m)` float64 array `B` (a new C-ordered array).
    fn solve<'py>(
        &self,
        py: Python<'py>,
        b: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let shape = b.shape();
        let (n, m) = (shape[0], shape[1]);
        if n != self.inner.n() {
            return Err(sketch_error(
                py,
                format!("LdlFactor.solve: expected {} rows, got {n}", self.inner.n()),
            ));
        }
        let mut y: Vec<f64> = match b.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => b.as_array().iter().copied().collect(),
        };
        let inner = &self.inner;
        let result = py.detach(move || guarded(STAGE, || inner.solve(&mut y, m)).map(|()| y));
        let y = result.map_err(|f| to_pyerr(py, f))?;
        PyArray1::from_vec(py, y).reshape([n, m])
    }
}
