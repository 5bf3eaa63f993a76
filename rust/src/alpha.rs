//! Automatic alpha. (API fixed; implementation in progress.)

use crate::geom::Polyline;

/// The original code's automatic alpha for preprocessed `curves` (before intersection
/// points are inserted).
pub fn automatic_alpha(curves: &[Polyline]) -> f64 {
    let _ = curves;
    f64::NAN
}
