//! The whole Alpha Contours pipeline, stage by stage, timed.
//! (API fixed; implementation in progress.)

use crate::geom::{Point, Polyline, Stroke};
use crate::preprocess::PreprocessOptions;
use crate::Result;

/// Which gap segments to keep for each stroke endpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GapRule {
    /// The paper: the segments of minimal and maximal angle for each alpha-connected
    /// component of candidates.
    #[default]
    PerComponent,
    /// The original code: only the minimal- and maximal-angle segments per endpoint.
    TwoPerEndpoint,
}

/// How the empty-ball test measures the distance from a Voronoi vertex to the sketch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BallDistance {
    /// Exact distance to the sketch segments.
    #[default]
    Segments,
    /// Distance to the sketch vertices (the original code; overestimates).
    Vertices,
}

/// Options of [`alpha_contours`].
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeOptions {
    /// `None`: the automatic alpha.
    pub alpha: Option<f64>,
    pub preprocess: PreprocessOptions,
    pub gap_rule: GapRule,
    pub ball_distance: BallDistance,
    /// Manifold-fix offset as a fraction of the bounding-box diagonal (paper: 1e-5).
    pub manifold_eps: f64,
}

impl Default for ShapeOptions {
    fn default() -> Self {
        ShapeOptions {
            alpha: None,
            preprocess: PreprocessOptions::default(),
            gap_rule: GapRule::default(),
            ball_distance: BallDistance::default(),
            manifold_eps: 1e-5,
        }
    }
}

/// One closed boundary curve of the sketch shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Contour {
    /// `true`: outer boundary of a component; `false`: boundary of a hole.
    pub exterior: bool,
    /// Vertices, first not repeated, the shape on the left (counter-clockwise for
    /// exterior contours in the x-right, y-up frame).
    pub points: Vec<Point>,
}

/// The sketch shape and everything computed on the way.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SketchShape {
    pub alpha: f64,
    /// Absolute resampling step used.
    pub step: f64,
    /// The preprocessed strokes (with intersection samples) the shape was built on.
    pub strokes: Vec<Polyline>,
    pub contours: Vec<Contour>,
    pub gap_segments: Vec<[Point; 2]>,
    /// Exterior areas minus hole areas.
    pub area: f64,
    /// Seconds per stage, in order; the last entry is `("total", ...)`.
    pub timings: Vec<(&'static str, f64)>,
    /// Notes from preprocessing (dropped strokes, ...).
    pub warnings: Vec<String>,
}

/// Raw strokes to sketch shape.
pub fn alpha_contours(strokes: &[Stroke], opts: &ShapeOptions) -> Result<SketchShape> {
    let _ = (strokes, opts);
    Err(crate::Error::stage("pipeline", "not implemented yet"))
}
