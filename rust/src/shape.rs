//! The result types of the pipeline: a [`Contour`] and the [`SketchShape`].

use crate::geom::{add, Point, Polyline};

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
    /// The alpha radius used (sketch units).
    pub alpha: f64,
    /// Absolute resampling step used (sketch units; NaN when the curves were given as
    /// preprocessed).
    pub step: f64,
    /// The preprocessed strokes (with intersection samples) the shape was built on.
    pub strokes: Vec<Polyline>,
    /// The contours, in the order of [`canonical_order`].
    pub contours: Vec<Contour>,
    pub gap_segments: Vec<[Point; 2]>,
    /// Exterior areas minus hole areas (square sketch units).
    pub area: f64,
    /// Seconds per stage (named by [`crate::stage::Stage::as_str`]), in order; the last
    /// entry is `("total", ...)`.
    pub timings: Vec<(&'static str, f64)>,
    /// Notes from preprocessing (dropped strokes, ...).
    pub warnings: Vec<String>,
    /// Load-independent work counts (named; [`crate::gaps::GapWork::entries`] and
    /// `alpha_used_bits`, the radius the stages ran at as `f64::to_bits`).
    pub work: Vec<(&'static str, u64)>,
}

impl SketchShape {
    /// Translate every point of the shape (strokes, contours, gap segments) by `v`.
    pub fn translate(&mut self, v: Point) {
        if v == [0.0, 0.0] {
            return;
        }
        let mv = |p: &mut Point| *p = add(*p, v);
        self.strokes.iter_mut().flatten().for_each(mv);
        self.contours
            .iter_mut()
            .flat_map(|c| c.points.iter_mut())
            .for_each(mv);
        self.gap_segments.iter_mut().flatten().for_each(mv);
    }
}

/// Put `contours` in a canonical order, independent of the internal numbering of the
/// triangulation: each starts at its lexicographically smallest `(x, y)` vertex (the
/// orientation is kept) and the contours are sorted by that vertex. An exterior contour
/// then comes before the holes it contains (a hole's leftmost vertex has the exterior's
/// boundary to its left).
pub fn canonical_order(contours: &mut [Contour]) {
    let lex = |a: &Point, b: &Point| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1]));
    for c in contours.iter_mut() {
        if let Some((k, _)) = c.points.iter().enumerate().min_by(|a, b| lex(a.1, b.1)) {
            c.points.rotate_left(k);
        }
    }
    contours.sort_by(|a, b| match (a.points.first(), b.points.first()) {
        (Some(p), Some(q)) => lex(p, q),
        _ => a.points.len().cmp(&b.points.len()),
    });
}
