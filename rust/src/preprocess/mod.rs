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
//! 6. Optionally, [`crate::intersections::insert_intersections`].
//!
//! [`PreprocessOptions::original`] reproduces the original script's output exactly (it
//! ignores `openCurve`, does not densify and drops every piece with at most 2 edges; see
//! `rust/tests/preprocess_reference.rs`). [`PreprocessOptions::default`] is the paper's
//! pipeline without its losses: no drawn stroke disappears (a 2-point SVG `<line>`, a
//! 3-point stroke, a zig-zag whose every vertex is a sharp turn all survive), closed
//! strokes stay closed.
//!
//! One submodule per step: `validation` (0), `merge` (1), `sharp` (2, 3),
//! `self_intersections` (4), `resample` (5); this module runs them.

mod merge;
mod resample;
mod self_intersections;
mod sharp;
#[cfg(test)]
mod tests;
mod validation;

use crate::geom::{bbox_diagonal, Point, Polyline, Stroke};
use crate::parallel::{chunk_bounds, map_chunks, worker_threads};
use crate::{Error, Result};

pub use crate::options::{MinPiece, PreprocessOptions, Step};
pub use merge::merge_curves;
pub use resample::{resample, resample_edges, resample_with_corners};
pub use self_intersections::split_self_intersections;
pub use sharp::{densify, split_sharp_angles, split_sharp_angles_with};
pub use validation::{drop_duplicate_curves, validate};

use merge::merge_curves_with;
use resample::{resample_corners_dev, Span};
use self_intersections::split_self_chain;
use sharp::{split_sharp_curve, SharpScratch};
use validation::{is_closed, validate_with};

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
        crate::intersections::insert_intersections(&curves)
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

/// [`split_and_resample`] on several threads for large inputs (each on a contiguous range
/// of curves holding about as many points, see [`worker_threads`]); the result does not
/// depend on it.
fn split_and_resample_par(
    curves: &[Polyline],
    opts: &PreprocessOptions,
    step: f64,
    keep_input: bool,
) -> Split {
    let total: usize = curves.iter().map(|c| c.len()).sum();
    let threads = worker_threads(total, PARALLEL_MIN_POINTS).min(curves.len());
    if threads < 2 {
        return split_and_resample(curves, opts, step, keep_input);
    }
    let mut points_before = Vec::with_capacity(curves.len() + 1);
    points_before.push(0);
    for c in curves {
        points_before.push(points_before[points_before.len() - 1] + c.len());
    }
    let bounds = chunk_bounds(curves.len(), threads, |i| points_before[i]);
    let mut parts = map_chunks(&bounds, |range| {
        split_and_resample(&curves[range], opts, step, keep_input)
    })
    .into_iter();
    let mut a = parts.next().expect("at least one chunk");
    for b in parts {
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
    }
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
