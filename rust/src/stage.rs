//! The stages of the pipeline, in the order they run, and the record of the stage the
//! calling thread is in (to name the stage of a failure or a panic).
//!
//! [`Stage::as_str`] is the one spelling of a stage everywhere: the module that
//! implements it (`crate::<name>`), the keys of [`crate::shape::SketchShape::timings`]
//! (and of the `timings` object of the JSON output), the `stage` of errors, and the
//! Python package's `STAGES`.

use std::cell::Cell;
use std::fmt;
use std::time::Instant;

/// A stage of the pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Stage {
    /// Validation, merging, splitting and resampling of the strokes ([`crate::preprocess`]).
    Preprocess,
    /// The automatic alpha ([`crate::alpha`]).
    Alpha,
    /// The insertion of every stroke-stroke intersection ([`crate::intersections`]).
    Intersections,
    /// The snapping of near-coincident vertices ([`crate::snap`]).
    Snap,
    /// The gap segments ([`crate::gaps`]).
    Gaps,
    /// The planar arrangement of strokes and gap segments ([`crate::arrangement`]).
    Arrangement,
    /// The empty-ball test of every face ([`crate::ball`]).
    Ball,
    /// The boundary cycles of the shape ([`crate::contours`]).
    Contours,
    /// The manifold fix of the cycles ([`crate::manifold`]).
    Manifold,
}

impl Stage {
    /// Every stage, in the order the pipeline runs them.
    pub const ALL: [Stage; 9] = [
        Stage::Preprocess,
        Stage::Alpha,
        Stage::Intersections,
        Stage::Snap,
        Stage::Gaps,
        Stage::Arrangement,
        Stage::Ball,
        Stage::Contours,
        Stage::Manifold,
    ];

    /// The stage's name: its module's, its timing key's, its errors'.
    pub const fn as_str(self) -> &'static str {
        match self {
            Stage::Preprocess => "preprocess",
            Stage::Alpha => "alpha",
            Stage::Intersections => "intersections",
            Stage::Snap => "snap",
            Stage::Gaps => "gaps",
            Stage::Arrangement => "arrangement",
            Stage::Ball => "ball",
            Stage::Contours => "contours",
            Stage::Manifold => "manifold",
        }
    }

    /// The stage named `name` (see [`Stage::as_str`]).
    pub fn from_name(name: &str) -> Option<Stage> {
        Stage::ALL.into_iter().find(|s| s.as_str() == name)
    }

    /// Record that the calling thread enters this stage (read back by
    /// [`current_stage`], e.g. to name the stage of a panic).
    pub fn enter(self) {
        CURRENT_STAGE.with(|s| s.set(Some(self)));
    }
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The names of [`Stage::ALL`], in order.
pub const STAGES: [&str; 9] = {
    let mut names = [""; 9];
    let mut i = 0;
    while i < 9 {
        names[i] = Stage::ALL[i].as_str();
        i += 1;
    }
    names
};

thread_local! {
    static CURRENT_STAGE: Cell<Option<Stage>> = const { Cell::new(None) };
}

/// The pipeline stage the calling thread entered last (`None` before any), for error
/// reports: after a panic inside [`crate::pipeline::alpha_contours`] it names the stage
/// that panicked.
pub fn current_stage() -> Option<Stage> {
    CURRENT_STAGE.with(|s| s.get())
}

/// Forget the stage recorded by the calling thread (before a new call).
pub fn reset_stage() {
    CURRENT_STAGE.with(|s| s.set(None));
}

/// The seconds spent per stage, lap after lap.
pub(crate) struct Clock {
    last: Instant,
    pub(crate) laps: Vec<(&'static str, f64)>,
}

impl Clock {
    pub(crate) fn new() -> Self {
        Clock {
            last: Instant::now(),
            laps: Vec::new(),
        }
    }

    /// Record the time since the last lap (or the start) as `stage`'s.
    pub(crate) fn lap(&mut self, stage: Stage) {
        let now = Instant::now();
        self.laps
            .push((stage.as_str(), (now - self.last).as_secs_f64()));
        self.last = now;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_in_order() {
        for (i, s) in Stage::ALL.into_iter().enumerate() {
            assert_eq!(Stage::from_name(s.as_str()), Some(s));
            assert_eq!(STAGES[i], s.as_str());
            assert_eq!(s.to_string(), s.as_str());
        }
        assert!(Stage::ALL.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(Stage::from_name("intersect"), None);
    }
}
