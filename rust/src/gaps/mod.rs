//! Gap segments: the extra edges of the Sketch Complex (paper, section 3.3 and Alg. 1).
//!
//! For every stroke endpoint `p` (closed strokes have none), the candidates are the sketch
//! vertices `q` with `0 < |q - p| < alpha`, found with an R-tree (rstar). A candidate is
//! dropped when
//! * it is *alpha-connected* to `p` along the sketch: connected to `p` by a path of stroke
//!   segments inside the ball `B(p, alpha)` (strokes meet at their shared intersection
//!   samples, so paths may run over several strokes). The original code uses the same ball
//!   but only follows one stroke, or two strokes through one intersection;
//! * or the segment `pq` meets the sketch anywhere but at `p` and `q` (exact orientation
//!   predicates; touching and collinear overlap count as meeting).
//!
//! With [`GapTargets::Continuous`] (the default) the candidates also include the points
//! where a stroke leaves the ball (its crossings with the circle of radius alpha) and the
//! points where the outward tangent ray of `p` crosses a stroke (angles are cut there, so
//! a component across the ray has its extreme angles on both sides of that point): the
//! extreme angles of the sketch inside the ball are attained at its vertices *or* there,
//! so the chosen segments no longer jump from sample to sample when the sampling step
//! changes (with [`GapTargets::Samples`], the paper's and the original code's rule, the
//! gap end moves by up to one sampling step). A segment ending inside a stroke segment
//! makes that point a vertex of the arrangement.
//!
//! Among the remaining candidates, grouped into their alpha-connected components (the
//! connected components of the sketch inside `B(p, alpha)`), the paper keeps for each
//! component the segments of minimal and maximal angle with the stroke tangent
//! ([`GapRule::PerComponent`], the default). The original code keeps only the minimal- and
//! maximal-angle segments over all candidates ([`GapRule::TwoPerEndpoint`]). Angles are
//! measured counter-clockwise from the outward tangent at `p`, in `(0, 2 pi]`, as in the
//! original code.
//!
//! Which candidates count as alpha-connected is [`Connectivity::Paper`] (above, the
//! default) or the original code's narrower test, [`Connectivity::Original`] (see
//! [`crate::connectivity`]), which keeps candidates that the sketch connects to `p`
//! through a third stroke, and others.

use rstar::primitives::{GeomWithData, Line};
use rstar::{RTree, AABB};
use vertices::BallIndex;

use crate::connectivity::OriginalConnectivity;
use crate::geom::{
    cross, dot, line_intersection_param, orient_sign, point_segment_dist2, segments_cross_properly,
    segments_intersect, sub, Point, Polyline,
};
use crate::intersections::{query_chunks, SegmentGrid};
use crate::options::{Connectivity, GapOptions, GapRule, GapTargets};
use crate::parallel::{chunk_bounds, map_chunks, worker_threads};
use crate::spatial::{point_key, point_map, PointMap};

/// The sketch as a graph: distinct points (bit-exact) and stroke edges between them.
pub(crate) struct SketchGraph {
    pub points: Vec<Point>,
    /// CSR adjacency.
    adj_start: Vec<u32>,
    adj: Vec<u32>,
    /// Vertex id of every sample of every curve.
    pub ids: Vec<Vec<u32>>,
}

impl SketchGraph {
    pub fn new(curves: &[Polyline]) -> Self {
        let total: usize = curves.iter().map(|c| c.len()).sum();
        let mut index: PointMap<u32> = point_map(total);
        let mut points = Vec::with_capacity(total);
        let mut ids = Vec::with_capacity(curves.len());
        for c in curves {
            let mut v = Vec::with_capacity(c.len());
            for p in c {
                // +0.0 and -0.0 are the same point
                let id = *index.entry(point_key(*p)).or_insert_with(|| {
                    points.push(*p);
                    (points.len() - 1) as u32
                });
                v.push(id);
            }
            ids.push(v);
        }
        let n = points.len();
        let mut deg = vec![0u32; n + 1];
        let mut edges = Vec::new();
        for v in &ids {
            for w in v.windows(2) {
                if w[0] != w[1] {
                    edges.push((w[0], w[1]));
                    deg[w[0] as usize] += 1;
                    deg[w[1] as usize] += 1;
                }
            }
        }
        let mut adj_start = vec![0u32; n + 1];
        for i in 0..n {
            adj_start[i + 1] = adj_start[i] + deg[i];
        }
        let mut fill = adj_start.clone();
        let mut adj = vec![0u32; adj_start[n] as usize];
        for (a, b) in edges {
            adj[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            adj[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
        SketchGraph {
            points,
            adj_start,
            adj,
            ids,
        }
    }

    pub fn neighbours(&self, v: u32) -> &[u32] {
        &self.adj[self.adj_start[v as usize] as usize..self.adj_start[v as usize + 1] as usize]
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }
}

type SegObj = GeomWithData<Line<[f64; 2]>, (u32, u32)>;

/// Box queries over the stroke segments (as vertex-id pairs): a uniform grid, or an
/// R-tree when the segments are too unevenly spread for one.
enum SegQuery {
    Grid(SegmentGrid),
    Tree(RTree<SegObj>),
}

impl SegQuery {
    fn new(curves: &[Polyline], g: &SketchGraph) -> Self {
        if let Some(grid) = SegmentGrid::new(curves) {
            return SegQuery::Grid(grid);
        }
        let mut segs = Vec::new();
        for v in &g.ids {
            for w in v.windows(2) {
                if w[0] != w[1] {
                    let (a, b) = (g.points[w[0] as usize], g.points[w[1] as usize]);
                    segs.push(GeomWithData::new(Line::new(a, b), (w[0], w[1])));
                }
            }
        }
        SegQuery::Tree(RTree::bulk_load(segs))
    }

    /// `f(a, b)` (vertex ids) for every segment whose bounding box meets the closed box
    /// `[lo, hi]`, until `f` returns `false`; `false` if it was stopped.
    fn for_each_in_box(
        &self,
        g: &SketchGraph,
        lo: Point,
        hi: Point,
        mut f: impl FnMut(u32, u32) -> bool,
    ) -> bool {
        match self {
            SegQuery::Grid(grid) => grid.for_each_in_box(lo, hi, |id, _, _| {
                let v = &g.ids[id.curve];
                f(v[id.seg], v[id.seg + 1])
            }),
            SegQuery::Tree(tree) => {
                for s in tree.locate_in_envelope_intersecting(&AABB::from_corners(lo, hi)) {
                    if !f(s.data.0, s.data.1) {
                        return false;
                    }
                }
                true
            }
        }
    }
}

/// Where a gap segment ends: at a sketch vertex, or at a point inside a stroke segment
/// (where the stroke leaves the ball).
#[derive(Debug, Clone, Copy)]
enum Target {
    Vertex(u32),
    OnSegment(Point, u32, u32),
}

impl Target {
    fn point(&self, g: &SketchGraph) -> Point {
        match *self {
            Target::Vertex(v) => g.points[v as usize],
            Target::OnSegment(q, _, _) => q,
        }
    }
}

/// Does the segment from vertex `vp` to `target` meet a stroke segment anywhere but at
/// its two ends?
///
/// A sketch vertex (other than `p` and the target) closer than `tol` to the segment also
/// counts as meeting it: snapping would put that vertex on the gap segment, and without
/// this rule a rounding-level perturbation of the input (a translation, say) decides
/// whether a target collinear with `p` and a nearer target is taken.
///
/// A long segment is examined in pieces of about `chunk_len` (a few stroke segment
/// lengths): each piece's box, padded by `tol`, is queried in turn, from `p` on, so that a
/// gap across the whole sketch (a large alpha) looks at the stroke segments near it, not
/// at every segment of its bounding box. The pieces' boxes cover the segment and its
/// `tol`-neighbourhood, and the test of each stroke segment is exact, so the answer is
/// the same as with one box. `examined` counts the stroke segments tested.
#[allow(clippy::too_many_arguments)]
fn meets_sketch(
    segs: &SegQuery,
    g: &SketchGraph,
    vp: u32,
    target: Target,
    tol: f64,
    chunk_len: f64,
    blocker: &mut Option<(u32, u32)>,
    examined: &mut u64,
) -> bool {
    let p = g.points[vp as usize];
    let q = target.point(g);
    let (vq, host) = match target {
        Target::Vertex(v) => (v, None),
        Target::OnSegment(_, a, b) => (u32::MAX, Some((a.min(b), a.max(b)))),
    };
    let lo = [p[0].min(q[0]) - tol, p[1].min(q[1]) - tol];
    let hi = [p[0].max(q[0]) + tol, p[1].max(q[1]) + tol];
    let in_box = |v: Point| v[0] >= lo[0] && v[0] <= hi[0] && v[1] >= lo[1] && v[1] <= hi[1];
    let d = sub(q, p);
    let tol2 = tol * tol;
    // `meets(a, b)`: the gap meets stroke segment a b (vertex ids)
    let meets = |a: u32, b: u32, examined: &mut u64| -> bool {
        *examined += 1;
        let (pa, pb) = (g.points[a as usize], g.points[b as usize]);
        for (v, pv) in [(a, pa), (b, pb)] {
            if v != vp && v != vq && in_box(pv) && point_segment_dist2(pv, p, q) < tol2 {
                let on_host_end = host.is_some_and(|(h0, h1)| (v == h0 || v == h1) && pv == q);
                if !on_host_end {
                    return true;
                }
            }
        }
        if host == Some((a.min(b), a.max(b))) {
            // the gap ends inside this segment: it may only touch it there, so p must not
            // lie on its line (that would be an overlap)
            return orient_sign(pa, pb, p) == 0;
        }
        let shared_p = a == vp || b == vp;
        let shared_q = a == vq || b == vq;
        if shared_p && shared_q {
            // the stroke edge p-q itself: the candidates are not alpha-connected, so this
            // cannot happen, but never add a gap along a stroke
            return true;
        }
        if shared_p || shared_q {
            let (base, other) = if shared_p {
                (p, if a == vp { pb } else { pa })
            } else {
                (q, if a == vq { pb } else { pa })
            };
            // Two segments sharing one endpoint meet elsewhere only if they overlap
            // collinearly, i.e. the other end lies on the ray towards the gap segment.
            let dir = if shared_p { d } else { sub(p, q) };
            let far = if shared_p { q } else { p };
            return orient_sign(base, far, other) == 0 && dot(dir, sub(other, base)) > 0.0;
        }
        segments_intersect(p, q, pa, pb)
    };
    // The stroke segment that blocked the previous candidate (the next one in angle) is
    // likely to block this one too: tested first, exactly like any other.
    if let Some((a, b)) = *blocker {
        if meets(a, b, examined) {
            return true;
        }
    }
    let mut found = |a: u32, b: u32| -> bool {
        if meets(a, b, examined) {
            *blocker = Some((a, b));
            return false; // stop the query
        }
        true
    };
    let chunks = query_chunks(
        p,
        q,
        chunk_len,
        MAX_GAP_CHUNKS,
        f64::NEG_INFINITY,
        f64::INFINITY,
    );
    // padding against the rounding of the pieces' ends (besides the tolerance)
    let pad = if chunks.pieces() == 1 {
        tol
    } else {
        tol + 1e-9 * chunks.query_len()
    };
    for chunk in chunks {
        let (clo, chi) = chunk.padded_box(pad);
        if !segs.for_each_in_box(g, clo, chi, &mut found) {
            return true;
        }
    }
    false
}

/// Sketch vertices from which the two spatial indexes of [`gap_segments`] are built at the
/// same time (below, the wait for a helper thread can exceed the work).
const PARALLEL_MIN_POINTS: usize = 20_000;

/// Most pieces a gap segment is cut into by [`meets_sketch`].
const MAX_GAP_CHUNKS: usize = 4096;

/// Endpoints below which the gap segments are computed on one thread.
const PARALLEL_MIN_ENDPOINTS: usize = 512;

/// Compute the gap segments of `curves` (preprocessed, with their intersection points
/// inserted so that crossing strokes share vertices) at radius `alpha`, with the paper's
/// connectivity ([`gap_segments_with`] for the other options).
pub fn gap_segments(
    curves: &[Polyline],
    alpha: f64,
    rule: GapRule,
    targets: GapTargets,
) -> Vec<[Point; 2]> {
    let opts = GapOptions {
        rule,
        targets,
        connectivity: Connectivity::Paper,
    };
    gap_segments_with(curves, alpha, opts, None)
}

/// [`gap_segments`] with the options `opts`. `before_insertion`: the same curves before
/// their intersection points were inserted (same number and order), for
/// [`Connectivity::Original`], which numbers the samples as the original code does
/// (`None`: `curves` are taken as given to the original, and its crossings inserted into
/// them).
pub fn gap_segments_with(
    curves: &[Polyline],
    alpha: f64,
    opts: GapOptions,
    before_insertion: Option<&[Polyline]>,
) -> Vec<[Point; 2]> {
    gap_segments_counted(curves, alpha, opts, before_insertion).0
}

/// How much work [`gap_segments_counted`] did: load-independent counts, which grow with
/// alpha until the ball of every endpoint holds the whole sketch.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GapWork {
    /// Stroke endpoints (the centres of the balls).
    pub endpoints: u64,
    /// Sketch vertices within alpha of an endpoint, summed over the endpoints.
    pub ball_vertices: u64,
    /// Candidate targets (vertices and points on segments) sorted by angle.
    pub candidates: u64,
    /// Visibility tests (candidate segments tested against the sketch).
    pub visibility_tests: u64,
    /// Stroke segments examined by those tests.
    pub segments_examined: u64,
}

impl GapWork {
    fn add(&mut self, o: &GapWork) {
        self.endpoints += o.endpoints;
        self.ball_vertices += o.ball_vertices;
        self.candidates += o.candidates;
        self.visibility_tests += o.visibility_tests;
        self.segments_examined += o.segments_examined;
    }

    /// The counts as `(name, value)` pairs (the keys of `SketchShape::work`).
    pub fn entries(&self) -> [(&'static str, u64); 5] {
        [
            ("gap_endpoints", self.endpoints),
            ("gap_ball_vertices", self.ball_vertices),
            ("gap_candidates", self.candidates),
            ("gap_visibility_tests", self.visibility_tests),
            ("gap_segments_examined", self.segments_examined),
        ]
    }
}

/// [`gap_segments_with`] and the work it took.
pub fn gap_segments_counted(
    curves: &[Polyline],
    alpha: f64,
    opts: GapOptions,
    before_insertion: Option<&[Polyline]>,
) -> (Vec<[Point; 2]>, GapWork) {
    let GapOptions {
        rule,
        targets,
        connectivity,
    } = opts;
    let g = SketchGraph::new(curves);
    if g.len() < 2 || alpha.is_nan() || alpha <= 0.0 {
        return (Vec::new(), GapWork::default());
    }
    // the two spatial indexes, at the same time on large sketches: a grid of the vertices
    // (the candidates, balls of radius alpha) and a grid of the stroke segments (the
    // crossing tests: box queries only), each with an R-tree as its fallback
    let (points, segs) = crate::parallel::join(
        g.len() >= PARALLEL_MIN_POINTS,
        || BallIndex::new(&g.points, alpha),
        || SegQuery::new(curves, &g),
    );

    // Endpoints with their outward tangents, curves and ends (true: the first sample).
    let mut endpoints: Vec<Endpoint> = Vec::new();
    for (c, v) in g.ids.iter().enumerate() {
        if v.len() < 2 || v.first() == v.last() {
            continue; // closed (or degenerate) stroke: no endpoints
        }
        let n = v.len();
        let (s0, s1) = (g.points[v[0] as usize], g.points[v[1] as usize]);
        let (e0, e1) = (g.points[v[n - 1] as usize], g.points[v[n - 2] as usize]);
        endpoints.push((v[0], sub(s0, s1), c as u32, true));
        endpoints.push((v[n - 1], sub(e0, e1), c as u32, false));
    }

    // The endpoints in contiguous chunks, on several threads when there are many; the
    // results are concatenated in order (and sorted below), as if run in one loop.
    // the snapping tolerance (of the bounding-box diagonal)
    let tol = crate::geom::bbox(std::iter::once(&g.points))
        .map(|(lo, hi)| crate::tolerance::SNAP * crate::geom::dist(lo, hi))
        .filter(|t| t.is_finite())
        .unwrap_or(0.0);
    // pieces of the visibility test: 2 mean stroke segment lengths, the side of the
    // segment grid's cells (DR_05's gap stage, developers' build: 599 M instructions with
    // 4, 571 M with 2, 565 M with 1.5, 579 M with 1; 2 keeps a long gap's pieces fewer)
    let (mut total_len, mut n_edges) = (0.0, 0usize);
    for v in &g.ids {
        for w in v.windows(2) {
            if w[0] != w[1] {
                total_len += crate::geom::dist(g.points[w[0] as usize], g.points[w[1] as usize]);
                n_edges += 1;
            }
        }
    }
    let chunk_len = if n_edges > 0 && total_len.is_finite() {
        2.0 * total_len / n_edges as f64
    } else {
        0.0
    };
    // the original's numbering of the samples, where our vertices are found within the
    // moves of snapping and of the intersection insertion's merging
    let original = (connectivity == Connectivity::Original).then(|| {
        let before = before_insertion.unwrap_or(curves);
        let lookup = 4.0 * (tol + crate::tolerance::intersection_tolerance(curves));
        OriginalConnectivity::new(before, lookup)
    });
    let ctx = GapContext {
        g: &g,
        original: original.as_ref(),
        points: &points,
        segs: &segs,
        alpha,
        rule,
        targets,
        tol,
        chunk_len,
    };
    let threads = worker_threads(endpoints.len(), PARALLEL_MIN_ENDPOINTS);
    let mut work = GapWork::default();
    let mut out = if threads >= 2 {
        let bounds = chunk_bounds(endpoints.len(), threads, |i| i);
        let parts = map_chunks(&bounds, |range| ctx.run(&endpoints[range]));
        let mut out = Vec::new();
        for (segs, w) in parts {
            out.extend(segs);
            work.add(&w);
        }
        out
    } else {
        let (out, w) = ctx.run(&endpoints);
        work = w;
        out
    };
    // The same segment may come from both of its ends.
    let key = |p: Point| ((p[0] + 0.0).to_bits(), (p[1] + 0.0).to_bits());
    for s in out.iter_mut() {
        if key(s[0]) > key(s[1]) {
            s.swap(0, 1);
        }
    }
    out.sort_unstable_by_key(|s| (key(s[0]), key(s[1])));
    out.dedup();
    (out, work)
}

/// A stroke endpoint: vertex, outward tangent, curve, and whether it is the curve's first
/// sample.
type Endpoint = (u32, Point, u32, bool);

/// What the per-endpoint work of [`gap_segments`] reads.
struct GapContext<'a> {
    g: &'a SketchGraph,
    /// The original's connectivity test ([`Connectivity::Original`]); `None`: the paper's.
    original: Option<&'a OriginalConnectivity>,
    points: &'a BallIndex,
    segs: &'a SegQuery,
    alpha: f64,
    rule: GapRule,
    targets: GapTargets,
    /// Proximity tolerance of [`meets_sketch`] (1e-9 of the bounding-box diagonal, the
    /// snapping tolerance).
    tol: f64,
    /// Length of the pieces of [`meets_sketch`]'s test (sketch units; 0: one piece).
    chunk_len: f64,
}

impl GapContext<'_> {
    /// The gap segments from `endpoints` (vertex, outward tangent), in order.
    fn run(&self, endpoints: &[Endpoint]) -> (Vec<[Point; 2]>, GapWork) {
        if self.original.is_some() {
            self.run_with::<true>(endpoints)
        } else {
            self.run_with::<false>(endpoints)
        }
    }

    /// [`GapContext::run`] with the original's connectivity test (`ORIGINAL`, then
    /// `self.original` is set) or the paper's (compiled without the other's checks).
    fn run_with<const ORIGINAL: bool>(&self, endpoints: &[Endpoint]) -> (Vec<[Point; 2]>, GapWork) {
        let GapContext {
            g,
            original,
            points,
            segs,
            alpha,
            rule,
            targets,
            tol,
            chunk_len,
        } = *self;
        let alpha2 = alpha * alpha;
        let mut out: Vec<[Point; 2]> = Vec::new();
        let mut work = GapWork {
            endpoints: endpoints.len() as u64,
            ..GapWork::default()
        };
        // where strokes leave the ball: slightly inside the circle, so "within alpha" holds
        let r_clip = alpha * (1.0 - 1e-9);
        // Scratch space reused across endpoints: component label per vertex (u32::MAX = none).
        let mut label = vec![u32::MAX; g.len()];
        let mut in_ball = vec![false; g.len()];
        let mut stack = Vec::new();
        // the original's test: connected per ball vertex, and its scratch space
        let mut orig_connected = if ORIGINAL {
            vec![false; g.len()]
        } else {
            Vec::new()
        };
        let mut occurrences = Vec::new();
        // per endpoint, reused: the ball, the candidates (component, angle, target) and
        // their targets
        let mut ball: Vec<u32> = Vec::new();
        let mut cands: Vec<u128> = Vec::new();
        let mut tgts: Vec<Target> = Vec::new();
        for &(vp, tangent, curve, at_start) in endpoints {
            let p = g.points[vp as usize];
            // the vertices within alpha of p, in id order (so that the result does not
            // depend on the index's order)
            points.ball(p, alpha2, &mut ball);
            work.ball_vertices += ball.len() as u64;
            for &v in &ball {
                in_ball[v as usize] = true;
            }
            // Components of the sketch inside the ball; p's component gets label 0.
            let mut n_comp = 0u32;
            for s in std::iter::once(vp).chain(ball.iter().copied()) {
                if label[s as usize] != u32::MAX || !in_ball[s as usize] {
                    continue;
                }
                label[s as usize] = n_comp;
                stack.push(s);
                while let Some(x) = stack.pop() {
                    for &y in g.neighbours(x) {
                        if in_ball[y as usize] && label[y as usize] == u32::MAX {
                            label[y as usize] = n_comp;
                            stack.push(y);
                        }
                    }
                }
                n_comp += 1;
            }
            if let Some(o) = original {
                let test = o.endpoint(p, curve as usize, at_start, alpha, &mut occurrences);
                for &q in &ball {
                    let by_paper = label[q as usize] == 0;
                    orig_connected[q as usize] = match &test {
                        Some(t) => t
                            .connected(g.points[q as usize], &mut occurrences)
                            .unwrap_or(by_paper),
                        None => by_paper,
                    };
                }
            }
            // alpha-connected to p (the candidates that are dropped)
            let connected = |q: u32| -> bool {
                if ORIGINAL {
                    q == vp || orig_connected[q as usize]
                } else {
                    label[q as usize] == 0
                }
            };
            // Candidates not alpha-connected to p, with their angles.
            cands.clear();
            tgts.clear();
            let angle_of = |q: Point| -> Option<f64> {
                let d = sub(q, p);
                if d == [0.0, 0.0] {
                    return None;
                }
                let mut angle = cross(tangent, d).atan2(dot(tangent, d));
                if angle < 1e-10 {
                    angle += std::f64::consts::TAU;
                }
                Some(angle)
            };
            let group = |comp: u32| -> u32 {
                match rule {
                    GapRule::PerComponent => comp,
                    GapRule::TwoPerEndpoint => 1,
                }
            };
            for &q in &ball {
                if q == vp || connected(q) {
                    continue;
                }
                if let Some(angle) = angle_of(g.points[q as usize]) {
                    cands.push(cand_key(group(label[q as usize]), angle, tgts.len()));
                    tgts.push(Target::Vertex(q));
                }
            }
            if targets == GapTargets::Continuous {
                // Points where a stroke leaves the ball: the extreme angles of the part of the
                // sketch inside the ball are reached at its vertices or there. And points
                // where the outward tangent ray of p (the angle cut, 0 = 2 pi) crosses the
                // sketch: a component straddling the cut has its extreme angles there, on
                // both sides (the sample rule takes the samples nearest to the cut, which
                // move with the step).
                let tlen = dot(tangent, tangent).sqrt();
                let ray_end = if tlen > 0.0 {
                    Some(crate::geom::lerp(
                        p,
                        crate::geom::add(p, tangent),
                        r_clip / tlen,
                    ))
                } else {
                    None
                };
                let mut chord = n_comp;
                let (lo, hi) = ([p[0] - alpha, p[1] - alpha], [p[0] + alpha, p[1] + alpha]);
                segs.for_each_in_box(g, lo, hi, |a, b| {
                    let (ia, ib) = (
                        a == vp || in_ball[a as usize],
                        b == vp || in_ball[b as usize],
                    );
                    let (pa, pb) = (g.points[a as usize], g.points[b as usize]);
                    let d = sub(pb, pa);
                    let f = sub(pa, p);
                    let qa = dot(d, d);
                    let qb = 2.0 * dot(f, d);
                    let qc = dot(f, f) - r_clip * r_clip;
                    let disc = qb * qb - 4.0 * qa * qc;
                    if qa == 0.0 || disc <= 0.0 {
                        return true;
                    }
                    let comp = if ia {
                        label[a as usize]
                    } else if ib {
                        label[b as usize]
                    } else {
                        chord += 1; // a chord through the ball is a component of its own
                        chord
                    };
                    // alpha-connected to p (through the segment's end inside the ball)
                    let joined = if ORIGINAL {
                        if ia {
                            connected(a)
                        } else {
                            ib && connected(b)
                        }
                    } else {
                        comp == 0
                    };
                    if joined {
                        return true;
                    }
                    if let Some(e) = ray_end {
                        // the cut ray crosses this segment properly (not at its ends: its
                        // vertices are candidates already)
                        // (segments whose box misses the ray's cannot cross it)
                        let misses = pa[0].max(pb[0]) < p[0].min(e[0])
                            || pa[0].min(pb[0]) > p[0].max(e[0])
                            || pa[1].max(pb[1]) < p[1].min(e[1])
                            || pa[1].min(pb[1]) > p[1].max(e[1]);
                        if !misses && a != vp && b != vp && segments_cross_properly(p, e, pa, pb) {
                            if let Some(t) = line_intersection_param(pa, pb, p, e) {
                                if t > 0.0 && t < 1.0 {
                                    let q = crate::geom::lerp(pa, pb, t);
                                    for angle in [0.0, std::f64::consts::TAU] {
                                        cands.push(cand_key(group(comp), angle, tgts.len()));
                                        tgts.push(Target::OnSegment(q, a, b));
                                    }
                                }
                            }
                        }
                    }
                    if ia && ib {
                        return true;
                    }
                    let sq = disc.sqrt();
                    for t in [(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)] {
                        if t > 0.0 && t < 1.0 {
                            let q = crate::geom::lerp(pa, pb, t);
                            if let Some(angle) = angle_of(q) {
                                cands.push(cand_key(group(comp), angle, tgts.len()));
                                tgts.push(Target::OnSegment(q, a, b));
                            }
                        }
                    }
                    true
                });
            }
            for &v in &ball {
                in_ball[v as usize] = false;
                label[v as usize] = u32::MAX;
            }
            if ORIGINAL {
                for &v in &ball {
                    orig_connected[v as usize] = false;
                }
            }
            label[vp as usize] = u32::MAX;
            in_ball[vp as usize] = false;

            work.candidates += cands.len() as u64;
            // by (component, angle in `total_cmp` order, target): the keys are unique (the
            // target), so the unstable sort is the stable one
            cands.sort_unstable();
            let mut i = 0;
            while i < cands.len() {
                let mut j = i;
                while j < cands.len() && cands[j] >> 96 == cands[i] >> 96 {
                    j += 1;
                }
                let grp = &cands[i..j];
                let mut blocker = None;
                let (mut tests, mut examined) = (0u64, 0u64);
                let mut free = |c: &u128| {
                    let t = tgts[*c as u32 as usize];
                    tests += 1;
                    !meets_sketch(segs, g, vp, t, tol, chunk_len, &mut blocker, &mut examined)
                };
                // minimal angle: first candidate whose segment does not meet the sketch
                if let Some(lo) = grp.iter().position(&mut free) {
                    out.push([p, tgts[grp[lo] as u32 as usize].point(g)]);
                    if let Some(hi) = grp[lo + 1..].iter().rposition(&mut free) {
                        out.push([p, tgts[grp[lo + 1 + hi] as u32 as usize].point(g)]);
                    }
                }
                work.visibility_tests += tests;
                work.segments_examined += examined;
                i = j;
            }
        }
        (out, work)
    }
}

/// A candidate as one integer, in the order of (component or group, angle by
/// [`f64::total_cmp`], index of its target): `group << 96 | angle << 32 | target`.
#[inline]
fn cand_key(group: u32, angle: f64, target: usize) -> u128 {
    ((group as u128) << 96) | ((total_order_bits(angle) as u128) << 32) | target as u32 as u128
}

/// The bits of `x` as an integer in the order of [`f64::total_cmp`].
#[inline]
fn total_order_bits(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

#[cfg(test)]
mod tests;

mod vertices;
