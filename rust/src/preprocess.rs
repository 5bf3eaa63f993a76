//! Preprocessing of raw strokes into the curves the algorithm runs on.
//! (API fixed; implementation in progress.)

use crate::geom::{Polyline, Stroke};
use crate::Result;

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

/// Validate, merge, split and resample `strokes`.
pub fn preprocess(strokes: &[Stroke], opts: &PreprocessOptions) -> Result<Preprocessed> {
    let _ = (strokes, opts);
    Err(crate::Error::stage("preprocess", "not implemented yet"))
}
