//! Degenerate geometry straight through the core: `pipeline::alpha_contours` (and
//! `alpha_contours_curves` for curves that skip the preprocessing), each result checked
//! with `validate::validate`. Every case must either give a valid shape (every stroke
//! sample inside or on the boundary, contours simple and disjoint, kinds consistent with
//! the orientation) or a clear error: an input error for unusable input, a stage error
//! naming the stage otherwise. Never a panic, never a hang (the slow cases carry a time
//! bound).

use std::f64::consts::{PI, TAU};
use std::time::{Duration, Instant};

use alphacontours::geom::{bbox_diagonal, Point, Polyline, Stroke};
use alphacontours::preprocess::Step;
use alphacontours::validate::validate;
use alphacontours::Error;
use alphacontours::{alpha_contours, alpha_contours_curves, ShapeOptions, SketchShape};

// ---------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------

fn line(a: Point, b: Point, n: usize) -> Polyline {
    (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
        })
        .collect()
}

fn square(x0: f64, y0: f64, s: f64) -> Polyline {
    vec![
        [x0, y0],
        [x0 + s, y0],
        [x0 + s, y0 + s],
        [x0, y0 + s],
        [x0, y0],
    ]
}

fn circle(c: Point, r: f64, n: usize) -> Polyline {
    (0..n)
        .map(|i| {
            let t = TAU * i as f64 / n as f64;
            [c[0] + r * t.cos(), c[1] + r * t.sin()]
        })
        .collect()
}

fn open(ps: Vec<Polyline>) -> Vec<Stroke> {
    ps.into_iter().map(Stroke::open).collect()
}

fn opts(alpha: Option<f64>, step: Option<f64>) -> ShapeOptions {
    let mut o = ShapeOptions {
        alpha,
        ..ShapeOptions::default()
    };
    if let Some(h) = step {
        o.preprocess.step = Step::Absolute(h);
    }
    o
}

/// The invariants of a shape returned by the core.
fn check(s: &SketchShape, what: &str) {
    assert!(
        s.alpha.is_finite() && s.alpha > 0.0,
        "{what}: alpha {}",
        s.alpha
    );
    assert!(!s.contours.is_empty(), "{what}: no contour");
    assert!(
        s.area.is_finite() && s.area > 0.0,
        "{what}: area {}",
        s.area
    );
    for c in &s.contours {
        assert!(
            c.points
                .iter()
                .all(|p| p[0].is_finite() && p[1].is_finite()),
            "{what}: non-finite contour vertex"
        );
    }
    let tol = 1e-9 * bbox_diagonal(&s.strokes);
    let rep = validate(&s.contours, &s.strokes, tol);
    assert!(rep.is_valid(), "{what}: {}", rep.summary());
}

/// Run the whole pipeline and check the result; returns it.
fn valid(strokes: Vec<Stroke>, o: &ShapeOptions, what: &str) -> SketchShape {
    let s = alpha_contours(&strokes, o).unwrap_or_else(|e| panic!("{what}: {e}"));
    check(&s, what);
    s
}

/// Either a valid shape or a clear error (never a panic): the outcome, as a string.
fn valid_or_clear_error(strokes: Vec<Stroke>, o: &ShapeOptions, what: &str) -> String {
    match alpha_contours(&strokes, o) {
        Ok(s) => {
            check(&s, what);
            "ok".into()
        }
        Err(e) => {
            let m = e.to_string();
            assert!(!m.is_empty(), "{what}: empty error message");
            match &e {
                Error::Input { .. } => {}
                Error::Stage { stage, .. } => {
                    assert!(m.contains(stage.as_str()), "{what}: {m}")
                }
            }
            m
        }
    }
}

fn input_error(strokes: Vec<Stroke>, o: &ShapeOptions, what: &str) -> String {
    match alpha_contours(&strokes, o) {
        Ok(s) => panic!(
            "{what}: expected an input error, got {} contours",
            s.contours.len()
        ),
        Err(e) => {
            assert!(e.is_input(), "{what}: expected an input error, got {e}");
            e.to_string()
        }
    }
}

fn kinds(s: &SketchShape) -> (usize, usize) {
    let e = s.contours.iter().filter(|c| c.exterior).count();
    (e, s.contours.len() - e)
}

fn timed<T>(limit: Duration, what: &str, f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = f();
    let el = t.elapsed();
    // Generous: the machine is shared, debug builds are slow; a hang is minutes.
    assert!(el < limit, "{what}: took {el:?} (limit {limit:?})");
    out
}

// ---------------------------------------------------------------------------------------
// Unusable input: clear input errors
// ---------------------------------------------------------------------------------------

#[test]
fn no_strokes_or_only_points_is_an_input_error() {
    let o = ShapeOptions::default();
    input_error(vec![], &o, "no strokes");
    input_error(open(vec![vec![[1., 1.]]]), &o, "one point");
    input_error(
        open(vec![vec![[1., 1.], [1., 1.], [1., 1.]]]),
        &o,
        "zero length",
    );
    input_error(open(vec![vec![]]), &o, "empty stroke");
    input_error(
        open(vec![vec![[1., 1.]], vec![[2., 2.], [2., 2.]]]),
        &o,
        "several zero-length strokes",
    );
}

#[test]
fn non_finite_coordinates_and_options_are_input_errors() {
    let o = ShapeOptions::default();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let m = input_error(open(vec![vec![[0., 0.], [bad, 1.], [2., 2.]]]), &o, "nan");
        assert!(m.contains("finite") || m.contains("NaN"), "{m}");
    }
    let sq = || open(vec![square(0., 0., 10.)]);
    for a in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        input_error(sq(), &opts(Some(a), None), "bad alpha");
    }
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        input_error(sq(), &opts(None, Some(h)), "bad step");
    }
    let c = vec![line([0., 0.], [1., 0.], 4)];
    for a in [0.0, -1.0, f64::NAN] {
        assert!(alpha_contours_curves(c.clone(), a, &o)
            .unwrap_err()
            .is_input());
    }
    assert!(alpha_contours_curves(vec![vec![[0., 0.]]], 1.0, &o)
        .unwrap_err()
        .is_input());
    assert!(alpha_contours_curves(vec![], 1.0, &o)
        .unwrap_err()
        .is_input());
}

// ---------------------------------------------------------------------------------------
// Duplicates, zero-length strokes
// ---------------------------------------------------------------------------------------

#[test]
fn duplicate_and_coincident_strokes() {
    let o = opts(Some(3.0), Some(0.5));
    let one = valid(open(vec![square(0., 0., 10.)]), &o, "square");
    let two = valid(
        open(vec![square(0., 0., 10.), square(0., 0., 10.)]),
        &o,
        "square twice",
    );
    assert_eq!(kinds(&one), kinds(&two));
    assert!((one.area - two.area).abs() <= 1e-6 * one.area.abs().max(1e-12));
    // the same open stroke three times, and reversed
    let l = line([0., 0.], [10., 5.], 20);
    let mut r = l.clone();
    r.reverse();
    valid(
        open(vec![l.clone(), l.clone(), r, l]),
        &o,
        "collinear copies",
    );
    // closed strokes exactly on top of each other, one of them given as open
    let mut s = open(vec![circle([0., 0.], 5., 64), circle([0., 0.], 5., 64)]);
    s[0].closed = true;
    valid(s, &o, "coincident circles");
    // automatic alpha on duplicates
    valid(
        open(vec![square(0., 0., 10.), square(0., 0., 10.)]),
        &ShapeOptions::default(),
        "square twice, auto alpha",
    );
}

#[test]
fn zero_length_strokes_are_dropped_with_a_warning() {
    let s = valid(
        open(vec![
            vec![[3., 3.], [3., 3.]],
            line([0., 0.], [10., 0.], 10),
            vec![[7., 7.]],
        ]),
        &opts(Some(2.0), Some(0.5)),
        "zero-length + line",
    );
    assert!(
        !s.warnings.is_empty(),
        "no warning about the dropped strokes"
    );
    // consecutive duplicate samples inside a stroke
    valid(
        open(vec![vec![
            [0., 0.],
            [0., 0.],
            [5., 0.],
            [5., 0.],
            [5., 0.],
            [5., 5.],
        ]]),
        &opts(Some(2.0), Some(0.5)),
        "repeated samples",
    );
}

// ---------------------------------------------------------------------------------------
// Collinear input
// ---------------------------------------------------------------------------------------

#[test]
fn all_strokes_collinear() {
    for alpha in [None, Some(0.5), Some(3.0), Some(100.0)] {
        let s = valid(
            open(vec![
                line([0., 0.], [10., 0.], 10),
                line([12., 0.], [20., 0.], 8),
                line([25., 0.], [30., 0.], 5),
            ]),
            &opts(alpha, None),
            &format!("collinear, alpha {alpha:?}"),
        );
        // a zero-area sketch: only slivers
        assert!(s.area < 1.0, "collinear sketch has area {}", s.area);
    }
    // diagonal, and exactly on a line through integer points
    valid(
        open(vec![
            line([0., 0.], [7., 7.], 7),
            line([9., 9.], [20., 20.], 11),
        ]),
        &opts(Some(3.0), None),
        "diagonal collinear",
    );
}

#[test]
fn overlapping_collinear_segments() {
    let o = opts(Some(2.0), Some(0.5));
    // partial overlap, containment, touching end to end, opposite directions
    valid(
        open(vec![vec![[0., 0.], [10., 0.]], vec![[5., 0.], [15., 0.]]]),
        &o,
        "partial overlap",
    );
    valid(
        open(vec![
            line([0., 0.], [10., 0.], 10),
            line([2., 0.], [8., 0.], 3),
        ]),
        &o,
        "contained",
    );
    valid(
        open(vec![vec![[0., 0.], [10., 0.]], vec![[10., 0.], [20., 0.]]]),
        &o,
        "end to end",
    );
    valid(
        open(vec![vec![[10., 0.], [0., 0.]], vec![[3., 0.], [13., 0.]]]),
        &o,
        "opposite directions",
    );
    // a square whose side is overlapped by a stroke sticking out of it
    valid(
        open(vec![square(0., 0., 10.), vec![[-5., 0.], [15., 0.]]]),
        &opts(Some(2.0), Some(0.5)),
        "square with overlapping side",
    );
    // the preprocessing skipped: overlapping curves straight into the core
    let c = vec![
        line([0., 0.], [10., 0.], 10),
        line([5., 0.], [15., 0.], 10),
        line([0., 0.], [0., 10.], 10),
    ];
    let s = alpha_contours_curves(
        alphacontours::intersections::insert_intersections(&c),
        2.0,
        &ShapeOptions::default(),
    )
    .unwrap();
    check(&s, "overlapping curves, no preprocessing");
}

// ---------------------------------------------------------------------------------------
// Junctions
// ---------------------------------------------------------------------------------------

#[test]
fn t_junctions_and_endpoints_on_strokes() {
    let o = opts(Some(1.5), Some(0.5));
    // endpoint exactly on the interior of another stroke's segment (not on a sample)
    valid(
        open(vec![
            vec![[-10., 0.], [10., 0.]],
            vec![[0.3, 0.], [0.3, 10.]],
        ]),
        &o,
        "T on a segment",
    );
    // endpoint exactly on a sample
    valid(
        open(vec![
            line([-10., 0.], [10., 0.], 20),
            line([0., 0.], [0., 10.], 10),
        ]),
        &o,
        "T on a sample",
    );
    // a square with strokes ending on each side, from inside and outside
    valid(
        open(vec![
            square(0., 0., 10.),
            vec![[5., 0.], [5., 5.]],
            vec![[10., 5.], [15., 5.]],
            vec![[0., 2.5], [5., 2.5]],
            vec![[2.5, 10.], [2.5, 14.]],
        ]),
        &o,
        "square with T-junctions",
    );
    // shared endpoints (an L, a V, an X made of 4 strokes meeting at one point)
    valid(
        open(vec![vec![[0., 0.], [10., 0.]], vec![[0., 0.], [0., 10.]]]),
        &o,
        "L",
    );
    valid(
        open(vec![
            vec![[0., 0.], [5., 5.]],
            vec![[10., 0.], [5., 5.]],
            vec![[0., 10.], [5., 5.]],
            vec![[10., 10.], [5., 5.]],
        ]),
        &o,
        "X of 4 strokes",
    );
    // a stroke whose endpoint lies on another's endpoint and continues it backwards
    valid(
        open(vec![
            vec![[0., 0.], [10., 0.]],
            vec![[10., 0.], [5., 0.], [5., 5.]],
        ]),
        &o,
        "backtracking continuation",
    );
}

#[test]
fn many_strokes_through_one_point() {
    // n segments crossing at their midpoints (an asterisk) and n spokes from a point.
    for n in [8usize, 40] {
        let star: Vec<Polyline> = (0..n)
            .map(|k| {
                let t = PI * k as f64 / n as f64;
                vec![
                    [10. * t.cos(), 10. * t.sin()],
                    [-10. * t.cos(), -10. * t.sin()],
                ]
            })
            .collect();
        timed(Duration::from_secs(60), "asterisk", || {
            valid(
                open(star),
                &ShapeOptions::default(),
                &format!("asterisk {n}"),
            )
        });
    }
    for n in [8usize, 24] {
        let spokes: Vec<Polyline> = (0..n)
            .map(|k| {
                let t = TAU * k as f64 / n as f64;
                vec![[0., 0.], [10. * t.cos(), 10. * t.sin()]]
            })
            .collect();
        timed(Duration::from_secs(60), "spokes", || {
            valid(
                open(spokes),
                &ShapeOptions::default(),
                &format!("spokes {n}"),
            )
        });
    }
    // Many spokes sharing their start point: no merge at the junction (the original
    // merges pairs into sharp Vs, whose cut ends then fan out ~n^2 crossing gap segments
    // around the centre: 83 s for 100 spokes before). Now no gap segment at the centre.
    let n = 400;
    let spokes: Vec<Polyline> = (0..n)
        .map(|k| {
            let t = TAU * k as f64 / n as f64;
            vec![[0., 0.], [10. * t.cos(), 10. * t.sin()]]
        })
        .collect();
    let s = timed(Duration::from_secs(60), "spokes 400", || {
        valid(open(spokes), &ShapeOptions::default(), "spokes 400")
    });
    assert_eq!(s.strokes.len(), n);
    assert!(
        s.gap_segments
            .iter()
            .all(|g| g[0][0].hypot(g[0][1]) > 1.0 && g[1][0].hypot(g[1][1]) > 1.0),
        "a gap segment near the junction"
    );
    // a pencil of lines through an interior point of a circle
    let mut c = vec![circle([0., 0.], 10., 200)];
    let first = c[0][0];
    c[0].push(first);
    for k in 0..12 {
        let t = PI * k as f64 / 12.0 + 0.01;
        c.push(vec![
            [2. + 8. * t.cos(), 1. + 8. * t.sin()],
            [2. - 8. * t.cos(), 1. - 8. * t.sin()],
        ]);
    }
    valid(open(c), &opts(Some(1.0), Some(0.25)), "pencil in a circle");
}

// ---------------------------------------------------------------------------------------
// Scale
// ---------------------------------------------------------------------------------------

/// A small sketch with a hole, a gap to close and an isolated stroke.
fn scene() -> Vec<Polyline> {
    let mut ring = circle([0., 0.], 10., 120);
    ring.push(ring[0]);
    vec![
        ring,
        line([-3., -3.], [3., 3.], 12),
        line([-3., 3.], [2.8, -2.8], 12),
        line([15., -5.], [15., 5.], 10),
    ]
}

fn transform(ps: &[Polyline], s: f64, off: Point) -> Vec<Polyline> {
    ps.iter()
        .map(|p| {
            p.iter()
                .map(|q| [q[0] * s + off[0], q[1] * s + off[1]])
                .collect()
        })
        .collect()
}

#[test]
fn tiny_and_huge_coordinates() {
    // alpha 6 fills the ring (the cross cuts it into four faces of inradius ~4.1); the
    // stroke beside it is joined by gap segments.
    let base = valid(open(scene()), &opts(Some(6.0), Some(0.5)), "scene");
    assert_eq!(kinds(&base).1, 0);
    assert!(base.area > 300.0, "{}", base.area);
    for scale in [1e-9, 1e-6, 1e3, 1e9, 1e12] {
        for off in [[0., 0.], [3.0 * scale, -7.0 * scale]] {
            let what = format!("scene scaled by {scale:e} offset {off:?}");
            let s = valid(
                open(transform(&scene(), scale, off)),
                &opts(Some(6.0 * scale), Some(0.5 * scale)),
                &what,
            );
            assert_eq!(kinds(&s), kinds(&base), "{what}");
            let rel = (s.area / (scale * scale) - base.area).abs() / base.area;
            assert!(
                rel < 1e-6,
                "{what}: area {} vs {}",
                s.area / (scale * scale),
                base.area
            );
        }
    }
}

#[test]
fn far_from_the_origin() {
    // A sketch of size 20 at 1e9: coordinates keep ~1e-7 absolute resolution.
    let s = valid(
        open(transform(&scene(), 1.0, [1e9, -1e9])),
        &opts(Some(4.0), Some(0.5)),
        "scene at 1e9",
    );
    assert!(s.area > 0.0);
    // A sketch far below the resolution of its coordinates: a clear error or a valid shape.
    for scale in [1e-4, 1e-6, 1e-9] {
        let what = format!("scene of size {scale:e} at 1e9");
        valid_or_clear_error(
            open(transform(&scene(), scale, [1e9, 1e9])),
            &ShapeOptions::default(),
            &what,
        );
    }
}

// ---------------------------------------------------------------------------------------
// Alpha at the extremes
// ---------------------------------------------------------------------------------------

#[test]
fn alpha_below_the_sample_spacing_warns_and_stays_valid() {
    for alpha in [0.4, 1e-3, 1e-9, 1e-300] {
        let s = valid(
            open(scene()),
            &opts(Some(alpha), Some(0.5)),
            &format!("alpha {alpha:e}"),
        );
        assert!(
            s.warnings.iter().any(|w| w.contains("sample spacing")),
            "alpha {alpha:e}: no spacing warning in {:?}",
            s.warnings
        );
    }
    // and no warning when alpha is larger than the spacing
    let s = valid(open(scene()), &opts(Some(4.0), Some(0.5)), "alpha 4");
    assert!(
        !s.warnings.iter().any(|w| w.contains("sample spacing")),
        "{:?}",
        s.warnings
    );
}

#[test]
fn alpha_larger_than_the_sketch() {
    // One component without holes, covering (at least) the convex hull of the ring.
    for alpha in [50.0, 1e6, 1e300] {
        let s = valid(
            open(scene()),
            &opts(Some(alpha), Some(0.5)),
            &format!("alpha {alpha:e}"),
        );
        assert_eq!(kinds(&s), (1, 0), "alpha {alpha:e}");
        assert!(
            s.area >= PI * 100.0 * 0.99,
            "alpha {alpha:e}: area {}",
            s.area
        );
    }
    // two parallel lines: the rectangle between them
    let s = valid(
        open(vec![
            line([0., 0.], [10., 0.], 10),
            line([0., 5.], [10., 5.], 10),
        ]),
        &opts(Some(1e9), Some(0.5)),
        "two lines, huge alpha",
    );
    assert!((s.area - 50.0).abs() < 1e-6, "{}", s.area);
}

// ---------------------------------------------------------------------------------------
// Curves given to the core without preprocessing
// ---------------------------------------------------------------------------------------

#[test]
fn raw_curves_with_degeneracies() {
    let o = ShapeOptions::default();
    let cases: Vec<(&str, Vec<Polyline>)> = vec![
        (
            "repeated samples",
            vec![vec![[0., 0.], [0., 0.], [1., 0.], [1., 0.], [2., 1.]]],
        ),
        (
            "spike back onto itself",
            vec![vec![[0., 0.], [5., 0.], [0., 0.], [0., 5.]]],
        ),
        (
            "self-crossing",
            vec![vec![[0., 0.], [5., 5.], [5., 0.], [0., 5.]]],
        ),
        (
            "curve on curve",
            vec![line([0., 0.], [5., 0.], 5), line([0., 0.], [5., 0.], 7)],
        ),
        (
            "closed triangle + point curve",
            vec![vec![[0., 0.], [4., 0.], [0., 4.], [0., 0.]], vec![[9., 9.]]],
        ),
    ];
    for (what, c) in cases {
        let c = alphacontours::intersections::insert_intersections(&c);
        match alpha_contours_curves(c, 1.5, &o) {
            Ok(s) => check(&s, what),
            Err(e) => assert!(!e.to_string().is_empty(), "{what}"),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Found by the property tests (tests/test_properties.py)
// ---------------------------------------------------------------------------------------

/// Three strokes meeting at their end points in a right triangle with two sharp
/// corners: the third side is missing from the preprocessed curves (a silently wrong
/// shape: `validate` only sees the preprocessed curves), and with a larger step the
/// pipeline panics (a NaN crossing point of two gap segments, see below, reaches the
/// R-tree bulk load of `snap`).
#[test]
#[ignore = "known bug (preprocess merge/split of a closed chain of strokes; intersections::crossing_point NaN): run with --ignored"]
fn triangle_of_three_strokes_keeps_every_side() {
    let tri = |s: f64| {
        open(vec![
            vec![[0., s], [s, 0.]],
            vec![[0., 0.], [s, 0.]],
            vec![[0., s], [0., 0.]],
        ])
    };
    for (s, h, alpha) in [(10.0, 2.5, 6.0), (10.0, 0.25, 6.0), (1.0, 0.25, 0.6)] {
        let what = format!("triangle {s}, step {h}");
        let shape = valid(tri(s), &opts(Some(alpha), Some(h)), &what);
        // every side is covered by the preprocessed strokes
        let side = line([0., s], [0., 0.], 20);
        let tol = 0.5 * h + 1e-9 * s;
        let covered = |p: Point| {
            shape.strokes.iter().any(|c| {
                c.windows(2)
                    .any(|w| alphacontours::geom::point_segment_dist2(p, w[0], w[1]) <= tol * tol)
            })
        };
        let missing: Vec<Point> = side.iter().copied().filter(|&p| !covered(p)).collect();
        assert!(
            missing.is_empty(),
            "{what}: the side x = 0 is missing: {missing:?}"
        );
    }
}

/// `segment_intersection` of two nearly collinear segments that the exact predicates see
/// as properly crossing: `crossing_point` divides by a denominator that rounds to 0 and
/// returns NaN (gap segments of the triangle above).
#[test]
#[ignore = "known bug (intersections::crossing_point): run with --ignored"]
fn nearly_parallel_crossing_is_finite() {
    use alphacontours::intersections::{segment_intersection, SegmentIntersection};
    let cases = [
        (
            [1.7386956521739136, 8.261304347826087],
            [3.9126086956521737, 6.087391304347826],
            [2.3913041304347833, 7.608695869565217],
            [4.347391304347827, 5.652608695652173],
        ),
        (
            [1.7386956521739136, 8.261304347826087],
            [4.347391304347827, 5.652608695652173],
            [2.3913041304347833, 7.608695869565217],
            [4.34826043478261, 5.65173956521739],
        ),
        // two resampled copies of one segment (tests/fuzz_corpus/sketch/nan-nearly-parallel)
        (
            [2.4390243902439046e-05, 0.00012195121951219523],
            [0.09092904656319288, 0.45464523281596436],
            [0.0, 0.0],
            [0.09090909090909101, 0.45454545454545503],
        ),
    ];
    for (a, b, c, d) in cases {
        let pts = match segment_intersection(a, b, c, d) {
            Some(SegmentIntersection::Point(q)) => vec![q],
            Some(SegmentIntersection::Overlap(p, q)) => vec![p, q],
            None => vec![],
        };
        for q in pts {
            assert!(
                q[0].is_finite() && q[1].is_finite(),
                "{a:?} {b:?} x {c:?} {d:?}: {q:?}"
            );
            for k in 0..2 {
                let lo = a[k].min(b[k]).max(c[k].min(d[k])) - 1e-9;
                let hi = a[k].max(b[k]).min(c[k].max(d[k])) + 1e-9;
                assert!(q[k] >= lo && q[k] <= hi, "{q:?} outside both boxes");
            }
        }
    }
}

/// Found by pyfuzz: `boundaryCurve{2147483647}` made the `.m` reader allocate 2^31
/// curves, and a `_curves.m` point count of 1e10 a 160 GB buffer (aborts that kill the
/// Python process); a count of `usize::MAX` overflowed (a panic). Now input errors.
#[test]
fn huge_counts_in_matlab_files_are_input_errors() {
    use alphacontours::io::matlab::{read_curves_m_str, read_m_str};
    let e = read_m_str(
        "boundaryCurve{2147483647} = [0, 0; 10, 0; ];\nopenCurve = [true];\n",
        "a.m",
    )
    .unwrap_err();
    assert!(e.is_input() && e.to_string().contains("2147483647"), "{e}");
    for n in ["10000000000", "18446744073709551615"] {
        let text = format!("nCurves\n1\ncurve1\n{n}\n0 0 1 1\n");
        let e = read_curves_m_str(&text, "a_curves.m").unwrap_err();
        assert!(e.is_input(), "{e}");
    }
    let text = "nCurves\n18446744073709551615\ncurve1\n2\n0 0 1 1\n";
    assert!(read_curves_m_str(text, "a_curves.m")
        .unwrap_err()
        .is_input());
}

/// Found by pyfuzz: an elliptic arc to an end point beyond the `f32` range
/// (`A5 5 0 1 0 1e39 0`) made usvg loop forever; now an input error, fast.
#[test]
fn svg_numbers_beyond_f32_are_input_errors() {
    use alphacontours::io::svg::read_svg_str;
    for d in [
        "M0 0 A5 5 0 1 0 1e39 0",
        "M0 0 a5 5 0 1 0 13.5e38 0",
        "M0 0 L 1e39 0",
        "M0 0 L1 1 A5 5 0 1 0 340282350000000000000000000000000000001 0",
        // found by fuzzing: an arc this large took minutes in the parser
        "M0 0 A5 5 0 1 0 1e38 0",
        "M0 0 a5 5 0 1 0 2e21 0",
    ] {
        let text =
            format!("<svg xmlns='http://www.w3.org/2000/svg'><path d='{d}' stroke='black'/></svg>");
        let e = timed(Duration::from_secs(10), d, || read_svg_str(&text, "a.svg")).unwrap_err();
        assert!(
            e.is_input() && e.to_string().contains("out of range"),
            "{d}: {e}"
        );
    }
    // large but in range, and numbers in other attributes, are fine
    let text = "<svg xmlns='http://www.w3.org/2000/svg'><path id='p1e99' d='M0 0 L 3e38 0' \
                stroke='black'/></svg>";
    assert_eq!(read_svg_str(text, "a.svg").unwrap().len(), 1);
    let circle = "<svg xmlns='http://www.w3.org/2000/svg'><circle r='1e25' stroke='black'/></svg>";
    let e = timed(Duration::from_secs(10), "circle", || {
        read_svg_str(circle, "a.svg")
    })
    .unwrap_err();
    assert!(e.to_string().contains("elliptic arcs"), "{e}");
}
