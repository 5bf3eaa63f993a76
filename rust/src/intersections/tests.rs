//! Tests of the intersection queries.

use super::segment::crossing_point;
use super::*;
use crate::geom::{dist2, point_segment_dist2, Point, Polyline};

/// Tiny deterministic PRNG (xorshift64*).
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn f(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn nearly_parallel_crossing_is_finite() {
    // Found by fuzzing: the exact predicates see a proper crossing, but the
    // denominator of the constructed point rounds to zero (a NaN sample before).
    let (a, b) = (
        [2.4390243902439046e-05, 0.00012195121951219523],
        [0.09092904656319288, 0.45464523281596436],
    );
    let (c, d) = ([0.0, 0.0], [0.09090909090909101, 0.45454545454545503]);
    for (p, q, r, s) in [(a, b, c, d), (c, d, a, b), (b, a, d, c)] {
        let x = crossing_point(p, q, r, s);
        assert!(x[0].is_finite() && x[1].is_finite(), "{x:?}");
        assert!(point_segment_dist2(x, p, q) < 1e-20 || point_segment_dist2(x, r, s) < 1e-20);
    }
    // Exactly parallel input (zero denominator) cannot reach it through
    // segment_intersection, but the construction itself stays finite.
    let x = crossing_point([0., 0.], [1., 1.], [0., 1e-300], [1., 1. + 1e-300]);
    assert!(x[0].is_finite() && x[1].is_finite());
}

#[test]
fn segment_intersection_cases() {
    use SegmentIntersection::*;
    assert_eq!(
        segment_intersection([0., 0.], [2., 2.], [0., 2.], [2., 0.]),
        Some(Point([1., 1.]))
    );
    // T-junction: the end point is returned exactly
    assert_eq!(
        segment_intersection([0., 0.], [2., 0.], [0.3, 0.], [1., 1.]),
        Some(Point([0.3, 0.]))
    );
    // shared end point
    assert_eq!(
        segment_intersection([0., 0.], [1., 1.], [1., 1.], [2., 0.]),
        Some(Point([1., 1.]))
    );
    // collinear overlap
    assert_eq!(
        segment_intersection([0., 0.], [2., 0.], [3., 0.], [1., 0.]),
        Some(Overlap([1., 0.], [2., 0.]))
    );
    // collinear touching at one point
    assert_eq!(
        segment_intersection([0., 0.], [1., 1.], [1., 1.], [2., 2.]),
        Some(Point([1., 1.]))
    );
    // collinear disjoint, parallel, apart
    assert_eq!(
        segment_intersection([0., 0.], [1., 0.], [2., 0.], [3., 0.]),
        None
    );
    assert_eq!(
        segment_intersection([0., 0.], [1., 0.], [0., 1.], [1., 1.]),
        None
    );
    assert_eq!(
        segment_intersection([0., 0.], [1., 0.], [2., -1.], [2., 1.]),
        None
    );
    // vertical overlap
    assert_eq!(
        segment_intersection([0., 0.], [0., 2.], [0., 1.], [0., 5.]),
        Some(Overlap([0., 1.], [0., 2.]))
    );
}

fn brute_force(curves: &[Polyline]) -> Vec<(SegId, SegId)> {
    let index = SegmentIndex::new(curves);
    let mut segs = Vec::new();
    for (ci, c) in curves.iter().enumerate() {
        for k in 0..c.len() - 1 {
            segs.push((SegId { curve: ci, seg: k }, c[k], c[k + 1]));
        }
    }
    let mut out = Vec::new();
    for i in 0..segs.len() {
        for j in i + 1..segs.len() {
            let (x, y) = (segs[i], segs[j]);
            if index.adjacent(x.0, y.0) {
                continue;
            }
            if crate::geom::segments_intersect(x.1, x.2, y.1, y.2) {
                out.push((x.0, y.0));
            }
        }
    }
    out
}

fn random_curves(rng: &mut Rng, n: usize, len: usize) -> Vec<Polyline> {
    (0..n)
        .map(|_| {
            let mut p = [rng.f() * 10.0, rng.f() * 10.0];
            let mut c = vec![p];
            for _ in 0..len {
                // Snap some coordinates to a coarse grid to create degeneracies.
                let mut q = [p[0] + rng.f() * 2.0 - 1.0, p[1] + rng.f() * 2.0 - 1.0];
                if rng.f() < 0.3 {
                    q = [(q[0] * 2.0).round() / 2.0, (q[1] * 2.0).round() / 2.0];
                }
                if q != p {
                    c.push(q);
                    p = q;
                }
            }
            c
        })
        .filter(|c| c.len() >= 2)
        .collect()
}

#[test]
fn rtree_matches_brute_force() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for round in 0..5 {
        let curves = random_curves(&mut rng, 20 + round * 5, 12);
        let index = SegmentIndex::new(&curves);
        let fast: Vec<(SegId, SegId)> = index
            .all_intersections()
            .iter()
            .map(|c| (c.a, c.b))
            .collect();
        let slow = brute_force(&curves);
        assert_eq!(fast, slow, "round {round}");
        assert!(!fast.is_empty());

        // first_hit against brute force on random query segments
        for _ in 0..200 {
            let a = [rng.f() * 12.0 - 1.0, rng.f() * 12.0 - 1.0];
            let b = [rng.f() * 12.0 - 1.0, rng.f() * 12.0 - 1.0];
            let skip_curve = (rng.next_u64() % 4) as usize;
            let got = index.first_hit(a, b, 1e-7, 1.0 - 1e-7, |id| id.curve == skip_curve);
            let mut want: Option<(f64, SegId)> = None;
            for (ci, c) in curves.iter().enumerate() {
                for k in 0..c.len() - 1 {
                    let id = SegId { curve: ci, seg: k };
                    if ci == skip_curve {
                        continue;
                    }
                    let ts: Vec<f64> = match segment_intersection(a, b, c[k], c[k + 1]) {
                        None => vec![],
                        Some(SegmentIntersection::Point(p)) => vec![param_along(a, b, p)],
                        Some(SegmentIntersection::Overlap(p, q)) => {
                            vec![param_along(a, b, p), param_along(a, b, q)]
                        }
                    };
                    for t in ts {
                        if t > 1e-7
                            && t < 1.0 - 1e-7
                            && want.is_none_or(|(wt, wid)| t < wt || (t == wt && id < wid))
                        {
                            want = Some((t, id));
                        }
                    }
                }
            }
            assert_eq!(got, want);
        }
    }
}

#[test]
fn grid_matches_rtree() {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    for round in 0..8 {
        let mut curves = random_curves(&mut rng, 10 + round * 10, 5 + round * 3);
        if round % 2 == 1 {
            // a closed loop and an axis-aligned, exactly collinear pair
            curves.push(vec![[1., 1.], [4., 1.], [4., 4.], [1., 1.]]);
            curves.push(vec![[0., 2.], [3., 2.], [6., 2.]]);
            curves.push(vec![[2., 2.], [5., 2.]]);
        }
        let index = SegmentIndex::new(&curves);
        let grid = SegmentGrid::new(&curves).expect("uniform enough for a grid");
        assert_eq!(grid.len(), index.len());
        assert_eq!(grid.all_intersections(), index.all_intersections());
        for _ in 0..300 {
            let a = [rng.f() * 12.0 - 1.0, rng.f() * 12.0 - 1.0];
            // short and long queries (long ones are walked in chunks)
            let r = if rng.f() < 0.5 { 1.0 } else { 12.0 };
            let b = [a[0] + (rng.f() - 0.5) * r, a[1] + (rng.f() - 0.5) * r];
            let skip = (rng.next_u64() % 5) as usize;
            assert_eq!(
                grid.first_hit(a, b, 1e-7, 1.0 - 1e-7, |id| id.curve == skip),
                index.first_hit(a, b, 1e-7, 1.0 - 1e-7, |id| id.curve == skip),
            );
        }
    }
    // Large inputs use several threads (when the machine has them): the same crossings.
    let mut curves = Vec::new();
    for i in 0..120 {
        let y = i as f64 * 0.5 + 0.25;
        curves.push((0..101).map(|k| [k as f64 * 0.6, y]).collect::<Polyline>());
        curves.push(
            (0..101)
                .map(|k| [y, k as f64 * 0.6 + 0.1])
                .collect::<Polyline>(),
        );
    }
    let grid = SegmentGrid::new(&curves).unwrap();
    assert_eq!(
        grid.all_intersections(),
        SegmentIndex::new(&curves).all_intersections()
    );
    // Very uneven density: no grid (the R-tree is used).
    let mut uneven: Vec<Polyline> = (0..4000)
        .map(|k| {
            let x = (k % 63) as f64 * 1e-3;
            let y = (k / 63) as f64 * 1e-3;
            vec![[x, y], [x + 5e-4, y + 5e-4]]
        })
        .collect();
    uneven.push(vec![[0., 0.], [1e4, 1e4]]);
    assert!(SegmentGrid::new(&uneven).is_none());
    assert!(SegmentGrid::new(&[vec![[0., 0.], [f64::NAN, 1.]]]).is_none());
    let empty = SegmentGrid::new(&[vec![[1., 1.], [1., 1.]]]).unwrap();
    assert!(empty.is_empty());
    assert!(empty.all_intersections().is_empty());
    assert_eq!(
        empty.first_hit([0., 0.], [2., 2.], 0.0, 1.0, |_| false),
        None
    );
}

fn count(c: &Polyline, p: Point) -> usize {
    c.iter().filter(|&&q| q == p).count()
}

#[test]
fn insert_crossing_x() {
    let curves = vec![vec![[0., 0.], [2., 2.]], vec![[0., 2.], [2., 0.]]];
    let out = insert_intersections(&curves);
    assert_eq!(out[0], vec![[0., 0.], [1., 1.], [2., 2.]]);
    assert_eq!(out[1], vec![[0., 2.], [1., 1.], [2., 0.]]);
}

#[test]
fn insert_t_junction_reuses_sample() {
    // Curve 1 ends exactly on the interior of curve 0's segment.
    let curves = vec![
        vec![[0., 0.], [3., 0.]],
        vec![[1., 2.], [1.25, 1.], [1.5, 0.]],
    ];
    let out = insert_intersections(&curves);
    assert_eq!(out[0], vec![[0., 0.], [1.5, 0.], [3., 0.]]);
    assert_eq!(out[1], curves[1]);
    // Crossing within 1e-12 relative of a sample (not exactly at it): the sample is
    // reused and the other curve receives its exact coordinates.
    let curves = vec![
        vec![[0., 0.], [3., 0.]],
        vec![[1., 2.], [1.5, -1e-15], [1.6, -1.]],
    ];
    let out = insert_intersections(&curves);
    assert_eq!(out[0], vec![[0., 0.], [1.5, -1e-15], [3., 0.]]);
    assert_eq!(out[1], curves[1]);
}

#[test]
fn insert_collinear_overlap() {
    let curves = vec![vec![[0., 0.], [4., 0.]], vec![[1., 0.], [6., 0.], [6., 1.]]];
    let out = insert_intersections(&curves);
    assert_eq!(out[0], vec![[0., 0.], [1., 0.], [4., 0.]]);
    assert_eq!(out[1], vec![[1., 0.], [4., 0.], [6., 0.], [6., 1.]]);
}

#[test]
fn insert_many_strokes_through_one_point() {
    // 7 lines through a common point that is not representable exactly in all of them.
    let c = [1.0 / 3.0, 2.0 / 7.0];
    let mut curves = Vec::new();
    for k in 0..7 {
        let ang = 0.3 + k as f64 * std::f64::consts::PI / 7.0;
        let d = [ang.cos(), ang.sin()];
        curves.push(vec![
            [c[0] - d[0], c[1] - d[1]],
            [c[0] + 1.3 * d[0], c[1] + 1.3 * d[1]],
        ]);
    }
    let out = insert_intersections(&curves);
    let mid: Vec<Point> = out.iter().map(|o| o[1]).collect();
    for o in &out {
        assert!(o.len() >= 3);
    }
    // All the crossing points within 1e-12 of each other collapse into one shared point
    // (or a few, if rounding separates them more) that every stroke contains.
    for p in &mid {
        assert!(dist2(*p, c).sqrt() < 1e-14);
        let holders = out.iter().filter(|o| count(o, *p) == 1).count();
        assert!(holders >= 2);
    }
    let mut uniq = mid.clone();
    uniq.sort_by(|a, b| a.partial_cmp(b).unwrap());
    uniq.dedup();
    for p in &uniq {
        // every stroke passing within tolerance of p holds p exactly
        let holders = out.iter().filter(|o| o.contains(p)).count();
        assert_eq!(holders, 7, "point {p:?} shared by {holders} strokes");
    }
}

#[test]
fn shared_vertex_identity_and_order() {
    // A zig-zag crossing a line several times: points in order, shared exactly.
    let line = vec![[0., 0.], [10., 0.]];
    let zig = vec![[0.5, 1.], [1.5, -1.], [2.5, 1.], [3.5, -1.], [4.5, 1.]];
    let out = insert_intersections(&[line, zig]);
    assert_eq!(out[0].len(), 2 + 4);
    for w in out[0].windows(2) {
        assert!(w[0][0] < w[1][0]);
    }
    for p in &out[0][1..5] {
        assert!(out[1].contains(p));
        assert_eq!(p[1], 0.0);
    }
    assert_eq!(out[1].len(), 5 + 4);
}

#[test]
fn insert_is_fast_on_dense_hatching() {
    // 200 horizontal x 200 vertical lines, each sampled with 101 points: 40k samples,
    // 40k crossings, none at an existing sample.
    let mut curves = Vec::new();
    for i in 0..200 {
        let y = i as f64 + 0.5;
        curves.push(
            (0..101)
                .map(|k| [k as f64 * 2.0 + 0.1, y])
                .collect::<Polyline>(),
        );
        curves.push(
            (0..101)
                .map(|k| [y, k as f64 * 2.0 + 0.25])
                .collect::<Polyline>(),
        );
    }
    let t0 = std::time::Instant::now();
    let out = insert_intersections(&curves);
    eprintln!("hatching: {:?}", t0.elapsed());
    let added: usize = out.iter().map(|c| c.len()).sum::<usize>() - 400 * 101;
    assert_eq!(added, 2 * 200 * 200);
}

#[test]
fn query_chunks_cover_the_query_in_order() {
    let (a, b) = ([0.0, 0.0], [10.0, 0.0]);
    // short query (at most two pieces long): one piece, the query itself, open-ended
    let one: Vec<_> = query_chunks(a, b, 5.0, 256, 0.0, 1.0).collect();
    assert_eq!(one.len(), 1);
    assert_eq!((one[0].p0, one[0].p1), (a, b));
    assert_eq!(one[0].accept, [f64::NEG_INFINITY, f64::INFINITY]);
    assert_eq!(query_chunks(a, b, 0.0, 256, 0.0, 1.0).pieces(), 1);
    // long query: ceil(10 / 3) = 4 contiguous pieces, the ends open
    let all = query_chunks(a, b, 3.0, 256, f64::NEG_INFINITY, f64::INFINITY);
    assert_eq!((all.pieces(), all.query_len()), (4, 10.0));
    let all: Vec<_> = all.collect();
    assert_eq!(all.len(), 4);
    assert_eq!(all[0].p0, a);
    assert_eq!(all[3].p1, b);
    for w in all.windows(2) {
        assert_eq!(w[0].p1, w[1].p0);
        assert_eq!(w[0].accept[1], w[1].accept[0]);
    }
    assert_eq!(all[0].accept[0], f64::NEG_INFINITY);
    assert_eq!(all[3].accept[1], f64::INFINITY);
    // the cap on the number of pieces, and the filter by the parameter range
    assert_eq!(query_chunks(a, b, 0.001, 7, 0.0, 1.0).pieces(), 7);
    let mid: Vec<_> = query_chunks(a, b, 3.0, 256, 0.3, 0.6).collect();
    assert_eq!(mid, all[1..3].to_vec());
    let (lo, hi) = all[1].padded_box(0.5);
    assert_eq!((lo, hi), ([2.0, -0.5], [5.5, 0.5]));
}
