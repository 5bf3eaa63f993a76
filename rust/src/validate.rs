//! Checks of the output invariants of a sketch shape:
//!
//! * every contour is a simple closed polygon (no two of its edges meet, except
//!   consecutive edges at their shared vertex), and no two contours meet;
//! * every stroke sample lies inside the shape or on its boundary (within `tol`);
//! * the contour kinds agree with their orientation (exterior: positive signed area).
//!
//! Edge-edge tests use exact orientation predicates through an R-tree of contour edges;
//! point-in-shape uses the even-odd rule with a half-open crossing rule (exact).

use rstar::primitives::{GeomWithData, Line};
use rstar::{PointDistance, RTree, RTreeObject, AABB};

use crate::geom::{orient2d, segments_intersect, signed_area, Point, Polyline};
use crate::shape::Contour;

/// What [`validate`] found; `is_valid()` when every list is empty.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ValidationReport {
    /// `(contour, edge, contour, edge)` pairs of edges that meet illegally.
    pub intersecting_edges: Vec<(usize, usize, usize, usize)>,
    /// `(stroke, sample)` of samples outside the shape by more than `tol`.
    pub outside_samples: Vec<(usize, usize)>,
    /// Contours whose kind disagrees with their orientation, or with fewer than 3 points.
    pub bad_contours: Vec<usize>,
}

impl ValidationReport {
    pub fn is_valid(&self) -> bool {
        self.intersecting_edges.is_empty()
            && self.outside_samples.is_empty()
            && self.bad_contours.is_empty()
    }

    /// One-line summary.
    pub fn summary(&self) -> String {
        let mut parts = Vec::new();
        if let Some(&(c1, e1, c2, e2)) = self.intersecting_edges.first() {
            parts.push(format!(
                "{} pairs of contour edges meet (first: contour {c1} edge {e1} and contour {c2} edge {e2})",
                self.intersecting_edges.len()
            ));
        }
        if let Some(&(s, j)) = self.outside_samples.first() {
            parts.push(format!(
                "{} stroke samples lie outside the shape (first: stroke {s}, sample {j})",
                self.outside_samples.len()
            ));
        }
        if !self.bad_contours.is_empty() {
            parts.push(format!(
                "{} contours are degenerate or wrongly oriented (first: {})",
                self.bad_contours.len(),
                self.bad_contours[0]
            ));
        }
        if parts.is_empty() {
            "valid".to_string()
        } else {
            parts.join("; ")
        }
    }
}

type EdgeObj = GeomWithData<Line<[f64; 2]>, (u32, u32)>;

fn edge_tree(contours: &[Contour]) -> RTree<EdgeObj> {
    let mut v = Vec::new();
    for (ci, c) in contours.iter().enumerate() {
        let n = c.points.len();
        for i in 0..n {
            let (a, b) = (c.points[i], c.points[(i + 1) % n]);
            v.push(GeomWithData::new(Line::new(a, b), (ci as u32, i as u32)));
        }
    }
    RTree::bulk_load(v)
}

/// Even-odd containment of `p` in the union of `contours`: `Some(true)` inside, `Some(false)`
/// outside, `None` on the boundary (within `tol`).
pub(crate) fn locate_point(tree: &RTree<EdgeObj>, p: Point, tol: f64, xmax: f64) -> Option<bool> {
    if let Some(e) = tree.nearest_neighbor(&p) {
        if e.distance_2(&p) <= tol * tol {
            return None;
        }
    }
    let env = AABB::from_corners(p, [xmax + 1.0, p[1]]);
    let mut inside = false;
    for e in tree.locate_in_envelope_intersecting(&env) {
        let (a, b) = (e.geom().from, e.geom().to);
        // half-open rule: the edge crosses the horizontal line y = p.y upwards or downwards
        let (lo, hi) = if a[1] <= b[1] { (a, b) } else { (b, a) };
        if !(lo[1] <= p[1] && p[1] < hi[1]) {
            continue;
        }
        // crossing strictly to the right of p: p is left of the upward edge lo -> hi
        if orient2d(lo, hi, p) > 0.0 {
            inside = !inside;
        }
    }
    Some(inside)
}

/// The default boundary tolerance of the checks for a sketch of bounding-box diagonal
/// `diag` whose coordinates reach `far` in absolute value: 1e-9 of the diagonal, or 8
/// units in the last place of the coordinates when those are coarser (a small sketch far
/// from the origin: every coordinate the pipeline outputs is rounded at that resolution).
pub fn default_tolerance(diag: f64, far: f64) -> f64 {
    crate::tolerance::validation_tolerance(diag, far)
}

/// [`default_tolerance`] of `curves`.
pub fn default_tolerance_of(curves: &[Polyline]) -> f64 {
    let far = curves
        .iter()
        .flatten()
        .map(|p| p[0].abs().max(p[1].abs()))
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    default_tolerance(crate::geom::bbox_diagonal(curves), far)
}

/// Check the invariants of `contours` against the stroke samples `strokes`.
/// `tol` is the boundary tolerance in sketch units.
pub fn validate(contours: &[Contour], strokes: &[Polyline], tol: f64) -> ValidationReport {
    let mut rep = ValidationReport {
        bad_contours: degenerate_contours(contours),
        ..Default::default()
    };
    let tree = edge_tree(contours);
    for e in tree.iter() {
        let (ci, i) = e.data;
        let (a, b) = (e.geom().from, e.geom().to);
        let n = contours[ci as usize].points.len() as u32;
        let env = e.envelope();
        for f in tree.locate_in_envelope_intersecting(&env) {
            let (cj, j) = f.data;
            if (cj, j) <= (ci, i) {
                continue;
            }
            let (c, d) = (f.geom().from, f.geom().to);
            if ci == cj && (j == (i + 1) % n || i == (j + 1) % n) {
                // consecutive edges share one vertex; they may meet nowhere else
                let (shared, p_other, q_other) = if j == (i + 1) % n {
                    (b, a, d)
                } else {
                    (a, b, c)
                };
                let collinear_back = orient2d(shared, p_other, q_other) == 0.0
                    && crate::geom::dot(
                        crate::geom::sub(p_other, shared),
                        crate::geom::sub(q_other, shared),
                    ) > 0.0;
                if collinear_back || n < 3 {
                    rep.intersecting_edges
                        .push((ci as usize, i as usize, cj as usize, j as usize));
                }
                continue;
            }
            if segments_intersect(a, b, c, d) {
                rep.intersecting_edges
                    .push((ci as usize, i as usize, cj as usize, j as usize));
            }
        }
    }
    let xmax = contours
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p[0]))
        .fold(f64::NEG_INFINITY, f64::max);
    for (si, s) in strokes.iter().enumerate() {
        for (j, &p) in s.iter().enumerate() {
            if locate_point(&tree, p, tol, xmax) == Some(false) {
                rep.outside_samples.push((si, j));
            }
        }
    }
    rep
}

/// Indices of the contours with fewer than 3 points, zero area, or an orientation that
/// disagrees with their kind (exterior: counter-clockwise, positive signed area). Linear
/// time: the pipeline runs it on every shape it returns.
pub fn degenerate_contours(contours: &[Contour]) -> Vec<usize> {
    contours
        .iter()
        .enumerate()
        .filter(|(_, c)| {
            let a = signed_area(&c.points);
            c.points.len() < 3 || (a > 0.0) != c.exterior || a == 0.0
        })
        .map(|(ci, _)| ci)
        .collect()
}

/// Even-odd containment of many points (`true`: inside or within `tol` of the boundary).
pub fn contains_points(contours: &[Contour], points: &[Point], tol: f64) -> Vec<bool> {
    let tree = edge_tree(contours);
    let xmax = contours
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p[0]))
        .fold(f64::NEG_INFINITY, f64::max);
    points
        .iter()
        .map(|&p| locate_point(&tree, p, tol, xmax) != Some(false))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(ext: bool, pts: &[[f64; 2]]) -> Contour {
        Contour {
            exterior: ext,
            points: pts.to_vec(),
        }
    }

    #[test]
    fn square_with_hole() {
        let outer = c(true, &[[0., 0.], [10., 0.], [10., 10.], [0., 10.]]);
        let hole = c(false, &[[3., 3.], [3., 7.], [7., 7.], [7., 3.]]);
        let cs = vec![outer, hole];
        let strokes = vec![vec![[1., 1.], [2., 2.], [0., 5.]]];
        let r = validate(&cs, &strokes, 1e-9);
        assert!(r.is_valid(), "{}", r.summary());
        let inside = contains_points(&cs, &[[1., 1.], [5., 5.], [20., 5.], [3., 5.]], 1e-9);
        assert_eq!(inside, vec![true, false, false, true]);
        let bad = vec![vec![[5., 5.]]];
        assert_eq!(validate(&cs, &bad, 1e-9).outside_samples, vec![(0, 0)]);
    }

    #[test]
    fn detects_self_touching_and_crossing() {
        // bow tie
        let bow = c(true, &[[0., 0.], [2., 2.], [2., 0.], [0., 2.]]);
        assert!(!validate(&[bow], &[], 1e-9).intersecting_edges.is_empty());
        // figure eight through a repeated vertex
        let eight = c(
            true,
            &[
                [0., 0.],
                [1., 0.],
                [1., 1.],
                [2., 1.],
                [2., 2.],
                [1., 2.],
                [1., 1.],
                [0., 1.],
            ],
        );
        assert!(!validate(&[eight], &[], 1e-9).intersecting_edges.is_empty());
        // two touching squares
        let a = c(true, &[[0., 0.], [1., 0.], [1., 1.], [0., 1.]]);
        let b = c(true, &[[1., 0.], [2., 0.], [2., 1.], [1., 1.]]);
        assert!(!validate(&[a, b], &[], 1e-9).intersecting_edges.is_empty());
        // wrong orientation
        let cw = c(true, &[[0., 0.], [0., 1.], [1., 1.], [1., 0.]]);
        assert_eq!(validate(&[cw], &[], 1e-9).bad_contours, vec![0]);
    }
}
