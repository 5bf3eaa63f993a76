//! Boundary-element layer potentials in 2D: the exact single- and double-layer integrals
//! of unit densities over straight elements, the matrices of the Steklov operator
//! (`python/alphacontours/steklov.py` builds `S = V^-1 (I/2 + K)` from them).
//!
//! With the fundamental solution `G(x, y) = -(1 / 2 pi) log |x - y|` (so that
//! `-Delta G = delta`) and element `j` running from node `a_j` to node `b_j`, unit tangent
//! `t`, outward normal `n` = `t` turned clockwise (the domain on the left):
//!
//! * `V[i, j] = int_{e_j} G(x_i, y) ds_y
//!   = -(1 / 2 pi) [ (s_b log r_b^2 - s_a log r_a^2) / 2 - l_j + |h| |theta| ]`,
//! * `K[i, j] = int_{e_j} dG/dn_y (x_i, y) ds_y = -theta / (2 pi)`,
//!
//! where, in the element's frame seen from `x_i`, `s_a = (a_j - x_i) . t`,
//! `s_b = s_a + l_j`, `h = (a_j - x_i) x t`, `r_a = |a_j - x_i|`, `r_b = |b_j - x_i|`, and
//! `theta` is the signed angle (in `[-pi, pi]`, counter-clockwise positive) from
//! `a_j - x_i` to `b_j - x_i`. No quadrature: near-singular pairs are as accurate as far
//! ones. A target on an element's line has `h = 0`; a target at a node gets `log r^2 = 0`
//! there (the factor `s` vanishes with it) and `theta = 0`.
//!
//! Matrices are returned column-major (`m` targets by `n` elements, entry `(i, j)` at
//! `i + j m`), the layout LAPACK factorises in place.

use crate::geom::Point;
use crate::{Error, Result};

const INV_TWO_PI: f64 = 0.5 / std::f64::consts::PI;

/// The single-layer (`single`) and double-layer (`double`) matrices of [`layer_potentials`],
/// both column-major `m x n`.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerMatrices {
    /// Number of targets (rows).
    pub m: usize,
    /// Number of elements (columns).
    pub n: usize,
    /// `V[i, j]` at `i + j m`.
    pub single: Vec<f64>,
    /// `K[i, j]` at `i + j m`.
    pub double: Vec<f64>,
}

/// Exact single- and double-layer integrals of unit densities over the elements
/// `nodes[j] -> nodes[end[j]]`, evaluated at `targets`.
///
/// `self_targets`: the targets are the element midpoints (row `i` on element `i`); the
/// principal value `K[i, i] = 0` is used there (on a flat element the double-layer kernel
/// vanishes). `threads`: worker threads (at least 1); the result does not depend on it.
///
/// # Errors
/// [`Error::Input`] when `end` has the wrong length or an index out of range, a coordinate
/// is not finite, an element has zero length, or `self_targets` is set with `m != n`.
pub fn layer_potentials(
    nodes: &[Point],
    end: &[usize],
    targets: &[Point],
    self_targets: bool,
    threads: usize,
) -> Result<LayerMatrices> {
    let n = nodes.len();
    let m = targets.len();
    if end.len() != n {
        return Err(Error::input(format!(
            "layer potentials: {} end indices for {n} nodes",
            end.len()
        )));
    }
    if let Some(j) = end.iter().position(|&e| e >= n) {
        return Err(Error::input(format!(
            "layer potentials: element {j} ends at node {} of {n}",
            end[j]
        )));
    }
    let finite = |p: &Point| p[0].is_finite() && p[1].is_finite();
    if !nodes.iter().all(finite) || !targets.iter().all(finite) {
        return Err(Error::input(
            "layer potentials: NaN or infinite coordinates",
        ));
    }
    if let Some(j) = (0..n).find(|&j| nodes[j] == nodes[end[j]]) {
        return Err(Error::input(format!(
            "layer potentials: element {j} has zero length"
        )));
    }
    if self_targets && m != n {
        return Err(Error::input(format!(
            "layer potentials: self_targets needs {n} targets (one per element), got {m}"
        )));
    }
    let mut single = vec![0.0; m * n];
    let mut double = vec![0.0; m * n];
    if m == 0 || n == 0 {
        return Ok(LayerMatrices {
            m,
            n,
            single,
            double,
        });
    }
    let threads = threads.clamp(1, n);
    let per = n.div_ceil(threads);
    std::thread::scope(|sc| {
        let chunks = single
            .chunks_mut(per * m)
            .zip(double.chunks_mut(per * m))
            .enumerate();
        for (c, (vs, ks)) in chunks {
            let j0 = c * per;
            let j1 = (j0 + per).min(n);
            sc.spawn(move || columns(nodes, end, targets, j0..j1, vs, ks));
        }
    });
    if self_targets {
        for i in 0..n {
            double[i + i * m] = 0.0;
        }
    }
    Ok(LayerMatrices {
        m,
        n,
        single,
        double,
    })
}

/// `log |p - x|^2` for every target `x`, 0 where `p` is a target.
fn log_r2(p: Point, targets: &[Point], out: &mut [f64]) {
    for (o, x) in out.iter_mut().zip(targets) {
        let dx = p[0] - x[0];
        let dy = p[1] - x[1];
        let r2 = dx * dx + dy * dy;
        *o = if r2 > 0.0 { r2.ln() } else { 0.0 };
    }
}

/// Columns `cols` of both matrices into `vs`, `ks` (column-major, `targets.len()` rows).
/// The `log r^2` column of an element's end node is reused as the start column of the next
/// element when that one starts there (consecutive elements of a contour).
fn columns(
    nodes: &[Point],
    end: &[usize],
    targets: &[Point],
    cols: std::ops::Range<usize>,
    vs: &mut [f64],
    ks: &mut [f64],
) {
    let m = targets.len();
    let mut la = vec![0.0; m];
    let mut lb = vec![0.0; m];
    let mut prev_end = usize::MAX;
    let j0 = cols.start;
    for j in cols {
        let a = nodes[j];
        let b = nodes[end[j]];
        if prev_end == j {
            std::mem::swap(&mut la, &mut lb);
        } else {
            log_r2(a, targets, &mut la);
        }
        log_r2(b, targets, &mut lb);
        prev_end = end[j];
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = ex.hypot(ey);
        let (tx, ty) = (ex / len, ey / len);
        let off = (j - j0) * m;
        let vcol = &mut vs[off..off + m];
        let kcol = &mut ks[off..off + m];
        for i in 0..m {
            let x = targets[i];
            let (ax, ay) = (a[0] - x[0], a[1] - x[1]);
            let (bx, by) = (b[0] - x[0], b[1] - x[1]);
            let s1 = ax * tx + ay * ty;
            let h = ax * ty - ay * tx;
            let theta = (ax * by - ay * bx).atan2(ax * bx + ay * by);
            let v = 0.5 * ((s1 + len) * lb[i] - s1 * la[i]) - len + (h * theta).abs();
            vcol[i] = -INV_TWO_PI * v;
            kcol[i] = -INV_TWO_PI * theta;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(mat: &LayerMatrices, data: &[f64], i: usize, j: usize) -> f64 {
        assert!(i < mat.m && j < mat.n);
        data[i + j * mat.m]
    }

    /// A regular polygon of `n` vertices on the circle of radius `r`, counter-clockwise.
    fn polygon(n: usize, r: f64) -> (Vec<Point>, Vec<usize>) {
        let nodes = (0..n)
            .map(|k| {
                let t = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                [r * t.cos(), r * t.sin()]
            })
            .collect();
        let end = (0..n).map(|k| (k + 1) % n).collect();
        (nodes, end)
    }

    /// Midpoint-rule quadrature of both kernels over element `a -> b` at `x`.
    fn quadrature(a: Point, b: Point, x: Point, pieces: usize) -> (f64, f64) {
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = ex.hypot(ey);
        let normal = [ey / len, -ex / len];
        let (mut v, mut k) = (0.0, 0.0);
        for q in 0..pieces {
            let t = (q as f64 + 0.5) / pieces as f64;
            let y = [a[0] + t * ex, a[1] + t * ey];
            let (dx, dy) = (y[0] - x[0], y[1] - x[1]);
            let r2 = dx * dx + dy * dy;
            let w = len / pieces as f64;
            v += -INV_TWO_PI * 0.5 * r2.ln() * w;
            // dG/dn_y = -(1 / 2 pi) (y - x) . n / r^2
            k += -INV_TWO_PI * (dx * normal[0] + dy * normal[1]) / r2 * w;
        }
        (v, k)
    }

    #[test]
    fn matches_quadrature_far_and_near() {
        let (nodes, end) = polygon(7, 1.3);
        let targets = vec![[0.1, -0.2], [2.5, 0.4], [1.2, 0.05], [-0.3, 1.1]];
        let mat = layer_potentials(&nodes, &end, &targets, false, 2).unwrap();
        for (i, &x) in targets.iter().enumerate() {
            for j in 0..nodes.len() {
                let (v, k) = quadrature(nodes[j], nodes[end[j]], x, 200_000);
                assert!((at(&mat, &mat.single, i, j) - v).abs() < 1e-8, "V {i} {j}");
                assert!((at(&mat, &mat.double, i, j) - k).abs() < 1e-8, "K {i} {j}");
            }
        }
    }

    #[test]
    fn self_element_closed_form_and_solid_angle() {
        let (nodes, end) = polygon(40, 0.2);
        let mid: Vec<Point> = (0..40)
            .map(|j| {
                let (a, b) = (nodes[j], nodes[end[j]]);
                [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]
            })
            .collect();
        let mat = layer_potentials(&nodes, &end, &mid, true, 3).unwrap();
        for i in 0..40 {
            let (a, b) = (nodes[i], nodes[end[i]]);
            let l = (b[0] - a[0]).hypot(b[1] - a[1]);
            // int_{-l/2}^{l/2} log|s| ds = l (log(l / 2) - 1)
            let v = -INV_TWO_PI * l * ((0.5 * l).ln() - 1.0);
            assert!((at(&mat, &mat.single, i, i) - v).abs() < 1e-14);
            assert_eq!(at(&mat, &mat.double, i, i), 0.0);
            // a closed counter-clockwise curve: K 1 = -1/2 on it (principal value)
            let row: f64 = (0..40).map(|j| at(&mat, &mat.double, i, j)).sum();
            assert!((row + 0.5).abs() < 1e-12, "row {i}: {row}");
        }
        // inside: -1, outside: 0
        let inside = layer_potentials(&nodes, &end, &[[0.01, 0.02], [1.0, 1.0]], false, 1).unwrap();
        let sum = |i: usize| {
            (0..40)
                .map(|j| at(&inside, &inside.double, i, j))
                .sum::<f64>()
        };
        assert!((sum(0) + 1.0).abs() < 1e-12 && sum(1).abs() < 1e-12);
    }

    #[test]
    fn threads_do_not_change_the_result() {
        let (nodes, end) = polygon(33, 1.0);
        let targets: Vec<Point> = (0..17).map(|k| [0.05 * k as f64 - 0.4, 0.3]).collect();
        let one = layer_potentials(&nodes, &end, &targets, false, 1).unwrap();
        for t in [2, 5, 64] {
            assert_eq!(
                layer_potentials(&nodes, &end, &targets, false, t).unwrap(),
                one
            );
        }
        // elements listed out of contour order (no node reuse) give the same columns
        let perm: Vec<usize> = (0..33).map(|k| (k * 7) % 33).collect();
        let pn: Vec<Point> = perm.iter().map(|&k| nodes[k]).collect();
        let inv: Vec<usize> = {
            let mut v = vec![0; 33];
            for (p, &k) in perm.iter().enumerate() {
                v[k] = p;
            }
            v
        };
        let pe: Vec<usize> = perm.iter().map(|&k| inv[end[k]]).collect();
        let shuffled = layer_potentials(&pn, &pe, &targets, false, 2).unwrap();
        for (p, &k) in perm.iter().enumerate() {
            for i in 0..17 {
                assert_eq!(
                    at(&shuffled, &shuffled.single, i, p),
                    at(&one, &one.single, i, k)
                );
                assert_eq!(
                    at(&shuffled, &shuffled.double, i, p),
                    at(&one, &one.double, i, k)
                );
            }
        }
    }

    #[test]
    fn rejects_bad_input() {
        let (nodes, end) = polygon(5, 1.0);
        let x = [[0.0, 0.0]];
        assert!(layer_potentials(&nodes, &end[..4], &x, false, 1).is_err());
        assert!(layer_potentials(&nodes, &[1, 2, 3, 4, 5], &x, false, 1).is_err());
        assert!(layer_potentials(&nodes, &[0, 2, 3, 4, 0], &x, false, 1).is_err());
        assert!(layer_potentials(&nodes, &end, &[[f64::NAN, 0.0]], false, 1).is_err());
        assert!(layer_potentials(&nodes, &end, &x, true, 1).is_err());
        let empty = layer_potentials(&nodes, &end, &[], false, 2).unwrap();
        assert_eq!((empty.m, empty.n, empty.single.len()), (0, 5, 0));
    }
}
