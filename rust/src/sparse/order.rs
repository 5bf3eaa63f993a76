//! SuperLU's fill-reducing order `MMD_AT_PLUS_A` (`get_perm_c.c`: the structure of
//! `A^T + A` without its diagonal, `at_plus_a`, ordered by Liu's multiple minimum degree,
//! `sparse/mmd.rs`), so that the eigensolver's factorisation needs no SuperLU call.
//!
//! SciPy's `spilu` and `splu` with `permc_spec="MMD_AT_PLUS_A"` and
//! `options={"SymmetricMode": True}` return this order as it is (`sp_preorder`
//! post-orders the column elimination tree only when `SymmetricMode` is off, and the
//! factorisation does not change `perm_c`): [`minimum_degree_order`] gives the same
//! permutation for the same compressed sparse column pattern, provided that pattern is in
//! SciPy's canonical form (sorted row indices, no duplicates), as `spilu` makes it.

use super::mmd::{genmmd, Ix};
use crate::{Error, Result};

/// Bound of the order and of the structure of `A^T + A` (SuperLU's `maxint`, `2^31 - 1`).
const LIMIT: usize = 2_147_483_647;

/// Checks an `n x n` compressed sparse column pattern: `indptr` of `n + 1` non-decreasing
/// entries from 0 to `indices.len()`, row indices below `n`.
fn check_pattern(n: usize, indptr: &[usize], indices: &[usize]) -> Result<()> {
    if indptr.len() != n.saturating_add(1) {
        return Err(Error::input(format!(
            "minimum degree order: indptr has {} entries, expected n + 1 = {}",
            indptr.len(),
            n.saturating_add(1)
        )));
    }
    if indptr[0] != 0 || indptr[n] != indices.len() {
        return Err(Error::input(
            "minimum degree order: indptr does not span the row indices",
        ));
    }
    if indptr.windows(2).any(|w| w[0] > w[1]) {
        return Err(Error::input(
            "minimum degree order: indptr is not non-decreasing",
        ));
    }
    if indices.iter().any(|&i| i >= n) {
        return Err(Error::input("minimum degree order: row index out of range"));
    }
    // SuperLU's 32-bit integers: n and the 2 nnz entries of A^T + A below 2^31 - 1
    if n >= LIMIT || indices.len() >= LIMIT / 2 {
        return Err(Error::input(format!(
            "minimum degree order: {n} rows and {} entries are too many (at most {} and {})",
            indices.len(),
            LIMIT - 1,
            LIMIT / 2 - 1
        )));
    }
    Ok(())
}

/// SuperLU's `at_plus_a`: the pattern of `A^T + A` without the diagonal, column by column:
/// column `j` lists the rows of `A`'s column `j` in their stored order, then the columns
/// of `A`'s row `j` in increasing order, each row once. Returns `(colptr, rowind)` (the
/// pattern is checked and small enough for [`Ix`]).
fn at_plus_a(n: usize, indptr: &[usize], indices: &[usize]) -> (Vec<Ix>, Vec<Ix>) {
    // T = A^T by columns (row j of A, in increasing column order)
    let mut tptr = vec![0 as Ix; n + 1];
    for &i in indices {
        tptr[i + 1] += 1;
    }
    for i in 0..n {
        tptr[i + 1] += tptr[i];
    }
    let mut fill = tptr[..n].to_vec();
    let mut tind = vec![0 as Ix; indices.len()];
    for j in 0..n {
        for &i in &indices[indptr[j]..indptr[j + 1]] {
            tind[fill[i] as usize] = j as Ix;
            fill[i] += 1;
        }
    }
    drop(fill);
    let mut marker = vec![Ix::MAX; n];
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowind: Vec<Ix> = Vec::with_capacity(2 * indices.len());
    colptr.push(0);
    for j in 0..n {
        let jj = j as Ix;
        marker[j] = jj; // no diagonal
        for &k in &indices[indptr[j]..indptr[j + 1]] {
            if marker[k] != jj {
                marker[k] = jj;
                rowind.push(k as Ix);
            }
        }
        for &k in &tind[tptr[j] as usize..tptr[j + 1] as usize] {
            if marker[k as usize] != jj {
                marker[k as usize] = jj;
                rowind.push(k);
            }
        }
        colptr.push(rowind.len() as Ix);
    }
    (colptr, rowind)
}

/// SuperLU's `get_perm_c(MMD_AT_PLUS_A, ...)`: the position `perm_c[v]` at which each
/// row and column `v` of the `n x n` matrix with compressed sparse column pattern
/// (`indptr`, `indices`) is eliminated (the identity when `A^T + A` has no off-diagonal
/// entry).
///
/// # Errors
/// [`Error::input`] when the pattern is inconsistent (sizes, a decreasing `indptr`, a row
/// index `>= n`); nothing is allocated before these checks.
pub fn minimum_degree_positions(
    n: usize,
    indptr: &[usize],
    indices: &[usize],
) -> Result<Vec<usize>> {
    check_pattern(n, indptr, indices)?;
    let (colptr, rowind) = at_plus_a(n, indptr, indices);
    if rowind.is_empty() {
        return Ok((0..n).collect());
    }
    let positions = genmmd(n as Ix, colptr, rowind);
    Ok(positions.into_iter().map(|p| p as usize).collect())
}

/// The elimination order `order[k]` (the row and column eliminated `k`-th, the inverse
/// of [`minimum_degree_positions`]; `numpy.argsort(perm_c)` of SciPy's SuperLU objects),
/// as [`super::factor::ldl_numeric`] takes it.
///
/// # Errors
/// As [`minimum_degree_positions`].
pub fn minimum_degree_order(n: usize, indptr: &[usize], indices: &[usize]) -> Result<Vec<usize>> {
    let positions = minimum_degree_positions(n, indptr, indices)?;
    let mut order = vec![0usize; n];
    for (v, &p) in positions.iter().enumerate() {
        order[p] = v;
    }
    Ok(order)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CSC pattern (both triangles, with the diagonal) of an undirected graph.
    fn pattern(n: usize, edges: &[(usize, usize)]) -> (Vec<usize>, Vec<usize>) {
        let mut cols = vec![vec![]; n];
        for (j, c) in cols.iter_mut().enumerate() {
            c.push(j);
        }
        for &(a, b) in edges {
            cols[a].push(b);
            cols[b].push(a);
        }
        let mut indptr = vec![0];
        let mut indices = vec![];
        for mut c in cols {
            c.sort_unstable();
            c.dedup();
            indices.extend(c);
            indptr.push(indices.len());
        }
        (indptr, indices)
    }

    /// The edges of an `nx` x `ny` grid graph, vertex `v = i * ny + j` (the same edge
    /// order as the loops the tests were written with).
    fn grid_edges(nx: usize, ny: usize) -> Vec<(usize, usize)> {
        let mut edges = vec![];
        for i in 0..nx {
            for j in 0..ny {
                let v = i * ny + j;
                if j + 1 < ny {
                    edges.push((v, v + 1));
                }
                if i + 1 < nx {
                    edges.push((v, v + ny));
                }
            }
        }
        edges
    }

    fn is_permutation(p: &[usize]) -> bool {
        let mut seen = vec![false; p.len()];
        p.iter()
            .all(|&v| v < p.len() && !std::mem::replace(&mut seen[v], true))
    }

    /// Fill of the Cholesky factor of the pattern in `order` (symbolic elimination).
    fn fill(n: usize, edges: &[(usize, usize)], order: &[usize]) -> usize {
        let mut pos = vec![0; n];
        for (k, &v) in order.iter().enumerate() {
            pos[v] = k;
        }
        let mut adj = vec![std::collections::BTreeSet::new(); n];
        for &(a, b) in edges {
            adj[pos[a]].insert(pos[b]);
            adj[pos[b]].insert(pos[a]);
        }
        let mut total = 0;
        for k in 0..n {
            let higher: Vec<usize> = adj[k].iter().copied().filter(|&j| j > k).collect();
            total += higher.len();
            for &a in &higher {
                for &b in &higher {
                    if a != b {
                        adj[a].insert(b);
                    }
                }
            }
        }
        total
    }

    #[test]
    fn at_plus_a_symmetrises_without_the_diagonal() {
        // A = [[1, 0, 1], [1, 1, 0], [0, 0, 1]] by columns: col 0 rows {0, 1}, col 1 {1},
        // col 2 {0, 2}
        let (p, r) = at_plus_a(3, &[0, 2, 3, 5], &[0, 1, 1, 0, 2]);
        let (p, r): (Vec<usize>, Vec<usize>) = (
            p.iter().map(|&x| x as usize).collect(),
            r.iter().map(|&x| x as usize).collect(),
        );
        assert_eq!(p, [0, 2, 3, 4]);
        assert_eq!(r, [1, 2, 0, 0]);
    }

    #[test]
    fn a_star_eliminates_the_leaves_first() {
        // the star's centre 0 has degree 4; the leaves have degree 1, the lowest
        let (p, i) = pattern(5, &[(0, 1), (0, 2), (0, 3), (0, 4)]);
        let order = minimum_degree_order(5, &p, &i).unwrap();
        assert!(is_permutation(&order));
        // the leaves in one round of multiple elimination, then the centre
        assert_eq!(order, [4, 3, 2, 1, 0]);
        assert_eq!(order[4], 0, "{order:?}");
        assert_eq!(fill(5, &[(0, 1), (0, 2), (0, 3), (0, 4)], &order), 4);
    }

    #[test]
    fn a_path_and_a_cycle_are_ordered_without_fill() {
        let path: Vec<(usize, usize)> = (0..9).map(|i| (i, i + 1)).collect();
        let (p, i) = pattern(10, &path);
        let order = minimum_degree_order(10, &p, &i).unwrap();
        assert!(is_permutation(&order));
        assert_eq!(fill(10, &path, &order), 9);
        // the two ends (degree 1) go first: the last listed (9) before 0
        assert_eq!(&order[..2], &[9, 0]);
        let mut cycle = path.clone();
        cycle.push((9, 0));
        let (p, i) = pattern(10, &cycle);
        let order = minimum_degree_order(10, &p, &i).unwrap();
        assert!(is_permutation(&order));
        // a cycle fills one entry per eliminated node but the last two
        assert_eq!(fill(10, &cycle, &order), 10 + 7);
    }

    #[test]
    fn a_grid_is_ordered_with_less_fill_than_its_natural_order() {
        let k = 12;
        let edges = grid_edges(k, k);
        let n = k * k;
        let (p, i) = pattern(n, &edges);
        let order = minimum_degree_order(n, &p, &i).unwrap();
        assert!(is_permutation(&order));
        let natural: Vec<usize> = (0..n).collect();
        let (f_mmd, f_nat) = (fill(n, &edges, &order), fill(n, &edges, &natural));
        assert!(f_mmd * 10 < f_nat * 8, "{f_mmd} vs {f_nat}");
        // the corners (degree 2) are eliminated first
        assert!([0, k - 1, n - k, n - 1].contains(&order[0]));
    }

    #[test]
    fn a_grid_is_ordered_as_superlus_genmmd() {
        // the 7 x 5 grid (v = 5 i + j): the order of SuperLU's own mmd.c (get_perm_c's
        // MMD_AT_PLUS_A on this pattern, compiled alone; argsort of its perm_c)
        let (nx, ny) = (7, 5);
        let edges = grid_edges(nx, ny);
        let (p, i) = pattern(nx * ny, &edges);
        let superlu = [
            34, 30, 4, 0, 29, 25, 3, 1, 32, 19, 15, 9, 5, 8, 6, 28, 26, 22, 12, 33, 24, 10, 18, 16,
            23, 11, 31, 27, 2, 7, 14, 13, 17, 20, 21,
        ];
        assert_eq!(minimum_degree_order(nx * ny, &p, &i).unwrap(), superlu);
    }

    #[test]
    fn isolated_nodes_and_cliques() {
        // no off-diagonal entry: the identity
        let (p, i) = pattern(4, &[]);
        assert_eq!(minimum_degree_order(4, &p, &i).unwrap(), [0, 1, 2, 3]);
        assert_eq!(minimum_degree_order(1, &[0, 1], &[0]).unwrap(), [0]);
        assert_eq!(minimum_degree_order(1, &[0, 0], &[]).unwrap(), [0]);
        assert!(minimum_degree_order(0, &[0], &[]).unwrap().is_empty());
        // isolated nodes first (the last listed first), then the rest
        let (p, i) = pattern(5, &[(1, 3)]);
        let order = minimum_degree_order(5, &p, &i).unwrap();
        assert_eq!(&order[..3], &[4, 2, 0]);
        assert!(is_permutation(&order));
        // a clique is one supernode: its nodes are numbered in increasing order after
        // the first eliminated
        let clique: Vec<(usize, usize)> = (0..6)
            .flat_map(|a| (a + 1..6).map(move |b| (a, b)))
            .collect();
        let (p, i) = pattern(6, &clique);
        let order = minimum_degree_order(6, &p, &i).unwrap();
        assert!(is_permutation(&order));
        let mut rest = order[1..].to_vec();
        rest.sort_unstable();
        assert_eq!(rest, order[1..].to_vec());
    }

    #[test]
    fn an_unsymmetric_pattern_is_symmetrised() {
        // only the upper triangle of a path stored: the same order as the full pattern
        let path: Vec<(usize, usize)> = (0..7).map(|i| (i, i + 1)).collect();
        let (p, i) = pattern(8, &path);
        let full = minimum_degree_order(8, &p, &i).unwrap();
        let mut up_p = vec![0];
        let mut up_i = vec![];
        for j in 0..8 {
            if j > 0 {
                up_i.push(j - 1);
            }
            up_i.push(j);
            up_p.push(up_i.len());
        }
        assert_eq!(minimum_degree_order(8, &up_p, &up_i).unwrap(), full);
    }

    #[test]
    fn rejects_bad_patterns() {
        assert!(minimum_degree_order(2, &[0, 1], &[0]).is_err());
        assert!(minimum_degree_order(2, &[1, 1, 1], &[0]).is_err());
        assert!(minimum_degree_order(2, &[0, 2, 1], &[0, 1]).is_err());
        assert!(minimum_degree_order(2, &[0, 1, 2], &[0, 2]).is_err());
        assert!(minimum_degree_order(2, &[0, 1, 3], &[0, 1]).is_err());
        assert!(minimum_degree_order(usize::MAX, &[0], &[]).is_err());
    }
}
