//! The Python extension module `alphacontours._core` (built by maturin with the `python`
//! feature). Conversion only: numpy arrays and Python values in, core types through the
//! stage functions, numpy arrays and plain Python values out. The public Python API lives
//! in `python/alphacontours/` and validates its arguments before calling here.
//!
//! Every call into the core
//! - runs on a worker thread while the calling thread waits with the GIL released
//!   (`Python::detach`), waking every [`POLL`] to run the Python signal handlers
//!   (`check_signals`): Ctrl-C (SIGINT) raises `KeyboardInterrupt` within that delay even
//!   during a long computation. The interrupted computation cannot be stopped from
//!   outside; its thread is left to finish in the background and its result is dropped,
//! - is wrapped in `catch_unwind`: a Rust panic becomes `AlphaContoursError("internal error
//!   in stage '<stage>': <panic message>")` instead of aborting the interpreter (also a
//!   panic on one of the core's own helper threads, which reaches the caller as the
//!   payload "a scoped thread panicked": the original message is reported instead),
//! - maps [`Error::Input`] to `alphacontours.errors.SketchError` and [`Error::Stage`] to
//!   `alphacontours.errors.AlphaContoursError` with `.stage` set. The exception classes are
//!   imported from the Python package, so there is a single exception family.

use std::any::Any;
use std::cell::{Cell, RefCell};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, RecvTimeoutError};
use std::sync::{Mutex, Once};
use std::time::Duration;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::geom::{Point, Polyline, Stroke};
use crate::options::{
    BallDistance, BallGeometry, BallOptions, GapOptions, GapRule, GapTargets, ManifoldOptions,
    PreprocessOptions, ShapeOptions, Step,
};
use crate::shape::Contour;
use crate::stage::{self, Stage};
use crate::{alpha, bem, io, pipeline, preprocess, validate, Error};

// ---------------------------------------------------------------------------------------
// Errors and panics
// ---------------------------------------------------------------------------------------

/// Why a guarded core call failed.
enum Failure {
    Core(Error),
    Panic {
        stage: &'static str,
        message: String,
    },
}

thread_local! {
    /// Set while this thread runs a guarded core call: the panic hook stays silent then.
    static GUARDED: Cell<bool> = const { Cell::new(false) };
    /// Where the last guarded panic happened (`file:line`), recorded by the hook.
    static PANIC_LOCATION: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Number of guarded calls running (on any thread). While it is positive, a panic on a
/// thread that is not itself guarded (a helper thread of the core: `std::thread::scope`
/// in the stages) is recorded in [`HELPER_PANIC`] instead of being printed: it reaches the
/// guarded caller as "a scoped thread panicked".
static ACTIVE: AtomicUsize = AtomicUsize::new(0);
/// First helper-thread panic (`message (at file:line)`) since it was last taken.
static HELPER_PANIC: Mutex<Option<String>> = Mutex::new(None);

/// How often a waiting call runs the Python signal handlers.
const POLL: Duration = Duration::from_millis(50);
/// Stack of the worker threads: the default 2 MiB of spawned threads is smaller than the
/// 8 MiB main thread the core was written for (usvg recursion on deeply nested groups).
const WORKER_STACK: usize = 64 << 20;

/// Install (once per process) a panic hook that records the location of panics raised
/// inside guarded calls instead of printing them; other panics go to the previous hook.
fn install_panic_hook() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let location = info
                .location()
                .map(|l| format!("{}:{}", l.file(), l.line()));
            if GUARDED.with(Cell::get) {
                PANIC_LOCATION.with(|p| *p.borrow_mut() = location);
            } else if ACTIVE.load(Ordering::SeqCst) > 0 {
                let mut message = panic_message(info.payload());
                if let Some(location) = location {
                    message = format!("{message} (at {location})");
                }
                if let Ok(mut slot) = HELPER_PANIC.lock() {
                    slot.get_or_insert(message);
                }
            } else {
                previous(info);
            }
        }));
    });
}

fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".to_string()
    }
}

/// Run `f` (a core call of stage `stage`), turning a panic into a [`Failure::Panic`].
fn guarded<T>(stage: &'static str, f: impl FnOnce() -> crate::Result<T>) -> Result<T, Failure> {
    GUARDED.with(|g| g.set(true));
    stage::reset_stage();
    ACTIVE.fetch_add(1, Ordering::SeqCst);
    let result = catch_unwind(AssertUnwindSafe(f));
    ACTIVE.fetch_sub(1, Ordering::SeqCst);
    GUARDED.with(|g| g.set(false));
    match result {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(err)) => Err(Failure::Core(err)),
        Err(payload) => {
            let mut message = panic_message(payload.as_ref());
            let helper = HELPER_PANIC.lock().ok().and_then(|mut p| p.take());
            match helper {
                // the panic happened on a helper thread: report the original
                Some(original) if message.contains("scoped thread panicked") => {
                    message = original;
                }
                _ => {
                    if let Some(location) = PANIC_LOCATION.with(|p| p.borrow_mut().take()) {
                        message = format!("{message} (at {location})");
                    }
                }
            }
            // the pipeline records the stage it is in: name that one, not the entry point
            let stage = stage::current_stage().map_or(stage, Stage::as_str);
            Err(Failure::Panic { stage, message })
        }
    }
}

/// Run a core call of stage `stage` on a worker thread, panics caught, errors mapped. The
/// calling thread waits with the GIL released and runs the Python signal handlers every
/// [`POLL`], so a `KeyboardInterrupt` (or any exception a signal handler raises) is
/// raised promptly; the worker is then detached and its result dropped.
fn run<T, F>(py: Python<'_>, stage: &'static str, f: F) -> PyResult<T>
where
    T: Send + 'static,
    F: Send + 'static + FnOnce() -> crate::Result<T>,
{
    let (tx, mut rx) = sync_channel(1);
    let spawned = std::thread::Builder::new()
        .name(format!("alphacontours-{stage}"))
        .stack_size(WORKER_STACK)
        .spawn(move || {
            // the receiver is gone when the caller was interrupted: nothing to do then
            let _ = tx.send(guarded(stage, f));
        });
    let worker = spawned.map_err(|e| {
        python_error(
            py,
            "AlphaContoursError",
            format!("cannot start a worker thread for stage '{stage}': {e}"),
            Some(stage),
        )
    })?;
    loop {
        let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match got {
            Ok(result) => {
                let _ = worker.join();
                return result.map_err(|failure| to_pyerr(py, failure));
            }
            // KeyboardInterrupt (or a handler's exception): the worker is detached
            Err(RecvTimeoutError::Timeout) => py.check_signals()?,
            Err(RecvTimeoutError::Disconnected) => {
                let _ = worker.join();
                return Err(python_error(
                    py,
                    "AlphaContoursError",
                    format!("internal error in stage '{stage}': the worker thread ended without a result"),
                    Some(stage),
                ));
            }
        }
    }
}

/// An instance of `alphacontours.errors.<class>(message, stage=stage)` as a `PyErr`.
fn python_error(py: Python<'_>, class: &str, message: String, stage: Option<&str>) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let cls = py.import("alphacontours.errors")?.getattr(class)?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("stage", stage)?;
        let exc = cls.call((message.as_str(),), Some(&kwargs))?;
        Ok(PyErr::from_value(exc))
    };
    // If the Python package itself is broken, report that error instead.
    build().unwrap_or_else(|e| e)
}

/// The value of option `name` named `value` among `options`, or a `SketchError`
/// listing them (`"name: expected 'a' or 'b', got \"value\""`).
fn choice<T: Copy>(py: Python<'_>, name: &str, value: &str, options: &[(&str, T)]) -> PyResult<T> {
    options
        .iter()
        .find(|(k, _)| *k == value)
        .map(|&(_, v)| v)
        .ok_or_else(|| {
            let names: Vec<String> = options.iter().map(|(k, _)| format!("'{k}'")).collect();
            sketch_error(
                py,
                format!("{name}: expected {}, got {value:?}", names.join(" or ")),
            )
        })
}

fn sketch_error(py: Python<'_>, message: String) -> PyErr {
    python_error(py, "SketchError", message, None)
}

fn to_pyerr(py: Python<'_>, failure: Failure) -> PyErr {
    match failure {
        Failure::Core(err @ Error::Input { .. }) => {
            python_error(py, "SketchError", err.to_string(), None)
        }
        Failure::Core(err @ Error::Stage { stage, .. }) => {
            python_error(py, "AlphaContoursError", err.to_string(), Some(stage))
        }
        Failure::Panic { stage, message } => python_error(
            py,
            "AlphaContoursError",
            format!("internal error in stage '{stage}': {message}"),
            Some(stage),
        ),
    }
}

// ---------------------------------------------------------------------------------------
// Conversions
// ---------------------------------------------------------------------------------------

/// Read an `(n, 2)` float64 array (any strides) into points, zero-copy on the numpy side.
fn points_from_array(a: &PyReadonlyArray2<'_, f64>) -> Option<Vec<Point>> {
    if a.shape()[1] != 2 {
        return None;
    }
    Some(match a.as_slice() {
        Ok(flat) => flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
        Err(_) => a
            .as_array()
            .rows()
            .into_iter()
            .map(|r| [r[0], r[1]])
            .collect(),
    })
}

fn polylines_from_arrays(
    py: Python<'_>,
    arrays: &[PyReadonlyArray2<'_, f64>],
) -> PyResult<Vec<Polyline>> {
    arrays
        .iter()
        .enumerate()
        .map(|(i, a)| {
            points_from_array(a).ok_or_else(|| {
                let s = a.shape();
                sketch_error(
                    py,
                    format!(
                        "stroke {i}: expected an (n, 2) array, got shape ({}, {})",
                        s[0], s[1]
                    ),
                )
            })
        })
        .collect()
}

fn strokes_from_py(
    py: Python<'_>,
    arrays: &[PyReadonlyArray2<'_, f64>],
    closed: Option<Vec<bool>>,
    clusters: Option<Vec<i64>>,
) -> PyResult<Vec<Stroke>> {
    let n = arrays.len();
    let closed = closed.unwrap_or_else(|| vec![false; n]);
    let clusters = clusters.unwrap_or_else(|| vec![-1; n]);
    if closed.len() != n || clusters.len() != n {
        return Err(sketch_error(
            py,
            format!(
                "expected one closed flag and one cluster id per stroke ({n}), got {} and {}",
                closed.len(),
                clusters.len()
            ),
        ));
    }
    Ok(polylines_from_arrays(py, arrays)?
        .into_iter()
        .zip(closed)
        .zip(clusters)
        .map(|((points, closed), cluster)| Stroke {
            points,
            closed,
            cluster,
        })
        .collect())
}

fn contours_from_py(
    py: Python<'_>,
    arrays: &[PyReadonlyArray2<'_, f64>],
    exterior: Option<Vec<bool>>,
) -> PyResult<Vec<Contour>> {
    let exterior = exterior.unwrap_or_else(|| vec![true; arrays.len()]);
    if exterior.len() != arrays.len() {
        return Err(sketch_error(
            py,
            format!(
                "expected one exterior flag per contour ({}), got {}",
                arrays.len(),
                exterior.len()
            ),
        ));
    }
    Ok(polylines_from_arrays(py, arrays)?
        .into_iter()
        .zip(exterior)
        .map(|(points, exterior)| Contour { exterior, points })
        .collect())
}

fn points_to_array<'py>(py: Python<'py>, points: Vec<Point>) -> PyResult<Bound<'py, PyAny>> {
    let n = points.len();
    Ok(PyArray1::from_vec(py, points.into_flattened())
        .reshape([n, 2])?
        .into_any())
}

fn polylines_to_list<'py>(py: Python<'py>, polys: Vec<Polyline>) -> PyResult<Bound<'py, PyList>> {
    let arrays = polys
        .into_iter()
        .map(|p| points_to_array(py, p))
        .collect::<PyResult<Vec<_>>>()?;
    PyList::new(py, arrays)
}

type StrokeLists<'py> = (Bound<'py, PyList>, Vec<bool>, Vec<i64>);

fn strokes_to_py(py: Python<'_>, strokes: Vec<Stroke>) -> PyResult<StrokeLists<'_>> {
    let closed = strokes.iter().map(|s| s.closed).collect();
    let clusters = strokes.iter().map(|s| s.cluster).collect();
    let arrays = polylines_to_list(py, strokes.into_iter().map(|s| s.points).collect())?;
    Ok((arrays, closed, clusters))
}

/// Fields the bindings do not expose (added later to the core) keep their defaults.
#[allow(clippy::needless_update)]
fn preprocess_options(
    step: Step,
    merge_tol: f64,
    split_sharp_angles: bool,
    split_self_intersections: bool,
    insert_intersections: bool,
    corner_angle: Option<f64>,
    preset: &str,
) -> Result<PreprocessOptions, String> {
    let base = match preset {
        "paper" => PreprocessOptions::default(),
        // the original MATLAB pipeline (strokes taken as open, every piece with <= 2 edges
        // dropped, no densification), at the given step (4 units unless set)
        "original" => PreprocessOptions::original(match step {
            Step::Absolute(h) => h,
            Step::BBoxFraction(_) => 4.0,
        }),
        other => {
            return Err(format!(
                "preprocessing: expected 'paper' or 'original', got {other:?}"
            ))
        }
    };
    Ok(PreprocessOptions {
        step: if preset == "original" {
            base.step
        } else {
            step
        },
        merge_tol,
        split_sharp_angles,
        split_self_intersections,
        insert_intersections,
        corner_angle_deg: match corner_angle {
            // "default": the preset's rule (25 degrees for "paper", off for "original")
            None => base.corner_angle_deg,
            // a negative angle turns the rule off
            Some(a) if a < 0.0 => None,
            Some(a) => Some(a),
        },
        ..base
    })
}

fn step_option(step_abs: Option<f64>, step_frac: f64) -> Step {
    match step_abs {
        Some(h) => Step::Absolute(h),
        None => Step::BBoxFraction(step_frac),
    }
}

// ---------------------------------------------------------------------------------------
// Functions
// ---------------------------------------------------------------------------------------

/// Read a sketch file (`.svg`, `.scap`, `.m`, `_curves.m`): `(strokes, closed, clusters)`.
#[pyfunction]
#[pyo3(name = "read_sketch")]
fn py_read_sketch(py: Python<'_>, path: PathBuf) -> PyResult<StrokeLists<'_>> {
    let strokes = run(py, "io", move || io::read_path(&path))?;
    strokes_to_py(py, strokes)
}

/// Parse SVG text; `file` names the source in error messages.
#[pyfunction]
#[pyo3(name = "read_svg_str")]
#[pyo3(signature = (text, file = String::new()))]
fn py_read_svg_str(py: Python<'_>, text: String, file: String) -> PyResult<StrokeLists<'_>> {
    let strokes = run(py, "io", move || io::svg::read_svg_str(&text, &file))?;
    strokes_to_py(py, strokes)
}

/// Parse `.scap` text; `file` names the source in error messages.
#[pyfunction]
#[pyo3(name = "read_scap_str")]
#[pyo3(signature = (text, file = String::new()))]
fn py_read_scap_str(py: Python<'_>, text: String, file: String) -> PyResult<StrokeLists<'_>> {
    let strokes = run(py, "io", move || io::scap::read_scap_str(&text, &file))?;
    strokes_to_py(py, strokes)
}

/// Preprocess strokes: `(curves, step, warnings)`.
#[pyfunction]
#[pyo3(name = "preprocess")]
#[pyo3(signature = (
    strokes, closed = None, clusters = None, *, step_abs = None, step_frac = 0.005,
    merge_tol = 1e-10, split_sharp_angles = true, split_self_intersections = true,
    insert_intersections = true, preprocessing = "paper", corner_angle = None,
))]
#[allow(clippy::too_many_arguments)]
fn py_preprocess<'py>(
    py: Python<'py>,
    strokes: Vec<PyReadonlyArray2<'py, f64>>,
    closed: Option<Vec<bool>>,
    clusters: Option<Vec<i64>>,
    step_abs: Option<f64>,
    step_frac: f64,
    merge_tol: f64,
    split_sharp_angles: bool,
    split_self_intersections: bool,
    insert_intersections: bool,
    preprocessing: &str,
    corner_angle: Option<f64>,
) -> PyResult<(Bound<'py, PyList>, f64, Vec<String>)> {
    let strokes = strokes_from_py(py, &strokes, closed, clusters)?;
    let opts = preprocess_options(
        step_option(step_abs, step_frac),
        merge_tol,
        split_sharp_angles,
        split_self_intersections,
        insert_intersections,
        corner_angle,
        preprocessing,
    )
    .map_err(|m| sketch_error(py, m))?;
    let out = run(py, "preprocess", move || {
        preprocess::preprocess(&strokes, &opts)
    })?;
    Ok((polylines_to_list(py, out.curves)?, out.step, out.warnings))
}

/// The automatic alpha of preprocessed curves (sketch units).
#[pyfunction]
#[pyo3(name = "automatic_alpha")]
fn py_automatic_alpha<'py>(
    py: Python<'py>,
    curves: Vec<PyReadonlyArray2<'py, f64>>,
) -> PyResult<f64> {
    let curves = polylines_from_arrays(py, &curves)?;
    run(py, "alpha", move || Ok(alpha::automatic_alpha(&curves)))
}

/// The whole pipeline; returns a dict (see `_core.pyi`).
#[pyfunction]
#[pyo3(name = "alpha_contours")]
#[pyo3(signature = (
    strokes, closed = None, clusters = None, *, alpha = None, step = None, step_frac = 0.005,
    gap_rule = "paper", ball_distance = "segments", manifold_eps = 1e-5, merge_tol = 1e-10,
    split_sharp_angles = true, split_self_intersections = true, insert_intersections = true,
    preprocess = true, gap_targets = "continuous", preprocessing = "paper",
    corner_angle = None, ball_geometry = "input",
))]
#[allow(clippy::too_many_arguments)]
fn py_alpha_contours<'py>(
    py: Python<'py>,
    strokes: Vec<PyReadonlyArray2<'py, f64>>,
    closed: Option<Vec<bool>>,
    clusters: Option<Vec<i64>>,
    alpha: Option<f64>,
    step: Option<f64>,
    step_frac: f64,
    gap_rule: &str,
    ball_distance: &str,
    manifold_eps: f64,
    merge_tol: f64,
    split_sharp_angles: bool,
    split_self_intersections: bool,
    insert_intersections: bool,
    preprocess: bool,
    gap_targets: &str,
    preprocessing: &str,
    corner_angle: Option<f64>,
    ball_geometry: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let ball_geometry = choice(
        py,
        "ball_geometry",
        ball_geometry,
        &[
            ("input", BallGeometry::Input),
            ("samples", BallGeometry::Samples),
        ],
    )?;
    let gap_targets = choice(
        py,
        "gap_targets",
        gap_targets,
        &[
            ("continuous", GapTargets::Continuous),
            ("samples", GapTargets::Samples),
        ],
    )?;
    let gap_rule = choice(
        py,
        "gap_rule",
        gap_rule,
        &[
            ("paper", GapRule::PerComponent),
            ("original", GapRule::TwoPerEndpoint),
        ],
    )?;
    let ball_distance = choice(
        py,
        "ball_distance",
        ball_distance,
        &[
            ("segments", BallDistance::Segments),
            ("vertices", BallDistance::Vertices),
        ],
    )?;
    let strokes = strokes_from_py(py, &strokes, closed, clusters)?;
    let opts = ShapeOptions {
        alpha,
        preprocess: preprocess_options(
            step_option(step, step_frac),
            merge_tol,
            split_sharp_angles,
            split_self_intersections,
            insert_intersections,
            corner_angle,
            preprocessing,
        )
        .map_err(|m| sketch_error(py, m))?,
        gaps: GapOptions {
            rule: gap_rule,
            targets: gap_targets,
        },
        ball: BallOptions {
            distance: ball_distance,
            geometry: ball_geometry,
        },
        manifold: ManifoldOptions { eps: manifold_eps },
        ..ShapeOptions::default()
    };
    let shape = run(py, "pipeline", move || {
        if preprocess {
            pipeline::alpha_contours(&strokes, &opts)
        } else {
            let curves = strokes.iter().map(|s| s.to_polyline()).collect();
            pipeline::alpha_contours_from_curves(curves, &opts)
        }
    })?;

    let out = PyDict::new(py);
    out.set_item("alpha", shape.alpha)?;
    out.set_item("step", shape.step)?;
    out.set_item("strokes", polylines_to_list(py, shape.strokes)?)?;
    let contours = shape
        .contours
        .into_iter()
        .map(|c| {
            let kind = if c.exterior { "exterior" } else { "interior" };
            Ok((kind, points_to_array(py, c.points)?))
        })
        .collect::<PyResult<Vec<_>>>()?;
    out.set_item("contours", contours)?;
    let m = shape.gap_segments.len();
    let flat: Vec<f64> = shape.gap_segments.into_iter().flatten().flatten().collect();
    out.set_item(
        "gap_segments",
        PyArray1::from_vec(py, flat).reshape([m, 2, 2])?,
    )?;
    out.set_item("area", shape.area)?;
    let timings = PyDict::new(py);
    for (stage, seconds) in shape.timings {
        timings.set_item(stage, seconds)?;
    }
    out.set_item("timings", timings)?;
    out.set_item("warnings", shape.warnings)?;
    Ok(out)
}

/// Even-odd containment of `points` in the region bounded by `contours` (a point within
/// `tol` of a contour counts as inside): a bool array.
#[pyfunction]
#[pyo3(name = "contains_points")]
#[pyo3(signature = (contours, points, tol, exterior = None))]
fn py_contains_points<'py>(
    py: Python<'py>,
    contours: Vec<PyReadonlyArray2<'py, f64>>,
    points: PyReadonlyArray2<'py, f64>,
    tol: f64,
    exterior: Option<Vec<bool>>,
) -> PyResult<Bound<'py, PyArray1<bool>>> {
    let contours = contours_from_py(py, &contours, exterior)?;
    let points = polylines_from_arrays(py, std::slice::from_ref(&points))?
        .pop()
        .unwrap_or_default();
    let inside = run(py, "validate", move || {
        Ok(validate::contains_points(&contours, &points, tol))
    })?;
    Ok(PyArray1::from_vec(py, inside))
}

/// Check the output invariants of a shape (see `validate::validate`): a dict with
/// `valid`, `summary`, `intersecting_edges`, `outside_samples`, `bad_contours`.
#[pyfunction]
#[pyo3(name = "validate_shape")]
fn py_validate_shape<'py>(
    py: Python<'py>,
    contours: Vec<PyReadonlyArray2<'py, f64>>,
    exterior: Vec<bool>,
    strokes: Vec<PyReadonlyArray2<'py, f64>>,
    tol: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let contours = contours_from_py(py, &contours, Some(exterior))?;
    let strokes = polylines_from_arrays(py, &strokes)?;
    let rep = run(py, "validate", move || {
        Ok(validate::validate(&contours, &strokes, tol))
    })?;
    let out = PyDict::new(py);
    out.set_item("valid", rep.is_valid())?;
    out.set_item("summary", rep.summary())?;
    out.set_item("intersecting_edges", rep.intersecting_edges)?;
    out.set_item("outside_samples", rep.outside_samples)?;
    out.set_item("bad_contours", rep.bad_contours)?;
    Ok(out)
}

/// Exact single- and double-layer matrices of straight boundary elements (`bem`): two
/// flat float64 arrays of `m * n` entries in column-major order (reshape with
/// `order="F"` to `(m, n)`), moved to numpy without a copy.
#[pyfunction]
#[pyo3(name = "layer_potentials")]
#[pyo3(signature = (nodes, end, targets, self_targets = false, threads = 1))]
#[allow(clippy::type_complexity)]
fn py_layer_potentials<'py>(
    py: Python<'py>,
    nodes: PyReadonlyArray2<'py, f64>,
    end: PyReadonlyArray1<'py, i64>,
    targets: PyReadonlyArray2<'py, f64>,
    self_targets: bool,
    threads: usize,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
    let nodes = points_from_array(&nodes)
        .ok_or_else(|| sketch_error(py, "nodes: expected an (n, 2) array".into()))?;
    let targets = points_from_array(&targets)
        .ok_or_else(|| sketch_error(py, "targets: expected an (m, 2) array".into()))?;
    let end = end
        .as_array()
        .iter()
        .map(|&e| usize::try_from(e).unwrap_or(usize::MAX))
        .collect::<Vec<usize>>();
    let mats = run(py, "steklov", move || {
        bem::layer_potentials(&nodes, &end, &targets, self_targets, threads)
    })?;
    Ok((
        PyArray1::from_vec(py, mats.single),
        PyArray1::from_vec(py, mats.double),
    ))
}

/// Panic inside a guarded call (tests check that a panic becomes `AlphaContoursError`);
/// `helper=True`: on a helper thread of the call (`std::thread::scope`), as the stages'
/// two-thread paths would.
/// `in_stage`: a pipeline stage name (`"gaps"`, ...) entered before the panic, as the
/// pipeline does; the error must then name that stage.
#[pyfunction]
#[pyo3(signature = (message, helper = false, in_stage = None))]
fn _panic_for_tests(
    py: Python<'_>,
    message: String,
    helper: bool,
    in_stage: Option<String>,
) -> PyResult<()> {
    let stage = match in_stage.as_deref() {
        None => None,
        Some(name) => Some(Stage::from_name(name).ok_or_else(|| {
            pyo3::exceptions::PyValueError::new_err(format!(
                "in_stage: expected one of {:?}, got {name:?}",
                stage::STAGES
            ))
        })?),
    };
    run(py, "test", move || -> crate::Result<()> {
        if let Some(stage) = stage {
            stage.enter();
        }
        if helper {
            std::thread::scope(|sc| {
                sc.spawn(|| -> () { panic!("{message}") });
            });
            Ok(())
        } else {
            panic!("{message}")
        }
    })
}

#[pymodule]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    install_panic_hook();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("STAGES", pyo3::types::PyTuple::new(m.py(), stage::STAGES)?)?;
    m.add_function(wrap_pyfunction!(py_read_sketch, m)?)?;
    m.add_function(wrap_pyfunction!(py_read_svg_str, m)?)?;
    m.add_function(wrap_pyfunction!(py_read_scap_str, m)?)?;
    m.add_function(wrap_pyfunction!(py_preprocess, m)?)?;
    m.add_function(wrap_pyfunction!(py_automatic_alpha, m)?)?;
    m.add_function(wrap_pyfunction!(py_alpha_contours, m)?)?;
    m.add_function(wrap_pyfunction!(py_contains_points, m)?)?;
    m.add_function(wrap_pyfunction!(py_validate_shape, m)?)?;
    m.add_function(wrap_pyfunction!(py_layer_potentials, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    Ok(())
}
