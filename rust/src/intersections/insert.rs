//! [`insert_intersections`]: every stroke-stroke intersection as a sample of both curves.

use crate::geom::{dist2, Point, Polyline};

use super::*;

/// Union-find with path halving.
pub(super) struct Dsu(Vec<usize>);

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

/// Insert every intersection between segments of the curves (between different curves,
/// and between non-adjacent segments of one curve) as a sample of both curves.
///
/// * Both curves receive the same `f64` point, so they share a vertex.
/// * A point within [`crate::tolerance::intersection_tolerance`] of an existing sample is not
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
    let crossings = match SegmentGrid::new(curves) {
        Some(grid) => grid.all_intersections(),
        None => SegmentIndex::new(curves).all_intersections(),
    };
    if crossings.is_empty() {
        return curves.to_vec();
    }
    let tol2 = {
        let t = crate::tolerance::intersection_tolerance(curves);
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
    out
}
