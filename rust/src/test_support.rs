//! Helpers shared by the unit tests of several stages (compiled only for `cargo test`).

use crate::geom::{Point, Polyline};

/// The straight polyline from `a` to `b` with `n` equal segments (`n + 1` samples).
pub(crate) fn line(a: Point, b: Point, n: usize) -> Polyline {
    (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
        })
        .collect()
}
