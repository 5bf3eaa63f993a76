//! The exception classes of the bindings and the mapping of core errors onto them.
//!
//! The classes live in the Python package (`alphacontours.errors`, their public home):
//! each is imported once, on first use, and cached for the life of the interpreter.
//! [`ErrorKind::Input`] becomes `SketchError` (a `ValueError`); precision and internal
//! failures, and panics, become `AlphaContoursError` with `.stage` and `.kind` set.

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyType};

use crate::{Error, ErrorKind};

static ALPHA_CONTOURS_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static SKETCH_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// Why a guarded core call failed.
pub(super) enum Failure {
    Core(Error),
    Panic {
        stage: &'static str,
        message: String,
    },
}

/// An instance of `alphacontours.errors.SketchError` (for [`ErrorKind::Input`]) or
/// `AlphaContoursError` (the other kinds), with `.stage` and `.kind`, as a `PyErr`.
pub(super) fn python_error(
    py: Python<'_>,
    kind: ErrorKind,
    message: String,
    stage: Option<&str>,
) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let (cell, name) = match kind {
            ErrorKind::Input => (&SKETCH_ERROR, "SketchError"),
            _ => (&ALPHA_CONTOURS_ERROR, "AlphaContoursError"),
        };
        let cls = cell.import(py, "alphacontours.errors", name)?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("stage", stage)?;
        kwargs.set_item("kind", kind.as_str())?;
        Ok(PyErr::from_value(
            cls.call((message.as_str(),), Some(&kwargs))?,
        ))
    };
    // If the Python package itself is broken, report that error instead.
    build().unwrap_or_else(|e| e)
}

/// A `SketchError` (bad input or option value) with `message`.
pub(super) fn sketch_error(py: Python<'_>, message: String) -> PyErr {
    python_error(py, ErrorKind::Input, message, None)
}

/// An internal `AlphaContoursError` of `stage`: `"internal error in stage '<stage>': ..."`.
pub(super) fn internal_error(py: Python<'_>, stage: &str, message: &str) -> PyErr {
    python_error(
        py,
        ErrorKind::Internal,
        format!("internal error in stage '{stage}': {message}"),
        Some(stage),
    )
}

pub(super) fn to_pyerr(py: Python<'_>, failure: Failure) -> PyErr {
    match failure {
        Failure::Core(err) => {
            let stage = err.stage().map(|s| s.as_str());
            python_error(py, err.kind(), err.to_string(), stage)
        }
        Failure::Panic { stage, message } => internal_error(py, stage, &message),
    }
}
