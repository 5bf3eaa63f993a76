//! Preprocessing of raw strokes into the curves the algorithm runs on: the original
//! MATLAB pipeline of the paper's code (`contour_cpp.m` / `exportToCpp.m`), then the
//! insertion of stroke-stroke intersections that the original C++ code does itself.
//!
//! 0. Validation: non-finite coordinates are an input error; consecutive duplicate
//!    points are removed; strokes with fewer than 2 distinct points are dropped (with a
//!    warning). A closed stroke becomes a polyline repeating its first point.
//! 1. Merge curves whose end points coincide (`mergeCurvesSharingEndpoints.m`): while
//!    some pair `i < j` (first in lexicographic order) has end points closer than
//!    `merge_tol`, `i` is reversed if its *start* is the shared point, `j` is reversed if
//!    its *end* is, and `j` minus its first point is appended to `i`.
//! 2. Split at sharp vertices (`splitSharpAngles.m`): interior vertices where
//!    `dot(prev edge, next edge) < 0` cut the curve; pieces with at most 2 edges are
//!    dropped; each cut end is pulled back by `1e-3` of its edge.
//! 3. Split at self-intersections (`split_self_intersections.m`): the first pair of
//!    non-adjacent edges `(e1, e2)` (lexicographic) that intersect and are not parallel
//!    splits the curve after `e1`; both new ends are pulled back by `1e-3` of their edge;
//!    the first part is final and the rest is appended to the list and examined again.
//! 4. Uniform arc-length resampling (`resample_polygon.m`): `ceil(L / h)` equal edges;
//!    while the result has at most 2 points, resample *that result* with half the step
//!    (exactly as the original script does). A closed loop gets at least 3 edges.
//! 5. Optionally, [`crate::intersect::insert_intersections`].
//!
//! The original script ignores `openCurve`: to reproduce its output exactly, pass every
//! stroke as open (see `rust/tests/preprocess_reference.rs`).

use std::collections::HashMap;

use crate::geom::{
    bbox_diagonal, cross, dist, dot, norm, orient_sign, sub, Point, Polyline, Stroke,
};
use crate::{Error, Result};
use rstar::primitives::{GeomWithData, Rectangle};
use rstar::{RTree, AABB};

/// Resampling step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Absolute step in sketch units (`Absolute(4.0)` is the original code's).
    Absolute(f64),
    /// Fraction of the bounding-box diagonal (the paper: 0.005).
    BBoxFraction(f64),
}

impl Default for Step {
    fn default() -> Self {
        Step::BBoxFraction(0.005)
    }
}

/// Options of [`preprocess`]. The defaults are the paper's pipeline.
#[derive(Debug, Clone, PartialEq)]
pub struct PreprocessOptions {
    pub step: Step,
    /// Strokes whose endpoints are closer than this are merged (1e-10).
    pub merge_tol: f64,
    /// Split where `dot(prev edge, next edge) < 0` (turns sharper than 90 degrees).
    pub split_sharp_angles: bool,
    /// Split strokes at their self-intersections.
    pub split_self_intersections: bool,
    /// Insert every stroke-stroke intersection point as a sample of both strokes.
    pub insert_intersections: bool,
}

impl Default for PreprocessOptions {
    fn default() -> Self {
        PreprocessOptions {
            step: Step::default(),
            merge_tol: 1e-10,
            split_sharp_angles: true,
            split_self_intersections: true,
            insert_intersections: true,
        }
    }
}

/// Result of [`preprocess`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Preprocessed {
    /// The curves; a closed curve repeats its first point at the end.
    pub curves: Vec<Polyline>,
    /// The absolute step used.
    pub step: f64,
    /// Human-readable notes on what was dropped or fixed (one-point strokes, ...).
    pub warnings: Vec<String>,
}

/// Fraction of the cut edge by which the ends of split pieces are pulled back.
pub const SPLIT_PULL_BACK: f64 = 1e-3;

/// Two edges are "parallel" for the self-intersection split when
/// `|cross(e1, e2)| < PARALLEL_SIN * |e1| |e2|`. The original uses `|cross| < 1e-7` in
/// absolute terms on its ~2-unit input edges; this is the same threshold made
/// scale-invariant.
pub const PARALLEL_SIN: f64 = 2.5e-8;

/// Validate, merge, split and resample `strokes`.
pub fn preprocess(strokes: &[Stroke], opts: &PreprocessOptions) -> Result<Preprocessed> {
    let mut warnings = Vec::new();
    let curves = validate(strokes, &mut warnings)?;
    let step = match opts.step {
        Step::Absolute(h) => {
            if !(h.is_finite() && h > 0.0) {
                return Err(Error::input(format!(
                    "step must be a positive number, got {h}"
                )));
            }
            h
        }
        Step::BBoxFraction(f) => {
            if !(f.is_finite() && f > 0.0) {
                return Err(Error::input(format!(
                    "step fraction must be a positive number, got {f}"
                )));
            }
            f * bbox_diagonal(&curves)
        }
    };
    if opts.merge_tol.is_nan() {
        return Err(Error::input(format!(
            "merge_tol must be a number, got {}",
            opts.merge_tol
        )));
    }
    let mut curves = merge_curves(curves, opts.merge_tol);
    if opts.split_sharp_angles {
        let before = curves.len();
        let (split, dropped) = split_sharp_angles(&curves);
        curves = split;
        if dropped > 0 {
            warnings.push(format!(
                "sharp-angle split: {dropped} piece(s) with at most 2 edges dropped ({before} curves in, {} out)",
                curves.len()
            ));
        }
    }
    if opts.split_self_intersections {
        curves = split_self_intersections(&curves);
    }
    let curves: Vec<Polyline> = curves
        .iter()
        .map(|c| resample(c, step))
        .collect::<Result<_>>()?;
    if curves.is_empty() {
        return Err(Error::input(
            "no curve left after preprocessing (every stroke had at most 2 edges between sharp turns)",
        ));
    }
    let curves = if opts.insert_intersections {
        crate::intersect::insert_intersections(&curves)
    } else {
        curves
    };
    Ok(Preprocessed {
        curves,
        step,
        warnings,
    })
}

/// Step 0: finite coordinates, no consecutive duplicates, at least 2 distinct points.
/// Closed strokes repeat their first point at the end.
pub fn validate(strokes: &[Stroke], warnings: &mut Vec<String>) -> Result<Vec<Polyline>> {
    let mut out = Vec::with_capacity(strokes.len());
    for (i, s) in strokes.iter().enumerate() {
        if let Some(j) = s
            .points
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(Error::input(format!(
                "stroke {i}: non-finite coordinate at sample {j}"
            )));
        }
        let mut pts: Polyline = s.points.clone();
        let n0 = pts.len();
        pts.dedup();
        if s.closed {
            while pts.len() > 1 && pts.first() == pts.last() {
                pts.pop();
            }
        }
        if pts.len() < 2 {
            warnings.push(format!(
                "stroke {i}: fewer than 2 distinct points ({n0} sample(s)), dropped"
            ));
            continue;
        }
        if s.closed {
            if pts.len() >= 3 {
                pts.push(pts[0]);
            } else {
                warnings.push(format!(
                    "stroke {i}: closed stroke with 2 distinct points, kept open"
                ));
            }
        }
        out.push(pts);
    }
    if out.is_empty() {
        return Err(Error::input("no stroke with at least 2 distinct points"));
    }
    Ok(out)
}

fn is_closed(c: &[Point]) -> bool {
    c.len() >= 4 && c.first() == c.last()
}

/// Grid hash of curve end points for the merge step.
struct EndpointGrid {
    cell: f64,
    map: HashMap<(i64, i64), Vec<usize>>,
}

impl EndpointGrid {
    fn key(&self, p: Point) -> (i64, i64) {
        // `as` saturates: huge coordinates only make cells collide.
        (
            (p[0] / self.cell).floor() as i64,
            (p[1] / self.cell).floor() as i64,
        )
    }
    fn insert(&mut self, p: Point, id: usize) {
        let k = self.key(p);
        self.map.entry(k).or_default().push(id);
    }
    fn remove(&mut self, p: Point, id: usize) {
        let k = self.key(p);
        if let Some(v) = self.map.get_mut(&k) {
            if let Some(pos) = v.iter().position(|&x| x == id) {
                v.swap_remove(pos);
            }
        }
    }
    /// Ids with an end point in the cells around `p`.
    fn near(&self, p: Point, out: &mut Vec<usize>) {
        let (kx, ky) = self.key(p);
        for dx in -1..=1i64 {
            for dy in -1..=1i64 {
                if let Some(v) = self
                    .map
                    .get(&(kx.saturating_add(dx), ky.saturating_add(dy)))
                {
                    out.extend_from_slice(v);
                }
            }
        }
    }
}

/// Step 1: merge curves sharing end points, exactly in the order of the original
/// (`mergeCurvesSharingEndpoints.m`: repeatedly merge the lexicographically first pair
/// `i < j` whose end points are closer than `tol`), in `O(n)` hash look-ups per merge.
pub fn merge_curves(curves: Vec<Polyline>, tol: f64) -> Vec<Polyline> {
    if tol <= 0.0 || tol.is_nan() || curves.len() < 2 {
        return curves;
    }
    let n = curves.len();
    let mut curves: Vec<Option<Polyline>> = curves.into_iter().map(Some).collect();
    let mut grid = EndpointGrid {
        cell: tol,
        map: HashMap::new(),
    };
    for (i, c) in curves.iter().enumerate() {
        let c = c.as_ref().expect("alive");
        grid.insert(c[0], i);
        grid.insert(*c.last().expect("non-empty"), i);
    }
    let ends = |c: &Polyline| (c[0], *c.last().expect("non-empty"));
    let matches = |ci: &Polyline, cj: &Polyline| {
        let (a0, a1) = ends(ci);
        let (b0, b1) = ends(cj);
        dist(a0, b0) < tol || dist(a0, b1) < tol || dist(a1, b0) < tol || dist(a1, b1) < tol
    };
    let mut cand = Vec::new();
    // Smallest alive j satisfying `pred(j)` among the curves with an end point near an
    // end point of curve i.
    let mut find = |curves: &Vec<Option<Polyline>>,
                    grid: &EndpointGrid,
                    i: usize,
                    greater: bool|
     -> Option<usize> {
        let ci = curves[i].as_ref()?;
        cand.clear();
        let (a0, a1) = ends(ci);
        grid.near(a0, &mut cand);
        grid.near(a1, &mut cand);
        let mut best: Option<usize> = None;
        for &j in cand.iter() {
            if j == i || (greater && j < i) || (!greater && j > i) {
                continue;
            }
            if best.is_some_and(|b| b <= j) {
                continue;
            }
            if let Some(cj) = curves[j].as_ref() {
                if matches(ci, cj) {
                    best = Some(j);
                }
            }
        }
        best
    };
    let merge =
        |curves: &mut Vec<Option<Polyline>>, grid: &mut EndpointGrid, i: usize, j: usize| {
            let mut ci = curves[i].take().expect("alive");
            let mut cj = curves[j].take().expect("alive");
            let (a0, a1) = ends(&ci);
            let (b0, b1) = ends(&cj);
            grid.remove(a0, i);
            grid.remove(a1, i);
            grid.remove(b0, j);
            grid.remove(b1, j);
            let d00 = dist(a0, b0) < tol;
            let d01 = dist(a0, b1) < tol;
            let d11 = dist(a1, b1) < tol;
            let flip_j = d01 || d11;
            let flip_i = d01 || d00;
            if flip_i {
                ci.reverse();
            }
            if flip_j {
                cj.reverse();
            }
            ci.extend_from_slice(&cj[1..]);
            let (c0, c1) = ends(&ci);
            grid.insert(c0, i);
            grid.insert(c1, i);
            curves[i] = Some(ci);
        };
    let mut i = 0;
    while i < n {
        if curves[i].is_none() {
            i += 1;
            continue;
        }
        let Some(j) = find(&curves, &grid, i, true) else {
            i += 1;
            continue;
        };
        merge(&mut curves, &mut grid, i, j);
        // Only curve i changed: a pair (i' < i, i) may now be the first one.
        while let Some(ip) = find(&curves, &grid, i, false) {
            merge(&mut curves, &mut grid, ip, i);
            i = ip;
        }
        // Re-examine i (its end points changed) before moving on.
    }
    curves.into_iter().flatten().collect()
}

/// Step 2: split at interior vertices where `dot(prev edge, next edge) < 0`
/// (`splitSharpAngles.m`). Pieces with at most 2 edges are dropped; cut ends are pulled
/// back by [`SPLIT_PULL_BACK`] of their edge. Returns the pieces and the number dropped.
pub fn split_sharp_angles(curves: &[Polyline]) -> (Vec<Polyline>, usize) {
    let mut out = Vec::with_capacity(curves.len());
    let mut dropped = 0;
    for c in curves {
        let n = c.len();
        let mut idx = vec![0usize];
        for i in 1..n.saturating_sub(1) {
            if dot(sub(c[i], c[i - 1]), sub(c[i + 1], c[i])) < 0.0 {
                idx.push(i);
            }
        }
        idx.push(n - 1);
        let npieces = idx.len() - 1;
        for j in 0..npieces {
            let (s, e) = (idx[j], idx[j + 1]);
            if e - s <= 2 {
                dropped += 1;
                continue;
            }
            let mut piece = c[s..=e].to_vec();
            let m = piece.len();
            if j + 1 != npieces {
                // end pulled back toward the previous vertex
                let (p, q) = (piece[m - 2], piece[m - 1]);
                piece[m - 1] = [
                    p[0] + (q[0] - p[0]) * (1.0 - SPLIT_PULL_BACK),
                    p[1] + (q[1] - p[1]) * (1.0 - SPLIT_PULL_BACK),
                ];
            }
            if j != 0 {
                let (p, q) = (piece[0], piece[1]);
                piece[0] = [
                    q[0] - (q[0] - p[0]) * (1.0 - SPLIT_PULL_BACK),
                    q[1] - (q[1] - p[1]) * (1.0 - SPLIT_PULL_BACK),
                ];
            }
            out.push(piece);
        }
    }
    (out, dropped)
}

/// The self-intersection rule of step 3 for edges `ab` and `cd` (non-adjacent): not
/// parallel (see [`PARALLEL_SIN`]) and the closed segments share a point (exact).
fn self_edges_intersect(a: Point, b: Point, c: Point, d: Point) -> bool {
    let u = sub(b, a);
    let v = sub(d, c);
    if cross(u, v).abs() < PARALLEL_SIN * norm(u) * norm(v) {
        return false;
    }
    let o1 = orient_sign(a, b, c);
    let o2 = orient_sign(a, b, d);
    if o1 == o2 && o1 != 0 {
        return false;
    }
    let o3 = orient_sign(c, d, a);
    let o4 = orient_sign(c, d, b);
    if o3 == o4 && o3 != 0 {
        return false;
    }
    // Not collinear (excluded by the parallel test), so the segments meet.
    true
}

/// The segments of one polyline grouped into maximal runs that are strictly monotone
/// along one axis. Non-adjacent segments of one run cannot meet (their ranges along the
/// run's axis are disjoint), so self-intersection candidates of a segment are only in
/// other runs, found with an R-tree of run boxes and a binary search inside each run.
struct MonotoneChains {
    /// `(first segment, last segment, axis, increasing)`.
    runs: Vec<(usize, usize, usize, bool)>,
    run_of: Vec<usize>,
    tree: RTree<GeomWithData<Rectangle<[f64; 2]>, usize>>,
}

impl MonotoneChains {
    fn new(c: &[Point]) -> Self {
        let nseg = c.len() - 1;
        let sign = |v: f64| {
            if v > 0.0 {
                1i8
            } else if v < 0.0 {
                -1
            } else {
                0
            }
        };
        let mut runs = Vec::new();
        let mut run_of = vec![0usize; nseg];
        let mut start = 0usize;
        // allowed direction per axis (0: axis not monotone in this run)
        let mut dir = [0i8; 2];
        for g in 0..nseg {
            let d = sub(c[g + 1], c[g]);
            let sg = [sign(d[0]), sign(d[1])];
            if g == start {
                dir = sg;
            } else {
                let nd = [
                    if dir[0] != 0 && sg[0] == dir[0] {
                        dir[0]
                    } else {
                        0
                    },
                    if dir[1] != 0 && sg[1] == dir[1] {
                        dir[1]
                    } else {
                        0
                    },
                ];
                if nd == [0, 0] {
                    let axis = if dir[0] != 0 { 0 } else { 1 };
                    runs.push((start, g - 1, axis, dir[axis] >= 0));
                    start = g;
                    dir = sg;
                } else {
                    dir = nd;
                }
            }
            run_of[g] = runs.len();
        }
        let axis = if dir[0] != 0 { 0 } else { 1 };
        runs.push((start, nseg - 1, axis, dir[axis] >= 0));
        let boxes = runs
            .iter()
            .enumerate()
            .map(|(k, &(lo, hi, _, _))| {
                let mut mn = c[lo];
                let mut mx = c[lo];
                // monotone along one axis only: scan the run's vertices for the box
                for p in &c[lo..=hi + 1] {
                    mn = [mn[0].min(p[0]), mn[1].min(p[1])];
                    mx = [mx[0].max(p[0]), mx[1].max(p[1])];
                }
                GeomWithData::new(Rectangle::from_corners(mn, mx), k)
            })
            .collect();
        MonotoneChains {
            runs,
            run_of,
            tree: RTree::bulk_load(boxes),
        }
    }

    /// Segments `g2 >= g + 2` of other runs whose extent along their run's axis overlaps
    /// the query segment `ab` (segment `g`), sorted.
    fn candidates(&self, c: &[Point], a: Point, b: Point, g: usize, out: &mut Vec<usize>) {
        let own = self.run_of[g];
        let env = AABB::from_corners(a, b);
        for r in self.tree.locate_in_envelope_intersecting(&env) {
            let k = r.data;
            let (lo, hi, axis, inc) = self.runs[k];
            if k == own || hi < g + 2 {
                continue;
            }
            let (qlo, qhi) = (a[axis].min(b[axis]), a[axis].max(b[axis]));
            let verts = &c[lo..=hi + 1];
            let m = verts.len();
            let (first, end) = if inc {
                (
                    lo + verts[1..].partition_point(|p| p[axis] < qlo),
                    lo + verts[..m - 1].partition_point(|p| p[axis] <= qhi),
                )
            } else {
                (
                    lo + verts[1..].partition_point(|p| p[axis] > qhi),
                    lo + verts[..m - 1].partition_point(|p| p[axis] >= qlo),
                )
            };
            out.extend(first.max(g + 2)..end);
        }
        out.sort_unstable();
    }
}

/// Step 3 on one curve: the chain of pieces `[a0, a1, ..., rest]` produced by repeatedly
/// splitting at the first self-intersection.
fn split_self_chain(c: &Polyline) -> Vec<Polyline> {
    split_self_chain_with(c, c.len() > 40)
}

/// [`split_self_chain`] with candidate edges from an R-tree (`use_tree`) or all of them.
fn split_self_chain_with(c: &Polyline, use_tree: bool) -> Vec<Polyline> {
    let n = c.len();
    if n < 4 {
        return vec![c.clone()];
    }
    // Segments are indexed globally (segment g: c[g] -> c[g + 1]); a piece is the suffix
    // starting at vertex `s` whose first point is replaced by `first`.
    let index = if use_tree {
        Some(MonotoneChains::new(c))
    } else {
        None
    };
    let last_seg = n - 2;
    let mut chain = Vec::new();
    let mut s = 0usize;
    let mut first = c[0];
    let mut cand: Vec<usize> = Vec::new();
    loop {
        let pt = |v: usize| if v == s { first } else { c[v] };
        // The first point of the current piece equals its last: first and last edges are
        // adjacent.
        let closed = first == c[n - 1];
        let mut split: Option<usize> = None;
        let mut g1 = s;
        while g1 + 2 <= last_seg {
            let (a, b) = (pt(g1), c[g1 + 1]);
            cand.clear();
            match &index {
                Some(ix) => ix.candidates(c, a, b, g1, &mut cand),
                None => cand.extend(g1 + 2..=last_seg),
            }
            for &g2 in cand.iter() {
                if closed && g1 == s && g2 == last_seg {
                    continue;
                }
                if self_edges_intersect(a, b, c[g2], c[g2 + 1]) {
                    split = Some(g1);
                    break;
                }
            }
            if split.is_some() {
                break;
            }
            g1 += 1;
        }
        match split {
            None => {
                let mut piece = Vec::with_capacity(n - s);
                piece.push(first);
                piece.extend_from_slice(&c[s + 1..]);
                chain.push(piece);
                return chain;
            }
            Some(g1) => {
                // a: vertices s..=g1+1, its last point pulled toward the previous one.
                let mut a = Vec::with_capacity(g1 + 2 - s);
                a.push(first);
                a.extend_from_slice(&c[s + 1..=g1 + 1]);
                let m = a.len();
                let (p, q) = (a[m - 2], a[m - 1]);
                a[m - 1] = [
                    q[0] + (p[0] - q[0]) * SPLIT_PULL_BACK,
                    q[1] + (p[1] - q[1]) * SPLIT_PULL_BACK,
                ];
                chain.push(a);
                // b: vertices g1+1.., its first point pulled toward the next one.
                let (p, q) = (c[g1 + 1], c[g1 + 2]);
                first = [
                    p[0] + (q[0] - p[0]) * SPLIT_PULL_BACK,
                    p[1] + (q[1] - p[1]) * SPLIT_PULL_BACK,
                ];
                s = g1 + 1;
            }
        }
    }
}

/// Step 3: split every curve at its self-intersections (`split_self_intersections.m`),
/// in the original's output order: every curve's first piece in place, then the second
/// pieces (in curve order), then the third, ...
pub fn split_self_intersections(curves: &[Polyline]) -> Vec<Polyline> {
    let chains: Vec<Vec<Polyline>> = curves.iter().map(split_self_chain).collect();
    let depth = chains.iter().map(|c| c.len()).max().unwrap_or(0);
    let mut iters: Vec<std::vec::IntoIter<Polyline>> =
        chains.into_iter().map(|c| c.into_iter()).collect();
    let mut out = Vec::new();
    for _ in 0..depth {
        for it in iters.iter_mut() {
            if let Some(p) = it.next() {
                out.push(p);
            }
        }
    }
    out
}

/// Uniform arc-length resampling into `edges` equal edges (`resample_polygon.m`,
/// including its rounding: the position of sample `i` is `(i / edges) * L`).
pub fn resample_edges(c: &[Point], edges: usize) -> Polyline {
    let lens: Vec<f64> = c.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();
    let total: f64 = lens.iter().sum();
    let mut out = Vec::with_capacity(edges + 1);
    out.push(c[0]);
    let mut j = 0usize;
    let mut cum = lens.first().copied().unwrap_or(0.0);
    for i in 1..edges {
        let target = (i as f64 / edges as f64) * total;
        while cum < target && j + 1 < lens.len() {
            j += 1;
            cum += lens[j];
        }
        let how_far = lens[j] - (cum - target);
        let d = sub(c[j + 1], c[j]);
        let l = lens[j];
        if l > 0.0 {
            let u = [d[0] / l, d[1] / l];
            out.push([c[j][0] + u[0] * how_far, c[j][1] + u[1] * how_far]);
        } else {
            out.push(c[j]);
        }
    }
    out.push(*c.last().expect("non-empty"));
    out
}

/// Step 4: resample with `ceil(L / h)` equal edges. An open curve that ends up with at
/// most 2 points is resampled again, from that result, with half the step, until it has
/// more (the original script's rule). A closed loop gets at least 3 edges.
pub fn resample(c: &Polyline, h: f64) -> Result<Polyline> {
    let total: f64 = c.windows(2).map(|w| norm(sub(w[1], w[0]))).sum();
    if is_closed(c) {
        let edges = ((total / h).ceil() as usize).max(3);
        return Ok(resample_edges(c, edges));
    }
    let edges = ((total / h).ceil() as usize).max(1);
    let mut out = resample_edges(c, edges);
    let mut step = h / 2.0;
    let mut rounds = 0;
    while out.len() <= 2 {
        let l = dist(out[0], out[out.len() - 1]);
        if l <= 0.0 || l.is_nan() || rounds > 4000 {
            return Err(Error::stage(
                "preprocess",
                "resampling a degenerate curve did not terminate",
            ));
        }
        let edges = ((l / step).ceil() as usize).max(1);
        out = resample_edges(&out, edges);
        step /= 2.0;
        rounds += 1;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open(points: Vec<Point>) -> Stroke {
        Stroke::open(points)
    }

    fn opts(h: f64) -> PreprocessOptions {
        PreprocessOptions {
            step: Step::Absolute(h),
            insert_intersections: false,
            ..Default::default()
        }
    }

    fn line(a: Point, b: Point, n: usize) -> Polyline {
        (0..=n)
            .map(|k| {
                let t = k as f64 / n as f64;
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            })
            .collect()
    }

    #[test]
    fn validation_errors_and_warnings() {
        let e = preprocess(&[open(vec![[0., 0.], [1., f64::NAN]])], &opts(1.0)).unwrap_err();
        assert!(e.is_input());
        assert_eq!(e.to_string(), "stroke 0: non-finite coordinate at sample 1");
        let e = preprocess(
            &[
                open(line([0., 0.], [5., 0.], 5)),
                open(vec![[0., 0.], [f64::INFINITY, 1.]]),
            ],
            &opts(1.0),
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "stroke 1: non-finite coordinate at sample 1");
        // only degenerate strokes: input error
        let e =
            preprocess(&[open(vec![[1., 1.], [1., 1.]]), open(vec![])], &opts(1.0)).unwrap_err();
        assert!(e.is_input());
        // a degenerate stroke is dropped with a warning, duplicates removed
        let mut pts = line([0., 0.], [10., 0.], 10);
        pts.insert(3, pts[3]);
        let out = preprocess(&[open(vec![[3., 3.]]), open(pts)], &opts(2.0)).unwrap();
        assert_eq!(out.curves.len(), 1);
        assert_eq!(out.curves[0].len(), 6);
        assert!(
            out.warnings.iter().any(|w| w.contains("stroke 0")),
            "{:?}",
            out.warnings
        );
        // bad steps
        assert!(preprocess(&[open(line([0., 0.], [1., 0.], 4))], &opts(0.0))
            .unwrap_err()
            .is_input());
        let o = PreprocessOptions {
            step: Step::BBoxFraction(f64::NAN),
            ..opts(1.0)
        };
        assert!(preprocess(&[open(line([0., 0.], [1., 0.], 4))], &o)
            .unwrap_err()
            .is_input());
    }

    #[test]
    fn bbox_fraction_step() {
        let s = [open(line([0., 0.], [30., 40.], 4))];
        let o = PreprocessOptions {
            step: Step::BBoxFraction(0.1),
            ..opts(1.0)
        };
        let out = preprocess(&s, &o).unwrap();
        assert_eq!(out.step, 5.0);
        assert_eq!(out.curves[0].len(), 11);
    }

    #[test]
    fn merge_with_reversal() {
        // a: (0,0)->(3,0); b: (6,0)->(3,0) (end to end: b reversed); c: (0,5)->(0,0)
        // (c's end at a's start).
        let a = line([0., 0.], [3., 0.], 3);
        let b = line([6., 0.], [3., 0.], 3);
        let c = line([0., 5.], [0., 0.], 5);
        let d = line([10., 10.], [12., 10.], 2);
        let merged = merge_curves(vec![a, b, c, d.clone()], 1e-10);
        assert_eq!(merged.len(), 2);
        // First a+b (a end = b end: b reversed) = (0,0)..(6,0); then with c (start of the
        // merged curve = end of c): both reversed: (6,0)..(0,0) then (0,0)..(0,5).
        let m = &merged[0];
        assert_eq!(m.len(), 4 + 3 + 5);
        assert_eq!(m[0], [6., 0.]);
        assert_eq!(m[6], [0., 0.]);
        assert_eq!(*m.last().unwrap(), [0., 5.]);
        assert_eq!(merged[1], d);
        // start-start: i reversed
        let merged = merge_curves(
            vec![line([3., 0.], [0., 0.], 3), line([3., 0.], [3., 4.], 4)],
            1e-10,
        );
        assert_eq!(merged[0][0], [0., 0.]);
        assert_eq!(*merged[0].last().unwrap(), [3., 4.]);
        assert_eq!(merged[0].len(), 8);
        // within tolerance but not exactly: j's first point is dropped
        let merged = merge_curves(
            vec![vec![[0., 0.], [1., 0.]], vec![[1. + 1e-12, 0.], [2., 0.]]],
            1e-10,
        );
        assert_eq!(merged, vec![vec![[0., 0.], [1., 0.], [2., 0.]]]);
        // not within tolerance
        let merged = merge_curves(
            vec![vec![[0., 0.], [1., 0.]], vec![[1. + 1e-9, 0.], [2., 0.]]],
            1e-10,
        );
        assert_eq!(merged.len(), 2);
    }

    /// Reference implementation of the original merge loop (quadratic restart).
    fn merge_naive(mut curves: Vec<Polyline>, tol: f64) -> Vec<Polyline> {
        'outer: loop {
            for i in 0..curves.len() {
                for j in i + 1..curves.len() {
                    let (a0, a1) = (curves[i][0], *curves[i].last().unwrap());
                    let (b0, b1) = (curves[j][0], *curves[j].last().unwrap());
                    let (d00, d01, d10, d11) =
                        (dist(a0, b0), dist(a0, b1), dist(a1, b0), dist(a1, b1));
                    if d00.min(d01).min(d10).min(d11) < tol {
                        let flip_j = d01 < tol || d11 < tol;
                        let flip_i = d01 < tol || d00 < tol;
                        if flip_i {
                            curves[i].reverse();
                        }
                        let mut cj = curves.remove(j);
                        if flip_j {
                            cj.reverse();
                        }
                        curves[i].extend_from_slice(&cj[1..]);
                        continue 'outer;
                    }
                }
            }
            return curves;
        }
    }

    #[test]
    fn merge_matches_naive_order_on_random_graphs() {
        let mut state = 12345u64;
        let mut rnd = |m: u64| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) % m
        };
        for _ in 0..50 {
            // curves between random grid nodes: many shared end points, loops, branches
            let n = 5 + rnd(25) as usize;
            let curves: Vec<Polyline> = (0..n)
                .map(|_| {
                    let a = [rnd(4) as f64, rnd(4) as f64];
                    let mut b = [rnd(4) as f64, rnd(4) as f64];
                    if a == b {
                        b[0] += 10.0;
                    }
                    vec![a, [(a[0] + b[0]) / 2.0 + 0.1, (a[1] + b[1]) / 2.0], b]
                })
                .collect();
            assert_eq!(
                merge_curves(curves.clone(), 1e-10),
                merge_naive(curves, 1e-10)
            );
        }
    }

    #[test]
    fn sharp_split_and_dropping() {
        // A hairpin: out along x, back along a slightly offset line.
        let mut c = line([0., 0.], [5., 0.], 5);
        c.extend(line([5., 0.], [0., 1.], 5).into_iter().skip(1));
        let (pieces, dropped) = split_sharp_angles(&[c.clone()]);
        assert_eq!(dropped, 0);
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0].len(), 6);
        assert_eq!(pieces[0][0], [0., 0.]);
        // the cut end pulled back by 1e-3 of its edge
        assert!((pieces[0][5][0] - (5.0 - 1e-3)).abs() < 1e-12);
        assert_eq!(pieces[0][5][1], 0.0);
        assert_eq!(pieces[1].len(), 6);
        let e = sub(c[6], c[5]);
        let expect = [5.0 + e[0] * 1e-3, e[1] * 1e-3];
        assert!(dist(pieces[1][0], expect) < 1e-12);
        assert_eq!(*pieces[1].last().unwrap(), [0., 1.]);
        // pieces of at most 2 edges dropped: a zig-zag with a turn every 2 edges
        let z = vec![
            [0., 0.],
            [1., 0.],
            [2., 0.],
            [1.5, 0.1],
            [0.5, 0.1],
            [-0.5, 0.1],
            [0., 0.2],
        ];
        let (pieces, dropped) = split_sharp_angles(&[z]);
        assert_eq!(dropped, 2);
        assert_eq!(pieces.len(), 1);
        assert_eq!(pieces[0].len(), 4);
        // whole curves with at most 2 edges are dropped too (the original's rule)
        let (pieces, dropped) = split_sharp_angles(&[vec![[0., 0.], [1., 0.], [2., 0.]]]);
        assert!(pieces.is_empty());
        assert_eq!(dropped, 1);
        // a right angle is not sharp
        let (pieces, _) =
            split_sharp_angles(&[vec![[0., 0.], [1., 0.], [2., 0.], [2., 1.], [2., 2.]]]);
        assert_eq!(pieces.len(), 1);
    }

    #[test]
    fn self_intersection_split() {
        // A loop: goes right, up, left, and down crossing the first edges.
        let c: Polyline = vec![[0., 0.], [4., 0.], [4., 2.], [2., 2.], [2., -2.], [2., -4.]];
        let out = split_self_intersections(std::slice::from_ref(&c));
        assert_eq!(out.len(), 2);
        // first crossing: edge 0 ((0,0)-(4,0)) with edge 3 ((2,2)-(2,-2)): split after e0
        assert_eq!(out[0].len(), 2);
        assert!(dist(out[0][1], [4.0 - 4e-3, 0.]) < 1e-12);
        assert_eq!(out[1][0], [4., 2e-3]);
        assert_eq!(&out[1][1..], &c[2..]);
        // A closed loop does not split at its closing vertex.
        let sq: Polyline = vec![[0., 0.], [1., 0.], [1., 1.], [0., 1.], [0., 0.]];
        assert_eq!(
            split_self_intersections(std::slice::from_ref(&sq)),
            vec![sq]
        );
        // Order: first pieces of every curve, then the second pieces, ...
        let spiral = |o: f64| -> Polyline {
            vec![
                [o, 0.],
                [o + 4., 0.],
                [o + 4., 2.],
                [o + 2., 2.],
                [o + 2., -2.],
                [o + 3., -2.],
                [o + 3., 3.],
                [o + 2.5, 3.],
                [o + 2.5, -3.],
            ]
        };
        let out = split_self_intersections(&[spiral(0.), vec![[50., 0.], [51., 0.]], spiral(100.)]);
        let starts: Vec<f64> = out.iter().map(|c| c[0][0].round()).collect();
        assert_eq!(out.len(), 2 * 4 + 1, "{out:?}");
        assert_eq!(starts, vec![0., 50., 100., 4., 104., 2., 102., 3., 103.]);
        // no piece self-intersects
        for p in &out {
            assert_eq!(split_self_chain(p).len(), 1);
        }
        // the R-tree path (long curves) agrees with the brute-force path
        let mut state = 7u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64) / ((1u64 << 53) as f64)
        };
        let mut total_pieces = 0;
        for _ in 0..20 {
            let mut p = [0.0, 0.0];
            let mut walk = vec![p];
            for _ in 0..200 {
                p = [p[0] + rnd() * 2.0 - 1.0, p[1] + rnd() * 2.0 - 1.0];
                walk.push(p);
            }
            let fast = split_self_chain_with(&walk, true);
            let slow = split_self_chain_with(&walk, false);
            assert_eq!(fast, slow);
            total_pieces += fast.len();
        }
        assert!(total_pieces > 40);
    }

    #[test]
    fn resample_counts() {
        let c = line([0., 0.], [10., 0.], 7);
        let r = resample(&c, 4.0).unwrap();
        assert_eq!(r.len(), 4); // ceil(10 / 4) = 3 edges
        for w in r.windows(2) {
            assert!((dist(w[0], w[1]) - 10.0 / 3.0).abs() < 1e-12);
        }
        assert_eq!(r[0], c[0]);
        assert_eq!(r[3], c[7]);
        // exactly divisible
        assert_eq!(resample(&c, 2.5).unwrap().len(), 5);
        // shorter than the step: halve until more than 2 points (on the chord)
        let arc: Polyline = vec![[0., 0.], [1., 1.], [2., 0.]];
        let r = resample(&arc, 4.0).unwrap();
        assert_eq!(r.len(), 3);
        assert_eq!(r[1], [1., 0.]);
        let tiny = line([0., 0.], [0.3, 0.], 3);
        let r = resample(&tiny, 4.0).unwrap();
        assert_eq!(r.len(), 3);
        // a closed loop shorter than the step keeps 3 edges and stays closed
        let tri: Polyline = vec![[0., 0.], [1., 0.], [0., 1.], [0., 0.]];
        let r = resample(&tri, 100.0).unwrap();
        assert_eq!(r.len(), 4);
        assert_eq!(r[0], r[3]);
        let r = resample(&tri, 0.1).unwrap();
        assert_eq!(r.len(), 36); // ceil(3.414 / 0.1) = 35 edges
    }

    #[test]
    fn closed_strokes_stay_closed() {
        let sq = Stroke {
            points: vec![[0., 0.], [10., 0.], [10., 10.], [0., 10.]],
            closed: true,
            cluster: -1,
        };
        let out = preprocess(&[sq], &opts(1.0)).unwrap();
        assert_eq!(out.curves.len(), 1);
        let c = &out.curves[0];
        assert_eq!(c.len(), 41);
        assert_eq!(c[0], c[40]);
    }

    #[test]
    fn preprocess_inserts_intersections() {
        let s = [
            open(line([0., 0.], [10., 10.], 10)),
            open(line([0., 10.], [10., 0.], 10)),
        ];
        let o = PreprocessOptions {
            insert_intersections: true,
            ..opts(1.0)
        };
        let out = preprocess(&s, &o).unwrap();
        // ceil(14.14) = 15 edges: 16 samples, plus the crossing
        assert_eq!(out.curves[0].len(), 17);
        assert!(
            out.curves[0].contains(&[5., 5.])
                || out.curves[0].iter().any(|p| out.curves[1].contains(p))
        );
        let shared: Vec<_> = out.curves[0]
            .iter()
            .filter(|p| out.curves[1].contains(p))
            .collect();
        assert_eq!(shared.len(), 1);
    }
}
