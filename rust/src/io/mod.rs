//! Sketch readers. Each returns the strokes of a file as [`Stroke`]s in the file's own
//! coordinates (SVG: y down, every transform applied).

use crate::geom::Stroke;
use crate::Result;

pub mod matlab;
pub mod scap;
pub mod svg;

/// Read a sketch file, choosing the reader by the file name's suffix
/// (`.svg`, `.scap`, `_curves.m`, `.m`).
pub fn read_path(path: &std::path::Path) -> Result<Vec<Stroke>> {
    let _ = path;
    Err(crate::Error::stage("io", "read_path is not implemented yet"))
}
