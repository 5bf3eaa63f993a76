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
//! Rays are cast with a [`SegmentGrid`] ([`SegmentGrid::first_hit`], the same answers as
//! the R-tree's [`SegmentIndex::first_hit`], which is used when the segments are too
//! unevenly spread for a grid) instead of the original's loop over all segments, on 2
//! threads for large inputs. The hit distances are summed in the original order, so the
//! result does not depend on the thread count. Runs on the curves before intersection
//! insertion.

use crate::geom::{bbox_diagonal, dist2, norm, sub, Point, Polyline};
use crate::intersections::{SegmentGrid, SegmentIndex};
use crate::parallel::{chunk_bounds, map_chunks, worker_threads};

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

/// The ray caster: a grid, or the R-tree when a grid would be inefficient.
enum Caster {
    Grid(SegmentGrid),
    Tree(SegmentIndex),
}

impl Caster {
    fn new(curves: &[Polyline]) -> Self {
        match SegmentGrid::new(curves) {
            Some(g) => Caster::Grid(g),
            None => Caster::Tree(SegmentIndex::new(curves)),
        }
    }

    fn is_empty(&self) -> bool {
        match self {
            Caster::Grid(g) => g.is_empty(),
            Caster::Tree(t) => t.is_empty(),
        }
    }

    /// Ray parameter of the first hit along `p -> q`.
    #[inline]
    fn hit(&self, p: Point, q: Point) -> Option<f64> {
        let h = match self {
            Caster::Grid(g) => g.first_hit(p, q, RAY_T_EPS, 1.0 - RAY_T_EPS, |_| false),
            Caster::Tree(t) => t.first_hit(p, q, RAY_T_EPS, 1.0 - RAY_T_EPS, |_| false),
        };
        h.map(|(t, _)| t)
    }
}

/// Samples with fewer than this many rays in total are cast on one thread.
const PARALLEL_MIN_RAYS: usize = 4096;

/// Hit distances of the two rays of every sample `g` in `range` (global sample numbers,
/// `offsets[c]` the first sample of curve `c`), written to `out[2 (g - range.start)]` (the
/// `+` normal) and `out[2 (g - range.start) + 1]` (the `-` normal); `NaN`: no hit (or no
/// tangent).
fn cast_range(
    curves: &[Polyline],
    offsets: &[usize],
    range: std::ops::Range<usize>,
    caster: &Caster,
    len: f64,
    out: &mut [f64],
) {
    let mut ci = offsets.partition_point(|&o| o <= range.start) - 1;
    for (slot, g) in out.chunks_exact_mut(2).zip(range) {
        while offsets[ci + 1] <= g {
            ci += 1;
        }
        let c = &curves[ci];
        let n = c.len();
        let j = g - offsets[ci];
        slot[0] = f64::NAN;
        slot[1] = f64::NAN;
        if n < 2 {
            continue;
        }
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
        for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
            let q = [p[0] + sign * nrm[0] * len, p[1] + sign * nrm[1] * len];
            if let Some(t) = caster.hit(p, q) {
                slot[k] = t * len;
            }
        }
    }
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
    let mut sum = 0.0;
    let mut hits = 0usize;
    if len > 0.0 {
        let caster = Caster::new(curves);
        if !caster.is_empty() {
            let mut offsets = Vec::with_capacity(curves.len() + 1);
            offsets.push(0usize);
            for c in curves {
                offsets.push(offsets[offsets.len() - 1] + c.len());
            }
            let total = offsets[curves.len()];
            let threads = worker_threads(2 * total, PARALLEL_MIN_RAYS);
            let dists = if threads >= 2 {
                let bounds = chunk_bounds(total, threads, |i| i);
                map_chunks(&bounds, |range| {
                    let mut d = vec![f64::NAN; 2 * range.len()];
                    cast_range(curves, &offsets, range, &caster, len, &mut d);
                    d
                })
                .concat()
            } else {
                let mut d = vec![f64::NAN; 2 * total];
                cast_range(curves, &offsets, 0..total, &caster, len, &mut d);
                d
            };
            // Summed in the original order: curve, sample, + then - normal.
            for &d in &dists {
                if !d.is_nan() {
                    sum += d;
                    hits += 1;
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

    use crate::test_support::line;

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

    /// Wiggly strokes and hatching, enough samples for the 2-thread path.
    fn busy_sketch() -> Vec<Polyline> {
        let mut curves = Vec::new();
        for k in 0..40 {
            let y0 = k as f64 * 2.5;
            curves.push(
                (0..=200)
                    .map(|i| {
                        let x = i as f64 * 0.5;
                        [x, y0 + (x * 0.37 + k as f64).sin() * 1.5]
                    })
                    .collect(),
            );
        }
        for k in 0..10 {
            curves.push(line(
                [k as f64 * 10.0, -5.0],
                [k as f64 * 10.0 + 3.0, 105.0],
                120,
            ));
        }
        curves
    }

    #[test]
    fn same_result_on_one_or_two_threads_grid_or_tree() {
        let curves = busy_sketch();
        let s = alpha_stats(&curves);
        assert!(s.hits > 10_000);
        let len = RAY_LENGTH_FRACTION * bbox_diagonal(&curves);
        let mut offsets = vec![0usize];
        for c in &curves {
            offsets.push(offsets[offsets.len() - 1] + c.len());
        }
        let total = offsets[curves.len()];
        let grid = Caster::new(&curves);
        assert!(matches!(grid, Caster::Grid(_)));
        let tree = Caster::Tree(SegmentIndex::new(&curves));
        for caster in [grid, tree] {
            // one thread, in order
            let mut d = vec![f64::NAN; 2 * total];
            cast_range(&curves, &offsets, 0..total, &caster, len, &mut d);
            let hit: Vec<f64> = d.iter().copied().filter(|x| !x.is_nan()).collect();
            let mut sum = 0.0;
            for x in &hit {
                sum += x;
            }
            assert_eq!(hit.len(), s.hits);
            assert_eq!(sum / hit.len() as f64, s.mean_normal_distance);
            // split anywhere: the same distances
            let mid = total / 3;
            let mut d2 = vec![f64::NAN; 2 * total];
            let (x, y) = d2.split_at_mut(2 * mid);
            cast_range(&curves, &offsets, 0..mid, &caster, len, x);
            cast_range(&curves, &offsets, mid..total, &caster, len, y);
            assert!(d.iter().zip(&d2).all(|(p, q)| p.to_bits() == q.to_bits()));
        }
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
