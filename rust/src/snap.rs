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

use rstar::primitives::Line;
use rstar::PointDistance;

use crate::geom::{dist2, dot, sub, Point, Polyline};
use crate::spatial::{point_key, point_map, CellRange, PointGrid, PointIndex, PointMap};

/// Points per thread of the merge queries of [`snap_curves_from`] (at least).
const PARALLEL_MIN: usize = 20_000;
/// Curves per thread of the segment queries of [`snap_curves_from`] (at least).
const PARALLEL_MIN_CURVES: usize = 2_000;

/// Mean number of points in the grid cell of a point above which the cells of the
/// snap's grid are sorted by x (see [`PointGrid::sort_cells_by_x`]).
const CROWDED: f64 = 16.0;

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

/// Mean length of the non-degenerate segments (1 when there is none).
fn mean_segment_length(curves: &[Polyline]) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for c in curves {
        for w in c.windows(2) {
            let l = dist2(w[0], w[1]).sqrt();
            if l > 0.0 {
                sum += l;
                n += 1;
            }
        }
    }
    if n == 0 || sum.is_nan() || sum <= 0.0 {
        1.0
    } else {
        sum / n as f64
    }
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

    // Distinct points in order of first occurrence (old curves come first, so that old
    // points win as cluster representatives), and the point id of every sample.
    let total: usize = curves.iter().map(|c| c.len()).sum();
    let mut index: PointMap<u32> = point_map(total);
    let mut pts: Vec<Point> = Vec::with_capacity(total);
    let mut n_old_pts = 0;
    let mut ids: Vec<Vec<u32>> = Vec::with_capacity(curves.len());
    for (ci, c) in curves.iter().enumerate() {
        if ci == n_old {
            n_old_pts = pts.len();
        }
        ids.push(
            c.iter()
                .map(|&p| {
                    *index.entry(point_key(p)).or_insert_with(|| {
                        pts.push(p);
                        (pts.len() - 1) as u32
                    })
                })
                .collect(),
        );
    }
    if n_old == curves.len() {
        n_old_pts = pts.len();
    }
    drop(index);
    let is_new = |i: usize| n_old == 0 || i >= n_old_pts;
    let cell = 2.0 * mean_segment_length(curves);

    // 1. Merge clusters of points closer than `tol` (queries from new points only).
    let mut all_index = PointIndex::new(
        pts.iter()
            .enumerate()
            .map(|(i, p)| (*p, i as u32))
            .collect(),
        cell,
    );
    if let PointIndex::Grid(g) = &mut all_index {
        // (crossing points of gap segments crowd some cells on dense sketches)
        if g.crowding() > CROWDED {
            g.sort_cells_by_x();
        }
    }
    // the cells of every point's box `[p - tol, p + tol]` in the grid (the queries of a
    // point and of a segment are then a few comparisons, not four cell computations)
    let ranges: Option<Vec<CellRange>> = match &all_index {
        PointIndex::Grid(g) => Some(
            pts.iter()
                .map(|p| g.cell_range([p[0] - tol, p[1] - tol], [p[0] + tol, p[1] + tol]))
                .collect(),
        ),
        PointIndex::Tree(_) => None,
    };
    let all_query = Query::new(&all_index, ranges.as_deref());
    let mut parent: Vec<u32> = (0..pts.len() as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let p = parent[x as usize];
            parent[x as usize] = parent[p as usize];
            x = p;
        }
        x
    }
    // the close pairs (new point, any point), found in chunks (on several threads on large
    // inputs), then merged in the order of a single loop
    let close: Vec<(u32, u32)> = crate::parallel::map_even_chunks(pts.len(), PARALLEL_MIN, |r| {
        let mut close = Vec::new();
        for i in r {
            if !is_new(i) {
                continue;
            }
            let p = pts[i];
            let (lo, hi) = ([p[0] - tol, p[1] - tol], [p[0] + tol, p[1] + tol]);
            all_query.for_each_in_box(i as u32, i as u32, lo, hi, |j, q| {
                if j as usize != i && dist2(q, p) < tol2 {
                    close.push((i as u32, j));
                }
            });
        }
        close
    })
    .concat();
    let mut any_merge = false;
    for (i, j) in close {
        let (a, b) = (find(&mut parent, i), find(&mut parent, j));
        if a != b {
            parent[a.max(b) as usize] = a.min(b);
            any_merge = true;
        }
    }
    if any_merge {
        for (c, cid) in curves.iter_mut().zip(ids.iter_mut()) {
            for (p, i) in c.iter_mut().zip(cid.iter_mut()) {
                let r = find(&mut parent, *i);
                if r != *i {
                    *p = pts[r as usize];
                    *i = r;
                    stats.merged += 1;
                }
            }
        }
    }
    // consecutive repeats (equal ids <=> equal points)
    for (c, cid) in curves.iter_mut().zip(ids.iter_mut()) {
        if cid.windows(2).any(|w| w[0] == w[1]) {
            let mut k = 0;
            for j in 0..cid.len() {
                if j == 0 || cid[j] != cid[k - 1] {
                    cid[k] = cid[j];
                    c[k] = c[j];
                    k += 1;
                }
            }
            cid.truncate(k);
            c.truncate(k);
        }
    }
    // (curves collapsing to one point are dropped; keep the old/new split right)
    let mut n_old_kept = n_old;
    if curves.iter().any(|c| c.len() < 2) {
        let mut kept_c = Vec::with_capacity(curves.len());
        let mut kept_i = Vec::with_capacity(curves.len());
        for (k, (c, cid)) in std::mem::take(curves).into_iter().zip(ids).enumerate() {
            if c.len() >= 2 {
                kept_c.push(c);
                kept_i.push(cid);
            } else {
                stats.dropped += 1;
                if k < n_old {
                    n_old_kept -= 1;
                }
            }
        }
        *curves = kept_c;
        ids = kept_i;
    }
    let n_old = n_old_kept;

    // 2. Vertices closer than `tol` to a segment they are not an end of: inserted there.
    // Pairs tested: every vertex against new segments, new vertices against old segments.
    let mut occurs = vec![false; pts.len()];
    for cid in &ids {
        for &i in cid {
            occurs[i as usize] = true;
        }
    }
    // new points (the only candidates of old segments), in their own small index
    let new_points = || -> Vec<(Point, u32)> {
        (n_old_pts..pts.len())
            .filter(|&i| occurs[i])
            .map(|i| (pts[i], i as u32))
            .collect()
    };
    // (with the cells of the grid of all points when there is one, so that the same
    // ranges serve both)
    let new_index: Option<PointIndex> = (n_old > 0).then(|| match (&all_index, &ranges) {
        (PointIndex::Grid(g), Some(_)) => PointIndex::Grid(g.with_cells_of(&new_points())),
        _ => PointIndex::new(new_points(), cell),
    });
    let new_query = new_index
        .as_ref()
        .map(|ni| Query::new(ni, ranges.as_deref()));
    // (curve, segment, parameter, point) of every insertion, found in chunks of curves (on
    // several threads on large inputs), concatenated in order
    let (curves_ref, ids_ref, occurs_ref) = (&*curves, &ids, &occurs);
    let mut splits: Vec<(u32, u32, f64, Point)> =
        crate::parallel::map_even_chunks(curves.len(), PARALLEL_MIN_CURVES, |range| {
            let mut splits = Vec::new();
            for ci in range {
                let (c, cid) = (&curves_ref[ci], &ids_ref[ci]);
                let old_seg = n_old > 0 && ci < n_old;
                let idx = match (&new_query, old_seg) {
                    (Some(nq), true) => nq,
                    _ => &all_query,
                };
                for si in 0..c.len() - 1 {
                    let (a, b) = (c[si], c[si + 1]);
                    let (ia, ib) = (cid[si], cid[si + 1]);
                    let lo = [a[0].min(b[0]) - tol, a[1].min(b[1]) - tol];
                    let hi = [a[0].max(b[0]) + tol, a[1].max(b[1]) + tol];
                    let l = Line::new(a, b);
                    let ab = sub(b, a);
                    let ab2 = dot(ab, ab);
                    idx.for_each_in_box(ia, ib, lo, hi, |j, p| {
                        // cheap rejection first: farther than tol from the segment's line
                        // (with a margin for rounding; the exact test follows)
                        let c = crate::geom::cross(ab, sub(p, a));
                        if c * c > 4.0 * tol2 * ab2 {
                            return;
                        }
                        if j == ia || j == ib || !occurs_ref[j as usize] || p == a || p == b {
                            return;
                        }
                        if l.distance_2(&p) < tol2 {
                            let d = sub(b, a);
                            let t = dot(sub(p, a), d) / dot(d, d);
                            if t > 0.0 && t < 1.0 {
                                splits.push((ci as u32, si as u32, t, p));
                            }
                        }
                    });
                }
            }
            splits
        })
        .concat();
    if !splits.is_empty() {
        splits.sort_by(|a, b| {
            (a.0, a.1)
                .cmp(&(b.0, b.1))
                .then(a.2.total_cmp(&b.2))
                .then(point_key(a.3).cmp(&point_key(b.3)))
        });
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

/// The box queries of a snap: a point index, with the [`CellRange`] of every point's
/// box `[p - tol, p + tol]` when it is a grid (the ranges of the grid of all points; a
/// grid made [`PointGrid::with_cells_of`] it shares them).
enum Query<'a> {
    Cells(&'a PointGrid, &'a [CellRange]),
    Index(&'a PointIndex),
}

impl<'a> Query<'a> {
    fn new(index: &'a PointIndex, ranges: Option<&'a [CellRange]>) -> Query<'a> {
        match (index, ranges) {
            (PointIndex::Grid(g), Some(r)) => Query::Cells(g, r),
            _ => Query::Index(index),
        }
    }

    /// `f(id, point)` for every point in the closed box `[lo, hi]`, which must be the box
    /// of points `a` and `b` grown by `tol` (`a == b` for a point's own box).
    #[inline]
    fn for_each_in_box(&self, a: u32, b: u32, lo: Point, hi: Point, f: impl FnMut(u32, Point)) {
        match self {
            Query::Cells(g, r) => {
                let r = if a == b {
                    r[a as usize]
                } else {
                    r[a as usize].union(r[b as usize])
                };
                g.for_each_in_cells(r, lo, hi, f)
            }
            Query::Index(i) => i.for_each_in_box(lo, hi, f),
        }
    }
}

/// [`snap_curves`], except for the curves that snapping would collapse to a point (all
/// their samples within `2 tol` of each other: a stroke below 1e-9 of the diagonal, such
/// as a tiny closed loop far from the rest): those are kept as they are, after the others,
/// so that the shape still contains them.
pub fn snap_except_tiny(curves: &mut Vec<Polyline>, tol: f64) {
    let tiny: Vec<bool> = curves
        .iter()
        .map(|c| {
            crate::geom::bbox(std::iter::once(c)).is_some_and(|(lo, hi)| {
                let d = crate::geom::dist(lo, hi);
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
