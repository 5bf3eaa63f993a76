//! The manifold fix (paper, section 4.2) of the boundary cycles of [`crate::contours`]:
//! they can touch themselves or each other at vertices (pinch points) and run back
//! along isolated strokes (zero-width spikes).
//!
//! The manifold fix moves each *affected* vertex occurrence (a vertex visited more than
//! once by the cycles, or the tip of a spike) a small distance `eps_v` into its own
//! exterior wedge, along the wedge's bisector. Distinct occurrences of one vertex lie in
//! disjoint wedges, so they separate; a spike becomes a sliver of width about `2 eps`;
//! unaffected boundary samples stay exactly where they are (on the boundary, as the
//! sampling demands). `eps_v` is `manifold_eps x bbox diagonal` (the paper: 1e-5), capped
//! at a quarter of the local feature size (the distance from the vertex to the nearest
//! non-incident boundary edge, the incident edge lengths, and the distance of any vertex
//! to a nearby edge incident to `v`), so that moved edges cannot reach other edges.

use rstar::primitives::Line;
use rstar::PointDistance;
use spade::handles::FixedVertexHandle;
use spade::Triangulation;

use crate::arrangement::Arrangement;
use crate::contours::BoundaryCycles;
use crate::geom::{dist, dot, orient2d, signed_area, sub, Point};
use crate::shape::Contour;
use crate::stage::Stage;
use crate::{Error, Result};

/// The contours of the shape: the cycles of `boundary` (on the triangulation of `arr`)
/// with every affected vertex occurrence moved by up to `eps_abs` (sketch units) into its
/// exterior wedge; exterior contours counter-clockwise, holes clockwise.
pub fn manifold_fix(
    arr: &Arrangement,
    boundary: &BoundaryCycles,
    eps_abs: f64,
) -> Result<Vec<Contour>> {
    let cdt = &arr.cdt;
    let BoundaryCycles { boundary, cycles } = boundary;

    // Occurrences per vertex.
    let nv = cdt.num_vertices();
    let mut count = vec![0u32; nv];
    for c in cycles.iter() {
        for v in c {
            count[v.index()] += 1;
        }
    }
    let pos = |v: FixedVertexHandle| -> Point {
        let p = cdt.vertex(v).position();
        [p.x, p.y]
    };

    // Which occurrences move.
    let mut affected = vec![false; nv];
    let mut any = false;
    for c in cycles.iter() {
        let n = c.len();
        for i in 0..n {
            let (p, v, q) = (c[(i + n - 1) % n], c[i], c[(i + 1) % n]);
            if count[v.index()] > 1 || p == q {
                affected[v.index()] = true;
                any = true;
            }
        }
    }

    // Offsets.
    let mut eps = vec![eps_abs; nv];
    if any {
        let mut segs: Vec<(Line<Point>, (u32, u32))> = Vec::new();
        for e in cdt.undirected_edges() {
            let d = e.as_directed();
            if boundary[d.fix().index()] || boundary[d.rev().fix().index()] {
                // (from the lower vertex index: a distance to the segment then does not
                // depend on how the triangulation happens to orient its edges)
                let (mut va, mut vb) = (d.from().fix(), d.to().fix());
                if vb.index() < va.index() {
                    std::mem::swap(&mut va, &mut vb);
                }
                segs.push((
                    Line::new(pos(va), pos(vb)),
                    (va.index() as u32, vb.index() as u32),
                ));
            }
        }
        // (the reductions below are minima: the order and repetition of the segments a
        // query hands over do not matter)
        let tree = crate::nearest::SegmentBoxes::new(segs);
        let reach = 4.0 * eps_abs;
        // (a) every affected vertex: distance to non-incident boundary edges and incident
        // edge lengths.
        for (vi, &aff) in affected.iter().enumerate() {
            if !aff {
                continue;
            }
            let p = pos(FixedVertexHandle::from_index(vi));
            let v32 = vi as u32;
            let (lo, hi) = ([p[0] - reach, p[1] - reach], [p[0] + reach, p[1] + reach]);
            tree.for_each_meeting(lo, hi, |l, (a, b)| {
                if a == v32 || b == v32 {
                    eps[vi] = eps[vi].min(0.25 * dist(l.from, l.to));
                } else {
                    eps[vi] = eps[vi].min(0.25 * l.distance_2(&p).sqrt());
                }
            });
        }
        // (b) any boundary vertex close to an edge: the edge's endpoints move less.
        for (vi, &cnt) in count.iter().enumerate() {
            if cnt == 0 {
                continue;
            }
            let p = pos(FixedVertexHandle::from_index(vi));
            let v32 = vi as u32;
            let (lo, hi) = ([p[0] - reach, p[1] - reach], [p[0] + reach, p[1] + reach]);
            tree.for_each_meeting(lo, hi, |l, (a, b)| {
                if a == v32 || b == v32 {
                    return;
                }
                let d = 0.25 * l.distance_2(&p).sqrt();
                for w in [a as usize, b as usize] {
                    if affected[w] {
                        eps[w] = eps[w].min(d);
                    }
                }
            });
        }
    }

    let mut contours = Vec::with_capacity(cycles.len());
    for c in cycles.iter() {
        let n = c.len();
        let mut pts = Vec::with_capacity(n);
        for i in 0..n {
            let (pv, v, qv) = (c[(i + n - 1) % n], c[i], c[(i + 1) % n]);
            let x = pos(v);
            if !affected[v.index()] {
                pts.push(x);
                continue;
            }
            let (p, q) = (pos(pv), pos(qv));
            // Exterior wedge: from direction (p - x) counter-clockwise to (q - x).
            let a1 = (p[1] - x[1]).atan2(p[0] - x[0]);
            let a2 = (q[1] - x[1]).atan2(q[0] - x[0]);
            let mut theta = (a2 - a1).rem_euclid(std::f64::consts::TAU);
            if pv == qv || theta == 0.0 {
                theta = std::f64::consts::TAU;
            }
            let dir = a1 + 0.5 * theta;
            let e = eps[v.index()];
            let y = [x[0] + e * dir.cos(), x[1] + e * dir.sin()];
            // The moved point must lie strictly inside the wedge (exactly tested); in
            // the degenerate cases where rounding defeats that, keep a valid fallback.
            let ok = if pv == qv {
                y != x
            } else if theta <= std::f64::consts::PI {
                orient2d(x, p, y) > 0.0 && orient2d(x, q, y) < 0.0
            } else {
                !(orient2d(x, q, y) >= 0.0 && orient2d(x, p, y) <= 0.0)
            };
            if !ok {
                return Err(Error::precision(
                    Stage::Manifold,
                    format!(
                        "cannot separate the boundary at ({}, {}): local feature size {:e} is below the floating-point resolution",
                        x[0], x[1], e
                    ),
                ));
            }
            pts.push(y);
        }
        if n == 2 {
            // An isolated stroke of one segment a b: both tips moved along the segment,
            // which leaves a two-point polygon. Its sides are separated at the midpoint,
            // by at most the tips' offsets (capped by the local feature size like them:
            // the nearest other boundary edge is nearest at an end point of one of the
            // two), giving the sliver a', m - n e, b', m + n e (counter-clockwise).
            let (a, b) = (pos(c[0]), pos(c[1]));
            let e = eps[c[0].index()].min(eps[c[1].index()]);
            let d = sub(b, a);
            let len = dot(d, d).sqrt();
            let nrm = [-d[1] / len, d[0] / len];
            let m = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
            let below = [m[0] - e * nrm[0], m[1] - e * nrm[1]];
            let above = [m[0] + e * nrm[0], m[1] + e * nrm[1]];
            let sliver = vec![pts[0], below, pts[1], above];
            let ok =
                (0..4).all(|i| orient2d(sliver[i], sliver[(i + 1) % 4], sliver[(i + 2) % 4]) > 0.0);
            if !ok {
                return Err(Error::precision(
                    Stage::Manifold,
                    format!(
                        "cannot widen the isolated stroke segment ({}, {}) - ({}, {}): offset {e:e} is below the floating-point resolution",
                        a[0], a[1], b[0], b[1]
                    ),
                ));
            }
            pts = sliver;
        }
        let a = signed_area(&pts);
        contours.push(Contour {
            exterior: a > 0.0,
            points: pts,
        });
    }
    Ok(contours)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ball::empty_ball_test;
    use crate::contours::boundary_cycles;
    use crate::geom::Polyline;
    use crate::options::BallDistance;

    /// The contours of `curves` at `alpha` (manifold offset 1e-3) and the number of their
    /// points that the fix moved (not a vertex of the arrangement).
    fn shape(curves: &[Polyline], alpha: f64) -> (Vec<Contour>, usize) {
        let arr = Arrangement::build(curves, &[]).unwrap();
        let t = empty_ball_test(&arr, alpha, BallDistance::Segments).unwrap();
        let cycles = boundary_cycles(&arr, &t.exterior, curves).unwrap();
        let cs = manifold_fix(&arr, &cycles, 1e-3).unwrap();
        let vertices: Vec<Point> = arr
            .cdt
            .vertices()
            .map(|v| [v.position().x, v.position().y])
            .collect();
        let moved = cs
            .iter()
            .flat_map(|c| c.points.iter())
            .filter(|p| !vertices.contains(p))
            .count();
        (cs, moved)
    }

    fn area(cs: &[Contour]) -> f64 {
        cs.iter().map(|c| signed_area(&c.points)).sum()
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

    #[test]
    fn filled_square_is_one_ccw_contour() {
        let (cs, moved) = shape(&[square(0., 0., 10.)], 20.0);
        assert_eq!(cs.len(), 1);
        assert!(cs[0].exterior);
        assert!((area(&cs) - 100.0).abs() < 1e-12);
        assert_eq!(moved, 0);
    }

    #[test]
    fn empty_square_is_a_thin_ring() {
        // At alpha = 3 the inside is exterior: the stroke itself is the shape, a ring of
        // width 2 eps: an exterior and an interior contour.
        let (cs, moved) = shape(&[square(0., 0., 10.)], 3.0);
        assert_eq!(cs.len(), 2);
        assert_eq!(cs.iter().filter(|c| c.exterior).count(), 1);
        let a = area(&cs);
        assert!(a > 0.0 && a < 40.0 * 2.0 * 1e-3 * 1.5, "area {a}");
        // both cycles run through every vertex: all 8 occurrences move apart
        assert_eq!(moved, 8);
    }

    #[test]
    fn isolated_stroke_becomes_a_sliver() {
        let c = vec![vec![[0., 0.], [1., 0.], [2., 0.5], [3., 0.]]];
        let (cs, moved) = shape(&c, 1.0);
        assert_eq!(cs.len(), 1);
        assert!(cs[0].exterior);
        // out along one side, back along the other: 2 tips + 2 x 2 interior samples
        assert_eq!(cs[0].points.len(), 6);
        assert_eq!(moved, 6);
        let a = area(&cs);
        assert!(a > 0.0 && a < 1e-2, "{a}");
    }

    #[test]
    fn isolated_one_segment_stroke_becomes_a_sliver() {
        // Found by fuzzing (preprocess=False): a stroke of one segment gave a two-point
        // contour. It must be a sliver around the segment, tips and midpoint inside.
        let c = vec![vec![[0., 0.], [1., 0.]], vec![[0., 5.], [3., 9.]]];
        let (cs, _) = shape(&c, 1.0);
        assert_eq!(cs.len(), 2, "{cs:?}");
        for k in &cs {
            assert!(k.exterior && k.points.len() == 4, "{k:?}");
            let a = signed_area(&k.points);
            assert!(a > 0.0 && a < 1e-2, "{a}");
        }
        let diag = crate::geom::bbox_diagonal(&c);
        let samples: Vec<Point> =
            vec![[0., 0.], [0.5, 0.], [1., 0.], [0., 5.], [1.5, 7.], [3., 9.]];
        let inside = crate::validate::contains_points(&cs, &samples, 1e-9 * diag);
        assert!(inside.iter().all(|&b| b), "{inside:?}");
        let rep = crate::validate::validate(&cs, &c, 1e-9 * diag);
        assert!(rep.is_valid(), "{}", rep.summary());
    }

    #[test]
    fn squares_touching_at_a_corner_are_separated() {
        let c = vec![square(0., 0., 10.), square(10., 10., 10.)];
        let (cs, moved) = shape(&c, 100.0);
        assert_eq!(cs.len(), 1, "one cycle through the pinch");
        assert_eq!(moved, 2);
        let pts = &cs[0].points;
        let mut sorted = pts.clone();
        sorted.sort_by(|a, b| a.partial_cmp(b).unwrap());
        sorted.dedup();
        assert_eq!(sorted.len(), pts.len(), "no repeated vertex after the fix");
        // the neck adds O(eps x edge length) of area
        assert!((area(&cs) - 200.0).abs() < 0.05, "{} {:?}", area(&cs), cs);
    }
}
