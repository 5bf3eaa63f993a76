//! Automatic alpha, exactly as the original C++ `computeAlpha` (`computeAlpha.cpp`):
//!
//! `alpha = max(1.01 * s_max, 2 * d_mean)` where `s_max` is the largest distance between
//! consecutive samples and `d_mean` the mean, over every sample and both normal
//! directions, of the distance along a ray of length `0.03 * bbox diagonal` to the first
//! crossing with any curve segment, counting only hits at ray parameter
//! `t in (1e-7, 1 - 1e-7)`. Rays that hit nothing are not counted; if no ray hits, the
//! mean is 0. The tangent at sample `j` is `p[j+1] - p[j]` (`p[j] - p[j-1]` at the last
//! sample) and the normal is the tangent turned clockwise, normalised.
//!
//! Ray casting uses the segment R-tree ([`SegmentIndex::first_hit`]) instead of the
//! original's loop over all segments. Runs on the curves before intersection insertion.

use crate::geom::{bbox_diagonal, dist2, norm, sub, Point, Polyline};
use crate::intersect::SegmentIndex;

/// Fraction of the bounding-box diagonal: the length of the normal rays.
pub const RAY_LENGTH_FRACTION: f64 = 0.03;
/// Hits closer than this (in ray parameter) to either end of a ray are ignored.
pub const RAY_T_EPS: f64 = 1e-7;

/// The statistics behind [`automatic_alpha`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AlphaStats {
    /// Largest distance between consecutive samples.
    pub max_spacing: f64,
    /// Bounding-box diagonal of all samples.
    pub bbox_diagonal: f64,
    /// Mean distance to the first crossing along the normal rays (0 if none hit).
    pub mean_normal_distance: f64,
    /// Number of rays that hit a curve.
    pub hits: usize,
    /// `max(1.01 * max_spacing, 2 * mean_normal_distance)`.
    pub alpha: f64,
}

/// The original code's automatic alpha for preprocessed `curves` (before intersection
/// points are inserted).
pub fn automatic_alpha(curves: &[Polyline]) -> f64 {
    alpha_stats(curves).alpha
}

/// [`automatic_alpha`] with its intermediate statistics.
pub fn alpha_stats(curves: &[Polyline]) -> AlphaStats {
    let mut max_sq: f64 = 0.0;
    for c in curves {
        for w in c.windows(2) {
            max_sq = max_sq.max(dist2(w[0], w[1]));
        }
    }
    let max_spacing = max_sq.sqrt();
    let diag = bbox_diagonal(curves);
    let len = RAY_LENGTH_FRACTION * diag;
    let index = SegmentIndex::new(curves);
    let mut sum = 0.0;
    let mut hits = 0usize;
    if len > 0.0 && !index.is_empty() {
        for c in curves {
            let n = c.len();
            if n < 2 {
                continue;
            }
            for j in 0..n {
                let tau = if j == n - 1 {
                    sub(c[j], c[j - 1])
                } else {
                    sub(c[j + 1], c[j])
                };
                let l = norm(tau);
                if l <= 0.0 || l.is_nan() {
                    continue;
                }
                let nrm: Point = [tau[1] / l, -tau[0] / l];
                let p = c[j];
                for sign in [1.0, -1.0] {
                    let q = [p[0] + sign * nrm[0] * len, p[1] + sign * nrm[1] * len];
                    if let Some((t, _)) =
                        index.first_hit(p, q, RAY_T_EPS, 1.0 - RAY_T_EPS, |_| false)
                    {
                        sum += t * len;
                        hits += 1;
                    }
                }
            }
        }
    }
    let mean = if hits > 0 { sum / hits as f64 } else { 0.0 };
    AlphaStats {
        max_spacing,
        bbox_diagonal: diag,
        mean_normal_distance: mean,
        hits,
        alpha: (1.01 * max_spacing).max(2.0 * mean),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(a: Point, b: Point, n: usize) -> Polyline {
        (0..=n)
            .map(|k| {
                let t = k as f64 / n as f64;
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            })
            .collect()
    }

    #[test]
    fn parallel_lines() {
        // Two parallel lines 1 apart, 100 long: bbox diagonal ~100, rays 3 long. Every
        // sample's ray toward the other line hits at distance 1.
        let curves = vec![
            line([0., 0.], [100., 0.], 100),
            line([0., 1.], [100., 1.], 100),
        ];
        let s = alpha_stats(&curves);
        assert_eq!(s.hits, 2 * 101);
        assert!((s.mean_normal_distance - 1.0).abs() < 1e-12);
        assert!((s.alpha - 2.0).abs() < 1e-12);
        assert!((s.max_spacing - 1.0).abs() < 1e-12);
    }

    #[test]
    fn no_hits_uses_spacing() {
        let curves = vec![line([0., 0.], [100., 0.], 10)];
        let s = alpha_stats(&curves);
        assert_eq!(s.hits, 0);
        assert_eq!(s.mean_normal_distance, 0.0);
        assert!((s.alpha - 10.1).abs() < 1e-12);
        assert_eq!(automatic_alpha(&[]), 0.0);
    }

    #[test]
    fn far_curves_are_not_hit() {
        // Second line 10 away: beyond the 3-unit rays.
        let curves = vec![
            line([0., 0.], [100., 0.], 100),
            line([0., 10.], [100., 10.], 100),
        ];
        assert_eq!(alpha_stats(&curves).hits, 0);
    }
}
