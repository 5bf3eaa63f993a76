//! Snapping of near-coincident geometry before the arrangement is built.
//!
//! Floating-point input and rounded intersection points produce features far below any
//! meaningful scale: two samples 1e-15 apart, a sample 1e-17 from another stroke's
//! segment. The arrangement handles them exactly, but the shape built on them is then
//! pinched at that scale and cannot be made manifold by an offset that `f64` can
//! represent. Snapping removes them once, up front:
//!
//! 1. vertices closer than `tol` are merged (clusters take the coordinates of their first
//!    vertex, so existing samples keep their exact positions);
//! 2. a vertex closer than `tol` to a segment it is not an endpoint of is inserted into
//!    that segment (the strokes then share the vertex, as at an intersection).
//!
//! Afterwards distinct vertices are at least `tol` apart and no vertex is within `tol` of
//! a non-incident segment (up to the second order effects of step 2). The default `tol`
//! is 1e-9 of the bounding-box diagonal: every move is far below the sampling step and
//! the validation tolerance of the output.

use rstar::primitives::{GeomWithData, Line};
use rstar::{PointDistance, RTree, AABB};

use std::collections::HashMap;

use crate::geom::{dist2, dot, sub, Point, Polyline};

/// What [`snap_curves`] changed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SnapStats {
    /// Vertices moved onto another vertex.
    pub merged: usize,
    /// Vertices inserted into a nearby segment.
    pub inserted: usize,
    /// Curves dropped because they collapsed to a point.
    pub dropped: usize,
}

/// Snap `curves` in place with tolerance `tol` (sketch units).
pub fn snap_curves(curves: &mut Vec<Polyline>, tol: f64) -> SnapStats {
    snap_curves_from(curves, 0, tol)
}

type SegObj = GeomWithData<Line<[f64; 2]>, (u32, u32)>;

fn key(p: Point) -> (u64, u64) {
    ((p[0] + 0.0).to_bits(), (p[1] + 0.0).to_bits())
}

/// [`snap_curves`] when `curves[..n_old]` are already snapped among themselves: only the
/// points that do not occur in them are merged (onto old points in preference), and only
/// pairs involving a new point or a new segment are tested against the tolerance.
pub fn snap_curves_from(curves: &mut Vec<Polyline>, n_old: usize, tol: f64) -> SnapStats {
    let mut stats = SnapStats::default();
    if tol.is_nan() || tol <= 0.0 {
        return stats;
    }
    let tol2 = tol * tol;
    let n_old = n_old.min(curves.len());

    // Distinct points: old ones first, so that they win as cluster representatives.
    let mut index: HashMap<(u64, u64), u32> = HashMap::new();
    let mut pts: Vec<Point> = Vec::new();
    for (ci, c) in curves.iter().enumerate() {
        if ci == n_old {
            break;
        }
        for &p in c {
            index.entry(key(p)).or_insert_with(|| {
                pts.push(p);
                (pts.len() - 1) as u32
            });
        }
    }
    let n_old_pts = pts.len();
    for c in &curves[n_old..] {
        for &p in c {
            index.entry(key(p)).or_insert_with(|| {
                pts.push(p);
                (pts.len() - 1) as u32
            });
        }
    }
    let is_new = |i: usize| n_old == 0 || i >= n_old_pts;

    // 1. Merge clusters of points closer than `tol` (queries from new points only).
    let tree: RTree<GeomWithData<[f64; 2], u32>> = RTree::bulk_load(
        pts.iter()
            .enumerate()
            .map(|(i, p)| GeomWithData::new(*p, i as u32))
            .collect(),
    );
    let mut parent: Vec<u32> = (0..pts.len() as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let p = parent[x as usize];
            parent[x as usize] = parent[p as usize];
            x = p;
        }
        x
    }
    for (i, p) in pts.iter().enumerate() {
        if !is_new(i) {
            continue;
        }
        for o in tree.locate_within_distance(*p, tol2) {
            let j = o.data as usize;
            if j != i && dist2(pts[j], *p) < tol2 {
                let (a, b) = (find(&mut parent, i as u32), find(&mut parent, j as u32));
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
    }
    for c in curves.iter_mut() {
        for p in c.iter_mut() {
            let i = index[&key(*p)];
            let r = find(&mut parent, i) as usize;
            if r != i as usize {
                *p = pts[r];
                stats.merged += 1;
            }
        }
        c.dedup();
    }
    // (curves collapsing to one point are dropped; keep the old/new split right)
    let mut n_old_kept = n_old;
    let mut k = 0usize;
    curves.retain(|c| {
        let keep = c.len() >= 2;
        if !keep {
            stats.dropped += 1;
            if k < n_old {
                n_old_kept -= 1;
            }
        }
        k += 1;
        keep
    });
    let n_old = n_old_kept;

    // 2. Vertices closer than `tol` to a segment they are not an end of: inserted there.
    // Pairs tested: every vertex against new segments, new vertices against old segments.
    let mut seg_new = Vec::new();
    let mut seg_old = Vec::new();
    for (ci, c) in curves.iter().enumerate() {
        for si in 0..c.len() - 1 {
            let o = GeomWithData::new(Line::new(c[si], c[si + 1]), (ci as u32, si as u32));
            if n_old == 0 || ci >= n_old {
                seg_new.push(o);
            } else {
                seg_old.push(o);
            }
        }
    }
    let tree_new = RTree::bulk_load(seg_new);
    let tree_old = RTree::bulk_load(seg_old);
    let mut splits: Vec<(u32, u32, f64, Point)> = Vec::new();
    let mut probe = |p: Point, tree: &RTree<SegObj>| {
        let env = AABB::from_corners([p[0] - tol, p[1] - tol], [p[0] + tol, p[1] + tol]);
        for s in tree.locate_in_envelope_intersecting(&env) {
            let l = s.geom();
            if l.from == p || l.to == p {
                continue;
            }
            if l.distance_2(&p) < tol2 {
                let d = sub(l.to, l.from);
                let t = dot(sub(p, l.from), d) / dot(d, d);
                if t > 0.0 && t < 1.0 {
                    splits.push((s.data.0, s.data.1, t, p));
                }
            }
        }
    };
    let mut seen: HashMap<(u64, u64), bool> = HashMap::new();
    for (ci, c) in curves.iter().enumerate() {
        for &p in c {
            let new_pt = n_old == 0 || ci >= n_old;
            let e = seen.entry(key(p)).or_insert(false);
            if *e && !new_pt {
                continue;
            }
            let first = !*e;
            *e = true;
            if first {
                probe(p, &tree_new);
            }
            if new_pt && n_old > 0 && index.get(&key(p)).is_none_or(|&i| is_new(i as usize)) {
                probe(p, &tree_old);
            }
        }
    }
    if !splits.is_empty() {
        splits.sort_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)).then(a.2.total_cmp(&b.2)));
        splits.dedup_by(|a, b| a.0 == b.0 && a.1 == b.1 && a.3 == b.3);
        stats.inserted = splits.len();
        let mut by_curve: Vec<Vec<(u32, f64, Point)>> = vec![Vec::new(); curves.len()];
        for (c, s, t, p) in splits {
            by_curve[c as usize].push((s, t, p));
        }
        for (ci, ins) in by_curve.into_iter().enumerate() {
            if ins.is_empty() {
                continue;
            }
            let old = std::mem::take(&mut curves[ci]);
            let mut out = Vec::with_capacity(old.len() + ins.len());
            let mut it = ins.into_iter().peekable();
            for (si, &p) in old.iter().enumerate() {
                out.push(p);
                while let Some(&(s, _, q)) = it.peek() {
                    if s as usize != si {
                        break;
                    }
                    out.push(q);
                    it.next();
                }
            }
            out.dedup();
            curves[ci] = out;
        }
    }
    stats
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearly_closed_curve_becomes_closed() {
        let mut c = vec![vec![[10., 0.], [0., 10.], [-10., 0.], [10., -2.4e-15]]];
        let st = snap_curves(&mut c, 1e-9);
        assert_eq!(st.merged, 1);
        assert_eq!(c[0].first(), c[0].last());
    }

    #[test]
    fn vertex_near_a_segment_is_inserted() {
        let mut c = vec![vec![[0., 0.], [10., 0.]], vec![[5., 1e-13], [5., 5.]]];
        let st = snap_curves(&mut c, 1e-9);
        assert_eq!(st.inserted, 1);
        assert_eq!(c[0], vec![[0., 0.], [5., 1e-13], [10., 0.]]);
    }

    #[test]
    fn incremental_snap_moves_only_new_points() {
        // an old stroke and a new gap whose end is 1e-13 from an old sample and whose
        // interior passes 1e-13 from another old sample
        let old = vec![[0., 0.], [1., 0.], [2., 0.]];
        let mut c = vec![
            old.clone(),
            vec![[1e-13, 1e-13], [4., 4.]],
            vec![[1., -1.], [1.0 + 1e-13, 1.]],
        ];
        let st = snap_curves_from(&mut c, 1, 1e-9);
        assert_eq!(c[0], old, "old curves keep their points");
        assert_eq!(c[1][0], [0., 0.], "new end merged onto the old sample");
        assert_eq!(
            c[2],
            vec![[1., -1.], [1., 0.], [1.0 + 1e-13, 1.]],
            "old sample inserted into the new segment"
        );
        assert_eq!(st.merged, 1);
    }

    #[test]
    fn collapsed_curve_is_dropped_and_far_points_untouched() {
        let mut c = vec![vec![[0., 0.], [1e-12, 0.]], vec![[1., 1.], [2., 2.]]];
        let st = snap_curves(&mut c, 1e-9);
        assert_eq!(st.dropped, 1);
        assert_eq!(c, vec![vec![[1., 1.], [2., 2.]]]);
    }
}
