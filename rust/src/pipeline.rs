//! The whole Alpha Contours pipeline, stage by stage, timed: orchestration only. The
//! stages are the modules named by [`Stage`]; the options are in [`crate::options`], the
//! result types in [`crate::shape`], the frame logic in [`crate::frame`].

use std::time::Instant;

use crate::alpha::automatic_alpha;
use crate::arrangement::Arrangement;
use crate::ball::{empty_ball_test_prepared, voronoi_candidates, DeviationGrid, InputGeometry};
use crate::contours::boundary_cycles;
use crate::frame::{curves_in_local_frame, strokes_in_local_frame};
use crate::gaps::gap_segments_counted;
use crate::geom::{bbox_diagonal, dist, signed_area, Polyline, Stroke};
#[cfg(test)]
use crate::intersections::insert_intersections;
use crate::manifold::manifold_fix;
use crate::options::{BallDistance, BallGeometry, Connectivity, ShapeOptions};
use crate::preprocess::{preprocess, preprocess_keeping_input, EdgeSpan};
use crate::shape::{canonical_order, SketchShape};
use crate::snap::snap_except_tiny;
use crate::stage::{Clock, Stage};
use crate::tolerance::snap_tolerance;
use crate::{Error, Result};

/// Raw strokes to sketch shape: preprocessing, automatic alpha (unless given),
/// intersection insertion, then [`alpha_contours_curves`].
pub fn alpha_contours(strokes: &[Stroke], opts: &ShapeOptions) -> Result<SketchShape> {
    // Everything is computed relative to the bounding-box corner (see
    // [`crate::frame::frame_origin`]).
    strokes_in_local_frame(strokes, opts.manifold.eps, |s| shape_of_strokes(s, opts))
}

fn shape_of_strokes(strokes: &[Stroke], opts: &ShapeOptions) -> Result<SketchShape> {
    let t0 = Instant::now();
    let mut clock = Clock::new();
    // Alpha is computed on the resampled curves before intersection points are inserted,
    // as in the original code.
    let mut popts = opts.preprocess.clone();
    let insert = popts.insert_intersections;
    popts.insert_intersections = false;
    Stage::Preprocess.enter();
    let on_input =
        opts.ball.geometry == BallGeometry::Input && opts.ball.distance == BallDistance::Segments;
    let mut pre = if on_input {
        preprocess_keeping_input(strokes, &popts)?
    } else {
        preprocess(strokes, &popts)?
    };
    let input = std::mem::take(&mut pre.input);
    clock.lap(Stage::Preprocess);
    Stage::Alpha.enter();
    let alpha = match opts.alpha {
        Some(a) => a,
        None => automatic_alpha(&pre.curves),
    };
    clock.lap(Stage::Alpha);
    Stage::Intersections.enter();
    let curves = std::mem::take(&mut pre.curves);
    let (curves, before) = if insert {
        snapped_with_intersections(curves, opts)?
    } else {
        (curves, None)
    };
    clock.lap(Stage::Intersections);
    let input = on_input.then_some(InputPolylines {
        curves: input.as_slice(),
        deviation: pre.input_deviation,
        edges: &pre.edge_spans,
    });
    let mut shape = shape_of_curves(curves, alpha, opts, input, before.as_deref())?;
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
    curves_in_local_frame(curves, opts.manifold.eps, |c| {
        shape_of_preprocessed(c, opts)
    })
}

fn shape_of_preprocessed(curves: Vec<Polyline>, opts: &ShapeOptions) -> Result<SketchShape> {
    let t0 = Instant::now();
    let mut clock = Clock::new();
    let curves: Vec<Polyline> = curves.into_iter().filter(|c| c.len() >= 2).collect();
    check_finite(&curves)?;
    if curves.is_empty() {
        return Err(Error::input("no stroke with two or more samples"));
    }
    Stage::Alpha.enter();
    let alpha = match opts.alpha {
        Some(a) => a,
        None => automatic_alpha(&curves),
    };
    clock.lap(Stage::Alpha);
    Stage::Intersections.enter();
    let (curves, before) = if opts.preprocess.insert_intersections {
        snapped_with_intersections(curves, opts)?
    } else {
        (curves, None)
    };
    clock.lap(Stage::Intersections);
    let mut shape = shape_of_curves(curves, alpha, opts, None, before.as_deref())?;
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
    curves_in_local_frame(curves, opts.manifold.eps, |c| {
        shape_of_curves(c, alpha, opts, None, None)
    })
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

/// `curves` snapped (as in [`shape_of_curves`]), then with every stroke-stroke
/// intersection inserted. Snapping first makes near-coincident copies of a stroke (a
/// retraced or copied stroke resampled from its other end: vertices 1e-16 off each
/// other's segments) share their vertices, so that the insertion sees exact overlaps
/// instead of rounding-level crossings all along, which would depend on the frame.
///
/// With [`Connectivity::Original`], also the snapped curves before the insertion (the
/// original's numbering of the samples starts from them).
fn snapped_with_intersections(
    mut curves: Vec<Polyline>,
    opts: &ShapeOptions,
) -> Result<(Vec<Polyline>, Option<Vec<Polyline>>)> {
    let diag = bbox_diagonal(&curves);
    snap_except_tiny(&mut curves, snap_tolerance(opts.snap_tol, diag));
    let inserted = crate::preprocess::insert_intersections_bounded(&curves)?;
    let before = (opts.gaps.connectivity == Connectivity::Original).then_some(curves);
    Ok((inserted, before))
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
/// `before_insertion`: the curves before the intersection insertion, for
/// [`Connectivity::Original`] (see [`crate::gaps::gap_segments_with`]).
fn shape_of_curves(
    mut curves: Vec<Polyline>,
    alpha: f64,
    opts: &ShapeOptions,
    input: Option<InputPolylines<'_>>,
    before_insertion: Option<&[Polyline]>,
) -> Result<SketchShape> {
    let t0 = Instant::now();
    let mut clock = Clock::new();
    if !(alpha.is_finite() && alpha > 0.0) {
        return Err(Error::input(format!(
            "alpha must be a positive finite number, got {}",
            short_number(alpha)
        )));
    }
    if curves.iter().all(|c| c.len() < 2) {
        return Err(Error::input("no stroke with two or more samples"));
    }
    check_finite(&curves)?;
    let mut warnings = Vec::new();
    let diag = bbox_diagonal(&curves);
    Stage::Snap.enter();
    snap_except_tiny(&mut curves, snap_tolerance(opts.snap_tol, diag));
    clock.lap(Stage::Snap);
    let max_spacing = curves
        .iter()
        .flat_map(|c| c.windows(2).map(|w| dist(w[0], w[1])))
        .fold(0.0f64, f64::max);
    if alpha <= max_spacing {
        warnings.push(format!(
            "alpha = {} is not larger than the largest sample spacing {}: consecutive samples of a stroke are \
             not alpha-connected, so gaps are closed less than the method intends (the shape is still valid)",
            short_number(alpha),
            short_number(max_spacing)
        ));
    }
    // Beyond the cap nothing changes (docs/robustness.md, "A large alpha"): every vertex
    // is within alpha of every endpoint, no stroke leaves a ball, and no bounded face
    // holds a disc of radius alpha. The stages run at the cap, so that the shape is the
    // same to the last bit for every larger alpha (the points where an endpoint's tangent
    // ray crosses a stroke would otherwise move in the last place with alpha), and so that
    // alpha * alpha cannot overflow (1e308 gave other gap segments).
    let deviation = input.as_ref().map_or(0.0, |i| i.deviation);
    let cap = alpha_cap(diag, deviation);
    let requested = alpha;
    let alpha = if cap > 0.0 { alpha.min(cap) } else { alpha };
    Stage::Gaps.enter();
    let (gaps, gap_work) = gap_segments_counted(&curves, alpha, opts.gaps, before_insertion);
    clock.lap(Stage::Gaps);
    // The empty-ball test's input geometry (with resampled input), ready before the
    // arrangement: the test's first step, the Voronoi candidates, runs while the
    // arrangement's segments are inserted.
    let slack = 2.0 * snap_tolerance(opts.snap_tol, diag);
    let resampled = input.as_ref().filter(|inp| inp.deviation > 0.0);
    let deviation_grid =
        resampled.map(|inp| DeviationGrid::new(inp.edges, alpha + inp.deviation, slack));
    let geometry = resampled.map(|inp| InputGeometry {
        curves: inp.curves,
        spans: inp.edges,
        gaps: &gaps,
        // snapping moves vertices by up to the tolerance (twice, for the slack)
        deviation: inp.deviation + slack,
        local: deviation_grid.as_ref().and_then(|g| g.as_ref()),
    });
    Stage::Arrangement.enter();
    let distance = opts.ball.distance;
    let (arr, candidates) = Arrangement::build_noded_with(
        &curves,
        &gaps,
        snap_tolerance(opts.snap_tol, diag),
        Some(|dt: &_, n_frame, parallel| {
            voronoi_candidates(dt, n_frame, alpha, distance, geometry.as_ref(), parallel)
        }),
    )?;
    clock.lap(Stage::Arrangement);
    Stage::Ball.enter();
    let test = empty_ball_test_prepared(&arr, alpha, distance, geometry.as_ref(), candidates)?;
    clock.lap(Stage::Ball);
    let eps = opts.manifold.eps * diag.max(f64::MIN_POSITIVE);
    Stage::Contours.enter();
    let cycles = boundary_cycles(&arr, &test.exterior, &curves)?;
    clock.lap(Stage::Contours);
    Stage::Manifold.enter();
    let mut contours = manifold_fix(&arr, &cycles, eps)?;
    drop(cycles);
    canonical_order(&mut contours);
    let bad = crate::validate::degenerate_contours(&contours);
    if let Some(&first) = bad.first() {
        return Err(Error::internal(
            Stage::Manifold,
            format!(
                "{} contour(s) are degenerate or wrongly oriented (first: contour {first} of {}, {} points); please report this sketch",
                bad.len(),
                contours.len(),
                contours[first].points.len()
            ),
        ));
    }
    clock.lap(Stage::Manifold);
    let area = contours.iter().map(|c| signed_area(&c.points)).sum();
    let mut timings = clock.laps;
    timings.push(("total", t0.elapsed().as_secs_f64()));
    let mut work = gap_work.entries().to_vec();
    work.push(("alpha_used_bits", alpha.to_bits()));
    Ok(SketchShape {
        alpha: requested,
        step: f64::NAN,
        strokes: curves,
        contours,
        gap_segments: gaps,
        area,
        timings,
        warnings,
        work,
    })
}

/// `x` as the shortest decimal that reads back as `x`, with an exponent when it is
/// below 1e-4 or from 1e16 on (as Python's `repr`; Rust's `{}` writes the 300 zeros of
/// `1e-300`).
fn short_number(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && a != 0.0 && !(1e-4..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// The largest alpha that makes a difference for curves whose bounding box has diagonal
/// `diag` (sketch units), whose resampling strays at most `deviation` from the input:
/// `2 (diag + deviation)` (0 when that is not a positive finite number: no cap).
///
/// Above `diag` every sketch vertex is within alpha of every endpoint and every stroke
/// segment lies in every ball (no crossing with a circle); a bounded face of the
/// arrangement lies in the bounding box, so its area is below `diag^2 / 2 < pi (alpha -
/// deviation)^2` and it is not exterior (the empty-ball test's area rule), also on the
/// input geometry, whose clearances differ by at most `deviation`. Twice that leaves a
/// margin far above the rounding of the distances (and of the snapping, 1e-9 `diag`).
pub fn alpha_cap(diag: f64, deviation: f64) -> f64 {
    let cap = 2.0 * (diag + deviation.max(0.0));
    if cap.is_finite() && cap > 0.0 {
        cap
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{add, Point};
    use crate::options::PreprocessOptions;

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
    fn a_long_straight_stroke_keeps_its_first_sample() {
        // Found by the property tests: resampled at 0.25 (52 steps that do not divide its
        // length exactly), the stroke's samples lie off its line by an ulp on either side,
        // and spade's bulk load gave a triangulation with a dent in its outer face along
        // them; the first segment was missing from the arrangement and the shape left the
        // stroke's first sample outside (crate::triangulation).
        let strokes = [
            Stroke::open(vec![[10.0, 8.0], [0.0, 0.0]]),
            Stroke::open(vec![[8.0, 0.0], [9.0, 0.0]]),
        ];
        for scale in [1.0, 2.0, 0.5, 8.0] {
            let scaled: Vec<Stroke> = strokes
                .iter()
                .map(|s| {
                    Stroke::open(
                        s.points
                            .iter()
                            .map(|p| [p[0] * scale, p[1] * scale])
                            .collect(),
                    )
                })
                .collect();
            let mut opts = ShapeOptions {
                alpha: Some(0.6 * scale),
                ..Default::default()
            };
            opts.preprocess.step = crate::preprocess::Step::Absolute(0.25 * scale);
            let s = alpha_contours(&scaled, &opts).unwrap();
            let diag = bbox_diagonal(&s.strokes);
            let rep = crate::validate::validate(&s.contours, &s.strokes, 1e-9 * diag);
            assert!(rep.is_valid(), "scale {scale}: {}", rep.summary());
        }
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

    use crate::test_support::line;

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

    #[test]
    fn beyond_the_cap_the_shape_is_the_same_to_the_last_bit() {
        // strokes with ends facing several others (gaps from every end at a large alpha)
        let c = vec![
            line([0., 0.], [10., 0.], 10),
            line([12., 1.], [12., 9.], 8),
            line([10., 10.], [0., 11.], 10),
            arc(5.0, 5.0, 2.0, 0.3, 4.0, 12),
            line([-3., 2.], [-1., 8.], 6),
        ];
        let cap = alpha_cap(bbox_diagonal(&c), 0.0);
        let used = |s: &SketchShape| {
            let bits = s.work.iter().find(|w| w.0 == "alpha_used_bits").unwrap().1;
            f64::from_bits(bits)
        };
        let at_cap = run(c.clone(), cap);
        assert_eq!(used(&at_cap), cap);
        assert!(!at_cap.gap_segments.is_empty());
        for alpha in [1.0001 * cap, 1e3 * cap, 1e12, 1e300, f64::MAX] {
            let s = run(c.clone(), alpha);
            assert_eq!(s.alpha, alpha, "the requested alpha is reported");
            assert_eq!(used(&s), cap, "alpha {alpha}");
            assert_eq!(s.gap_segments, at_cap.gap_segments, "alpha {alpha}");
            assert_eq!(s.contours, at_cap.contours, "alpha {alpha}");
            assert_eq!(s.work, at_cap.work, "alpha {alpha}");
        }
        // the claim behind the cap: from the diagonal on, only rounding changes (the points
        // where tangent rays cross strokes, computed from the ray's far end)
        let below = run(c.clone(), 0.51 * cap);
        assert_eq!(below.gap_segments.len(), at_cap.gap_segments.len());
        assert_eq!(below.contours.len(), at_cap.contours.len());
        for (a, b) in below.gap_segments.iter().zip(&at_cap.gap_segments) {
            for k in 0..2 {
                assert!(dist(a[k], b[k]) < 1e-12 * cap, "{a:?} {b:?}");
            }
        }
        assert!((below.area - at_cap.area).abs() < 1e-9 * at_cap.area);
    }

    #[test]
    fn the_cap_is_twice_the_diagonal_and_deviation() {
        assert_eq!(alpha_cap(10.0, 0.5), 21.0);
        assert_eq!(alpha_cap(10.0, -1.0), 20.0);
        for bad in [0.0, f64::NAN, f64::INFINITY, f64::MAX] {
            assert_eq!(alpha_cap(bad, 0.0), 0.0, "{bad}");
        }
        assert_eq!(short_number(1e-300), "1e-300");
        assert_eq!(short_number(2.5), "2.5");
        assert_eq!(short_number(1e308), "1e308");
    }
}
