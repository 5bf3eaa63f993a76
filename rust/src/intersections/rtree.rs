//! [`SegmentIndex`]: an R-tree (rstar) of the segments of a set of polylines.

use rstar::{RTree, RTreeObject, AABB};

use crate::geom::{Point, Polyline};

use super::*;

#[derive(Debug, Clone, Copy)]
pub(super) struct IndexedSeg {
    pub(super) a: Point,
    pub(super) b: Point,
    pub(super) id: SegId,
}

impl RTreeObject for IndexedSeg {
    type Envelope = AABB<[f64; 2]>;
    fn envelope(&self) -> Self::Envelope {
        AABB::from_corners(self.a, self.b)
    }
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
        // A long query is walked in chunks (each two segment lengths long): the first
        // chunk holding a hit holds the first hit, and each chunk's box query returns
        // few candidates.
        let chunks = query_chunks(a, b, 2.0 * self.mean_len, MAX_CHUNKS, t_lo, t_hi);
        let pad = 1e-9 * chunks.query_len();
        for chunk in chunks {
            let (qa, qb) = chunk.padded_box(pad);
            let env = AABB::from_corners(qa, qb);
            let [lo, hi] = chunk.accept;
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
}
