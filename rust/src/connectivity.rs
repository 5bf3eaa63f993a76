//! The original code's alpha-connectivity test ([`Connectivity::Original`]), reimplemented
//! from its description: which gap-segment candidates count as already connected to a
//! stroke endpoint.
//!
//! The paper (Sec. 4.1) drops a candidate `q` of endpoint `p` when the sketch connects
//! them inside the ball `B(p, alpha)`, by any path ([`Connectivity::Paper`], in
//! [`crate::gaps`]). The original code tests a narrower thing, on its own numbering of
//! the samples:
//!
//! * its curves are the preprocessed curves with every *proper* crossing of two different
//!   curves inserted into both (a crossing at a parameter within 1e-10 of a segment's end,
//!   on either curve, is ignored; so is a collinear overlap), after each curve's samples
//!   at the position given by the crossing's fractional index on the curve before
//!   insertion (`segment + t`), in the order of that index;
//! * endpoint `p` (sample 0 or the last one of curve `i`) and a sample `q` (index `k` of
//!   curve `j`) closer than 1e-5 units are never joined;
//! * `i == j`: connected iff every sample of `i` between `p` and `q` lies within alpha of
//!   `p` (distance `<= alpha`);
//! * `i != j`: the crossings of `i` are scanned in order of their index on `i`; the first
//!   one with curve `j` that is closer than alpha to `p`, `X`, decides alone: connected
//!   iff every sample of `i` between `p` and `X` and every sample of `j` between `q` and
//!   `X'` lies within alpha of `p`, where `X'` is the first crossing listed on `j` within
//!   1e-5 units of `X` (normally `X` itself). Without such a crossing: not connected. A
//!   path through a third curve never counts.
//! * The stretch "between `p` and `X`" is taken from the crossing's index *before*
//!   insertion, applied to the curve *after* insertion: the sample range runs from
//!   `ceil(segment + t)` or up to `floor(segment + t)` of the inserted curve, so it is
//!   shifted towards the curve's start by the number of crossings inserted earlier on the
//!   curve ([`OriginalConnectivity::stale_indices`]). This is how the original behaves,
//!   and it is kept: the option exists to reproduce the original's shapes.
//!
//! The candidates themselves are still the vertices of our own curves (with our own,
//! robust, intersection insertion); each is found in the original's numbering by its
//! position (within the snapping tolerance), and it is dropped only when every one of its
//! occurrences there (a crossing lies on two curves) is connected to `p`, as the original
//! adds the segment to `q` if any of its `(curve, index)` pairs is not connected. A vertex
//! that has no counterpart in the original's numbering (a vertex that snapping added) and
//! an endpoint without one fall back to the paper's test.

use crate::geom::{dist2, Point, Polyline};
use crate::intersections::{SegmentGrid, SegmentIndex, SegmentIntersection};
use crate::spatial::KeyMap;

/// Crossings closer than this to a segment's end (in the parameter along it, on either
/// curve) are ignored by the original.
const END_PARAM: f64 = 1e-10;

/// The original's squared distance (units^2) under which two points are one: a candidate
/// this close to the endpoint is never joined, and a crossing's counterpart on the other
/// curve is found within it.
const SAME_POINT2: f64 = 1e-10;

/// A crossing of a curve with another, in the original's numbering.
#[derive(Debug, Clone, Copy)]
struct Crossing {
    /// The other curve.
    partner: u32,
    p: Point,
    /// Fractional index on this curve before insertion (`segment + t`, `0 < t < 1`).
    index_before: f64,
    /// Index of the inserted point on this curve after insertion.
    index_after: u32,
}

/// The original's curves (with its crossings inserted) and the lookup of our vertices in
/// them.
pub(crate) struct OriginalConnectivity {
    /// The curves with the crossings inserted.
    curves: Vec<Vec<Point>>,
    /// Per curve, its crossings in order of `index_before`.
    crossings: Vec<Vec<Crossing>>,
    /// Occurrences `(curve, index)` of the points of `curves`, by grid cell of side `tol`.
    cells: KeyMap<(i64, i64), Vec<(u32, u32)>>,
    /// Two points closer than this (sketch units) are the same sample.
    tol: f64,
    /// Use the indices before insertion on the curves after insertion (the original).
    pub stale_indices: bool,
}

/// One endpoint as the original sees it: curve, index of `p`, and, per partner curve, the
/// crossing that decides (its index on both curves), or `None` when the original finds no
/// counterpart on the partner.
pub(crate) struct EndpointTest<'a> {
    conn: &'a OriginalConnectivity,
    curve: u32,
    index: u32,
    p: Point,
    alpha2: f64,
    deciding: Vec<(u32, Option<(f64, f64)>)>,
}

impl OriginalConnectivity {
    /// From the curves before the intersection insertion (`before`); `tol` (sketch units)
    /// is the distance within which one of our vertices is a sample of the original's.
    pub fn new(before: &[Polyline], tol: f64) -> Self {
        let crossings = match SegmentGrid::new(before) {
            Some(grid) => grid.all_intersections(),
            None => SegmentIndex::new(before).all_intersections(),
        };
        let mut per_curve: Vec<Vec<Crossing>> = vec![Vec::new(); before.len()];
        let param = |c: usize, seg: usize, p: Point| -> f64 {
            let (a, b) = (before[c][seg], before[c][seg + 1]);
            (dist2(p, a) / dist2(b, a)).sqrt()
        };
        for cr in &crossings {
            let SegmentIntersection::Point(p) = cr.what else {
                continue; // an overlap: the original has no rule for it (it crashes)
            };
            if cr.a.curve == cr.b.curve {
                continue;
            }
            let (ta, tb) = (
                param(cr.a.curve, cr.a.seg, p),
                param(cr.b.curve, cr.b.seg, p),
            );
            let interior = |t: f64| (END_PARAM..=1.0 - END_PARAM).contains(&t);
            if !(interior(ta) && interior(tb)) {
                continue;
            }
            for (s, other, t) in [(cr.a, cr.b.curve, ta), (cr.b, cr.a.curve, tb)] {
                per_curve[s.curve].push(Crossing {
                    partner: other as u32,
                    p,
                    index_before: s.seg as f64 + t,
                    index_after: 0,
                });
            }
        }
        let mut curves = Vec::with_capacity(before.len());
        for (c, list) in before.iter().zip(per_curve.iter_mut()) {
            list.sort_by(|x, y| {
                x.index_before
                    .total_cmp(&y.index_before)
                    .then(x.partner.cmp(&y.partner))
            });
            let mut out = Vec::with_capacity(c.len() + list.len());
            let mut next = 0;
            for (k, p) in c.iter().enumerate() {
                out.push(*p);
                while next < list.len() && list[next].index_before.floor() as usize == k {
                    list[next].index_after = out.len() as u32;
                    out.push(list[next].p);
                    next += 1;
                }
            }
            curves.push(out);
        }
        let tol = if tol.is_finite() && tol > 0.0 {
            tol
        } else {
            f64::MIN_POSITIVE
        };
        let mut cells: KeyMap<(i64, i64), Vec<(u32, u32)>> = KeyMap::default();
        for (c, pts) in curves.iter().enumerate() {
            for (k, p) in pts.iter().enumerate() {
                cells
                    .entry(cell_of(*p, tol))
                    .or_default()
                    .push((c as u32, k as u32));
            }
        }
        OriginalConnectivity {
            curves,
            crossings: per_curve,
            cells,
            tol,
            stale_indices: true,
        }
    }

    /// The occurrences `(curve, index)` of the samples within the tolerance of `q`.
    fn occurrences(&self, q: Point, out: &mut Vec<(u32, u32)>) {
        out.clear();
        let (cx, cy) = cell_of(q, self.tol);
        let tol2 = self.tol * self.tol;
        for dx in -1..=1 {
            for dy in -1..=1 {
                if let Some(v) = self.cells.get(&(cx + dx, cy + dy)) {
                    for &(c, k) in v {
                        if dist2(self.curves[c as usize][k as usize], q) <= tol2 {
                            out.push((c, k));
                        }
                    }
                }
            }
        }
        out.sort_unstable();
    }

    /// The test for the endpoint at `p` of our curve `curve` (`at_start`: its first
    /// sample), or `None` when the original has no curve end there.
    pub fn endpoint(
        &self,
        p: Point,
        curve: usize,
        at_start: bool,
        alpha: f64,
        scratch: &mut Vec<(u32, u32)>,
    ) -> Option<EndpointTest<'_>> {
        self.occurrences(p, scratch);
        let is_end = |&(c, k): &(u32, u32), start: bool| {
            let n = self.curves[c as usize].len() as u32;
            n >= 2 && if start { k == 0 } else { k + 1 == n }
        };
        let own = scratch
            .iter()
            .find(|o| o.0 as usize == curve && is_end(o, at_start));
        let any = || scratch.iter().find(|o| is_end(o, true) || is_end(o, false));
        let &(c, k) = own.or_else(any)?;
        let p = self.curves[c as usize][k as usize];
        let alpha2 = alpha * alpha;
        let mut deciding: Vec<(u32, Option<(f64, f64)>)> = Vec::new();
        for x in &self.crossings[c as usize] {
            if dist2(x.p, p) >= alpha2 || deciding.iter().any(|d| d.0 == x.partner) {
                continue;
            }
            let counterpart = self.crossings[x.partner as usize]
                .iter()
                .find(|y| dist2(x.p, y.p) < SAME_POINT2);
            let index = |y: &Crossing| {
                if self.stale_indices {
                    y.index_before
                } else {
                    y.index_after as f64
                }
            };
            deciding.push((x.partner, counterpart.map(|y| (index(x), index(y)))));
        }
        Some(EndpointTest {
            conn: self,
            curve: c,
            index: k,
            p,
            alpha2,
            deciding,
        })
    }
}

fn cell_of(p: Point, tol: f64) -> (i64, i64) {
    ((p[0] / tol).floor() as i64, (p[1] / tol).floor() as i64)
}

impl EndpointTest<'_> {
    /// Every sample of `curve` between (fractional) indices `a` and `b` within alpha of
    /// the endpoint.
    fn stretch_inside(&self, curve: u32, a: f64, b: f64) -> bool {
        let pts = &self.conn.curves[curve as usize];
        let lo = a.min(b).ceil().max(0.0) as usize;
        let hi = (a.max(b).floor() as usize).min(pts.len().saturating_sub(1));
        (lo..=hi).all(|m| dist2(pts[m], self.p) <= self.alpha2)
    }

    /// Is sample `k` of curve `j` connected to the endpoint, by the original's rule?
    fn occurrence_connected(&self, j: u32, k: u32) -> bool {
        if j == self.curve {
            return self.stretch_inside(j, self.index as f64, k as f64);
        }
        match self.deciding.iter().find(|d| d.0 == j) {
            Some(&(_, Some((on_i, on_j)))) => {
                self.stretch_inside(self.curve, self.index as f64, on_i)
                    && self.stretch_inside(j, k as f64, on_j)
            }
            _ => false,
        }
    }

    /// Is the point `q` connected to the endpoint (every occurrence of it in the
    /// original's numbering connected; never joined when closer than 1e-5 units)?
    /// `None` when `q` has no occurrence there.
    pub fn connected(&self, q: Point, scratch: &mut Vec<(u32, u32)>) -> Option<bool> {
        if dist2(q, self.p) <= SAME_POINT2 {
            return Some(true);
        }
        self.conn.occurrences(q, scratch);
        if scratch.is_empty() {
            return None;
        }
        Some(
            scratch
                .iter()
                .all(|&(j, k)| self.occurrence_connected(j, k)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_support::line;

    fn test_at<'a>(
        c: &'a OriginalConnectivity,
        p: Point,
        curve: usize,
        start: bool,
        alpha: f64,
    ) -> EndpointTest<'a> {
        c.endpoint(p, curve, start, alpha, &mut Vec::new())
            .expect("an endpoint")
    }

    #[test]
    fn the_same_curve_is_connected_while_it_stays_in_the_ball() {
        // a hook: from p = (0,0) along +x, up, and back over p's ball
        let c = vec![vec![
            [0., 0.],
            [1., 0.],
            [2., 0.],
            [3., 0.],
            [3., 1.],
            [3., 2.],
            [2., 2.],
            [1., 2.],
        ]];
        let conn = OriginalConnectivity::new(&c, 1e-9);
        let t = test_at(&conn, [0., 0.], 0, true, 2.5);
        let s = &mut Vec::new();
        assert_eq!(t.connected([2., 0.], s), Some(true));
        // (1,2) is within alpha but the curve leaves the ball on the way
        assert_eq!(t.connected([1., 2.], s), Some(false));
    }

    #[test]
    fn one_crossing_connects_two_curves() {
        // a stroke ending at p = (0,0.5) crosses a horizontal stroke at (0,0)
        let c = vec![
            vec![[0., 0.5], [0., -1.0], [0., -2.0]],
            line([-2., 0.], [2., 0.], 5),
        ];
        let conn = OriginalConnectivity::new(&c, 1e-9);
        let t = test_at(&conn, [0., 0.5], 0, true, 2.0);
        let s = &mut Vec::new();
        assert_eq!(t.connected([1.2, 0.], s), Some(true));
        assert_eq!(t.connected([-1.2, 0.], s), Some(true));
        // the crossing point itself: on both curves, connected on both
        assert_eq!(t.connected([0., 0.], s), Some(true));
    }

    #[test]
    fn a_path_through_a_third_curve_does_not_count() {
        // p = (0,0.5) on curve 0, which crosses curve 1 at (0,0); curve 1 crosses curve 2
        // at (1,0); curve 2's samples near p are connected to p only through curve 1
        let c = vec![
            vec![[0., 0.5], [0., -1.0]],
            vec![[-0.5, 0.], [0.5, 0.], [1.5, 0.]],
            vec![[1., -0.5], [1., 0.5], [1., 1.0]],
        ];
        let conn = OriginalConnectivity::new(&c, 1e-9);
        let t = test_at(&conn, [0., 0.5], 0, true, 2.0);
        let s = &mut Vec::new();
        assert_eq!(t.connected([0.5, 0.], s), Some(true));
        assert_eq!(t.connected([1., 0.5], s), Some(false));
    }

    #[test]
    fn a_shared_sample_is_no_crossing() {
        // curve 1 ends exactly on a sample of curve 0 (a junction): no proper crossing,
        // so the original does not see them connected
        let c = vec![
            line([0., 0.], [4., 0.], 4),
            vec![[2., 0.], [2., 1.], [2., 2.]],
        ];
        let conn = OriginalConnectivity::new(&c, 1e-9);
        let t = test_at(&conn, [2., 2.], 1, false, 2.5);
        let s = &mut Vec::new();
        assert_eq!(t.connected([2., 1.], s), Some(true));
        assert_eq!(t.connected([3., 0.], s), Some(false));
    }

    #[test]
    fn the_first_listed_crossing_decides_alone() {
        // curve 1 (a U) crosses curve 0 twice near p; the first crossing along curve 0
        // reaches q only by leaving the ball on curve 1, the second directly
        let c = vec![
            vec![[0., 0.], [1., 0.], [2., 0.], [3., 0.]],
            vec![[0.5, 1.], [0.5, -3.], [2.5, -3.], [2.5, -0.5], [2.5, 1.]],
        ];
        let conn = OriginalConnectivity::new(&c, 1e-9);
        let t = test_at(&conn, [3., 0.], 0, false, 2.9);
        let s = &mut Vec::new();
        // q = (2.5, 1) is right after the second crossing (2.5, 0) on curve 1; the first
        // crossing listed on curve 0 is (0.5, 0), from which curve 1 runs through (0.5, -3)
        assert_eq!(t.connected([2.5, 1.], s), Some(false));
        assert_eq!(t.connected([2.5, -0.5], s), Some(false));
    }

    #[test]
    fn indices_before_insertion_shift_the_checked_stretch() {
        // p = (10,0), the last sample of curve 0; four crossings near x = 0.5 (with short
        // vertical strokes) precede the crossing with curve 5 at x = 7.5. With the indices
        // after insertion, the stretch from (7.5,0) to p lies within alpha = 2.6; with the
        // indices before insertion it starts four samples earlier, at x = 4: outside.
        let mut c = vec![line([0., 0.], [10., 0.], 10)];
        for k in 0..4 {
            let x = 0.1 + 0.2 * k as f64;
            c.push(vec![[x, -1.], [x, 1.]]);
        }
        c.push(vec![[7.5, -1.], [7.5, 0.5], [7.5, 1.5]]);
        let q = [7.5, 0.5];
        for (stale, want) in [(false, true), (true, false)] {
            let mut conn = OriginalConnectivity::new(&c, 1e-9);
            conn.stale_indices = stale;
            let t = test_at(&conn, [10., 0.], 0, false, 2.6);
            assert_eq!(t.connected(q, &mut Vec::new()), Some(want), "stale {stale}");
        }
    }

    #[test]
    fn points_closer_than_1e_5_are_never_joined_and_unknown_points_are_none() {
        let c = vec![line([0., 0.], [4., 0.], 4)];
        let conn = OriginalConnectivity::new(&c, 1e-9);
        let t = test_at(&conn, [0., 0.], 0, true, 2.5);
        let s = &mut Vec::new();
        assert_eq!(t.connected([3e-6, 0.], s), Some(true));
        assert_eq!(t.connected([0.5, 0.5], s), None);
    }
}
