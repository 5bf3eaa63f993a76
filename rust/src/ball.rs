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

use rstar::{PointDistance, RTree};
use spade::Triangulation;

use crate::arrangement::{site_triangulation, Arrangement, SiteDt, UNBOUNDED};
use crate::geom::{Point, Polyline};
use crate::options::BallDistance;
use crate::preprocess::EdgeSpan;
use crate::Result;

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

/// The geometry the resampled strokes of an arrangement approximate, for
/// [`empty_ball_test_with_input`].
#[derive(Debug, Clone, Copy)]
pub struct InputGeometry<'a> {
    /// The strokes before resampling (in the arrangement's frame).
    pub curves: &'a [Polyline],
    /// The resampled edges with their spans of `curves`; empty: every edge of `curves` is
    /// looked at.
    pub spans: &'a [EdgeSpan],
    /// The gap segments (part of the sketch as they are).
    pub gaps: &'a [[Point; 2]],
    /// A bound on the distance between the resampled strokes and `curves`, both ways
    /// ([`crate::preprocess::Preprocessed::input_deviation`]).
    pub deviation: f64,
    /// Local bounds, tighter than `deviation` away from the places where the resampling
    /// deviates most (optional).
    pub local: Option<&'a DeviationGrid>,
}

/// Local bounds on the distance between resampled strokes and the input: a grid of square
/// cells, each with the largest deviation of an edge whose box (grown by its deviation,
/// so that its span of input is inside) meets the cell.
#[derive(Debug, Clone)]
pub struct DeviationGrid {
    origin: Point,
    cell: f64,
    nx: usize,
    ny: usize,
    max: Vec<f64>,
}

impl DeviationGrid {
    /// The grid of `edges` (each with its deviation) with cells of side at least `cell`
    /// (larger when the box would need more than about 2^20 cells); `slack` is added to
    /// every deviation (for the snapping that moves vertices after resampling).
    pub fn new(edges: &[EdgeSpan], cell: f64, slack: f64) -> Option<DeviationGrid> {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for EdgeSpan {
            edge: [a, b],
            deviation: d,
            ..
        } in edges
        {
            for k in 0..2 {
                lo[k] = lo[k].min(a[k].min(b[k]) - d - slack);
                hi[k] = hi[k].max(a[k].max(b[k]) + d + slack);
            }
        }
        if !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite()) {
            return None;
        }
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let cell = cell.max(span / 1024.0);
        if !(cell.is_finite() && cell > 0.0) {
            return None;
        }
        let nx = ((hi[0] - lo[0]) / cell).floor() as usize + 1;
        let ny = ((hi[1] - lo[1]) / cell).floor() as usize + 1;
        let mut g = DeviationGrid {
            origin: lo,
            cell,
            nx,
            ny,
            max: vec![0.0; nx * ny],
        };
        for EdgeSpan {
            edge: [a, b],
            deviation: d,
            ..
        } in edges
        {
            let e = d + slack;
            let (i0, j0) = g.cell_of([a[0].min(b[0]) - e, a[1].min(b[1]) - e]);
            let (i1, j1) = g.cell_of([a[0].max(b[0]) + e, a[1].max(b[1]) + e]);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let m = &mut g.max[j * nx + i];
                    *m = m.max(e);
                }
            }
        }
        Some(g)
    }

    fn cell_of(&self, p: Point) -> (usize, usize) {
        let f = |v: f64, o: f64, n: usize| -> usize {
            (((v - o) / self.cell).floor().max(0.0) as usize).min(n - 1)
        };
        (
            f(p[0], self.origin[0], self.nx),
            f(p[1], self.origin[1], self.ny),
        )
    }

    /// The largest deviation of the edges within one cell side of the box `lo..hi`.
    pub fn max_in_box(&self, lo: Point, hi: Point) -> f64 {
        let (i0, j0) = self.cell_of(lo);
        let (i1, j1) = self.cell_of(hi);
        let mut m = 0.0f64;
        for j in j0.saturating_sub(1)..=(j1 + 1).min(self.ny - 1) {
            for i in i0.saturating_sub(1)..=(i1 + 1).min(self.nx - 1) {
                m = m.max(self.max[j * self.nx + i]);
            }
        }
        m
    }

    /// The largest deviation of the edges within one cell side of `p`.
    pub fn near(&self, p: Point) -> f64 {
        let (ci, cj) = self.cell_of(p);
        let mut m = 0.0f64;
        for j in cj.saturating_sub(1)..=(cj + 1).min(self.ny - 1) {
            for i in ci.saturating_sub(1)..=(ci + 1).min(self.nx - 1) {
                m = m.max(self.max[j * self.nx + i]);
            }
        }
        m
    }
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

/// The second pass of [`empty_ball_test_with_input`]: the faces within `g.deviation` of
/// the threshold decided on the input geometry. Returns how many faces were examined.
fn decide_on_input<'a>(
    out: &mut BallTest,
    faces: &[(bool, bool)],
    located: &[(u32, [f64; 2], f64)],
    clearance: &impl Fn([f64; 2]) -> f64,
    alpha: f64,
    margin: f64,
    g: &InputGeometry<'a>,
) -> usize {
    let dev = g.deviation;
    // Where the resampled strokes stray from the input by alpha or more (a step of the
    // order of the sketch), the step-h arrangement does not resolve discs of radius alpha
    // at all: every face would be in doubt and re-measured (a 5k-sample fuzz input took
    // 8 s instead of 0.3 s). The pass is for the sampling error of a fine step; skip it.
    if dev.is_nan() || dev >= alpha {
        return 0;
    }
    // The deviation bound near `p` (for points within `alpha + dev` of the strokes that
    // matter: the grid's cells are at least that large).
    let dev_at = |p: [f64; 2]| g.local.map_or(dev, |l| l.near(p).min(dev));
    let nf = out.exterior.len();
    // Faces in doubt and their seeds. A face is settled when its exterior witness clears
    // the arrangement by `alpha + dev` (so the input too), or when its best disc (to
    // within the ascent margin for candidates that were not refined) stays below
    // `alpha - dev`. The seeds of the others: their candidates within that margin of
    // `alpha - dev`, and the best disc's centre.
    let mut in_doubt = vec![false; nf];
    for (fi, doubt) in in_doubt.iter_mut().enumerate() {
        *doubt = faces[fi].0
            && if out.exterior[fi] {
                out.clearance[fi] < alpha + dev
            } else {
                out.clearance[fi] + margin + dev >= alpha
            };
    }
    let mut seeds: Vec<Vec<(f64, [f64; 2])>> = vec![Vec::new(); nf];
    for &(face, p, _) in located {
        let fi = face as usize;
        if in_doubt[fi] {
            let d = clearance(p);
            let dp = dev_at(p);
            if out.exterior[fi] && d >= alpha + dp {
                in_doubt[fi] = false;
                seeds[fi].clear();
            } else if d + margin + dp >= alpha {
                seeds[fi].push((d, p));
            }
        }
    }
    let band: Vec<usize> = (0..nf).filter(|&fi| in_doubt[fi]).collect();
    for &fi in &band {
        if let Some(c) = out.centre[fi] {
            let d = clearance(c);
            if out.exterior[fi] && d >= alpha + dev_at(c) {
                seeds[fi].clear();
                in_doubt[fi] = false;
            } else {
                seeds[fi].push((d, c));
            }
        }
    }
    // The box of each face's seeds; the ascents below stay within `alpha` of it.
    let seed_box = |fi: usize| {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for (_, p) in &seeds[fi] {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    };
    // An interior face whose refined maximum `m` (to the arrangement) is below alpha by
    // more than the deviation anywhere the ascents below could go: no point there clears
    // the input by alpha (its clearance to the input is at most `m` plus that deviation).
    let reachable_dev = |fi: usize| -> f64 {
        let (lo, hi) = seed_box(fi);
        g.local.map_or(dev, |l| {
            l.max_in_box(
                [lo[0] - alpha, lo[1] - alpha],
                [hi[0] + alpha, hi[1] + alpha],
            )
            .min(dev)
        })
    };
    let band: Vec<usize> = band
        .into_iter()
        .filter(|&fi| in_doubt[fi] && !seeds[fi].is_empty())
        .filter(|&fi| {
            out.exterior[fi] || !faces[fi].1 || out.clearance[fi] + reachable_dev(fi) >= alpha
        })
        .collect();
    if band.is_empty() {
        return 0;
    }
    // Each face's region: the box of its candidates; the ascent stays within `alpha` of
    // it, and the input segments within `2 alpha + dev` of it are all the ones that can
    // be nearer than alpha to such a point.
    let boxes: Vec<([f64; 2], [f64; 2])> = band.iter().map(|&fi| seed_box(fi)).collect();
    let reach = 2.0 * alpha + dev;
    let grown: Vec<([f64; 2], [f64; 2])> = boxes
        .iter()
        .map(|&(lo, hi)| {
            (
                [lo[0] - reach, lo[1] - reach],
                [hi[0] + reach, hi[1] + reach],
            )
        })
        .collect();
    let mut all = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (lo, hi) in &grown {
        for k in 0..2 {
            all.0[k] = all.0[k].min(lo[k]);
            all.1[k] = all.1[k].max(hi[k]);
        }
    }
    let region = (grown.len() > 8).then(|| {
        RTree::bulk_load(
            grown
                .iter()
                .map(|&(lo, hi)| rstar::primitives::Rectangle::from_corners(lo, hi))
                .collect::<Vec<_>>(),
        )
    });
    let meets = |lo: [f64; 2], hi: [f64; 2], b: &([f64; 2], [f64; 2])| {
        lo[0] <= b.1[0] && lo[1] <= b.1[1] && hi[0] >= b.0[0] && hi[1] >= b.0[1]
    };
    let in_region = |lo: [f64; 2], hi: [f64; 2]| -> bool {
        meets(lo, hi, &all)
            && match &region {
                Some(t) => t
                    .locate_in_envelope_intersecting(&rstar::AABB::from_corners(lo, hi))
                    .next()
                    .is_some(),
                None => grown.iter().any(|b| meets(lo, hi, b)),
            }
    };
    // Runs of up to CHUNK input edges (one R-tree object each) that meet a region: from
    // the spans of the resampled edges that do (an edge's box grown by its deviation
    // holds its span), or from every input curve when there are no spans.
    let mut chunks: Vec<Chunk<'_>> = Vec::new();
    let push_runs = |c: &'a [Point], chunks: &mut Vec<Chunk<'a>>| {
        let mut s = 0;
        while s + 1 < c.len() {
            let e = (s + CHUNK).min(c.len() - 1);
            let pts = &c[s..=e];
            let (lo, hi) = pts.iter().fold(
                ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
                |(lo, hi), p| {
                    (
                        [lo[0].min(p[0]), lo[1].min(p[1])],
                        [hi[0].max(p[0]), hi[1].max(p[1])],
                    )
                },
            );
            if in_region(lo, hi) {
                chunks.push(Chunk {
                    pts,
                    env: rstar::AABB::from_corners(lo, hi),
                });
            }
            s = e;
        }
    };
    if g.spans.is_empty() {
        for c in g.curves {
            push_runs(c, &mut chunks);
        }
    } else {
        // consecutive spans of one curve that meet a region are taken as one run
        let mut run: Option<(usize, usize, usize)> = None; // (curve, lo, hi)
        let flush = |run: Option<(usize, usize, usize)>, chunks: &mut Vec<Chunk<'a>>| {
            if let Some((k, lo, hi)) = run {
                if let Some(c) = g.curves.get(k) {
                    if lo < hi && hi < c.len() {
                        push_runs(&c[lo..=hi], chunks);
                    }
                }
            }
        };
        for sp in g.spans {
            let [a, b] = sp.edge;
            let d = sp.deviation;
            let lo = [a[0].min(b[0]) - d, a[1].min(b[1]) - d];
            let hi = [a[0].max(b[0]) + d, a[1].max(b[1]) + d];
            if !in_region(lo, hi) {
                continue;
            }
            match &mut run {
                Some((k, _, h)) if *k == sp.input && sp.lo <= *h => *h = (*h).max(sp.hi),
                _ => {
                    flush(run.take(), &mut chunks);
                    run = Some((sp.input, sp.lo, sp.hi));
                }
            }
        }
        flush(run, &mut chunks);
    }
    for gap in g.gaps {
        let (a, b) = (gap[0], gap[1]);
        chunks.push(Chunk {
            pts: &gap[..],
            env: rstar::AABB::from_corners(
                [a[0].min(b[0]), a[1].min(b[1])],
                [a[0].max(b[0]), a[1].max(b[1])],
            ),
        });
    }
    let tree = RTree::bulk_load(chunks);
    let to_input = |p: [f64; 2]| -> f64 {
        tree.nearest_neighbor(&p)
            .map(|l| l.distance_2(&p).sqrt())
            .unwrap_or(f64::INFINITY)
    };
    for (&fi, &(lo, hi)) in band.iter().zip(&boxes) {
        // an exterior witness that is also empty of the input settles the face
        if out.exterior[fi] {
            if let Some(c) = out.centre[fi] {
                if to_input(c) >= alpha {
                    continue;
                }
            }
        }
        let inside = |p: [f64; 2]| {
            p[0] >= lo[0] - alpha
                && p[0] <= hi[0] + alpha
                && p[1] >= lo[1] - alpha
                && p[1] <= hi[1] + alpha
        };
        let f = |p: [f64; 2]| -> f64 {
            if inside(p) {
                to_input(p)
            } else {
                f64::NEG_INFINITY
            }
        };
        let mut cands: Vec<(f64, [f64; 2])> = seeds[fi].iter().map(|&(_, p)| (f(p), p)).collect();
        cands.sort_by(|a, b| b.0.total_cmp(&a.0));
        let (mut best, mut at) = (f64::NEG_INFINITY, out.centre[fi]);
        for &(d, p) in cands.iter().take(REFINED_PER_FACE) {
            let (q, dq) = ascend_to(p, d, &f, alpha);
            if dq > best {
                best = dq;
                at = Some(q);
            }
            if dq >= alpha {
                break;
            }
        }
        if best.is_finite() {
            out.exterior[fi] = best >= alpha;
            out.clearance[fi] = best;
            out.centre[fi] = at;
        }
    }
    band.len()
}

/// Input edges per R-tree object in [`decide_on_input`].
const CHUNK: usize = 16;

/// A run of consecutive input edges (`pts.windows(2)`) and its bounding box.
struct Chunk<'a> {
    pts: &'a [Point],
    env: rstar::AABB<[f64; 2]>,
}

impl rstar::RTreeObject for Chunk<'_> {
    type Envelope = rstar::AABB<[f64; 2]>;
    fn envelope(&self) -> Self::Envelope {
        self.env
    }
}

impl PointDistance for Chunk<'_> {
    /// Squared distance from `p` to the nearest of the edges.
    fn distance_2(&self, p: &[f64; 2]) -> f64 {
        self.pts
            .windows(2)
            .map(|w| crate::geom::point_segment_dist2(*p, w[0], w[1]))
            .fold(f64::INFINITY, f64::min)
    }

    /// The same, skipping the edges whose box is farther than `max` (squared).
    fn distance_2_if_less_or_equal(&self, p: &[f64; 2], max: f64) -> Option<f64> {
        if self.env.distance_2(p) > max {
            return None;
        }
        let mut best = f64::INFINITY;
        for w in self.pts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let dx = (a[0].min(b[0]) - p[0]).max(p[0] - a[0].max(b[0])).max(0.0);
            let dy = (a[1].min(b[1]) - p[1]).max(p[1] - a[1].max(b[1])).max(0.0);
            let box2 = dx * dx + dy * dy;
            if box2 < best && box2 <= max {
                best = best.min(crate::geom::point_segment_dist2(*p, a, b));
            }
        }
        (best <= max).then_some(best)
    }
}

/// Near-threshold candidates refined per face.
const REFINED_PER_FACE: usize = 6;

/// Local ascent of the clearance function `f` from `p` (clearance `fp`): a pattern search
/// over 8 directions whose step starts at a quarter of the clearance and never exceeds it
/// (so every trial point lies in the current empty disc, inside the face). Returns the
/// best point and its clearance.
fn ascend(p: [f64; 2], fp: f64, f: &impl Fn([f64; 2]) -> f64) -> ([f64; 2], f64) {
    ascend_to(p, fp, f, f64::INFINITY)
}

/// [`ascend`], stopping as soon as the clearance reaches `target`.
fn ascend_to(
    mut p: [f64; 2],
    mut fp: f64,
    f: &impl Fn([f64; 2]) -> f64,
    target: f64,
) -> ([f64; 2], f64) {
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
    while step > stop && iters < 2000 && fp < target {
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

    #[test]
    fn prepared_candidates_give_the_same_test_and_stale_ones_are_ignored() {
        // rings of several sizes, some with a gap, and a few strokes across them
        let mut curves: Vec<Polyline> = Vec::new();
        for k in 0..12 {
            let (cx, cy) = ((k % 4) as f64 * 30.0, (k / 4) as f64 * 30.0);
            let mut c = circle(cx, cy, 4.0 + k as f64, 200 + 40 * k);
            if k % 3 == 0 {
                c.truncate(c.len() - 6);
            }
            curves.push(c);
        }
        curves.push(crate::test_support::line([-10.0, 5.0], [100.0, 40.0], 300));
        let curves = crate::intersections::insert_intersections(&curves);
        let a = Arrangement::build_noded(&curves, &[], 1e-9).unwrap();
        let b = Arrangement::build_noded(&curves[..6], &[], 1e-9).unwrap();
        let same = |x: &BallTest, y: &BallTest| {
            assert_eq!(x.exterior, y.exterior);
            assert_eq!(x.clearance, y.clearance);
            assert_eq!(x.centre, y.centre);
        };
        for alpha in [1.0, 3.0, 6.0, 9.0] {
            for distance in [BallDistance::Segments, BallDistance::Vertices] {
                let dt = a.sites.as_ref().expect("the pipeline's triangulation");
                let pre = voronoi_candidates(dt, a.n_frame, alpha, distance, None, false);
                let plain = empty_ball_test_with_input(&a, alpha, distance, None).unwrap();
                let prepared =
                    empty_ball_test_prepared(&a, alpha, distance, None, Some(pre.clone())).unwrap();
                same(&plain, &prepared);
                // candidates of other sites are recomputed, not used
                let plain_b = empty_ball_test_with_input(&b, alpha, distance, None).unwrap();
                let stale = empty_ball_test_prepared(&b, alpha, distance, None, Some(pre)).unwrap();
                same(&plain_b, &stale);
            }
        }
        // the hook runs on the arrangement's own triangulation (on another thread when
        // large and when there are two threads), with `parallel` false then
        let n: usize = curves.iter().map(|c| c.len()).sum();
        assert!(n + 4 >= crate::arrangement::OVERLAP_MIN_VERTICES);
        let (arr, seen) = Arrangement::build_noded_with(
            &curves,
            &[],
            1e-9,
            Some(|dt: &SiteDt, n_frame: usize, parallel: bool| {
                (dt.num_vertices(), n_frame, parallel)
            }),
        )
        .unwrap();
        let (nv, nf, parallel) = seen.expect("the hook's result");
        assert_eq!((nv, nf), (arr.cdt.num_vertices(), arr.n_frame));
        assert_eq!(parallel, crate::parallel::max_threads() < 2);
    }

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

    #[test]
    fn a_face_is_decided_on_the_input_circle_not_on_its_chords() {
        // The input: a circle of radius 10 (2000 edges); the arrangement: its inscribed
        // 9-gon (inradius 10 cos 20deg = 9.397), deviation 10 - 9.397 = 0.603.
        let dense = circle(0., 0., 10., 2000);
        let coarse = circle(0., 0., 10., 9);
        let dev = 10.0 * (1.0 - (std::f64::consts::PI / 9.0).cos());
        let arr = Arrangement::build(&[coarse], &[]).unwrap();
        let input = InputGeometry {
            curves: std::slice::from_ref(&dense),
            spans: &[],
            gaps: &[],
            deviation: dev,
            local: None,
        };
        for (alpha, chords, on_input) in
            [(9.3, true, true), (9.7, false, true), (10.1, false, false)]
        {
            let t = empty_ball_test(&arr, alpha, BallDistance::Segments).unwrap();
            assert_eq!(t.exterior[1], chords, "alpha {alpha}");
            let t = empty_ball_test_with_input(&arr, alpha, BallDistance::Segments, Some(&input))
                .unwrap();
            assert_eq!(t.exterior[1], on_input, "alpha {alpha}");
        }
        let t =
            empty_ball_test_with_input(&arr, 9.7, BallDistance::Segments, Some(&input)).unwrap();
        assert!((t.clearance[1] - 10.0).abs() < 1e-3, "{}", t.clearance[1]);
        // The other way: the input bulges into the face (a 9-gon whose sides are arcs of
        // radius 10 centred outside, through the same vertices): the chords say exterior
        // at 9.3, the input says interior.
        let mut bulged: Polyline = Vec::new();
        for i in 0..9 {
            let a = coarse_vertex(i);
            let b = coarse_vertex(i + 1);
            let m = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            let half = crate::geom::dist(a, b) / 2.0;
            let r = 10.0f64;
            let off = (r * r - half * half).sqrt(); // arc centre beyond the chord
            let nrm = crate::geom::norm(m);
            let c = [m[0] / nrm * (nrm + off), m[1] / nrm * (nrm + off)];
            let (ta, tb) = (
                (a[1] - c[1]).atan2(a[0] - c[0]),
                (b[1] - c[1]).atan2(b[0] - c[0]),
            );
            let mut tb2 = tb;
            while tb2 - ta > std::f64::consts::PI {
                tb2 -= 2.0 * std::f64::consts::PI;
            }
            while ta - tb2 > std::f64::consts::PI {
                tb2 += 2.0 * std::f64::consts::PI;
            }
            for k in 0..100 {
                let t = ta + (tb2 - ta) * k as f64 / 100.0;
                bulged.push([c[0] + r * t.cos(), c[1] + r * t.sin()]);
            }
        }
        bulged.push(bulged[0]);
        let sag =
            10.0 - (10.0f64 * 10.0 - (10.0 * (std::f64::consts::PI / 9.0).sin()).powi(2)).sqrt();
        let input = InputGeometry {
            curves: std::slice::from_ref(&bulged),
            spans: &[],
            gaps: &[],
            deviation: sag + 1e-9,
            local: None,
        };
        let arr = Arrangement::build(&[circle(0., 0., 10., 9)], &[]).unwrap();
        assert!(
            empty_ball_test(&arr, 9.3, BallDistance::Segments)
                .unwrap()
                .exterior[1]
        );
        let t =
            empty_ball_test_with_input(&arr, 9.3, BallDistance::Segments, Some(&input)).unwrap();
        assert!(!t.exterior[1], "{}", t.clearance[1]);
        assert!(
            (t.clearance[1] - (9.397 - sag)).abs() < 1e-2,
            "{} {sag}",
            t.clearance[1]
        );
        // the vertex distance ignores the input
        assert!(
            empty_ball_test_with_input(&arr, 9.3, BallDistance::Vertices, Some(&input))
                .unwrap()
                .exterior[1]
        );
    }

    fn coarse_vertex(i: usize) -> [f64; 2] {
        let t = 2.0 * std::f64::consts::PI * (i % 9) as f64 / 9.0;
        [10.0 * t.cos(), 10.0 * t.sin()]
    }
}
