//! The intersections of the strokes' segments, exactly: the pairwise test
//! (`segment`: how two segments meet, the constructed crossing point), two indexes of the
//! segments of a set of polylines and the queries built on them, and the insertion of
//! every crossing into the strokes (`insert`):
//!
//! * [`SegmentIndex`] (an R-tree, `rtree`) and [`SegmentGrid`] (a flat uniform grid,
//!   `grid`; several times faster, with the R-tree as the fallback for very uneven
//!   segment densities) answer the same two bulk queries with the same results:
//!   `all_intersections`, every intersecting pair of segments (between different curves,
//!   and between non-adjacent segments of one curve), with the intersection point or, for
//!   collinear overlaps, the overlap's end points; and `first_hit`, the first indexed
//!   segment met along a query segment (ray casting);
//! * [`insert_intersections`]: every intersection inserted as a sample of both curves,
//!   the same `f64` point in both;
//!
//! Every crossing and side test uses the exact predicates of [`crate::geom`]; only the
//! coordinates of proper crossing points are constructed in plain `f64`.

mod grid;
mod insert;
mod rtree;
mod segment;
#[cfg(test)]
mod tests;

pub use grid::SegmentGrid;
pub use insert::{insert_intersections, insert_intersections_within};
pub use rtree::SegmentIndex;
pub use segment::{param_along, query_chunks, segment_intersection, QueryChunk, QueryChunks};

use crate::geom::Point;

/// Most pieces a long first-hit query is cut into ([`query_chunks`]).
const MAX_CHUNKS: usize = 256;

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

/// The first-hit query's update for one indexed segment `c -> d` (id `id`): where the
/// query segment `a -> b` meets it, at parameters `t` along `a -> b` strictly inside
/// `(window[0], window[1])` and within `[window[2], window[3]]`, keep the smallest `t`
/// (ties: the smallest id) in `best`.
#[inline]
pub(super) fn first_hit_update(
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
pub(super) fn segments_adjacent(closed: &[bool], nseg: &[usize], x: SegId, y: SegId) -> bool {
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

/// A closed loop: first point == last point, at least 3 segments (its first and last
/// segments are adjacent).
#[inline]
pub(super) fn is_loop(c: &[Point]) -> bool {
    c.len() >= 4 && c.first() == c.last()
}
