use super::*;
use crate::geom::Polyline;

#[test]
fn prepared_candidates_give_the_same_test_and_stale_ones_are_ignored() {
    // rings of several sizes, some with a gap, and a few strokes across them
    let mut curves: Vec<Polyline> = Vec::new();
    for k in 0..12 {
        let (cx, cy) = ((k % 4) as f64 * 30.0, (k / 4) as f64 * 30.0);
        let mut c = circle(cx, cy, 4.0 + k as f64, 200 + 40 * k);
        if k % 3 == 0 {
            c.truncate(c.len() - 6);
        }
        curves.push(c);
    }
    curves.push(crate::test_support::line([-10.0, 5.0], [100.0, 40.0], 300));
    let curves = crate::intersections::insert_intersections(&curves);
    let a = Arrangement::build_noded(&curves, &[], 1e-9).unwrap();
    let b = Arrangement::build_noded(&curves[..6], &[], 1e-9).unwrap();
    let same = |x: &BallTest, y: &BallTest| {
        assert_eq!(x.exterior, y.exterior);
        assert_eq!(x.clearance, y.clearance);
        assert_eq!(x.centre, y.centre);
    };
    for alpha in [1.0, 3.0, 6.0, 9.0] {
        for distance in [BallDistance::Segments, BallDistance::Vertices] {
            let dt = a.sites.as_ref().expect("the pipeline's triangulation");
            let pre = voronoi_candidates(dt, a.n_frame, alpha, distance, None, false);
            let plain = empty_ball_test_with_input(&a, alpha, distance, None).unwrap();
            let prepared =
                empty_ball_test_prepared(&a, alpha, distance, None, Some(pre.clone())).unwrap();
            same(&plain, &prepared);
            // candidates of other sites are recomputed, not used
            let plain_b = empty_ball_test_with_input(&b, alpha, distance, None).unwrap();
            let stale = empty_ball_test_prepared(&b, alpha, distance, None, Some(pre)).unwrap();
            same(&plain_b, &stale);
        }
    }
    // the hook runs on the arrangement's own triangulation (on another thread when
    // large and when there are two threads), with `parallel` false then
    let n: usize = curves.iter().map(|c| c.len()).sum();
    assert!(n + 4 >= crate::arrangement::OVERLAP_MIN_VERTICES);
    let (arr, seen) = Arrangement::build_noded_with(
        &curves,
        &[],
        1e-9,
        Some(|dt: &SiteDt, n_frame: usize, parallel: bool| (dt.num_vertices(), n_frame, parallel)),
    )
    .unwrap();
    let (nv, nf, parallel) = seen.expect("the hook's result");
    assert_eq!((nv, nf), (arr.cdt.num_vertices(), arr.n_frame));
    assert_eq!(parallel, crate::parallel::max_threads() < 2);
}

fn circle(cx: f64, cy: f64, r: f64, n: usize) -> Polyline {
    let mut p: Polyline = (0..n)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            [cx + r * t.cos(), cy + r * t.sin()]
        })
        .collect();
    p.push(p[0]);
    p
}

#[test]
fn circle_interior_is_exterior_only_below_its_radius() {
    let arr = Arrangement::build(&[circle(0., 0., 10., 200)], &[]).unwrap();
    let t = empty_ball_test(&arr, 9.0, BallDistance::Segments).unwrap();
    assert!(t.exterior[1]);
    assert!((t.clearance[1] - 10.0).abs() < 0.01, "{}", t.clearance[1]);
    let t = empty_ball_test(&arr, 10.5, BallDistance::Segments).unwrap();
    assert!(!t.exterior[1]);
    // area below pi alpha^2 is skipped entirely
    let t = empty_ball_test(&arr, 11.0, BallDistance::Segments).unwrap();
    assert_eq!(t.n_tested, 0);
}

#[test]
fn coarse_samples_still_find_the_inscribed_circle() {
    // A 10 x 10 square with one vertex per corner only: the single point-Voronoi
    // vertex is the centre; a square with 1 sample per side shifted off-centre would
    // miss it, the ascent recovers 5 - 1e-6.
    let sq = vec![
        [0., 0.],
        [3., 0.],
        [10., 0.],
        [10., 7.],
        [10., 10.],
        [0., 10.],
        [0., 0.],
    ];
    let arr = Arrangement::build(&[sq], &[]).unwrap();
    let t = empty_ball_test(&arr, 4.99, BallDistance::Segments).unwrap();
    assert!(t.exterior[1]);
    assert!((t.clearance[1] - 5.0).abs() < 1e-5, "{}", t.clearance[1]);
    let t = empty_ball_test(&arr, 5.01, BallDistance::Segments).unwrap();
    assert!(!t.exterior[1]);
}

#[test]
fn vertex_distance_overestimates_segment_distance() {
    // A coarse square: 4 vertices. The vertex distance from the centre is the
    // half-diagonal, the segment distance the half-side.
    let sq = vec![[0., 0.], [10., 0.], [10., 10.], [0., 10.], [0., 0.]];
    let arr = Arrangement::build(&[sq], &[]).unwrap();
    let tv = empty_ball_test(&arr, 1.0, BallDistance::Vertices).unwrap();
    let ts = empty_ball_test(&arr, 1.0, BallDistance::Segments).unwrap();
    assert!(
        (tv.clearance[1] - 50f64.sqrt()).abs() < 1e-9,
        "{:?} {:?}",
        tv.clearance,
        ts.clearance
    );
    assert!((ts.clearance[1] - 5.0).abs() < 1e-9);
    // At alpha = 5.5 (area 100 > pi 5.5^2, so the face is tested) only the vertex
    // measure calls the square exterior, wrongly: no disc of radius 5.5 fits in it.
    assert!(
        empty_ball_test(&arr, 5.5, BallDistance::Vertices)
            .unwrap()
            .exterior[1]
    );
    assert!(
        !empty_ball_test(&arr, 5.5, BallDistance::Segments)
            .unwrap()
            .exterior[1]
    );
}

#[test]
fn a_face_is_decided_on_the_input_circle_not_on_its_chords() {
    // The input: a circle of radius 10 (2000 edges); the arrangement: its inscribed
    // 9-gon (inradius 10 cos 20deg = 9.397), deviation 10 - 9.397 = 0.603.
    let dense = circle(0., 0., 10., 2000);
    let coarse = circle(0., 0., 10., 9);
    let dev = 10.0 * (1.0 - (std::f64::consts::PI / 9.0).cos());
    let arr = Arrangement::build(&[coarse], &[]).unwrap();
    let input = InputGeometry {
        curves: std::slice::from_ref(&dense),
        spans: &[],
        gaps: &[],
        deviation: dev,
        local: None,
    };
    for (alpha, chords, on_input) in [(9.3, true, true), (9.7, false, true), (10.1, false, false)] {
        let t = empty_ball_test(&arr, alpha, BallDistance::Segments).unwrap();
        assert_eq!(t.exterior[1], chords, "alpha {alpha}");
        let t =
            empty_ball_test_with_input(&arr, alpha, BallDistance::Segments, Some(&input)).unwrap();
        assert_eq!(t.exterior[1], on_input, "alpha {alpha}");
    }
    let t = empty_ball_test_with_input(&arr, 9.7, BallDistance::Segments, Some(&input)).unwrap();
    assert!((t.clearance[1] - 10.0).abs() < 1e-3, "{}", t.clearance[1]);
    // The other way: the input bulges into the face (a 9-gon whose sides are arcs of
    // radius 10 centred outside, through the same vertices): the chords say exterior
    // at 9.3, the input says interior.
    let mut bulged: Polyline = Vec::new();
    for i in 0..9 {
        let a = coarse_vertex(i);
        let b = coarse_vertex(i + 1);
        let m = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        let half = crate::geom::dist(a, b) / 2.0;
        let r = 10.0f64;
        let off = (r * r - half * half).sqrt(); // arc centre beyond the chord
        let nrm = crate::geom::norm(m);
        let c = [m[0] / nrm * (nrm + off), m[1] / nrm * (nrm + off)];
        let (ta, tb) = (
            (a[1] - c[1]).atan2(a[0] - c[0]),
            (b[1] - c[1]).atan2(b[0] - c[0]),
        );
        let mut tb2 = tb;
        while tb2 - ta > std::f64::consts::PI {
            tb2 -= 2.0 * std::f64::consts::PI;
        }
        while ta - tb2 > std::f64::consts::PI {
            tb2 += 2.0 * std::f64::consts::PI;
        }
        for k in 0..100 {
            let t = ta + (tb2 - ta) * k as f64 / 100.0;
            bulged.push([c[0] + r * t.cos(), c[1] + r * t.sin()]);
        }
    }
    bulged.push(bulged[0]);
    let sag = 10.0 - (10.0f64 * 10.0 - (10.0 * (std::f64::consts::PI / 9.0).sin()).powi(2)).sqrt();
    let input = InputGeometry {
        curves: std::slice::from_ref(&bulged),
        spans: &[],
        gaps: &[],
        deviation: sag + 1e-9,
        local: None,
    };
    let arr = Arrangement::build(&[circle(0., 0., 10., 9)], &[]).unwrap();
    assert!(
        empty_ball_test(&arr, 9.3, BallDistance::Segments)
            .unwrap()
            .exterior[1]
    );
    let t = empty_ball_test_with_input(&arr, 9.3, BallDistance::Segments, Some(&input)).unwrap();
    assert!(!t.exterior[1], "{}", t.clearance[1]);
    assert!(
        (t.clearance[1] - (9.397 - sag)).abs() < 1e-2,
        "{} {sag}",
        t.clearance[1]
    );
    // the vertex distance ignores the input
    assert!(
        empty_ball_test_with_input(&arr, 9.3, BallDistance::Vertices, Some(&input))
            .unwrap()
            .exterior[1]
    );
}

fn coarse_vertex(i: usize) -> [f64; 2] {
    let t = 2.0 * std::f64::consts::PI * (i % 9) as f64 / 9.0;
    [10.0 * t.cos(), 10.0 * t.sin()]
}
