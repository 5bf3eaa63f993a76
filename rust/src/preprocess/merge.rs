//! Step 1 of [`super::preprocess`]: merging curves that share end points
//! (`mergeCurvesSharingEndpoints.m`).

use crate::geom::{dist, Point, Polyline};

use super::*;

/// Grid hash of curve end points for the merge step.
pub(super) struct EndpointGrid {
    pub(super) cell: f64,
    pub(super) map: crate::spatial::KeyMap<(i64, i64), Vec<usize>>,
}

impl EndpointGrid {
    fn key(&self, p: Point) -> (i64, i64) {
        // `as` saturates: huge coordinates only make cells collide.
        (
            (p[0] / self.cell).floor() as i64,
            (p[1] / self.cell).floor() as i64,
        )
    }
    fn insert(&mut self, p: Point, id: usize) {
        let k = self.key(p);
        self.map.entry(k).or_default().push(id);
    }
    fn remove(&mut self, p: Point, id: usize) {
        let k = self.key(p);
        if let Some(v) = self.map.get_mut(&k) {
            if let Some(pos) = v.iter().position(|&x| x == id) {
                v.swap_remove(pos);
            }
        }
    }
    /// Ids with an end point in the cells around `p`.
    fn near(&self, p: Point, out: &mut Vec<usize>) {
        let (kx, ky) = self.key(p);
        for dx in -1..=1i64 {
            for dy in -1..=1i64 {
                if let Some(v) = self
                    .map
                    .get(&(kx.saturating_add(dx), ky.saturating_add(dy)))
                {
                    out.extend_from_slice(v);
                }
            }
        }
    }
}

/// Step 1: merge curves sharing end points, exactly in the order of the original
/// (`mergeCurvesSharingEndpoints.m`: repeatedly merge the lexicographically first pair
/// `i < j` whose end points are closer than `tol`), in `O(n)` hash look-ups per merge.
pub fn merge_curves(curves: Vec<Polyline>, tol: f64) -> Vec<Polyline> {
    merge_curves_with(curves, tol, false, true)
}

/// [`merge_curves`]; with `skip_loops`, closed loops (first point == last point, at least
/// 4 points) take no part in it: the first pair `i < j` of curves that are not loops.
/// Without `at_junctions`, no two curves are merged at a junction: a point where three or
/// more end points meet (within `tol`), such as the centre of strokes drawn as spokes.
/// There is no continuation to choose there, and merging an arbitrary pair (the
/// original's rule) makes a sharp V that the sharp-angle split then cuts, leaving cut ends
/// pulled back around the junction and a fan of gap segments between them.
pub(super) fn merge_curves_with(
    curves: Vec<Polyline>,
    tol: f64,
    skip_loops: bool,
    at_junctions: bool,
) -> Vec<Polyline> {
    if tol <= 0.0 || tol.is_nan() || curves.len() < 2 {
        return curves;
    }
    let n = curves.len();
    let mut curves: Vec<Option<Polyline>> = curves.into_iter().map(Some).collect();
    let mut grid = EndpointGrid {
        cell: tol,
        map: Default::default(),
    };
    for (i, c) in curves.iter().enumerate() {
        let c = c.as_ref().expect("alive");
        grid.insert(c[0], i);
        grid.insert(*c.last().expect("non-empty"), i);
    }
    let ends = |c: &Polyline| (c[0], *c.last().expect("non-empty"));
    // junction[i]: curve i's start / end lies at a junction. Merges only consume end
    // points (never at a junction), so the flags travel with the end points.
    let mut junction = vec![[false; 2]; n];
    if !at_junctions {
        let mut near = Vec::new();
        for (i, c) in curves.iter().enumerate() {
            let (c0, c1) = ends(c.as_ref().expect("alive"));
            for (e, p) in [c0, c1].into_iter().enumerate() {
                near.clear();
                grid.near(p, &mut near);
                near.sort_unstable();
                near.dedup();
                let count: usize = near
                    .iter()
                    .map(|&k| {
                        let (k0, k1) = ends(curves[k].as_ref().expect("alive"));
                        usize::from(dist(k0, p) < tol) + usize::from(dist(k1, p) < tol)
                    })
                    .sum();
                junction[i][e] = count >= 3;
            }
        }
    }
    let junction = std::cell::RefCell::new(junction);
    let eligible = |c: &Polyline| !(skip_loops && is_closed(c));
    // Joints (end x of i, end y of j) that may be merged: close, and not at a junction.
    let joints = |i: usize, ci: &Polyline, j: usize, cj: &Polyline| {
        let (a0, a1) = ends(ci);
        let (b0, b1) = ends(cj);
        let jn = junction.borrow();
        let ok = |x: usize, y: usize| !(jn[i][x] || jn[j][y]);
        [
            dist(a0, b0) < tol && ok(0, 0),
            dist(a0, b1) < tol && ok(0, 1),
            dist(a1, b0) < tol && ok(1, 0),
            dist(a1, b1) < tol && ok(1, 1),
        ]
    };
    let matches =
        |i: usize, ci: &Polyline, j: usize, cj: &Polyline| joints(i, ci, j, cj).iter().any(|&b| b);
    let mut cand = Vec::new();
    // Smallest alive j satisfying `pred(j)` among the curves with an end point near an
    // end point of curve i.
    let mut find = |curves: &Vec<Option<Polyline>>,
                    grid: &EndpointGrid,
                    i: usize,
                    greater: bool|
     -> Option<usize> {
        let ci = curves[i].as_ref()?;
        if !eligible(ci) {
            return None;
        }
        cand.clear();
        let (a0, a1) = ends(ci);
        grid.near(a0, &mut cand);
        grid.near(a1, &mut cand);
        let mut best: Option<usize> = None;
        for &j in cand.iter() {
            if j == i || (greater && j < i) || (!greater && j > i) {
                continue;
            }
            if best.is_some_and(|b| b <= j) {
                continue;
            }
            if let Some(cj) = curves[j].as_ref() {
                if eligible(cj) && matches(i, ci, j, cj) {
                    best = Some(j);
                }
            }
        }
        best
    };
    let merge =
        |curves: &mut Vec<Option<Polyline>>, grid: &mut EndpointGrid, i: usize, j: usize| {
            let mut ci = curves[i].take().expect("alive");
            let mut cj = curves[j].take().expect("alive");
            let (a0, a1) = ends(&ci);
            let (b0, b1) = ends(&cj);
            let [d00, _, d10, d11] = joints(i, &ci, j, &cj);
            grid.remove(a0, i);
            grid.remove(a1, i);
            grid.remove(b0, j);
            grid.remove(b1, j);
            // One joint, in this order of preference: end of i to start of j, end of i
            // to end of j, start of i to start of j, start of i to end of j. When two
            // hold (the merge closes a cycle) the other one becomes the loop's seam.
            let (flip_i, flip_j) = if d10 {
                (false, false)
            } else if d11 {
                (false, true)
            } else if d00 {
                (true, false)
            } else {
                (true, true)
            };
            if flip_i {
                ci.reverse();
            }
            if flip_j {
                cj.reverse();
            }
            {
                let mut jn = junction.borrow_mut();
                let (fi, fj) = (jn[i], jn[j]);
                let start = if flip_i { fi[1] } else { fi[0] };
                let end = if flip_j { fj[0] } else { fj[1] };
                jn[i] = [start, end];
            }
            ci.extend_from_slice(&cj[1..]);
            if ci.len() >= 4 && dist(ci[0], *ci.last().expect("non-empty")) < tol {
                // The merge closed a cycle: make it an exact loop.
                let n = ci.len();
                ci[n - 1] = ci[0];
            }
            let (c0, c1) = ends(&ci);
            grid.insert(c0, i);
            grid.insert(c1, i);
            curves[i] = Some(ci);
        };
    let mut i = 0;
    while i < n {
        if curves[i].is_none() {
            i += 1;
            continue;
        }
        let Some(j) = find(&curves, &grid, i, true) else {
            i += 1;
            continue;
        };
        merge(&mut curves, &mut grid, i, j);
        // Only curve i changed: a pair (i' < i, i) may now be the first one.
        while let Some(ip) = find(&curves, &grid, i, false) {
            merge(&mut curves, &mut grid, ip, i);
            i = ip;
        }
        // Re-examine i (its end points changed) before moving on.
    }
    curves.into_iter().flatten().collect()
}
