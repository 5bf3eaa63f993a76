//! The numeric `L D L^T` factorisation of a sparse symmetric matrix in a given order
//! (Davis's up-looking algorithm: elimination tree and column counts, then one sparse
//! triangular solve per row of `L`), without pivoting.
//!
//! The package's eigensolver orders `L - sigma M` with SuperLU's minimum degree
//! ([`super::order`]) and factorises here: the matrices of triangle meshes fill little (about 7 entries per row
//! of `L`), so the factorisation is a few flops per entry, where SuperLU's supernodal LU
//! of the same matrix in the same order spends most of its time in set-up.

use super::LdlFactor;
use crate::{Error, Result};

/// Sentinel of the elimination tree (no parent).
const NONE: usize = usize::MAX;

/// Checks an `n x n` compressed sparse column matrix.
fn check_csc(n: usize, indptr: &[usize], indices: &[usize], data: &[f64]) -> Result<()> {
    if indptr.len() != n + 1 || indptr[0] != 0 || indptr[n] != indices.len() {
        return Err(Error::input(
            "LDL factorisation: indptr does not describe n columns",
        ));
    }
    if indices.len() != data.len() {
        return Err(Error::input(
            "LDL factorisation: indices and data differ in length",
        ));
    }
    if indptr.windows(2).any(|w| w[0] > w[1]) {
        return Err(Error::input(
            "LDL factorisation: indptr is not non-decreasing",
        ));
    }
    if indices.iter().any(|&i| i >= n) {
        return Err(Error::input("LDL factorisation: row index out of range"));
    }
    if data.iter().any(|x| !x.is_finite()) {
        return Err(Error::input("LDL factorisation: non-finite entry"));
    }
    Ok(())
}

/// `A[perm][:, perm] = L D L^T` for a symmetric `A` given in compressed sparse column form
/// with both triangles stored (only the entries `A[i][j]` with `perm`-position of `i` at
/// most that of `j` are read, so one triangle of the permuted matrix suffices), and the
/// order `perm[new] = old`.
///
/// # Errors
/// [`Error::input`] when the arrays are inconsistent, `perm` is not a permutation, or a
/// pivot is not positive (the matrix is not positive definite to working precision).
pub fn ldl_numeric(
    n: usize,
    indptr: &[usize],
    indices: &[usize],
    data: &[f64],
    perm: &[usize],
) -> Result<LdlFactor> {
    check_csc(n, indptr, indices, data)?;
    let mut pinv = vec![NONE; n];
    if perm.len() != n {
        return Err(Error::input(
            "LDL factorisation: the order has the wrong length",
        ));
    }
    for (k, &p) in perm.iter().enumerate() {
        if p >= n || pinv[p] != NONE {
            return Err(Error::input(
                "LDL factorisation: the order is not a permutation",
            ));
        }
        pinv[p] = k;
    }
    // symbolic: elimination tree and column counts (Davis, LDL)
    let mut parent = vec![NONE; n];
    let mut flag = vec![NONE; n];
    let mut lnz = vec![0usize; n];
    for k in 0..n {
        flag[k] = k;
        let col = perm[k];
        for &r in &indices[indptr[col]..indptr[col + 1]] {
            let mut i = pinv[r];
            if i >= k {
                continue;
            }
            while flag[i] != k {
                if parent[i] == NONE {
                    parent[i] = k;
                }
                lnz[i] += 1;
                flag[i] = k;
                i = parent[i];
            }
        }
    }
    let mut lp = vec![0usize; n + 1];
    for k in 0..n {
        lp[k + 1] = lp[k] + lnz[k];
    }
    let nnz = lp[n];
    let mut li = vec![0usize; nnz];
    let mut lx = vec![0.0f64; nnz];
    let mut d = vec![0.0f64; n];
    let mut y = vec![0.0f64; n];
    let mut pattern = vec![0usize; n];
    lnz.iter_mut().for_each(|c| *c = 0);
    flag.iter_mut().for_each(|f| *f = NONE);
    for k in 0..n {
        // y = A[0..=k, k] (permuted), and the pattern of row k of L
        let mut top = n;
        flag[k] = k;
        let col = perm[k];
        for p in indptr[col]..indptr[col + 1] {
            let mut i = pinv[indices[p]];
            if i > k {
                continue;
            }
            y[i] += data[p];
            let mut len = 0;
            while flag[i] != k {
                pattern[len] = i;
                len += 1;
                flag[i] = k;
                i = parent[i];
            }
            while len > 0 {
                len -= 1;
                top -= 1;
                pattern[top] = pattern[len];
            }
        }
        d[k] = y[k];
        y[k] = 0.0;
        for &i in &pattern[top..n] {
            let yi = y[i];
            y[i] = 0.0;
            let (p0, p1) = (lp[i], lp[i] + lnz[i]);
            for p in p0..p1 {
                y[li[p]] -= lx[p] * yi;
            }
            let l_ki = yi / d[i];
            d[k] -= l_ki * yi;
            li[p1] = k;
            lx[p1] = l_ki;
            lnz[i] += 1;
        }
        if !(d[k] > 0.0 && d[k].is_finite()) {
            return Err(Error::input(format!(
                "LDL factorisation: pivot {k} is {} (not positive definite)",
                d[k]
            )));
        }
    }
    LdlFactor::new(lp, li, lx, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 5-point Laplacian of an `nx x ny` grid plus `shift` on the diagonal (CSC, both
    /// triangles).
    fn grid(nx: usize, ny: usize, shift: f64) -> (usize, Vec<usize>, Vec<usize>, Vec<f64>) {
        let n = nx * ny;
        let (mut ptr, mut idx, mut val) = (vec![0], Vec::new(), Vec::new());
        for j in 0..n {
            let (x, y) = (j % nx, j / nx);
            let mut col = vec![(j, 4.0 + shift)];
            if x > 0 {
                col.push((j - 1, -1.0));
            }
            if x + 1 < nx {
                col.push((j + 1, -1.0));
            }
            if y > 0 {
                col.push((j - nx, -1.0));
            }
            if y + 1 < ny {
                col.push((j + nx, -1.0));
            }
            col.sort_by_key(|e| e.0);
            for (i, v) in col {
                idx.push(i);
                val.push(v);
            }
            ptr.push(idx.len());
        }
        (n, ptr, idx, val)
    }

    fn matvec(n: usize, ptr: &[usize], idx: &[usize], val: &[f64], x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; n];
        for j in 0..n {
            for p in ptr[j]..ptr[j + 1] {
                y[idx[p]] += val[p] * x[j];
            }
        }
        y
    }

    /// A fixed pseudo-random permutation of `0..n`.
    fn shuffled(n: usize) -> Vec<usize> {
        let mut p: Vec<usize> = (0..n).collect();
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for i in (1..n).rev() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            p.swap(i, (state % (i as u64 + 1)) as usize);
        }
        p
    }

    #[test]
    fn factorises_and_solves_a_grid_in_any_order() {
        let (n, ptr, idx, val) = grid(9, 7, 1e-3);
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).cos()).collect();
        let b = matvec(n, &ptr, &idx, &val, &x);
        let natural: Vec<usize> = (0..n).collect();
        for perm in [natural, shuffled(n)] {
            let f = ldl_numeric(n, &ptr, &idx, &val, &perm).unwrap();
            // (A[perm][:, perm]) z = b[perm], x[perm] = z
            let mut z: Vec<f64> = perm.iter().map(|&p| b[p]).collect();
            f.solve(&mut z, 1).unwrap();
            for (k, &p) in perm.iter().enumerate() {
                assert!((z[k] - x[p]).abs() < 1e-9, "{} vs {}", z[k], x[p]);
            }
        }
    }

    #[test]
    fn rejects_indefinite_and_bad_input() {
        let (n, ptr, idx, mut val) = grid(4, 4, 0.0);
        let natural: Vec<usize> = (0..n).collect();
        assert!(ldl_numeric(n, &ptr, &idx, &val, &[0; 16]).is_err());
        assert!(ldl_numeric(n, &ptr, &idx, &val, &natural[..15]).is_err());
        assert!(ldl_numeric(n, &ptr[..n], &idx, &val, &natural).is_err());
        for (j, w) in ptr.windows(2).enumerate() {
            for p in w[0]..w[1] {
                if idx[p] == j {
                    val[p] = -1.0; // negative diagonal
                }
            }
        }
        let e = ldl_numeric(n, &ptr, &idx, &val, &natural).unwrap_err();
        assert!(e.to_string().contains("not positive definite"), "{e}");
    }
}
