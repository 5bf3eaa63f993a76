//! Unit tests of the intrinsic Laplacian on small meshes with known answers.

// index loops read as the matrices they check
#![allow(clippy::needless_range_loop)]

use super::*;

/// Dense `L` of the result.
fn dense(l: &IntrinsicLaplacian) -> Vec<Vec<f64>> {
    let mut d = vec![vec![0.0; l.n]; l.n];
    for i in 0..l.n {
        for k in l.indptr[i]..l.indptr[i + 1] {
            d[i][l.indices[k]] += l.data[k];
        }
    }
    d
}

/// The extrinsic cotangent Laplacian (stiffness sign) and barycentric lumped mass.
fn cotan(v: &[Point], t: &[[usize; 3]]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let n = v.len();
    let mut l = vec![vec![0.0; n]; n];
    let mut m = vec![0.0; n];
    for tri in t {
        let [a, b, c] = tri.map(|i| v[i]);
        let a2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        for k in 0..3 {
            let (o, i, j) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
            let p = [v[i][0] - v[o][0], v[i][1] - v[o][1]];
            let q = [v[j][0] - v[o][0], v[j][1] - v[o][1]];
            let cot = (p[0] * q[0] + p[1] * q[1]) / a2;
            l[i][j] -= 0.5 * cot;
            l[j][i] -= 0.5 * cot;
            l[i][i] += 0.5 * cot;
            l[j][j] += 0.5 * cot;
            m[o] += a2 / 6.0;
        }
    }
    (l, m)
}

fn grid(nx: usize, ny: usize, h: f64) -> (Vec<Point>, Vec<[usize; 3]>) {
    let mut v = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            v.push([i as f64 * h, j as f64 * h * 0.75]);
        }
    }
    let id = |i: usize, j: usize| j * (nx + 1) + i;
    let mut t = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            // alternate the diagonals (a "union jack" pattern is Delaunay too)
            if (i + j) % 2 == 0 {
                t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            } else {
                t.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                t.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    (v, t)
}

fn build(v: &[Point], t: &[[usize; 3]], factor: f64) -> IntrinsicLaplacian {
    intrinsic_laplacian(v, t, factor)
        .expect("valid input")
        .expect("supported mesh")
}

fn max_abs_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn check_contract(l: &IntrinsicLaplacian) {
    let d = dense(l);
    for i in 0..l.n {
        let mut sum = 0.0;
        for k in l.indptr[i]..l.indptr[i + 1] {
            let j = l.indices[k];
            if k > l.indptr[i] {
                assert!(l.indices[k - 1] < j, "row {i}: columns not increasing");
            }
            if j != i {
                assert!(l.data[k] <= 1e-6, "positive off-diagonal L[{i}, {j}]");
                sum += l.data[k];
            }
            assert_eq!(d[i][j], d[j][i], "L not symmetric at ({i}, {j})");
        }
        assert_eq!(d[i][i], -sum, "row {i} does not sum to 0");
    }
}

#[test]
fn obtuse_triangle_flips_its_boundary_edge_in_the_cover() {
    let h = 0.1;
    let v = [[0.0, 0.0], [1.0, 0.0], [0.5, h]];
    let t = [[0, 1, 2]];
    let l = build(&v, &t, 0.0);
    assert_eq!(l.flips, 1);
    assert_eq!(l.mollify_eps, 0.0);
    check_contract(&l);
    // the flipped edge joins the apex to its mirror image (a self-edge of length 2 h):
    // two isosceles triangles (0, 2, 2') and (1, 2, 2'), each glued to itself
    let d = dense(&l);
    let want = [[h, 0.0, -h], [0.0, h, -h], [-h, -h, 2.0 * h]];
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                (d[i][j] - want[i][j]).abs() < 1e-14,
                "L[{i}][{j}] = {}",
                d[i][j]
            );
        }
    }
    let m_want = [h / 12.0, h / 12.0, h / 3.0];
    for i in 0..3 {
        assert!(
            (l.mass[i] - m_want[i]).abs() < 1e-15,
            "M[{i}] = {}",
            l.mass[i]
        );
    }
    // the extrinsic Laplacian has a positive weight on the obtuse edge
    let (c, _) = cotan(&v, &t);
    assert!(c[0][1] > 0.0);
}

#[test]
fn acute_triangle_is_the_cotan_laplacian() {
    let v = [[0.0, 0.0], [1.0, 0.0], [0.4, 0.8]];
    let t = [[0, 1, 2]];
    let l = build(&v, &t, 0.0);
    assert_eq!(l.flips, 0);
    let (c, m) = cotan(&v, &t);
    assert!(max_abs_diff(&dense(&l), &c) < 1e-14);
    for i in 0..3 {
        assert!((l.mass[i] - m[i]).abs() < 1e-15);
    }
}

#[test]
fn regular_grid_equals_cotan() {
    let (v, t) = grid(7, 5, 0.1);
    for factor in [0.0, 1e-3] {
        let l = build(&v, &t, factor);
        check_contract(&l);
        assert_eq!(l.flips, 0, "factor {factor}");
        // no triangle is near degenerate: the mollification adds nothing
        assert_eq!(l.mollify_eps, 0.0);
        let (c, m) = cotan(&v, &t);
        let err = max_abs_diff(&dense(&l), &c);
        assert!(err < 1e-13, "factor {factor}: |L - cotan| = {err}");
        for i in 0..v.len() {
            assert!((l.mass[i] - m[i]).abs() < 1e-15);
        }
    }
}

#[test]
fn non_delaunay_diagonal_is_flipped() {
    // a thin rhombus split along its long diagonal: both opposite angles are obtuse
    let v = [[-1.0, 0.0], [1.0, 0.0], [0.0, 0.3], [0.0, -0.3]];
    let t = [[0, 1, 2], [1, 0, 3]];
    let l = build(&v, &t, 0.0);
    // the interior edge flips on both sheets of the cover
    assert_eq!(l.flips, 2);
    check_contract(&l);
    let (c, m) = cotan(&v, &[[0, 3, 2], [1, 2, 3]]);
    assert!(max_abs_diff(&dense(&l), &c) < 1e-14);
    let total: f64 = l.mass.iter().sum();
    assert!((total - 0.6).abs() < 1e-15);
    for i in 0..4 {
        assert!((l.mass[i] - m[i]).abs() < 1e-15);
    }
}

#[test]
fn mollification_of_a_needle() {
    // a tiny angle opposite a short edge: Delaunay, but with a cotangent of 1e9
    let v = [[0.0, 0.0], [1.0, 0.0], [1.0, 1e-9]];
    let t = [[0, 1, 2]];
    let factor = 1e-3;
    let l = build(&v, &t, factor);
    check_contract(&l);
    let e = |a: usize, b: usize| ((v[a][0] - v[b][0]).powi(2) + (v[a][1] - v[b][1]).powi(2)).sqrt();
    let lengths = [e(0, 1), e(1, 2), e(2, 0)];
    let delta = factor * lengths.iter().sum::<f64>() / 3.0;
    let want = (0..3)
        .map(|k| lengths[k] - lengths[(k + 1) % 3] - lengths[(k + 2) % 3] + delta)
        .fold(0.0, f64::max);
    assert!(want > 0.5 * delta);
    assert!(
        (l.mollify_eps - want).abs() < 1e-15,
        "{} vs {want}",
        l.mollify_eps
    );
    // without mollification the weight of the short edge is cot(1e-9) / 2
    let raw = build(&v, &t, 0.0);
    let big = |l: &IntrinsicLaplacian| l.data.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
    assert!(big(&raw) > 1e8, "{}", big(&raw));
    assert!(big(&l) < 1e4, "{}", big(&l));
}

#[test]
fn unused_vertex_has_a_zero_row_and_a_small_mass() {
    let v = [[0.0, 0.0], [1.0, 0.0], [0.4, 0.8], [5.0, 5.0]];
    let l = build(&v, &[[0, 1, 2]], 0.0);
    assert_eq!(l.indptr[4] - l.indptr[3], 0);
    let smallest = l.mass[..3].iter().fold(f64::INFINITY, |a, &b| a.min(b));
    assert_eq!(l.mass[3], 1e-3 * smallest);
}

#[test]
fn unsupported_and_bad_meshes() {
    let v = [[0.0, 0.0], [1.0, 0.0], [0.5, 1.0], [0.5, -1.0], [0.5, 2.0]];
    // three triangles on one edge
    let t = [[0, 1, 2], [1, 0, 3], [0, 1, 4]];
    assert!(matches!(
        intrinsic_laplacian(&v, &t, 0.0),
        Ok(Err(Unsupported::NonManifoldEdge { .. }))
    ));
    // two triangles on the same side of an edge (inconsistent orientation)
    let t = [[0, 1, 2], [0, 1, 3]];
    assert!(matches!(
        intrinsic_laplacian(&v, &t, 0.0),
        Ok(Err(Unsupported::NonManifoldEdge { .. }))
    ));
    assert!(matches!(
        intrinsic_laplacian(&v, &[[0, 0, 1]], 0.0),
        Ok(Err(Unsupported::DegenerateTriangle { triangle: 0 }))
    ));
    assert!(matches!(
        intrinsic_laplacian(&v, &[], 0.0),
        Ok(Err(Unsupported::Empty))
    ));
    assert!(intrinsic_laplacian(&v, &[[0, 1, 9]], 0.0).is_err());
    assert!(intrinsic_laplacian(&v, &[[0, 1, 2]], -1.0).is_err());
    assert!(intrinsic_laplacian(&v, &[[0, 1, 2]], f64::NAN).is_err());
    assert!(intrinsic_laplacian(
        &[[f64::NAN, 0.0], [1.0, 0.0], [0.0, 1.0]],
        &[[0, 1, 2]],
        0.0
    )
    .is_err());
}

#[test]
fn clockwise_mesh_gives_the_same_operators() {
    let (v, t) = grid(4, 3, 0.25);
    let ccw = build(&v, &t, 1e-3);
    let cw: Vec<[usize; 3]> = t.iter().map(|&[a, b, c]| [a, c, b]).collect();
    let l = build(&v, &cw, 1e-3);
    assert!(max_abs_diff(&dense(&l), &dense(&ccw)) < 1e-14);
}
