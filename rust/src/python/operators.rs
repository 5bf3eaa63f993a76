//! `_core.intrinsic_laplacian`: the bindings of [`crate::operators::intrinsic_laplacian`]
//! (the package's default Laplacian, `operators.py`).

use numpy::{PyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::sketch_error;
use super::{points_from_array, run};
use crate::operators::{intrinsic_laplacian, Outcome};

/// CSR indices as numpy's default sparse index type when they fit (int32, as scipy picks
/// for matrices of this size), int64 otherwise.
fn index_array<'py>(py: Python<'py>, v: Vec<usize>) -> Bound<'py, PyAny> {
    if v.iter().all(|&x| x <= i32::MAX as usize) {
        PyArray1::from_vec(py, v.into_iter().map(|x| x as i32).collect()).into_any()
    } else {
        PyArray1::from_vec(py, v.into_iter().map(|x| x as i64).collect()).into_any()
    }
}

/// The intrinsic Delaunay Laplacian with intrinsic mollification (`rust/src/operators`)
/// of a mesh with `vertices` (V, 2) float64 and `triangles` (F, 3) int64: a dict with
/// `indptr`, `indices` (int32, or int64 when needed), `data` (float64) of `L` in CSR form,
/// `mass` (V,) float64 (the lumped mass), `flips`, `mollify_eps`, `cover_edges`; or with
/// `unsupported` (the reason, a str) for a mesh this implementation does not handle.
#[pyfunction]
#[pyo3(name = "intrinsic_laplacian")]
#[pyo3(signature = (vertices, triangles, mollify_factor))]
pub(super) fn py_intrinsic_laplacian<'py>(
    py: Python<'py>,
    vertices: PyReadonlyArray2<'py, f64>,
    triangles: PyReadonlyArray2<'py, i64>,
    mollify_factor: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let v = points_from_array(&vertices)
        .ok_or_else(|| sketch_error(py, "vertices: expected a (V, 2) array".into()))?;
    if triangles.shape()[1] != 3 {
        return Err(sketch_error(
            py,
            "triangles: expected an (F, 3) array".into(),
        ));
    }
    let t: Vec<[usize; 3]> = triangles
        .as_array()
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2]].map(|x| usize::try_from(x).unwrap_or(usize::MAX)))
        .collect();
    let outcome: Outcome = run(py, "operators", move || {
        intrinsic_laplacian(&v, &t, mollify_factor)
    })?;
    let out = PyDict::new(py);
    match outcome {
        Ok(l) => {
            out.set_item("indptr", index_array(py, l.indptr))?;
            out.set_item("indices", index_array(py, l.indices))?;
            out.set_item("data", PyArray1::from_vec(py, l.data))?;
            out.set_item("mass", PyArray1::from_vec(py, l.mass))?;
            out.set_item("flips", l.flips)?;
            out.set_item("mollify_eps", l.mollify_eps)?;
            out.set_item("cover_edges", l.cover_edges)?;
        }
        Err(why) => out.set_item("unsupported", why.to_string())?,
    }
    Ok(out)
}
