//! The frame the pipeline computes in: relative to a rounded centre of the sketch's
//! bounding box ([`frame_origin`]), then back to the input's frame, with a retry in the
//! input's own frame when the local one cannot resolve the sketch.

use crate::geom::{bbox_diagonal, dist, sub, Point, Polyline, Stroke};
use crate::shape::SketchShape;
use crate::stage::Stage;
use crate::{Error, ErrorKind, Result};

/// `compute(strokes)` in the local frame of [`frame_origin`], translated back by
/// [`in_input_frame`] (which may call `compute` again on the strokes as given).
/// `manifold_eps`: see [`precision_is_tight`].
pub(crate) fn strokes_in_local_frame(
    strokes: &[Stroke],
    manifold_eps: f64,
    compute: impl Fn(&[Stroke]) -> Result<SketchShape>,
) -> Result<SketchShape> {
    let origin = frame_origin(strokes.iter().flat_map(|s| s.points.iter()));
    let local: Vec<Stroke> = strokes
        .iter()
        .map(|s| Stroke {
            points: s.points.iter().map(|&p| sub(p, origin)).collect(),
            closed: s.closed,
            cluster: s.cluster,
        })
        .collect();
    let shape = compute(&local);
    drop(local);
    let diag =
        crate::geom::bbox(strokes.iter().map(|s| &s.points)).map_or(0.0, |(lo, hi)| dist(lo, hi));
    let risky = precision_is_tight(origin, diag, manifold_eps);
    in_input_frame(shape, origin, risky, || compute(strokes))
}

/// `compute(curves)` in the local frame of [`frame_origin`], translated back by
/// [`in_input_frame`] (which may call `compute` again on the input as given).
pub(crate) fn curves_in_local_frame(
    mut curves: Vec<Polyline>,
    manifold_eps: f64,
    compute: impl Fn(Vec<Polyline>) -> Result<SketchShape>,
) -> Result<SketchShape> {
    let origin = frame_origin(curves.iter().flatten());
    let risky = precision_is_tight(origin, bbox_diagonal(&curves), manifold_eps);
    // a copy in the input frame, for the fallbacks (see `in_input_frame`)
    let copy = (origin != [0.0, 0.0]).then(|| curves.clone());
    shift_curves(&mut curves, origin);
    let local = compute(curves);
    in_input_frame(local, origin, risky, || compute(copy.unwrap_or_default()))
}

/// `local`, the result computed relative to `origin`, in the input's frame: a shape is
/// translated back ([`back_to_input_frame`]), a failure retried there
/// ([`retry_in_input_frame`]); `recompute()` computes in the input's own frame.
fn in_input_frame(
    local: Result<SketchShape>,
    origin: Point,
    precision_is_tight: bool,
    recompute: impl FnOnce() -> Result<SketchShape>,
) -> Result<SketchShape> {
    match local {
        Ok(shape) => back_to_input_frame(shape, origin, precision_is_tight, recompute),
        Err(err) => retry_in_input_frame(err, origin, recompute),
    }
}

/// After a failure relative to `origin`: if a stage failed for lack of resolution
/// ([`ErrorKind::Precision`]; not an input error, nor an internal error, which is a bug
/// to see), the shape computed in the input's own frame
/// when that succeeds, else the first error. The frame decides where the floating-point
/// resolution is finest: a sketch whose details lie near the input's origin but far from
/// its bounding-box centre (a tiny drawing at the end of a stroke 10^10 units long) can
/// only be resolved in the input frame. (In that frame the shape is valid, but not
/// bit-identical under translation of the input.)
fn retry_in_input_frame(
    err: Error,
    origin: Point,
    in_input_frame: impl FnOnce() -> Result<SketchShape>,
) -> Result<SketchShape> {
    match err {
        Error::Stage {
            kind: ErrorKind::Precision,
            ..
        } if origin != [0.0, 0.0] => in_input_frame().map_err(|_| err),
        other => Err(other),
    }
}

/// A shape computed relative to `origin`, translated back. When the sketch is so small
/// for its distance from the origin that the manifold fix's offsets come within 1e4 units
/// in the last place of the coordinates, the translated shape is validated, and if the
/// translation broke it, `in_input_frame()` (the shape computed in the input's own frame)
/// is returned instead.
fn back_to_input_frame(
    mut shape: SketchShape,
    origin: Point,
    precision_is_tight: bool,
    in_input_frame: impl FnOnce() -> Result<SketchShape>,
) -> Result<SketchShape> {
    if origin == [0.0, 0.0] {
        return Ok(shape);
    }
    shape.translate(origin);
    if precision_is_tight {
        let tol = crate::validate::default_tolerance_of(&shape.strokes);
        let rep = crate::validate::validate(&shape.contours, &shape.strokes, tol);
        if !rep.is_valid() {
            let other = in_input_frame()?;
            let tol = crate::validate::default_tolerance_of(&other.strokes);
            if crate::validate::validate(&other.contours, &other.strokes, tol).is_valid() {
                return Ok(other);
            }
            let diag = bbox_diagonal(&shape.strokes);
            return Err(Error::precision(
                Stage::Contours,
                format!(
                    "the sketch ({diag:e} units across) is too small for its distance from the \
                     origin ({:e}, {:e}): its shape cannot be represented at the resolution of \
                     its coordinates (translate it nearer the origin)",
                    origin[0], origin[1]
                ),
            ));
        }
    }
    Ok(shape)
}

/// The manifold fix's offsets (`manifold_eps * diag`) are within 1e4 units in the last
/// place of coordinates at `origin` (then [`back_to_input_frame`] validates, and the
/// callers keep a copy of their input for it).
fn precision_is_tight(origin: Point, diag: f64, manifold_eps: f64) -> bool {
    let far = origin[0].abs().max(origin[1].abs()) + diag;
    origin != [0.0, 0.0] && far * f64::EPSILON * 1e4 > manifold_eps * diag
}

/// The origin of the frame the pipeline computes in: the centre of the finite points'
/// bounding box, rounded to a multiple of `q`, the largest power of two not above
/// 1/1024 of the box's diagonal (`[0, 0]` for an empty or degenerate box).
///
/// Far from the origin (a drawing at x ~ 1e6) the constructed points (crossings, circle
/// crossings, offsets) then keep their relative precision. The rounding makes the choice
/// commute with the exact transformations: a sketch translated by a multiple of `q`
/// (integers, for a sketch larger than 1024 units), rotated by a multiple of 90 degrees
/// about the origin or scaled by a power of two has its origin transformed the same way,
/// so on grid coordinates (where the subtraction is exact) the pipeline sees exactly the
/// same local input and the shapes agree to rounding.
pub fn frame_origin<'a>(points: impl Iterator<Item = &'a Point>) -> Point {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in points {
        if p[0].is_finite() && p[1].is_finite() {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
    }
    let diag = (hi[0] - lo[0]).hypot(hi[1] - lo[1]);
    if !(diag.is_finite() && diag > 0.0) {
        return [0.0, 0.0];
    }
    let q = (diag / 1024.0).log2().floor().exp2();
    if !(q.is_finite() && q > 0.0) {
        return [0.0, 0.0];
    }
    // `round` is symmetric under negation (halves away from zero), as the 90-degree
    // rotations need.
    let centre = |k: usize| ((0.5 * lo[k] + 0.5 * hi[k]) / q).round() * q;
    [centre(0), centre(1)]
}

/// Translate `curves` by `-origin`.
fn shift_curves(curves: &mut [Polyline], origin: Point) {
    if origin != [0.0, 0.0] {
        for p in curves.iter_mut().flatten() {
            *p = sub(*p, origin);
        }
    }
}
