//! The boundary of the sketch shape, and the manifold fix (paper, section 4.2).
//!
//! The shape is the union of the interior faces plus every stroke. Its boundary is made of
//! the constraint edges that have an exterior face on their right: edges between an
//! interior and an exterior face (traversed once, the shape on the left), and *stroke*
//! edges with exterior faces on both sides (isolated strokes, traversed in both
//! directions). Gap-segment edges with exterior faces on both sides are not part of the
//! sketch and are skipped. Walking these half-edges, always turning into the exterior
//! wedge (the next boundary edge counter-clockwise from the reversed incoming edge), gives
//! closed cycles with the shape on the left. Because the edges come from a triangulation
//! with exact predicates, the cycles never cross; they can only touch themselves or each
//! other at vertices (pinch points) and run back along isolated strokes (zero-width
//! spikes). That shape is not a manifold.
//!
//! [`crate::manifold`] then makes the cycles a manifold.

use rstar::primitives::Line;
use rstar::PointDistance;
use spade::handles::{FixedDirectedEdgeHandle, FixedVertexHandle};
use spade::Triangulation;

use crate::arrangement::Arrangement;
use crate::geom::{dist, Point, Polyline};
use crate::spatial::PointIndex;
use crate::stage::Stage;
use crate::{Error, Result};

/// The boundary of the union of the interior faces and the strokes, before the manifold
/// fix.
#[derive(Debug, Clone, Default)]
pub struct BoundaryCycles {
    /// Per directed edge of the arrangement's triangulation (by index): a boundary
    /// half-edge, the shape on its left.
    pub boundary: Vec<bool>,
    /// The closed walks along the boundary half-edges (vertex handles in walk order, the
    /// first not repeated).
    pub cycles: Vec<Vec<FixedVertexHandle>>,
}

/// The boundary cycles of the union of the interior faces of `arr` and the strokes.
///
/// `exterior[f]` classifies every face id; `strokes` are the stroke polylines the
/// arrangement was built from (used to tell stroke edges from gap edges).
pub fn boundary_cycles(
    arr: &Arrangement,
    exterior: &[bool],
    strokes: &[Polyline],
) -> Result<BoundaryCycles> {
    let cdt = &arr.cdt;
    let face = |e: FixedDirectedEdgeHandle| -> u32 { arr.left_face(e) };

    let diag = crate::geom::bbox_diagonal(strokes).max(f64::MIN_POSITIVE);
    // generous: stroke vertices may have been snapped by up to 1e-9 of the diagonal
    let on_stroke_tol = crate::tolerance::on_stroke_tolerance(diag);
    let on_stroke_tol2 = on_stroke_tol.powi(2);

    // Boundary half-edges: constraint edges with an exterior face on the right and the
    // shape (an interior face, or the stroke itself) on the left. Constraint edges with
    // exterior faces on both sides are boundary (both ways) when they are stroke edges:
    // their midpoint within `on_stroke_tol` of a stroke segment (decided below).
    let n_dir = cdt.num_directed_edges();
    let mut boundary = vec![false; n_dir];
    let mut both_exterior: Vec<(FixedDirectedEdgeHandle, Point)> = Vec::new();
    for e in cdt.undirected_edges() {
        if !arr.is_segment(e.fix()) {
            continue;
        }
        let d = e.as_directed();
        let (l, r) = (face(d.fix()), face(d.rev().fix()));
        let (lx, rx) = (exterior[l as usize], exterior[r as usize]);
        match (lx, rx) {
            (false, false) => {}
            (false, true) => boundary[d.fix().index()] = true,
            (true, false) => boundary[d.rev().fix().index()] = true,
            (true, true) => {
                let [a, b] = e.positions();
                both_exterior.push((d.fix(), [0.5 * (a.x + b.x), 0.5 * (a.y + b.y)]));
            }
        }
    }
    if !both_exterior.is_empty() {
        // Every stroke segment against the (few) midpoints near it: the same test as the
        // nearest stroke segment within the tolerance, without an index of all strokes.
        let mean_len = {
            let (mut sum, mut n) = (0.0, 0usize);
            for c in strokes {
                for w in c.windows(2) {
                    sum += dist(w[0], w[1]);
                    n += 1;
                }
            }
            if n > 0 && sum > 0.0 {
                sum / n as f64
            } else {
                1.0
            }
        };
        let mids = PointIndex::new(
            both_exterior
                .iter()
                .enumerate()
                .map(|(i, &(_, m))| (m, i as u32))
                .collect(),
            2.0 * mean_len,
        );
        let mut on_stroke = vec![false; both_exterior.len()];
        let r = 2.0 * on_stroke_tol;
        for c in strokes {
            for w in c.windows(2) {
                if w[0] == w[1] {
                    continue;
                }
                let lo = [w[0][0].min(w[1][0]) - r, w[0][1].min(w[1][1]) - r];
                let hi = [w[0][0].max(w[1][0]) + r, w[0][1].max(w[1][1]) + r];
                let l = Line::new(w[0], w[1]);
                mids.for_each_in_box(lo, hi, |i, m| {
                    if !on_stroke[i as usize] && l.distance_2(&m) <= on_stroke_tol2 {
                        on_stroke[i as usize] = true;
                    }
                });
            }
        }
        for (&(d, _), on) in both_exterior.iter().zip(on_stroke) {
            if on {
                boundary[d.index()] = true;
                boundary[cdt.directed_edge(d).rev().fix().index()] = true;
            }
        }
    }

    // Walk the cycles.
    let all_edges: Vec<FixedDirectedEdgeHandle> = cdt.fixed_directed_edges().collect();
    debug_assert!(all_edges.iter().enumerate().all(|(i, e)| e.index() == i));
    let mut visited = vec![false; n_dir];
    let mut cycles: Vec<Vec<FixedVertexHandle>> = Vec::new();
    for start in 0..n_dir {
        if !boundary[start] || visited[start] {
            continue;
        }
        let mut cyc = Vec::new();
        let mut h = all_edges[start];
        loop {
            visited[h.index()] = true;
            let he = cdt.directed_edge(h);
            cyc.push(he.from().fix());
            // Next boundary edge counter-clockwise from the reversed edge, around its target.
            let mut e = he.rev().ccw();
            let mut guard = 0usize;
            while !boundary[e.fix().index()] {
                e = e.ccw();
                guard += 1;
                if guard > n_dir {
                    return Err(Error::internal(
                        Stage::Contours,
                        "boundary walk found no next edge",
                    ));
                }
            }
            h = e.fix();
            if h.index() == start {
                break;
            }
            if visited[h.index()] {
                return Err(Error::internal(
                    Stage::Contours,
                    "boundary walk entered a visited edge",
                ));
            }
        }
        cycles.push(cyc);
    }
    Ok(BoundaryCycles { boundary, cycles })
}
