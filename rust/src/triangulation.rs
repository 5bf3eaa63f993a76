//! spade's bulk-loaded triangulations, checked.
//!
//! spade 2.15.1's bulk loaders (`bulk_load`, `bulk_load_stable`, and `try_bulk_load_cdt`,
//! which starts from them) can return a triangulation that is not Delaunay when many
//! points are nearly collinear: a long straight stroke resampled at a step that does not
//! divide its length, whose samples lie off the line by an ulp on either side. Found by
//! the property tests: for the stroke (10, 8)-(0, 0) at step 0.25 next to a short stroke,
//! the outer face of the triangulation (inside the arrangement's frame) had a dent that
//! ran along the samples and back, the inner faces covered 982 of the frame's 1197 square
//! units, a sample and its nearest neighbour were not joined (they always are in a
//! Delaunay triangulation), the segment between them could not be inserted, and the
//! shape left the stroke's first sample outside. spade's incremental insertion gives the
//! Delaunay triangulation of the same points.
//!
//! So every bulk load is followed by [`is_locally_delaunay`], by exact predicates: every
//! inner face counter-clockwise, the outer face's boundary convex and traversed once, and
//! every edge between two inner faces (but the constraints of a constrained
//! triangulation) locally Delaunay. A triangulation of the convex hull all of whose edges
//! are locally Delaunay is the Delaunay triangulation (Delaunay's lemma). The check costs
//! 4-5 % of the shape's instructions (docs/benchmarks_shape.md, section 12); when it
//! fails, the triangulation is built by incremental insertion ([`delaunay_triangulation`]
//! here; the callers of [`constrained_bulk_load`], which add their own segments).

use spade::handles::FixedUndirectedEdgeHandle;
use spade::{ConstrainedDelaunayTriangulation, DelaunayTriangulation, Point2, Triangulation};

use crate::geom::orient2d;
use crate::Result;

/// A constrained Delaunay triangulation of `f64` points, as the arrangement and the mesh
/// build it.
pub type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// Undirected edges per thread (at least) of the check.
const PARALLEL_MIN_EDGES: usize = 60_000;

/// Whether `p` lies strictly inside the circle through the counter-clockwise `a, b, c`
/// (exact).
fn in_circle(a: Point2<f64>, b: Point2<f64>, c: Point2<f64>, p: Point2<f64>) -> bool {
    let co = |q: Point2<f64>| robust::Coord { x: q.x, y: q.y };
    robust::incircle(co(a), co(b), co(c), co(p)) > 0.0
}

/// Whether every inner face of `t` is counter-clockwise (positive area) and every edge
/// between two inner faces for which `constrained(edge)` is `false` is locally Delaunay:
/// the vertex opposite it in one face is not strictly inside the circumcircle of the
/// other. With `constrained` always `false`, this holds exactly for a Delaunay
/// triangulation.
pub fn is_locally_delaunay<T>(
    t: &T,
    constrained: impl Fn(FixedUndirectedEdgeHandle) -> bool + Sync,
) -> bool
where
    T: Triangulation<Vertex = Point2<f64>> + Sync,
{
    // every inner face counter-clockwise, once each
    let faces: Vec<_> = t.fixed_inner_faces().collect();
    let ccw = crate::parallel::map_even_chunks(faces.len(), PARALLEL_MIN_EDGES, |range| {
        faces[range].iter().all(|&f| {
            let [a, b, c] = t.face(f).positions();
            orient2d([a.x, a.y], [b.x, b.y], [c.x, c.y]).partial_cmp(&0.0)
                == Some(std::cmp::Ordering::Greater)
        })
    });
    if !ccw.into_iter().all(|b| b) || !convex_hull_is_convex(t) {
        return false;
    }
    // every unconstrained edge between two inner faces locally Delaunay
    let edges: Vec<FixedUndirectedEdgeHandle> = t.fixed_undirected_edges().collect();
    let ok = crate::parallel::map_even_chunks(edges.len(), PARALLEL_MIN_EDGES, |range| {
        edges[range].iter().all(|&u| {
            let d = t.undirected_edge(u).as_directed();
            let (Some(f), Some(o)) = (d.face().as_inner(), d.rev().opposite_vertex()) else {
                return true; // on the convex hull
            };
            if constrained(u) {
                return true;
            }
            let [a, b, c] = f.positions();
            !in_circle(a, b, c, o.position())
        })
    });
    ok.into_iter().all(|b| b)
}

/// [`is_locally_delaunay`] for a constrained triangulation: its constraint edges need not
/// be locally Delaunay.
pub fn is_constrained_delaunay(cdt: &Cdt) -> bool {
    is_locally_delaunay(cdt, |u| cdt.undirected_edge(u).is_constraint_edge())
}

/// Whether the boundary of the outer face is a convex polygon, traversed once: it turns
/// the same way at every vertex or goes straight on (never back), and its direction
/// passes from the upper to the lower half-plane and back only once. Delaunay's lemma
/// needs the inner faces to cover the convex hull; on nearly collinear points spade's
/// bulk load can leave a dent in the outer face that runs along the points and back.
fn convex_hull_is_convex<T>(t: &T) -> bool
where
    T: Triangulation<Vertex = Point2<f64>>,
{
    let (mut left, mut right, mut back) = (false, false, false);
    let mut half_changes = 0usize;
    let upper = |d: [f64; 2]| d[1] > 0.0 || (d[1] == 0.0 && d[0] > 0.0);
    for e in t.convex_hull() {
        let [a, b] = e.positions();
        let c = e.next().to().position();
        let o = orient2d([a.x, a.y], [b.x, b.y], [c.x, c.y]);
        left |= o > 0.0;
        right |= o < 0.0;
        let (u, v) = ([b.x - a.x, b.y - a.y], [c.x - b.x, c.y - b.y]);
        // (on a straight turn the two directions are parallel: the sign of the dot
        // product is exact enough to tell on from back)
        back |= o == 0.0 && u[0] * v[0] + u[1] * v[1] <= 0.0;
        half_changes += usize::from(upper(u) != upper(v));
    }
    !(back || left && right) && half_changes <= 2
}

/// The Delaunay triangulation of `vertices` (distinct, valid for spade), vertex `i` of
/// it being `vertices[i]`: spade's order-preserving bulk load, checked
/// ([`is_locally_delaunay`]), or, if the check fails, incremental insertion in order.
pub fn delaunay_triangulation(
    vertices: Vec<Point2<f64>>,
) -> Result<DelaunayTriangulation<Point2<f64>>> {
    let bulk = std::panic::catch_unwind(|| {
        DelaunayTriangulation::<Point2<f64>>::bulk_load_stable(vertices.clone())
    });
    if let Ok(Ok(dt)) = bulk {
        if dt.num_vertices() == vertices.len() && is_locally_delaunay(&dt, |_| false) {
            return Ok(dt);
        }
    }
    incremental(&vertices)
}

/// spade's bulk-loaded constrained Delaunay triangulation of `vertices` (vertex `i` of it
/// being `vertices[i]`) with the segments `edges` (pairs of vertex indices), checked
/// ([`is_constrained_delaunay`]): the triangulation and the segments the bulk load could
/// not insert because they cross others, in its order, for the caller to add. `None` when
/// spade panicked or failed, merged vertices, or returned a triangulation that is not
/// constrained-Delaunay; the caller then builds it by incremental insertion.
pub fn constrained_bulk_load(
    vertices: &[Point2<f64>],
    edges: &[[usize; 2]],
) -> Option<(Cdt, Vec<[usize; 2]>)> {
    let mut conflicts = Vec::new();
    let bulk = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        Cdt::try_bulk_load_cdt(vertices.to_vec(), edges.to_vec(), |e| conflicts.push(e))
    }));
    match bulk {
        Ok(Ok(cdt)) if cdt.num_vertices() == vertices.len() && is_constrained_delaunay(&cdt) => {
            Some((cdt, conflicts))
        }
        _ => None,
    }
}

/// The Delaunay triangulation of `vertices` by insertion in order (each from the last
/// one inserted: consecutive vertices are usually close).
pub fn incremental(vertices: &[Point2<f64>]) -> Result<DelaunayTriangulation<Point2<f64>>> {
    let mut dt = DelaunayTriangulation::<Point2<f64>>::new();
    let mut hint = spade::handles::FixedVertexHandle::from_index(0);
    for v in vertices {
        hint = dt.insert_with_hint(*v, hint).map_err(|e| {
            crate::Error::input(format!(
                "coordinate ({}, {}) rejected by the triangulation: {e:?}",
                v.x, v.y
            ))
        })?;
    }
    Ok(dt)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The samples of the segment `a`-`b` at `n` equal steps, as the resampling computes
    /// them, and a short stroke beside it (the property tests' sketch, in the pipeline's
    /// local frame).
    fn near_collinear() -> Vec<Point2<f64>> {
        let strokes = vec![
            crate::geom::Stroke::open(vec![[5.0, 4.0], [-5.0, -4.0]]),
            crate::geom::Stroke::open(vec![[3.0, -4.0], [4.0, -4.0]]),
        ];
        let opts = crate::options::PreprocessOptions {
            step: crate::preprocess::Step::Absolute(0.25),
            insert_intersections: false,
            ..Default::default()
        };
        let curves = crate::preprocess::preprocess(&strokes, &opts)
            .unwrap()
            .curves;
        curves
            .iter()
            .flatten()
            .map(|p| Point2::new(p[0], p[1]))
            .collect()
    }

    fn nearest_neighbours_joined(dt: &DelaunayTriangulation<Point2<f64>>) -> bool {
        dt.vertices().all(|v| {
            let p = v.position();
            let nearest = dt
                .vertices()
                .filter(|w| w.fix() != v.fix())
                .min_by(|w, z| {
                    let d = |q: Point2<f64>| (q.x - p.x).powi(2) + (q.y - p.y).powi(2);
                    d(w.position()).total_cmp(&d(z.position()))
                })
                .unwrap();
            dt.get_edge_from_neighbors(v.fix(), nearest.fix()).is_some()
        })
    }

    #[test]
    fn a_bulk_load_that_is_not_delaunay_is_caught_and_rebuilt() {
        let pts = near_collinear();
        // spade's bulk load on these points is not Delaunay (if a later spade fixes that,
        // this assertion says so: the check then only costs time)
        let bulk = DelaunayTriangulation::<Point2<f64>>::bulk_load_stable(pts.clone()).unwrap();
        assert!(!nearest_neighbours_joined(&bulk));
        assert!(!is_locally_delaunay(&bulk, |_| false));
        let dt = delaunay_triangulation(pts.clone()).unwrap();
        assert!(nearest_neighbours_joined(&dt));
        assert!(is_locally_delaunay(&dt, |_| false));
        assert_eq!(dt.num_vertices(), pts.len());
        for (i, v) in dt.vertices().enumerate() {
            assert_eq!(v.fix().index(), i);
            assert_eq!(v.position(), pts[i]);
        }
    }

    #[test]
    fn a_delaunay_bulk_load_is_kept() {
        let pts: Vec<Point2<f64>> = (0..400)
            .map(|i| {
                let t = i as f64 * 0.37;
                Point2::new(
                    t.cos() * (1.0 + 0.01 * i as f64),
                    t.sin() * (2.0 + 0.003 * i as f64),
                )
            })
            .collect();
        let bulk = DelaunayTriangulation::<Point2<f64>>::bulk_load_stable(pts.clone()).unwrap();
        assert!(is_locally_delaunay(&bulk, |_| false));
        let dt = delaunay_triangulation(pts).unwrap();
        let edges = |t: &DelaunayTriangulation<Point2<f64>>| {
            let mut e: Vec<[usize; 2]> = t
                .undirected_edges()
                .map(|e| {
                    let [a, b] = e.vertices().map(|v| v.fix().index());
                    [a.min(b), a.max(b)]
                })
                .collect();
            e.sort_unstable();
            e
        };
        assert_eq!(edges(&dt), edges(&bulk));
    }

    #[test]
    fn a_constrained_bulk_load_is_checked() {
        // the points of the first test, no segments: spade's bulk load is not Delaunay
        // there, so the caller is told to build it
        assert!(constrained_bulk_load(&near_collinear(), &[]).is_none());
        // points in general position, with two crossing segments: the triangulation, and
        // the segment the bulk load left for the caller
        let pts: Vec<Point2<f64>> = [[0.0, 0.0], [4.0, 0.3], [0.2, 4.0], [4.1, 4.2], [2.0, 1.9]]
            .iter()
            .map(|p| Point2::new(p[0], p[1]))
            .collect();
        let (cdt, conflicts) = constrained_bulk_load(&pts, &[[0, 3], [1, 2]]).unwrap();
        assert_eq!(cdt.num_vertices(), pts.len());
        assert!(is_constrained_delaunay(&cdt));
        assert_eq!(conflicts.len() + cdt.num_constraints(), 2);
        assert_eq!(conflicts.len(), 1);
    }

    #[test]
    fn a_flipped_edge_is_not_locally_delaunay() {
        // a convex quadrilateral whose Delaunay diagonal is (1, 3): (3) is inside the
        // circle through (0), (1), (2) (centre (1, 2.4), radius 2.6)
        let mut cdt = spade::ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
        let v: Vec<_> = [[0.0, 0.0], [1.0, -0.2], [2.0, 0.0], [1.0, 3.0]]
            .iter()
            .map(|p| cdt.insert(Point2::new(p[0], p[1])).unwrap())
            .collect();
        assert!(is_locally_delaunay(&cdt, |_| false));
        // forcing the other diagonal as a constraint: not Delaunay, but constrained-Delaunay
        cdt.add_constraint(v[0], v[2]);
        assert!(!is_locally_delaunay(&cdt, |_| false));
        assert!(is_constrained_delaunay(&cdt));
    }
}
