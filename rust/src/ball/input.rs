//! The input geometry the resampled strokes approximate, and the second pass of the
//! empty-ball test that decides the faces near the threshold on it.

use rstar::{PointDistance, RTree};

use super::ascent::{ascend_to, REFINED_PER_FACE};
use super::BallTest;
use crate::geom::{Point, Polyline};
use crate::preprocess::EdgeSpan;

/// The geometry the resampled strokes of an arrangement approximate, for
/// [`super::empty_ball_test_with_input`].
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
/// The second pass of [`super::empty_ball_test_with_input`]: the faces within `g.deviation` of
/// the threshold decided on the input geometry. Returns how many faces were examined.
pub(super) fn decide_on_input<'a>(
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
