use super::*;

use crate::test_support::line;

#[test]
fn a_target_behind_a_vertex_within_the_tolerance_is_not_free() {
    // p ends a stroke; another stroke starts at `near` and goes on to `far`, both on
    // p's ray (up to rounding: the coordinates are translated). The segment p -> far
    // passes through `near`, so only `near` may be a gap target, whatever the
    // rounding.
    let dir = [-0.562, -7.0];
    let mut taken_far = 0;
    for k in 0..200 {
        let dx = 32.0 + k as f64 * 0.37;
        let t = |p: Point| [p[0] + dx, p[1]];
        let p0 = t([1., 5.]);
        let near = t([1. + 0.0714 * dir[0], 5. + 0.0714 * dir[1]]);
        let far = t([1. + 0.1 * dir[0], 5. + 0.1 * dir[1]]);
        let c = vec![vec![p0, t([3., 5.2])], vec![near, far, t([-2.0, 2.5])]];
        let g = gap_segments(&c, 2.5, GapRule::PerComponent, GapTargets::Samples);
        taken_far += g
            .iter()
            .filter(|s| s.contains(&p0) && s.contains(&far))
            .count();
    }
    assert_eq!(taken_far, 0);
}

#[test]
fn the_visibility_test_in_pieces_is_the_one_box_test() {
    // random strokes; every vertex pair tested with pieces (short chunk length) and
    // with one box (chunk length 0), with and without the blocker cache
    let mut seed = 12345u64;
    let mut rnd = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let curves: Vec<Polyline> = (0..40)
        .map(|_| {
            let (x, y) = (100.0 * rnd(), 100.0 * rnd());
            (0..4)
                .map(|k| [x + 3.0 * k as f64 * rnd(), y + 3.0 * k as f64 * rnd()])
                .collect()
        })
        .collect();
    let g = SketchGraph::new(&curves);
    let segs = SegQuery::new(&curves, &g);
    let (mut same, mut blocked) = (0, 0);
    let mut cache = None;
    for vp in 0..g.len() as u32 {
        for vq in (0..g.len() as u32).step_by(7) {
            if vq == vp {
                continue;
            }
            let t = Target::Vertex(vq);
            let n = &mut 0;
            let one = meets_sketch(&segs, &g, vp, t, 1e-9, 0.0, &mut None, n);
            let pieces = meets_sketch(&segs, &g, vp, t, 1e-9, 0.5, &mut None, n);
            let cached = meets_sketch(&segs, &g, vp, t, 1e-9, 0.5, &mut cache, n);
            assert_eq!(one, pieces, "{vp} {vq}");
            assert_eq!(one, cached, "{vp} {vq}");
            same += 1;
            blocked += one as usize;
        }
    }
    assert!(
        same > 1000 && blocked > same / 4 && blocked < same,
        "{same} {blocked}"
    );
}

#[test]
fn beyond_the_diagonal_the_gaps_do_not_change() {
    let c = vec![
        line([0., 0.], [10., 0.], 10),
        line([12., 1.], [12., 9.], 8),
        line([10., 10.], [0., 11.], 10),
    ];
    let at = |alpha| gap_segments(&c, alpha, GapRule::PerComponent, GapTargets::Continuous);
    let diag = 16.0; // the bounding box is 12 x 11
    let reference = at(1.01 * diag);
    assert!(!reference.is_empty());
    for alpha in [2.0 * diag, 1e3, 1e6, 1e12] {
        assert_eq!(at(alpha), reference, "alpha {alpha}");
    }
}

#[test]
fn samples_on_the_same_stroke_inside_the_ball_are_connected() {
    let c = vec![line([0., 0.], [10., 0.], 10)];
    assert!(gap_segments(&c, 3.0, GapRule::PerComponent, GapTargets::Samples).is_empty());
}

#[test]
fn a_parallel_stroke_gets_min_and_max_angle_segments() {
    // Endpoint (0,0) of the lower stroke, tangent pointing to -x; the upper stroke at
    // y = 1 has samples within alpha = 2.5 at x = 0, 1, 2 (and -1, -2 beyond).
    let c = vec![line([0., 0.], [10., 0.], 10), line([-5., 1.], [5., 1.], 10)];
    let g = gap_segments(&c, 2.5, GapRule::PerComponent, GapTargets::Samples);
    // from (0,0): the extreme angles reach (-2,1) and (2,1); from (5,1), the upper
    // stroke's end, (3,0) and (7,0); from (10,0) and (-5,1) nothing is within alpha.
    let has = |a: Point, b: Point| g.contains(&[a, b]) || g.contains(&[b, a]);
    assert!(has([0., 0.], [-2., 1.]) && has([0., 0.], [2., 1.]), "{g:?}");
    assert!(has([5., 1.], [3., 0.]) && has([5., 1.], [7., 0.]), "{g:?}");
    assert_eq!(g.len(), 4, "{g:?}");
}

#[test]
fn segments_crossing_a_stroke_are_rejected() {
    // A wall between the endpoint and the other stroke.
    let c = vec![
        line([0., 0.], [-10., 0.], 10),
        line([3., -5.], [3., 5.], 10),
        line([4., -5.], [4., 5.], 10),
    ];
    let g = gap_segments(&c, 4.5, GapRule::PerComponent, GapTargets::Samples);
    let from_origin: Vec<_> = g.iter().filter(|s| s.contains(&[0., 0.])).collect();
    assert!(
        !from_origin.is_empty(),
        "the endpoint reaches the wall: {g:?}"
    );
    for s in from_origin {
        for p in s {
            assert!(p[0] <= 3.0, "a segment crossed the wall: {s:?}");
        }
    }
}

#[test]
fn per_component_keeps_more_than_the_original_rule() {
    // Endpoint facing two separate strokes inside its ball.
    let c = vec![
        line([0., 0.], [-10., 0.], 10),
        line([1., -3.], [1., -1.], 4),
        line([1., 1.], [1., 3.], 4),
    ];
    let a = gap_segments(&c, 3.5, GapRule::PerComponent, GapTargets::Samples);
    let b = gap_segments(&c, 3.5, GapRule::TwoPerEndpoint, GapTargets::Samples);
    assert!(a.len() > b.len(), "{a:?} vs {b:?}");
}

#[test]
fn a_stroke_across_the_tangent_ray_gets_the_gap_where_the_ray_meets_it() {
    // Endpoint (0,0) of a stroke along +x, outward tangent -x; a wall at x = -2
    // crosses the angle cut (angle 0 = 2 pi). The sample rule ends the extreme-angle
    // segments at the wall samples nearest to y = 0, which move with the sampling;
    // the continuous rule ends them at (-2, 0) for any sampling.
    let stroke = line([0., 0.], [10., 0.], 10);
    for n in [7usize, 10, 29] {
        let wall: Polyline = (0..=n)
            .map(|i| [-2.0, -4.3 + 8.0 * i as f64 / n as f64])
            .collect();
        let c = vec![stroke.clone(), wall];
        let g = gap_segments(&c, 3.0, GapRule::PerComponent, GapTargets::Continuous);
        let to_wall: Vec<_> = g
            .iter()
            .filter(|s| s.contains(&[0., 0.]) && (s[0][0] < -1.0 || s[1][0] < -1.0))
            .collect();
        assert_eq!(to_wall.len(), 1, "n = {n}: {g:?}");
        let q = if to_wall[0][0] == [0., 0.] {
            to_wall[0][1]
        } else {
            to_wall[0][0]
        };
        assert!(
            (q[0] + 2.0).abs() < 1e-12 && q[1].abs() < 1e-12,
            "n = {n}: {q:?}"
        );
        let s = gap_segments(&c, 3.0, GapRule::PerComponent, GapTargets::Samples);
        assert!(
            s.iter()
                .all(|s| s[0][1] != 0.0 || s[1][1] != 0.0 || s[0][0] >= 0.0),
            "{s:?}"
        );
    }
}

/// Gap segments with connectivity `conn` (sample targets, per-component rule), the
/// crossings inserted into `before` first.
fn gaps_with(before: &[Polyline], alpha: f64, conn: Connectivity) -> Vec<[Point; 2]> {
    let after = crate::intersections::insert_intersections(before);
    let opts = GapOptions {
        rule: GapRule::TwoPerEndpoint,
        targets: GapTargets::Samples,
        connectivity: conn,
    };
    gap_segments_with(&after, alpha, opts, Some(before))
}

#[test]
fn the_original_connectivity_joins_points_connected_through_a_third_stroke() {
    // p = (0, 0.5) ends curve 0, which crosses curve 1 at (0, 0); curve 1 crosses
    // curve 2 at (1, 0). Curve 2's samples near p are connected to p through curve 1
    // (the paper: no gap to them); the original sees no crossing of curves 0 and 2.
    let c = vec![
        vec![[0., 0.5], [0., -1.5]],
        vec![[-0.5, 0.], [0.5, 0.], [1.5, 0.]],
        vec![[1., -0.5], [1., 0.5]],
    ];
    let from_p = |g: &[[Point; 2]]| -> Vec<[Point; 2]> {
        g.iter()
            .filter(|s| s.contains(&[0., 0.5]))
            .copied()
            .collect()
    };
    let paper = gaps_with(&c, 1.2, Connectivity::Paper);
    let original = gaps_with(&c, 1.2, Connectivity::Original);
    assert!(from_p(&paper).is_empty(), "{paper:?}");
    let to_curve2 = from_p(&original).iter().any(|s| s.contains(&[1., 0.5]));
    assert!(to_curve2, "{original:?}");
    // and the paper's connectivity through gap_segments_with is gap_segments
    let after = crate::intersections::insert_intersections(&c);
    assert_eq!(
        gap_segments(&after, 1.2, GapRule::TwoPerEndpoint, GapTargets::Samples),
        paper
    );
}

#[test]
fn the_original_connectivity_joins_a_junction_the_paper_sees_connected() {
    // curve 1 starts on a sample of curve 0 (a junction, no proper crossing): the
    // paper sees the two connected at the shared sample, the original does not
    let c = vec![line([0., 0.], [4., 0.], 4), vec![[2., 0.], [2., 0.6]]];
    let paper = gaps_with(&c, 1.5, Connectivity::Paper);
    let original = gaps_with(&c, 1.5, Connectivity::Original);
    let from_tip = |g: &[[Point; 2]]| g.iter().filter(|s| s.contains(&[2., 0.6])).count();
    assert_eq!(from_tip(&paper), 0, "{paper:?}");
    assert_eq!(from_tip(&original), 2, "{original:?}");
}

#[test]
fn crossing_strokes_are_connected_through_their_shared_sample() {
    // Two strokes crossing at (0,0), the crossing inserted as a shared sample; the
    // endpoint of the short stroke is within alpha of the other stroke's samples but
    // connected to them through the crossing.
    let c = vec![
        vec![[-2., 0.], [-1., 0.], [0., 0.], [1., 0.], [2., 0.]],
        vec![[0., -3.], [0., -1.5], [0., 0.], [0., 0.8]],
    ];
    let g = gap_segments(&c, 2.5, GapRule::PerComponent, GapTargets::Samples);
    assert!(!g.iter().any(|s| s.contains(&[0., 0.8])), "{g:?}");
}

#[test]
fn the_packed_angles_sort_as_total_cmp() {
    let xs = [
        0.0,
        -0.0,
        1e-300,
        1e-10,
        1.0,
        std::f64::consts::PI,
        std::f64::consts::TAU,
        -1.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MIN_POSITIVE,
    ];
    for a in xs {
        for b in xs {
            assert_eq!(
                total_order_bits(a).cmp(&total_order_bits(b)),
                a.total_cmp(&b),
                "{a} {b}"
            );
        }
    }
}
