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
//! The arrangement's strokes are the resampled ones; with
//! [`empty_ball_test_with_input`] the faces whose decision the resampling could change
//! (within the local deviation between resampled and input strokes of the threshold) are
//! then decided on the input strokes (see there).
//!
//! Faces of area below `pi alpha^2` cannot contain such a disc and are skipped (an exact
//! shortcut, not an approximation). The unbounded face is exterior by definition.

use spade::Triangulation;

use crate::arrangement::{site_triangulation, Arrangement, SiteDt, UNBOUNDED};
use crate::options::BallDistance;
use crate::Result;

mod ascent;
mod input;

use ascent::{ascend, REFINED_PER_FACE};
use input::decide_on_input;
pub use input::{DeviationGrid, InputGeometry};

/// Delaunay triangles per thread (at least) when the Voronoi candidates are computed.
const PARALLEL_MIN_TRIANGLES: usize = 20_000;

/// Voronoi candidates per thread (at least) when they are located in the faces (a walk
/// of a few microseconds each).
const PARALLEL_MIN_CANDIDATES: usize = 600;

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
    empty_ball_test_with_input(arr, alpha, distance, None)
}

/// [`empty_ball_test`]; with `input` (and [`BallDistance::Segments`]), the faces whose
/// decision the resampling could change are decided on the input geometry instead.
///
/// The strokes of the arrangement are chords of the input strokes, within
/// `d = input.deviation` of them, so at any point the clearance to the input differs from
/// the clearance to the arrangement by at most `d`. A face whose largest disc, measured to
/// the segments, is below `alpha - d` or whose exterior witness disc is also empty of the
/// input is decided as before. For the others (within `d` of the threshold: the chords
/// cut a curve's concave side or bulge beyond its convex side by up to the sagitta), the
/// clearance is measured to the input strokes and the gap segments, from the face's
/// candidates, by the same local ascent, and the face is exterior when it reaches
/// `alpha`. This is the clearance of the face in the limit of a vanishing step, so the
/// decision no longer flips with the step.
pub fn empty_ball_test_with_input(
    arr: &Arrangement,
    alpha: f64,
    distance: BallDistance,
    input: Option<&InputGeometry<'_>>,
) -> Result<BallTest> {
    empty_ball_test_prepared(arr, alpha, distance, input, None)
}

/// The input geometry the test uses (only with [`BallDistance::Segments`] and a positive
/// finite deviation), and that deviation (0 without).
fn effective_input<'a, 'b>(
    input: Option<&'b InputGeometry<'a>>,
    distance: BallDistance,
) -> (Option<&'b InputGeometry<'a>>, f64) {
    let input = input.filter(|g| {
        distance == BallDistance::Segments && g.deviation > 0.0 && g.deviation.is_finite()
    });
    (input, input.map_or(0.0, |g| g.deviation))
}

/// The Voronoi vertices of the arrangement's vertices that can certify a face (see
/// [`voronoi_candidates`]), computed before the faces are known.
#[derive(Debug, Clone)]
pub struct VoronoiCandidates {
    /// Number of vertices of the Delaunay triangulation they were computed on.
    n_sites: usize,
    /// (a vertex of the triangle, as a walk hint; circumcentre; squared circumradius) in
    /// the triangulation's order.
    list: Vec<(u32, [f64; 2], f64)>,
}

/// The circumcentres of the Delaunay triangles of `dt` (the arrangement's vertices, its
/// first `n_frame` the frame) that can certify a face at radius `alpha`: the triangles
/// that do not touch the frame, with a finite circumcentre and a circumradius that
/// reaches `alpha` (less the input deviation, with `input`). It needs only the sites, so
/// the pipeline computes it while the arrangement's segments are being inserted
/// ([`crate::arrangement::Arrangement::build_noded_with`]); `parallel: false` keeps it on
/// the calling thread.
pub fn voronoi_candidates(
    dt: &SiteDt,
    n_frame: usize,
    alpha: f64,
    distance: BallDistance,
    input: Option<&InputGeometry<'_>>,
    parallel: bool,
) -> VoronoiCandidates {
    let (input, dev) = effective_input(input, distance);
    let alpha2 = alpha * alpha;
    // With the input geometry, candidates down to circumradius `alpha - dev` are kept:
    // the circumradius is the distance to the nearest arrangement vertex, within `dev` of
    // the input.
    let keep2 = (alpha - dev).max(0.0).powi(2);
    let chunk = |range: std::ops::Range<usize>| -> Vec<(u32, [f64; 2], f64)> {
        let mut out = Vec::new();
        for fh in dt.fixed_inner_faces().skip(range.start).take(range.len()) {
            let f = dt.face(fh);
            // The triangles of the sites alone whose circumcentre lies in a bounded face
            // are exactly the triangles here that do not touch the frame: the frame
            // vertices are more than the sketch's diagonal away from it, so a disc centred
            // inside the sketch that reaches one holds every vertex
            // (docs/benchmarks_shape.md, §8).
            let vs = f.vertices();
            if vs.iter().any(|v| v.fix().index() < n_frame) {
                continue;
            }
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
                let local = input
                    .and_then(|g| g.local)
                    .map_or(dev, |l| l.near([c.x, c.y]));
                if r2 < keep2 || r2.sqrt() + local.min(dev) < alpha {
                    continue;
                }
            }
            out.push((vs[0].fix().index() as u32, [c.x, c.y], r2));
        }
        out
    };
    let n = dt.num_inner_faces();
    let list = if parallel {
        crate::parallel::map_even_chunks(n, PARALLEL_MIN_TRIANGLES, chunk).concat()
    } else {
        chunk(0..n)
    };
    VoronoiCandidates {
        n_sites: dt.num_vertices(),
        list,
    }
}

/// [`empty_ball_test_with_input`] with the Voronoi candidates computed already (`pre`,
/// from [`voronoi_candidates`] on the arrangement's own [`Arrangement::sites`]); they are
/// computed here when `pre` is `None` or was made on other sites.
pub fn empty_ball_test_prepared(
    arr: &Arrangement,
    alpha: f64,
    distance: BallDistance,
    input: Option<&InputGeometry<'_>>,
    pre: Option<VoronoiCandidates>,
) -> Result<BallTest> {
    let (input, dev) = effective_input(input, distance);
    let nf = arr.num_faces();
    let mut out = BallTest {
        exterior: vec![false; nf],
        clearance: vec![0.0; nf],
        centre: vec![None; nf],
        n_tested: 0,
    };
    out.exterior[UNBOUNDED as usize] = true;
    // (a disc of radius alpha empty of the input may stick out of its face by up to `dev`)
    let min_area = std::f64::consts::PI * (alpha - dev).max(0.0).powi(2);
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
    // The Delaunay triangulation of the vertices (frame included, same indices): built
    // with the arrangement by the pipeline, here otherwise.
    let own_dt: Option<SiteDt> = match &arr.sites {
        Some(dt) if dt.num_vertices() == arr.cdt.num_vertices() => None,
        _ => Some(site_triangulation(
            arr.cdt.vertices().map(|v| v.position()).collect(),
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
    // (face, circumcentre, squared circumradius) of every candidate in a face that is
    // tested, in the triangulation's order
    let pre = match pre {
        Some(p) if arr.sites.is_some() && p.n_sites == dt.num_vertices() => p,
        _ => voronoi_candidates(dt, arr.n_frame, alpha, distance, input, true),
    };
    // (in chunks on several threads when there are many, concatenated in order)
    let located: Vec<(u32, [f64; 2], f64)> =
        crate::parallel::map_even_chunks(pre.list.len(), PARALLEL_MIN_CANDIDATES, |range| {
            pre.list[range]
                .iter()
                .filter_map(|&(v, c, r2)| {
                    // walk hint: the arrangement vertex at the same position as the site
                    let mut hint = spade::handles::FixedVertexHandle::from_index(v as usize);
                    let face = arr.locate(c, &mut hint)?;
                    candidate_face[face as usize].then_some((face, c, r2))
                })
                .collect::<Vec<_>>()
        })
        .concat();
    // The distance to the segments (exact: the nearest segment's distance, see
    // `crate::nearest`), for the few candidates that need it.
    let segments = crate::nearest::SegmentDistance::new(constraint_segs);
    let n_located = located.len();
    let clearance = |p: [f64; 2]| -> f64 { segments.distance(p) };
    // Near-threshold candidates of each undecided face, refined afterwards.
    let mut near: Vec<Vec<(f64, [f64; 2])>> = vec![Vec::new(); nf];
    for &(face, p, r2) in &located {
        let fi = face as usize;
        if out.exterior[fi] || r2 < alpha2 {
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
    if let Some(g) = input {
        let t0 = std::time::Instant::now();
        // (tested, an interior face whose maximum was refined by the ascent)
        let faces: Vec<(bool, bool)> = (0..nf)
            .map(|fi| {
                (
                    candidate_face[fi],
                    !out.exterior[fi] && !near[fi].is_empty(),
                )
            })
            .collect();
        let n = decide_on_input(&mut out, &faces, &located, &clearance, alpha, margin, g);
        if prof {
            eprintln!(
                "  ball: {n} face(s) within the input deviation {:.4} of alpha decided on the input in {:.3} s",
                g.deviation,
                t0.elapsed().as_secs_f64()
            );
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests;
