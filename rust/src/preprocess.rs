//! Preprocessing of raw strokes into the curves the algorithm runs on: the pipeline of
//! the paper's MATLAB code (`contour_cpp.m` / `exportToCpp.m`), made safe for arbitrary
//! input by default, then the insertion of stroke-stroke intersections that the original
//! C++ code does itself.
//!
//! 0. Validation: non-finite coordinates are an input error; consecutive duplicate
//!    points are removed; strokes with fewer than 2 distinct points are dropped (with a
//!    warning). A closed stroke becomes a polyline repeating its first point (unless
//!    [`PreprocessOptions::respect_closed`] is off: then every stroke is open).
//! 1. Merge curves whose end points coincide (`mergeCurvesSharingEndpoints.m`): while
//!    some pair `i < j` (first in lexicographic order) has end points closer than
//!    `merge_tol`, `i` is reversed if its *start* is the shared point, `j` is reversed if
//!    its *end* is, and `j` minus its first point is appended to `i`. With
//!    `respect_closed`, closed loops (first point == last point) take no part in it.
//! 2. Optionally ([`PreprocessOptions::densify`]), the edges longer than `h / 4` of the
//!    curves that have sharp vertices are cut into equal parts (`h` the absolute
//!    resampling step), so that pieces between sharp turns have enough edges.
//! 3. Split at sharp vertices (`splitSharpAngles.m`): vertices where
//!    `dot(prev edge, next edge) < 0` cut the curve (with `respect_closed`, the closing
//!    vertex of a loop too: a loop with sharp vertices becomes open pieces); each cut end
//!    is pulled back by `1e-3` of its edge; short pieces are dropped by the rule of
//!    [`MinPiece`] (the original: every piece with at most 2 edges, whole strokes
//!    included; the default: only pieces made by a cut and shorter than `h / 2`).
//! 4. Split at self-intersections (`split_self_intersections.m`): the first pair of
//!    non-adjacent edges `(e1, e2)` (lexicographic) that intersect and are not parallel
//!    splits the curve after `e1`; both new ends are pulled back by `1e-3` of their edge;
//!    the first part is final and the rest is appended to the list and examined again.
//! 5. Uniform arc-length resampling (`resample_polygon.m`): `ceil(L / h)` equal edges;
//!    while the result has at most 2 points, resample *that result* with half the step
//!    (exactly as the original script does). A closed loop gets at least 3 edges. By
//!    default ([`PreprocessOptions::corner_angle_deg`]) the vertices where the curve turns
//!    by more than 25 degrees (over `h / 4` on each side) are kept as samples (at least
//!    `h / 2` apart along the curve) and each piece between them gets `ceil(len / h)`
//!    equal edges: uniform resampling would cut those corners with a chord (the original:
//!    off).
//! 6. Optionally, [`crate::intersect::insert_intersections`].
//!
//! [`PreprocessOptions::original`] reproduces the original script's output exactly (it
//! ignores `openCurve`, does not densify and drops every piece with at most 2 edges; see
//! `rust/tests/preprocess_reference.rs`). [`PreprocessOptions::default`] is the paper's
//! pipeline without its losses: no drawn stroke disappears (a 2-point SVG `<line>`, a
//! 3-point stroke, a zig-zag whose every vertex is a sharp turn all survive), closed
//! strokes stay closed.

use std::borrow::Cow;

use crate::geom::{
    bbox_diagonal, cross, dist, dot, lerp, norm, orient_sign, point_segment_dist2, sub, Point,
    Polyline, Stroke,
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

/// Which pieces of the sharp-angle split (step 3) are dropped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MinPiece {
    /// The original rule (`splitSharpAngles.m`, with 2): every piece with at most this
    /// many edges is dropped, *including whole curves without any sharp vertex* (so a
    /// stroke of fewer than 4 points vanishes). Edges are counted on the curve as it is
    /// split (after densification, when on).
    Edges(usize),
    /// Only pieces created by a cut (with at least one cut end) whose arc length is below
    /// this fraction of the absolute resampling step `h` are dropped: the tiny hooks at
    /// sharp turns. A curve without sharp vertex is never dropped, and when every piece of
    /// a curve would be dropped, they are all kept. The default is `Length(0.5)`: pieces
    /// shorter than `h / 2`.
    Length(f64),
}

impl Default for MinPiece {
    fn default() -> Self {
        MinPiece::Length(0.5)
    }
}

/// Options of [`preprocess`]. The defaults are the paper's pipeline (0.5% bounding-box
/// step, merge at 1e-10, both splits, intersection insertion), with no stroke dropped;
/// [`PreprocessOptions::original`] is the original script's exact behaviour.
#[derive(Debug, Clone, PartialEq)]
pub struct PreprocessOptions {
    pub step: Step,
    /// Strokes whose endpoints are closer than this are merged (1e-10, sketch units).
    pub merge_tol: f64,
    /// Split where `dot(prev edge, next edge) < 0` (turns sharper than 90 degrees).
    pub split_sharp_angles: bool,
    /// Split strokes at their self-intersections.
    pub split_self_intersections: bool,
    /// Insert every stroke-stroke intersection point as a sample of both strokes.
    pub insert_intersections: bool,
    /// Closed strokes ([`Stroke::closed`]) stay closed: the first point is repeated at the
    /// end, closed loops (first point == last point) are not merged with other curves, and
    /// the sharp-angle test includes a loop's closing vertex. `false`: every stroke is
    /// taken as open, as the original script does (it ignores `openCurve`). Default `true`.
    pub respect_closed: bool,
    /// In the sharp-angle split, cut every edge longer than `h / 4` (`h` the absolute
    /// resampling step) of a curve that has a sharp vertex into equal parts, before
    /// cutting it there: the pieces between sharp turns have enough edges and their cut
    /// ends are pulled back by little (`1e-3` of an edge of at most `h / 4`, not of a long
    /// input edge). Curves without sharp vertex are left as given; resampling is by arc
    /// length, so the geometry is otherwise the same. Default `true`; the original:
    /// `false`.
    pub densify: bool,
    /// Which pieces of the sharp-angle split are dropped. Default `Length(0.5)` (pieces
    /// made by a cut and shorter than `h / 2`); the original: `Edges(2)`.
    pub min_piece: MinPiece,
    /// Drop strokes that repeat an earlier stroke exactly (the same samples, in the same
    /// or the reverse order, and the same `closed` flag), with a warning. A copy draws
    /// nothing new, but it makes the stroke overlap itself collinearly everywhere, and
    /// resampled from the other end the two copies cross at rounding level all along
    /// (frame-dependent results). Default `true`; the original: `false`.
    pub drop_duplicates: bool,
    /// Merge curves at junctions too (points where three or more curve end points meet):
    /// the original merges the first pair found there. Default `false`: curves that meet
    /// at a junction stay separate and share the point.
    pub merge_at_junctions: bool,
    /// Corner-preserving resampling (step 5): the vertices where the curve turns by more
    /// than this angle (degrees; the turn measured over [`CORNER_WINDOW`]` * h` on each
    /// side, so that a corner rounded over a few short input edges counts) are kept as
    /// samples, and each piece between kept points is resampled with `ceil(len / h)`
    /// equal edges. A corner is kept only when it is at least `h / 2` away, along the
    /// curve, from every point already kept (the curve's ends and the corners with a
    /// larger turn, taken first), so no edge gets shorter than `h / 2` (in arc length)
    /// and none longer than `h`. `None`: plain uniform resampling (the original's).
    /// Default `Some(`[`DEFAULT_CORNER_ANGLE_DEG`]`)`; the original: `None`.
    pub corner_angle_deg: Option<f64>,
}

impl Default for PreprocessOptions {
    fn default() -> Self {
        PreprocessOptions {
            step: Step::default(),
            merge_tol: 1e-10,
            split_sharp_angles: true,
            split_self_intersections: true,
            insert_intersections: true,
            respect_closed: true,
            densify: true,
            min_piece: MinPiece::default(),
            drop_duplicates: true,
            merge_at_junctions: false,
            corner_angle_deg: Some(DEFAULT_CORNER_ANGLE_DEG),
        }
    }
}

impl PreprocessOptions {
    /// The original MATLAB script's preprocessing (`contour_cpp.m`), which
    /// `rust/tests/preprocess_reference.rs` reproduces to 1e-9: absolute step `step` (the
    /// original uses 4), every stroke taken as open whatever its `closed` flag, no
    /// densification, every piece with at most 2 edges dropped after the sharp-angle split
    /// (whole strokes of fewer than 4 points included).
    ///
    /// Intersection insertion stays on (the original C++ code does it after computing
    /// alpha, as [`crate::pipeline::alpha_contours`] does); turn it off to get the script's
    /// own output (`X_curves.m`).
    pub fn original(step: f64) -> Self {
        PreprocessOptions {
            step: Step::Absolute(step),
            merge_tol: 1e-10,
            split_sharp_angles: true,
            split_self_intersections: true,
            insert_intersections: true,
            respect_closed: false,
            densify: false,
            min_piece: MinPiece::Edges(2),
            drop_duplicates: false,
            merge_at_junctions: true,
            corner_angle_deg: None,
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
    /// The curves just before resampling (after the merges and splits): the input
    /// geometry the resampled `curves` approximate. Filled by [`preprocess_keeping_input`]
    /// only (empty otherwise).
    pub input: Vec<Polyline>,
    /// How far the resampled curves deviate from the input geometry: the largest distance
    /// from a vertex of a curve before resampling to the resampled edge whose span holds
    /// it. It bounds the distance both ways: every point of the input geometry is within
    /// it of the resampled curves and every point of these within it of the input (each
    /// edge's span of input crosses every line perpendicular to the edge), so distances
    /// to the two differ by at most this.
    pub input_deviation: f64,
    /// Every edge of the resampled curves (before intersection insertion) with its span
    /// of input, for local bounds. Filled by [`preprocess_keeping_input`] only.
    pub edge_spans: Vec<EdgeSpan>,
}

/// One edge of the resampled curves and the input it replaces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeSpan {
    /// The edge.
    pub edge: [Point; 2],
    /// The largest distance from an input vertex between the edge's ends to the edge: a
    /// bound both ways on the distance between the edge and its span of input.
    pub deviation: f64,
    /// The curve of [`Preprocessed::input`] it was resampled from; its vertices
    /// `lo..=hi` (their edges) hold the edge's span.
    pub input: usize,
    pub lo: usize,
    pub hi: usize,
}

/// Fraction of the cut edge by which the ends of split pieces are pulled back.
pub const SPLIT_PULL_BACK: f64 = 1e-3;

/// Two edges are "parallel" for the self-intersection split when
/// `|cross(e1, e2)| < PARALLEL_SIN * |e1| |e2|`. The original uses `|cross| < 1e-7` in
/// absolute terms on its ~2-unit input edges; this is the same threshold made
/// scale-invariant.
pub const PARALLEL_SIN: f64 = 2.5e-8;

/// Default [`PreprocessOptions::corner_angle_deg`] (degrees).
pub const DEFAULT_CORNER_ANGLE_DEG: f64 = 25.0;

/// A corner closer than this fraction of the step (along the curve) to a point already
/// kept is not kept (see [`PreprocessOptions::corner_angle_deg`]).
pub const CORNER_MIN_GAP: f64 = 0.5;

/// The turn at a vertex is measured between the curve's directions over this fraction of
/// the step before and after it (see [`PreprocessOptions::corner_angle_deg`]).
pub const CORNER_WINDOW: f64 = 0.25;

/// With [`PreprocessOptions::densify`], edges are cut so that none is longer than this
/// fraction of the absolute step.
pub const DENSIFY_FRACTION: f64 = 0.25;

/// Validate, merge, split and resample `strokes`.
pub fn preprocess(strokes: &[Stroke], opts: &PreprocessOptions) -> Result<Preprocessed> {
    preprocess_impl(strokes, opts, false)
}

/// [`preprocess`], also returning the curves before resampling ([`Preprocessed::input`]).
pub fn preprocess_keeping_input(
    strokes: &[Stroke],
    opts: &PreprocessOptions,
) -> Result<Preprocessed> {
    preprocess_impl(strokes, opts, true)
}

fn preprocess_impl(
    strokes: &[Stroke],
    opts: &PreprocessOptions,
    keep_input: bool,
) -> Result<Preprocessed> {
    let mut warnings = Vec::new();
    let mut index = Vec::new();
    let mut curves = validate_with(strokes, opts.respect_closed, &mut warnings, &mut index)?;
    if opts.drop_duplicates {
        drop_duplicate_curves(&mut curves, &index, &mut warnings);
    }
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
    if !(step.is_finite() && step > 0.0) {
        return Err(Error::input(format!(
            "the resampling step must be a positive number, got {step} (a sketch of coincident points?)"
        )));
    }
    if opts.merge_tol.is_nan() {
        return Err(Error::input(format!(
            "merge_tol must be a number, got {}",
            opts.merge_tol
        )));
    }
    if let MinPiece::Length(f) = opts.min_piece {
        if !(f.is_finite() && f >= 0.0) {
            return Err(Error::input(format!(
                "min_piece length must be a non-negative number (a fraction of the step), got {f}"
            )));
        }
    }
    if let Some(a) = opts.corner_angle_deg {
        if !(a.is_finite() && (0.0..180.0).contains(&a)) {
            return Err(Error::input(format!(
                "corner_angle must be a number of degrees in [0, 180), got {a}"
            )));
        }
    }
    let curves = merge_curves_with(
        curves,
        opts.merge_tol,
        opts.respect_closed,
        opts.merge_at_junctions,
    );
    check_sample_budget(&curves, step)?;
    let before = curves.len();
    let split = split_and_resample_par(&curves, opts, step, keep_input);
    drop(curves);
    if split.dropped > 0 {
        let rule = match opts.min_piece {
            MinPiece::Edges(k) => format!("with at most {k} edges"),
            MinPiece::Length(f) => {
                format!(
                    "shorter than {f} x step = {:.6} (tiny hooks at sharp turns)",
                    f * step
                )
            }
        };
        warnings.push(format!(
            "sharp-angle split: {} piece(s) {rule} dropped ({before} curves in, {} out)",
            split.dropped, split.pieces
        ));
    }
    let input = split.input;
    let resampled: Vec<Resampled> = interleave(split.chains)
        .into_iter()
        .collect::<Result<_>>()?;
    let input_deviation = resampled
        .iter()
        .flat_map(|r| r.spans.iter().map(|s| s.deviation))
        .fold(0.0f64, f64::max);
    let mut edge_spans = Vec::new();
    if keep_input {
        for r in &resampled {
            edge_spans.extend(r.curve.windows(2).zip(&r.spans).map(|(w, s)| EdgeSpan {
                edge: [w[0], w[1]],
                deviation: s.deviation,
                input: r.input,
                lo: s.lo,
                hi: s.hi,
            }));
        }
    }
    let mut curves: Vec<Polyline> = resampled.into_iter().map(|r| r.curve).collect();
    if opts.drop_duplicates {
        // A stroke retracing itself exactly (back and forth along one line) is cut at
        // every turn into pieces that repeat each other sample for sample: keep one of
        // each, or the intersection insertion puts every piece's samples into every other.
        let before = curves.len();
        drop_duplicate_curves(&mut curves, &[], &mut Vec::new());
        if curves.len() < before {
            warnings.push(format!(
                "{} piece(s) dropped after the sharp-angle split: exact repeats of other \
                 pieces (a stroke retracing itself)",
                before - curves.len()
            ));
        }
    }
    if curves.is_empty() {
        return Err(Error::input(
            "no curve left after preprocessing (every stroke had at most 2 edges between sharp turns)",
        ));
    }
    let curves = if opts.insert_intersections {
        insert_intersections_bounded(&curves)?
    } else {
        curves
    };
    Ok(Preprocessed {
        curves,
        step,
        warnings,
        input,
        input_deviation,
        edge_spans,
    })
}

/// Most samples the preprocessing may produce (all curves together). Resampling makes
/// about `total length / step` samples (plus the kept corners), and every later stage
/// needs memory and time in proportion (about [`BYTES_PER_SAMPLE`] through the whole
/// pipeline, 1.5 GB at the cap): a step far below the sketch's size (`--step 1e-9` on a
/// square of side 40 asks for 1.6e11 samples, 5 TB) is refused before anything is
/// allocated, as an input error naming the step and the count, instead of the process
/// aborting when an allocation fails. The corpus sketches have at most 2e4 samples at the
/// default step.
pub const MAX_SAMPLES: usize = 2_000_000;

/// Peak memory per preprocessed sample through the whole pipeline, bytes (measured: a
/// square resampled to 1.6e5 samples peaks 120 MB above the interpreter's own 80 MB,
/// 750 bytes per sample; rounded up).
pub const BYTES_PER_SAMPLE: f64 = 1024.0;

/// [`MAX_SAMPLES`], and the memory the samples need against the memory available (the
/// address-space limit, `ulimit -v`, and the system's available memory; Linux), checked
/// against the resampling of `curves` at `step`: an upper bound on the sample count
/// (`ceil(length / step) + 1` per curve, plus every input vertex, which the corner rule
/// may keep).
fn check_sample_budget(curves: &[Polyline], step: f64) -> Result<()> {
    let mut estimate = 0.0f64;
    let mut length = 0.0f64;
    for c in curves {
        let l: f64 = c.windows(2).map(|w| dist(w[0], w[1])).sum();
        length += l;
        estimate += (l / step).ceil() + 1.0 + c.len() as f64;
    }
    let advice = || {
        let min_step = length / (MAX_SAMPLES as f64 / 2.0);
        format!("use a step of at least {min_step:.3e}")
    };
    if estimate.is_nan() || estimate > MAX_SAMPLES as f64 {
        return Err(Error::input(format!(
            "the resampling step {step:e} is too small for this sketch: its strokes are \
             {length:.6e} units long, about {estimate:.3e} samples, more than the limit of \
             {MAX_SAMPLES} ({})",
            advice()
        )));
    }
    let need = estimate * BYTES_PER_SAMPLE;
    if let Some(free) = crate::memory::available_bytes() {
        if need > free as f64 {
            return Err(Error::input(format!(
                "not enough memory for the resampling step {step:e}: about {estimate:.3e} \
                 samples need about {} MB, {} MB are available (address-space limit or free \
                 memory); use a larger step",
                (need / 1e6).ceil(),
                free / 1_000_000
            )));
        }
    }
    Ok(())
}

/// [`crate::intersect::insert_intersections`] within [`MAX_SAMPLES`]: each crossing adds
/// a sample to both curves, so at most `(MAX_SAMPLES - samples) / 2` crossings; more (a
/// drawing of thousands of long strokes crossing each other: their crossings grow as the
/// square of their number) is an input error naming the cause, found before the memory
/// for them is taken.
pub fn insert_intersections_bounded(curves: &[Polyline]) -> Result<Vec<Polyline>> {
    let samples: usize = curves.iter().map(|c| c.len()).sum();
    let max = MAX_SAMPLES.saturating_sub(samples) / 2;
    crate::intersect::insert_intersections_within(curves, max).map_err(|_| {
        Error::input(format!(
            "the {} strokes cross each other more than {max} times ({samples} samples \
             before the crossings; each crossing is a sample of two strokes, at most \
             {MAX_SAMPLES} in all): too many long strokes crossing each other",
            curves.len(),
        ))
    })
}

/// Step 0: finite coordinates, no consecutive duplicates, at least 2 distinct points.
/// Closed strokes repeat their first point at the end.
pub fn validate(strokes: &[Stroke], warnings: &mut Vec<String>) -> Result<Vec<Polyline>> {
    validate_with(strokes, true, warnings, &mut Vec::new())
}

/// [`validate`]; with `respect_closed == false` every stroke is taken as open.
fn validate_with(
    strokes: &[Stroke],
    respect_closed: bool,
    warnings: &mut Vec<String>,
    index: &mut Vec<usize>,
) -> Result<Vec<Polyline>> {
    index.clear();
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
        let closed = s.closed && respect_closed;
        let n0 = s.points.len();
        // Copy without consecutive duplicates (as `Vec::dedup`), room for the closing point.
        let mut pts: Polyline = Vec::with_capacity(n0 + 1);
        for &p in &s.points {
            if pts.last() != Some(&p) {
                pts.push(p);
            }
        }
        if closed {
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
        if closed {
            if pts.len() >= 3 {
                pts.push(pts[0]);
            } else {
                warnings.push(format!(
                    "stroke {i}: closed stroke with 2 distinct points, kept open"
                ));
            }
        }
        out.push(pts);
        index.push(i);
    }
    if out.is_empty() {
        return Err(Error::input("no stroke with at least 2 distinct points"));
    }
    Ok(out)
}

/// The bit patterns of `c`'s points (see [`crate::spatial::point_key`]), in the order
/// (forward or reverse) whose sequence is lexicographically smaller.
fn canonical_bits(c: &[Point]) -> impl Iterator<Item = (u64, u64)> + Clone + '_ {
    use crate::spatial::point_key;
    let forward = c
        .iter()
        .map(|&p| point_key(p))
        .lt(c.iter().rev().map(|&p| point_key(p)));
    let n = c.len();
    (0..n).map(move |k| point_key(c[if forward { k } else { n - 1 - k }]))
}

/// Remove the curves that repeat an earlier one exactly (same points in the same or the
/// reverse order; a closed curve repeats its first point, so the flag is part of the
/// sequence). One warning with the count and the first duplicate, named by its input
/// stroke index `index[i]` (`index` empty: by its position in `curves`).
pub fn drop_duplicate_curves(
    curves: &mut Vec<Polyline>,
    index: &[usize],
    warnings: &mut Vec<String>,
) {
    use std::hash::Hasher;
    if curves.len() < 2 {
        return;
    }
    // Canonical form: the bit patterns of the sequence, or of its reverse when that is
    // smaller; `0.0` and `-0.0` are the same point. Curves are bucketed by a hash of the
    // canonical form (no copy of it) and compared exactly within a bucket.
    let fingerprint = |c: &Polyline| {
        let mut h = crate::spatial::KeyHasher::default();
        h.write_usize(c.len());
        for (x, y) in canonical_bits(c) {
            h.write_u64(x);
            h.write_u64(y);
        }
        h.finish()
    };
    let mut seen: crate::spatial::KeyMap<u64, Vec<usize>> =
        crate::spatial::KeyMap::with_capacity_and_hasher(curves.len(), Default::default());
    let mut keep = vec![true; curves.len()];
    let mut first_dup: Option<(usize, usize)> = None;
    for (i, c) in curves.iter().enumerate() {
        let bucket = seen.entry(fingerprint(c)).or_default();
        let same = |&&j: &&usize| {
            let o: &Polyline = &curves[j];
            o.len() == c.len() && canonical_bits(o).eq(canonical_bits(c))
        };
        if let Some(&j) = bucket.iter().find(same) {
            keep[i] = false;
            first_dup.get_or_insert((i, j));
        } else {
            bucket.push(i);
        }
    }
    let dropped = keep.iter().filter(|k| !**k).count();
    if let Some((i, j)) = first_dup {
        let name = |k: usize| index.get(k).copied().unwrap_or(k);
        warnings.push(format!(
            "{dropped} duplicate stroke(s) dropped (exact copies of other strokes; first: \
             stroke {} repeats stroke {})",
            name(i),
            name(j)
        ));
        let mut k = 0;
        curves.retain(|_| {
            k += 1;
            keep[k - 1]
        });
    }
}

fn is_closed(c: &[Point]) -> bool {
    c.len() >= 4 && c.first() == c.last()
}

/// Grid hash of curve end points for the merge step.
struct EndpointGrid {
    cell: f64,
    map: crate::spatial::KeyMap<(i64, i64), Vec<usize>>,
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
    merge_curves_with(curves, tol, false, true)
}

/// [`merge_curves`]; with `skip_loops`, closed loops (first point == last point, at least
/// 4 points) take no part in it: the first pair `i < j` of curves that are not loops.
/// Without `at_junctions`, no two curves are merged at a junction: a point where three or
/// more end points meet (within `tol`), such as the centre of strokes drawn as spokes.
/// There is no continuation to choose there, and merging an arbitrary pair (the
/// original's rule) makes a sharp V that the sharp-angle split then cuts, leaving cut ends
/// pulled back around the junction and a fan of gap segments between them.
fn merge_curves_with(
    curves: Vec<Polyline>,
    tol: f64,
    skip_loops: bool,
    at_junctions: bool,
) -> Vec<Polyline> {
    if tol <= 0.0 || tol.is_nan() || curves.len() < 2 {
        return curves;
    }
    let n = curves.len();
    let mut curves: Vec<Option<Polyline>> = curves.into_iter().map(Some).collect();
    let mut grid = EndpointGrid {
        cell: tol,
        map: Default::default(),
    };
    for (i, c) in curves.iter().enumerate() {
        let c = c.as_ref().expect("alive");
        grid.insert(c[0], i);
        grid.insert(*c.last().expect("non-empty"), i);
    }
    let ends = |c: &Polyline| (c[0], *c.last().expect("non-empty"));
    // junction[i]: curve i's start / end lies at a junction. Merges only consume end
    // points (never at a junction), so the flags travel with the end points.
    let mut junction = vec![[false; 2]; n];
    if !at_junctions {
        let mut near = Vec::new();
        for (i, c) in curves.iter().enumerate() {
            let (c0, c1) = ends(c.as_ref().expect("alive"));
            for (e, p) in [c0, c1].into_iter().enumerate() {
                near.clear();
                grid.near(p, &mut near);
                near.sort_unstable();
                near.dedup();
                let count: usize = near
                    .iter()
                    .map(|&k| {
                        let (k0, k1) = ends(curves[k].as_ref().expect("alive"));
                        usize::from(dist(k0, p) < tol) + usize::from(dist(k1, p) < tol)
                    })
                    .sum();
                junction[i][e] = count >= 3;
            }
        }
    }
    let junction = std::cell::RefCell::new(junction);
    let eligible = |c: &Polyline| !(skip_loops && is_closed(c));
    // Joints (end x of i, end y of j) that may be merged: close, and not at a junction.
    let joints = |i: usize, ci: &Polyline, j: usize, cj: &Polyline| {
        let (a0, a1) = ends(ci);
        let (b0, b1) = ends(cj);
        let jn = junction.borrow();
        let ok = |x: usize, y: usize| !(jn[i][x] || jn[j][y]);
        [
            dist(a0, b0) < tol && ok(0, 0),
            dist(a0, b1) < tol && ok(0, 1),
            dist(a1, b0) < tol && ok(1, 0),
            dist(a1, b1) < tol && ok(1, 1),
        ]
    };
    let matches =
        |i: usize, ci: &Polyline, j: usize, cj: &Polyline| joints(i, ci, j, cj).iter().any(|&b| b);
    let mut cand = Vec::new();
    // Smallest alive j satisfying `pred(j)` among the curves with an end point near an
    // end point of curve i.
    let mut find = |curves: &Vec<Option<Polyline>>,
                    grid: &EndpointGrid,
                    i: usize,
                    greater: bool|
     -> Option<usize> {
        let ci = curves[i].as_ref()?;
        if !eligible(ci) {
            return None;
        }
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
                if eligible(cj) && matches(i, ci, j, cj) {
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
            let [d00, _, d10, d11] = joints(i, &ci, j, &cj);
            grid.remove(a0, i);
            grid.remove(a1, i);
            grid.remove(b0, j);
            grid.remove(b1, j);
            // One joint, in this order of preference: end of i to start of j, end of i
            // to end of j, start of i to start of j, start of i to end of j. When two
            // hold (the merge closes a cycle) the other one becomes the loop's seam.
            let (flip_i, flip_j) = if d10 {
                (false, false)
            } else if d11 {
                (false, true)
            } else if d00 {
                (true, false)
            } else {
                (true, true)
            };
            if flip_i {
                ci.reverse();
            }
            if flip_j {
                cj.reverse();
            }
            {
                let mut jn = junction.borrow_mut();
                let (fi, fj) = (jn[i], jn[j]);
                let start = if flip_i { fi[1] } else { fi[0] };
                let end = if flip_j { fj[0] } else { fj[1] };
                jn[i] = [start, end];
            }
            ci.extend_from_slice(&cj[1..]);
            if ci.len() >= 4 && dist(ci[0], *ci.last().expect("non-empty")) < tol {
                // The merge closed a cycle: make it an exact loop.
                let n = ci.len();
                ci[n - 1] = ci[0];
            }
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

/// `c` with every edge longer than `max_edge` cut into `ceil(len / max_edge)` equal
/// parts (borrowed when no edge is that long).
pub fn densify(c: &[Point], max_edge: f64) -> Cow<'_, [Point]> {
    let mut map = Vec::new();
    densify_mapped(c, max_edge, &mut map)
}

/// [`densify`], with `map[i]` set to the index of `c[i]` in the result (left empty when
/// the result is `c` itself).
fn densify_mapped<'a>(c: &'a [Point], max_edge: f64, map: &mut Vec<usize>) -> Cow<'a, [Point]> {
    map.clear();
    let max2 = max_edge * max_edge;
    if max_edge.is_nan()
        || max_edge <= 0.0
        || c.windows(2).all(|w| crate::geom::dist2(w[0], w[1]) <= max2)
    {
        return Cow::Borrowed(c);
    }
    let mut out = Vec::with_capacity(c.len() + c.len() / 2);
    for (i, &p) in c.iter().enumerate() {
        if i > 0 {
            let a = c[i - 1];
            if crate::geom::dist2(a, p) > max2 {
                let m = (dist(a, p) / max_edge).ceil().max(2.0);
                let parts = if m < 1e7 { m as usize } else { 10_000_000 };
                for k in 1..parts {
                    out.push(lerp(a, p, k as f64 / parts as f64));
                }
            }
        }
        map.push(out.len());
        out.push(p);
    }
    Cow::Owned(out)
}

/// Step 3 as the original (`splitSharpAngles.m`): split at interior vertices where
/// `dot(prev edge, next edge) < 0`, drop the pieces with at most 2 edges (whole curves
/// included), pull cut ends back by [`SPLIT_PULL_BACK`] of their edge. Returns the pieces
/// and the number dropped.
pub fn split_sharp_angles(curves: &[Polyline]) -> (Vec<Polyline>, usize) {
    split_sharp_angles_with(curves, &PreprocessOptions::original(1.0), 1.0)
}

/// `dot(prev edge, next edge) < 0` at a vertex between edges `p -> v` and `v -> q`.
#[inline]
fn is_sharp(p: Point, v: Point, q: Point) -> bool {
    dot(sub(v, p), sub(q, v)) < 0.0
}

/// Step 3 with the rules of `opts` (`respect_closed`, `densify`, `min_piece`) and the
/// absolute step `step`. Returns the pieces and the number dropped.
pub fn split_sharp_angles_with(
    curves: &[Polyline],
    opts: &PreprocessOptions,
    step: f64,
) -> (Vec<Polyline>, usize) {
    let mut out = Vec::with_capacity(curves.len());
    let mut dropped = 0;
    let mut scratch = SharpScratch::default();
    for c in curves {
        dropped += split_sharp_curve(c, opts, step, &mut scratch, &mut out);
    }
    (out, dropped)
}

/// Buffers reused from curve to curve by [`split_sharp_curve`].
#[derive(Default)]
struct SharpScratch {
    sharp: Vec<usize>,
    idx: Vec<usize>,
    map: Vec<usize>,
}

/// [`split_sharp_angles_with`] on one curve: its pieces appended to `out`, the number
/// dropped returned.
fn split_sharp_curve(
    c: &[Point],
    opts: &PreprocessOptions,
    step: f64,
    scratch: &mut SharpScratch,
    out: &mut Vec<Polyline>,
) -> usize {
    let n = c.len();
    if n < 2 {
        return 0;
    }
    let max_edge = if opts.densify {
        DENSIFY_FRACTION * step
    } else {
        0.0
    };
    let SharpScratch { sharp, idx, map } = scratch;
    // Sharp vertices, on the curve as given (densification only adds straight vertices).
    sharp.clear();
    let cyclic = opts.respect_closed && is_closed(c);
    let rotated: Option<Polyline>;
    let (base, cut_ends): (&[Point], bool) = if cyclic {
        // Loop vertices 0..m (vertex m == vertex 0).
        let m = n - 1;
        for i in 0..m {
            let prev = if i == 0 { c[m - 1] } else { c[i - 1] };
            if is_sharp(prev, c[i], c[i + 1]) {
                sharp.push(i);
            }
        }
        if sharp.is_empty() {
            (c, false)
        } else {
            // Start the loop at its first sharp vertex: an open polyline from that vertex
            // around back to it, both ends cut.
            let s0 = sharp[0];
            let mut r = Vec::with_capacity(n);
            r.extend_from_slice(&c[s0..m]);
            r.extend_from_slice(&c[..=s0]);
            for v in sharp.iter_mut() {
                *v -= s0;
            }
            sharp.remove(0);
            rotated = Some(r);
            (rotated.as_deref().expect("just set"), true)
        }
    } else {
        for i in 1..n - 1 {
            if is_sharp(c[i - 1], c[i], c[i + 1]) {
                sharp.push(i);
            }
        }
        (c, false)
    };
    // Only curves that are cut are densified: the others are resampled as given.
    let poly = if sharp.is_empty() && !cut_ends {
        map.clear();
        Cow::Borrowed(base)
    } else {
        densify_mapped(base, max_edge, map)
    };
    idx.clear();
    idx.push(0);
    if map.is_empty() {
        idx.extend_from_slice(sharp);
    } else {
        idx.extend(sharp.iter().map(|&v| map[v]));
    }
    idx.push(poly.len() - 1);
    emit_pieces(&poly, idx, cut_ends, opts.min_piece, step, out)
}

/// A resampled part and the span of input of each of its edges.
struct Resampled {
    curve: Polyline,
    spans: Vec<Span>,
    /// Index of the part in [`Split::input`] (when kept).
    input: usize,
}

/// Self-intersection chains of resampled pieces, with the sharp-split counts.
struct Split {
    /// Per piece of the sharp-angle split, in order: its self-intersection chain, each
    /// part resampled, with the deviation of each edge.
    chains: Vec<Vec<Result<Resampled>>>,
    /// Pieces after the sharp-angle split.
    pieces: usize,
    /// Pieces dropped by the sharp-angle split.
    dropped: usize,
    /// The parts before resampling (when kept).
    input: Vec<Polyline>,
}

/// Steps 2 to 5 on (merged) curves, curve by curve: densification and sharp-angle split,
/// then each piece's self-intersection chain, each part resampled.
fn split_and_resample(
    curves: &[Polyline],
    opts: &PreprocessOptions,
    step: f64,
    keep_input: bool,
) -> Split {
    let mut scratch = SharpScratch::default();
    let mut pieces: Vec<Polyline> = Vec::new();
    let mut out = Split {
        chains: Vec::with_capacity(curves.len()),
        pieces: 0,
        dropped: 0,
        input: Vec::new(),
    };
    for c in curves {
        pieces.clear();
        if opts.split_sharp_angles {
            out.dropped += split_sharp_curve(c, opts, step, &mut scratch, &mut pieces);
        } else {
            pieces.push(c.clone());
        }
        out.pieces += pieces.len();
        for p in pieces.drain(..) {
            let chain = if opts.split_self_intersections {
                split_self_chain(&p)
            } else {
                vec![p]
            };
            let base = out.input.len();
            out.chains.push(
                chain
                    .iter()
                    .enumerate()
                    .map(|(k, q)| {
                        let mut spans = Vec::new();
                        resample_corners_dev(q, step, opts.corner_angle_deg, &mut spans).map(
                            |curve| Resampled {
                                curve,
                                spans,
                                input: base + k,
                            },
                        )
                    })
                    .collect(),
            );
            if keep_input {
                out.input.extend(chain);
            }
        }
    }
    out
}

/// [`split_and_resample`] on 2 threads for large inputs (each on a contiguous range of
/// curves holding about half the points); the result does not depend on it.
fn split_and_resample_par(
    curves: &[Polyline],
    opts: &PreprocessOptions,
    step: f64,
    keep_input: bool,
) -> Split {
    let total: usize = curves.iter().map(|c| c.len()).sum();
    if curves.len() < 2 || crate::intersect::worker_threads(total, PARALLEL_MIN_POINTS) < 2 {
        return split_and_resample(curves, opts, step, keep_input);
    }
    let mut mid = 0;
    let mut acc = 0;
    while mid + 1 < curves.len() && acc < total / 2 {
        acc += curves[mid].len();
        mid += 1;
    }
    let (first, second) = curves.split_at(mid);
    let (mut a, b) = std::thread::scope(|sc| {
        let h = sc.spawn(|| split_and_resample(second, opts, step, keep_input));
        let a = split_and_resample(first, opts, step, keep_input);
        (a, h.join().expect("preprocessing worker panicked"))
    });
    let offset = a.input.len();
    a.chains.extend(b.chains.into_iter().map(|chain| {
        chain
            .into_iter()
            .map(|r| {
                r.map(|mut r| {
                    r.input += offset;
                    r
                })
            })
            .collect()
    }));
    a.pieces += b.pieces;
    a.dropped += b.dropped;
    a.input.extend(b.input);
    a
}

/// Inputs with fewer points than this are preprocessed on one thread.
const PARALLEL_MIN_POINTS: usize = 50_000;

/// The chains' first elements in chain order, then their second elements, ...: the
/// output order of the original self-intersection split.
fn interleave<T>(chains: Vec<Vec<T>>) -> Vec<T> {
    let depth = chains.iter().map(|c| c.len()).max().unwrap_or(0);
    let total = chains.iter().map(|c| c.len()).sum();
    let mut iters: Vec<std::vec::IntoIter<T>> = chains.into_iter().map(|c| c.into_iter()).collect();
    let mut out = Vec::with_capacity(total);
    for _ in 0..depth {
        for it in iters.iter_mut() {
            if let Some(p) = it.next() {
                out.push(p);
            }
        }
    }
    out
}

/// Arc length of `c` is at least `min` (stops summing as soon as it is).
fn at_least_as_long(c: &[Point], min: f64) -> bool {
    if min <= 0.0 {
        return true;
    }
    if dist(c[0], c[c.len() - 1]) >= min {
        return true;
    }
    let mut l = 0.0;
    for w in c.windows(2) {
        l += dist(w[0], w[1]);
        if l >= min {
            return true;
        }
    }
    false
}

/// The pieces `c[idx[j]..=idx[j + 1]]` of one curve into `out`, cut ends pulled back (the
/// ends at interior cuts, and both ends of the curve when `cut_ends`), short pieces
/// dropped by `rule`. Returns the number dropped.
fn emit_pieces(
    c: &[Point],
    idx: &[usize],
    cut_ends: bool,
    rule: MinPiece,
    step: f64,
    out: &mut Vec<Polyline>,
) -> usize {
    let npieces = idx.len() - 1;
    let split = npieces > 1 || cut_ends;
    let keep = |j: usize| -> bool {
        let (s, e) = (idx[j], idx[j + 1]);
        match rule {
            MinPiece::Edges(k) => e - s > k,
            MinPiece::Length(f) => !split || at_least_as_long(&c[s..=e], f * step),
        }
    };
    // Length rule: a curve never vanishes entirely, and no run of consecutive dropped
    // pieces is as long as the minimum (the piece that would make it so is kept), so
    // every dropped sample lies within that length of a kept piece.
    let keep_all = matches!(rule, MinPiece::Length(_)) && split && !(0..npieces).any(keep);
    let mut kept: Vec<bool> = (0..npieces).map(|j| keep_all || keep(j)).collect();
    if let MinPiece::Length(f) = rule {
        let mut run = 0.0;
        for j in 0..npieces {
            if kept[j] {
                run = 0.0;
                continue;
            }
            run += c[idx[j]..=idx[j + 1]]
                .windows(2)
                .map(|w| dist(w[0], w[1]))
                .sum::<f64>();
            if run >= f * step {
                kept[j] = true;
                run = 0.0;
            }
        }
    }
    let mut dropped = 0;
    for j in 0..npieces {
        let (s, e) = (idx[j], idx[j + 1]);
        if !kept[j] {
            dropped += 1;
            continue;
        }
        let mut piece = c[s..=e].to_vec();
        let m = piece.len();
        // (From the vertices as given: a one-edge piece has both ends pulled along it.)
        if j + 1 != npieces || cut_ends {
            // end pulled back toward the previous vertex
            let (p, q) = (c[e - 1], c[e]);
            piece[m - 1] = [
                p[0] + (q[0] - p[0]) * (1.0 - SPLIT_PULL_BACK),
                p[1] + (q[1] - p[1]) * (1.0 - SPLIT_PULL_BACK),
            ];
        }
        if j != 0 || cut_ends {
            // start pulled back toward the next vertex
            let (p, q) = (c[s], c[s + 1]);
            piece[0] = [
                q[0] - (q[0] - p[0]) * (1.0 - SPLIT_PULL_BACK),
                q[1] - (q[1] - p[1]) * (1.0 - SPLIT_PULL_BACK),
            ];
        }
        out.push(piece);
    }
    dropped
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
/// other runs whose bounding box meets its run's box (found once per run with an R-tree
/// of run boxes), by a binary search inside each such run. A segment whose box misses the
/// intersection of its run's box with every such run's box (most of them) has no
/// candidate at all: it is marked as not `suspect` and skipped without any search.
struct MonotoneChains {
    /// `(first segment, last segment, axis, increasing)`.
    runs: Vec<(usize, usize, usize, bool)>,
    /// Bounding box `(min, max)` of each run.
    boxes: Vec<(Point, Point)>,
    run_of: Vec<usize>,
    /// Runs (other than itself) whose box meets the run's box and that hold a segment
    /// after the run's second segment: `nbrs[nbr_start[k]..nbr_start[k + 1]]`.
    nbr_start: Vec<usize>,
    nbrs: Vec<usize>,
    /// The segment's box meets the box of a neighbour run of its run.
    suspect: Vec<bool>,
}

/// The segments `first..end` of the monotone run `(lo, hi, axis, inc)` of `c` whose range
/// along `axis` meets `[qlo, qhi]`.
#[inline]
fn run_range(
    c: &[Point],
    (lo, hi, axis, inc): (usize, usize, usize, bool),
    qlo: f64,
    qhi: f64,
) -> (usize, usize) {
    let verts = &c[lo..=hi + 1];
    let m = verts.len();
    if inc {
        (
            lo + verts[1..].partition_point(|p| p[axis] < qlo),
            lo + verts[..m - 1].partition_point(|p| p[axis] <= qhi),
        )
    } else {
        (
            lo + verts[1..].partition_point(|p| p[axis] > qhi),
            lo + verts[..m - 1].partition_point(|p| p[axis] >= qlo),
        )
    }
}

#[inline]
fn boxes_meet(a: (Point, Point), b: (Point, Point)) -> bool {
    a.0[0] <= b.1[0] && a.0[1] <= b.1[1] && a.1[0] >= b.0[0] && a.1[1] >= b.0[1]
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
        let boxes: Vec<(Point, Point)> = runs
            .iter()
            .map(|&(lo, hi, _, _)| {
                let mut mn = c[lo];
                let mut mx = c[lo];
                // monotone along one axis only: scan the run's vertices for the box
                for p in &c[lo..=hi + 1] {
                    mn = [mn[0].min(p[0]), mn[1].min(p[1])];
                    mx = [mx[0].max(p[0]), mx[1].max(p[1])];
                }
                (mn, mx)
            })
            .collect();
        let tree = RTree::bulk_load(
            boxes
                .iter()
                .enumerate()
                .map(|(k, &(mn, mx))| GeomWithData::new(Rectangle::from_corners(mn, mx), k))
                .collect(),
        );
        let mut nbr_start = Vec::with_capacity(runs.len() + 1);
        let mut nbrs = Vec::new();
        let mut suspect = vec![false; nseg];
        nbr_start.push(0);
        for (k, &run) in runs.iter().enumerate() {
            let (lo, hi, axis, _) = run;
            let bk = boxes[k];
            let first = nbrs.len();
            for r in tree.locate_in_envelope_intersecting(&AABB::from_corners(bk.0, bk.1)) {
                let k2 = r.data;
                if k2 != k && runs[k2].1 >= lo + 2 {
                    nbrs.push(k2);
                }
            }
            nbrs[first..].sort_unstable();
            // Suspects: segments of this run whose box meets `box(k) ∩ box(k2)`.
            let other = 1 - axis;
            for &k2 in &nbrs[first..] {
                let b2 = boxes[k2];
                let ilo = [bk.0[0].max(b2.0[0]), bk.0[1].max(b2.0[1])];
                let ihi = [bk.1[0].min(b2.1[0]), bk.1[1].min(b2.1[1])];
                let (f, e) = run_range(c, run, ilo[axis], ihi[axis]);
                for g in f..e.min(hi + 1) {
                    let (u, v) = (c[g][other], c[g + 1][other]);
                    if u.min(v) <= ihi[other] && u.max(v) >= ilo[other] {
                        suspect[g] = true;
                    }
                }
            }
            nbr_start.push(nbrs.len());
        }
        MonotoneChains {
            runs,
            boxes,
            run_of,
            nbr_start,
            nbrs,
            suspect,
        }
    }

    /// Segments `g2 >= g + 2` of other runs whose extent along their run's axis overlaps
    /// the query segment `ab` (segment `g`, or a part of it), sorted. Empty for a segment
    /// that is not `suspect`.
    fn candidates(&self, c: &[Point], a: Point, b: Point, g: usize, out: &mut Vec<usize>) {
        let own = self.run_of[g];
        let sb = (
            [a[0].min(b[0]), a[1].min(b[1])],
            [a[0].max(b[0]), a[1].max(b[1])],
        );
        for &k in &self.nbrs[self.nbr_start[own]..self.nbr_start[own + 1]] {
            let run = self.runs[k];
            let (_, hi, axis, _) = run;
            if hi < g + 2 || !boxes_meet(sb, self.boxes[k]) {
                continue;
            }
            let (qlo, qhi) = (a[axis].min(b[axis]), a[axis].max(b[axis]));
            let (first, end) = run_range(c, run, qlo, qhi);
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
            if let Some(ix) = &index {
                // No candidate at all (the first segment of a piece, a part of the
                // original segment, is checked anyway).
                if g1 != s && !ix.suspect[g1] {
                    g1 += 1;
                    continue;
                }
            }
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
    interleave(curves.iter().map(split_self_chain).collect())
}

/// Uniform arc-length resampling into `edges` equal edges (`resample_polygon.m`,
/// including its rounding: the position of sample `i` is `(i / edges) * L`).
pub fn resample_edges(c: &[Point], edges: usize) -> Polyline {
    let lens: Vec<f64> = c.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();
    let total: f64 = lens.iter().sum();
    resample_edges_with(c, &lens, total, edges)
}

/// [`resample_edges`] given the edge lengths `lens` of `c` and their sum `total`.
fn resample_edges_with(c: &[Point], lens: &[f64], total: f64, edges: usize) -> Polyline {
    resample_edges_dev(c, lens, total, edges, &mut Vec::new())
}

/// The span of input of one resampled edge: its deviation from it (the largest distance
/// from an input vertex between the edge's ends to the edge) and the input vertices
/// `lo..=hi` whose edges hold the span.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Span {
    deviation: f64,
    lo: usize,
    hi: usize,
}

/// [`resample_edges_with`], appending to `dev` the span of each output edge (see
/// [`Preprocessed::input_deviation`]).
fn resample_edges_dev(
    c: &[Point],
    lens: &[f64],
    total: f64,
    edges: usize,
    dev: &mut Vec<Span>,
) -> Polyline {
    let mut out = Vec::with_capacity(edges + 1);
    out.push(c[0]);
    let mut j = 0usize;
    let mut cum = lens.first().copied().unwrap_or(0.0);
    // the vertices of `c` after the previous sample's edge (`prev + 1..`) are not yet
    // measured
    let mut prev = 0usize;
    for i in 1..edges {
        let target = (i as f64 / edges as f64) * total;
        while cum < target && j + 1 < lens.len() {
            j += 1;
            cum += lens[j];
        }
        let how_far = lens[j] - (cum - target);
        let d = sub(c[j + 1], c[j]);
        let l = lens[j];
        let q = if l > 0.0 {
            let u = [d[0] / l, d[1] / l];
            [c[j][0] + u[0] * how_far, c[j][1] + u[1] * how_far]
        } else {
            c[j]
        };
        let a = *out.last().expect("non-empty");
        let d2 = c[prev + 1..=j]
            .iter()
            .map(|v| point_segment_dist2(*v, a, q))
            .fold(0.0f64, f64::max);
        // the edge's span: from the input edge holding `a` to the one holding `q`
        dev.push(Span {
            deviation: d2.sqrt(),
            lo: prev,
            hi: j + 1,
        });
        prev = prev.max(j);
        out.push(q);
    }
    let last = *c.last().expect("non-empty");
    let a = *out.last().expect("non-empty");
    let n = c.len();
    let from = (prev + 1).min(n.saturating_sub(1));
    let d2 = c[from..n.saturating_sub(1)]
        .iter()
        .map(|v| point_segment_dist2(*v, a, last))
        .fold(0.0f64, f64::max);
    dev.push(Span {
        deviation: d2.sqrt(),
        lo: prev.min(n.saturating_sub(1)),
        hi: n.saturating_sub(1),
    });
    out.push(last);
    out
}

/// Step 5: resample with `ceil(L / h)` equal edges. An open curve that ends up with at
/// most 2 points is resampled again, from that result, with half the step, until it has
/// more (the original script's rule). A closed loop gets at least 3 edges.
pub fn resample(c: &Polyline, h: f64) -> Result<Polyline> {
    resample_dev(c, h, &mut Vec::new())
}

/// [`resample`], appending to `dev` the span of input of each output edge.
fn resample_dev(c: &Polyline, h: f64, dev: &mut Vec<Span>) -> Result<Polyline> {
    // Edge lengths computed once (the same sum as `resample_edges` makes).
    let lens: Vec<f64> = c.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();
    resample_dev_with(c, &lens, h, dev)
}

/// [`resample_dev`] given the edge lengths `lens` of `c`.
fn resample_dev_with(c: &Polyline, lens: &[f64], h: f64, dev: &mut Vec<Span>) -> Result<Polyline> {
    let total: f64 = lens.iter().sum();
    if is_closed(c) {
        let edges = ((total / h).ceil() as usize).max(3);
        return Ok(resample_edges_dev(c, lens, total, edges, dev));
    }
    let edges = ((total / h).ceil() as usize).max(1);
    let mut d = Vec::new();
    let mut out = resample_edges_dev(c, lens, total, edges, &mut d);
    let mut step = h / 2.0;
    let mut rounds = 0;
    while out.len() <= 2 {
        let l = dist(out[0], out[out.len() - 1]);
        if l <= 0.0 && total > 0.0 && total.is_finite() {
            // An open curve that comes back to its start (a back-and-forth stroke):
            // its chord is a point, so resample the curve itself with two edges.
            return Ok(resample_edges_dev(c, lens, total, edges.max(2), dev));
        }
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
    if d.len() + 1 == out.len() {
        dev.append(&mut d);
    } else {
        // resampled on its own chord: every edge lies on it, within `d` of the input,
        // and its span is the whole curve
        let m = d.iter().map(|s| s.deviation).fold(0.0f64, f64::max);
        let whole = Span {
            deviation: m,
            lo: 0,
            hi: c.len() - 1,
        };
        dev.extend(std::iter::repeat_n(whole, out.len() - 1));
    }
    Ok(out)
}

/// Step 5 with the corner rule of [`PreprocessOptions::corner_angle_deg`]: the vertices
/// of `c` where it turns by more than `corner_deg` degrees are kept (sharpest first, each
/// at least [`CORNER_MIN_GAP`]` * h` along the curve from every point already kept, the
/// two ends included), and each piece between kept points gets `ceil(len / h)` equal
/// edges. Without any kept corner (or with `corner_deg == None`) this is [`resample`].
pub fn resample_with_corners(c: &Polyline, h: f64, corner_deg: Option<f64>) -> Result<Polyline> {
    resample_corners_dev(c, h, corner_deg, &mut Vec::new())
}

/// [`resample_with_corners`]; the edges' deviations appended to `dev` as by
/// [`resample_dev`].
fn resample_corners_dev(
    c: &Polyline,
    h: f64,
    corner_deg: Option<f64>,
    dev: &mut Vec<Span>,
) -> Result<Polyline> {
    let Some(deg) = corner_deg else {
        return resample_dev(c, h, dev);
    };
    let lens: Vec<f64> = c.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();
    let kept = kept_corners(c, &lens, h, deg);
    if kept.is_empty() {
        return resample_dev_with(c, &lens, h, dev);
    }
    // Piece boundaries (vertex indices) and each piece's edge count.
    let mut bounds = Vec::with_capacity(kept.len() + 2);
    bounds.push(0);
    bounds.extend_from_slice(&kept);
    bounds.push(c.len() - 1);
    let totals: Vec<f64> = bounds
        .windows(2)
        .map(|w| lens[w[0]..w[1]].iter().sum())
        .collect();
    let mut edges: Vec<usize> = totals
        .iter()
        .map(|&t| ((t / h).ceil() as usize).max(1))
        .collect();
    if is_closed(c) && edges.iter().sum::<usize>() < 3 {
        // a closed loop keeps at least 3 edges: one more on its longest piece
        let (i, _) = totals
            .iter()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |b, (i, &t)| if t > b.1 { (i, t) } else { b },
            );
        edges[i] += 1;
    }
    let mut out = Vec::with_capacity(edges.iter().sum::<usize>() + 1);
    for (k, w) in bounds.windows(2).enumerate() {
        let first = dev.len();
        let piece =
            resample_edges_dev(&c[w[0]..=w[1]], &lens[w[0]..w[1]], totals[k], edges[k], dev);
        for s in &mut dev[first..] {
            s.lo += w[0];
            s.hi += w[0];
        }
        let skip = usize::from(k > 0); // the shared corner is already there
        out.extend_from_slice(&piece[skip..]);
    }
    Ok(out)
}

/// The corners [`resample_with_corners`] keeps: interior vertex indices of `c`, increasing.
///
/// The turn at vertex `v` is measured at the scale [`CORNER_WINDOW`]` * h`: it is the
/// angle between the directions from the point of `c` at arc length `s(v) - w` to `v` and
/// from `v` to the point at `s(v) + w` (clamped to the ends). For a corner made of one
/// vertex between edges longer than `w` it is the angle between the two edges; a corner
/// that the input rounds over a few short edges (curves flattened to polylines often do)
/// has it too, largest at the middle vertex, while a wiggle smaller than `w` has not.
fn kept_corners(c: &[Point], lens: &[f64], h: f64, deg: f64) -> Vec<usize> {
    let n = c.len();
    if n < 3 {
        return Vec::new();
    }
    // arc length at every vertex
    let mut s = Vec::with_capacity(n);
    s.push(0.0);
    for l in lens {
        let last = *s.last().expect("non-empty");
        s.push(last + l);
    }
    let total = s[n - 1];
    let gap = CORNER_MIN_GAP * h;
    if total < 2.0 * gap {
        return Vec::new();
    }
    let w = CORNER_WINDOW * h;
    let cos_max = deg.to_radians().cos();
    let cos2 = cos_max * cos_max;
    // The angle between `u` and `v` exceeds `deg` (no square root).
    let turns = |u: Point, v: Point| -> bool {
        let (d, uu, vv) = (dot(u, v), dot(u, u), dot(v, v));
        if uu == 0.0 || vv == 0.0 {
            return false;
        }
        if cos_max >= 0.0 {
            d < 0.0 || d * d < cos2 * uu * vv
        } else {
            d < 0.0 && d * d > cos2 * uu * vv
        }
    };
    // (turn, vertex) of the vertices turning by more than `deg` at scale `w`, away from
    // the ends by at least `gap` (closer ones could not be kept).
    let mut cand: Vec<(f64, usize)> = Vec::new();
    let (mut jb, mut jf) = (0usize, 0usize);
    for i in 1..n - 1 {
        let si = s[i];
        if si < gap || total - si < gap {
            continue;
        }
        // the last vertex at least `w` before `v` and the first at least `w` after it
        // (the ends when closer)
        while jb + 1 < i && s[jb + 1] <= si - w {
            jb += 1;
        }
        if jf <= i {
            jf = i + 1;
        }
        while jf + 1 < n && s[jf] < si + w {
            jf += 1;
        }
        let (u, v) = (sub(c[i], c[jb]), sub(c[jf], c[i]));
        if turns(u, v) {
            cand.push((cross(u, v).atan2(dot(u, v)).abs(), i));
        }
    }
    if cand.is_empty() {
        return Vec::new();
    }
    // sharpest first; equal turns in vertex order (deterministic)
    cand.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut kept: Vec<usize> = Vec::new(); // sorted by index (= by arc length)
    for (_, i) in cand {
        let si = s[i];
        let pos = kept.partition_point(|&k| k < i);
        if pos > 0 && si - s[kept[pos - 1]] < gap {
            continue;
        }
        if pos < kept.len() && s[kept[pos]] - si < gap {
            continue;
        }
        kept.insert(pos, i);
    }
    kept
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

    #[test]
    fn merge_closing_a_cycle_keeps_every_side() {
        // Three sides of a triangle, drawn so that the last merge joins both ends: the
        // result is one exact loop through all three corners, each side once.
        let a = vec![[0., 10.], [10., 0.]];
        let b = vec![[0., 0.], [10., 0.]];
        let c = vec![[0., 10.], [0., 0.]];
        for tol in [1e-10, 0.5] {
            let merged = merge_curves(vec![a.clone(), b.clone(), c.clone()], tol);
            assert_eq!(merged.len(), 1);
            let m = &merged[0];
            assert_eq!(m.len(), 4, "{m:?}");
            assert_eq!(m[0], m[3]);
            let mut corners: Vec<Point> = m[..3].to_vec();
            corners.sort_by(|p, q| p[0].total_cmp(&q[0]).then(p[1].total_cmp(&q[1])));
            assert_eq!(corners, vec![[0., 0.], [0., 10.], [10., 0.]]);
        }
        // Preprocessed (default options), the loop is split at its two sharp corners and
        // every side survives: the samples reach all three corners' neighbourhoods.
        let strokes: Vec<Stroke> = [a, b, c].into_iter().map(open).collect();
        for h in [2.5, 1.0] {
            let out = preprocess(&strokes, &opts(h)).unwrap();
            let len: f64 = out
                .curves
                .iter()
                .map(|c| c.windows(2).map(|w| dist(w[0], w[1])).sum::<f64>())
                .sum();
            let perimeter = 20.0 + 200f64.sqrt();
            assert!((len - perimeter).abs() < 0.01 * perimeter, "h {h}: {len}");
        }
    }

    #[test]
    fn back_and_forth_curve_longer_than_twice_the_step_resamples() {
        // a -> b -> a (open, first == last), resampled with a step longer than the
        // whole curve: two edges through the far end instead of an error.
        let c = vec![[0., 0.], [1., 0.], [0., 0.]];
        let r = resample(&c, 10.0).unwrap();
        assert_eq!(r, vec![[0., 0.], [1., 0.], [0., 0.]]);
    }

    #[test]
    fn no_merge_at_junctions_by_default() {
        // Six spokes from the origin: the original merges pairs of them into sharp Vs
        // (then cut at the centre); by default they stay six curves through the origin.
        let spokes: Vec<Polyline> = (0..6)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 6.0;
                vec![[0., 0.], [5. * t.cos(), 5. * t.sin()]]
            })
            .collect();
        let strokes: Vec<Stroke> = spokes.iter().cloned().map(open).collect();
        let out = preprocess(&strokes, &opts(0.5)).unwrap();
        assert_eq!(out.curves.len(), 6);
        assert!(out.curves.iter().all(|c| c[0] == [0., 0.]));
        assert_eq!(merge_curves(spokes.clone(), 1e-10).len(), 3);
        // Two strokes meeting at a point still merge, also next to a junction elsewhere.
        let mut two = spokes;
        two.push(vec![[20., 0.], [30., 0.]]);
        two.push(vec![[30., 0.], [30., 10.]]);
        let strokes: Vec<Stroke> = two.into_iter().map(open).collect();
        let out = preprocess(&strokes, &opts(0.5)).unwrap();
        assert_eq!(out.curves.len(), 7);
    }

    #[test]
    fn no_run_of_dropped_pieces_is_half_a_step_long() {
        // Found by fuzzing: a long piece, then a zigzag of pieces each shorter than h/2
        // (h = 8) drifting away from it: dropping them all lost the zigzag, its end 10
        // units (> h/2) from the shape. Every input vertex must stay within h/2 of the
        // kept pieces.
        let mut pts: Polyline = vec![[-20., 0.], [0., 0.]];
        pts.extend((1..22).map(|k| [if k % 2 == 1 { 3. } else { 1. }, 0.5 * k as f64]));
        let h = 8.0;
        let out = preprocess(&[open(pts.clone())], &opts(h)).unwrap();
        for p in &pts {
            let d = out
                .curves
                .iter()
                .flat_map(|c| c.windows(2))
                .map(|w| crate::geom::point_segment_dist2(*p, w[0], w[1]).sqrt())
                .fold(f64::INFINITY, f64::min);
            assert!(d <= 0.5 * h + 1e-9, "{p:?} is {d} from the kept pieces");
        }
    }

    #[test]
    fn a_stroke_retracing_itself_keeps_one_piece_per_pass_direction() {
        // Found by fuzzing: one stroke going back and forth 100 times along one segment.
        // Cut at every turn, its pieces repeat each other; without dropping the repeats,
        // the intersection insertion put every piece's samples into every other (95k
        // samples from 303 points, 12 s).
        let pts: Polyline = (0..101)
            .map(|k| if k % 2 == 0 { [1., 1.] } else { [5., 5.] })
            .collect();
        let out = preprocess(&[open(pts.clone())], &opts(0.25)).unwrap();
        let n: usize = out.curves.iter().map(|c| c.len()).sum();
        assert!(
            out.curves.len() <= 4 && n < 200,
            "{} curves, {n} samples",
            out.curves.len()
        );
        assert!(
            out.warnings
                .join(" ")
                .contains("exact repeats of other pieces"),
            "{:?}",
            out.warnings
        );
        // without the option, every piece stays
        let keep = PreprocessOptions {
            drop_duplicates: false,
            ..opts(0.25)
        };
        let all = preprocess(&[open(pts)], &keep).unwrap();
        assert!(all.curves.len() > 50, "{}", all.curves.len());
    }

    #[test]
    fn exact_copies_are_dropped_by_default() {
        let a = vec![[0., 0.], [0., 1.], [2., 0.]];
        let rev: Polyline = a.iter().rev().copied().collect();
        let b = vec![[5., 5.], [6., 5.]];
        let strokes: Vec<Stroke> = vec![
            open(a.clone()),
            open(vec![[9., 9.]]), // dropped before: one point
            open(rev),
            open(b.clone()),
            open(a.clone()),
        ];
        let out = preprocess(&strokes, &opts(0.25)).unwrap();
        let w = out.warnings.join("\n");
        assert!(
            w.contains("2 duplicate stroke(s) dropped") && w.contains("stroke 2 repeats stroke 0"),
            "{w}"
        );
        let single = preprocess(&[open(a.clone()), open(b.clone())], &opts(0.25)).unwrap();
        assert_eq!(out.curves, single.curves);
        // A closed copy of an open stroke is not the same stroke.
        let mut closed = open(a.clone());
        closed.closed = true;
        let out = preprocess(&[open(a.clone()), closed], &opts(0.25)).unwrap();
        assert!(!out.warnings.join(" ").contains("duplicate"));
        // The original keeps copies.
        let o = PreprocessOptions {
            insert_intersections: false,
            ..PreprocessOptions::original(0.25)
        };
        let l = line([0., 0.], [3., 1.], 10);
        let out = preprocess(&[open(l.clone()), open(l)], &o).unwrap();
        assert!(!out.warnings.join(" ").contains("duplicate"));
        let _ = a;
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
                        let (flip_i, flip_j) = if d10 < tol {
                            (false, false)
                        } else if d11 < tol {
                            (false, true)
                        } else if d00 < tol {
                            (true, false)
                        } else {
                            (true, true)
                        };
                        if flip_i {
                            curves[i].reverse();
                        }
                        let mut cj = curves.remove(j);
                        if flip_j {
                            cj.reverse();
                        }
                        curves[i].extend_from_slice(&cj[1..]);
                        let c = &mut curves[i];
                        if c.len() >= 4 && dist(c[0], *c.last().unwrap()) < tol {
                            let n = c.len();
                            c[n - 1] = c[0];
                        }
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

    /// The pieces of `out` cover the polyline `pts`: every vertex of `pts` is within `tol`
    /// of a sample, the first and last samples overall are its end points.
    fn assert_covers(out: &Preprocessed, pts: &[Point], tol: f64) {
        let samples: Vec<Point> = out.curves.iter().flatten().copied().collect();
        for p in pts {
            let d = samples
                .iter()
                .map(|q| dist(*p, *q))
                .fold(f64::INFINITY, f64::min);
            assert!(d <= tol, "vertex {p:?} is {d} from the samples");
        }
        assert!(out.curves.iter().any(|c| c[0] == pts[0]));
        assert!(out.curves.iter().any(|c| c.last() == pts.last()));
    }

    fn default_no_insert() -> PreprocessOptions {
        PreprocessOptions {
            insert_intersections: false,
            ..Default::default()
        }
    }

    #[test]
    fn default_keeps_lines_and_short_strokes() {
        // An SVG `<line>` (2 points), a 3-point stroke, next to a longer stroke.
        let line2 = vec![[0., 0.], [40., 0.]];
        let three = vec![[0., 10.], [20., 14.], [40., 10.]];
        let long = line([0., 20.], [40., 20.], 40);
        let strokes = [open(line2.clone()), open(three.clone()), open(long)];
        let out = preprocess(&strokes, &default_no_insert()).unwrap();
        assert_eq!(out.curves.len(), 3);
        assert!(out.warnings.is_empty(), "{:?}", out.warnings);
        // 0.5% of the diagonal (44.7): about 0.22; 40 / 0.22 -> 179 edges.
        let h = out.step;
        assert!((h - 0.005 * (40f64.hypot(20.0))).abs() < 1e-12);
        assert_eq!(out.curves[0].len(), (40.0 / h).ceil() as usize + 1);
        assert_eq!(out.curves[0][0], [0., 0.]);
        assert_eq!(*out.curves[0].last().unwrap(), [40., 0.]);
        assert_eq!(out.curves[1][0], [0., 10.]);
        assert_eq!(*out.curves[1].last().unwrap(), [40., 10.]);
        assert_covers(&out, &line2, 1e-9);
        // The middle vertex is a sample's distance away at most (on the chord).
        assert_covers(&out, &three, h);
        // The original drops both short strokes whole, and errs on them alone.
        let orig = PreprocessOptions {
            insert_intersections: false,
            ..PreprocessOptions::original(1.0)
        };
        let o = preprocess(&strokes, &orig).unwrap();
        assert_eq!(o.curves.len(), 1);
        assert!(o.warnings[0].contains("2 piece(s) with at most 2 edges"));
        let e = preprocess(&[open(line2), open(three)], &orig).unwrap_err();
        assert!(e.is_input());
        // A single `<line>` on its own (its bbox diagonal is its length).
        let out = preprocess(&[open(vec![[1., 1.], [4., 5.]])], &default_no_insert()).unwrap();
        assert_eq!(out.curves.len(), 1);
        assert_eq!(out.curves[0].len(), (5.0 / out.step).ceil() as usize + 1);
        assert_eq!(*out.curves[0].last().unwrap(), [4., 5.]);
    }

    #[test]
    fn default_keeps_a_zigzag_of_sharp_turns() {
        // Every vertex is a sharp turn: each edge becomes a piece.
        let zig: Polyline = (0..6)
            .map(|k| [if k % 2 == 0 { 0.0 } else { 10.0 }, k as f64])
            .collect();
        let o = PreprocessOptions {
            step: Step::Absolute(1.0),
            ..default_no_insert()
        };
        let out = preprocess(&[open(zig.clone())], &o).unwrap();
        assert_eq!(out.curves.len(), 5);
        assert!(out.warnings.is_empty(), "{:?}", out.warnings);
        // Cut ends pulled back by 1e-3 of a densified edge (<= h / 4).
        assert_covers(&out, &zig, 1e-3 * 0.25 * 10.05 / 10.0 + 1e-12);
        for (k, c) in out.curves.iter().enumerate() {
            // ceil(10.05 / 1) = 11 edges
            assert_eq!(c.len(), 12, "piece {k}");
            assert!(dist(c[0], zig[k]) < 1e-3);
            assert!(dist(*c.last().unwrap(), zig[k + 1]) < 1e-3);
        }
        assert_eq!(out.curves[0][0], zig[0]);
        assert_eq!(*out.curves[4].last().unwrap(), zig[5]);
        // The original keeps nothing of it (every piece has 1 edge).
        let orig = PreprocessOptions {
            insert_intersections: false,
            ..PreprocessOptions::original(1.0)
        };
        assert!(preprocess(&[open(zig.clone())], &orig)
            .unwrap_err()
            .is_input());
        // Without densification, the pieces are single edges, still kept by the length rule.
        let o2 = PreprocessOptions {
            densify: false,
            ..o.clone()
        };
        let out = preprocess(&[open(zig.clone())], &o2).unwrap();
        assert_eq!(out.curves.len(), 5);
        // A zig-zag whose every piece is shorter than h / 2 is kept whole (all pieces).
        let tiny: Polyline = zig.iter().map(|p| [p[0] * 0.01, p[1] * 0.01]).collect();
        let out = preprocess(&[open(tiny.clone())], &o).unwrap();
        assert_eq!(out.curves.len(), 5);
        assert!(out.warnings.is_empty());
        assert_covers(&out, &tiny, 2e-4);
    }

    #[test]
    fn tiny_hooks_are_dropped_with_a_warning() {
        // A 100-unit stroke with a hook at each end: back 0.3 along a sharp turn (shorter
        // than h / 2 = 1), and one long hook (3 units) kept.
        let mut pts = vec![[0.2, 0.25], [0., 0.]];
        pts.extend(line([0., 0.], [100., 0.], 50).into_iter().skip(1));
        pts.push([99.7, 0.1]);
        let o = PreprocessOptions {
            step: Step::Absolute(2.0),
            ..default_no_insert()
        };
        let out = preprocess(&[open(pts.clone())], &o).unwrap();
        assert_eq!(out.curves.len(), 1, "{:?}", out.curves);
        let c = &out.curves[0];
        assert!(dist(c[0], [0., 0.]) < 1e-3);
        assert!(dist(*c.last().unwrap(), [100., 0.]) < 1e-3);
        assert_eq!(out.warnings.len(), 1);
        assert!(
            out.warnings[0].contains("2 piece(s) shorter than 0.5 x step")
                && out.warnings[0].contains("tiny hooks"),
            "{:?}",
            out.warnings
        );
        // A long hook is a piece of its own.
        let mut long_hook = line([0., 0.], [100., 0.], 50);
        long_hook.push([97., 0.5]);
        let out = preprocess(&[open(long_hook)], &o).unwrap();
        assert_eq!(out.curves.len(), 2);
        assert!(out.warnings.is_empty());
        // min_piece = Length(0) keeps every piece.
        let keep_all = PreprocessOptions {
            min_piece: MinPiece::Length(0.0),
            ..o.clone()
        };
        let out = preprocess(&[open(pts.clone())], &keep_all).unwrap();
        assert_eq!(out.curves.len(), 3);
        let bad = PreprocessOptions {
            min_piece: MinPiece::Length(f64::NAN),
            ..o.clone()
        };
        assert!(preprocess(&[open(pts)], &bad).unwrap_err().is_input());
    }

    #[test]
    fn closed_strokes_with_sharp_corners() {
        let closed = |points: Vec<Point>| Stroke {
            points,
            closed: true,
            cluster: -1,
        };
        let o = PreprocessOptions {
            step: Step::Absolute(1.0),
            ..default_no_insert()
        };
        // A triangle: three sharp corners, the closing one included: three open pieces,
        // every end pulled back.
        let tri = vec![[0., 0.], [10., 0.], [5., 8.]];
        let out = preprocess(&[closed(tri.clone())], &o).unwrap();
        assert_eq!(out.curves.len(), 3, "{:?}", out.curves);
        for c in &out.curves {
            assert_ne!(c[0], *c.last().unwrap());
            assert!(tri
                .iter()
                .any(|v| dist(*v, c[0]) < 1e-3 && dist(*v, c[0]) > 0.0));
        }
        assert_covers_loop(&out, &tri);
        // One sharp corner only (a teardrop): one open piece from the corner back to it.
        let drop = vec![[0., 0.], [10., -3.], [12., 0.], [10., 3.]];
        let out = preprocess(&[closed(drop.clone())], &o).unwrap();
        assert_eq!(out.curves.len(), 1);
        let c = &out.curves[0];
        assert!(dist(c[0], [0., 0.]) < 1e-3 && dist(*c.last().unwrap(), [0., 0.]) < 1e-3);
        assert_ne!(c[0], *c.last().unwrap());
        // A square (right angles are not sharp) stays closed, and is not merged with an
        // open stroke starting at its first vertex.
        let sq = vec![[0., 0.], [10., 0.], [10., 10.], [0., 10.]];
        let tail = line([0., 0.], [-10., -10.], 10);
        let out = preprocess(&[closed(sq.clone()), open(tail.clone())], &o).unwrap();
        assert_eq!(out.curves.len(), 2);
        assert_eq!(out.curves[0][0], out.curves[0][40]);
        assert_eq!(out.curves[0].len(), 41);
        // The original ignores `closed`: the square is open (3 edges) and merged.
        let orig = PreprocessOptions {
            insert_intersections: false,
            ..PreprocessOptions::original(1.0)
        };
        let out = preprocess(&[closed(sq), open(tail)], &orig).unwrap();
        assert_eq!(out.curves.len(), 1);
        assert_ne!(out.curves[0][0], *out.curves[0].last().unwrap());
    }

    /// Every edge midpoint and vertex of the closed polygon `poly` is near a sample.
    fn assert_covers_loop(out: &Preprocessed, poly: &[Point]) {
        let samples: Vec<Point> = out.curves.iter().flatten().copied().collect();
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            for p in [a, lerp(a, b, 0.5)] {
                let d = samples
                    .iter()
                    .map(|q| dist(p, *q))
                    .fold(f64::INFINITY, f64::min);
                assert!(d < out.step, "{p:?} is {d} from the samples");
            }
        }
    }

    #[test]
    fn same_result_on_one_or_two_threads() {
        // ~60k points: loops, spirals with self-crossings, zig-zags, closed polygons.
        let mut curves: Vec<Polyline> = Vec::new();
        for k in 0..60 {
            let (cx, cy) = ((k % 8) as f64 * 30.0, (k / 8) as f64 * 30.0);
            let c: Polyline = (0..1000)
                .map(|i| {
                    let t = i as f64 * 0.02;
                    let r = 5.0 + 4.0 * (3.0 * t).sin();
                    [cx + r * t.cos() + (i % 7) as f64 * 0.05, cy + r * t.sin()]
                })
                .collect();
            curves.push(c);
            if k % 5 == 0 {
                curves.push(vec![
                    [cx, cy],
                    [cx + 8.0, cy + 1.0],
                    [cx, cy + 2.0],
                    [cx, cy],
                ]);
            }
        }
        for opts in [
            PreprocessOptions::original(0.7),
            PreprocessOptions {
                step: Step::Absolute(0.7),
                ..Default::default()
            },
        ] {
            let a = split_and_resample(&curves, &opts, 0.7, true);
            let b = split_and_resample_par(&curves, &opts, 0.7, true);
            assert_eq!((a.pieces, a.dropped), (b.pieces, b.dropped));
            assert_eq!(a.input, b.input);
            let a: Vec<Resampled> = interleave(a.chains)
                .into_iter()
                .map(|c| c.unwrap())
                .collect();
            let b: Vec<Resampled> = interleave(b.chains)
                .into_iter()
                .map(|c| c.unwrap())
                .collect();
            assert!(a.iter().all(|r| r.curve.len() == r.spans.len() + 1));
            assert!(a
                .iter()
                .zip(&b)
                .all(|(x, y)| x.spans == y.spans && x.input == y.input));
            let a: Vec<Polyline> = a.into_iter().map(|r| r.curve).collect();
            let b: Vec<Polyline> = b.into_iter().map(|r| r.curve).collect();
            assert!(a.len() > curves.len());
            assert_eq!(a, b);
        }
    }

    #[test]
    fn densify_cuts_long_edges_only() {
        let c: Polyline = vec![[0., 0.], [1., 0.], [1., 0.1], [1., 3.]];
        let d = densify(&c, 0.5);
        assert_eq!(d.len(), 4 + 1 + 5);
        assert_eq!(d[0], c[0]);
        assert_eq!(d[2], c[1]);
        assert_eq!(d[3], c[2]);
        assert_eq!(*d.last().unwrap(), c[3]);
        for w in d.windows(2) {
            assert!(dist(w[0], w[1]) <= 0.5 + 1e-12);
        }
        assert!(matches!(densify(&c, 3.0), Cow::Borrowed(_)));
        // Densification adds no sharp vertex: the same pieces as without.
        let o = PreprocessOptions {
            step: Step::Absolute(0.4),
            ..default_no_insert()
        };
        let (a, _) = split_sharp_angles_with(std::slice::from_ref(&c), &o, 0.4);
        assert_eq!(a.len(), 1);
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

    /// A regular polygon with `k` sides of length `side`, from `(0, 0)`, counter-clockwise,
    /// each side cut into `per_side` input edges; closed (the first point repeated).
    fn polygon(k: usize, side: f64, per_side: usize) -> Polyline {
        let mut p = vec![[0.0, 0.0]];
        let mut at = [0.0, 0.0];
        for i in 0..k {
            let t = 2.0 * std::f64::consts::PI * i as f64 / k as f64;
            let d = [side * t.cos(), side * t.sin()];
            for j in 1..=per_side {
                let f = j as f64 / per_side as f64;
                p.push([at[0] + f * d[0], at[1] + f * d[1]]);
            }
            at = [at[0] + d[0], at[1] + d[1]];
        }
        let n = p.len();
        p[n - 1] = p[0];
        p
    }

    fn has_point(c: &[Point], q: Point, tol: f64) -> bool {
        c.iter().any(|p| dist(*p, q) < tol)
    }

    #[test]
    fn corners_of_an_octagon_are_kept() {
        // An octagon (turns of 45 degrees, no sharp vertex) of side 10 drawn as one open
        // polyline with 7 input edges per side; step 4: 3 edges per side.
        let mut oct = polygon(8, 10.0, 7);
        let corners: Vec<Point> = (0..8).map(|i| oct[7 * i]).collect();
        oct.pop(); // open: from corner 0 around to the last point before it
        let c = resample_with_corners(&oct, 4.0, Some(25.0)).unwrap();
        for q in &corners[1..] {
            assert!(has_point(&c, *q, 1e-9), "corner {q:?} cut");
        }
        assert_eq!(
            c.len(),
            7 * 3 + 1 + ((10.0f64 * 6.0 / 7.0) / 4.0).ceil() as usize
        );
        for w in c.windows(2) {
            let l = dist(w[0], w[1]);
            assert!((2.0..=4.0 + 1e-9).contains(&l), "edge {l}");
        }
        // the uniform resampling cuts most of them (80 / 4 = 20 equal edges of ~3.93)
        let u = resample(&oct, 4.0).unwrap();
        let kept = corners[1..]
            .iter()
            .filter(|q| has_point(&u, **q, 1e-9))
            .count();
        assert!(kept < 7, "{kept}");
        // at 50 degrees the octagon has no corner
        assert_eq!(resample_with_corners(&oct, 4.0, Some(50.0)).unwrap(), u);
        assert_eq!(resample_with_corners(&oct, 4.0, None).unwrap(), u);
    }

    #[test]
    fn closed_square_keeps_its_corners_through_preprocess() {
        // A closed square stroke (90-degree turns are not sharp) with 100 input edges per
        // side; step 3.3: 4 edges per side (10 / 3.3 rounded up), corners exact.
        let sq = polygon(4, 10.0, 100);
        let stroke = Stroke {
            points: sq[..sq.len() - 1].to_vec(),
            closed: true,
            cluster: -1,
        };
        let out = preprocess(std::slice::from_ref(&stroke), &opts(3.3)).unwrap();
        assert_eq!(out.curves.len(), 1);
        let c = &out.curves[0];
        assert_eq!(c.len(), 17);
        assert_eq!(c[0], c[16]);
        for q in [[0., 0.], [10., 0.], [10., 10.], [0., 10.]] {
            assert!(has_point(c, q, 1e-9), "corner {q:?} cut");
        }
        // off, and in the original's preprocessing: uniform (40 / 3.3 -> 13 edges)
        let off = PreprocessOptions {
            corner_angle_deg: None,
            ..opts(3.3)
        };
        assert_eq!(preprocess(&[stroke], &off).unwrap().curves[0].len(), 14);
        assert_eq!(PreprocessOptions::original(4.0).corner_angle_deg, None);
    }

    #[test]
    fn corners_closer_than_half_a_step_keep_the_sharper() {
        // Turns of 40 then 60 degrees 1 unit apart, step 4 (min gap 2): only the 60-degree
        // corner is kept; both when they are 2.5 apart.
        let path = |gap: f64| -> Polyline {
            let a = 40f64.to_radians();
            let b = 100f64.to_radians();
            let p1 = [10.0, 0.0];
            let p2 = [p1[0] + gap * a.cos(), p1[1] + gap * a.sin()];
            let p3 = [p2[0] + 10.0 * b.cos(), p2[1] + 10.0 * b.sin()];
            vec![[0.0, 0.0], p1, p2, p3]
        };
        let c = path(1.0);
        let r = resample_with_corners(&c, 4.0, Some(25.0)).unwrap();
        assert!(has_point(&r, c[2], 1e-12) && !has_point(&r, c[1], 1e-12));
        let c = path(2.5);
        let r = resample_with_corners(&c, 4.0, Some(25.0)).unwrap();
        assert!(has_point(&r, c[1], 1e-12) && has_point(&r, c[2], 1e-12));
        for w in r.windows(2) {
            assert!(dist(w[0], w[1]) >= 2.0 - 1e-9);
        }
        // a corner closer than h / 2 to an end is not kept
        let c = vec![[0.0, 0.0], [10.0, 0.0], [11.0, 1.0]];
        let r = resample_with_corners(&c, 4.0, Some(25.0)).unwrap();
        assert!(!has_point(&r, c[1], 1e-12));
    }

    #[test]
    fn a_corner_rounded_over_short_edges_is_kept_at_its_middle() {
        // A right angle whose turn is spread over three vertices 0.05 apart (30 degrees
        // each): no vertex turns by more than 25 degrees... at its own edges, but the turn
        // over a quarter step is 90 degrees, largest at the middle vertex.
        let mut c: Polyline = vec![[-10.0, 0.0], [0.0, 0.0]];
        let mut at = [0.0, 0.0];
        for k in 1..=3 {
            let t = (30.0 * k as f64).to_radians();
            at = [at[0] + 0.05 * t.cos(), at[1] + 0.05 * t.sin()];
            c.push(at);
        }
        c.push([at[0], at[1] + 10.0]);
        let r = resample_with_corners(&c, 4.0, Some(25.0)).unwrap();
        assert!(has_point(&r, c[2], 1e-12), "{r:?}");
        assert_eq!(r.len(), 3 + 3 + 1);
    }

    #[test]
    fn input_deviation_is_the_sagitta_of_a_circle() {
        // A circle of radius 10 with 720 input edges, resampled at step h: the chords of
        // length ~h deviate from the circle by the sagitta 10 (1 - cos(theta / 2)).
        let n = 720;
        let circle: Vec<Point> = (0..n)
            .map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                [10.0 * t.cos(), 10.0 * t.sin()]
            })
            .collect();
        let stroke = Stroke {
            points: circle,
            closed: true,
            cluster: -1,
        };
        let out = preprocess_keeping_input(&[stroke], &opts(7.0)).unwrap();
        let edges = out.curves[0].len() - 1; // ceil(62.8 / 7) = 9
        assert_eq!(edges, 9);
        let theta = 2.0 * std::f64::consts::PI / edges as f64;
        let sagitta = 10.0 * (1.0 - (theta / 2.0).cos());
        // the polygon of 720 input edges is itself within 1e-4 of the circle
        assert!(
            (out.input_deviation - sagitta).abs() < 1e-3,
            "{} {sagitta}",
            out.input_deviation
        );
        assert_eq!(out.input.len(), 1);
        assert_eq!(out.input[0].len(), n + 1);
        assert_eq!(out.edge_spans.len(), 9);
        for e in &out.edge_spans {
            let ([a, b], d) = (&e.edge, &e.deviation);
            // the span: the input edges from the one holding `a` to the one holding `b`
            assert!(e.input == 0 && e.lo < e.hi && e.hi <= n);
            assert!(
                (d - sagitta).abs() < 1e-3
                    && (dist(*a, *b) - 10.0 * 2.0 * (theta / 2.0).sin()).abs() < 1e-9
            );
        }
        // without keeping the input: the same curves, the same deviation, no input
        let plain = preprocess(
            &[Stroke {
                points: out.input[0][..n].to_vec(),
                closed: true,
                cluster: -1,
            }],
            &opts(7.0),
        )
        .unwrap();
        assert_eq!(plain.curves, out.curves);
        assert!(plain.input.is_empty());
    }
}
