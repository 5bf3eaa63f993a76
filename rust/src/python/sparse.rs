//! `_core.LdlFactor`: the bindings of [`crate::sparse::LdlFactor`] (a sparse `L D L^T`
//! factor solved for blocks of right-hand sides; used by the package's `_eigensolver`).

use numpy::PyUntypedArrayMethods;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use super::errors::{sketch_error, to_pyerr};
use super::guarded;
use crate::sparse::factor::ldl_numeric;
use crate::sparse::LdlFactor;

/// The stage named by errors of these calls.
const STAGE: &str = "operators";

fn indices(py: Python<'_>, name: &str, a: &PyReadonlyArray1<'_, i64>) -> PyResult<Vec<usize>> {
    a.as_array()
        .iter()
        .map(|&v| usize::try_from(v))
        .collect::<Result<Vec<usize>, _>>()
        .map_err(|_| sketch_error(py, format!("LdlFactor: {name} has a negative entry")))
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
        indices(py, "indptr", indptr)?,
        indices(py, "indices", indices_)?,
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
        let q = indices(py, "perm", &perm)?;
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
