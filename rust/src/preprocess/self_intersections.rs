//! Step 4 of [`super::preprocess`]: the split of each curve at its self-intersections
//! (`split_self_intersections.m`), with monotone chains to find the first crossing.

use crate::geom::{cross, norm, orient_sign, sub, Point, Polyline};
use rstar::primitives::{GeomWithData, Rectangle};
use rstar::{RTree, AABB};

use super::*;

/// The self-intersection rule of step 3 for edges `ab` and `cd` (non-adjacent): not
/// parallel (see [`PARALLEL_SIN`]) and the closed segments share a point (exact).
pub(super) fn self_edges_intersect(a: Point, b: Point, c: Point, d: Point) -> bool {
    let u = sub(b, a);
    let v = sub(d, c);
    if cross(u, v).abs() < PARALLEL_SIN * norm(u) * norm(v) {
        return false;
    }
    let o1 = orient_sign(a, b, c);
    let o2 = orient_sign(a, b, d);
    if o1 == o2 && o1 != 0 {
        return false;
    }
    let o3 = orient_sign(c, d, a);
    let o4 = orient_sign(c, d, b);
    if o3 == o4 && o3 != 0 {
        return false;
    }
    // Not collinear (excluded by the parallel test), so the segments meet.
    true
}

/// The segments of one polyline grouped into maximal runs that are strictly monotone
/// along one axis. Non-adjacent segments of one run cannot meet (their ranges along the
/// run's axis are disjoint), so self-intersection candidates of a segment are only in
/// other runs whose bounding box meets its run's box (found once per run with an R-tree
/// of run boxes), by a binary search inside each such run. A segment whose box misses the
/// intersection of its run's box with every such run's box (most of them) has no
/// candidate at all: it is marked as not `suspect` and skipped without any search.
pub(super) struct MonotoneChains {
    /// `(first segment, last segment, axis, increasing)`.
    pub(super) runs: Vec<(usize, usize, usize, bool)>,
    /// Bounding box `(min, max)` of each run.
    pub(super) boxes: Vec<(Point, Point)>,
    pub(super) run_of: Vec<usize>,
    /// Runs (other than itself) whose box meets the run's box and that hold a segment
    /// after the run's second segment: `nbrs[nbr_start[k]..nbr_start[k + 1]]`.
    pub(super) nbr_start: Vec<usize>,
    pub(super) nbrs: Vec<usize>,
    /// The segment's box meets the box of a neighbour run of its run.
    pub(super) suspect: Vec<bool>,
}

/// The segments `first..end` of the monotone run `(lo, hi, axis, inc)` of `c` whose range
/// along `axis` meets `[qlo, qhi]`.
#[inline]
pub(super) fn run_range(
    c: &[Point],
    (lo, hi, axis, inc): (usize, usize, usize, bool),
    qlo: f64,
    qhi: f64,
) -> (usize, usize) {
    let verts = &c[lo..=hi + 1];
    let m = verts.len();
    if inc {
        (
            lo + verts[1..].partition_point(|p| p[axis] < qlo),
            lo + verts[..m - 1].partition_point(|p| p[axis] <= qhi),
        )
    } else {
        (
            lo + verts[1..].partition_point(|p| p[axis] > qhi),
            lo + verts[..m - 1].partition_point(|p| p[axis] >= qlo),
        )
    }
}

#[inline]
pub(super) fn boxes_meet(a: (Point, Point), b: (Point, Point)) -> bool {
    a.0[0] <= b.1[0] && a.0[1] <= b.1[1] && a.1[0] >= b.0[0] && a.1[1] >= b.0[1]
}

impl MonotoneChains {
    fn new(c: &[Point]) -> Self {
        let nseg = c.len() - 1;
        let sign = |v: f64| {
            if v > 0.0 {
                1i8
            } else if v < 0.0 {
                -1
            } else {
                0
            }
        };
        let mut runs = Vec::new();
        let mut run_of = vec![0usize; nseg];
        let mut start = 0usize;
        // allowed direction per axis (0: axis not monotone in this run)
        let mut dir = [0i8; 2];
        for g in 0..nseg {
            let d = sub(c[g + 1], c[g]);
            let sg = [sign(d[0]), sign(d[1])];
            if g == start {
                dir = sg;
            } else {
                let nd = [
                    if dir[0] != 0 && sg[0] == dir[0] {
                        dir[0]
                    } else {
                        0
                    },
                    if dir[1] != 0 && sg[1] == dir[1] {
                        dir[1]
                    } else {
                        0
                    },
                ];
                if nd == [0, 0] {
                    let axis = if dir[0] != 0 { 0 } else { 1 };
                    runs.push((start, g - 1, axis, dir[axis] >= 0));
                    start = g;
                    dir = sg;
                } else {
                    dir = nd;
                }
            }
            run_of[g] = runs.len();
        }
        let axis = if dir[0] != 0 { 0 } else { 1 };
        runs.push((start, nseg - 1, axis, dir[axis] >= 0));
        let boxes: Vec<(Point, Point)> = runs
            .iter()
            .map(|&(lo, hi, _, _)| {
                let mut mn = c[lo];
                let mut mx = c[lo];
                // monotone along one axis only: scan the run's vertices for the box
                for p in &c[lo..=hi + 1] {
                    mn = [mn[0].min(p[0]), mn[1].min(p[1])];
                    mx = [mx[0].max(p[0]), mx[1].max(p[1])];
                }
                (mn, mx)
            })
            .collect();
        let tree = RTree::bulk_load(
            boxes
                .iter()
                .enumerate()
                .map(|(k, &(mn, mx))| GeomWithData::new(Rectangle::from_corners(mn, mx), k))
                .collect(),
        );
        let mut nbr_start = Vec::with_capacity(runs.len() + 1);
        let mut nbrs = Vec::new();
        let mut suspect = vec![false; nseg];
        nbr_start.push(0);
        for (k, &run) in runs.iter().enumerate() {
            let (lo, hi, axis, _) = run;
            let bk = boxes[k];
            let first = nbrs.len();
            for r in tree.locate_in_envelope_intersecting(&AABB::from_corners(bk.0, bk.1)) {
                let k2 = r.data;
                if k2 != k && runs[k2].1 >= lo + 2 {
                    nbrs.push(k2);
                }
            }
            nbrs[first..].sort_unstable();
            // Suspects: segments of this run whose box meets `box(k) ∩ box(k2)`.
            let other = 1 - axis;
            for &k2 in &nbrs[first..] {
                let b2 = boxes[k2];
                let ilo = [bk.0[0].max(b2.0[0]), bk.0[1].max(b2.0[1])];
                let ihi = [bk.1[0].min(b2.1[0]), bk.1[1].min(b2.1[1])];
                let (f, e) = run_range(c, run, ilo[axis], ihi[axis]);
                for g in f..e.min(hi + 1) {
                    let (u, v) = (c[g][other], c[g + 1][other]);
                    if u.min(v) <= ihi[other] && u.max(v) >= ilo[other] {
                        suspect[g] = true;
                    }
                }
            }
            nbr_start.push(nbrs.len());
        }
        MonotoneChains {
            runs,
            boxes,
            run_of,
            nbr_start,
            nbrs,
            suspect,
        }
    }

    /// Segments `g2 >= g + 2` of other runs whose extent along their run's axis overlaps
    /// the query segment `ab` (segment `g`, or a part of it), sorted. Empty for a segment
    /// that is not `suspect`.
    fn candidates(&self, c: &[Point], a: Point, b: Point, g: usize, out: &mut Vec<usize>) {
        let own = self.run_of[g];
        let sb = (
            [a[0].min(b[0]), a[1].min(b[1])],
            [a[0].max(b[0]), a[1].max(b[1])],
        );
        for &k in &self.nbrs[self.nbr_start[own]..self.nbr_start[own + 1]] {
            let run = self.runs[k];
            let (_, hi, axis, _) = run;
            if hi < g + 2 || !boxes_meet(sb, self.boxes[k]) {
                continue;
            }
            let (qlo, qhi) = (a[axis].min(b[axis]), a[axis].max(b[axis]));
            let (first, end) = run_range(c, run, qlo, qhi);
            out.extend(first.max(g + 2)..end);
        }
        out.sort_unstable();
    }
}

/// Step 3 on one curve: the chain of pieces `[a0, a1, ..., rest]` produced by repeatedly
/// splitting at the first self-intersection.
pub(super) fn split_self_chain(c: &Polyline) -> Vec<Polyline> {
    split_self_chain_with(c, c.len() > 40)
}

/// [`split_self_chain`] with candidate edges from an R-tree (`use_tree`) or all of them.
pub(super) fn split_self_chain_with(c: &Polyline, use_tree: bool) -> Vec<Polyline> {
    let n = c.len();
    if n < 4 {
        return vec![c.clone()];
    }
    // Segments are indexed globally (segment g: c[g] -> c[g + 1]); a piece is the suffix
    // starting at vertex `s` whose first point is replaced by `first`.
    let index = if use_tree {
        Some(MonotoneChains::new(c))
    } else {
        None
    };
    let last_seg = n - 2;
    let mut chain = Vec::new();
    let mut s = 0usize;
    let mut first = c[0];
    let mut cand: Vec<usize> = Vec::new();
    loop {
        let pt = |v: usize| if v == s { first } else { c[v] };
        // The first point of the current piece equals its last: first and last edges are
        // adjacent.
        let closed = first == c[n - 1];
        let mut split: Option<usize> = None;
        let mut g1 = s;
        while g1 + 2 <= last_seg {
            if let Some(ix) = &index {
                // No candidate at all (the first segment of a piece, a part of the
                // original segment, is checked anyway).
                if g1 != s && !ix.suspect[g1] {
                    g1 += 1;
                    continue;
                }
            }
            let (a, b) = (pt(g1), c[g1 + 1]);
            cand.clear();
            match &index {
                Some(ix) => ix.candidates(c, a, b, g1, &mut cand),
                None => cand.extend(g1 + 2..=last_seg),
            }
            for &g2 in cand.iter() {
                if closed && g1 == s && g2 == last_seg {
                    continue;
                }
                if self_edges_intersect(a, b, c[g2], c[g2 + 1]) {
                    split = Some(g1);
                    break;
                }
            }
            if split.is_some() {
                break;
            }
            g1 += 1;
        }
        match split {
            None => {
                let mut piece = Vec::with_capacity(n - s);
                piece.push(first);
                piece.extend_from_slice(&c[s + 1..]);
                chain.push(piece);
                return chain;
            }
            Some(g1) => {
                // a: vertices s..=g1+1, its last point pulled toward the previous one.
                let mut a = Vec::with_capacity(g1 + 2 - s);
                a.push(first);
                a.extend_from_slice(&c[s + 1..=g1 + 1]);
                let m = a.len();
                let (p, q) = (a[m - 2], a[m - 1]);
                a[m - 1] = [
                    q[0] + (p[0] - q[0]) * SPLIT_PULL_BACK,
                    q[1] + (p[1] - q[1]) * SPLIT_PULL_BACK,
                ];
                chain.push(a);
                // b: vertices g1+1.., its first point pulled toward the next one.
                let (p, q) = (c[g1 + 1], c[g1 + 2]);
                first = [
                    p[0] + (q[0] - p[0]) * SPLIT_PULL_BACK,
                    p[1] + (q[1] - p[1]) * SPLIT_PULL_BACK,
                ];
                s = g1 + 1;
            }
        }
    }
}

/// Step 3: split every curve at its self-intersections (`split_self_intersections.m`),
/// in the original's output order: every curve's first piece in place, then the second
/// pieces (in curve order), then the third, ...
pub fn split_self_intersections(curves: &[Polyline]) -> Vec<Polyline> {
    interleave(curves.iter().map(split_self_chain).collect())
}
