//! # alphacontours (Rust core)
//!
//! The sketch shape of a vector sketch, after Myronova, Neveu and Bessmeltsev,
//! "Differential Operators on Sketches via Alpha Contours" (ACM TOG 2023).
//!
//! This crate is a plain Rust library: no Python types appear outside [`python`] (built
//! only with the `python` feature, by maturin). The pipeline stages are one module each,
//! in the order they run:
//!
//! 1. [`io`]: read SVG, `.scap`, the original code's `.m` files into [`geom::Stroke`]s;
//! 2. [`preprocess`]: validate, merge, split at sharp angles and self-intersections,
//!    resample by arc length;
//! 3. [`intersect`]: an R-tree of stroke segments; crossings, ray casts, and insertion of
//!    every stroke-stroke intersection as a sample of both strokes;
//! 4. [`alpha`]: the automatic alpha of the original code;
//! 5. [`gaps`]: the gap segments of the Sketch Complex;
//! 6. [`arrangement`]: the planar arrangement of strokes and gap segments (a constrained
//!    Delaunay triangulation from spade) and its faces;
//! 7. [`ball`]: the empty-ball (maximum inscribed circle) test of every face;
//! 8. [`contours`]: the boundary of the union of interior faces and the manifold fix;
//! 9. [`pipeline`]: all of the above, timed;
//! 10. [`validate`]: checks of the output invariants (simple, disjoint contours; containment);
//!
//! and [`spatial`]: a fast hasher for point keys and a uniform point grid, shared by the
//! stages. Outside the pipeline, [`bem`] assembles the boundary-element matrices of the
//! Steklov operator (the Python package's `steklov` module).

pub mod alpha;
pub mod arrangement;
pub mod ball;
pub mod bem;
pub mod contours;
pub mod error;
pub mod gaps;
pub mod geom;
pub mod intersect;
pub mod io;
pub mod memory;
pub mod pipeline;
pub mod preprocess;
pub mod snap;
pub mod spatial;
pub mod validate;

#[cfg(feature = "python")]
mod python;

pub use error::{Error, Result};
pub use geom::{Point, Polyline, Stroke};

/// The global allocator of everything linked with this crate (the Python extension, the
/// tests and the benchmarks): mimalloc, which the stages' many small, short-lived vectors
/// (candidate lists, face walks, R-tree nodes) favour. Feature `mimalloc` (default).
#[cfg(feature = "mimalloc")]
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
