//! Solves with a sparse `L D L^T` factorisation, many right-hand sides at a time (the
//! Python package's eigensolver, `_eigensolver.py`, orders with [`order`], SuperLU's
//! minimum degree ported to Rust, factorises with [`factor::ldl_numeric`] and solves
//! here).
//!
//! The factor `L` is unit lower triangular in compressed sparse column form (`indptr`,
//! `indices`, `data`: column `j` holds the rows `indices[indptr[j]..indptr[j + 1]]`;
//! entries on or above the diagonal are ignored, so SuperLU's `L` with its explicit unit
//! diagonal is taken as it is) and `D` is a diagonal. The right-hand sides are the `m`
//! columns of a row-major `n x m` block: every entry of the factor is read once per
//! triangular solve for the whole block, and each step is a short `axpy` over the `m`
//! columns. The columns are independent: a block with enough work is split into column
//! ranges solved on [`parallel::max_threads`] threads, with results that do not depend on
//! the number of threads.

pub mod factor;
mod mmd;
pub mod order;

use crate::parallel;
use crate::{Error, Result};

/// Work (`nnz(L) * columns`) below which a block is solved on one thread, and per thread.
const MIN_WORK_PER_THREAD: usize = 1 << 22;

/// Checks the factor's arrays (sizes, monotone `indptr`, row indices `< n`) and returns
/// `n`.
fn check(indptr: &[usize], indices: &[usize], data: &[f64], d: &[f64]) -> Result<usize> {
    let n = d.len();
    if indptr.len() != n + 1 {
        return Err(Error::input(format!(
            "LDL factor: indptr has {} entries, expected n + 1 = {}",
            indptr.len(),
            n + 1
        )));
    }
    if indices.len() != data.len() || indptr[n] != indices.len() || indptr[0] != 0 {
        return Err(Error::input(
            "LDL factor: indptr, indices and data do not describe one matrix",
        ));
    }
    if indptr.windows(2).any(|w| w[0] > w[1]) {
        return Err(Error::input("LDL factor: indptr is not non-decreasing"));
    }
    if indices.iter().any(|&i| i >= n) {
        return Err(Error::input("LDL factor: row index out of range"));
    }
    if d.iter().any(|&x| x == 0.0 || !x.is_finite()) {
        return Err(Error::input("LDL factor: zero or non-finite pivot in D"));
    }
    Ok(n)
}

/// `y <- (L D L^T)^-1 y` for one vector.
fn solve_vector(indptr: &[usize], indices: &[usize], data: &[f64], d: &[f64], y: &mut [f64]) {
    let n = d.len();
    for j in 0..n {
        let zj = y[j];
        if zj != 0.0 {
            for (&i, &l) in indices[indptr[j]..indptr[j + 1]]
                .iter()
                .zip(&data[indptr[j]..indptr[j + 1]])
            {
                if i > j {
                    y[i] -= l * zj;
                }
            }
        }
    }
    for (a, &dj) in y.iter_mut().zip(d) {
        *a /= dj;
    }
    for i in (0..n).rev() {
        let mut s = y[i];
        for (&r, &l) in indices[indptr[i]..indptr[i + 1]]
            .iter()
            .zip(&data[indptr[i]..indptr[i + 1]])
        {
            if r > i {
                s -= l * y[r];
            }
        }
        y[i] = s;
    }
}

/// `y <- (L D L^T)^-1 y` for one row-major `n x m` block (`m >= 1`).
fn solve_block(
    indptr: &[usize],
    indices: &[usize],
    data: &[f64],
    d: &[f64],
    y: &mut [f64],
    m: usize,
) {
    if m == 1 {
        return solve_vector(indptr, indices, data, d, y);
    }
    let n = d.len();
    // L z = y, column by column: z_j is final once reached, then scattered below
    for j in 0..n {
        let (head, tail) = y.split_at_mut((j + 1) * m);
        let zj = &head[j * m..];
        for p in indptr[j]..indptr[j + 1] {
            let i = indices[p];
            if i <= j {
                continue;
            }
            let l = data[p];
            let yi = &mut tail[(i - j - 1) * m..(i - j) * m];
            for (a, &b) in yi.iter_mut().zip(zj) {
                *a -= l * b;
            }
        }
    }
    // D
    for (row, &dj) in y.chunks_exact_mut(m).zip(d) {
        for a in row {
            *a /= dj; // as for one vector: a column's result does not depend on the block
        }
    }
    // L^T x = z: row i of L^T is column i of L (rows below i, already final)
    for i in (0..n).rev() {
        let (head, tail) = y.split_at_mut((i + 1) * m);
        let xi = &mut head[i * m..];
        for p in indptr[i]..indptr[i + 1] {
            let r = indices[p];
            if r <= i {
                continue;
            }
            let l = data[p];
            let xr = &tail[(r - i - 1) * m..(r - i) * m];
            for (a, &b) in xi.iter_mut().zip(xr) {
                *a -= l * b;
            }
        }
    }
}

/// A validated `L D L^T` factor (see the module documentation).
#[derive(Debug, Clone)]
pub struct LdlFactor {
    indptr: Vec<usize>,
    indices: Vec<usize>,
    data: Vec<f64>,
    d: Vec<f64>,
}

impl LdlFactor {
    /// The factor with unit lower triangular `L` in compressed sparse column form and
    /// the diagonal `d`.
    ///
    /// # Errors
    /// [`Error::input`] when the arrays are inconsistent (sizes, a decreasing `indptr`, a
    /// row index `>= n`) or a pivot of `d` is zero or not finite.
    pub fn new(
        indptr: Vec<usize>,
        indices: Vec<usize>,
        data: Vec<f64>,
        d: Vec<f64>,
    ) -> Result<Self> {
        check(&indptr, &indices, &data, &d)?;
        Ok(LdlFactor {
            indptr,
            indices,
            data,
            d,
        })
    }

    /// The order `n`.
    pub fn n(&self) -> usize {
        self.d.len()
    }

    /// Stored entries of `L` (with its unit diagonal when that is stored).
    pub fn nnz(&self) -> usize {
        self.indices.len()
    }

    /// `(L D L^T)^-1 B` for the row-major `n x m` block `b` (`b.len() == n * m`), in
    /// place.
    ///
    /// # Errors
    /// [`Error::input`] when `b` is not `n x m`.
    pub fn solve(&self, b: &mut [f64], m: usize) -> Result<()> {
        let n = self.n();
        if b.len() != n * m {
            return Err(Error::input(format!(
                "LDL factor: the right-hand sides have {} entries, expected {n} x {m}",
                b.len()
            )));
        }
        if n == 0 || m == 0 {
            return Ok(());
        }
        let (indptr, indices, data, d) = (
            &self.indptr[..],
            &self.indices[..],
            &self.data[..],
            &self.d[..],
        );
        let work = indices.len().saturating_mul(m);
        let threads = parallel::worker_threads(work, 2 * MIN_WORK_PER_THREAD).min(m);
        if threads <= 1 {
            solve_block(indptr, indices, data, d, b, m);
            return Ok(());
        }
        // column ranges, each gathered into its own row-major block
        let bounds = parallel::chunk_bounds(m, threads, |c| c);
        let src: &[f64] = b;
        let parts = parallel::map_chunks(&bounds, |cols| {
            let mc = cols.len();
            let mut part = Vec::with_capacity(n * mc);
            for row in src.chunks_exact(m) {
                part.extend_from_slice(&row[cols.clone()]);
            }
            if mc > 0 {
                solve_block(indptr, indices, data, d, &mut part, mc);
            }
            part
        });
        for (w, part) in bounds.windows(2).zip(parts) {
            let mc = w[1] - w[0];
            if mc == 0 {
                continue;
            }
            for (row, prow) in b.chunks_exact_mut(m).zip(part.chunks_exact(mc)) {
                row[w[0]..w[1]].copy_from_slice(prow);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `L D L^T x` for a dense check.
    fn apply(
        indptr: &[usize],
        indices: &[usize],
        data: &[f64],
        d: &[f64],
        x: &[f64],
        m: usize,
    ) -> Vec<f64> {
        let n = d.len();
        // y = L^T x
        let mut y = x.to_vec();
        for j in 0..n {
            for p in indptr[j]..indptr[j + 1] {
                let i = indices[p];
                if i > j {
                    for c in 0..m {
                        y[j * m + c] += data[p] * x[i * m + c];
                    }
                }
            }
        }
        for j in 0..n {
            for c in 0..m {
                y[j * m + c] *= d[j];
            }
        }
        // z = L y
        let mut z = y.clone();
        for j in 0..n {
            for p in indptr[j]..indptr[j + 1] {
                let i = indices[p];
                if i > j {
                    for c in 0..m {
                        z[i * m + c] += data[p] * y[j * m + c];
                    }
                }
            }
        }
        z
    }

    #[test]
    fn solves_and_ignores_the_diagonal() {
        // L = [[1,0,0,0],[.5,1,0,0],[0,-.25,1,0],[.1,0,.3,1]] with explicit unit diagonal
        let indptr = [0, 3, 5, 7, 8];
        let indices = [0, 1, 3, 1, 2, 2, 3, 3];
        let data = [1.0, 0.5, 0.1, 1.0, -0.25, 1.0, 0.3, 1.0];
        let d = [2.0, 3.0, 0.5, 4.0];
        let m = 3;
        let x: Vec<f64> = (0..12).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut b = apply(&indptr, &indices, &data, &d, &x, m);
        let f = LdlFactor::new(indptr.to_vec(), indices.to_vec(), data.to_vec(), d.to_vec());
        f.unwrap().solve(&mut b, m).unwrap();
        for (a, e) in b.iter().zip(&x) {
            assert!((a - e).abs() < 1e-12, "{a} vs {e}");
        }
    }

    #[test]
    fn rejects_bad_factors() {
        let f = |p: &[usize], i: &[usize], x: &[f64], d: &[f64]| {
            LdlFactor::new(p.to_vec(), i.to_vec(), x.to_vec(), d.to_vec())
        };
        assert!(f(&[0, 1], &[0], &[1.0], &[1.0, 1.0]).is_err());
        assert!(f(&[0, 1, 1], &[5], &[1.0], &[1.0, 1.0]).is_err());
        assert!(f(&[0, 1, 0], &[1], &[1.0], &[1.0, 1.0]).is_err());
        assert!(f(&[0, 0, 0], &[], &[], &[1.0, 0.0]).is_err());
        let ok = f(&[0, 0, 0], &[], &[], &[1.0, 1.0]).unwrap();
        assert!(ok.solve(&mut [1.0; 2], 3).is_err());
        let mut b = [2.0, 4.0];
        ok.solve(&mut b, 1).unwrap();
        assert_eq!(b, [2.0, 4.0]);
    }
}
