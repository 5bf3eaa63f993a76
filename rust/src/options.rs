//! The options of the pipeline: one [`ShapeOptions`] value with two presets
//! ([`ShapeOptions::paper`], the default, and [`ShapeOptions::original`]) and builder
//! methods (`with_*`), grouped by stage: [`PreprocessOptions`], [`GapOptions`],
//! [`BallOptions`], [`ManifoldOptions`]. Plain data: nothing here depends on a stage.

use crate::preprocess::DEFAULT_CORNER_ANGLE_DEG;

/// Resampling step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Absolute step in sketch units (`Absolute(4.0)` is the original code's).
    Absolute(f64),
    /// Fraction of the bounding-box diagonal (the paper: 0.005).
    BBoxFraction(f64),
}

impl Step {
    /// The default fraction of the bounding-box diagonal (the paper's 0.5 %).
    pub const DEFAULT_FRACTION: f64 = 0.005;
}

impl Default for Step {
    fn default() -> Self {
        Step::BBoxFraction(Step::DEFAULT_FRACTION)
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

impl MinPiece {
    /// The default [`MinPiece::Length`] fraction of the step.
    pub const DEFAULT_LENGTH: f64 = 0.5;
}

impl Default for MinPiece {
    fn default() -> Self {
        MinPiece::Length(MinPiece::DEFAULT_LENGTH)
    }
}

/// Options of [`crate::preprocess::preprocess`]. The defaults are the paper's pipeline (0.5% bounding-box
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
    /// Closed strokes ([`crate::Stroke::closed`]) stay closed: the first point is repeated at the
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
    /// than this angle (degrees; the turn measured over [`crate::preprocess::CORNER_WINDOW`]` * h` on each
    /// side, so that a corner rounded over a few short input edges counts) are kept as
    /// samples, and each piece between kept points is resampled with `ceil(len / h)`
    /// equal edges. A corner is kept only when it is at least `h / 2` away, along the
    /// curve, from every point already kept (the curve's ends and the corners with a
    /// larger turn, taken first), so no edge gets shorter than `h / 2` (in arc length)
    /// and none longer than `h`. `None`: plain uniform resampling (the original's).
    /// Default `Some(`[`crate::preprocess::DEFAULT_CORNER_ANGLE_DEG`]`)`; the original: `None`.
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

impl PreprocessOptions {
    /// The paper's preprocessing without its losses (the default).
    pub fn paper() -> Self {
        PreprocessOptions::default()
    }

    /// With the resampling step `step`.
    pub fn with_step(mut self, step: Step) -> Self {
        self.step = step;
        self
    }

    /// With (or without) the insertion of stroke-stroke intersections.
    pub fn with_insert_intersections(mut self, insert: bool) -> Self {
        self.insert_intersections = insert;
        self
    }
}

/// Which gap segments to keep for each stroke endpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum GapRule {
    /// The paper: the segments of minimal and maximal angle for each alpha-connected
    /// component of candidates.
    #[default]
    PerComponent,
    /// The original code: only the minimal- and maximal-angle segments per endpoint.
    TwoPerEndpoint,
}

/// Which points a gap segment may end at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum GapTargets {
    /// Sketch samples, and the points where strokes leave the alpha-ball (the continuous
    /// version of the rule: insensitive to the sampling step).
    #[default]
    Continuous,
    /// Sketch samples only (the paper's definition and the original code).
    Samples,
}

/// When a gap-segment candidate counts as already connected to the stroke endpoint (and
/// is dropped).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Connectivity {
    /// The paper (Sec. 4.1): connected by any path of the sketch inside the endpoint's
    /// alpha-ball, over any number of strokes.
    #[default]
    Paper,
    /// The original code's test (`ballContainsShortestPathBetweenPoints`): along one curve,
    /// or through the first listed proper crossing of the two curves, with its stale
    /// sample indices; see [`crate::connectivity`].
    Original,
}

/// How the empty-ball test measures the distance from a Voronoi vertex to the sketch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BallDistance {
    /// Exact distance to the sketch segments.
    #[default]
    Segments,
    /// Distance to the sketch vertices (the original code; overestimates).
    Vertices,
}

/// What the empty-ball test measures the clearance to, for the faces whose decision the
/// resampling could change (see [`crate::ball::empty_ball_test_with_input`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BallGeometry {
    /// The input strokes (the curves before resampling) and the gap segments, for the
    /// faces whose clearance to the resampled strokes is within their deviation from the
    /// input of alpha. Only with [`BallDistance::Segments`] and when the pipeline
    /// resamples (not on curves given as preprocessed).
    #[default]
    Input,
    /// The resampled strokes and the gap segments only (the paper, the original code).
    Samples,
}

/// Options of the gap-segment stage ([`crate::gaps::gap_segments`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct GapOptions {
    pub rule: GapRule,
    pub targets: GapTargets,
    pub connectivity: Connectivity,
}

/// Options of the empty-ball test ([`crate::ball`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct BallOptions {
    pub distance: BallDistance,
    pub geometry: BallGeometry,
}

/// Options of the manifold fix ([`crate::manifold`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ManifoldOptions {
    /// Offset of the fix as a fraction of the bounding-box diagonal (paper: 1e-5; 0 is
    /// allowed).
    pub eps: f64,
}

impl Default for ManifoldOptions {
    fn default() -> Self {
        ManifoldOptions { eps: 1e-5 }
    }
}

/// Options of [`crate::pipeline::alpha_contours`], grouped by stage.
///
/// ```
/// use alphacontours::options::{GapRule, ShapeOptions, Step};
/// let opts = ShapeOptions::paper().with_alpha(Some(2.0)).with_step(Step::Absolute(0.5));
/// assert_eq!(opts.gaps.rule, GapRule::PerComponent);
/// assert_eq!(ShapeOptions::original().gaps.rule, GapRule::TwoPerEndpoint);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeOptions {
    /// The alpha radius (sketch units); `None`: the automatic alpha.
    pub alpha: Option<f64>,
    pub preprocess: PreprocessOptions,
    pub gaps: GapOptions,
    pub ball: BallOptions,
    pub manifold: ManifoldOptions,
    /// Snapping tolerance as a fraction of the bounding-box diagonal (1e-9): vertices
    /// closer than this are merged, vertices closer to a segment are inserted into it.
    pub snap_tol: f64,
}

impl Default for ShapeOptions {
    fn default() -> Self {
        ShapeOptions::paper()
    }
}

impl ShapeOptions {
    /// The paper's method made robust (the default): [`PreprocessOptions::default`], the
    /// per-component gap rule to continuous targets, the exact segment distance with the
    /// input geometry near the threshold, manifold offset 1e-5.
    pub fn paper() -> Self {
        ShapeOptions {
            alpha: None,
            preprocess: PreprocessOptions::default(),
            gaps: GapOptions::default(),
            ball: BallOptions::default(),
            manifold: ManifoldOptions::default(),
            snap_tol: crate::tolerance::SNAP,
        }
    }

    /// Every choice of the original code: its preprocessing at a 4-unit step
    /// ([`PreprocessOptions::original`]), two gap segments per endpoint to sketch samples
    /// only with the original's connectivity test, the distance to the sketch vertices in
    /// the empty-ball test on the resampled strokes.
    pub fn original() -> Self {
        ShapeOptions {
            preprocess: PreprocessOptions::original(4.0),
            gaps: GapOptions {
                rule: GapRule::TwoPerEndpoint,
                targets: GapTargets::Samples,
                connectivity: Connectivity::Original,
            },
            ball: BallOptions {
                distance: BallDistance::Vertices,
                geometry: BallGeometry::Samples,
            },
            ..ShapeOptions::paper()
        }
    }

    /// With the alpha radius `alpha` (`None`: automatic).
    pub fn with_alpha(mut self, alpha: Option<f64>) -> Self {
        self.alpha = alpha;
        self
    }

    /// With the resampling step `step`.
    pub fn with_step(mut self, step: Step) -> Self {
        self.preprocess.step = step;
        self
    }

    /// With the preprocessing options `preprocess`.
    pub fn with_preprocess(mut self, preprocess: PreprocessOptions) -> Self {
        self.preprocess = preprocess;
        self
    }

    /// With the gap rule `rule`.
    pub fn with_gap_rule(mut self, rule: GapRule) -> Self {
        self.gaps.rule = rule;
        self
    }

    /// With the gap targets `targets`.
    pub fn with_gap_targets(mut self, targets: GapTargets) -> Self {
        self.gaps.targets = targets;
        self
    }

    /// With the alpha-connectivity test `connectivity`.
    pub fn with_connectivity(mut self, connectivity: Connectivity) -> Self {
        self.gaps.connectivity = connectivity;
        self
    }

    /// With the empty-ball distance `distance`.
    pub fn with_ball_distance(mut self, distance: BallDistance) -> Self {
        self.ball.distance = distance;
        self
    }

    /// With the empty-ball geometry `geometry`.
    pub fn with_ball_geometry(mut self, geometry: BallGeometry) -> Self {
        self.ball.geometry = geometry;
        self
    }

    /// With the manifold-fix offset `eps` (a fraction of the bounding-box diagonal).
    pub fn with_manifold_eps(mut self, eps: f64) -> Self {
        self.manifold.eps = eps;
        self
    }

    /// With the snapping tolerance `tol` (a fraction of the bounding-box diagonal).
    pub fn with_snap_tol(mut self, tol: f64) -> Self {
        self.snap_tol = tol;
        self
    }
}
