//! The empty-ball test: which faces of the arrangement contain an empty disc of radius
//! alpha (and are therefore exterior).
//!
//! The largest empty disc inside a face is centred on the face's medial axis. As in the
//! paper, candidate centres are Voronoi vertices of the boundary samples: here the
//! circumcentres of one Delaunay triangulation (spade) of *all* arrangement vertices,
//! each located in the arrangement to find its face. For a point `c` inside face `f`,
//! the distance from `c` to the whole sketch equals its distance to the boundary of `f`
//! (the closest sketch point is reached without crossing the boundary), so one global
//! diagram serves every face.
//!
//! The distance from a candidate to the sketch is measured, by default, exactly to the
//! sketch *segments* (an R-tree nearest-neighbour query): the disc it certifies is truly
//! empty. The original code measures to the boundary *vertices*, which overestimates the
//! clearance by up to half a segment length; [`BallDistance::Vertices`] reproduces that
//! (the circumradius, i.e. the distance to the nearest vertex).
//!
//! Point-Voronoi vertices only approximate the medial axis of the segments: the segment
//! clearance at a Voronoi vertex can fall short of the face's true maximum by up to about
//! half a segment length, which would make the test depend on the sampling step. So, in
//! [`BallDistance::Segments`] mode, every candidate whose clearance is within that margin
//! below alpha is refined by a local ascent of the exact distance-to-segments function
//! (a pattern search whose steps never exceed the current clearance, so the point stays
//! inside its empty disc and hence inside its face). The test then finds the face's
//! maximum inscribed circle to a relative accuracy of about 1e-6 wherever it matters.
//!
//! Faces of area below `pi alpha^2` cannot contain such a disc and are skipped (an exact
//! shortcut, not an approximation). The unbounded face is exterior by definition.

use rstar::primitives::Line;
use rstar::{PointDistance, RTree};
use spade::handles::FixedVertexHandle;
use spade::Triangulation;

use crate::arrangement::{site_triangulation, Arrangement, Site, SiteDt, UNBOUNDED};
use crate::pipeline::BallDistance;
use crate::Result;

/// Result of the empty-ball test.
#[derive(Debug, Clone, Default)]
pub struct BallTest {
    /// `true` for exterior faces, indexed by face id.
    pub exterior: Vec<bool>,
    /// Largest clearance found per face (sketch units; 0 when skipped or none found).
    pub clearance: Vec<f64>,
    /// Centre of the largest empty disc found per face.
    pub centre: Vec<Option<[f64; 2]>>,
    /// Number of faces that were tested (large enough, bounded).
    pub n_tested: usize,
}

/// Classify the faces of `arr` at radius `alpha`.
pub fn empty_ball_test(arr: &Arrangement, alpha: f64, distance: BallDistance) -> Result<BallTest> {
    let nf = arr.num_faces();
    let mut out = BallTest {
        exterior: vec![false; nf],
        clearance: vec![0.0; nf],
        centre: vec![None; nf],
        n_tested: 0,
    };
    out.exterior[UNBOUNDED as usize] = true;
    let min_area = std::f64::consts::PI * alpha * alpha;
    let candidate_face: Vec<bool> = arr
        .faces
        .iter()
        .enumerate()
        .map(|(i, f)| i as u32 != UNBOUNDED && f.area >= min_area)
        .collect();
    out.n_tested = candidate_face.iter().filter(|&&b| b).count();
    if out.n_tested == 0 {
        return Ok(out);
    }

    let constraint_segs = arr.constraint_segments();
    // Refinement margin: a point-Voronoi vertex can fall short of the medial axis
    // maximum by up to about half the longest edge (long gap segments carry no sites).
    let max_edge = constraint_segs
        .iter()
        .map(|[a, b]| crate::geom::dist(*a, *b))
        .fold(0.0f64, f64::max);
    let spacing = max_edge;
    let prof = std::env::var_os("ALPHACONTOURS_PROFILE").is_some();
    let t0 = std::time::Instant::now();
    let n_sites = arr.cdt.num_vertices() - arr.n_frame;
    // The Delaunay triangulation of the vertices: built with the arrangement (on a second
    // thread) by the pipeline, here otherwise.
    let own_dt: Option<SiteDt> = match &arr.sites {
        Some(dt) if dt.num_vertices() == n_sites => None,
        _ => Some(site_triangulation(
            arr.cdt
                .vertices()
                .skip(arr.n_frame)
                .map(|v| Site {
                    pos: v.position(),
                    vertex: v.fix().index() as u32,
                })
                .collect(),
        )?),
    };
    let dt: &SiteDt = match (&own_dt, &arr.sites) {
        (Some(dt), _) | (None, Some(dt)) => dt,
        (None, None) => unreachable!(),
    };
    if prof {
        eprintln!(
            "  ball: Delaunay of {n_sites} sites {:.3} s",
            t0.elapsed().as_secs_f64()
        );
    }

    let alpha2 = alpha * alpha;
    let margin = 0.5 * spacing;
    // The R-tree of the segments is built on a second thread while the candidates (the
    // circumcentres with radius >= alpha) are located in the arrangement.
    let (tree, located) = std::thread::scope(|scope| {
        let tree = scope.spawn(move || {
            let segs: Vec<Line<[f64; 2]>> = constraint_segs
                .into_iter()
                .map(|[a, b]| Line::new(a, b))
                .collect();
            RTree::bulk_load(segs)
        });
        // (face, circumcentre, squared circumradius) of every candidate in a face that is
        // tested, in the triangulation's order
        let mut located: Vec<(u32, [f64; 2], f64)> = Vec::new();
        for f in dt.inner_faces() {
            let [a, _, _] = f.positions();
            let c = f.circumcenter();
            if !(c.x.is_finite() && c.y.is_finite()) {
                continue;
            }
            let r2 = (c.x - a.x).powi(2) + (c.y - a.y).powi(2);
            // The segment clearance never exceeds the distance to the nearest vertex (the
            // circumradius), in particular near the face's medial-axis maximum: only
            // Voronoi vertices with circumradius >= alpha can certify the face, so prune
            // the others.
            if r2 < alpha2 {
                continue;
            }
            // walk hint: the arrangement vertex at the same position as the site
            let mut hint = FixedVertexHandle::from_index(f.vertices()[0].data().vertex as usize);
            let Some(face) = arr.locate([c.x, c.y], &mut hint) else {
                continue;
            };
            if candidate_face[face as usize] {
                located.push((face, [c.x, c.y], r2));
            }
        }
        let tree = match tree.join() {
            Ok(t) => t,
            Err(e) => std::panic::resume_unwind(e),
        };
        (tree, located)
    });
    let n_located = located.len();
    let clearance = |p: [f64; 2]| -> f64 {
        tree.nearest_neighbor(&p)
            .map(|l| l.distance_2(&p).sqrt())
            .unwrap_or(f64::INFINITY)
    };
    // Near-threshold candidates of each undecided face, refined afterwards.
    let mut near: Vec<Vec<(f64, [f64; 2])>> = vec![Vec::new(); nf];
    for (face, p, r2) in located {
        let fi = face as usize;
        if out.exterior[fi] {
            continue;
        }
        let d = match distance {
            BallDistance::Vertices => r2.sqrt(),
            BallDistance::Segments => clearance(p),
        };
        if d > out.clearance[fi] {
            out.clearance[fi] = d;
            out.centre[fi] = Some(p);
        }
        let hit = match distance {
            BallDistance::Vertices => r2 > alpha2,
            BallDistance::Segments => d >= alpha,
        };
        if hit {
            out.exterior[fi] = true;
            near[fi].clear();
        } else if distance == BallDistance::Segments && d + margin >= alpha {
            // its own Voronoi site clearance reaches alpha: refine it (below)
            near[fi].push((d, p));
        }
    }
    if prof {
        eprintln!(
            "  ball: {n_sites} sites, spacing {spacing:.3}, margin {margin:.3}, {n_located} candidates located in {:.3} s",
            t0.elapsed().as_secs_f64()
        );
    }
    let t0 = std::time::Instant::now();
    // Refine the best few near-threshold candidates of each undecided face.
    const REFINED_PER_FACE: usize = 6;
    for (fi, cands) in near.iter_mut().enumerate() {
        if out.exterior[fi] || cands.is_empty() {
            continue;
        }
        cands.sort_by(|a, b| b.0.total_cmp(&a.0));
        for &(d, p) in cands.iter().take(REFINED_PER_FACE) {
            let (q, dq) = ascend(p, d, &clearance);
            if dq > out.clearance[fi] {
                out.clearance[fi] = dq;
                out.centre[fi] = Some(q);
            }
            if dq >= alpha {
                out.exterior[fi] = true;
                break;
            }
        }
    }
    if prof {
        let n: usize = near.iter().map(|c| c.len().min(REFINED_PER_FACE)).sum();
        eprintln!(
            "  ball: refined {n} candidates in {:.3} s",
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(out)
}

/// Local ascent of the clearance function `f` from `p` (clearance `fp`): a pattern search
/// over 8 directions whose step starts at a quarter of the clearance and never exceeds it
/// (so every trial point lies in the current empty disc, inside the face). Returns the
/// best point and its clearance.
fn ascend(mut p: [f64; 2], mut fp: f64, f: &impl Fn([f64; 2]) -> f64) -> ([f64; 2], f64) {
    const DIRS: [[f64; 2]; 8] = [
        [1.0, 0.0],
        [
            std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        ],
        [0.0, 1.0],
        [
            -std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        ],
        [-1.0, 0.0],
        [
            -std::f64::consts::FRAC_1_SQRT_2,
            -std::f64::consts::FRAC_1_SQRT_2,
        ],
        [0.0, -1.0],
        [
            std::f64::consts::FRAC_1_SQRT_2,
            -std::f64::consts::FRAC_1_SQRT_2,
        ],
    ];
    if !(fp > 0.0 && fp.is_finite()) {
        return (p, fp);
    }
    let mut step = 0.25 * fp;
    let stop = 1e-7 * fp;
    let mut iters = 0;
    while step > stop && iters < 2000 {
        iters += 1;
        let mut best = (p, fp);
        for d in DIRS {
            let q = [p[0] + step * d[0], p[1] + step * d[1]];
            let fq = f(q);
            if fq > best.1 {
                best = (q, fq);
            }
        }
        if best.1 > fp {
            p = best.0;
            fp = best.1;
            step = step.min(0.5 * fp);
        } else {
            step *= 0.5;
        }
    }
    (p, fp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Polyline;

    fn circle(cx: f64, cy: f64, r: f64, n: usize) -> Polyline {
        let mut p: Polyline = (0..n)
            .map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                [cx + r * t.cos(), cy + r * t.sin()]
            })
            .collect();
        p.push(p[0]);
        p
    }

    #[test]
    fn circle_interior_is_exterior_only_below_its_radius() {
        let arr = Arrangement::build(&[circle(0., 0., 10., 200)], &[]).unwrap();
        let t = empty_ball_test(&arr, 9.0, BallDistance::Segments).unwrap();
        assert!(t.exterior[1]);
        assert!((t.clearance[1] - 10.0).abs() < 0.01, "{}", t.clearance[1]);
        let t = empty_ball_test(&arr, 10.5, BallDistance::Segments).unwrap();
        assert!(!t.exterior[1]);
        // area below pi alpha^2 is skipped entirely
        let t = empty_ball_test(&arr, 11.0, BallDistance::Segments).unwrap();
        assert_eq!(t.n_tested, 0);
    }

    #[test]
    fn coarse_samples_still_find_the_inscribed_circle() {
        // A 10 x 10 square with one vertex per corner only: the single point-Voronoi
        // vertex is the centre; a square with 1 sample per side shifted off-centre would
        // miss it, the ascent recovers 5 - 1e-6.
        let sq = vec![
            [0., 0.],
            [3., 0.],
            [10., 0.],
            [10., 7.],
            [10., 10.],
            [0., 10.],
            [0., 0.],
        ];
        let arr = Arrangement::build(&[sq], &[]).unwrap();
        let t = empty_ball_test(&arr, 4.99, BallDistance::Segments).unwrap();
        assert!(t.exterior[1]);
        assert!((t.clearance[1] - 5.0).abs() < 1e-5, "{}", t.clearance[1]);
        let t = empty_ball_test(&arr, 5.01, BallDistance::Segments).unwrap();
        assert!(!t.exterior[1]);
    }

    #[test]
    fn vertex_distance_overestimates_segment_distance() {
        // A coarse square: 4 vertices. The vertex distance from the centre is the
        // half-diagonal, the segment distance the half-side.
        let sq = vec![[0., 0.], [10., 0.], [10., 10.], [0., 10.], [0., 0.]];
        let arr = Arrangement::build(&[sq], &[]).unwrap();
        let tv = empty_ball_test(&arr, 1.0, BallDistance::Vertices).unwrap();
        let ts = empty_ball_test(&arr, 1.0, BallDistance::Segments).unwrap();
        assert!(
            (tv.clearance[1] - 50f64.sqrt()).abs() < 1e-9,
            "{:?} {:?}",
            tv.clearance,
            ts.clearance
        );
        assert!((ts.clearance[1] - 5.0).abs() < 1e-9);
        // At alpha = 5.5 (area 100 > pi 5.5^2, so the face is tested) only the vertex
        // measure calls the square exterior, wrongly: no disc of radius 5.5 fits in it.
        assert!(
            empty_ball_test(&arr, 5.5, BallDistance::Vertices)
                .unwrap()
                .exterior[1]
        );
        assert!(
            !empty_ball_test(&arr, 5.5, BallDistance::Segments)
                .unwrap()
                .exterior[1]
        );
    }
}
