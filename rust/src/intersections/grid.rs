//! [`SegmentGrid`]: a flat uniform grid of segments, answering the bulk queries of
//! [`super::SegmentIndex`] exactly as the R-tree does.

use crate::geom::{Point, Polyline};
use crate::parallel::{chunk_bounds, map_chunks, worker_threads};

use super::*;

/// A segment of a [`SegmentGrid`] with its bounding box and the grid cell of the box's
/// lower corner.
#[derive(Debug, Clone, Copy)]
pub(super) struct GridSeg {
    pub(super) a: Point,
    pub(super) b: Point,
    pub(super) lo: Point,
    pub(super) hi: Point,
    pub(super) id: SegId,
    pub(super) cx: u32,
    pub(super) cy: u32,
}

/// Segments per cell above which [`SegmentGrid::new`] gives up (the R-tree copes better
/// with very uneven densities): the grid is refused when the sum over cells of the squared
/// number of segments exceeds `GRID_MAX_LOAD * n + 65536` for `n` segments.
pub(super) const GRID_MAX_LOAD: usize = 64;

/// A uniform grid over the segments of a set of polylines: a flat, allocation-free
/// alternative to the R-tree of [`SegmentIndex`] for the two bulk queries of the
/// pipeline, with the same answers:
///
/// * [`SegmentGrid::first_hit`] returns exactly what [`SegmentIndex::first_hit`] returns
///   (the same query boxes are examined, and the candidates of a box are the segments
///   whose bounding box meets it, as in the R-tree);
/// * [`SegmentGrid::all_intersections`] returns exactly
///   [`SegmentIndex::all_intersections`] (each pair of segments with overlapping boxes is
///   examined once, in the cell that holds the lower corner of the boxes' intersection).
///
/// The cell size is twice the mean segment length (more when that would give more than
/// about `2n + 64` cells; the mean length or half of it when cells would hold too many
/// segments). Every segment is registered in each cell its bounding box
/// meets; a segment is reported once per query because only the first cell of the query
/// range that holds it reports it.
#[derive(Debug, Clone)]
pub struct SegmentGrid {
    segs: Vec<GridSeg>,
    origin: Point,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    /// `nx - 1` and `ny - 1` as `f64`, for [`crate::spatial::grid_index`].
    max_ix: f64,
    max_iy: f64,
    /// Segments of cell `iy * nx + ix` (indices into `segs`, which is sorted by the cell of
    /// the boxes' lower corners): `entries[start[k]..start[k + 1]]`.
    start: Vec<u32>,
    entries: Vec<u32>,
    nseg: Vec<usize>,
    closed: Vec<bool>,
    /// Mean length of the segments, computed as in [`SegmentIndex`] (same chunking of
    /// long ray queries).
    mean_len: f64,
}

impl SegmentGrid {
    /// Grid of every non-degenerate segment of `curves`; `None` when a uniform grid would
    /// be inefficient (very uneven density, non-finite coordinates) or too large for `u32`
    /// indices: use [`SegmentIndex`] then.
    pub fn new(curves: &[Polyline]) -> Option<Self> {
        let total: usize = curves.iter().map(|c| c.len().saturating_sub(1)).sum();
        if total >= u32::MAX as usize / 16 {
            return None;
        }
        let mut segs = Vec::with_capacity(total);
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for (ci, c) in curves.iter().enumerate() {
            for (k, w) in c.windows(2).enumerate() {
                let (a, b) = (w[0], w[1]);
                if a != b {
                    let slo = [a[0].min(b[0]), a[1].min(b[1])];
                    let shi = [a[0].max(b[0]), a[1].max(b[1])];
                    lo = [lo[0].min(slo[0]), lo[1].min(slo[1])];
                    hi = [hi[0].max(shi[0]), hi[1].max(shi[1])];
                    segs.push(GridSeg {
                        a,
                        b,
                        lo: slo,
                        hi: shi,
                        id: SegId { curve: ci, seg: k },
                        cx: 0,
                        cy: 0,
                    });
                }
            }
        }
        let nseg = curves.iter().map(|c| c.len().saturating_sub(1)).collect();
        let closed = curves.iter().map(|c| is_loop(c)).collect();
        if segs.is_empty() {
            return Some(SegmentGrid {
                segs,
                origin: [0.0, 0.0],
                inv_cell: 1.0,
                nx: 1,
                ny: 1,
                max_ix: 0.0,
                max_iy: 0.0,
                start: vec![0, 0],
                entries: Vec::new(),
                nseg,
                closed,
                mean_len: 0.0,
            });
        }
        // Same summation as `SegmentIndex::new`.
        let mean_len = segs
            .iter()
            .map(|s| crate::geom::dist(s.a, s.b))
            .sum::<f64>()
            / segs.len() as f64;
        let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
        if !(w.is_finite() && h.is_finite() && mean_len.is_finite()) {
            return None;
        }
        let mut grid = SegmentGrid {
            segs,
            origin: lo,
            inv_cell: 1.0,
            nx: 1,
            ny: 1,
            max_ix: 0.0,
            max_iy: 0.0,
            start: Vec::new(),
            entries: Vec::new(),
            nseg,
            closed,
            mean_len,
        };
        // Cells of twice the mean segment length; smaller ones if that packs too many
        // segments together.
        for (factor, cells_per_seg) in [(2.0, 2.0), (1.0, 4.0), (0.5, 8.0)] {
            if grid.layout(factor * mean_len, w, h, cells_per_seg) {
                grid.fill();
                return Some(grid);
            }
        }
        None
    }

    /// Choose the cell size (about `cell`, at most about `cells_per_seg * n + 64` cells)
    /// and count the entries of every cell into `start`; `false` if the grid would hold
    /// too many entries or pack too many segments in a cell (see [`GRID_MAX_LOAD`]).
    fn layout(&mut self, cell: f64, w: f64, h: f64, cells_per_seg: f64) -> bool {
        let n = self.segs.len();
        let max_cells = cells_per_seg * n as f64 + 64.0;
        let cells = |c: f64| ((w / c).floor() + 1.0) * ((h / c).floor() + 1.0);
        let mut cell = cell;
        if cell.is_nan() || cell <= 0.0 || cells(cell) > max_cells {
            cell = (w * h / max_cells).sqrt().max(w.max(h) / max_cells);
        }
        if !(cell > 0.0 && cell.is_finite()) {
            return false;
        }
        while cells(cell) > max_cells {
            cell *= 1.25;
        }
        let nx = (w / cell).floor() as usize + 1;
        let ny = (h / cell).floor() as usize + 1;
        self.inv_cell = 1.0 / cell;
        self.nx = nx;
        self.ny = ny;
        self.max_ix = (nx - 1) as f64;
        self.max_iy = (ny - 1) as f64;
        self.start.clear();
        self.start.resize(nx * ny + 1, 0);
        let mut n_entries = 0usize;
        for k in 0..n {
            let s = self.segs[k];
            let (x0, x1) = (self.col(s.lo[0]), self.col(s.hi[0]));
            let (y0, y1) = (self.row(s.lo[1]), self.row(s.hi[1]));
            self.segs[k].cx = x0 as u32;
            self.segs[k].cy = y0 as u32;
            n_entries += (x1 - x0 + 1) * (y1 - y0 + 1);
            if n_entries > 16 * n + 4096 {
                return false;
            }
            for y in y0..=y1 {
                for x in x0..=x1 {
                    self.start[y * nx + x + 1] += 1;
                }
            }
        }
        let mut load = 0usize;
        for k in 0..nx * ny {
            let c = self.start[k + 1] as usize;
            load += c * c;
            self.start[k + 1] += self.start[k];
        }
        load <= GRID_MAX_LOAD * n + 65536
    }

    /// Sort the segments by cell and fill the cells counted by [`SegmentGrid::layout`].
    fn fill(&mut self) {
        let nx = self.nx;
        let ncell = nx * self.ny;
        // Store the segments in the row-major order of the cell of their box's lower
        // corner (a stable counting sort), so that segments near each other in the plane
        // are near each other in memory.
        let mut first = vec![0u32; ncell + 1];
        for s in &self.segs {
            first[s.cy as usize * nx + s.cx as usize + 1] += 1;
        }
        for k in 0..ncell {
            first[k + 1] += first[k];
        }
        let mut perm = vec![0u32; self.segs.len()];
        for (k, s) in self.segs.iter().enumerate() {
            let f = &mut first[s.cy as usize * nx + s.cx as usize];
            perm[*f as usize] = k as u32;
            *f += 1;
        }
        self.segs = perm.iter().map(|&k| self.segs[k as usize]).collect();
        let mut fill: Vec<u32> = self.start[..ncell].to_vec();
        self.entries = vec![0; self.start[nx * self.ny] as usize];
        for (k, s) in self.segs.iter().enumerate() {
            let (x0, x1) = (s.cx as usize, self.col(s.hi[0]));
            let (y0, y1) = (s.cy as usize, self.row(s.hi[1]));
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let f = &mut fill[y * nx + x];
                    self.entries[*f as usize] = k as u32;
                    *f += 1;
                }
            }
        }
    }

    /// Grid column of abscissa `x`, clamped into the grid (monotone in `x`).
    #[inline]
    fn col(&self, x: f64) -> usize {
        crate::spatial::grid_index((x - self.origin[0]) * self.inv_cell, self.max_ix)
    }

    /// Grid row of ordinate `y`, clamped into the grid (monotone in `y`).
    #[inline]
    fn row(&self, y: f64) -> usize {
        crate::spatial::grid_index((y - self.origin[1]) * self.inv_cell, self.max_iy)
    }

    #[inline]
    fn cell(&self, x: usize, y: usize) -> &[u32] {
        let k = y * self.nx + x;
        &self.entries[self.start[k] as usize..self.start[k + 1] as usize]
    }

    /// Number of indexed segments.
    pub fn len(&self) -> usize {
        self.segs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.segs.is_empty()
    }

    /// See [`SegmentIndex::adjacent`].
    pub fn adjacent(&self, x: SegId, y: SegId) -> bool {
        segments_adjacent(&self.closed, &self.nseg, x, y)
    }

    /// Call `f(id, a, b)` for every segment `a b` whose bounding box meets the closed box
    /// `[lo, hi]` (the segments `RTree::locate_in_envelope_intersecting` returns), once
    /// each, until `f` returns `false`. Returns `false` if it was stopped.
    pub fn for_each_in_box(
        &self,
        lo: Point,
        hi: Point,
        mut f: impl FnMut(SegId, Point, Point) -> bool,
    ) -> bool {
        if self.segs.is_empty() || !(lo[0] <= hi[0] && lo[1] <= hi[1]) {
            return true;
        }
        let (x0, x1) = (self.col(lo[0]), self.col(hi[0]));
        let (y0, y1) = (self.row(lo[1]), self.row(hi[1]));
        for y in y0..=y1 {
            for x in x0..=x1 {
                for &e in self.cell(x, y) {
                    let s = &self.segs[e as usize];
                    // Reported by the first cell of the query range that holds it.
                    if (s.cx as usize).max(x0) != x || (s.cy as usize).max(y0) != y {
                        continue;
                    }
                    if s.lo[0] > hi[0] || s.lo[1] > hi[1] || s.hi[0] < lo[0] || s.hi[1] < lo[1] {
                        continue;
                    }
                    if !f(s.id, s.a, s.b) {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// Exactly [`SegmentIndex::first_hit`] on the same curves.
    pub fn first_hit(
        &self,
        a: Point,
        b: Point,
        t_lo: f64,
        t_hi: f64,
        mut skip: impl FnMut(SegId) -> bool,
    ) -> Option<(f64, SegId)> {
        if self.segs.is_empty() {
            return None;
        }
        let chunks = query_chunks(a, b, 2.0 * self.mean_len, MAX_CHUNKS, t_lo, t_hi);
        let pad = 1e-9 * chunks.query_len();
        for chunk in chunks {
            // The query box, as `AABB::from_corners` of the R-tree version builds it.
            let (qa, qb) = chunk.padded_box(pad);
            let elo = [qa[0].min(qb[0]), qa[1].min(qb[1])];
            let ehi = [qa[0].max(qb[0]), qa[1].max(qb[1])];
            let [lo, hi] = chunk.accept;
            let mut best: Option<(f64, SegId)> = None;
            self.for_each_in_box(elo, ehi, |id, sa, sb| {
                if !skip(id) {
                    first_hit_update(a, b, sa, sb, id, [t_lo, t_hi, lo, hi], &mut best);
                }
                true
            });
            if best.is_some() {
                return best;
            }
        }
        None
    }

    /// The intersecting pairs whose box-intersection corner lies in rows `rows`.
    /// Stops (returns `false`) once `found`, shared by the threads, exceeds `max`.
    fn intersections_in_rows(
        &self,
        rows: std::ops::Range<usize>,
        out: &mut Vec<Crossing>,
        found: &std::sync::atomic::AtomicUsize,
        max: usize,
    ) -> bool {
        use std::sync::atomic::Ordering::Relaxed;
        for y in rows {
            if found.load(Relaxed) > max {
                return false;
            }
            for x in 0..self.nx {
                let cell = self.cell(x, y);
                for (i, &ei) in cell.iter().enumerate() {
                    let s = &self.segs[ei as usize];
                    for &ej in &cell[i + 1..] {
                        let t = &self.segs[ej as usize];
                        if s.lo[0] > t.hi[0]
                            || s.lo[1] > t.hi[1]
                            || s.hi[0] < t.lo[0]
                            || s.hi[1] < t.lo[1]
                        {
                            continue;
                        }
                        // Examined once: in the cell of the lower corner of the boxes'
                        // intersection.
                        if s.cx.max(t.cx) as usize != x || s.cy.max(t.cy) as usize != y {
                            continue;
                        }
                        let (s, t) = if s.id < t.id { (s, t) } else { (t, s) };
                        if self.adjacent(s.id, t.id) {
                            continue;
                        }
                        if let Some(what) = segment_intersection(s.a, s.b, t.a, t.b) {
                            if found.fetch_add(1, Relaxed) >= max {
                                return false;
                            }
                            out.push(Crossing {
                                a: s.id,
                                b: t.id,
                                what,
                            });
                        }
                    }
                }
            }
        }
        true
    }

    /// Exactly [`SegmentIndex::all_intersections`] on the same curves (sorted by
    /// `(a, b)`). Uses several threads on large inputs ([`worker_threads`]), each on a
    /// band of rows holding about as many entries; the result does not depend on it.
    pub fn all_intersections(&self) -> Vec<Crossing> {
        self.all_intersections_within(usize::MAX).expect("no limit")
    }

    /// [`SegmentGrid::all_intersections`], or `None` as soon as there are more than `max`
    /// of them (before more memory is taken).
    pub fn all_intersections_within(&self, max: usize) -> Option<Vec<Crossing>> {
        let mut out = Vec::new();
        let found = std::sync::atomic::AtomicUsize::new(0);
        let threads = worker_threads(self.segs.len(), 20_000).min(self.ny);
        if threads < 2 {
            if !self.intersections_in_rows(0..self.ny, &mut out, &found, max) {
                return None;
            }
        } else {
            let bounds = chunk_bounds(self.ny, threads, |row| self.start[row * self.nx] as usize);
            for (mut part, complete) in map_chunks(&bounds, |rows| {
                let mut v = Vec::new();
                let ok = self.intersections_in_rows(rows, &mut v, &found, max);
                (v, ok)
            }) {
                if !complete {
                    return None;
                }
                out.append(&mut part);
            }
        }
        out.sort_unstable_by_key(|x| (x.a, x.b));
        Some(out)
    }
}
