//! Every geometric tolerance of the core, in one place, and the snapping policy.
//!
//! Each tolerance is a fraction of a size of the sketch (its bounding-box diagonal, or the
//! largest coordinate magnitude where rounding at the coordinates' resolution matters),
//! so that the results do not change when the sketch is scaled.
//!
//! **Snapping policy.** Geometry is snapped at [`SNAP`] (of the diagonal; the
//! [`crate::options::ShapeOptions::snap_tol`] default) and only there: vertices closer
//! than the tolerance are merged and vertices that close to a segment are inserted into it
//! ([`crate::snap`]). The pipeline snaps the curves before the intersection insertion and
//! again before the gap segments, and the arrangement snaps the curves with the gap
//! segments, all with the one tolerance of [`snap_tolerance`] computed on the curves the
//! shape is built on. Points constructed by the intersection insertion are merged with
//! existing samples closer than [`intersection_tolerance`] (a much smaller, rounding-level
//! tolerance: a crossing is an exact event, only its coordinates are rounded). The later
//! stages only allow for the moves snapping made: stroke edges are recognised within
//! [`ON_STROKE`] (10 x [`SNAP`]), the empty-ball test widens its bound by twice the
//! snapping tolerance, and the output is validated at [`validation_tolerance`]. The
//! Python mesher cleans its planar straight-line graph at [`mesh_tolerance`].

/// Snapping tolerance, as a fraction of the bounding-box diagonal.
pub const SNAP: f64 = 1e-9;

/// Merging of intersection points with existing samples, as a fraction of the sketch's
/// scale (the larger of its largest coordinate magnitude and its diagonal).
pub const INTERSECTION_MERGE: f64 = 1e-12;

/// A constraint edge whose midpoint is within this fraction of the diagonal of a stroke
/// segment is a stroke edge (generous: stroke vertices may have moved by [`SNAP`]).
pub const ON_STROKE: f64 = 1e-8;

/// Validation of the output: boundary tolerance as a fraction of the diagonal ...
pub const VALIDATION: f64 = 1e-9;
/// ... but at least this many units in the last place of the largest coordinate.
pub const VALIDATION_ULPS: f64 = 8.0;

/// The mesher's default point-merging tolerance (`crate::mesh`, both backends), as a fraction of the diagonal ...
pub const MESH_MERGE: f64 = 1e-12;
/// ... but at least this many units in the last place of the largest coordinate.
pub const MESH_ULPS: f64 = 1e3;

/// The snapping tolerance in sketch units: `rel` (normally [`SNAP`]) of `diag`.
#[inline]
pub fn snap_tolerance(rel: f64, diag: f64) -> f64 {
    rel * diag
}

/// Tolerance under which an intersection point is taken to be an existing sample (or
/// another intersection point on the same segment): [`INTERSECTION_MERGE`] of the
/// sketch's scale.
pub fn intersection_tolerance(curves: &[crate::Polyline]) -> f64 {
    let mut scale: f64 = 0.0;
    for p in curves.iter().flatten() {
        scale = scale.max(p[0].abs()).max(p[1].abs());
    }
    scale = scale.max(crate::geom::bbox_diagonal(curves));
    INTERSECTION_MERGE * scale.max(f64::MIN_POSITIVE)
}

/// The stroke-edge tolerance of [`crate::contours`] in sketch units.
#[inline]
pub fn on_stroke_tolerance(diag: f64) -> f64 {
    ON_STROKE * diag
}

/// Boundary tolerance for validating a shape `diag` across whose coordinates reach
/// `far` in magnitude.
#[inline]
pub fn validation_tolerance(diag: f64, far: f64) -> f64 {
    (VALIDATION * diag).max(VALIDATION_ULPS * f64::EPSILON * far)
}

/// Point-merging tolerance of the mesher: `merge_tol` (a fraction of the diagonal,
/// default [`MESH_MERGE`]) of `diag`, at least [`MESH_ULPS`] units in the last place of
/// `scale` (the largest coordinate magnitude).
#[inline]
pub fn mesh_tolerance(diag: f64, scale: f64, merge_tol: f64) -> f64 {
    (merge_tol * diag).max(MESH_ULPS * f64::EPSILON * scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerances_scale_with_the_sketch() {
        let c = vec![vec![[0.0, 0.0], [3.0, 4.0]]];
        let big: Vec<crate::Polyline> = vec![vec![[0.0, 0.0], [3e6, 4e6]]];
        assert_eq!(intersection_tolerance(&c), 5e-12);
        assert!((intersection_tolerance(&big) / 5e-6 - 1.0).abs() < 1e-12);
        assert_eq!(snap_tolerance(SNAP, 5.0), 5e-9);
        const { assert!(ON_STROKE > 2.0 * SNAP) };
        assert_eq!(validation_tolerance(1.0, 0.0), 1e-9);
        assert_eq!(validation_tolerance(1e-9, 1e9), 8.0 * f64::EPSILON * 1e9);
        assert_eq!(mesh_tolerance(1e-6, 1.0, MESH_MERGE), 1e3 * f64::EPSILON);
        assert!((mesh_tolerance(1e6, 1.0, MESH_MERGE) / 1e-6 - 1.0).abs() < 1e-12);
    }
}
