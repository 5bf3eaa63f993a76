//! The boundary of the sketch shape, and the manifold fix (paper, section 4.2).
//!
//! The shape is the union of the interior faces plus every stroke. Its boundary is made of
//! the constraint edges that have an exterior face on their right: edges between an
//! interior and an exterior face (traversed once, the shape on the left), and *stroke*
//! edges with exterior faces on both sides (isolated strokes, traversed in both
//! directions). Gap-segment edges with exterior faces on both sides are not part of the
//! sketch and are skipped. Walking these half-edges, always turning into the exterior
//! wedge (the next boundary edge counter-clockwise from the reversed incoming edge), gives
//! closed cycles with the shape on the left. Because the edges come from a triangulation
//! with exact predicates, the cycles never cross; they can only touch themselves or each
//! other at vertices (pinch points) and run back along isolated strokes (zero-width
//! spikes). That shape is not a manifold.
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
//! Every stroke sample is then inside the shape or on its boundary.

use rstar::primitives::{GeomWithData, Line};
use rstar::{PointDistance, RTree, AABB};
use spade::handles::{FixedDirectedEdgeHandle, FixedVertexHandle};
use spade::Triangulation;

use crate::arrangement::Arrangement;
use crate::geom::{dist, dot, orient2d, signed_area, sub, Point, Polyline};
use crate::pipeline::Contour;
use crate::spatial::PointIndex;
use crate::{Error, Result};

/// Statistics of the boundary extraction.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContourStats {
    /// Number of boundary cycles.
    pub n_cycles: usize,
    /// Vertex occurrences moved by the manifold fix.
    pub n_moved: usize,
    /// Smallest offset used (sketch units; `inf` when nothing moved).
    pub min_eps: f64,
}

type SegObj = GeomWithData<Line<[f64; 2]>, (u32, u32)>;

/// Extract the contours of the union of the interior faces of `arr` and the strokes.
///
/// `exterior[f]` classifies every face id; `strokes` are the stroke polylines the
/// arrangement was built from (used to tell stroke edges from gap edges);
/// `eps_abs` is the manifold-fix offset in sketch units.
pub fn extract_contours(
    arr: &Arrangement,
    exterior: &[bool],
    strokes: &[Polyline],
    eps_abs: f64,
) -> Result<(Vec<Contour>, ContourStats)> {
    let cdt = &arr.cdt;
    let face = |e: FixedDirectedEdgeHandle| -> u32 { arr.left_face(e) };

    let diag = crate::geom::bbox_diagonal(strokes).max(f64::MIN_POSITIVE);
    // generous: stroke vertices may have been snapped by up to 1e-9 of the diagonal
    let on_stroke_tol = 1e-8 * diag;
    let on_stroke_tol2 = on_stroke_tol.powi(2);

    // Boundary half-edges: constraint edges with an exterior face on the right and the
    // shape (an interior face, or the stroke itself) on the left. Constraint edges with
    // exterior faces on both sides are boundary (both ways) when they are stroke edges:
    // their midpoint within `on_stroke_tol` of a stroke segment (decided below).
    let n_dir = cdt.num_directed_edges();
    let mut boundary = vec![false; n_dir];
    let mut both_exterior: Vec<(FixedDirectedEdgeHandle, Point)> = Vec::new();
    for e in cdt.undirected_edges() {
        if !e.is_constraint_edge() {
            continue;
        }
        let d = e.as_directed();
        let (l, r) = (face(d.fix()), face(d.rev().fix()));
        let (lx, rx) = (exterior[l as usize], exterior[r as usize]);
        match (lx, rx) {
            (false, false) => {}
            (false, true) => boundary[d.fix().index()] = true,
            (true, false) => boundary[d.rev().fix().index()] = true,
            (true, true) => {
                let [a, b] = e.positions();
                both_exterior.push((d.fix(), [0.5 * (a.x + b.x), 0.5 * (a.y + b.y)]));
            }
        }
    }
    if !both_exterior.is_empty() {
        // Every stroke segment against the (few) midpoints near it: the same test as the
        // nearest stroke segment within the tolerance, without an index of all strokes.
        let mean_len = {
            let (mut sum, mut n) = (0.0, 0usize);
            for c in strokes {
                for w in c.windows(2) {
                    sum += dist(w[0], w[1]);
                    n += 1;
                }
            }
            if n > 0 && sum > 0.0 {
                sum / n as f64
            } else {
                1.0
            }
        };
        let mids = PointIndex::new(
            both_exterior
                .iter()
                .enumerate()
                .map(|(i, &(_, m))| (m, i as u32))
                .collect(),
            2.0 * mean_len,
        );
        let mut on_stroke = vec![false; both_exterior.len()];
        let r = 2.0 * on_stroke_tol;
        for c in strokes {
            for w in c.windows(2) {
                if w[0] == w[1] {
                    continue;
                }
                let lo = [w[0][0].min(w[1][0]) - r, w[0][1].min(w[1][1]) - r];
                let hi = [w[0][0].max(w[1][0]) + r, w[0][1].max(w[1][1]) + r];
                let l = Line::new(w[0], w[1]);
                mids.for_each_in_box(lo, hi, |i, m| {
                    if !on_stroke[i as usize] && l.distance_2(&m) <= on_stroke_tol2 {
                        on_stroke[i as usize] = true;
                    }
                });
            }
        }
        for (&(d, _), on) in both_exterior.iter().zip(on_stroke) {
            if on {
                boundary[d.index()] = true;
                boundary[cdt.directed_edge(d).rev().fix().index()] = true;
            }
        }
    }

    // Walk the cycles.
    let all_edges: Vec<FixedDirectedEdgeHandle> = cdt.fixed_directed_edges().collect();
    debug_assert!(all_edges.iter().enumerate().all(|(i, e)| e.index() == i));
    let mut visited = vec![false; n_dir];
    let mut cycles: Vec<Vec<FixedVertexHandle>> = Vec::new();
    for start in 0..n_dir {
        if !boundary[start] || visited[start] {
            continue;
        }
        let mut cyc = Vec::new();
        let mut h = all_edges[start];
        loop {
            visited[h.index()] = true;
            let he = cdt.directed_edge(h);
            cyc.push(he.from().fix());
            // Next boundary edge counter-clockwise from the reversed edge, around its target.
            let mut e = he.rev().ccw();
            let mut guard = 0usize;
            while !boundary[e.fix().index()] {
                e = e.ccw();
                guard += 1;
                if guard > n_dir {
                    return Err(Error::stage("contours", "boundary walk found no next edge"));
                }
            }
            h = e.fix();
            if h.index() == start {
                break;
            }
            if visited[h.index()] {
                return Err(Error::stage(
                    "contours",
                    "boundary walk entered a visited edge",
                ));
            }
        }
        cycles.push(cyc);
    }

    // Occurrences per vertex.
    let nv = cdt.num_vertices();
    let mut count = vec![0u32; nv];
    for c in &cycles {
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
    for c in &cycles {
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
        let mut segs: Vec<SegObj> = Vec::new();
        for e in cdt.undirected_edges() {
            let d = e.as_directed();
            if boundary[d.fix().index()] || boundary[d.rev().fix().index()] {
                let [a, b] = e.positions();
                let (va, vb) = (d.from().fix().index() as u32, d.to().fix().index() as u32);
                segs.push(GeomWithData::new(
                    Line::new([a.x, a.y], [b.x, b.y]),
                    (va, vb),
                ));
            }
        }
        let tree = RTree::bulk_load(segs);
        let reach = 4.0 * eps_abs;
        // (a) every affected vertex: distance to non-incident boundary edges and incident
        // edge lengths.
        for (vi, &aff) in affected.iter().enumerate() {
            if !aff {
                continue;
            }
            let p = pos(FixedVertexHandle::from_index(vi));
            let v32 = vi as u32;
            let env =
                AABB::from_corners([p[0] - reach, p[1] - reach], [p[0] + reach, p[1] + reach]);
            for s in tree.locate_in_envelope_intersecting(&env) {
                let (a, b) = s.data;
                let l = s.geom();
                if a == v32 || b == v32 {
                    eps[vi] = eps[vi].min(0.25 * dist(l.from, l.to));
                } else {
                    eps[vi] = eps[vi].min(0.25 * l.distance_2(&p).sqrt());
                }
            }
        }
        // (b) any boundary vertex close to an edge: the edge's endpoints move less.
        for (vi, &cnt) in count.iter().enumerate() {
            if cnt == 0 {
                continue;
            }
            let p = pos(FixedVertexHandle::from_index(vi));
            let v32 = vi as u32;
            let env =
                AABB::from_corners([p[0] - reach, p[1] - reach], [p[0] + reach, p[1] + reach]);
            for s in tree.locate_in_envelope_intersecting(&env) {
                let (a, b) = s.data;
                if a == v32 || b == v32 {
                    continue;
                }
                let d = 0.25 * s.geom().distance_2(&p).sqrt();
                for w in [a as usize, b as usize] {
                    if affected[w] {
                        eps[w] = eps[w].min(d);
                    }
                }
            }
        }
    }

    let mut stats = ContourStats {
        n_cycles: cycles.len(),
        n_moved: 0,
        min_eps: f64::INFINITY,
    };
    let mut contours = Vec::with_capacity(cycles.len());
    for c in &cycles {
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
                return Err(Error::stage(
                    "manifold",
                    format!(
                        "cannot separate the boundary at ({}, {}): local feature size {:e} is below the floating-point resolution",
                        x[0], x[1], e
                    ),
                ));
            }
            stats.n_moved += 1;
            stats.min_eps = stats.min_eps.min(e);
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
                return Err(Error::stage(
                    "manifold",
                    format!(
                        "cannot widen the isolated stroke segment ({}, {}) - ({}, {}): offset {e:e} is below the floating-point resolution",
                        a[0], a[1], b[0], b[1]
                    ),
                ));
            }
            stats.n_moved += 2;
            pts = sliver;
        }
        let a = signed_area(&pts);
        contours.push(Contour {
            exterior: a > 0.0,
            points: pts,
        });
    }
    Ok((contours, stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ball::empty_ball_test;
    use crate::pipeline::BallDistance;

    fn shape(curves: &[Polyline], alpha: f64) -> (Vec<Contour>, ContourStats) {
        let arr = Arrangement::build(curves, &[]).unwrap();
        let t = empty_ball_test(&arr, alpha, BallDistance::Segments).unwrap();
        extract_contours(&arr, &t.exterior, curves, 1e-3).unwrap()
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
        let (cs, st) = shape(&[square(0., 0., 10.)], 20.0);
        assert_eq!(cs.len(), 1);
        assert!(cs[0].exterior);
        assert!((area(&cs) - 100.0).abs() < 1e-12);
        assert_eq!(st.n_moved, 0);
    }

    #[test]
    fn empty_square_is_a_thin_ring() {
        // At alpha = 3 the inside is exterior: the stroke itself is the shape, a ring of
        // width 2 eps: an exterior and an interior contour.
        let (cs, st) = shape(&[square(0., 0., 10.)], 3.0);
        assert_eq!(cs.len(), 2);
        assert_eq!(cs.iter().filter(|c| c.exterior).count(), 1);
        let a = area(&cs);
        assert!(a > 0.0 && a < 40.0 * 2.0 * 1e-3 * 1.5, "area {a}");
        // both cycles run through every vertex: all 8 occurrences move apart
        assert_eq!(st.n_moved, 8);
    }

    #[test]
    fn isolated_stroke_becomes_a_sliver() {
        let c = vec![vec![[0., 0.], [1., 0.], [2., 0.5], [3., 0.]]];
        let (cs, st) = shape(&c, 1.0);
        assert_eq!(cs.len(), 1);
        assert!(cs[0].exterior);
        // out along one side, back along the other: 2 tips + 2 x 2 interior samples
        assert_eq!(cs[0].points.len(), 6);
        assert_eq!(st.n_moved, 6);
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
        let (cs, st) = shape(&c, 100.0);
        assert_eq!(cs.len(), 1, "one cycle through the pinch");
        assert_eq!(st.n_moved, 2);
        let pts = &cs[0].points;
        let mut sorted = pts.clone();
        sorted.sort_by(|a, b| a.partial_cmp(b).unwrap());
        sorted.dedup();
        assert_eq!(sorted.len(), pts.len(), "no repeated vertex after the fix");
        // the neck adds O(eps x edge length) of area
        assert!((area(&cs) - 200.0).abs() < 0.05, "{} {:?}", area(&cs), cs);
    }
}
