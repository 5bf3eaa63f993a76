//! [`BallIndex`]: the sketch vertices within alpha of a stroke endpoint, the candidates of
//! the gap stage.
//!
//! A uniform grid of cells of side alpha (larger when that would give more than about
//! `4 n + 64` cells), whose cells' vertices are contiguous in one array, so that the box
//! of a ball is one slice per row of cells; an R-tree (rstar) when the cells would be
//! larger than alpha and hold too many vertices (very uneven densities), or the
//! coordinates are not finite. Both answer `{v : dist2(v, p) < alpha^2}` exactly, with
//! [`crate::geom::dist2`]: the grid's box of cells holds every such vertex, and rstar's
//! `locate_within_distance` returns a superset of it (its node distances never exceed a
//! vertex's distance, and its point distance is the same sum of squares).

use rstar::primitives::GeomWithData;
use rstar::RTree;

use crate::geom::{dist2, Point};

type PointObj = GeomWithData<[f64; 2], u32>;

/// Cells larger than alpha are refused when the sum over cells of the squared number of
/// vertices exceeds `MAX_LOAD * n + 65536` (a ball would scan many vertices outside it).
const MAX_LOAD: usize = 64;

/// The vertices of a sketch, for the queries "which vertices lie within alpha of `p`".
pub(super) enum BallIndex {
    Grid(PointGrid),
    Tree(RTree<PointObj>),
}

impl BallIndex {
    /// The index of `points` (ids: their positions) for balls of radius `alpha`.
    pub(super) fn new(points: &[Point], alpha: f64) -> Self {
        if let Some(grid) = PointGrid::new(points, alpha) {
            return BallIndex::Grid(grid);
        }
        BallIndex::Tree(RTree::bulk_load(
            points
                .iter()
                .enumerate()
                .map(|(i, p)| GeomWithData::new(*p, i as u32))
                .collect(),
        ))
    }

    /// Replace `out` by the ids of the vertices `v` with `dist2(v, p) < alpha2`, in
    /// increasing order (`alpha2 = alpha * alpha`, `alpha` the radius given to
    /// [`BallIndex::new`]).
    pub(super) fn ball(&self, p: Point, alpha2: f64, out: &mut Vec<u32>) {
        out.clear();
        match self {
            BallIndex::Grid(grid) => grid.ball(p, alpha2, out),
            BallIndex::Tree(tree) => out.extend(
                tree.locate_within_distance(p, alpha2)
                    .filter(|o| dist2(*o.geom(), p) < alpha2)
                    .map(|o| o.data),
            ),
        }
        // The grid gives increasing runs (one per cell): a stable sort merges them.
        out.sort();
    }
}

/// A uniform grid of points, each cell's points in increasing id order.
pub(super) struct PointGrid {
    origin: Point,
    inv_cell: f64,
    /// Half the side of the box of cells a ball query scans (sketch units).
    reach: f64,
    nx: usize,
    ny: usize,
    /// Points of cell `iy * nx + ix`: `items[start[k]..start[k + 1]]`.
    start: Vec<u32>,
    items: Vec<(Point, u32)>,
}

impl PointGrid {
    /// `None` when the R-tree is the better index (see the module's text).
    fn new(points: &[Point], alpha: f64) -> Option<Self> {
        let n = points.len();
        if n == 0 || n >= u32::MAX as usize / 2 || !(alpha.is_finite() && alpha > 0.0) {
            return None;
        }
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in points {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
        let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
        if !(w.is_finite() && h.is_finite()) {
            return None;
        }
        let max_cells = (4 * n + 64) as f64;
        let cell = alpha
            .max((w * h / max_cells).sqrt())
            .max(w.max(h) / max_cells);
        let inv_cell = 1.0 / cell;
        if !(inv_cell.is_finite() && inv_cell > 0.0) {
            return None;
        }
        let nx = ((w * inv_cell) as usize).saturating_add(1);
        let ny = ((h * inv_cell) as usize).saturating_add(1);
        if nx.saturating_mul(ny) > 4 * max_cells as usize {
            return None;
        }
        // The box of a ball: alpha, widened past the rounding of `v - p` (relative 2^-52)
        // and of `p -+ reach` (half an ulp of |p| + reach).
        let reach = alpha * (1.0 + 1e-9);
        let mut grid = PointGrid {
            origin: lo,
            inv_cell,
            reach,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            items: Vec::new(),
        };
        let cells: Vec<u32> = points.iter().map(|p| grid.cell_of(*p) as u32).collect();
        for &k in &cells {
            grid.start[k as usize + 1] += 1;
        }
        if cell > alpha {
            let load: usize = grid
                .start
                .iter()
                .map(|&c| (c as usize) * (c as usize))
                .sum();
            if load > MAX_LOAD * n + 65536 {
                return None;
            }
        }
        for k in 0..nx * ny {
            grid.start[k + 1] += grid.start[k];
        }
        let mut fill = grid.start.clone();
        grid.items = vec![([0.0, 0.0], 0); n];
        for (i, (p, &k)) in points.iter().zip(&cells).enumerate() {
            let slot = &mut fill[k as usize];
            grid.items[*slot as usize] = (*p, i as u32);
            *slot += 1;
        }
        Some(grid)
    }

    #[inline]
    fn col(&self, x: f64) -> usize {
        // `as` saturates (negative: 0); monotone in x
        (((x - self.origin[0]) * self.inv_cell) as usize).min(self.nx - 1)
    }

    #[inline]
    fn row(&self, y: f64) -> usize {
        (((y - self.origin[1]) * self.inv_cell) as usize).min(self.ny - 1)
    }

    fn cell_of(&self, p: Point) -> usize {
        self.row(p[1]) * self.nx + self.col(p[0])
    }

    /// Append the ids of the points `v` with `dist2(v, p) < alpha2`, by cell.
    fn ball(&self, p: Point, alpha2: f64, out: &mut Vec<u32>) {
        // A point of the ball has |v - p| < alpha (1 + 2^-52) on each axis, so it lies in
        // [p - r, p + r] for r = reach + |p| 1e-15, whatever the rounding of p -+ r.
        let pad = |c: f64| self.reach + 1e-15 * c.abs();
        let (rx, ry) = (pad(p[0]), pad(p[1]));
        let (x0, x1) = (self.col(p[0] - rx), self.col(p[0] + rx));
        let (y0, y1) = (self.row(p[1] - ry), self.row(p[1] + ry));
        for y in y0..=y1 {
            let (k0, k1) = (y * self.nx + x0, y * self.nx + x1);
            let row = &self.items[self.start[k0] as usize..self.start[k1 + 1] as usize];
            for &(v, id) in row {
                if dist2(v, p) < alpha2 {
                    out.push(id);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_balls_are_the_tree_balls() {
        // clustered points (one dense cluster far from the rest), points on the circles,
        // a tiny and a huge radius: the grid, where it is used, answers as the R-tree
        let mut seed = 99u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut pts: Vec<Point> = (0..3000)
            .map(|_| [1e3 + 50.0 * rnd(), -7.0 + 30.0 * rnd()])
            .collect();
        pts.extend((0..300).map(|_| [1e3 + 1e-3 * rnd(), 4e3 + 1e-3 * rnd()]));
        // exactly on the circle of radius 2 around pts[0] (and just inside, outside)
        let c = pts[0];
        for k in 0..64 {
            let t = k as f64 * std::f64::consts::TAU / 64.0;
            let r = 2.0 * [1.0 - 1e-16, 1.0, 1.0 + 1e-16][k % 3];
            pts.push([c[0] + r * t.cos(), c[1] + r * t.sin()]);
        }
        let tree: RTree<PointObj> = RTree::bulk_load(
            pts.iter()
                .enumerate()
                .map(|(i, p)| GeomWithData::new(*p, i as u32))
                .collect(),
        );
        let (mut grids, mut total) = (0, 0);
        for alpha in [1e-4, 0.5, 2.0, 7.0, 1e5, 1e300] {
            let index = BallIndex::new(&pts, alpha);
            grids += matches!(index, BallIndex::Grid(_)) as usize;
            let alpha2 = alpha * alpha;
            let mut got = Vec::new();
            for (i, &p) in pts.iter().enumerate().step_by(13) {
                index.ball(p, alpha2, &mut got);
                let mut want: Vec<u32> = tree
                    .locate_within_distance(p, alpha2)
                    .filter(|o| dist2(*o.geom(), p) < alpha2)
                    .map(|o| o.data)
                    .collect();
                want.sort_unstable();
                assert_eq!(got, want, "alpha {alpha}, point {i}");
                total += got.len();
            }
        }
        assert!(grids >= 4 && total > 10_000, "{grids} {total}");
    }

    #[test]
    fn a_grid_with_cells_too_full_is_refused() {
        // two clusters of 2,000 points, 1e6 apart, at a radius far below the spacing of
        // the cells: the R-tree
        let pts: Vec<Point> = (0..4000)
            .map(|i| {
                let f = (i % 2000) as f64 * 1e-6;
                [if i < 2000 { f } else { 1e6 + f }, f]
            })
            .collect();
        assert!(matches!(BallIndex::new(&pts, 1e-3), BallIndex::Tree(_)));
        assert!(matches!(BallIndex::new(&pts, 1e6), BallIndex::Grid(_)));
    }
}
