//! Differential operators on a triangle mesh: the intrinsic Delaunay Laplacian with
//! intrinsic mollification (the Python package's default Laplacian, `operators.py`).
//!
//! This is the "tufted" Laplacian of Sharp and Crane, "A Laplacian for Nonmanifold
//! Triangle Meshes" (SGP 2020), for edge-manifold, consistently oriented meshes:
//!
//! 1. edge lengths of the mesh, then *intrinsic mollification*: every edge is lengthened
//!    by the smallest `eps >= 0` with which each triangle satisfies the triangle
//!    inequality with a slack of `delta = mollify_factor * mean edge length`
//!    ([`cover`]);
//! 2. the intrinsic *tufted cover*: the mesh and its mirror copy glued along the boundary,
//!    a closed surface on which the boundary edges can flip too ([`cover::Cover`]);
//! 3. intrinsic Delaunay flips from edge lengths only ([`delaunay`]);
//! 4. the cotangent Laplacian and the lumped (barycentric) mass of the intrinsic
//!    triangulation, both halved (the cover has every triangle twice).
//!
//! It reproduces `robust_laplacian.mesh_laplacian` (the authors' package, on
//! geometry-central's `buildTuftedLaplacian`, MIT licensed): same edge order, same
//! representative half-edges, same flip queue and tolerance, the same formulas in the
//! same order of operations, so that the same edges are flipped and the matrices agree to
//! round-off (bit for bit on the meshes of the tests). The implementation is our own.
//! Meshes it does not handle (an edge with more than two triangles, two triangles on the
//! same side of an edge, a repeated vertex in a triangle) are reported as
//! [`Unsupported`]: the Python package then calls `robust_laplacian`.
//!
//! The stiffness matrix `L` is returned with the package's sign and normalisation
//! (`L = -cotmatrix`, symmetric, off-diagonal entries `<= 0` up to the flip tolerance,
//! the diagonal set so that every row sums to exactly 0, summed in column order), `M` as
//! its diagonal. Units: `L` dimensionless, `M` in sketch units squared.

pub mod cover;
pub mod delaunay;

pub use cover::{Cover, Unsupported};
pub use delaunay::Weights;

use crate::geom::Point;
use crate::{Error, Result};

/// Mass of a vertex that belongs to no triangle, relative to the smallest mass of the
/// others (robust_laplacian's convention; its row of `L` is zero).
const UNUSED_MASS: f64 = 1e-3;

/// The intrinsic Laplacian `L` (CSR) and the lumped mass `M` of a mesh.
#[derive(Debug, Clone)]
pub struct IntrinsicLaplacian {
    /// Number of vertices (rows and columns of `L`).
    pub n: usize,
    /// CSR row pointers of `L` (`n + 1` entries).
    pub indptr: Vec<usize>,
    /// CSR column indices of `L`, sorted within each row; no stored zeros.
    pub indices: Vec<usize>,
    /// CSR values of `L` (dimensionless).
    pub data: Vec<f64>,
    /// Diagonal of the lumped mass matrix `M`, sketch units squared.
    pub mass: Vec<f64>,
    /// Intrinsic edge flips made on the cover.
    pub flips: usize,
    /// Length added to every edge by the mollification, sketch units.
    pub mollify_eps: f64,
    /// Edges of the cover (twice the mesh's interior edges plus its boundary edges).
    pub cover_edges: usize,
}

/// Either the operators or the reason the mesh is left to the reference package.
pub type Outcome = std::result::Result<IntrinsicLaplacian, Unsupported>;

/// The intrinsic Delaunay Laplacian and lumped mass of a triangle mesh (see the module
/// documentation).
///
/// # Arguments
/// - `vertices`: sketch units;
/// - `triangles`: vertex indices (orientation: consistent, either way);
/// - `mollify_factor`: the slack of the mollification relative to the mean edge length
///   (`>= 0`; 0: no mollification).
///
/// # Errors
/// [`Error::input`] for a non-finite coordinate, an index out of range or a
/// `mollify_factor` that is negative or not finite; `Ok(Err(_))` for a mesh this
/// implementation does not handle ([`Unsupported`]).
pub fn intrinsic_laplacian(
    vertices: &[Point],
    triangles: &[[usize; 3]],
    mollify_factor: f64,
) -> Result<Outcome> {
    if !(mollify_factor.is_finite() && mollify_factor >= 0.0) {
        return Err(Error::input(format!(
            "mollify_factor: expected a number >= 0, got {mollify_factor}"
        )));
    }
    let n = vertices.len();
    if let Some(i) = vertices
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(Error::input(format!(
            "vertex {i} has a non-finite coordinate"
        )));
    }
    if let Some(f) = triangles.iter().position(|t| t.iter().any(|&v| v >= n)) {
        return Err(Error::input(format!(
            "triangle {f} has a vertex index out of range (n = {n})"
        )));
    }
    if triangles.is_empty() {
        return Ok(Err(Unsupported::Empty));
    }
    let mut cover = match Cover::build(vertices, triangles, mollify_factor) {
        Ok(c) => c,
        Err(u) => return Ok(Err(u)),
    };
    let (flips, weights) = match delaunay::flip_to_delaunay(&mut cover) {
        Ok(k) => k,
        Err(u) => return Ok(Err(u)),
    };
    let mut used = vec![false; n];
    for t in triangles {
        for &v in t {
            used[v] = true;
        }
    }
    Ok(Ok(assemble(&cover, &weights, &used, flips)))
}

/// `L` and `M` of the (flipped) cover, halved.
fn assemble(c: &Cover, weights: &Weights, used: &[bool], flips: usize) -> IntrinsicLaplacian {
    let n = c.n_vertices;
    let ne = c.n_edges();
    // the ends and the weight of every edge, in edge order (self-edges only touch the
    // diagonal, which is recomputed from the row sums below)
    let mut ends: Vec<(u32, u32, f64)> = Vec::with_capacity(ne);
    let mut start = vec![0usize; n + 1];
    for e in 0..ne {
        let h = c.edge_he[e] as usize;
        let a = c.tail[h];
        let b = c.tail[c.next[h] as usize];
        if a != b {
            ends.push((a, b, weights.edge_weight(c, e)));
            start[a as usize + 1] += 1;
            start[b as usize + 1] += 1;
        }
    }
    // rows by a stable counting sort, then columns within each row
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut cursor = start.clone();
    let mut entries: Vec<(u32, f64)> = vec![(0, 0.0); 2 * ends.len()];
    for &(a, b, w) in &ends {
        entries[cursor[a as usize]] = (b, -w);
        cursor[a as usize] += 1;
        entries[cursor[b as usize]] = (a, -w);
        cursor[b as usize] += 1;
    }
    drop((cursor, ends));
    let mut indptr = Vec::with_capacity(n + 1);
    let mut indices = Vec::with_capacity(entries.len() / 2 + n);
    let mut data = Vec::with_capacity(entries.len() / 2 + n);
    indptr.push(0usize);
    for i in 0..n {
        let row = &mut entries[start[i]..start[i + 1]];
        row.sort_by_key(|&(j, _)| j); // stable: duplicates stay in edge order
                                      // duplicates summed in edge order, then the cover's factor 1/2
        let first = indices.len();
        let mut k = 0;
        while k < row.len() {
            let (j, mut v) = row[k];
            k += 1;
            while k < row.len() && row[k].0 == j {
                v += row[k].1;
                k += 1;
            }
            let v = 0.5 * v;
            if v != 0.0 {
                indices.push(j as usize);
                data.push(v);
            }
        }
        // exact zero row sum: the diagonal is minus the sum of the row, in column order
        let mut sum = 0.0;
        for &v in &data[first..] {
            sum += v;
        }
        let diag = 0.0 - sum;
        if diag != 0.0 {
            let at = first + indices[first..].partition_point(|&j| j < i);
            indices.insert(at, i);
            data.insert(at, diag);
        }
        indptr.push(indices.len());
    }

    let mut mass = vec![0.0; n];
    for (f, &a) in weights.area.iter().enumerate() {
        for v in c.face_vertices(f) {
            mass[v] += a / 3.0;
        }
    }
    for m in mass.iter_mut() {
        *m *= 0.5;
    }
    if used.iter().any(|&u| !u) {
        let smallest = mass
            .iter()
            .zip(used)
            .filter(|(_, &u)| u)
            .map(|(m, _)| m.abs())
            .fold(f64::INFINITY, f64::min);
        for (m, &u) in mass.iter_mut().zip(used) {
            if !u {
                *m = UNUSED_MASS * smallest;
            }
        }
    }
    IntrinsicLaplacian {
        n,
        indptr,
        indices,
        data,
        mass,
        flips,
        mollify_eps: c.mollify_eps,
        cover_edges: ne,
    }
}

#[cfg(test)]
mod tests;
