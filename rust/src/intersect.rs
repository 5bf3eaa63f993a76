//! Segment R-tree (rstar) over the segments of a set of polylines, and the intersection
//! queries built on it:
//!
//! * [`SegmentIndex::all_intersections`]: every intersecting pair of segments (between
//!   different curves, and between non-adjacent segments of one curve), with the
//!   intersection point or, for collinear overlaps, the overlap's end points;
//! * [`SegmentIndex::first_hit`]: the first indexed segment met along a query segment
//!   (ray casting);
//! * [`SegmentIndex::any_hit`]: does a query segment meet any indexed segment;
//! * [`insert_intersections`]: every intersection inserted as a sample of both curves,
//!   the same `f64` point in both.
//!
//! [`SegmentGrid`] answers the two bulk queries ([`SegmentGrid::all_intersections`],
//! [`SegmentGrid::first_hit`]) exactly as the R-tree does, from a flat uniform grid
//! (several times faster; 2 threads for large inputs, with the same result); it is what
//! [`insert_intersections`] and [`crate::alpha`] use, with the R-tree as the fallback
//! for very uneven segment densities.
//!
//! Every crossing and side test uses the exact predicates of [`crate::geom`]; only the
//! coordinates of proper crossing points are constructed in plain `f64`.

use rstar::{RTree, RTreeObject, AABB};

use crate::geom::{dist2, dot, lerp, orient_sign, point_segment_dist2, sub, Point, Polyline};

/// A segment of an indexed polyline: `curves[curve][seg] -> curves[curve][seg + 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SegId {
    pub curve: usize,
    pub seg: usize,
}

/// How two closed segments meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SegmentIntersection {
    /// One common point: a proper crossing (constructed), or an end point of one segment
    /// lying on the other (that end point, exactly).
    Point(Point),
    /// Collinear overlap between these two points (both are input end points, exactly).
    Overlap(Point, Point),
}

/// An intersecting pair found by [`SegmentIndex::all_intersections`] (`a < b`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    pub a: SegId,
    pub b: SegId,
    pub what: SegmentIntersection,
}

#[derive(Debug, Clone, Copy)]
struct IndexedSeg {
    a: Point,
    b: Point,
    id: SegId,
}

impl RTreeObject for IndexedSeg {
    type Envelope = AABB<[f64; 2]>;
    fn envelope(&self) -> Self::Envelope {
        AABB::from_corners(self.a, self.b)
    }
}

/// `c` lies in the bounding box of `ab` (for a `c` known to be collinear with `ab`, this
/// means on the closed segment). Exact.
#[inline]
fn in_box(a: Point, b: Point, c: Point) -> bool {
    c[0] >= a[0].min(b[0])
        && c[0] <= a[0].max(b[0])
        && c[1] >= a[1].min(b[1])
        && c[1] <= a[1].max(b[1])
}

/// Parameter of `p` along `ab` (orthogonal projection, not clamped).
#[inline]
pub fn param_along(a: Point, b: Point, p: Point) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    if l2 == 0.0 {
        0.0
    } else {
        dot(sub(p, a), ab) / l2
    }
}

/// Intersection of the closed segments `ab` and `cd`, decided with exact predicates.
/// End points on the other segment (T-junctions, shared end points) are returned exactly;
/// collinear overlaps are returned as their two extreme points (input end points); only
/// proper crossings are constructed (rounded) points. Degenerate (zero-length) segments
/// are treated as points.
pub fn segment_intersection(a: Point, b: Point, c: Point, d: Point) -> Option<SegmentIntersection> {
    if a == b {
        return point_on_segment(a, c, d).then_some(SegmentIntersection::Point(a));
    }
    if c == d {
        return point_on_segment(c, a, b).then_some(SegmentIntersection::Point(c));
    }
    let o1 = orient_sign(a, b, c);
    let o2 = orient_sign(a, b, d);
    if o1 == o2 && o1 != 0 {
        return None;
    }
    if o1 == 0 && o2 == 0 {
        return collinear_overlap(a, b, c, d);
    }
    let o3 = orient_sign(c, d, a);
    let o4 = orient_sign(c, d, b);
    if o3 == o4 && o3 != 0 {
        return None;
    }
    if o1 == 0 {
        return in_box(a, b, c).then_some(SegmentIntersection::Point(c));
    }
    if o2 == 0 {
        return in_box(a, b, d).then_some(SegmentIntersection::Point(d));
    }
    if o3 == 0 {
        return in_box(c, d, a).then_some(SegmentIntersection::Point(a));
    }
    if o4 == 0 {
        return in_box(c, d, b).then_some(SegmentIntersection::Point(b));
    }
    // Proper crossing: o1 * o2 < 0 and o3 * o4 < 0.
    Some(SegmentIntersection::Point(crossing_point(a, b, c, d)))
}

/// `p` on the closed segment `cd` (exact).
#[inline]
fn point_on_segment(p: Point, c: Point, d: Point) -> bool {
    if c == d {
        return p == c;
    }
    orient_sign(c, d, p) == 0 && in_box(c, d, p)
}

/// Overlap of two collinear, non-degenerate segments.
fn collinear_overlap(a: Point, b: Point, c: Point, d: Point) -> Option<SegmentIntersection> {
    // Order along the dominant axis of ab (monotone along the common line).
    let axis = if (b[0] - a[0]).abs() >= (b[1] - a[1]).abs() {
        0
    } else {
        1
    };
    let key = |p: Point| (p[axis], p[1 - axis]);
    let (lo1, hi1) = if key(a) <= key(b) { (a, b) } else { (b, a) };
    let (lo2, hi2) = if key(c) <= key(d) { (c, d) } else { (d, c) };
    let start = if key(lo1) >= key(lo2) { lo1 } else { lo2 };
    let end = if key(hi1) <= key(hi2) { hi1 } else { hi2 };
    match key(start).partial_cmp(&key(end)) {
        Some(std::cmp::Ordering::Less) => Some(SegmentIntersection::Overlap(start, end)),
        Some(std::cmp::Ordering::Equal) => Some(SegmentIntersection::Point(start)),
        _ => None,
    }
}

/// The crossing point of two properly crossing segments, constructed from the end points
/// closest to it (to keep the rounding error small), clamped into both bounding boxes.
fn crossing_point(a: Point, b: Point, c: Point, d: Point) -> Point {
    let r = sub(b, a);
    let s = sub(d, c);
    let den = r[0] * s[1] - r[1] * s[0];
    let t = ((c[0] - a[0]) * s[1] - (c[1] - a[1]) * s[0]) / den;
    let u = ((c[0] - a[0]) * r[1] - (c[1] - a[1]) * r[0]) / den;
    if !(t.is_finite() && u.is_finite()) {
        // Nearly parallel segments whose (exactly decided) proper crossing has a
        // denominator rounded to zero or overflowing: the crossing is then within
        // rounding of an end point; take the end point nearest to the other segment.
        return nearest_endpoint(a, b, c, d);
    }
    let t = t.clamp(0.0, 1.0);
    let u = u.clamp(0.0, 1.0);
    // Interpolate from the nearer end of each segment, then average the two estimates.
    let p1 = if t <= 0.5 {
        lerp(a, b, t)
    } else {
        lerp(b, a, 1.0 - t)
    };
    let p2 = if u <= 0.5 {
        lerp(c, d, u)
    } else {
        lerp(d, c, 1.0 - u)
    };
    let mut p = [0.5 * (p1[0] + p2[0]), 0.5 * (p1[1] + p2[1])];
    for k in 0..2 {
        let lo = a[k].min(b[k]).max(c[k].min(d[k]));
        let hi = a[k].max(b[k]).min(c[k].max(d[k]));
        if lo <= hi {
            p[k] = p[k].clamp(lo, hi);
        }
    }
    p
}

/// Of the four end points, the one closest to the other segment (the crossing point of
/// two nearly parallel, properly crossing segments when it cannot be constructed).
fn nearest_endpoint(a: Point, b: Point, c: Point, d: Point) -> Point {
    let cands = [
        (point_segment_dist2(a, c, d), a),
        (point_segment_dist2(b, c, d), b),
        (point_segment_dist2(c, a, b), c),
        (point_segment_dist2(d, a, b), d),
    ];
    let mut best = cands[0];
    for &cand in &cands[1..] {
        if cand.0.total_cmp(&best.0).is_lt() {
            best = cand;
        }
    }
    best.1
}

/// The first-hit query's update for one indexed segment `c -> d` (id `id`): where the
/// query segment `a -> b` meets it, at parameters `t` along `a -> b` strictly inside
/// `(window[0], window[1])` and within `[window[2], window[3]]`, keep the smallest `t`
/// (ties: the smallest id) in `best`.
#[inline]
fn first_hit_update(
    a: Point,
    b: Point,
    c: Point,
    d: Point,
    id: SegId,
    window: [f64; 4],
    best: &mut Option<(f64, SegId)>,
) {
    let Some(what) = segment_intersection(a, b, c, d) else {
        return;
    };
    let [t_lo, t_hi, lo, hi] = window;
    let mut consider = |p: Point| {
        let t = param_along(a, b, p);
        if t > t_lo
            && t < t_hi
            && t >= lo
            && t <= hi
            && best.is_none_or(|(bt, bid)| t < bt || (t == bt && id < bid))
        {
            *best = Some((t, id));
        }
    };
    match what {
        SegmentIntersection::Point(p) => consider(p),
        SegmentIntersection::Overlap(p, q) => {
            consider(p);
            consider(q);
        }
    }
}

/// `x` and `y` are consecutive segments of one curve (including the last and first
/// segments of a closed curve); `closed` and `nseg` per curve.
#[inline]
fn segments_adjacent(closed: &[bool], nseg: &[usize], x: SegId, y: SegId) -> bool {
    if x.curve != y.curve {
        return false;
    }
    let (i, j) = if x.seg <= y.seg {
        (x.seg, y.seg)
    } else {
        (y.seg, x.seg)
    };
    j == i + 1 || (closed[x.curve] && i == 0 && j + 1 == nseg[x.curve])
}

/// An R-tree of the segments of a set of polylines.
pub struct SegmentIndex {
    tree: RTree<IndexedSeg>,
    /// Number of segments of each curve.
    nseg: Vec<usize>,
    /// The curve is a closed loop (first point == last point, at least 3 segments): its
    /// first and last segments are adjacent.
    closed: Vec<bool>,
    /// Mean length of the indexed segments (chunk size of long ray queries).
    mean_len: f64,
}

impl SegmentIndex {
    /// Index every segment of `curves` (zero-length segments are skipped).
    pub fn new(curves: &[Polyline]) -> Self {
        let mut segs = Vec::with_capacity(curves.iter().map(|c| c.len().saturating_sub(1)).sum());
        for (ci, c) in curves.iter().enumerate() {
            for (k, w) in c.windows(2).enumerate() {
                if w[0] != w[1] {
                    segs.push(IndexedSeg {
                        a: w[0],
                        b: w[1],
                        id: SegId { curve: ci, seg: k },
                    });
                }
            }
        }
        let mean_len = if segs.is_empty() {
            0.0
        } else {
            segs.iter()
                .map(|s| crate::geom::dist(s.a, s.b))
                .sum::<f64>()
                / segs.len() as f64
        };
        SegmentIndex {
            mean_len,
            tree: RTree::bulk_load(segs),
            nseg: curves.iter().map(|c| c.len().saturating_sub(1)).collect(),
            closed: curves.iter().map(|c| is_loop(c)).collect(),
        }
    }

    /// Number of indexed segments.
    pub fn len(&self) -> usize {
        self.tree.size()
    }

    pub fn is_empty(&self) -> bool {
        self.tree.size() == 0
    }

    /// The two segments share a vertex as consecutive segments of one curve (including
    /// the last and first segments of a closed curve).
    pub fn adjacent(&self, x: SegId, y: SegId) -> bool {
        segments_adjacent(&self.closed, &self.nseg, x, y)
    }

    /// Segments whose bounding box meets the box spanned by `lo`, `hi`:
    /// `(id, start, end)`.
    pub fn segments_in_box(
        &self,
        lo: Point,
        hi: Point,
    ) -> impl Iterator<Item = (SegId, Point, Point)> + '_ {
        self.tree
            .locate_in_envelope_intersecting(&AABB::from_corners(lo, hi))
            .map(|s| (s.id, s.a, s.b))
    }

    /// Every pair of intersecting indexed segments, once each (`a < b`), except pairs of
    /// adjacent segments of one curve. Sorted by `(a, b)`.
    pub fn all_intersections(&self) -> Vec<Crossing> {
        self.all_intersections_within(usize::MAX).expect("no limit")
    }

    /// [`SegmentIndex::all_intersections`], or `None` as soon as there are more than
    /// `max` of them (before more memory is taken).
    pub fn all_intersections_within(&self, max: usize) -> Option<Vec<Crossing>> {
        let mut out = Vec::new();
        for s in self.tree.iter() {
            for t in self.tree.locate_in_envelope_intersecting(&s.envelope()) {
                if t.id <= s.id || self.adjacent(s.id, t.id) {
                    continue;
                }
                if let Some(what) = segment_intersection(s.a, s.b, t.a, t.b) {
                    if out.len() >= max {
                        return None;
                    }
                    out.push(Crossing {
                        a: s.id,
                        b: t.id,
                        what,
                    });
                }
            }
        }
        out.sort_by_key(|x| (x.a, x.b));
        Some(out)
    }

    /// The smallest parameter `t` in the open range `(t_lo, t_hi)` at which the query
    /// segment `a -> b` (`a + t (b - a)`) meets an indexed segment whose id is not
    /// skipped by `skip`, with that segment. For a collinear overlap both ends of the
    /// overlap are candidates.
    pub fn first_hit(
        &self,
        a: Point,
        b: Point,
        t_lo: f64,
        t_hi: f64,
        mut skip: impl FnMut(SegId) -> bool,
    ) -> Option<(f64, SegId)> {
        // A long query is walked in chunks (each a few segment lengths long): the first
        // chunk holding a hit holds the first hit, and each chunk's box query returns
        // few candidates.
        let len = crate::geom::dist(a, b);
        let chunks = if self.mean_len > 0.0 && len > 4.0 * self.mean_len {
            ((len / (2.0 * self.mean_len)).ceil() as usize).min(256)
        } else {
            1
        };
        let pad = 1e-9 * len;
        for k in 0..chunks {
            let (t0, t1) = (k as f64 / chunks as f64, (k + 1) as f64 / chunks as f64);
            if t1 <= t_lo || t0 >= t_hi {
                continue;
            }
            let (p0, p1) = if chunks == 1 {
                (a, b)
            } else {
                (lerp(a, b, t0), lerp(a, b, t1))
            };
            let env = AABB::from_corners(
                [p0[0].min(p1[0]) - pad, p0[1].min(p1[1]) - pad],
                [p0[0].max(p1[0]) + pad, p0[1].max(p1[1]) + pad],
            );
            // Hits accepted in this chunk (the first and last chunks are open-ended).
            let lo = if k == 0 { f64::NEG_INFINITY } else { t0 };
            let hi = if k + 1 == chunks { f64::INFINITY } else { t1 };
            let mut best: Option<(f64, SegId)> = None;
            for s in self.tree.locate_in_envelope_intersecting(&env) {
                if skip(s.id) {
                    continue;
                }
                first_hit_update(a, b, s.a, s.b, s.id, [t_lo, t_hi, lo, hi], &mut best);
            }
            if best.is_some() {
                return best;
            }
        }
        None
    }

    /// Does the closed query segment `a -> b` meet any indexed segment not skipped by
    /// `skip`? Exact.
    pub fn any_hit(&self, a: Point, b: Point, mut skip: impl FnMut(SegId) -> bool) -> bool {
        let env = AABB::from_corners(a, b);
        self.tree
            .locate_in_envelope_intersecting(&env)
            .any(|s| !skip(s.id) && crate::geom::segments_intersect(a, b, s.a, s.b))
    }
}

/// A closed loop: first point == last point, at least 3 segments (its first and last
/// segments are adjacent).
#[inline]
fn is_loop(c: &[Point]) -> bool {
    c.len() >= 4 && c.first() == c.last()
}

/// A segment of a [`SegmentGrid`] with its bounding box and the grid cell of the box's
/// lower corner.
#[derive(Debug, Clone, Copy)]
struct GridSeg {
    a: Point,
    b: Point,
    lo: Point,
    hi: Point,
    id: SegId,
    cx: u32,
    cy: u32,
}

/// Segments per cell above which [`SegmentGrid::new`] gives up (the R-tree copes better
/// with very uneven densities): the grid is refused when the sum over cells of the squared
/// number of segments exceeds `GRID_MAX_LOAD * n + 65536` for `n` segments.
const GRID_MAX_LOAD: usize = 64;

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
        let t = (x - self.origin[0]) * self.inv_cell;
        if t > 0.0 {
            (t as usize).min(self.nx - 1)
        } else {
            0
        }
    }

    /// Grid row of ordinate `y`, clamped into the grid (monotone in `y`).
    #[inline]
    fn row(&self, y: f64) -> usize {
        let t = (y - self.origin[1]) * self.inv_cell;
        if t > 0.0 {
            (t as usize).min(self.ny - 1)
        } else {
            0
        }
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
        let len = crate::geom::dist(a, b);
        let chunks = if self.mean_len > 0.0 && len > 4.0 * self.mean_len {
            ((len / (2.0 * self.mean_len)).ceil() as usize).min(256)
        } else {
            1
        };
        let pad = 1e-9 * len;
        for k in 0..chunks {
            let (t0, t1) = (k as f64 / chunks as f64, (k + 1) as f64 / chunks as f64);
            if t1 <= t_lo || t0 >= t_hi {
                continue;
            }
            let (p0, p1) = if chunks == 1 {
                (a, b)
            } else {
                (lerp(a, b, t0), lerp(a, b, t1))
            };
            // The query box, as `AABB::from_corners` of the R-tree version builds it.
            let qa = [p0[0].min(p1[0]) - pad, p0[1].min(p1[1]) - pad];
            let qb = [p0[0].max(p1[0]) + pad, p0[1].max(p1[1]) + pad];
            let elo = [qa[0].min(qb[0]), qa[1].min(qb[1])];
            let ehi = [qa[0].max(qb[0]), qa[1].max(qb[1])];
            let lo = if k == 0 { f64::NEG_INFINITY } else { t0 };
            let hi = if k + 1 == chunks { f64::INFINITY } else { t1 };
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
    /// `(a, b)`). Uses 2 threads on large inputs; the result does not depend on it.
    pub fn all_intersections(&self) -> Vec<Crossing> {
        self.all_intersections_within(usize::MAX).expect("no limit")
    }

    /// [`SegmentGrid::all_intersections`], or `None` as soon as there are more than `max`
    /// of them (before more memory is taken).
    pub fn all_intersections_within(&self, max: usize) -> Option<Vec<Crossing>> {
        let mut out = Vec::new();
        let found = std::sync::atomic::AtomicUsize::new(0);
        let threads = worker_threads(self.segs.len(), 20_000);
        if threads < 2 || self.ny < 2 {
            if !self.intersections_in_rows(0..self.ny, &mut out, &found, max) {
                return None;
            }
        } else {
            // Split the rows so that both halves hold about as many entries.
            let half = self.entries.len() / 2;
            let mut mid = 1;
            while mid + 1 < self.ny && (self.start[mid * self.nx] as usize) < half {
                mid += 1;
            }
            let mut second = Vec::new();
            let mut complete = true;
            std::thread::scope(|sc| {
                let h = sc.spawn(|| {
                    let mut v = Vec::new();
                    let ok = self.intersections_in_rows(mid..self.ny, &mut v, &found, max);
                    (v, ok)
                });
                complete &= self.intersections_in_rows(0..mid, &mut out, &found, max);
                let (v, ok) = h.join().expect("intersection worker panicked");
                second = v;
                complete &= ok;
            });
            if !complete {
                return None;
            }
            out.append(&mut second);
        }
        out.sort_unstable_by_key(|x| (x.a, x.b));
        Some(out)
    }
}

/// Number of threads for a bulk query over `work` items: 2 when the machine has 2 or more
/// cores and `work >= min_work`, else 1. Results never depend on it.
pub(crate) fn worker_threads(work: usize, min_work: usize) -> usize {
    if work < min_work {
        return 1;
    }
    std::thread::available_parallelism()
        .map(|n| n.get().min(2))
        .unwrap_or(1)
}

/// Union-find with path halving.
struct Dsu(Vec<usize>);

impl Dsu {
    fn add(&mut self) -> usize {
        self.0.push(self.0.len());
        self.0.len() - 1
    }
    fn find(&mut self, mut x: usize) -> usize {
        while self.0[x] != x {
            self.0[x] = self.0[self.0[x]];
            x = self.0[x];
        }
        x
    }
    fn union(&mut self, x: usize, y: usize) {
        let (rx, ry) = (self.find(x), self.find(y));
        if rx != ry {
            // Keep the smaller id as root: deterministic representatives.
            let (lo, hi) = if rx < ry { (rx, ry) } else { (ry, rx) };
            self.0[hi] = lo;
        }
    }
}

/// Tolerance under which an intersection point is taken to be an existing sample (or
/// another intersection point on the same segment): `1e-12` of the sketch's scale.
fn snap_tolerance(curves: &[Polyline]) -> f64 {
    let mut scale: f64 = 0.0;
    for p in curves.iter().flatten() {
        scale = scale.max(p[0].abs()).max(p[1].abs());
    }
    scale = scale.max(crate::geom::bbox_diagonal(curves));
    1e-12 * scale.max(f64::MIN_POSITIVE)
}

/// Insert every intersection between segments of the curves (between different curves,
/// and between non-adjacent segments of one curve) as a sample of both curves.
///
/// * Both curves receive the same `f64` point, so they share a vertex.
/// * A point within `1e-12` (relative to the sketch scale) of an existing sample is not
///   inserted into that curve: the sample is reused, and the other curve receives that
///   sample's exact coordinates. Several points on one segment within that tolerance of
///   each other (e.g. many strokes through one point) become one sample.
/// * Points are inserted sorted by their parameter along each segment.
/// * Collinear overlaps insert the overlap's two end points.
///
/// The crossings come from a [`SegmentGrid`] (or the R-tree when the segments are too
/// unevenly spread for a grid); the result does not depend on which.
/// `O((n + k) log n)` for `n` segments and `k` intersections.
pub fn insert_intersections(curves: &[Polyline]) -> Vec<Polyline> {
    insert_intersections_within(curves, usize::MAX).expect("no limit")
}

/// [`insert_intersections`], or `Err(n)` when the curves cross more than `max_crossings`
/// times (`n` is the count found before stopping, `> max_crossings`): a drawing of many
/// long crossing strokes has a number of crossings quadratic in the number of strokes
/// (10,000 random 2-point strokes in a square cross about 10^7 times), each one a new
/// sample of two curves for every later stage. Stopped before the memory is taken.
pub fn insert_intersections_within(
    curves: &[Polyline],
    max_crossings: usize,
) -> std::result::Result<Vec<Polyline>, usize> {
    let crossings = match SegmentGrid::new(curves) {
        Some(grid) => grid.all_intersections_within(max_crossings),
        None => SegmentIndex::new(curves).all_intersections_within(max_crossings),
    };
    let Some(crossings) = crossings else {
        return Err(max_crossings.saturating_add(1));
    };
    if crossings.is_empty() {
        return Ok(curves.to_vec());
    }
    let tol2 = {
        let t = snap_tolerance(curves);
        t * t
    };
    let closed: Vec<bool> = curves.iter().map(|c| is_loop(c)).collect();
    // Canonical vertex index (the closing vertex of a closed curve is vertex 0).
    let canon = |curve: usize, v: usize| -> usize {
        if closed[curve] && v + 1 == curves[curve].len() {
            0
        } else {
            v
        }
    };
    // Global vertex numbering: vertex v of curve c is `offset[c] + v`.
    let mut offset = Vec::with_capacity(curves.len() + 1);
    offset.push(0usize);
    for c in curves {
        offset.push(offset.last().copied().unwrap_or(0) + c.len());
    }
    const NONE: usize = usize::MAX;

    let mut dsu = Dsu(Vec::new());
    // Event nodes: intersection points (and the coordinates of vertex nodes).
    let mut ev_point: Vec<Point> = Vec::new();
    // Vertex nodes, by global vertex number (NONE: no node).
    let mut vertex_node: Vec<usize> = vec![NONE; offset[curves.len()]];
    // Interior entries: (segment, parameter, node).
    let mut interior: Vec<(SegId, f64, usize)> = Vec::new();

    let mut add_event = |p: Point,
                         sides: [SegId; 2],
                         dsu: &mut Dsu,
                         ev_point: &mut Vec<Point>,
                         interior: &mut Vec<(SegId, f64, usize)>| {
        let node = dsu.add();
        ev_point.push(p);
        debug_assert_eq!(ev_point.len(), dsu.0.len());
        for s in sides {
            let c = &curves[s.curve];
            let (a, b) = (c[s.seg], c[s.seg + 1]);
            let da = dist2(p, a);
            let db = dist2(p, b);
            let snapped = if da <= tol2 && da <= db {
                Some(s.seg)
            } else if db <= tol2 {
                Some(s.seg + 1)
            } else {
                None
            };
            match snapped {
                Some(v) => {
                    let v = canon(s.curve, v);
                    let slot = &mut vertex_node[offset[s.curve] + v];
                    if *slot == NONE {
                        *slot = dsu.add();
                        ev_point.push(curves[s.curve][v]);
                    }
                    dsu.union(node, *slot);
                }
                None => interior.push((s, param_along(a, b, p), node)),
            }
        }
    };

    for cr in &crossings {
        match cr.what {
            SegmentIntersection::Point(p) => {
                add_event(p, [cr.a, cr.b], &mut dsu, &mut ev_point, &mut interior)
            }
            SegmentIntersection::Overlap(p, q) => {
                add_event(p, [cr.a, cr.b], &mut dsu, &mut ev_point, &mut interior);
                add_event(q, [cr.a, cr.b], &mut dsu, &mut ev_point, &mut interior);
            }
        }
    }

    // Merge nearby points on one segment.
    interior.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)));
    for w in interior.windows(2) {
        if w[0].0 == w[1].0 && dist2(ev_point[w[0].2], ev_point[w[1].2]) <= tol2 {
            dsu.union(w[0].2, w[1].2);
        }
    }

    // Representative coordinates: the smallest existing vertex (in (curve, vertex) order)
    // of the cluster, else the first intersection point computed.
    let n_nodes = dsu.0.len();
    let mut rep: Vec<Option<Point>> = vec![None; n_nodes];
    // The vertices with a node, in (curve, vertex) order.
    let mut vertices: Vec<(usize, usize, usize)> = Vec::new();
    for (c, w) in offset.windows(2).enumerate() {
        for v in 0..w[1] - w[0] {
            let n = vertex_node[w[0] + v];
            if n != NONE {
                vertices.push((c, v, n));
            }
        }
    }
    for &(c, v, n) in &vertices {
        let r = dsu.find(n);
        if rep[r].is_none() {
            rep[r] = Some(curves[c][v]);
        }
    }
    for n in 0..n_nodes {
        let r = dsu.find(n);
        if rep[r].is_none() {
            rep[r] = Some(ev_point[r]);
        }
    }

    let mut out: Vec<Polyline> = curves.to_vec();
    // Vertices of one cluster all get the representative's coordinates.
    for &(c, v, n) in &vertices {
        let p = rep[dsu.find(n)].expect("cluster representative");
        out[c][v] = p;
        if closed[c] && v == 0 {
            let last = out[c].len() - 1;
            out[c][last] = p;
        }
    }

    // Insertions per segment: unique clusters, sorted by parameter.
    let mut per_seg: Vec<(SegId, usize)> = Vec::with_capacity(interior.len());
    for &(s, _, node) in &interior {
        let r = dsu.find(node);
        // A cluster already represented by an end vertex of this segment adds nothing.
        let at_end = [canon(s.curve, s.seg), canon(s.curve, s.seg + 1)]
            .iter()
            .any(|&v| {
                let vn = vertex_node[offset[s.curve] + v];
                vn != NONE && dsu.find(vn) == r
            });
        if !at_end {
            per_seg.push((s, r));
        }
    }
    per_seg.sort_unstable();
    per_seg.dedup();
    let mut by_curve: Vec<Vec<(usize, Vec<Point>)>> = vec![Vec::new(); curves.len()];
    let mut list: Vec<(f64, usize)> = Vec::new();
    for group in per_seg.chunk_by(|x, y| x.0 == y.0) {
        let s = group[0].0;
        let (a, b) = (out[s.curve][s.seg], out[s.curve][s.seg + 1]);
        list.clear();
        list.extend(
            group
                .iter()
                .map(|&(_, r)| (param_along(a, b, rep[r].expect("representative")), r)),
        );
        list.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let pts: Vec<Point> = list
            .iter()
            .map(|x| rep[x.1].expect("representative"))
            .collect();
        by_curve[s.curve].push((s.seg, pts));
    }
    for (c, segs) in by_curve.into_iter().enumerate() {
        if segs.is_empty() {
            continue;
        }
        // `segs` is sorted by segment (per_seg is sorted by SegId).
        let old = std::mem::take(&mut out[c]);
        let mut poly =
            Vec::with_capacity(old.len() + segs.iter().map(|x| x.1.len()).sum::<usize>());
        let mut next = segs.into_iter().peekable();
        for (k, p) in old.iter().enumerate() {
            poly.push(*p);
            while let Some((seg, _)) = next.peek() {
                if *seg != k {
                    break;
                }
                let (_, pts) = next.next().expect("peeked");
                poly.extend(pts);
            }
        }
        poly.dedup();
        out[c] = poly;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tiny deterministic PRNG (xorshift64*).
    struct Rng(u64);
    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }
        fn f(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn nearly_parallel_crossing_is_finite() {
        // Found by fuzzing: the exact predicates see a proper crossing, but the
        // denominator of the constructed point rounds to zero (a NaN sample before).
        let (a, b) = (
            [2.4390243902439046e-05, 0.00012195121951219523],
            [0.09092904656319288, 0.45464523281596436],
        );
        let (c, d) = ([0.0, 0.0], [0.09090909090909101, 0.45454545454545503]);
        for (p, q, r, s) in [(a, b, c, d), (c, d, a, b), (b, a, d, c)] {
            let x = crossing_point(p, q, r, s);
            assert!(x[0].is_finite() && x[1].is_finite(), "{x:?}");
            assert!(point_segment_dist2(x, p, q) < 1e-20 || point_segment_dist2(x, r, s) < 1e-20);
        }
        // Exactly parallel input (zero denominator) cannot reach it through
        // segment_intersection, but the construction itself stays finite.
        let x = crossing_point([0., 0.], [1., 1.], [0., 1e-300], [1., 1. + 1e-300]);
        assert!(x[0].is_finite() && x[1].is_finite());
    }

    #[test]
    fn segment_intersection_cases() {
        use SegmentIntersection::*;
        assert_eq!(
            segment_intersection([0., 0.], [2., 2.], [0., 2.], [2., 0.]),
            Some(Point([1., 1.]))
        );
        // T-junction: the end point is returned exactly
        assert_eq!(
            segment_intersection([0., 0.], [2., 0.], [0.3, 0.], [1., 1.]),
            Some(Point([0.3, 0.]))
        );
        // shared end point
        assert_eq!(
            segment_intersection([0., 0.], [1., 1.], [1., 1.], [2., 0.]),
            Some(Point([1., 1.]))
        );
        // collinear overlap
        assert_eq!(
            segment_intersection([0., 0.], [2., 0.], [3., 0.], [1., 0.]),
            Some(Overlap([1., 0.], [2., 0.]))
        );
        // collinear touching at one point
        assert_eq!(
            segment_intersection([0., 0.], [1., 1.], [1., 1.], [2., 2.]),
            Some(Point([1., 1.]))
        );
        // collinear disjoint, parallel, apart
        assert_eq!(
            segment_intersection([0., 0.], [1., 0.], [2., 0.], [3., 0.]),
            None
        );
        assert_eq!(
            segment_intersection([0., 0.], [1., 0.], [0., 1.], [1., 1.]),
            None
        );
        assert_eq!(
            segment_intersection([0., 0.], [1., 0.], [2., -1.], [2., 1.]),
            None
        );
        // vertical overlap
        assert_eq!(
            segment_intersection([0., 0.], [0., 2.], [0., 1.], [0., 5.]),
            Some(Overlap([0., 1.], [0., 2.]))
        );
    }

    fn brute_force(curves: &[Polyline]) -> Vec<(SegId, SegId)> {
        let index = SegmentIndex::new(curves);
        let mut segs = Vec::new();
        for (ci, c) in curves.iter().enumerate() {
            for k in 0..c.len() - 1 {
                segs.push((SegId { curve: ci, seg: k }, c[k], c[k + 1]));
            }
        }
        let mut out = Vec::new();
        for i in 0..segs.len() {
            for j in i + 1..segs.len() {
                let (x, y) = (segs[i], segs[j]);
                if index.adjacent(x.0, y.0) {
                    continue;
                }
                if crate::geom::segments_intersect(x.1, x.2, y.1, y.2) {
                    out.push((x.0, y.0));
                }
            }
        }
        out
    }

    fn random_curves(rng: &mut Rng, n: usize, len: usize) -> Vec<Polyline> {
        (0..n)
            .map(|_| {
                let mut p = [rng.f() * 10.0, rng.f() * 10.0];
                let mut c = vec![p];
                for _ in 0..len {
                    // Snap some coordinates to a coarse grid to create degeneracies.
                    let mut q = [p[0] + rng.f() * 2.0 - 1.0, p[1] + rng.f() * 2.0 - 1.0];
                    if rng.f() < 0.3 {
                        q = [(q[0] * 2.0).round() / 2.0, (q[1] * 2.0).round() / 2.0];
                    }
                    if q != p {
                        c.push(q);
                        p = q;
                    }
                }
                c
            })
            .filter(|c| c.len() >= 2)
            .collect()
    }

    #[test]
    fn rtree_matches_brute_force() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for round in 0..5 {
            let curves = random_curves(&mut rng, 20 + round * 5, 12);
            let index = SegmentIndex::new(&curves);
            let fast: Vec<(SegId, SegId)> = index
                .all_intersections()
                .iter()
                .map(|c| (c.a, c.b))
                .collect();
            let slow = brute_force(&curves);
            assert_eq!(fast, slow, "round {round}");
            assert!(!fast.is_empty());

            // first_hit and any_hit against brute force on random query segments
            for _ in 0..200 {
                let a = [rng.f() * 12.0 - 1.0, rng.f() * 12.0 - 1.0];
                let b = [rng.f() * 12.0 - 1.0, rng.f() * 12.0 - 1.0];
                let skip_curve = (rng.next_u64() % 4) as usize;
                let got = index.first_hit(a, b, 1e-7, 1.0 - 1e-7, |id| id.curve == skip_curve);
                let mut want: Option<(f64, SegId)> = None;
                let mut any = false;
                for (ci, c) in curves.iter().enumerate() {
                    for k in 0..c.len() - 1 {
                        let id = SegId { curve: ci, seg: k };
                        if ci == skip_curve {
                            continue;
                        }
                        any |= crate::geom::segments_intersect(a, b, c[k], c[k + 1]);
                        let ts: Vec<f64> = match segment_intersection(a, b, c[k], c[k + 1]) {
                            None => vec![],
                            Some(SegmentIntersection::Point(p)) => vec![param_along(a, b, p)],
                            Some(SegmentIntersection::Overlap(p, q)) => {
                                vec![param_along(a, b, p), param_along(a, b, q)]
                            }
                        };
                        for t in ts {
                            if t > 1e-7
                                && t < 1.0 - 1e-7
                                && want.is_none_or(|(wt, wid)| t < wt || (t == wt && id < wid))
                            {
                                want = Some((t, id));
                            }
                        }
                    }
                }
                assert_eq!(got, want);
                assert_eq!(index.any_hit(a, b, |id| id.curve == skip_curve), any);
            }
        }
    }

    #[test]
    fn grid_matches_rtree() {
        let mut rng = Rng(0x2545_F491_4F6C_DD1D);
        for round in 0..8 {
            let mut curves = random_curves(&mut rng, 10 + round * 10, 5 + round * 3);
            if round % 2 == 1 {
                // a closed loop and an axis-aligned, exactly collinear pair
                curves.push(vec![[1., 1.], [4., 1.], [4., 4.], [1., 1.]]);
                curves.push(vec![[0., 2.], [3., 2.], [6., 2.]]);
                curves.push(vec![[2., 2.], [5., 2.]]);
            }
            let index = SegmentIndex::new(&curves);
            let grid = SegmentGrid::new(&curves).expect("uniform enough for a grid");
            assert_eq!(grid.len(), index.len());
            assert_eq!(grid.all_intersections(), index.all_intersections());
            for _ in 0..300 {
                let a = [rng.f() * 12.0 - 1.0, rng.f() * 12.0 - 1.0];
                // short and long queries (long ones are walked in chunks)
                let r = if rng.f() < 0.5 { 1.0 } else { 12.0 };
                let b = [a[0] + (rng.f() - 0.5) * r, a[1] + (rng.f() - 0.5) * r];
                let skip = (rng.next_u64() % 5) as usize;
                assert_eq!(
                    grid.first_hit(a, b, 1e-7, 1.0 - 1e-7, |id| id.curve == skip),
                    index.first_hit(a, b, 1e-7, 1.0 - 1e-7, |id| id.curve == skip),
                );
            }
        }
        // Large inputs use 2 threads: the same crossings.
        let mut curves = Vec::new();
        for i in 0..120 {
            let y = i as f64 * 0.5 + 0.25;
            curves.push((0..101).map(|k| [k as f64 * 0.6, y]).collect::<Polyline>());
            curves.push(
                (0..101)
                    .map(|k| [y, k as f64 * 0.6 + 0.1])
                    .collect::<Polyline>(),
            );
        }
        let grid = SegmentGrid::new(&curves).unwrap();
        assert_eq!(
            grid.all_intersections(),
            SegmentIndex::new(&curves).all_intersections()
        );
        // Very uneven density: no grid (the R-tree is used).
        let mut uneven: Vec<Polyline> = (0..4000)
            .map(|k| {
                let x = (k % 63) as f64 * 1e-3;
                let y = (k / 63) as f64 * 1e-3;
                vec![[x, y], [x + 5e-4, y + 5e-4]]
            })
            .collect();
        uneven.push(vec![[0., 0.], [1e4, 1e4]]);
        assert!(SegmentGrid::new(&uneven).is_none());
        assert!(SegmentGrid::new(&[vec![[0., 0.], [f64::NAN, 1.]]]).is_none());
        let empty = SegmentGrid::new(&[vec![[1., 1.], [1., 1.]]]).unwrap();
        assert!(empty.is_empty());
        assert!(empty.all_intersections().is_empty());
        assert_eq!(
            empty.first_hit([0., 0.], [2., 2.], 0.0, 1.0, |_| false),
            None
        );
    }

    fn count(c: &Polyline, p: Point) -> usize {
        c.iter().filter(|&&q| q == p).count()
    }

    #[test]
    fn insert_crossing_x() {
        let curves = vec![vec![[0., 0.], [2., 2.]], vec![[0., 2.], [2., 0.]]];
        let out = insert_intersections(&curves);
        assert_eq!(out[0], vec![[0., 0.], [1., 1.], [2., 2.]]);
        assert_eq!(out[1], vec![[0., 2.], [1., 1.], [2., 0.]]);
    }

    #[test]
    fn insert_t_junction_reuses_sample() {
        // Curve 1 ends exactly on the interior of curve 0's segment.
        let curves = vec![
            vec![[0., 0.], [3., 0.]],
            vec![[1., 2.], [1.25, 1.], [1.5, 0.]],
        ];
        let out = insert_intersections(&curves);
        assert_eq!(out[0], vec![[0., 0.], [1.5, 0.], [3., 0.]]);
        assert_eq!(out[1], curves[1]);
        // Crossing within 1e-12 relative of a sample (not exactly at it): the sample is
        // reused and the other curve receives its exact coordinates.
        let curves = vec![
            vec![[0., 0.], [3., 0.]],
            vec![[1., 2.], [1.5, -1e-15], [1.6, -1.]],
        ];
        let out = insert_intersections(&curves);
        assert_eq!(out[0], vec![[0., 0.], [1.5, -1e-15], [3., 0.]]);
        assert_eq!(out[1], curves[1]);
    }

    #[test]
    fn insert_collinear_overlap() {
        let curves = vec![vec![[0., 0.], [4., 0.]], vec![[1., 0.], [6., 0.], [6., 1.]]];
        let out = insert_intersections(&curves);
        assert_eq!(out[0], vec![[0., 0.], [1., 0.], [4., 0.]]);
        assert_eq!(out[1], vec![[1., 0.], [4., 0.], [6., 0.], [6., 1.]]);
    }

    #[test]
    fn insert_many_strokes_through_one_point() {
        // 7 lines through a common point that is not representable exactly in all of them.
        let c = [1.0 / 3.0, 2.0 / 7.0];
        let mut curves = Vec::new();
        for k in 0..7 {
            let ang = 0.3 + k as f64 * std::f64::consts::PI / 7.0;
            let d = [ang.cos(), ang.sin()];
            curves.push(vec![
                [c[0] - d[0], c[1] - d[1]],
                [c[0] + 1.3 * d[0], c[1] + 1.3 * d[1]],
            ]);
        }
        let out = insert_intersections(&curves);
        let mid: Vec<Point> = out.iter().map(|o| o[1]).collect();
        for o in &out {
            assert!(o.len() >= 3);
        }
        // All the crossing points within 1e-12 of each other collapse into one shared point
        // (or a few, if rounding separates them more) that every stroke contains.
        for p in &mid {
            assert!(dist2(*p, c).sqrt() < 1e-14);
            let holders = out.iter().filter(|o| count(o, *p) == 1).count();
            assert!(holders >= 2);
        }
        let mut uniq = mid.clone();
        uniq.sort_by(|a, b| a.partial_cmp(b).unwrap());
        uniq.dedup();
        for p in &uniq {
            // every stroke passing within tolerance of p holds p exactly
            let holders = out.iter().filter(|o| o.contains(p)).count();
            assert_eq!(holders, 7, "point {p:?} shared by {holders} strokes");
        }
    }

    #[test]
    fn shared_vertex_identity_and_order() {
        // A zig-zag crossing a line several times: points in order, shared exactly.
        let line = vec![[0., 0.], [10., 0.]];
        let zig = vec![[0.5, 1.], [1.5, -1.], [2.5, 1.], [3.5, -1.], [4.5, 1.]];
        let out = insert_intersections(&[line, zig]);
        assert_eq!(out[0].len(), 2 + 4);
        for w in out[0].windows(2) {
            assert!(w[0][0] < w[1][0]);
        }
        for p in &out[0][1..5] {
            assert!(out[1].contains(p));
            assert_eq!(p[1], 0.0);
        }
        assert_eq!(out[1].len(), 5 + 4);
    }

    #[test]
    fn insert_is_fast_on_dense_hatching() {
        // 200 horizontal x 200 vertical lines, each sampled with 101 points: 40k samples,
        // 40k crossings, none at an existing sample.
        let mut curves = Vec::new();
        for i in 0..200 {
            let y = i as f64 + 0.5;
            curves.push(
                (0..101)
                    .map(|k| [k as f64 * 2.0 + 0.1, y])
                    .collect::<Polyline>(),
            );
            curves.push(
                (0..101)
                    .map(|k| [y, k as f64 * 2.0 + 0.25])
                    .collect::<Polyline>(),
            );
        }
        let t0 = std::time::Instant::now();
        let out = insert_intersections(&curves);
        eprintln!("hatching: {:?}", t0.elapsed());
        let added: usize = out.iter().map(|c| c.len()).sum::<usize>() - 400 * 101;
        assert_eq!(added, 2 * 200 * 200);
    }
}
