//! The triangle mesh of a sketch shape (paper Sec. 5.1), in one pass.
//!
//! Input: the contours of the shape (closed rings, any orientation; inside is decided by
//! the even-odd rule over all of them) and the stroke samples, every one of which becomes
//! a mesh vertex. Output: vertices, counter-clockwise triangles, the vertex of every
//! stroke sample, the boundary loops.
//!
//! 1. [`pslg`]: the planar straight-line graph: contour crossings inserted (exact
//!    predicates of [`crate::intersections`]), vertices closer than the tolerance merged,
//!    segments split at the vertices that close to them, segments of even multiplicity
//!    dropped;
//! 2. [`cdt`]: the constrained Delaunay triangulation of that graph (spade, exact
//!    predicates), every face labelled inside or outside by the even-odd rule
//!    (combinatorially: the parity flips across every constraint edge);
//! 3. conforming feet: a boundary edge whose opposite angle is obtuse is split at the foot
//!    of the apex (the two new triangles have a right angle there), in rounds, so that no
//!    boundary angle exceeds 90 degrees and every cotangent weight of a boundary edge is
//!    non-negative, for about one vertex per stroke sample along the manifold fix's
//!    slivers (minimum-angle refinement would need triangles as small as the slivers are
//!    thin);
//! 4. optionally, Delaunay refinement (a minimum angle, a maximum area) of the inside
//!    faces, within a vertex budget and ignoring faces below a minimum area, so that it
//!    terminates with a proportionate vertex count on any input; then step 3 again.
//!
//! Everything runs in Rust on `f64` with exact predicates; nothing is printed.

pub mod cdt;
pub mod pslg;

use spade::Triangulation;

use crate::geom::{Point, Polyline};
use crate::{Error, Result};

/// Alternations of refinement and conforming feet at most.
const REFINE_PASSES: usize = 8;

/// Options of [`triangulate_shape`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeshOptions {
    /// Merge / split tolerance relative to the contours' bounding-box diagonal (never less
    /// than 1000 ulps of the largest coordinate).
    pub merge_tol: f64,
    /// Split boundary edges with an obtuse opposite angle at the apex's foot.
    pub conforming: bool,
    /// Rounds of conforming splits.
    pub max_conforming_rounds: usize,
    /// Minimum angle in degrees for quality refinement (`None`: no angle refinement).
    pub min_angle: Option<f64>,
    /// Maximum triangle area, sketch units squared (`None`: no area bound).
    pub max_area: Option<f64>,
    /// Faces smaller than this (sketch units squared) are not refined for their angles.
    pub min_area: Option<f64>,
    /// Vertex budget of the refinement (total vertices of the triangulation).
    pub max_vertices: usize,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            merge_tol: crate::tolerance::MESH_MERGE,
            conforming: true,
            max_conforming_rounds: 12,
            min_angle: None,
            max_area: None,
            min_area: None,
            max_vertices: usize::MAX,
        }
    }
}

/// Counters of a meshing run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshInfo {
    pub merged_points: usize,
    pub split_segments: usize,
    pub crossings: usize,
    pub dropped_segments: usize,
    /// Rounds of crossing insertion / merging / splitting of the PSLG.
    pub rounds: usize,
    pub conforming_points: usize,
    pub conforming_rounds: usize,
    /// Boundary edges with an obtuse opposite angle left at the end.
    pub obtuse_boundary_edges: usize,
    /// Vertices added by the quality refinement.
    pub steiner_points: usize,
    /// False when the refinement stopped at the vertex budget.
    pub refinement_complete: bool,
    /// Stroke samples that are not vertices of the mesh (outside the shape).
    pub outside_samples: usize,
}

/// A triangulated shape.
#[derive(Debug, Clone)]
pub struct ShapeMesh {
    pub vertices: Vec<Point>,
    /// Counter-clockwise.
    pub triangles: Vec<[u32; 3]>,
    /// For every stroke sample (strokes concatenated), its mesh vertex, or `u32::MAX`
    /// when the sample lies outside the shape.
    pub sample_vertex: Vec<u32>,
    /// Boundary loops, the mesh on their left.
    pub boundary_loops: Vec<Vec<u32>>,
    pub info: MeshInfo,
}

/// The merge tolerance in sketch units: `merge_tol` times the diagonal of the contours'
/// bounding box, at least 1000 ulps of their largest coordinate.
pub fn mesh_tolerance(contours: &[Polyline], merge_tol: f64) -> f64 {
    let diag = crate::geom::bbox_diagonal(contours);
    let scale = contours
        .iter()
        .flatten()
        .fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs()));
    crate::tolerance::mesh_tolerance(diag, scale, merge_tol)
}

/// Triangulate the region bounded by `contours` (even-odd) with every sample of
/// `strokes` as a vertex. See the module documentation.
pub fn triangulate_shape(
    contours: &[Polyline],
    strokes: &[Polyline],
    opts: &MeshOptions,
) -> Result<ShapeMesh> {
    let finite = |p: &Point| p[0].is_finite() && p[1].is_finite();
    if contours.iter().flatten().any(|p| !finite(p)) || strokes.iter().flatten().any(|p| !finite(p))
    {
        return Err(Error::input("NaN or infinite coordinates"));
    }
    if contours.iter().all(|c| c.is_empty()) {
        return Err(Error::input(
            "the shape has no contours: nothing to triangulate",
        ));
    }
    let tol = mesh_tolerance(contours, opts.merge_tol);
    if tol.is_nan() || tol <= 0.0 {
        return Err(Error::input(
            "the contours enclose no area: all contour points coincide",
        ));
    }
    let mut info = MeshInfo {
        refinement_complete: true,
        ..MeshInfo::default()
    };
    let prof = std::env::var_os("ALPHACONTOURS_PROFILE").is_some();
    let mut clock = std::time::Instant::now();
    let mut lap = |what: &str| {
        if prof {
            eprintln!("  mesh: {what} {:.4} s", clock.elapsed().as_secs_f64());
            clock = std::time::Instant::now();
        }
    };
    let samples: Vec<Point> = strokes.iter().flatten().copied().collect();
    let pslg = pslg::build_pslg(contours, &samples, tol, &mut info)?;
    lap("pslg");
    let mut tri = cdt::build_cdt(&pslg)?;
    lap("cdt");
    let mut inside = cdt::label_inside(&tri)?;
    lap("labels");
    if opts.conforming {
        inside = cdt::conform(&mut tri, inside, tol, opts.max_conforming_rounds, &mut info)?;
        lap("conforming");
    }
    if opts.min_angle.is_some() || opts.max_area.is_some() {
        // a foot inserted after the refinement can flip edges into a triangle that the
        // refinement would split again, and spade's refinement skips a triangle whose
        // circumcenter lies outside the shape (its centroid is inserted then):
        // alternate until neither adds a vertex
        for _ in 0..REFINE_PASSES {
            cdt::refine(&mut tri, opts, &mut info)?;
            lap("refine");
            inside = cdt::label_inside(&tri)?;
            let before = info.conforming_points + info.steiner_points;
            if opts.conforming {
                inside =
                    cdt::conform(&mut tri, inside, tol, opts.max_conforming_rounds, &mut info)?;
                lap("conforming");
            }
            if let Some(a) = opts.max_area {
                let added = cdt::split_large(&mut tri, &inside, a, opts.max_vertices);
                if added > 0 {
                    info.steiner_points += added;
                    inside = cdt::label_inside(&tri)?;
                }
            }
            if info.conforming_points + info.steiner_points == before || !info.refinement_complete {
                break;
            }
        }
    }
    if let Some(a) = opts.max_area {
        if tri
            .inner_faces()
            .any(|f| inside[f.fix().index()] && f.area() > a)
        {
            info.refinement_complete = false;
        }
    }
    let out = cdt::extract(&tri, &inside)?;
    lap("extract");
    let sample_vertex: Vec<u32> = pslg
        .sample_vertex
        .iter()
        .map(|&v| out.new_index[v as usize])
        .collect();
    info.outside_samples = sample_vertex.iter().filter(|&&v| v == u32::MAX).count();
    Ok(ShapeMesh {
        vertices: out.vertices,
        triangles: out.triangles,
        sample_vertex,
        boundary_loops: out.loops,
        info,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(n: usize, r: f64) -> Polyline {
        (0..n)
            .map(|i| {
                let t = i as f64 * std::f64::consts::TAU / n as f64;
                [r * t.cos(), r * t.sin()]
            })
            .collect()
    }

    fn area(m: &ShapeMesh) -> f64 {
        m.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.vertices[i as usize]);
                0.5 * crate::geom::orient2d(a, b, c)
            })
            .sum()
    }

    #[test]
    fn annulus_with_samples() {
        let outer = ring(64, 10.0);
        let mut inner = ring(32, 4.0);
        inner.reverse();
        let strokes = vec![vec![[6.0, 0.0], [7.0, 0.5], [0.0, 0.0]], ring(64, 10.0)];
        let m = triangulate_shape(&[outer, inner], &strokes, &MeshOptions::default()).unwrap();
        // the sample at the centre is in the hole
        assert_eq!(m.info.outside_samples, 1);
        assert_eq!(m.sample_vertex[2], u32::MAX);
        assert_eq!(m.boundary_loops.len(), 2);
        let a_exact = 0.5 * 64.0 * 100.0 * (std::f64::consts::TAU / 64.0).sin()
            - 0.5 * 32.0 * 16.0 * (std::f64::consts::TAU / 32.0).sin();
        assert!((area(&m) - a_exact).abs() < 1e-9 * a_exact);
        // every triangle counter-clockwise
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.vertices[i as usize]);
            assert!(crate::geom::orient2d(a, b, c) > 0.0);
        }
    }

    #[test]
    fn refinement_respects_the_angle_and_the_budget() {
        let sq = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let opts = MeshOptions {
            min_angle: Some(30.0),
            max_area: Some(0.001),
            ..MeshOptions::default()
        };
        let m = triangulate_shape(std::slice::from_ref(&sq), &[], &opts).unwrap();
        assert!(m.info.refinement_complete);
        assert!(m.triangles.len() >= 1000);
        assert!((area(&m) - 1.0).abs() < 1e-12);
        let capped = MeshOptions {
            max_vertices: 100,
            ..opts
        };
        let m = triangulate_shape(&[sq], &[], &capped).unwrap();
        assert!(!m.info.refinement_complete);
        assert!(m.vertices.len() <= 100);
    }
}
