//! Small, fast spatial helpers shared by the stages: a hasher for bit-exact point keys
//! and a uniform grid of points for box queries (with an R-tree fallback for very uneven
//! densities).
//!
//! Both exist for speed only; they answer exactly what the std `HashMap` and the rstar
//! R-tree they replace answer (box queries return every point in the closed box, in an
//! unspecified order).

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use rstar::primitives::GeomWithData;
use rstar::{RTree, AABB};

use crate::geom::Point;

/// A fast, non-cryptographic hasher for integer keys (the bits of coordinates): a
/// multiply-rotate accumulator with a 64-bit avalanche finaliser, so that keys differing
/// only in their high bits (integer-valued coordinates have all-zero low mantissa bits)
/// still spread over the buckets.
#[derive(Default, Clone, Copy)]
pub struct KeyHasher(u64);

impl Hasher for KeyHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    #[inline]
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(23) ^ v).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
    #[inline]
    fn write_u32(&mut self, v: u32) {
        self.write_u64(v as u64);
    }
    #[inline]
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
    #[inline]
    fn finish(&self) -> u64 {
        let mut k = self.0;
        k ^= k >> 33;
        k = k.wrapping_mul(0xff51_afd7_ed55_8ccd);
        k ^= k >> 33;
        k = k.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        k ^ (k >> 33)
    }
}

/// `HashMap` with the fast [`KeyHasher`], for integer keys.
pub type KeyMap<K, V> = HashMap<K, V, BuildHasherDefault<KeyHasher>>;

/// `HashMap` keyed by [`point_key`] with the fast [`KeyHasher`].
pub type PointMap<V> = KeyMap<(u64, u64), V>;

/// An empty [`PointMap`] with room for `n` keys.
pub fn point_map<V>(n: usize) -> PointMap<V> {
    PointMap::with_capacity_and_hasher(n, Default::default())
}

/// Bit-exact key of a point (`-0.0` and `+0.0` give the same key).
#[inline]
pub fn point_key(p: Point) -> (u64, u64) {
    ((p[0] + 0.0).to_bits(), (p[1] + 0.0).to_bits())
}

/// The grid column (or row) of `t`, the coordinate in cell units, clamped to
/// `[0, max]`: `0` for `t <= 0` or NaN, else `floor(t)` at most `max` (an integer below
/// `u32::MAX`, as `f64`). The same value as `(t as usize).min(max as usize)` for `t > 0`,
/// without the saturating conversion of `f64` to `u64` (a dozen instructions on x86-64;
/// the grids compute four per query).
#[inline]
pub(crate) fn grid_index(t: f64, max: f64) -> usize {
    if t > 0.0 {
        // (`f64::min` would add the handling of NaN, excluded here; `t < max < 2^32`
        // converts exactly through `i64`, which needs no correction for the sign bit)
        (if t < max { t } else { max }) as i64 as usize
    } else {
        0
    }
}

/// A uniform grid over points: the points sorted by cell (row-major), so that the cells
/// of one grid row in a query range are one contiguous slice.
pub struct PointGrid {
    origin: Point,
    inv_cell: f64,
    nx: usize,
    /// `nx - 1` and `ny - 1` as `f64` (exact: fewer than `u32::MAX` cells), for
    /// [`grid_index`].
    max_ix: f64,
    max_iy: f64,
    /// Points of cell `k`: `entries[start[k]..start[k + 1]]`.
    start: Vec<u32>,
    entries: Vec<(Point, u32)>,
    /// Whether the points of every cell are sorted by x ([`PointGrid::sort_cells_by_x`]).
    sorted: bool,
    /// The sum over the cells of the squared number of points.
    load: usize,
}

/// Cells with more points than this are searched by bisection on x in
/// [`PointGrid::for_each_in_cells`] (when sorted), smaller ones scanned.
const BISECT_MIN: usize = 8;

/// Mean number of points per point above which a grid is refused (sum over cells of the
/// squared count > `GRID_MAX_LOAD * n + 65536`): the R-tree copes better then.
const GRID_MAX_LOAD: usize = 48;

impl PointGrid {
    /// Grid of `points` (id = position in the slice, or `ids[i]` when given), cell size
    /// about `cell` (enlarged so that there are at most about `2n + 64` cells); `None` when
    /// the points are too unevenly spread for that cell size, or a coordinate is not
    /// finite.
    pub fn new(points: &[(Point, u32)], cell: f64) -> Option<PointGrid> {
        let n = points.len();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (p, _) in points {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if n == 0 {
            lo = [0.0; 2];
            hi = [0.0; 2];
        }
        if !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite()) {
            return None;
        }
        let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
        let max_cells = (2 * n + 64) as f64;
        let mut cell = if cell.is_finite() && cell > 0.0 {
            cell
        } else {
            (w.max(h)).max(1.0)
        };
        // at most about max_cells cells
        let min_cell = ((w * h) / max_cells).sqrt().max(w.max(h) / max_cells);
        if cell < min_cell {
            cell = min_cell;
        }
        if cell.is_nan() || cell <= 0.0 {
            cell = 1.0;
        }
        let inv_cell = 1.0 / cell;
        let nx = ((w * inv_cell).floor() as usize).saturating_add(1).max(1);
        let ny = ((h * inv_cell).floor() as usize).saturating_add(1).max(1);
        let ncell = nx.checked_mul(ny)?;
        if ncell as f64 > 4.0 * max_cells || ncell >= u32::MAX as usize || n >= u32::MAX as usize {
            return None;
        }
        let (max_ix, max_iy) = ((nx - 1) as f64, (ny - 1) as f64);
        let cell_of = |p: Point| -> usize {
            let ix = grid_index((p[0] - lo[0]) * inv_cell, max_ix);
            let iy = grid_index((p[1] - lo[1]) * inv_cell, max_iy);
            iy * nx + ix
        };
        let mut start = vec![0u32; ncell + 1];
        let cells: Vec<u32> = points.iter().map(|(p, _)| cell_of(*p) as u32).collect();
        for &c in &cells {
            start[c as usize + 1] += 1;
        }
        let mut load = 0usize;
        for k in 0..ncell {
            let c = start[k + 1] as usize;
            load = load.saturating_add(c * c);
            start[k + 1] += start[k];
        }
        if load > GRID_MAX_LOAD.saturating_mul(n).saturating_add(65536) {
            return None;
        }
        let mut fill = start.clone();
        let mut entries = vec![([0.0; 2], 0u32); n];
        for (i, &c) in cells.iter().enumerate() {
            entries[fill[c as usize] as usize] = points[i];
            fill[c as usize] += 1;
        }
        Some(PointGrid {
            origin: lo,
            inv_cell,
            nx,
            max_ix,
            max_iy,
            start,
            entries,
            sorted: false,
            load,
        })
    }

    /// Call `f(id, point)` for every point in the closed box `[lo, hi]`.
    #[inline]
    pub fn for_each_in_box(&self, lo: Point, hi: Point, mut f: impl FnMut(u32, Point)) {
        let fx0 = (lo[0] - self.origin[0]) * self.inv_cell;
        let fy0 = (lo[1] - self.origin[1]) * self.inv_cell;
        let fx1 = (hi[0] - self.origin[0]) * self.inv_cell;
        let fy1 = (hi[1] - self.origin[1]) * self.inv_cell;
        // NaN boxes match nothing
        if !(fx1 >= 0.0 && fy1 >= 0.0 && fx0 <= fx1 && fy0 <= fy1) {
            return;
        }
        // (`max_ix + 1` is `nx` as f64)
        if fx0 > self.max_ix + 1.0 || fy0 > self.max_iy + 1.0 {
            return;
        }
        let (ix0, ix1) = (grid_index(fx0, self.max_ix), grid_index(fx1, self.max_ix));
        let (iy0, iy1) = (grid_index(fy0, self.max_iy), grid_index(fy1, self.max_iy));
        for iy in iy0..=iy1 {
            let row = iy * self.nx;
            let (a, b) = (
                self.start[row + ix0] as usize,
                self.start[row + ix1 + 1] as usize,
            );
            for &(p, id) in &self.entries[a..b] {
                if p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] {
                    f(id, p);
                }
            }
        }
    }
}

/// `f(id, point)` for the points of `entries` in the closed box `[lo, hi]`.
#[inline]
fn scan(entries: &[(Point, u32)], lo: Point, hi: Point, f: &mut impl FnMut(u32, Point)) {
    for &(p, id) in entries {
        if p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] {
            f(id, p);
        }
    }
}

/// The cells of a [`PointGrid`] that a box query scans: columns `x0..=x1` of rows
/// `y0..=y1` (see [`PointGrid::cell_range`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellRange {
    x0: u32,
    x1: u32,
    y0: u32,
    y1: u32,
}

impl CellRange {
    /// The smallest range holding both.
    #[inline]
    pub fn union(self, o: CellRange) -> CellRange {
        CellRange {
            x0: self.x0.min(o.x0),
            x1: self.x1.max(o.x1),
            y0: self.y0.min(o.y0),
            y1: self.y1.max(o.y1),
        }
    }
}

impl PointGrid {
    /// The cells that hold every point of the grid in the closed box `[lo, hi]` (the
    /// cells of `lo` and `hi`, clamped to the grid: a superset of what
    /// [`PointGrid::for_each_in_box`] scans). Cell indices are non-decreasing functions of
    /// the coordinates, so the range of a box whose corners are the minimum and maximum of
    /// several boxes' corners is the [`CellRange::union`] of their ranges: a segment's box
    /// `[min(a, b) - tol, max(a, b) + tol]` has the union of the ranges of its two ends'
    /// boxes (`fl(min(a, b) - tol) = min(fl(a - tol), fl(b - tol))`), computed once per
    /// point. A NaN coordinate gives column (or row) 0.
    #[inline]
    pub fn cell_range(&self, lo: Point, hi: Point) -> CellRange {
        let ix = |x: f64| grid_index((x - self.origin[0]) * self.inv_cell, self.max_ix) as u32;
        let iy = |y: f64| grid_index((y - self.origin[1]) * self.inv_cell, self.max_iy) as u32;
        CellRange {
            x0: ix(lo[0]),
            x1: ix(hi[0]),
            y0: iy(lo[1]),
            y1: iy(hi[1]),
        }
    }

    /// Call `f(id, point)` for every point in the closed box `[lo, hi]` that lies in the
    /// cells `r` (the same calls as [`PointGrid::for_each_in_box`] when `r` holds the
    /// box, as [`PointGrid::cell_range`] of the box does, possibly in another order).
    #[inline]
    pub fn for_each_in_cells(
        &self,
        r: CellRange,
        lo: Point,
        hi: Point,
        mut f: impl FnMut(u32, Point),
    ) {
        let (x0, x1) = (r.x0 as usize, r.x1 as usize);
        for iy in r.y0 as usize..=r.y1 as usize {
            let row = iy * self.nx;
            let (a, b) = (
                self.start[row + x0] as usize,
                self.start[row + x1 + 1] as usize,
            );
            if a >= b {
                continue;
            }
            if !self.sorted || b - a <= BISECT_MIN {
                scan(&self.entries[a..b], lo, hi, &mut f);
                continue;
            }
            // cell by cell: the points of a cell with x in [lo, hi] are consecutive
            for k in row + x0..=row + x1 {
                let cell = &self.entries[self.start[k] as usize..self.start[k + 1] as usize];
                if cell.len() <= BISECT_MIN {
                    scan(cell, lo, hi, &mut f);
                    continue;
                }
                let first = cell.partition_point(|e| e.0[0] < lo[0]);
                for &(p, id) in &cell[first..] {
                    if p[0] > hi[0] {
                        break;
                    }
                    if p[1] >= lo[1] && p[1] <= hi[1] {
                        f(id, p);
                    }
                }
            }
        }
    }

    /// The mean number of points in the cell of a point (0 for no point).
    pub fn crowding(&self) -> f64 {
        if self.entries.is_empty() {
            0.0
        } else {
            self.load as f64 / self.entries.len() as f64
        }
    }

    /// Sort the points of every cell by x (any order among equal x), for the bisection
    /// of [`PointGrid::for_each_in_cells`] in crowded cells. Only the order in which the
    /// queries report points changes.
    pub fn sort_cells_by_x(&mut self) {
        for k in 0..self.start.len() - 1 {
            let (a, b) = (self.start[k] as usize, self.start[k + 1] as usize);
            if b - a > BISECT_MIN {
                self.entries[a..b].sort_unstable_by(|p, q| p.0[0].total_cmp(&q.0[0]));
            }
        }
        self.sorted = true;
    }

    /// A grid of `points` with the cells of `self` (the same origin, cell size and
    /// number of cells; points outside `self`'s box go to its border cells, as its own
    /// queries clamp), so that the [`CellRange`]s of `self` serve its queries too.
    pub fn with_cells_of(&self, points: &[(Point, u32)]) -> PointGrid {
        let ncell = self.start.len() - 1;
        let cells: Vec<u32> = points
            .iter()
            .map(|(p, _)| {
                let r = self.cell_range(*p, *p);
                (r.y0 as usize * self.nx + r.x0 as usize) as u32
            })
            .collect();
        let mut start = vec![0u32; ncell + 1];
        for &c in &cells {
            start[c as usize + 1] += 1;
        }
        for k in 0..ncell {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut entries = vec![([0.0; 2], 0u32); points.len()];
        for (i, &c) in cells.iter().enumerate() {
            entries[fill[c as usize] as usize] = points[i];
            fill[c as usize] += 1;
        }
        let mut g = PointGrid {
            origin: self.origin,
            inv_cell: self.inv_cell,
            nx: self.nx,
            max_ix: self.max_ix,
            max_iy: self.max_iy,
            start,
            entries,
            sorted: false,
            load: 0,
        };
        if self.sorted {
            g.sort_cells_by_x();
        }
        g
    }
}

/// Box queries over points: a [`PointGrid`] when the points are spread evenly enough,
/// an R-tree otherwise.
pub enum PointIndex {
    Grid(PointGrid),
    Tree(RTree<GeomWithData<Point, u32>>),
}

impl PointIndex {
    /// Index of `points` (with their ids), grid cell size about `cell` (tried, then half,
    /// then a quarter of it, before the R-tree).
    pub fn new(points: Vec<(Point, u32)>, cell: f64) -> PointIndex {
        for f in [1.0, 0.5, 0.25] {
            if let Some(g) = PointGrid::new(&points, cell * f) {
                return PointIndex::Grid(g);
            }
        }
        PointIndex::Tree(RTree::bulk_load(
            points
                .into_iter()
                .map(|(p, i)| GeomWithData::new(p, i))
                .collect(),
        ))
    }

    /// Call `f(id, point)` for every point in the closed box `[lo, hi]`.
    #[inline]
    pub fn for_each_in_box(&self, lo: Point, hi: Point, mut f: impl FnMut(u32, Point)) {
        match self {
            PointIndex::Grid(g) => g.for_each_in_box(lo, hi, f),
            PointIndex::Tree(t) => {
                for o in t.locate_in_envelope(&AABB::from_corners(lo, hi)) {
                    f(o.data, *o.geom());
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::dist2;

    fn brute(points: &[(Point, u32)], lo: Point, hi: Point) -> Vec<u32> {
        let mut v: Vec<u32> = points
            .iter()
            .filter(|(p, _)| p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1])
            .map(|&(_, i)| i)
            .collect();
        v.sort_unstable();
        v
    }

    #[test]
    fn grid_and_tree_answer_box_queries_exactly() {
        let mut s = 12345u64;
        let mut rnd = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64) / ((1u64 << 53) as f64)
        };
        let mut pts: Vec<(Point, u32)> = (0..2000)
            .map(|i| ([rnd() * 100.0, rnd() * 50.0], i))
            .collect();
        // a dense cluster and exact duplicates
        for i in 0..300 {
            pts.push(([10.0 + rnd() * 1e-6, 10.0], 2000 + i));
        }
        pts.push(([0.0, 0.0], 9999));
        pts.push(([100.0, 50.0], 10000));
        for cell in [0.5, 2.0, 1e-9, f64::NAN] {
            let idx = PointIndex::new(pts.clone(), cell);
            for _ in 0..200 {
                let (x, y) = (rnd() * 120.0 - 10.0, rnd() * 70.0 - 10.0);
                let (w, h) = (rnd() * 10.0, rnd() * 10.0);
                let (lo, hi) = ([x, y], [x + w, y + h]);
                let mut got = Vec::new();
                idx.for_each_in_box(lo, hi, |i, _| got.push(i));
                got.sort_unstable();
                assert_eq!(got, brute(&pts, lo, hi));
            }
            let mut got = Vec::new();
            idx.for_each_in_box([0.0, 0.0], [0.0, 0.0], |i, _| got.push(i));
            assert_eq!(got, vec![9999]);
            let mut got = Vec::new();
            idx.for_each_in_box([100.0, 50.0], [200.0, 60.0], |i, _| got.push(i));
            assert_eq!(got, vec![10000]);
        }
    }

    #[test]
    fn cell_ranges_sorted_cells_and_shared_cells_answer_box_queries_exactly() {
        let mut s = 777u64;
        let mut rnd = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64) / ((1u64 << 53) as f64)
        };
        let mut pts: Vec<(Point, u32)> = (0..3000)
            .map(|i| ([rnd() * 100.0, rnd() * 50.0], i))
            .collect();
        // crowded cells (bisected once sorted), exact duplicates and equal x
        for i in 0..400 {
            pts.push(([20.0 + rnd() * 1e-3, 30.0 + rnd() * 1e-3], 3000 + i));
        }
        for i in 0..50 {
            pts.push(([40.0, 10.0 + i as f64 * 1e-4], 3400 + i));
        }
        let tol = 1e-3;
        for sorted in [false, true] {
            let Some(mut g) = PointGrid::new(&pts, 2.0) else {
                panic!("grid refused")
            };
            if sorted {
                g.sort_cells_by_x();
            }
            let near = |p: Point| g.cell_range([p[0] - tol, p[1] - tol], [p[0] + tol, p[1] + tol]);
            let sub: Vec<(Point, u32)> = pts.iter().step_by(7).copied().collect();
            let h = g.with_cells_of(&sub);
            for _ in 0..3000 {
                // a "segment" between two grid points, or a point's own box
                let a = pts[(rnd() * pts.len() as f64) as usize].0;
                let b = if rnd() < 0.3 {
                    a
                } else {
                    pts[(rnd() * pts.len() as f64) as usize].0
                };
                if dist2(a, b) > 400.0 {
                    continue;
                }
                let lo = [a[0].min(b[0]) - tol, a[1].min(b[1]) - tol];
                let hi = [a[0].max(b[0]) + tol, a[1].max(b[1]) + tol];
                let r = near(a).union(near(b));
                assert_eq!(r, g.cell_range(lo, hi));
                let mut got = Vec::new();
                g.for_each_in_cells(r, lo, hi, |i, _| got.push(i));
                got.sort_unstable();
                assert_eq!(got, brute(&pts, lo, hi));
                let mut got = Vec::new();
                h.for_each_in_cells(r, lo, hi, |i, _| got.push(i));
                got.sort_unstable();
                assert_eq!(got, brute(&sub, lo, hi));
            }
        }
    }

    #[test]
    fn grid_index_is_the_clamped_floor() {
        // the formula it replaces: `(t as usize).min(n - 1)` for t > 0, else 0
        let old = |t: f64, n: usize| if t > 0.0 { (t as usize).min(n - 1) } else { 0 };
        let ts = [
            -1e300,
            -1.0,
            -0.0,
            0.0,
            1e-300,
            0.5,
            0.999_999_999_999_999_9,
            1.0,
            2.5,
            6.999_999_999,
            7.0,
            7.5,
            8.0,
            1e9,
            4.3e9,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for n in [1usize, 2, 8, 1000, u32::MAX as usize - 1] {
            for &t in &ts {
                assert_eq!(grid_index(t, (n - 1) as f64), old(t, n), "t = {t}, n = {n}");
            }
        }
    }

    #[test]
    fn key_hasher_spreads_integer_coordinates() {
        let mut m: PointMap<u32> = point_map(0);
        for i in 0..10000u32 {
            m.insert(point_key([i as f64, (i % 7) as f64]), i);
        }
        assert_eq!(m.len(), 10000);
        assert_eq!(m[&point_key([42.0, 0.0])], 42);
        assert_eq!(m[&point_key([-0.0, 0.0])], 0);
    }
}
