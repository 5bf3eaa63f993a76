//! Tests of the preprocessing steps.

use std::borrow::Cow;

use super::self_intersections::split_self_chain_with;
use super::*;
use crate::geom::{dist, lerp, sub, Point, Polyline, Stroke};

fn open(points: Vec<Point>) -> Stroke {
    Stroke::open(points)
}

fn opts(h: f64) -> PreprocessOptions {
    PreprocessOptions {
        step: Step::Absolute(h),
        insert_intersections: false,
        ..Default::default()
    }
}

use crate::test_support::line;

#[test]
fn validation_errors_and_warnings() {
    let e = preprocess(&[open(vec![[0., 0.], [1., f64::NAN]])], &opts(1.0)).unwrap_err();
    assert!(e.is_input());
    assert_eq!(e.to_string(), "stroke 0: non-finite coordinate at sample 1");
    let e = preprocess(
        &[
            open(line([0., 0.], [5., 0.], 5)),
            open(vec![[0., 0.], [f64::INFINITY, 1.]]),
        ],
        &opts(1.0),
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "stroke 1: non-finite coordinate at sample 1");
    // only degenerate strokes: input error
    let e = preprocess(&[open(vec![[1., 1.], [1., 1.]]), open(vec![])], &opts(1.0)).unwrap_err();
    assert!(e.is_input());
    // a degenerate stroke is dropped with a warning, duplicates removed
    let mut pts = line([0., 0.], [10., 0.], 10);
    pts.insert(3, pts[3]);
    let out = preprocess(&[open(vec![[3., 3.]]), open(pts)], &opts(2.0)).unwrap();
    assert_eq!(out.curves.len(), 1);
    assert_eq!(out.curves[0].len(), 6);
    assert!(
        out.warnings.iter().any(|w| w.contains("stroke 0")),
        "{:?}",
        out.warnings
    );
    // bad steps
    assert!(preprocess(&[open(line([0., 0.], [1., 0.], 4))], &opts(0.0))
        .unwrap_err()
        .is_input());
    let o = PreprocessOptions {
        step: Step::BBoxFraction(f64::NAN),
        ..opts(1.0)
    };
    assert!(preprocess(&[open(line([0., 0.], [1., 0.], 4))], &o)
        .unwrap_err()
        .is_input());
}

#[test]
fn bbox_fraction_step() {
    let s = [open(line([0., 0.], [30., 40.], 4))];
    let o = PreprocessOptions {
        step: Step::BBoxFraction(0.1),
        ..opts(1.0)
    };
    let out = preprocess(&s, &o).unwrap();
    assert_eq!(out.step, 5.0);
    assert_eq!(out.curves[0].len(), 11);
}

#[test]
fn merge_with_reversal() {
    // a: (0,0)->(3,0); b: (6,0)->(3,0) (end to end: b reversed); c: (0,5)->(0,0)
    // (c's end at a's start).
    let a = line([0., 0.], [3., 0.], 3);
    let b = line([6., 0.], [3., 0.], 3);
    let c = line([0., 5.], [0., 0.], 5);
    let d = line([10., 10.], [12., 10.], 2);
    let merged = merge_curves(vec![a, b, c, d.clone()], 1e-10);
    assert_eq!(merged.len(), 2);
    // First a+b (a end = b end: b reversed) = (0,0)..(6,0); then with c (start of the
    // merged curve = end of c): both reversed: (6,0)..(0,0) then (0,0)..(0,5).
    let m = &merged[0];
    assert_eq!(m.len(), 4 + 3 + 5);
    assert_eq!(m[0], [6., 0.]);
    assert_eq!(m[6], [0., 0.]);
    assert_eq!(*m.last().unwrap(), [0., 5.]);
    assert_eq!(merged[1], d);
    // start-start: i reversed
    let merged = merge_curves(
        vec![line([3., 0.], [0., 0.], 3), line([3., 0.], [3., 4.], 4)],
        1e-10,
    );
    assert_eq!(merged[0][0], [0., 0.]);
    assert_eq!(*merged[0].last().unwrap(), [3., 4.]);
    assert_eq!(merged[0].len(), 8);
    // within tolerance but not exactly: j's first point is dropped
    let merged = merge_curves(
        vec![vec![[0., 0.], [1., 0.]], vec![[1. + 1e-12, 0.], [2., 0.]]],
        1e-10,
    );
    assert_eq!(merged, vec![vec![[0., 0.], [1., 0.], [2., 0.]]]);
    // not within tolerance
    let merged = merge_curves(
        vec![vec![[0., 0.], [1., 0.]], vec![[1. + 1e-9, 0.], [2., 0.]]],
        1e-10,
    );
    assert_eq!(merged.len(), 2);
}

#[test]
fn merge_closing_a_cycle_keeps_every_side() {
    // Three sides of a triangle, drawn so that the last merge joins both ends: the
    // result is one exact loop through all three corners, each side once.
    let a = vec![[0., 10.], [10., 0.]];
    let b = vec![[0., 0.], [10., 0.]];
    let c = vec![[0., 10.], [0., 0.]];
    for tol in [1e-10, 0.5] {
        let merged = merge_curves(vec![a.clone(), b.clone(), c.clone()], tol);
        assert_eq!(merged.len(), 1);
        let m = &merged[0];
        assert_eq!(m.len(), 4, "{m:?}");
        assert_eq!(m[0], m[3]);
        let mut corners: Vec<Point> = m[..3].to_vec();
        corners.sort_by(|p, q| p[0].total_cmp(&q[0]).then(p[1].total_cmp(&q[1])));
        assert_eq!(corners, vec![[0., 0.], [0., 10.], [10., 0.]]);
    }
    // Preprocessed (default options), the loop is split at its two sharp corners and
    // every side survives: the samples reach all three corners' neighbourhoods.
    let strokes: Vec<Stroke> = [a, b, c].into_iter().map(open).collect();
    for h in [2.5, 1.0] {
        let out = preprocess(&strokes, &opts(h)).unwrap();
        let len: f64 = out
            .curves
            .iter()
            .map(|c| c.windows(2).map(|w| dist(w[0], w[1])).sum::<f64>())
            .sum();
        let perimeter = 20.0 + 200f64.sqrt();
        assert!((len - perimeter).abs() < 0.01 * perimeter, "h {h}: {len}");
    }
}

#[test]
fn back_and_forth_curve_longer_than_twice_the_step_resamples() {
    // a -> b -> a (open, first == last), resampled with a step longer than the
    // whole curve: two edges through the far end instead of an error.
    let c = vec![[0., 0.], [1., 0.], [0., 0.]];
    let r = resample(&c, 10.0).unwrap();
    assert_eq!(r, vec![[0., 0.], [1., 0.], [0., 0.]]);
}

#[test]
fn no_merge_at_junctions_by_default() {
    // Six spokes from the origin: the original merges pairs of them into sharp Vs
    // (then cut at the centre); by default they stay six curves through the origin.
    let spokes: Vec<Polyline> = (0..6)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 6.0;
            vec![[0., 0.], [5. * t.cos(), 5. * t.sin()]]
        })
        .collect();
    let strokes: Vec<Stroke> = spokes.iter().cloned().map(open).collect();
    let out = preprocess(&strokes, &opts(0.5)).unwrap();
    assert_eq!(out.curves.len(), 6);
    assert!(out.curves.iter().all(|c| c[0] == [0., 0.]));
    assert_eq!(merge_curves(spokes.clone(), 1e-10).len(), 3);
    // Two strokes meeting at a point still merge, also next to a junction elsewhere.
    let mut two = spokes;
    two.push(vec![[20., 0.], [30., 0.]]);
    two.push(vec![[30., 0.], [30., 10.]]);
    let strokes: Vec<Stroke> = two.into_iter().map(open).collect();
    let out = preprocess(&strokes, &opts(0.5)).unwrap();
    assert_eq!(out.curves.len(), 7);
}

#[test]
fn no_run_of_dropped_pieces_is_half_a_step_long() {
    // Found by fuzzing: a long piece, then a zigzag of pieces each shorter than h/2
    // (h = 8) drifting away from it: dropping them all lost the zigzag, its end 10
    // units (> h/2) from the shape. Every input vertex must stay within h/2 of the
    // kept pieces.
    let mut pts: Polyline = vec![[-20., 0.], [0., 0.]];
    pts.extend((1..22).map(|k| [if k % 2 == 1 { 3. } else { 1. }, 0.5 * k as f64]));
    let h = 8.0;
    let out = preprocess(&[open(pts.clone())], &opts(h)).unwrap();
    for p in &pts {
        let d = out
            .curves
            .iter()
            .flat_map(|c| c.windows(2))
            .map(|w| crate::geom::point_segment_dist2(*p, w[0], w[1]).sqrt())
            .fold(f64::INFINITY, f64::min);
        assert!(d <= 0.5 * h + 1e-9, "{p:?} is {d} from the kept pieces");
    }
}

#[test]
fn a_stroke_retracing_itself_keeps_one_piece_per_pass_direction() {
    // Found by fuzzing: one stroke going back and forth 100 times along one segment.
    // Cut at every turn, its pieces repeat each other; without dropping the repeats,
    // the intersection insertion put every piece's samples into every other (95k
    // samples from 303 points, 12 s).
    let pts: Polyline = (0..101)
        .map(|k| if k % 2 == 0 { [1., 1.] } else { [5., 5.] })
        .collect();
    let out = preprocess(&[open(pts.clone())], &opts(0.25)).unwrap();
    let n: usize = out.curves.iter().map(|c| c.len()).sum();
    assert!(
        out.curves.len() <= 4 && n < 200,
        "{} curves, {n} samples",
        out.curves.len()
    );
    assert!(
        out.warnings
            .join(" ")
            .contains("exact repeats of other pieces"),
        "{:?}",
        out.warnings
    );
    // without the option, every piece stays
    let keep = PreprocessOptions {
        drop_duplicates: false,
        ..opts(0.25)
    };
    let all = preprocess(&[open(pts)], &keep).unwrap();
    assert!(all.curves.len() > 50, "{}", all.curves.len());
}

#[test]
fn exact_copies_are_dropped_by_default() {
    let a = vec![[0., 0.], [0., 1.], [2., 0.]];
    let rev: Polyline = a.iter().rev().copied().collect();
    let b = vec![[5., 5.], [6., 5.]];
    let strokes: Vec<Stroke> = vec![
        open(a.clone()),
        open(vec![[9., 9.]]), // dropped before: one point
        open(rev),
        open(b.clone()),
        open(a.clone()),
    ];
    let out = preprocess(&strokes, &opts(0.25)).unwrap();
    let w = out.warnings.join("\n");
    assert!(
        w.contains("2 duplicate stroke(s) dropped") && w.contains("stroke 2 repeats stroke 0"),
        "{w}"
    );
    let single = preprocess(&[open(a.clone()), open(b.clone())], &opts(0.25)).unwrap();
    assert_eq!(out.curves, single.curves);
    // A closed copy of an open stroke is not the same stroke.
    let mut closed = open(a.clone());
    closed.closed = true;
    let out = preprocess(&[open(a.clone()), closed], &opts(0.25)).unwrap();
    assert!(!out.warnings.join(" ").contains("duplicate"));
    // The original keeps copies.
    let o = PreprocessOptions {
        insert_intersections: false,
        ..PreprocessOptions::original(0.25)
    };
    let l = line([0., 0.], [3., 1.], 10);
    let out = preprocess(&[open(l.clone()), open(l)], &o).unwrap();
    assert!(!out.warnings.join(" ").contains("duplicate"));
    let _ = a;
}

/// Reference implementation of the original merge loop (quadratic restart).
fn merge_naive(mut curves: Vec<Polyline>, tol: f64) -> Vec<Polyline> {
    'outer: loop {
        for i in 0..curves.len() {
            for j in i + 1..curves.len() {
                let (a0, a1) = (curves[i][0], *curves[i].last().unwrap());
                let (b0, b1) = (curves[j][0], *curves[j].last().unwrap());
                let (d00, d01, d10, d11) = (dist(a0, b0), dist(a0, b1), dist(a1, b0), dist(a1, b1));
                if d00.min(d01).min(d10).min(d11) < tol {
                    let (flip_i, flip_j) = if d10 < tol {
                        (false, false)
                    } else if d11 < tol {
                        (false, true)
                    } else if d00 < tol {
                        (true, false)
                    } else {
                        (true, true)
                    };
                    if flip_i {
                        curves[i].reverse();
                    }
                    let mut cj = curves.remove(j);
                    if flip_j {
                        cj.reverse();
                    }
                    curves[i].extend_from_slice(&cj[1..]);
                    let c = &mut curves[i];
                    if c.len() >= 4 && dist(c[0], *c.last().unwrap()) < tol {
                        let n = c.len();
                        c[n - 1] = c[0];
                    }
                    continue 'outer;
                }
            }
        }
        return curves;
    }
}

#[test]
fn merge_matches_naive_order_on_random_graphs() {
    let mut state = 12345u64;
    let mut rnd = |m: u64| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) % m
    };
    for _ in 0..50 {
        // curves between random grid nodes: many shared end points, loops, branches
        let n = 5 + rnd(25) as usize;
        let curves: Vec<Polyline> = (0..n)
            .map(|_| {
                let a = [rnd(4) as f64, rnd(4) as f64];
                let mut b = [rnd(4) as f64, rnd(4) as f64];
                if a == b {
                    b[0] += 10.0;
                }
                vec![a, [(a[0] + b[0]) / 2.0 + 0.1, (a[1] + b[1]) / 2.0], b]
            })
            .collect();
        assert_eq!(
            merge_curves(curves.clone(), 1e-10),
            merge_naive(curves, 1e-10)
        );
    }
}

#[test]
fn sharp_split_and_dropping() {
    // A hairpin: out along x, back along a slightly offset line.
    let mut c = line([0., 0.], [5., 0.], 5);
    c.extend(line([5., 0.], [0., 1.], 5).into_iter().skip(1));
    let (pieces, dropped) = split_sharp_angles(&[c.clone()]);
    assert_eq!(dropped, 0);
    assert_eq!(pieces.len(), 2);
    assert_eq!(pieces[0].len(), 6);
    assert_eq!(pieces[0][0], [0., 0.]);
    // the cut end pulled back by 1e-3 of its edge
    assert!((pieces[0][5][0] - (5.0 - 1e-3)).abs() < 1e-12);
    assert_eq!(pieces[0][5][1], 0.0);
    assert_eq!(pieces[1].len(), 6);
    let e = sub(c[6], c[5]);
    let expect = [5.0 + e[0] * 1e-3, e[1] * 1e-3];
    assert!(dist(pieces[1][0], expect) < 1e-12);
    assert_eq!(*pieces[1].last().unwrap(), [0., 1.]);
    // pieces of at most 2 edges dropped: a zig-zag with a turn every 2 edges
    let z = vec![
        [0., 0.],
        [1., 0.],
        [2., 0.],
        [1.5, 0.1],
        [0.5, 0.1],
        [-0.5, 0.1],
        [0., 0.2],
    ];
    let (pieces, dropped) = split_sharp_angles(&[z]);
    assert_eq!(dropped, 2);
    assert_eq!(pieces.len(), 1);
    assert_eq!(pieces[0].len(), 4);
    // whole curves with at most 2 edges are dropped too (the original's rule)
    let (pieces, dropped) = split_sharp_angles(&[vec![[0., 0.], [1., 0.], [2., 0.]]]);
    assert!(pieces.is_empty());
    assert_eq!(dropped, 1);
    // a right angle is not sharp
    let (pieces, _) = split_sharp_angles(&[vec![[0., 0.], [1., 0.], [2., 0.], [2., 1.], [2., 2.]]]);
    assert_eq!(pieces.len(), 1);
}

#[test]
fn self_intersection_split() {
    // A loop: goes right, up, left, and down crossing the first edges.
    let c: Polyline = vec![[0., 0.], [4., 0.], [4., 2.], [2., 2.], [2., -2.], [2., -4.]];
    let out = split_self_intersections(std::slice::from_ref(&c));
    assert_eq!(out.len(), 2);
    // first crossing: edge 0 ((0,0)-(4,0)) with edge 3 ((2,2)-(2,-2)): split after e0
    assert_eq!(out[0].len(), 2);
    assert!(dist(out[0][1], [4.0 - 4e-3, 0.]) < 1e-12);
    assert_eq!(out[1][0], [4., 2e-3]);
    assert_eq!(&out[1][1..], &c[2..]);
    // A closed loop does not split at its closing vertex.
    let sq: Polyline = vec![[0., 0.], [1., 0.], [1., 1.], [0., 1.], [0., 0.]];
    assert_eq!(
        split_self_intersections(std::slice::from_ref(&sq)),
        vec![sq]
    );
    // Order: first pieces of every curve, then the second pieces, ...
    let spiral = |o: f64| -> Polyline {
        vec![
            [o, 0.],
            [o + 4., 0.],
            [o + 4., 2.],
            [o + 2., 2.],
            [o + 2., -2.],
            [o + 3., -2.],
            [o + 3., 3.],
            [o + 2.5, 3.],
            [o + 2.5, -3.],
        ]
    };
    let out = split_self_intersections(&[spiral(0.), vec![[50., 0.], [51., 0.]], spiral(100.)]);
    let starts: Vec<f64> = out.iter().map(|c| c[0][0].round()).collect();
    assert_eq!(out.len(), 2 * 4 + 1, "{out:?}");
    assert_eq!(starts, vec![0., 50., 100., 4., 104., 2., 102., 3., 103.]);
    // no piece self-intersects
    for p in &out {
        assert_eq!(split_self_chain(p).len(), 1);
    }
    // the R-tree path (long curves) agrees with the brute-force path
    let mut state = 7u64;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64) / ((1u64 << 53) as f64)
    };
    let mut total_pieces = 0;
    for _ in 0..20 {
        let mut p = [0.0, 0.0];
        let mut walk = vec![p];
        for _ in 0..200 {
            p = [p[0] + rnd() * 2.0 - 1.0, p[1] + rnd() * 2.0 - 1.0];
            walk.push(p);
        }
        let fast = split_self_chain_with(&walk, true);
        let slow = split_self_chain_with(&walk, false);
        assert_eq!(fast, slow);
        total_pieces += fast.len();
    }
    assert!(total_pieces > 40);
}

#[test]
fn resample_counts() {
    let c = line([0., 0.], [10., 0.], 7);
    let r = resample(&c, 4.0).unwrap();
    assert_eq!(r.len(), 4); // ceil(10 / 4) = 3 edges
    for w in r.windows(2) {
        assert!((dist(w[0], w[1]) - 10.0 / 3.0).abs() < 1e-12);
    }
    assert_eq!(r[0], c[0]);
    assert_eq!(r[3], c[7]);
    // exactly divisible
    assert_eq!(resample(&c, 2.5).unwrap().len(), 5);
    // shorter than the step: halve until more than 2 points (on the chord)
    let arc: Polyline = vec![[0., 0.], [1., 1.], [2., 0.]];
    let r = resample(&arc, 4.0).unwrap();
    assert_eq!(r.len(), 3);
    assert_eq!(r[1], [1., 0.]);
    let tiny = line([0., 0.], [0.3, 0.], 3);
    let r = resample(&tiny, 4.0).unwrap();
    assert_eq!(r.len(), 3);
    // a closed loop shorter than the step keeps 3 edges and stays closed
    let tri: Polyline = vec![[0., 0.], [1., 0.], [0., 1.], [0., 0.]];
    let r = resample(&tri, 100.0).unwrap();
    assert_eq!(r.len(), 4);
    assert_eq!(r[0], r[3]);
    let r = resample(&tri, 0.1).unwrap();
    assert_eq!(r.len(), 36); // ceil(3.414 / 0.1) = 35 edges
}

#[test]
fn closed_strokes_stay_closed() {
    let sq = Stroke {
        points: vec![[0., 0.], [10., 0.], [10., 10.], [0., 10.]],
        closed: true,
        cluster: -1,
    };
    let out = preprocess(&[sq], &opts(1.0)).unwrap();
    assert_eq!(out.curves.len(), 1);
    let c = &out.curves[0];
    assert_eq!(c.len(), 41);
    assert_eq!(c[0], c[40]);
}

/// The pieces of `out` cover the polyline `pts`: every vertex of `pts` is within `tol`
/// of a sample, the first and last samples overall are its end points.
fn assert_covers(out: &Preprocessed, pts: &[Point], tol: f64) {
    let samples: Vec<Point> = out.curves.iter().flatten().copied().collect();
    for p in pts {
        let d = samples
            .iter()
            .map(|q| dist(*p, *q))
            .fold(f64::INFINITY, f64::min);
        assert!(d <= tol, "vertex {p:?} is {d} from the samples");
    }
    assert!(out.curves.iter().any(|c| c[0] == pts[0]));
    assert!(out.curves.iter().any(|c| c.last() == pts.last()));
}

fn default_no_insert() -> PreprocessOptions {
    PreprocessOptions {
        insert_intersections: false,
        ..Default::default()
    }
}

#[test]
fn default_keeps_lines_and_short_strokes() {
    // An SVG `<line>` (2 points), a 3-point stroke, next to a longer stroke.
    let line2 = vec![[0., 0.], [40., 0.]];
    let three = vec![[0., 10.], [20., 14.], [40., 10.]];
    let long = line([0., 20.], [40., 20.], 40);
    let strokes = [open(line2.clone()), open(three.clone()), open(long)];
    let out = preprocess(&strokes, &default_no_insert()).unwrap();
    assert_eq!(out.curves.len(), 3);
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
    // 0.5% of the diagonal (44.7): about 0.22; 40 / 0.22 -> 179 edges.
    let h = out.step;
    assert!((h - 0.005 * (40f64.hypot(20.0))).abs() < 1e-12);
    assert_eq!(out.curves[0].len(), (40.0 / h).ceil() as usize + 1);
    assert_eq!(out.curves[0][0], [0., 0.]);
    assert_eq!(*out.curves[0].last().unwrap(), [40., 0.]);
    assert_eq!(out.curves[1][0], [0., 10.]);
    assert_eq!(*out.curves[1].last().unwrap(), [40., 10.]);
    assert_covers(&out, &line2, 1e-9);
    // The middle vertex is a sample's distance away at most (on the chord).
    assert_covers(&out, &three, h);
    // The original drops both short strokes whole, and errs on them alone.
    let orig = PreprocessOptions {
        insert_intersections: false,
        ..PreprocessOptions::original(1.0)
    };
    let o = preprocess(&strokes, &orig).unwrap();
    assert_eq!(o.curves.len(), 1);
    assert!(o.warnings[0].contains("2 piece(s) with at most 2 edges"));
    let e = preprocess(&[open(line2), open(three)], &orig).unwrap_err();
    assert!(e.is_input());
    // A single `<line>` on its own (its bbox diagonal is its length).
    let out = preprocess(&[open(vec![[1., 1.], [4., 5.]])], &default_no_insert()).unwrap();
    assert_eq!(out.curves.len(), 1);
    assert_eq!(out.curves[0].len(), (5.0 / out.step).ceil() as usize + 1);
    assert_eq!(*out.curves[0].last().unwrap(), [4., 5.]);
}

#[test]
fn default_keeps_a_zigzag_of_sharp_turns() {
    // Every vertex is a sharp turn: each edge becomes a piece.
    let zig: Polyline = (0..6)
        .map(|k| [if k % 2 == 0 { 0.0 } else { 10.0 }, k as f64])
        .collect();
    let o = PreprocessOptions {
        step: Step::Absolute(1.0),
        ..default_no_insert()
    };
    let out = preprocess(&[open(zig.clone())], &o).unwrap();
    assert_eq!(out.curves.len(), 5);
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
    // Cut ends pulled back by 1e-3 of a densified edge (<= h / 4).
    assert_covers(&out, &zig, 1e-3 * 0.25 * 10.05 / 10.0 + 1e-12);
    for (k, c) in out.curves.iter().enumerate() {
        // ceil(10.05 / 1) = 11 edges
        assert_eq!(c.len(), 12, "piece {k}");
        assert!(dist(c[0], zig[k]) < 1e-3);
        assert!(dist(*c.last().unwrap(), zig[k + 1]) < 1e-3);
    }
    assert_eq!(out.curves[0][0], zig[0]);
    assert_eq!(*out.curves[4].last().unwrap(), zig[5]);
    // The original keeps nothing of it (every piece has 1 edge).
    let orig = PreprocessOptions {
        insert_intersections: false,
        ..PreprocessOptions::original(1.0)
    };
    assert!(preprocess(&[open(zig.clone())], &orig)
        .unwrap_err()
        .is_input());
    // Without densification, the pieces are single edges, still kept by the length rule.
    let o2 = PreprocessOptions {
        densify: false,
        ..o.clone()
    };
    let out = preprocess(&[open(zig.clone())], &o2).unwrap();
    assert_eq!(out.curves.len(), 5);
    // A zig-zag whose every piece is shorter than h / 2 is kept whole (all pieces).
    let tiny: Polyline = zig.iter().map(|p| [p[0] * 0.01, p[1] * 0.01]).collect();
    let out = preprocess(&[open(tiny.clone())], &o).unwrap();
    assert_eq!(out.curves.len(), 5);
    assert!(out.warnings.is_empty());
    assert_covers(&out, &tiny, 2e-4);
}

#[test]
fn tiny_hooks_are_dropped_with_a_warning() {
    // A 100-unit stroke with a hook at each end: back 0.3 along a sharp turn (shorter
    // than h / 2 = 1), and one long hook (3 units) kept.
    let mut pts = vec![[0.2, 0.25], [0., 0.]];
    pts.extend(line([0., 0.], [100., 0.], 50).into_iter().skip(1));
    pts.push([99.7, 0.1]);
    let o = PreprocessOptions {
        step: Step::Absolute(2.0),
        ..default_no_insert()
    };
    let out = preprocess(&[open(pts.clone())], &o).unwrap();
    assert_eq!(out.curves.len(), 1, "{:?}", out.curves);
    let c = &out.curves[0];
    assert!(dist(c[0], [0., 0.]) < 1e-3);
    assert!(dist(*c.last().unwrap(), [100., 0.]) < 1e-3);
    assert_eq!(out.warnings.len(), 1);
    assert!(
        out.warnings[0].contains("2 piece(s) shorter than 0.5 x step")
            && out.warnings[0].contains("tiny hooks"),
        "{:?}",
        out.warnings
    );
    // A long hook is a piece of its own.
    let mut long_hook = line([0., 0.], [100., 0.], 50);
    long_hook.push([97., 0.5]);
    let out = preprocess(&[open(long_hook)], &o).unwrap();
    assert_eq!(out.curves.len(), 2);
    assert!(out.warnings.is_empty());
    // min_piece = Length(0) keeps every piece.
    let keep_all = PreprocessOptions {
        min_piece: MinPiece::Length(0.0),
        ..o.clone()
    };
    let out = preprocess(&[open(pts.clone())], &keep_all).unwrap();
    assert_eq!(out.curves.len(), 3);
    let bad = PreprocessOptions {
        min_piece: MinPiece::Length(f64::NAN),
        ..o.clone()
    };
    assert!(preprocess(&[open(pts)], &bad).unwrap_err().is_input());
}

#[test]
fn closed_strokes_with_sharp_corners() {
    let closed = |points: Vec<Point>| Stroke {
        points,
        closed: true,
        cluster: -1,
    };
    let o = PreprocessOptions {
        step: Step::Absolute(1.0),
        ..default_no_insert()
    };
    // A triangle: three sharp corners, the closing one included: three open pieces,
    // every end pulled back.
    let tri = vec![[0., 0.], [10., 0.], [5., 8.]];
    let out = preprocess(&[closed(tri.clone())], &o).unwrap();
    assert_eq!(out.curves.len(), 3, "{:?}", out.curves);
    for c in &out.curves {
        assert_ne!(c[0], *c.last().unwrap());
        assert!(tri
            .iter()
            .any(|v| dist(*v, c[0]) < 1e-3 && dist(*v, c[0]) > 0.0));
    }
    assert_covers_loop(&out, &tri);
    // One sharp corner only (a teardrop): one open piece from the corner back to it.
    let drop = vec![[0., 0.], [10., -3.], [12., 0.], [10., 3.]];
    let out = preprocess(&[closed(drop.clone())], &o).unwrap();
    assert_eq!(out.curves.len(), 1);
    let c = &out.curves[0];
    assert!(dist(c[0], [0., 0.]) < 1e-3 && dist(*c.last().unwrap(), [0., 0.]) < 1e-3);
    assert_ne!(c[0], *c.last().unwrap());
    // A square (right angles are not sharp) stays closed, and is not merged with an
    // open stroke starting at its first vertex.
    let sq = vec![[0., 0.], [10., 0.], [10., 10.], [0., 10.]];
    let tail = line([0., 0.], [-10., -10.], 10);
    let out = preprocess(&[closed(sq.clone()), open(tail.clone())], &o).unwrap();
    assert_eq!(out.curves.len(), 2);
    assert_eq!(out.curves[0][0], out.curves[0][40]);
    assert_eq!(out.curves[0].len(), 41);
    // The original ignores `closed`: the square is open (3 edges) and merged.
    let orig = PreprocessOptions {
        insert_intersections: false,
        ..PreprocessOptions::original(1.0)
    };
    let out = preprocess(&[closed(sq), open(tail)], &orig).unwrap();
    assert_eq!(out.curves.len(), 1);
    assert_ne!(out.curves[0][0], *out.curves[0].last().unwrap());
}

/// Every edge midpoint and vertex of the closed polygon `poly` is near a sample.
fn assert_covers_loop(out: &Preprocessed, poly: &[Point]) {
    let samples: Vec<Point> = out.curves.iter().flatten().copied().collect();
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        for p in [a, lerp(a, b, 0.5)] {
            let d = samples
                .iter()
                .map(|q| dist(p, *q))
                .fold(f64::INFINITY, f64::min);
            assert!(d < out.step, "{p:?} is {d} from the samples");
        }
    }
}

#[test]
fn same_result_on_one_or_two_threads() {
    // ~60k points: loops, spirals with self-crossings, zig-zags, closed polygons.
    let mut curves: Vec<Polyline> = Vec::new();
    for k in 0..60 {
        let (cx, cy) = ((k % 8) as f64 * 30.0, (k / 8) as f64 * 30.0);
        let c: Polyline = (0..1000)
            .map(|i| {
                let t = i as f64 * 0.02;
                let r = 5.0 + 4.0 * (3.0 * t).sin();
                [cx + r * t.cos() + (i % 7) as f64 * 0.05, cy + r * t.sin()]
            })
            .collect();
        curves.push(c);
        if k % 5 == 0 {
            curves.push(vec![
                [cx, cy],
                [cx + 8.0, cy + 1.0],
                [cx, cy + 2.0],
                [cx, cy],
            ]);
        }
    }
    for opts in [
        PreprocessOptions::original(0.7),
        PreprocessOptions {
            step: Step::Absolute(0.7),
            ..Default::default()
        },
    ] {
        let a = split_and_resample(&curves, &opts, 0.7, true);
        let b = split_and_resample_par(&curves, &opts, 0.7, true);
        assert_eq!((a.pieces, a.dropped), (b.pieces, b.dropped));
        assert_eq!(a.input, b.input);
        let a: Vec<Resampled> = interleave(a.chains)
            .into_iter()
            .map(|c| c.unwrap())
            .collect();
        let b: Vec<Resampled> = interleave(b.chains)
            .into_iter()
            .map(|c| c.unwrap())
            .collect();
        assert!(a.iter().all(|r| r.curve.len() == r.spans.len() + 1));
        assert!(a
            .iter()
            .zip(&b)
            .all(|(x, y)| x.spans == y.spans && x.input == y.input));
        let a: Vec<Polyline> = a.into_iter().map(|r| r.curve).collect();
        let b: Vec<Polyline> = b.into_iter().map(|r| r.curve).collect();
        assert!(a.len() > curves.len());
        assert_eq!(a, b);
    }
}

#[test]
fn densify_cuts_long_edges_only() {
    let c: Polyline = vec![[0., 0.], [1., 0.], [1., 0.1], [1., 3.]];
    let d = densify(&c, 0.5);
    assert_eq!(d.len(), 4 + 1 + 5);
    assert_eq!(d[0], c[0]);
    assert_eq!(d[2], c[1]);
    assert_eq!(d[3], c[2]);
    assert_eq!(*d.last().unwrap(), c[3]);
    for w in d.windows(2) {
        assert!(dist(w[0], w[1]) <= 0.5 + 1e-12);
    }
    assert!(matches!(densify(&c, 3.0), Cow::Borrowed(_)));
    // Densification adds no sharp vertex: the same pieces as without.
    let o = PreprocessOptions {
        step: Step::Absolute(0.4),
        ..default_no_insert()
    };
    let (a, _) = split_sharp_angles_with(std::slice::from_ref(&c), &o, 0.4);
    assert_eq!(a.len(), 1);
}

#[test]
fn preprocess_inserts_intersections() {
    let s = [
        open(line([0., 0.], [10., 10.], 10)),
        open(line([0., 10.], [10., 0.], 10)),
    ];
    let o = PreprocessOptions {
        insert_intersections: true,
        ..opts(1.0)
    };
    let out = preprocess(&s, &o).unwrap();
    // ceil(14.14) = 15 edges: 16 samples, plus the crossing
    assert_eq!(out.curves[0].len(), 17);
    assert!(
        out.curves[0].contains(&[5., 5.])
            || out.curves[0].iter().any(|p| out.curves[1].contains(p))
    );
    let shared: Vec<_> = out.curves[0]
        .iter()
        .filter(|p| out.curves[1].contains(p))
        .collect();
    assert_eq!(shared.len(), 1);
}

/// A regular polygon with `k` sides of length `side`, from `(0, 0)`, counter-clockwise,
/// each side cut into `per_side` input edges; closed (the first point repeated).
fn polygon(k: usize, side: f64, per_side: usize) -> Polyline {
    let mut p = vec![[0.0, 0.0]];
    let mut at = [0.0, 0.0];
    for i in 0..k {
        let t = 2.0 * std::f64::consts::PI * i as f64 / k as f64;
        let d = [side * t.cos(), side * t.sin()];
        for j in 1..=per_side {
            let f = j as f64 / per_side as f64;
            p.push([at[0] + f * d[0], at[1] + f * d[1]]);
        }
        at = [at[0] + d[0], at[1] + d[1]];
    }
    let n = p.len();
    p[n - 1] = p[0];
    p
}

fn has_point(c: &[Point], q: Point, tol: f64) -> bool {
    c.iter().any(|p| dist(*p, q) < tol)
}

#[test]
fn corners_of_an_octagon_are_kept() {
    // An octagon (turns of 45 degrees, no sharp vertex) of side 10 drawn as one open
    // polyline with 7 input edges per side; step 4: 3 edges per side.
    let mut oct = polygon(8, 10.0, 7);
    let corners: Vec<Point> = (0..8).map(|i| oct[7 * i]).collect();
    oct.pop(); // open: from corner 0 around to the last point before it
    let c = resample_with_corners(&oct, 4.0, Some(25.0)).unwrap();
    for q in &corners[1..] {
        assert!(has_point(&c, *q, 1e-9), "corner {q:?} cut");
    }
    assert_eq!(
        c.len(),
        7 * 3 + 1 + ((10.0f64 * 6.0 / 7.0) / 4.0).ceil() as usize
    );
    for w in c.windows(2) {
        let l = dist(w[0], w[1]);
        assert!((2.0..=4.0 + 1e-9).contains(&l), "edge {l}");
    }
    // the uniform resampling cuts most of them (80 / 4 = 20 equal edges of ~3.93)
    let u = resample(&oct, 4.0).unwrap();
    let kept = corners[1..]
        .iter()
        .filter(|q| has_point(&u, **q, 1e-9))
        .count();
    assert!(kept < 7, "{kept}");
    // at 50 degrees the octagon has no corner
    assert_eq!(resample_with_corners(&oct, 4.0, Some(50.0)).unwrap(), u);
    assert_eq!(resample_with_corners(&oct, 4.0, None).unwrap(), u);
}

#[test]
fn closed_square_keeps_its_corners_through_preprocess() {
    // A closed square stroke (90-degree turns are not sharp) with 100 input edges per
    // side; step 3.3: 4 edges per side (10 / 3.3 rounded up), corners exact.
    let sq = polygon(4, 10.0, 100);
    let stroke = Stroke {
        points: sq[..sq.len() - 1].to_vec(),
        closed: true,
        cluster: -1,
    };
    let out = preprocess(std::slice::from_ref(&stroke), &opts(3.3)).unwrap();
    assert_eq!(out.curves.len(), 1);
    let c = &out.curves[0];
    assert_eq!(c.len(), 17);
    assert_eq!(c[0], c[16]);
    for q in [[0., 0.], [10., 0.], [10., 10.], [0., 10.]] {
        assert!(has_point(c, q, 1e-9), "corner {q:?} cut");
    }
    // off, and in the original's preprocessing: uniform (40 / 3.3 -> 13 edges)
    let off = PreprocessOptions {
        corner_angle_deg: None,
        ..opts(3.3)
    };
    assert_eq!(preprocess(&[stroke], &off).unwrap().curves[0].len(), 14);
    assert_eq!(PreprocessOptions::original(4.0).corner_angle_deg, None);
}

#[test]
fn corners_closer_than_half_a_step_keep_the_sharper() {
    // Turns of 40 then 60 degrees 1 unit apart, step 4 (min gap 2): only the 60-degree
    // corner is kept; both when they are 2.5 apart.
    let path = |gap: f64| -> Polyline {
        let a = 40f64.to_radians();
        let b = 100f64.to_radians();
        let p1 = [10.0, 0.0];
        let p2 = [p1[0] + gap * a.cos(), p1[1] + gap * a.sin()];
        let p3 = [p2[0] + 10.0 * b.cos(), p2[1] + 10.0 * b.sin()];
        vec![[0.0, 0.0], p1, p2, p3]
    };
    let c = path(1.0);
    let r = resample_with_corners(&c, 4.0, Some(25.0)).unwrap();
    assert!(has_point(&r, c[2], 1e-12) && !has_point(&r, c[1], 1e-12));
    let c = path(2.5);
    let r = resample_with_corners(&c, 4.0, Some(25.0)).unwrap();
    assert!(has_point(&r, c[1], 1e-12) && has_point(&r, c[2], 1e-12));
    for w in r.windows(2) {
        assert!(dist(w[0], w[1]) >= 2.0 - 1e-9);
    }
    // a corner closer than h / 2 to an end is not kept
    let c = vec![[0.0, 0.0], [10.0, 0.0], [11.0, 1.0]];
    let r = resample_with_corners(&c, 4.0, Some(25.0)).unwrap();
    assert!(!has_point(&r, c[1], 1e-12));
}

#[test]
fn a_corner_rounded_over_short_edges_is_kept_at_its_middle() {
    // A right angle whose turn is spread over three vertices 0.05 apart (30 degrees
    // each): no vertex turns by more than 25 degrees... at its own edges, but the turn
    // over a quarter step is 90 degrees, largest at the middle vertex.
    let mut c: Polyline = vec![[-10.0, 0.0], [0.0, 0.0]];
    let mut at = [0.0, 0.0];
    for k in 1..=3 {
        let t = (30.0 * k as f64).to_radians();
        at = [at[0] + 0.05 * t.cos(), at[1] + 0.05 * t.sin()];
        c.push(at);
    }
    c.push([at[0], at[1] + 10.0]);
    let r = resample_with_corners(&c, 4.0, Some(25.0)).unwrap();
    assert!(has_point(&r, c[2], 1e-12), "{r:?}");
    assert_eq!(r.len(), 3 + 3 + 1);
}

#[test]
fn input_deviation_is_the_sagitta_of_a_circle() {
    // A circle of radius 10 with 720 input edges, resampled at step h: the chords of
    // length ~h deviate from the circle by the sagitta 10 (1 - cos(theta / 2)).
    let n = 720;
    let circle: Vec<Point> = (0..n)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            [10.0 * t.cos(), 10.0 * t.sin()]
        })
        .collect();
    let stroke = Stroke {
        points: circle,
        closed: true,
        cluster: -1,
    };
    let out = preprocess_keeping_input(&[stroke], &opts(7.0)).unwrap();
    let edges = out.curves[0].len() - 1; // ceil(62.8 / 7) = 9
    assert_eq!(edges, 9);
    let theta = 2.0 * std::f64::consts::PI / edges as f64;
    let sagitta = 10.0 * (1.0 - (theta / 2.0).cos());
    // the polygon of 720 input edges is itself within 1e-4 of the circle
    assert!(
        (out.input_deviation - sagitta).abs() < 1e-3,
        "{} {sagitta}",
        out.input_deviation
    );
    assert_eq!(out.input.len(), 1);
    assert_eq!(out.input[0].len(), n + 1);
    assert_eq!(out.edge_spans.len(), 9);
    for e in &out.edge_spans {
        let ([a, b], d) = (&e.edge, &e.deviation);
        // the span: the input edges from the one holding `a` to the one holding `b`
        assert!(e.input == 0 && e.lo < e.hi && e.hi <= n);
        assert!(
            (d - sagitta).abs() < 1e-3
                && (dist(*a, *b) - 10.0 * 2.0 * (theta / 2.0).sin()).abs() < 1e-9
        );
    }
    // without keeping the input: the same curves, the same deviation, no input
    let plain = preprocess(
        &[Stroke {
            points: out.input[0][..n].to_vec(),
            closed: true,
            cluster: -1,
        }],
        &opts(7.0),
    )
    .unwrap();
    assert_eq!(plain.curves, out.curves);
    assert!(plain.input.is_empty());
}
