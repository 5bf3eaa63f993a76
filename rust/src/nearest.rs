//! Exact distance from a point to the nearest of many segments: a uniform grid of
//! segment ids, searched ring by ring around the query point.
//!
//! The empty-ball test asks for the clearance of a few thousand candidate centres among
//! the 100k+ constraint segments of a large arrangement. An R-tree's bulk load of those
//! segments (rstar: a selection per level and axis, recomputing each segment's box in every
//! comparison) cost 1.4 G instructions on `Art_freeform_DR_05_norm_full`, 28 % of the
//! whole shape, for 712 queries; this grid is built in one counting pass and one filling
//! pass.
//!
//! The answer is the minimum of rstar's own [`Line::distance_2`] over the segments, the
//! value `RTree::nearest_neighbor` followed by `distance_2` returns (the nearest segment is
//! unique up to ties of that value), so swapping one for the other changes no bit.

use rstar::primitives::{GeomWithData, Line};
use rstar::{Envelope, PointDistance, RTree, RTreeObject, AABB};

use crate::geom::Point;

/// Grid entries (segment-cell incidences) allowed per segment before the R-tree is used
/// instead (long segments over many small cells).
const MAX_ENTRIES_PER_SEGMENT: usize = 16;

/// Nearest-segment distance queries over a fixed set of segments.
pub(crate) enum SegmentDistance {
    Grid(SegmentGrid, Vec<Line<Point>>),
    Tree(RTree<Line<Point>>),
}

impl SegmentDistance {
    /// The index of `segs`.
    pub(crate) fn new(segs: Vec<[Point; 2]>) -> SegmentDistance {
        let lines: Vec<Line<Point>> = segs.into_iter().map(|[a, b]| Line::new(a, b)).collect();
        match SegmentGrid::new(&lines) {
            Some(g) => SegmentDistance::Grid(g, lines),
            None => SegmentDistance::Tree(RTree::bulk_load(lines)),
        }
    }

    /// Distance from `p` to the nearest segment (infinite when there is none).
    pub(crate) fn distance(&self, p: Point) -> f64 {
        match self {
            SegmentDistance::Grid(g, lines) => g.nearest_distance_2(lines, p).sqrt(),
            SegmentDistance::Tree(t) => t
                .nearest_neighbor(&p)
                .map(|l| l.distance_2(&p).sqrt())
                .unwrap_or(f64::INFINITY),
        }
    }
}

/// Segments bucketed by the grid cells their bounding boxes meet (compressed rows:
/// the ids of cell `c` are `ids[start[c]..start[c + 1]]`).
pub(crate) struct SegmentGrid {
    origin: Point,
    cell: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    ids: Vec<u32>,
}

impl SegmentGrid {
    /// The grid of `lines` (their indices), about one cell per four segments; `None` when
    /// the segments are too long for the cells or too many.
    fn new(lines: &[Line<Point>]) -> Option<SegmentGrid> {
        let n = lines.len();
        if n == 0 || n >= u32::MAX as usize / 2 {
            return None;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for l in lines {
            for p in [l.from, l.to] {
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
        if !(w.is_finite() && h.is_finite()) {
            return None;
        }
        let target = (n / 4).max(1) as f64;
        let mut cell = ((w * h) / target).sqrt();
        if cell.is_nan() || cell <= 0.0 {
            // collinear along an axis (or a single point)
            cell = w.max(h) / target;
        }
        if !(cell > 0.0 && cell.is_finite()) {
            cell = 1.0;
        }
        // (in floating point: for a box much longer than the cells, `as usize` would
        // saturate and the `+ 1` wrap to 0)
        let dims = |cell: f64| ((w / cell).floor() + 1.0, (h / cell).floor() + 1.0);
        let (mut fx, mut fy) = dims(cell);
        while fx * fy > 2.0 * target + 16.0 {
            cell *= 1.25;
            (fx, fy) = dims(cell);
        }
        let (nx, ny) = (fx as usize, fy as usize);
        if nx == 0 || ny == 0 {
            return None;
        }
        let mut g = SegmentGrid {
            origin: lo,
            cell,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            ids: Vec::new(),
        };
        // each segment's cell range, once (x0, y0, x1, y1)
        let mut ranges: Vec<[u32; 4]> = Vec::with_capacity(n);
        let mut total = 0usize;
        for l in lines {
            let ((i0, j0), (i1, j1)) = g.cell_range(l);
            total += (i1 - i0 + 1) * (j1 - j0 + 1);
            if total > MAX_ENTRIES_PER_SEGMENT * n {
                return None;
            }
            ranges.push([i0 as u32, j0 as u32, i1 as u32, j1 as u32]);
            for j in j0..=j1 {
                let row = j * nx + 1;
                for c in &mut g.start[row + i0..=row + i1] {
                    *c += 1;
                }
            }
        }
        for c in 0..nx * ny {
            g.start[c + 1] += g.start[c];
        }
        let mut fill: Vec<u32> = g.start[..nx * ny].to_vec();
        g.ids = vec![0; total];
        for (id, r) in ranges.iter().enumerate() {
            for j in r[1] as usize..=r[3] as usize {
                let row = j * nx;
                for f in &mut fill[row + r[0] as usize..=row + r[2] as usize] {
                    g.ids[*f as usize] = id as u32;
                    *f += 1;
                }
            }
        }
        Some(g)
    }

    fn cell_of(&self, v: f64, k: usize) -> usize {
        let n = if k == 0 { self.nx } else { self.ny };
        // (`as` truncates, which is the floor of a non-negative value; NaN gives 0)
        (((v - self.origin[k]) / self.cell).max(0.0) as usize).min(n - 1)
    }

    /// The cells of the segment's bounding box.
    fn cell_range(&self, l: &Line<Point>) -> ((usize, usize), (usize, usize)) {
        let (a, b) = (l.from, l.to);
        (
            (
                self.cell_of(a[0].min(b[0]), 0),
                self.cell_of(a[1].min(b[1]), 1),
            ),
            (
                self.cell_of(a[0].max(b[0]), 0),
                self.cell_of(a[1].max(b[1]), 1),
            ),
        )
    }

    /// The smallest `Line::distance_2` from `p` over all segments.
    ///
    /// The rings of cells at Chebyshev index distance `k = 0, 1, ...` from `p`'s cell
    /// (which may lie outside the grid) are scanned in turn. Every cell beyond ring `k` is
    /// at least `k` cell sides from `p` (`p` lies in its own cell; half a side is kept as
    /// a margin for the rounding of the cell index), so the scan stops once the best
    /// squared distance is clearly below `((k - 1/2) side)^2`, or when the rings have
    /// covered the grid.
    fn nearest_distance_2(&self, lines: &[Line<Point>], p: Point) -> f64 {
        let fx = ((p[0] - self.origin[0]) / self.cell).floor();
        let fy = ((p[1] - self.origin[1]) / self.cell).floor();
        // index distances beyond the grid are clamped (far outside: one ring covers it)
        let lim = (self.nx.max(self.ny) + 2) as f64;
        let cx = fx.clamp(-lim, lim + self.nx as f64) as i64;
        let cy = fy.clamp(-lim, lim + self.ny as f64) as i64;
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let kmax = [cx, nx - 1 - cx, cy, ny - 1 - cy]
            .iter()
            .map(|v| v.abs())
            .max()
            .unwrap_or(0);
        let mut best = f64::INFINITY;
        let scan = |i: i64, j: i64, best: &mut f64| {
            if i < 0 || j < 0 || i >= nx || j >= ny {
                return;
            }
            let c = (j * nx + i) as usize;
            for &id in &self.ids[self.start[c] as usize..self.start[c + 1] as usize] {
                let d = lines[id as usize].distance_2(&p);
                if d < *best {
                    *best = d;
                }
            }
        };
        for k in 0..=kmax {
            if k == 0 {
                scan(cx, cy, &mut best);
            } else {
                // the ring's rows and columns, clipped to the grid
                let (i0, i1) = ((cx - k).max(0), (cx + k).min(nx - 1));
                for j in [cy - k, cy + k] {
                    for i in i0..=i1 {
                        scan(i, j, &mut best);
                    }
                }
                let (j0, j1) = ((cy - k + 1).max(0), (cy + k - 1).min(ny - 1));
                for i in [cx - k, cx + k] {
                    for j in j0..=j1 {
                        scan(i, j, &mut best);
                    }
                }
            }
            if k >= 1 {
                let bound = (k as f64 - 0.5) * self.cell;
                if best * (1.0 + 1e-9) < bound * bound {
                    break;
                }
            }
        }
        best
    }
}

/// Box queries over segments with data: every segment whose bounding box meets a closed
/// box, as rstar's `locate_in_envelope_intersecting` finds them (a segment may be handed
/// over more than once: for order-independent reductions such as a minimum).
pub(crate) enum SegmentBoxes<T> {
    Grid(SegmentGrid, Vec<(Line<Point>, T)>),
    Tree(RTree<GeomWithData<Line<Point>, T>>),
}

impl<T: Copy> SegmentBoxes<T> {
    pub(crate) fn new(segs: Vec<(Line<Point>, T)>) -> SegmentBoxes<T> {
        let lines: Vec<Line<Point>> = segs.iter().map(|s| s.0).collect();
        match SegmentGrid::new(&lines) {
            Some(g) => SegmentBoxes::Grid(g, segs),
            None => SegmentBoxes::Tree(RTree::bulk_load(
                segs.into_iter()
                    .map(|(l, t)| GeomWithData::new(l, t))
                    .collect(),
            )),
        }
    }

    /// Call `f(segment, data)` for the segments whose box meets `[lo, hi]`.
    pub(crate) fn for_each_meeting(
        &self,
        lo: Point,
        hi: Point,
        mut f: impl FnMut(&Line<Point>, T),
    ) {
        let env = AABB::from_corners(lo, hi);
        match self {
            SegmentBoxes::Tree(t) => {
                for s in t.locate_in_envelope_intersecting(&env) {
                    f(s.geom(), s.data);
                }
            }
            SegmentBoxes::Grid(g, segs) => {
                let (i0, j0) = (g.cell_of(lo[0], 0), g.cell_of(lo[1], 1));
                let (i1, j1) = (g.cell_of(hi[0], 0), g.cell_of(hi[1], 1));
                for j in j0..=j1 {
                    for i in i0..=i1 {
                        let c = j * g.nx + i;
                        for &id in &g.ids[g.start[c] as usize..g.start[c + 1] as usize] {
                            let (l, t) = &segs[id as usize];
                            if l.envelope().intersects(&env) {
                                f(l, *t);
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(segs: &[[Point; 2]], p: Point) -> f64 {
        segs.iter()
            .map(|&[a, b]| Line::new(a, b).distance_2(&p))
            .fold(f64::INFINITY, f64::min)
            .sqrt()
    }

    #[test]
    fn grid_answers_equal_the_brute_force_minimum_bit_for_bit() {
        let mut s = 987654321u64;
        let mut rnd = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64) / ((1u64 << 53) as f64)
        };
        let mut segs: Vec<[Point; 2]> = Vec::new();
        for _ in 0..3000 {
            let a = [rnd() * 200.0, rnd() * 100.0];
            let l = rnd() * 3.0;
            let t = rnd() * std::f64::consts::TAU;
            segs.push([a, [a[0] + l * t.cos(), a[1] + l * t.sin()]]);
        }
        // long segments, a degenerate one, an axis-aligned one, a dense cluster
        segs.push([[0.0, 0.0], [200.0, 100.0]]);
        segs.push([[50.0, 50.0], [50.0, 50.0]]);
        segs.push([[10.0, 20.0], [90.0, 20.0]]);
        for _ in 0..300 {
            let a = [120.0 + rnd() * 1e-3, 40.0 + rnd() * 1e-3];
            segs.push([a, [a[0] + 1e-4, a[1]]]);
        }
        let idx = SegmentDistance::new(segs.clone());
        assert!(matches!(idx, SegmentDistance::Grid(..)));
        for _ in 0..3000 {
            let p = [rnd() * 300.0 - 50.0, rnd() * 200.0 - 50.0];
            assert_eq!(
                idx.distance(p).to_bits(),
                brute(&segs, p).to_bits(),
                "{p:?}"
            );
        }
        for p in [[1e6, -1e6], [120.0, 40.0], [50.0, 50.0], [-1e300, 0.0]] {
            assert_eq!(
                idx.distance(p).to_bits(),
                brute(&segs, p).to_bits(),
                "{p:?}"
            );
        }
    }

    /// A box 1e38 times longer than the segments (a fuzzed input): the cell counts are
    /// computed in floating point, so the grid is either well formed or refused, and the
    /// answers stay those of the brute force.
    #[test]
    fn huge_extents_give_a_valid_grid_or_none() {
        for (w, h) in [
            (3.4e38, 0.0),
            (3.4e38, 3.4e38),
            (1.7e308, 1.0),
            (0.0, 1e300),
        ] {
            let mut segs: Vec<[Point; 2]> = (0..64)
                .map(|i| {
                    let x = i as f64;
                    [[x, 0.0], [x + 0.5, 0.25]]
                })
                .collect();
            segs.push([[0.0, 0.0], [w, h]]);
            let idx = SegmentDistance::new(segs.clone());
            if let SegmentDistance::Grid(g, _) = &idx {
                assert!(g.nx >= 1 && g.ny >= 1 && g.start.len() == g.nx * g.ny + 1);
            }
            for p in [[3.0, 1.0], [-5.0, 2.0], [1e30, 1e30], [w * 0.5, h * 0.5]] {
                assert_eq!(
                    idx.distance(p).to_bits(),
                    brute(&segs, p).to_bits(),
                    "{p:?}"
                );
            }
        }
    }

    #[test]
    fn box_queries_find_the_r_tree_segments() {
        let mut s = 4242u64;
        let mut rnd = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64) / ((1u64 << 53) as f64)
        };
        let segs: Vec<(Line<Point>, u32)> = (0..2000)
            .map(|i| {
                let a = [rnd() * 50.0, rnd() * 80.0];
                (
                    Line::new(a, [a[0] + rnd() - 0.5, a[1] + 2.0 * rnd() - 1.0]),
                    i,
                )
            })
            .collect();
        let grid = SegmentBoxes::new(segs.clone());
        assert!(matches!(grid, SegmentBoxes::Grid(..)));
        let tree = RTree::bulk_load(
            segs.iter()
                .map(|&(l, t)| GeomWithData::new(l, t))
                .collect::<Vec<_>>(),
        );
        for _ in 0..500 {
            let lo = [rnd() * 60.0 - 5.0, rnd() * 90.0 - 5.0];
            let hi = [lo[0] + rnd() * 3.0, lo[1] + rnd() * 3.0];
            let mut a: Vec<u32> = Vec::new();
            grid.for_each_meeting(lo, hi, |_, t| a.push(t));
            a.sort_unstable();
            a.dedup();
            let mut b: Vec<u32> = tree
                .locate_in_envelope_intersecting(&AABB::from_corners(lo, hi))
                .map(|s| s.data)
                .collect();
            b.sort_unstable();
            assert_eq!(a, b);
        }
    }

    #[test]
    fn degenerate_inputs() {
        assert_eq!(
            SegmentDistance::new(Vec::new()).distance([0.0, 0.0]),
            f64::INFINITY
        );
        // all on one horizontal line, all at one point
        for segs in [
            vec![[[0.0, 1.0], [5.0, 1.0]], [[7.0, 1.0], [9.0, 1.0]]],
            vec![[[2.0, 2.0], [2.0, 2.0]]; 5],
        ] {
            let idx = SegmentDistance::new(segs.clone());
            for p in [[6.0, 1.0], [3.0, -4.0], [2.0, 2.0], [100.0, 100.0]] {
                assert_eq!(idx.distance(p).to_bits(), brute(&segs, p).to_bits());
            }
        }
        // long segments over small cells: the R-tree
        let segs: Vec<[Point; 2]> = (0..200)
            .map(|i| [[0.0, i as f64], [1000.0, 1000.0 - i as f64]])
            .collect();
        let idx = SegmentDistance::new(segs.clone());
        for p in [[500.0, 3.0], [-5.0, 7.0]] {
            assert_eq!(idx.distance(p).to_bits(), brute(&segs, p).to_bits());
        }
    }
}
