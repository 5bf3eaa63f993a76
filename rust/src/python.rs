//! The Python extension module `alphacontours._core` (built by maturin with the `python`
//! feature). Conversion only: numpy arrays and Python values in, core types through the
//! stage functions, numpy arrays and plain Python values out. The public Python API lives
//! in `python/alphacontours/`; the options are converted and checked here ([`options`]).
//!
//! Every call into the core
//! - runs on a worker thread (reused by the next call) while the calling thread waits
//!   with the GIL released
//!   (`Python::detach`), waking every [`POLL`] to run the Python signal handlers
//!   (`check_signals`): Ctrl-C (SIGINT) raises `KeyboardInterrupt` within that delay even
//!   during a long computation. The interrupted computation cannot be stopped from
//!   outside; its thread is left to finish in the background and its result is dropped,
//! - is wrapped in `catch_unwind`: a Rust panic becomes `AlphaContoursError("internal error
//!   in stage '<stage>': <panic message>")` instead of aborting the interpreter (also a
//!   panic on one of the core's own helper threads, which reaches the caller as the
//!   payload "a scoped thread panicked": the original message is reported instead),
//! - maps input errors to `alphacontours.errors.SketchError` and the other kinds to
//!   `alphacontours.errors.AlphaContoursError` with `.stage` and `.kind` set ([`errors`]:
//!   the classes are imported once from the Python package, so there is a single
//!   exception family).

use std::any::Any;
use std::cell::{Cell, RefCell};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{channel, sync_channel, Receiver, RecvTimeoutError, SendError, Sender};
use std::sync::{Mutex, Once};
use std::time::Duration;

use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::geom::{Point, Polyline, Stroke};
use crate::options::{ShapeOptions, Step};
use crate::shape::Contour;
use crate::stage::{self, Stage};
use crate::{alpha, bem, io, mesh, pipeline, preprocess, validate, ErrorKind};

mod errors;
mod operators;
mod options;
mod sparse;

use errors::{internal_error, python_error, sketch_error, to_pyerr, Failure};
use options::{options_to_dict, Preset, Wrap};

// ---------------------------------------------------------------------------------------
// Errors and panics
// ---------------------------------------------------------------------------------------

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
/// raised promptly; the worker then finishes in the background and its result is
/// dropped. The workers are reused from call to call ([`IDLE`]).
fn run<T, F>(py: Python<'_>, stage: &'static str, f: F) -> PyResult<T>
where
    T: Send + 'static,
    F: Send + 'static + FnOnce() -> crate::Result<T>,
{
    let (tx, mut rx) = sync_channel(1);
    let job: Job = Box::new(move |back_to_pool: &mut dyn FnMut()| {
        let result = guarded(stage, f);
        // idle again before the caller wakes up, so that its next call finds this thread
        back_to_pool();
        // the receiver is gone when the caller was interrupted: nothing to do then
        let _ = tx.send(result);
    });
    submit(job).map_err(|e| {
        python_error(
            py,
            ErrorKind::Internal,
            format!("cannot start a worker thread for stage '{stage}': {e}"),
            Some(stage),
        )
    })?;
    loop {
        let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match got {
            Ok(result) => return result.map_err(|failure| to_pyerr(py, failure)),
            // KeyboardInterrupt (or a handler's exception): the worker is left to finish
            Err(RecvTimeoutError::Timeout) => py.check_signals()?,
            Err(RecvTimeoutError::Disconnected) => {
                return Err(internal_error(
                    py,
                    stage,
                    "the worker thread ended without a result",
                ))
            }
        }
    }
}

/// A core call for a worker thread; it calls its argument (which returns the thread to
/// the pool of idle workers) once its result is ready.
type Job = Box<dyn FnOnce(&mut dyn FnMut()) + Send>;

/// The idle worker threads (the sending ends of their job queues) and the process they
/// belong to. Reusing a worker instead of starting a thread per call saves the thread's
/// start and exit (a 64 MiB stack mapped and unmapped, the allocator's thread heap set
/// up and torn down: 0.1 to 0.3 ms per call, more on a loaded machine, where a new
/// thread also waits for its first time slice). After a `fork` the threads are gone:
/// the pool of the parent is then discarded. The lock is only ever tried: when it is
/// taken, a new thread is started (or a finished one exits) instead of waiting.
static IDLE: Mutex<(u32, Vec<Sender<Job>>)> = Mutex::new((0, Vec::new()));

/// Idle workers kept at most (a worker finishing when the pool is full exits).
const MAX_IDLE: usize = 4;

/// Run `job` on an idle worker thread, or on a new one.
fn submit(job: Job) -> std::io::Result<()> {
    let idle = IDLE.try_lock().ok().and_then(|mut pool| {
        let pid = std::process::id();
        if pool.0 != pid {
            *pool = (pid, Vec::new());
        }
        pool.1.pop()
    });
    // a worker whose queue is closed has exited: start a new one
    let job = match idle {
        Some(worker) => match worker.send(job) {
            Ok(()) => return Ok(()),
            Err(SendError(job)) => job,
        },
        None => job,
    };
    let (tx, rx) = channel::<Job>();
    tx.send(job).expect("the receiver is alive");
    std::thread::Builder::new()
        .name("alphacontours-worker".to_string())
        .stack_size(WORKER_STACK)
        .spawn(move || worker_loop(rx, tx))?;
    Ok(())
}

/// A pooled worker: run the jobs of `rx`; `me` is its own queue, handed back to [`IDLE`]
/// after each job (the thread exits when the pool is full or busy).
fn worker_loop(rx: Receiver<Job>, me: Sender<Job>) {
    while let Ok(job) = rx.recv() {
        let mut pooled = false;
        job(&mut || {
            if let Ok(mut pool) = IDLE.try_lock() {
                if pool.0 == std::process::id() && pool.1.len() < MAX_IDLE {
                    pool.1.push(me.clone());
                    pooled = true;
                }
            }
        });
        if !pooled {
            break;
        }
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

/// An `(n, 2)` float64 array owning the points' buffer (no copy, and no reshaped view of
/// a flat array: one array object per polyline).
fn points_to_array<'py>(py: Python<'py>, points: Vec<Point>) -> PyResult<Bound<'py, PyAny>> {
    let n = points.len();
    let arr = numpy::ndarray::Array2::from_shape_vec((n, 2), points.into_flattened())
        .map_err(|e| internal_error(py, "output", &format!("points to an array: {e}")))?;
    Ok(PyArray2::from_owned_array(py, arr).into_any())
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

/// `options` (an `alphacontours.options.ShapeOptions`; `None`: the paper preset) with
/// the absolute resampling step `step` when given.
fn shape_options(options: Option<Wrap<ShapeOptions>>, step: Option<f64>) -> ShapeOptions {
    let mut opts = options.map_or_else(ShapeOptions::paper, |w| w.0);
    if let Some(h) = step {
        opts.preprocess.step = Step::Absolute(h);
    }
    opts
}

/// Preprocess strokes with `options.preprocess` (and the absolute step `step` when
/// given): `(curves, step, warnings)`.
#[pyfunction]
#[pyo3(name = "preprocess")]
#[pyo3(signature = (strokes, closed = None, clusters = None, *, step = None, options = None))]
fn py_preprocess<'py>(
    py: Python<'py>,
    strokes: Vec<PyReadonlyArray2<'py, f64>>,
    closed: Option<Vec<bool>>,
    clusters: Option<Vec<i64>>,
    step: Option<f64>,
    options: Option<Wrap<ShapeOptions>>,
) -> PyResult<(Bound<'py, PyList>, f64, Vec<String>)> {
    let strokes = strokes_from_py(py, &strokes, closed, clusters)?;
    let opts = shape_options(options, step).preprocess;
    let out = run(py, "preprocess", move || {
        preprocess::preprocess(&strokes, &opts)
    })?;
    Ok((polylines_to_list(py, out.curves)?, out.step, out.warnings))
}

/// The options of preset `name` (`"paper"` or `"original"`) as nested dicts with the
/// fields of `alphacontours.options.ShapeOptions`.
#[pyfunction]
#[pyo3(name = "shape_options_preset")]
fn py_shape_options_preset(py: Python<'_>, name: Wrap<Preset>) -> PyResult<Bound<'_, PyDict>> {
    options_to_dict(py, &name.0.options())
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

/// The whole pipeline with `options` (an `alphacontours.options.ShapeOptions`; `None`:
/// the paper preset), the alpha radius `alpha` (`None`: automatic) and the absolute
/// resampling step `step` when given; `preprocess=False` takes the strokes as
/// preprocessed curves. Returns a dict (see `_core.pyi`).
#[pyfunction]
#[pyo3(name = "alpha_contours")]
#[pyo3(signature = (
    strokes, closed = None, clusters = None, *, alpha = None, step = None, options = None,
    preprocess = true,
))]
#[allow(clippy::too_many_arguments)]
fn py_alpha_contours<'py>(
    py: Python<'py>,
    strokes: Vec<PyReadonlyArray2<'py, f64>>,
    closed: Option<Vec<bool>>,
    clusters: Option<Vec<i64>>,
    alpha: Option<f64>,
    step: Option<f64>,
    options: Option<Wrap<ShapeOptions>>,
    preprocess: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let strokes = strokes_from_py(py, &strokes, closed, clusters)?;
    let opts = shape_options(options, step).with_alpha(alpha);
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
    let work = PyDict::new(py);
    for (name, count) in shape.work {
        if name == "alpha_used_bits" {
            work.set_item("alpha_used", f64::from_bits(count))?;
        } else {
            work.set_item(name, count)?;
        }
    }
    out.set_item("work", work)?;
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

/// The mesh of a shape (`mesh::triangulate_shape`): a dict with `vertices` (V, 2)
/// float64, `triangles` (F, 3) int64 (counter-clockwise), `sample_vertex` (int64, the
/// mesh vertex of every stroke sample of the concatenated strokes, -1 outside the
/// shape), `loops` and `loop_offsets` (int64, the boundary loops concatenated), `info`.
#[pyfunction]
#[pyo3(name = "triangulate_shape")]
#[pyo3(signature = (contours, strokes, merge_tol = 1e-12, conforming = true,
    max_conforming_rounds = 12, min_angle = None, max_area = None, min_area = None,
    max_vertices = None))]
#[allow(clippy::too_many_arguments)]
fn py_triangulate_shape<'py>(
    py: Python<'py>,
    contours: Vec<PyReadonlyArray2<'py, f64>>,
    strokes: Vec<PyReadonlyArray2<'py, f64>>,
    merge_tol: f64,
    conforming: bool,
    max_conforming_rounds: usize,
    min_angle: Option<f64>,
    max_area: Option<f64>,
    min_area: Option<f64>,
    max_vertices: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let contours = polylines_from_arrays(py, &contours)?;
    let strokes = polylines_from_arrays(py, &strokes)?;
    let opts = mesh::MeshOptions {
        merge_tol,
        conforming,
        max_conforming_rounds,
        min_angle,
        max_area,
        min_area,
        max_vertices: max_vertices.unwrap_or(usize::MAX),
    };
    let m = run(py, "triangulate", move || {
        mesh::triangulate_shape(&contours, &strokes, &opts)
    })?;
    let out = PyDict::new(py);
    out.set_item("vertices", points_to_array(py, m.vertices)?)?;
    let nt = m.triangles.len();
    let tris: Vec<i64> = m.triangles.iter().flatten().map(|&i| i as i64).collect();
    out.set_item("triangles", PyArray1::from_vec(py, tris).reshape([nt, 3])?)?;
    let sv: Vec<i64> = m
        .sample_vertex
        .iter()
        .map(|&v| if v == u32::MAX { -1 } else { v as i64 })
        .collect();
    out.set_item("sample_vertex", PyArray1::from_vec(py, sv))?;
    let mut offsets = vec![0i64];
    let mut flat = Vec::new();
    for lp in &m.boundary_loops {
        flat.extend(lp.iter().map(|&i| i as i64));
        offsets.push(flat.len() as i64);
    }
    out.set_item("loops", PyArray1::from_vec(py, flat))?;
    out.set_item("loop_offsets", PyArray1::from_vec(py, offsets))?;
    let i = &m.info;
    let info = PyDict::new(py);
    info.set_item("merged_points", i.merged_points)?;
    info.set_item("split_segments", i.split_segments)?;
    info.set_item("crossings", i.crossings)?;
    info.set_item("dropped_segments", i.dropped_segments)?;
    info.set_item("conforming_points", i.conforming_points)?;
    info.set_item("conforming_rounds", i.conforming_rounds)?;
    info.set_item("obtuse_boundary_edges", i.obtuse_boundary_edges)?;
    info.set_item("steiner_points", i.steiner_points)?;
    info.set_item("refinement_complete", i.refinement_complete)?;
    info.set_item("outside_samples", i.outside_samples)?;
    out.set_item("info", info)?;
    Ok(out)
}

/// The cleaned planar straight-line graph of a shape (`mesh::pslg::build_pslg`) at
/// tolerance `tol` (sketch units): a dict with `points` (P, 2), `segments` (E, 2) int64
/// (oriented as the contours were), `sample_vertex` (int64) and `info`.
#[pyfunction]
#[pyo3(name = "shape_pslg")]
fn py_shape_pslg<'py>(
    py: Python<'py>,
    contours: Vec<PyReadonlyArray2<'py, f64>>,
    strokes: Vec<PyReadonlyArray2<'py, f64>>,
    tol: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let contours = polylines_from_arrays(py, &contours)?;
    let samples: Vec<Point> = polylines_from_arrays(py, &strokes)?
        .into_iter()
        .flatten()
        .collect();
    let (pslg, info) = run(py, "triangulate", move || {
        let mut info = mesh::MeshInfo::default();
        let pslg = mesh::pslg::build_pslg(&contours, &samples, tol, &mut info)?;
        Ok((pslg, info))
    })?;
    let out = PyDict::new(py);
    out.set_item("points", points_to_array(py, pslg.points)?)?;
    let ne = pslg.segments.len();
    let segs: Vec<i64> = pslg.segments.iter().flatten().map(|&i| i as i64).collect();
    out.set_item("segments", PyArray1::from_vec(py, segs).reshape([ne, 2])?)?;
    let sv: Vec<i64> = pslg.sample_vertex.iter().map(|&i| i as i64).collect();
    out.set_item("sample_vertex", PyArray1::from_vec(py, sv))?;
    let d = PyDict::new(py);
    d.set_item("merged_points", info.merged_points)?;
    d.set_item("split_segments", info.split_segments)?;
    d.set_item("crossings", info.crossings)?;
    d.set_item("dropped_segments", info.dropped_segments)?;
    out.set_item("info", d)?;
    Ok(out)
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

/// The relative tolerances of the core (`crate::tolerance`), by name.
fn tolerances(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    use crate::tolerance as t;
    let d = PyDict::new(py);
    d.set_item("snap", t::SNAP)?;
    d.set_item("intersection_merge", t::INTERSECTION_MERGE)?;
    d.set_item("on_stroke", t::ON_STROKE)?;
    d.set_item("validation", t::VALIDATION)?;
    d.set_item("validation_ulps", t::VALIDATION_ULPS)?;
    d.set_item("mesh_merge", t::MESH_MERGE)?;
    d.set_item("mesh_ulps", t::MESH_ULPS)?;
    Ok(d)
}

/// The mesher's point-merging tolerance in sketch units (`tolerance::mesh_tolerance`):
/// `merge_tol` of the diagonal `diag`, at least 1e3 units in the last place of `scale`.
#[pyfunction]
#[pyo3(name = "mesh_tolerance")]
#[pyo3(signature = (diag, scale, merge_tol = crate::tolerance::MESH_MERGE))]
fn py_mesh_tolerance(diag: f64, scale: f64, merge_tol: f64) -> f64 {
    crate::tolerance::mesh_tolerance(diag, scale, merge_tol)
}

/// The most threads the core's stages use: `ALPHACONTOURS_THREADS` if it is a positive
/// integer, else the machine's available parallelism (`parallel::max_threads`).
#[pyfunction]
#[pyo3(name = "max_threads")]
fn py_max_threads() -> usize {
    crate::parallel::max_threads()
}

/// Helper threads the core has started in this process (`parallel::helper_threads_started`;
/// 0 with `ALPHACONTOURS_THREADS=1`): for tests.
#[pyfunction]
fn _helper_threads_started() -> usize {
    crate::parallel::helper_threads_started()
}

/// Fetch numpy's C API (what the first array the core returns would do): called by the
/// command line while a Ctrl-C still ends it quietly, because fetching it runs Python code
/// (numpy's version check), where a `KeyboardInterrupt` would become a panic.
#[pyfunction]
fn _load_numpy_api(py: Python<'_>) -> usize {
    numpy::PyArray1::<f64>::zeros(py, 0, false).len()
}

#[pymodule]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    install_panic_hook();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("STAGES", pyo3::types::PyTuple::new(m.py(), stage::STAGES)?)?;
    m.add("TOLERANCES", tolerances(m.py())?)?;
    m.add_function(wrap_pyfunction!(py_mesh_tolerance, m)?)?;
    m.add_function(wrap_pyfunction!(py_read_sketch, m)?)?;
    m.add_function(wrap_pyfunction!(py_read_svg_str, m)?)?;
    m.add_function(wrap_pyfunction!(py_read_scap_str, m)?)?;
    m.add_function(wrap_pyfunction!(py_preprocess, m)?)?;
    m.add_function(wrap_pyfunction!(py_shape_options_preset, m)?)?;
    m.add_function(wrap_pyfunction!(py_automatic_alpha, m)?)?;
    m.add_function(wrap_pyfunction!(py_alpha_contours, m)?)?;
    m.add_function(wrap_pyfunction!(py_contains_points, m)?)?;
    m.add_function(wrap_pyfunction!(py_validate_shape, m)?)?;
    m.add_function(wrap_pyfunction!(py_layer_potentials, m)?)?;
    m.add_function(wrap_pyfunction!(py_triangulate_shape, m)?)?;
    m.add_function(wrap_pyfunction!(operators::py_intrinsic_laplacian, m)?)?;
    m.add_function(wrap_pyfunction!(py_shape_pslg, m)?)?;
    m.add_function(wrap_pyfunction!(py_max_threads, m)?)?;
    m.add_function(wrap_pyfunction!(_helper_threads_started, m)?)?;
    m.add_function(wrap_pyfunction!(_load_numpy_api, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add_class::<sparse::PyLdlFactor>()?;
    m.add_function(wrap_pyfunction!(sparse::py_minimum_degree_order, m)?)?;
    Ok(())
}
