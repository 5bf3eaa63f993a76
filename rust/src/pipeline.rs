//! The whole Alpha Contours pipeline, stage by stage, timed.

use std::cell::Cell;
use std::time::Instant;

use crate::alpha::automatic_alpha;
use crate::arrangement::Arrangement;
use crate::ball::{empty_ball_test, empty_ball_test_with_input, DeviationGrid, InputGeometry};
use crate::contours::extract_contours;
use crate::gaps::gap_segments;
use crate::geom::{add, bbox_diagonal, dist, signed_area, sub, Point, Polyline, Stroke};
#[cfg(test)]
use crate::intersect::insert_intersections;
use crate::preprocess::{preprocess, preprocess_keeping_input, EdgeSpan, PreprocessOptions};
use crate::snap::snap_curves;
use crate::{Error, Result};

/// Which gap segments to keep for each stroke endpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GapRule {
    /// The paper: the segments of minimal and maximal angle for each alpha-connected
    /// component of candidates.
    #[default]
    PerComponent,
    /// The original code: only the minimal- and maximal-angle segments per endpoint.
    TwoPerEndpoint,
}

/// Which points a gap segment may end at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GapTargets {
    /// Sketch samples, and the points where strokes leave the alpha-ball (the continuous
    /// version of the rule: insensitive to the sampling step).
    #[default]
    Continuous,
    /// Sketch samples only (the paper's definition and the original code).
    Samples,
}

/// How the empty-ball test measures the distance from a Voronoi vertex to the sketch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BallDistance {
    /// Exact distance to the sketch segments.
    #[default]
    Segments,
    /// Distance to the sketch vertices (the original code; overestimates).
    Vertices,
}

/// What the empty-ball test measures the clearance to, for the faces whose decision the
/// resampling could change (see [`crate::ball::empty_ball_test_with_input`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BallGeometry {
    /// The input strokes (the curves before resampling) and the gap segments, for the
    /// faces whose clearance to the resampled strokes is within their deviation from the
    /// input of alpha. Only with [`BallDistance::Segments`] and when the pipeline
    /// resamples (not on curves given as preprocessed).
    #[default]
    Input,
    /// The resampled strokes and the gap segments only (the paper, the original code).
    Samples,
}

/// Options of [`alpha_contours`].
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeOptions {
    /// `None`: the automatic alpha.
    pub alpha: Option<f64>,
    pub preprocess: PreprocessOptions,
    pub gap_rule: GapRule,
    pub gap_targets: GapTargets,
    pub ball_distance: BallDistance,
    pub ball_geometry: BallGeometry,
    /// Manifold-fix offset as a fraction of the bounding-box diagonal (paper: 1e-5).
    pub manifold_eps: f64,
    /// Snapping tolerance as a fraction of the bounding-box diagonal (1e-9): vertices
    /// closer than this are merged, vertices closer to a segment are inserted into it.
    pub snap_tol: f64,
}

impl Default for ShapeOptions {
    fn default() -> Self {
        ShapeOptions {
            alpha: None,
            preprocess: PreprocessOptions::default(),
            gap_rule: GapRule::default(),
            gap_targets: GapTargets::default(),
            ball_distance: BallDistance::default(),
            ball_geometry: BallGeometry::default(),
            manifold_eps: 1e-5,
            snap_tol: 1e-9,
        }
    }
}

/// One closed boundary curve of the sketch shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Contour {
    /// `true`: outer boundary of a component; `false`: boundary of a hole.
    pub exterior: bool,
    /// Vertices, first not repeated, the shape on the left (counter-clockwise for
    /// exterior contours in the x-right, y-up frame).
    pub points: Vec<Point>,
}

/// The sketch shape and everything computed on the way.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SketchShape {
    pub alpha: f64,
    /// Absolute resampling step used.
    pub step: f64,
    /// The preprocessed strokes (with intersection samples) the shape was built on.
    pub strokes: Vec<Polyline>,
    pub contours: Vec<Contour>,
    pub gap_segments: Vec<[Point; 2]>,
    /// Exterior areas minus hole areas.
    pub area: f64,
    /// Seconds per stage, in order; the last entry is `("total", ...)`.
    pub timings: Vec<(&'static str, f64)>,
    /// Notes from preprocessing (dropped strokes, ...).
    pub warnings: Vec<String>,
}

/// Raw strokes to sketch shape: preprocessing, automatic alpha (unless given),
/// intersection insertion, then [`alpha_contours_curves`].
pub fn alpha_contours(strokes: &[Stroke], opts: &ShapeOptions) -> Result<SketchShape> {
    // Everything is computed relative to the bounding-box corner (see [`frame_origin`]).
    let origin = frame_origin(strokes.iter().flat_map(|s| s.points.iter()));
    let local: Vec<Stroke> = strokes
        .iter()
        .map(|s| Stroke {
            points: s.points.iter().map(|&p| sub(p, origin)).collect(),
            closed: s.closed,
            cluster: s.cluster,
        })
        .collect();
    let shape = shape_of_strokes(&local, opts);
    drop(local);
    let diag =
        crate::geom::bbox(strokes.iter().map(|s| &s.points)).map_or(0.0, |(lo, hi)| dist(lo, hi));
    let risky = precision_is_tight(origin, diag, opts);
    in_input_frame(shape, origin, risky, || shape_of_strokes(strokes, opts))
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

/// After a failure relative to `origin`: if a stage failed (not an input error, nor an
/// internal error, which is a bug to see), the shape computed in the input's own frame
/// when that succeeds, else the first error. The frame decides where the floating-point resolution is finest: a sketch whose details
/// lie near the input's origin but far from its bounding-box centre (a tiny drawing at the
/// end of a stroke 10^10 units long) can only be resolved in the input frame. (In that
/// frame the shape is valid, but not bit-identical under translation of the input.)
fn retry_in_input_frame(
    err: Error,
    origin: Point,
    in_input_frame: impl FnOnce() -> Result<SketchShape>,
) -> Result<SketchShape> {
    match err {
        Error::Stage { ref message, .. }
            if origin != [0.0, 0.0] && !message.starts_with("internal error") =>
        {
            in_input_frame().map_err(|_| err)
        }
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
            return Err(Error::stage(
                "contours",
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

/// The manifold fix's offsets (`opts.manifold_eps * diag`) are within 1e4 units in the
/// last place of coordinates at `origin` (then [`back_to_input_frame`] validates, and the
/// callers keep a copy of their input for it).
fn precision_is_tight(origin: Point, diag: f64, opts: &ShapeOptions) -> bool {
    let far = origin[0].abs().max(origin[1].abs()) + diag;
    origin != [0.0, 0.0] && far * f64::EPSILON * 1e4 > opts.manifold_eps * diag
}

fn shape_of_strokes(strokes: &[Stroke], opts: &ShapeOptions) -> Result<SketchShape> {
    let t0 = Instant::now();
    let mut clock = Clock::new();
    // Alpha is computed on the resampled curves before intersection points are inserted,
    // as in the original code.
    let mut popts = opts.preprocess.clone();
    let insert = popts.insert_intersections;
    popts.insert_intersections = false;
    enter_stage("preprocess");
    let on_input =
        opts.ball_geometry == BallGeometry::Input && opts.ball_distance == BallDistance::Segments;
    let mut pre = if on_input {
        preprocess_keeping_input(strokes, &popts)?
    } else {
        preprocess(strokes, &popts)?
    };
    let input = std::mem::take(&mut pre.input);
    clock.lap("preprocess");
    enter_stage("alpha");
    let alpha = match opts.alpha {
        Some(a) => a,
        None => automatic_alpha(&pre.curves),
    };
    clock.lap("alpha");
    enter_stage("intersections");
    let curves = std::mem::take(&mut pre.curves);
    let curves = if insert {
        snapped_with_intersections(curves, opts)?
    } else {
        curves
    };
    clock.lap("intersections");
    let input = on_input.then_some(InputPolylines {
        curves: input.as_slice(),
        deviation: pre.input_deviation,
        edges: &pre.edge_spans,
    });
    let mut shape = shape_of_curves(curves, alpha, opts, input)?;
    shape.step = pre.step;
    let mut timings = clock.laps;
    timings.extend(shape.timings.into_iter().filter(|(k, _)| *k != "total"));
    timings.push(("total", t0.elapsed().as_secs_f64()));
    shape.timings = timings;
    let mut warnings = pre.warnings;
    warnings.append(&mut shape.warnings);
    shape.warnings = warnings;
    Ok(shape)
}

/// The pipeline on curves that are already preprocessed (for example the original code's
/// `X_curves.m`): the automatic alpha unless `opts.alpha` is set, the insertion of the
/// intersection points (if `opts.preprocess.insert_intersections`), then
/// [`alpha_contours_curves`]. `step` is reported as NaN.
pub fn alpha_contours_from_curves(
    curves: Vec<Polyline>,
    opts: &ShapeOptions,
) -> Result<SketchShape> {
    curves_in_local_frame(curves, opts, |c| shape_of_preprocessed(c, opts))
}

/// `compute(curves)` in the local frame of [`frame_origin`], translated back by
/// [`back_to_input_frame`] (which may call `compute` again on the input as given).
fn curves_in_local_frame(
    mut curves: Vec<Polyline>,
    opts: &ShapeOptions,
    compute: impl Fn(Vec<Polyline>) -> Result<SketchShape>,
) -> Result<SketchShape> {
    let origin = frame_origin(curves.iter().flatten());
    let risky = precision_is_tight(origin, bbox_diagonal(&curves), opts);
    // a copy in the input frame, for the fallbacks (see `in_input_frame`)
    let copy = (origin != [0.0, 0.0]).then(|| curves.clone());
    shift_curves(&mut curves, origin);
    let local = compute(curves);
    in_input_frame(local, origin, risky, || compute(copy.unwrap_or_default()))
}

fn shape_of_preprocessed(curves: Vec<Polyline>, opts: &ShapeOptions) -> Result<SketchShape> {
    let t0 = Instant::now();
    let mut clock = Clock::new();
    let curves: Vec<Polyline> = curves.into_iter().filter(|c| c.len() >= 2).collect();
    check_finite(&curves)?;
    if curves.is_empty() {
        return Err(Error::input("no stroke with two or more samples"));
    }
    enter_stage("alpha");
    let alpha = match opts.alpha {
        Some(a) => a,
        None => automatic_alpha(&curves),
    };
    clock.lap("alpha");
    enter_stage("intersections");
    let curves = if opts.preprocess.insert_intersections {
        snapped_with_intersections(curves, opts)?
    } else {
        curves
    };
    clock.lap("intersections");
    let mut shape = shape_of_curves(curves, alpha, opts, None)?;
    let mut timings = clock.laps;
    timings.extend(shape.timings.into_iter().filter(|(k, _)| *k != "total"));
    timings.push(("total", t0.elapsed().as_secs_f64()));
    shape.timings = timings;
    Ok(shape)
}

/// The sketch shape of curves that are already preprocessed (and, normally, have their
/// intersection points inserted), at radius `alpha` (sketch units).
pub fn alpha_contours_curves(
    curves: Vec<Polyline>,
    alpha: f64,
    opts: &ShapeOptions,
) -> Result<SketchShape> {
    curves_in_local_frame(curves, opts, |c| shape_of_curves(c, alpha, opts, None))
}

/// An input error naming the first stroke and sample with a NaN or infinite coordinate.
fn check_finite(curves: &[Polyline]) -> Result<()> {
    for (i, c) in curves.iter().enumerate() {
        if let Some(j) = c
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(Error::input(format!(
                "stroke {i}: non-finite coordinate at sample {j}"
            )));
        }
    }
    Ok(())
}

/// [`snap_curves`], except for the curves that snapping would collapse to a point (all
/// their samples within `2 tol` of each other: a stroke below 1e-9 of the diagonal, such
/// as a tiny closed loop far from the rest): those are kept as they are, after the others,
/// so that the shape still contains them.
fn snap_except_tiny(curves: &mut Vec<Polyline>, tol: f64) {
    let tiny: Vec<bool> = curves
        .iter()
        .map(|c| {
            crate::geom::bbox(std::iter::once(c)).is_some_and(|(lo, hi)| {
                let d = dist(lo, hi);
                d > 0.0 && d < 2.0 * tol
            })
        })
        .collect();
    if !tiny.contains(&true) {
        snap_curves(curves, tol);
        return;
    }
    let (mut rest, mut small) = (Vec::new(), Vec::new());
    for (c, t) in std::mem::take(curves).into_iter().zip(tiny) {
        if t {
            small.push(c);
        } else {
            rest.push(c);
        }
    }
    snap_curves(&mut rest, tol);
    rest.append(&mut small);
    *curves = rest;
}

/// `curves` snapped (as in [`shape_of_curves`]), then with every stroke-stroke
/// intersection inserted. Snapping first makes near-coincident copies of a stroke (a
/// retraced or copied stroke resampled from its other end: vertices 1e-16 off each
/// other's segments) share their vertices, so that the insertion sees exact overlaps
/// instead of rounding-level crossings all along, which would depend on the frame.
fn snapped_with_intersections(
    mut curves: Vec<Polyline>,
    opts: &ShapeOptions,
) -> Result<Vec<Polyline>> {
    let diag = bbox_diagonal(&curves);
    snap_except_tiny(&mut curves, opts.snap_tol * diag);
    crate::preprocess::insert_intersections_bounded(&curves)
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
fn frame_origin<'a>(points: impl Iterator<Item = &'a Point>) -> Point {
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

impl SketchShape {
    /// Translate every point of the shape (strokes, contours, gap segments) by `v`.
    pub fn translate(&mut self, v: Point) {
        if v == [0.0, 0.0] {
            return;
        }
        let mv = |p: &mut Point| *p = add(*p, v);
        self.strokes.iter_mut().flatten().for_each(mv);
        self.contours
            .iter_mut()
            .flat_map(|c| c.points.iter_mut())
            .for_each(mv);
        self.gap_segments.iter_mut().flatten().for_each(mv);
    }
}

/// The input geometry for [`BallGeometry::Input`]: the curves before resampling, the
/// global bound on their distance to the resampled curves, and each resampled edge with
/// its own bound.
#[derive(Clone, Copy)]
struct InputPolylines<'a> {
    curves: &'a [Polyline],
    deviation: f64,
    edges: &'a [EdgeSpan],
}

/// `input`: see [`InputPolylines`] (then the faces near the threshold are decided on it).
fn shape_of_curves(
    mut curves: Vec<Polyline>,
    alpha: f64,
    opts: &ShapeOptions,
    input: Option<InputPolylines<'_>>,
) -> Result<SketchShape> {
    let t0 = Instant::now();
    let mut clock = Clock::new();
    if !(alpha.is_finite() && alpha > 0.0) {
        return Err(Error::input(format!(
            "alpha must be a positive finite number, got {alpha}"
        )));
    }
    if curves.iter().all(|c| c.len() < 2) {
        return Err(Error::input("no stroke with two or more samples"));
    }
    check_finite(&curves)?;
    let mut warnings = Vec::new();
    let diag = bbox_diagonal(&curves);
    enter_stage("snap");
    snap_except_tiny(&mut curves, opts.snap_tol * diag);
    clock.lap("snap");
    let max_spacing = curves
        .iter()
        .flat_map(|c| c.windows(2).map(|w| dist(w[0], w[1])))
        .fold(0.0f64, f64::max);
    if alpha <= max_spacing {
        warnings.push(format!(
            "alpha = {alpha} is not larger than the largest sample spacing {max_spacing}: consecutive samples of a stroke are \
             not alpha-connected, so gaps are closed less than the method intends (the shape is still valid)"
        ));
    }
    enter_stage("gaps");
    let gaps = gap_segments(&curves, alpha, opts.gap_rule, opts.gap_targets);
    clock.lap("gaps");
    enter_stage("arrangement");
    let arr = Arrangement::build_noded(&curves, &gaps, opts.snap_tol * diag)?;
    clock.lap("arrangement");
    enter_stage("ball");
    let test = match input {
        Some(inp) if inp.deviation > 0.0 => {
            // snapping moves vertices by up to the tolerance (twice, for the slack)
            let slack = 2.0 * opts.snap_tol * diag;
            let grid = DeviationGrid::new(inp.edges, alpha + inp.deviation, slack);
            empty_ball_test_with_input(
                &arr,
                alpha,
                opts.ball_distance,
                Some(&InputGeometry {
                    curves: inp.curves,
                    spans: inp.edges,
                    gaps: &gaps,
                    deviation: inp.deviation + slack,
                    local: grid.as_ref(),
                }),
            )?
        }
        _ => empty_ball_test(&arr, alpha, opts.ball_distance)?,
    };
    clock.lap("ball");
    let eps = opts.manifold_eps * diag.max(f64::MIN_POSITIVE);
    enter_stage("contours");
    let (mut contours, _stats) = extract_contours(&arr, &test.exterior, &curves, eps)?;
    canonical_order(&mut contours);
    let bad = crate::validate::degenerate_contours(&contours);
    if let Some(&first) = bad.first() {
        return Err(Error::stage(
            "contours",
            format!(
                "internal error: {} contour(s) are degenerate or wrongly oriented (first: contour {first} of {}, {} points); please report this sketch",
                bad.len(),
                contours.len(),
                contours[first].points.len()
            ),
        ));
    }
    clock.lap("contours");
    let area = contours.iter().map(|c| signed_area(&c.points)).sum();
    let mut timings = clock.laps;
    timings.push(("total", t0.elapsed().as_secs_f64()));
    Ok(SketchShape {
        alpha,
        step: f64::NAN,
        strokes: curves,
        contours,
        gap_segments: gaps,
        area,
        timings,
        warnings,
    })
}

thread_local! {
    static CURRENT_STAGE: Cell<Option<&'static str>> = const { Cell::new(None) };
}

/// The pipeline's stages, in order (the names of `SketchShape::timings` and of errors).
pub const STAGES: &[&str] = &[
    "preprocess",
    "alpha",
    "intersections",
    "snap",
    "gaps",
    "arrangement",
    "ball",
    "contours",
];

/// Record that the calling thread enters pipeline stage `name` (read back by
/// [`current_stage`], e.g. to name the stage of a panic).
pub fn enter_stage(name: &'static str) {
    CURRENT_STAGE.with(|s| s.set(Some(name)));
}

/// The pipeline stage the calling thread entered last (`None` before any), for error
/// reports: after a panic inside [`alpha_contours`] it names the stage that panicked.
pub fn current_stage() -> Option<&'static str> {
    CURRENT_STAGE.with(|s| s.get())
}

/// Forget the stage recorded by the calling thread (before a new call).
pub fn reset_stage() {
    CURRENT_STAGE.with(|s| s.set(None));
}

/// Put `contours` in a canonical order, independent of the internal numbering of the
/// triangulation: each starts at its lexicographically smallest `(x, y)` vertex (the
/// orientation is kept) and the contours are sorted by that vertex. An exterior contour
/// then comes before the holes it contains (a hole's leftmost vertex has the exterior's
/// boundary to its left).
pub fn canonical_order(contours: &mut [Contour]) {
    let lex = |a: &Point, b: &Point| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1]));
    for c in contours.iter_mut() {
        if let Some((k, _)) = c.points.iter().enumerate().min_by(|a, b| lex(a.1, b.1)) {
            c.points.rotate_left(k);
        }
    }
    contours.sort_by(|a, b| match (a.points.first(), b.points.first()) {
        (Some(p), Some(q)) => lex(p, q),
        _ => a.points.len().cmp(&b.points.len()),
    });
}

struct Clock {
    last: Instant,
    laps: Vec<(&'static str, f64)>,
}

impl Clock {
    fn new() -> Self {
        Clock {
            last: Instant::now(),
            laps: Vec::new(),
        }
    }
    fn lap(&mut self, name: &'static str) {
        let now = Instant::now();
        self.laps.push((name, (now - self.last).as_secs_f64()));
        self.last = now;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_translations_give_the_same_shape() {
        // Grid coordinates translated by integers: the pipeline sees the same local input.
        let base = [
            vec![[0.0, 0.0], [4.0, 0.5], [8.0, 0.0]],
            vec![[0.0, 0.25], [0.5, 6.0], [8.0, 6.0], [8.0, 0.25]],
            vec![[2.0, 2.0], [6.0, 4.0]],
            vec![[2.0, 4.0], [6.0, 2.0]],
            vec![[-3.0, 9.0], [-3.0, 9.5]],
        ];
        let opts = ShapeOptions {
            alpha: Some(1.0),
            ..Default::default()
        };
        let shape_at = |d: Point| {
            let strokes: Vec<Stroke> = base
                .iter()
                .map(|c| Stroke::open(c.iter().map(|&p| add(p, d)).collect()))
                .collect();
            alpha_contours(&strokes, &opts).unwrap()
        };
        let a = shape_at([0.0, 0.0]);
        for d in [[1.0, 0.0], [-7.0, 3.0], [1024.0, -4096.0], [0.125, 0.5]] {
            let b = shape_at(d);
            assert!(
                (a.area - b.area).abs() <= 1e-12 * a.area,
                "{d:?}: {} {}",
                a.area,
                b.area
            );
            assert_eq!(a.contours.len(), b.contours.len());
            for (ca, cb) in a.contours.iter().zip(&b.contours) {
                assert_eq!(ca.points.len(), cb.points.len(), "{d:?}");
                for (p, q) in ca.points.iter().zip(&cb.points) {
                    assert!(dist(add(*p, d), *q) < 1e-9, "{d:?}: {p:?} {q:?}");
                }
            }
        }
    }

    #[test]
    fn a_stroke_below_the_snapping_tolerance_is_kept() {
        // Found by fuzzing: a 4-unit stroke 4e9 units from the rest is smaller than the
        // snapping tolerance (1e-9 of the diagonal); it must not vanish from the shape.
        let strokes = vec![
            Stroke::open(vec![[0., 0.], [15., 5.], [30., 0.]]),
            Stroke::open(vec![[4294967296.0, 28.0], [4294967296.0, 32.0]]),
        ];
        let s = alpha_contours(&strokes, &ShapeOptions::default()).unwrap();
        let diag = bbox_diagonal(&s.strokes);
        let rep = crate::validate::validate(&s.contours, &s.strokes, 1e-9 * diag);
        assert!(rep.is_valid(), "{}", rep.summary());
        let far: Vec<Point> = vec![[4294967296.0, 28.0], [4294967296.0, 30.0]];
        let inside = crate::validate::contains_points(&s.contours, &far, 1e-9 * diag);
        assert!(inside.iter().all(|&b| b), "{inside:?}");
    }

    #[test]
    fn details_resolvable_only_in_the_input_frame_give_a_shape() {
        // Found by fuzzing: two short strokes at the input's origin and one stroke 4e10
        // long from there. Relative to the bounding-box centre the short strokes lie at
        // |x| = 2e10, where the manifold fix cannot separate their boundary (the feature is
        // below the floating-point resolution); in the input frame it can.
        let strokes = vec![
            Stroke::open(vec![[3., 0.], [8., 5.]]),
            Stroke::open(vec![[0., 0.], [10., 10.]]),
            Stroke::open(vec![[10., 10.], [42949672970.0, 20.0]]),
        ];
        let s = alpha_contours(&strokes, &ShapeOptions::default()).unwrap();
        let diag = bbox_diagonal(&s.strokes);
        let rep = crate::validate::validate(&s.contours, &s.strokes, 1e-9 * diag);
        assert!(rep.is_valid(), "{}", rep.summary());
        // the same on the curves entry point
        let curves: Vec<Polyline> = strokes.iter().map(|s| s.points.clone()).collect();
        let c = alpha_contours_from_curves(curves, &ShapeOptions::default()).unwrap();
        let rep = crate::validate::validate(&c.contours, &c.strokes, 1e-9 * diag);
        assert!(rep.is_valid(), "{}", rep.summary());
    }

    #[test]
    fn repeated_calls_give_identical_shapes() {
        // Found by the property tests: a closed stroke, its open copy and three short
        // strokes; every call must give the same contours, bit for bit.
        let pts = |v: &[[f64; 2]]| v.to_vec();
        let tri = pts(&[[1., 11.], [6., 5.], [2., 0.]]);
        let mut strokes = vec![
            Stroke::open(tri.clone()),
            Stroke::open(tri),
            Stroke::open(pts(&[[6., 5.], [2., 10.]])),
            Stroke::open(pts(&[[6., 5.], [0., 6.]])),
            Stroke::open(pts(&[[2., 5.], [3., 4.]])),
        ];
        strokes[0].closed = true;
        let opts = ShapeOptions {
            alpha: Some(1.5),
            preprocess: PreprocessOptions {
                step: crate::preprocess::Step::Absolute(0.25),
                ..Default::default()
            },
            ..Default::default()
        };
        let first = alpha_contours(&strokes, &opts).unwrap();
        for _ in 0..20 {
            let again = alpha_contours(&strokes, &opts).unwrap();
            assert_eq!(again.strokes, first.strokes);
            assert_eq!(again.gap_segments, first.gap_segments);
            assert_eq!(again.contours, first.contours);
        }
    }
    use crate::validate::validate;
    use std::f64::consts::{PI, TAU};

    fn arc(cx: f64, cy: f64, r: f64, t0: f64, t1: f64, n: usize) -> Polyline {
        (0..=n)
            .map(|i| {
                let t = t0 + (t1 - t0) * i as f64 / n as f64;
                [cx + r * t.cos(), cy + r * t.sin()]
            })
            .collect()
    }

    fn line(a: Point, b: Point, n: usize) -> Polyline {
        (0..=n)
            .map(|i| {
                let t = i as f64 / n as f64;
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            })
            .collect()
    }

    /// Run the core on hand-made curves (intersections inserted) and check the invariants.
    fn run(curves: Vec<Polyline>, alpha: f64) -> SketchShape {
        let curves = insert_intersections(&curves);
        let s = alpha_contours_curves(curves, alpha, &ShapeOptions::default()).unwrap();
        let tol = 1e-9 * bbox_diagonal(&s.strokes);
        let rep = validate(&s.contours, &s.strokes, tol);
        assert!(rep.is_valid(), "{}", rep.summary());
        s
    }

    fn kinds(s: &SketchShape) -> (usize, usize) {
        let e = s.contours.iter().filter(|c| c.exterior).count();
        (e, s.contours.len() - e)
    }

    #[test]
    fn closed_circle_is_a_ring_or_a_disc() {
        let c = || vec![arc(0., 0., 10., 0., TAU, 200)];
        let ring = run(c(), 2.0);
        assert_eq!(kinds(&ring), (1, 1));
        assert!(ring.area > 0.0 && ring.area < 0.1);
        let disc = run(c(), 15.0);
        assert_eq!(kinds(&disc), (1, 0));
        assert!((disc.area - PI * 100.0).abs() < 0.01 * PI * 100.0);
    }

    #[test]
    fn concentric_circles_give_an_annulus_with_one_hole() {
        let s = run(
            vec![
                arc(0., 0., 20., 0., TAU, 300),
                arc(0., 0., 24., 0., TAU, 360),
            ],
            3.0,
        );
        assert_eq!(kinds(&s), (1, 1));
        let expect = PI * (24.0f64.powi(2) - 20.0f64.powi(2));
        assert!(
            (s.area - expect).abs() < 0.01 * expect,
            "{} vs {expect}",
            s.area
        );
    }

    #[test]
    fn c_shape_closes_narrow_openings_only() {
        // Circle of radius 10 with an opening of chord w at angle 0.
        let c_shape = |w: f64| {
            let half = (w / 20.0).asin();
            vec![arc(0., 0., 10., half, TAU - half, 300)]
        };
        let closed = run(c_shape(2.0), 3.0); // opening 2 < alpha = 3
        assert_eq!(kinds(&closed).1, 1, "the interior is a hole");
        assert!(!closed.gap_segments.is_empty());
        let open = run(c_shape(7.0), 3.0); // opening 7 > 2 alpha
        assert_eq!(kinds(&open), (1, 0), "only a sliver along the stroke");
        assert!(open.area < 0.1);
    }

    #[test]
    fn hatched_square_is_filled() {
        let mut c = vec![vec![[0., 0.], [20., 0.], [20., 20.], [0., 20.], [0., 0.]]];
        for k in 1..20 {
            let x = k as f64;
            c.push(line([x, 0.5], [x, 19.5], 20));
        }
        let c: Vec<Polyline> = c
            .into_iter()
            .map(|p| {
                // resample the outline too
                let mut out = Vec::new();
                for w in p.windows(2) {
                    let l = line(w[0], w[1], 20);
                    out.extend_from_slice(&l[..l.len() - 1]);
                }
                out.push(*p.last().unwrap());
                out
            })
            .collect();
        let s = run(c, 2.5);
        assert_eq!(kinds(&s), (1, 0));
        assert!((s.area - 400.0).abs() < 1e-6, "{}", s.area);
    }

    #[test]
    fn far_strokes_are_two_components_and_isolated_strokes_slivers() {
        let s = run(
            vec![
                line([0., 0.], [10., 0.], 10),
                line([0., 50.], [10., 50.], 10),
            ],
            2.0,
        );
        assert_eq!(kinds(&s), (2, 0));
        assert!(s.area > 0.0 && s.area < 0.1);
    }

    #[test]
    fn t_junction_and_many_strokes_through_one_point() {
        let mut c = vec![
            line([-10., 0.], [10., 0.], 20),
            line([0., 0.], [0., 10.], 10),
        ];
        for k in 0..8 {
            let t = k as f64 * PI / 8.0 + 0.1;
            c.push(line(
                [-8. * t.cos(), 20. - 8. * t.sin()],
                [8. * t.cos(), 20. + 8. * t.sin()],
                16,
            ));
        }
        let s = run(c, 1.5);
        assert!(!s.contours.is_empty());
    }

    #[test]
    fn spiral_is_closed_only_when_alpha_spans_its_arms() {
        // Archimedean spiral r = 3 theta / (2 pi): arms 3 apart, 4 turns.
        let n = 800;
        let spiral: Polyline = (0..=n)
            .map(|i| {
                let t = 4.0 * TAU * i as f64 / n as f64 + 0.5;
                let r = 3.0 * t / TAU;
                [r * t.cos(), r * t.sin()]
            })
            .collect();
        let thin = run(vec![spiral.clone()], 1.0);
        assert!(thin.area < 1.0, "{}", thin.area);
        let full = run(vec![spiral], 4.0);
        assert!(full.area > 0.7 * PI * 12.0f64.powi(2), "{}", full.area);
    }

    #[test]
    fn bad_alpha_is_an_input_error() {
        let c = vec![line([0., 0.], [1., 0.], 2)];
        for a in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = alpha_contours_curves(c.clone(), a, &ShapeOptions::default()).unwrap_err();
            assert!(e.is_input());
        }
    }
}
