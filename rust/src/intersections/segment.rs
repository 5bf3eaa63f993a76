//! How two segments meet: exact predicates, and the constructed crossing point.

use crate::geom::{dot, lerp, orient_sign, point_segment_dist2, sub, Point};

use super::*;

/// `c` lies in the bounding box of `ab` (for a `c` known to be collinear with `ab`, this
/// means on the closed segment). Exact.
#[inline]
pub(super) fn in_box(a: Point, b: Point, c: Point) -> bool {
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
pub(super) fn point_on_segment(p: Point, c: Point, d: Point) -> bool {
    if c == d {
        return p == c;
    }
    orient_sign(c, d, p) == 0 && in_box(c, d, p)
}

/// Overlap of two collinear, non-degenerate segments.
pub(super) fn collinear_overlap(
    a: Point,
    b: Point,
    c: Point,
    d: Point,
) -> Option<SegmentIntersection> {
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
pub(super) fn crossing_point(a: Point, b: Point, c: Point, d: Point) -> Point {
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
pub(super) fn nearest_endpoint(a: Point, b: Point, c: Point, d: Point) -> Point {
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

/// One piece of a query segment cut by [`query_chunks`]: the part from `a + t0 (b - a)` to
/// `a + t1 (b - a)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QueryChunk {
    /// The piece's ends (the query's own ends when it is not cut).
    pub p0: Point,
    pub p1: Point,
    /// The parameters along the query at which this piece accepts a hit: `[t0, t1]`, open
    /// at the query's ends (the first piece from `-inf`, the last one to `+inf`).
    pub accept: [f64; 2],
}

impl QueryChunk {
    /// The corners `(lo, hi)` of the piece's bounding box grown by `pad` on every side.
    #[inline]
    pub fn padded_box(&self, pad: f64) -> (Point, Point) {
        let (p0, p1) = (self.p0, self.p1);
        (
            [p0[0].min(p1[0]) - pad, p0[1].min(p1[1]) - pad],
            [p0[0].max(p1[0]) + pad, p0[1].max(p1[1]) + pad],
        )
    }
}

/// The pieces of a long query segment `a -> b`, in order from `a`, for walking it with one
/// small box query per piece (each returns few candidates, and the first piece holding a
/// hit holds the first hit): the first-hit queries of [`super::SegmentIndex`] and
/// [`super::SegmentGrid`], and the gap stage's test of a gap segment against the sketch.
///
/// The query is cut into `ceil(|ab| / piece_len)` equal pieces (at most `max_pieces`) when
/// it is longer than two pieces, else it is one piece (`piece_len <= 0`: never cut). Only
/// the pieces meeting the open parameter range `(t_lo, t_hi)` are returned. [`query_len`] is
/// `|ab|` (sketch units) and [`pieces`] the number of pieces before that filter.
///
/// [`query_len`]: QueryChunks::query_len
/// [`pieces`]: QueryChunks::pieces
pub fn query_chunks(
    a: Point,
    b: Point,
    piece_len: f64,
    max_pieces: usize,
    t_lo: f64,
    t_hi: f64,
) -> QueryChunks {
    let len = crate::geom::dist(a, b);
    let n = if piece_len > 0.0 && len > 2.0 * piece_len {
        ((len / piece_len).ceil() as usize).min(max_pieces)
    } else {
        1
    };
    QueryChunks {
        a,
        b,
        len,
        n,
        k: 0,
        t_range: [t_lo, t_hi],
    }
}

/// The iterator of [`query_chunks`].
#[derive(Debug, Clone)]
pub struct QueryChunks {
    a: Point,
    b: Point,
    len: f64,
    n: usize,
    k: usize,
    t_range: [f64; 2],
}

impl QueryChunks {
    /// The length of the whole query segment (sketch units).
    pub fn query_len(&self) -> f64 {
        self.len
    }

    /// The number of pieces the query is cut into (1: not cut).
    pub fn pieces(&self) -> usize {
        self.n
    }
}

impl Iterator for QueryChunks {
    type Item = QueryChunk;

    fn next(&mut self) -> Option<QueryChunk> {
        let n = self.n;
        while self.k < n {
            let k = self.k;
            self.k += 1;
            let (t0, t1) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
            if t1 <= self.t_range[0] || t0 >= self.t_range[1] {
                continue;
            }
            let (p0, p1) = if n == 1 {
                (self.a, self.b)
            } else {
                (lerp(self.a, self.b, t0), lerp(self.a, self.b, t1))
            };
            let lo = if k == 0 { f64::NEG_INFINITY } else { t0 };
            let hi = if k + 1 == n { f64::INFINITY } else { t1 };
            return Some(QueryChunk {
                p0,
                p1,
                accept: [lo, hi],
            });
        }
        None
    }
}
