//! # alphacontours (Rust core)
//!
//! The sketch shape of a vector sketch, after Myronova, Neveu and Bessmeltsev,
//! "Differential Operators on Sketches via Alpha Contours" (ACM TOG 2023).
//!
//! This crate is a plain Rust library: no Python types appear outside `python` (built
//! only with the `python` feature, by maturin). The pipeline stages ([`stage::Stage`]) are
//! one module each, named as the stage, in the order they run:
//!
//! 1. [`preprocess`]: validate, merge, split at sharp angles and self-intersections,
//!    resample by arc length;
//! 2. [`alpha`]: the automatic alpha of the original code;
//! 3. [`intersections`]: segment grid and R-tree indexes; crossings, ray casts, and the
//!    insertion of every stroke-stroke intersection as a sample of both strokes;
//! 4. [`snap`]: merging near-coincident vertices, inserting vertices into nearby segments;
//! 5. [`gaps`]: the gap segments of the Sketch Complex;
//! 6. [`arrangement`]: the planar arrangement of strokes and gap segments (a constrained
//!    Delaunay triangulation from spade) and its faces;
//! 7. [`ball`]: the empty-ball (maximum inscribed circle) test of every face;
//! 8. [`contours`]: the boundary cycles of the union of interior faces and strokes;
//! 9. [`manifold`]: the manifold fix of those cycles.
//!
//! [`pipeline`] runs them, timed (orchestration only). Below the stages: [`options`] (the
//! option types, [`ShapeOptions`] with its presets), [`shape`] (the result types),
//! [`stage`] (the stage list), [`frame`] (the local frame and the way back), [`error`]
//! (typed kinds), [`tolerance`] (every tolerance and the snapping policy), [`parallel`]
//! (thread counts and chunked loops),
//! [`geom`] (points, exact predicates) and [`spatial`] (point hashing and grids). Beside
//! the pipeline: [`io`] reads SVG, `.scap` and the original code's `.m` files into
//! [`geom::Stroke`]s, [`validate`] checks the output invariants (simple, disjoint
//! contours; containment), [`mesh`] triangulates a shape with every stroke sample as a
//! vertex (the Python package's `mesh` module), [`operators`] builds the intrinsic
//! Delaunay Laplacian of such a mesh (the package's default Laplacian), and [`bem`] assembles the
//! boundary-element matrices of the Steklov operator (the Python package's `steklov`
//! module). See `docs/architecture.md`.

pub mod alpha;
pub mod arrangement;
pub mod ball;
pub mod bem;
pub mod connectivity;
pub mod contours;
pub mod error;
pub mod frame;
pub mod gaps;
pub mod geom;
pub mod intersections;
pub mod io;
pub mod manifold;
pub mod memory;
pub mod mesh;
mod nearest;
pub mod operators;
pub mod options;
pub mod parallel;
pub mod pipeline;
pub mod preprocess;
pub mod shape;
pub mod snap;
pub mod sparse;
pub mod spatial;
pub mod stage;
pub mod tolerance;
pub mod triangulation;
pub mod validate;

#[cfg(test)]
mod test_support;

#[cfg(feature = "python")]
mod python;

pub use error::{Error, ErrorKind, Result};
pub use geom::{Point, Polyline, Stroke};
pub use options::{PreprocessOptions, ShapeOptions, Step};
pub use pipeline::{alpha_contours, alpha_contours_curves, alpha_contours_from_curves};
pub use shape::{Contour, SketchShape};
pub use stage::Stage;

/// The global allocator of everything linked with this crate (the Python extension, the
/// tests and the benchmarks): mimalloc, which the stages' many small, short-lived vectors
/// (candidate lists, face walks, R-tree nodes) favour. Feature `mimalloc` (default).
#[cfg(feature = "mimalloc")]
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
