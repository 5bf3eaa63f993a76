//! Reference test against the original code's own files: `X.m` (the raw sketch) through
//! our preprocessing must give the original `X_curves.m` (the MATLAB script's output, the
//! input of the C++ binary), and the automatic alpha of those curves must be the
//! original C++ value.
//!
//! The shared data folder (`../shared` next to the checkout) is optional: without it the
//! tests print a note and pass.

use std::path::{Path, PathBuf};

use alphacontours::alpha::{alpha_stats, automatic_alpha};
use alphacontours::geom::{Polyline, Stroke};
use alphacontours::io::matlab::{read_curves_m, read_m};
use alphacontours::preprocess::{preprocess, PreprocessOptions, Step};

fn shared_dir() -> Option<PathBuf> {
    let d = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/sketches/alphacontours-paper"
    ));
    if d.is_dir() {
        Some(d.to_path_buf())
    } else {
        eprintln!("note: {} not found, reference test skipped", d.display());
        None
    }
}

fn reference_curves(dir: &Path, name: &str) -> Vec<Polyline> {
    read_curves_m(&dir.join(format!("{name}_curves.m")))
        .expect("reference _curves.m")
        .into_iter()
        .map(|s| s.points)
        .collect()
}

/// Preprocess `X.m` like the original script (`contour_cpp.m`): 4-unit step, no
/// intersection insertion (the C++ code does it itself), and every stroke taken as open
/// (the script discards `openCurve`).
fn our_curves(dir: &Path, name: &str) -> Vec<Polyline> {
    let strokes: Vec<Stroke> = read_m(&dir.join(format!("{name}.m")))
        .expect("X.m")
        .into_iter()
        .map(|s| Stroke { closed: false, ..s })
        .collect();
    let opts = PreprocessOptions {
        step: Step::Absolute(4.0),
        insert_intersections: false,
        ..Default::default()
    };
    preprocess(&strokes, &opts).expect("preprocess").curves
}

fn check_same(name: &str, raw_count: usize, expected_count: usize) {
    let Some(dir) = shared_dir() else { return };
    let raw = read_m(&dir.join(format!("{name}.m"))).expect("X.m");
    assert_eq!(raw.len(), raw_count, "{name}: strokes in X.m");
    let ours = our_curves(&dir, name);
    let reference = reference_curves(&dir, name);
    assert_eq!(
        reference.len(),
        expected_count,
        "{name}: curves in X_curves.m"
    );
    assert_eq!(ours.len(), reference.len(), "{name}: curve count");
    let mut max_diff: f64 = 0.0;
    for (i, (a, b)) in ours.iter().zip(&reference).enumerate() {
        assert_eq!(a.len(), b.len(), "{name}: curve {} point count", i + 1);
        for (p, q) in a.iter().zip(b) {
            max_diff = max_diff.max((p[0] - q[0]).abs()).max((p[1] - q[1]).abs());
        }
    }
    eprintln!(
        "{name}: {} curves, max coordinate difference {max_diff:e}",
        ours.len()
    );
    assert!(
        max_diff <= 1e-9,
        "{name}: max coordinate difference {max_diff:e}"
    );
}

#[test]
fn letter_a_curves() {
    check_same("Letter_A", 340, 231);
}

#[test]
fn flower_fig4_curves() {
    check_same("Flower_fig4", 41, 41);
}

#[test]
fn toucan_curves() {
    check_same("Toucan", 292, 327);
}

fn check_alpha(name: &str, expected: f64, rel: f64) {
    let Some(dir) = shared_dir() else { return };
    let curves = reference_curves(&dir, name);
    let s = alpha_stats(&curves);
    let a = automatic_alpha(&curves);
    assert_eq!(a, s.alpha);
    eprintln!(
        "{name}: alpha {a:.15} (max spacing {}, mean normal distance {}, {} hits)",
        s.max_spacing, s.mean_normal_distance, s.hits
    );
    assert!(
        ((a - expected) / expected).abs() <= rel,
        "{name}: alpha {a} vs {expected}"
    );
}

#[test]
fn letter_a_alpha() {
    check_alpha("Letter_A", 4.730351370021024, 1e-9);
}

#[test]
fn flower_fig4_alpha() {
    check_alpha("Flower_fig4", 14.44072616245186, 1e-9);
}

#[test]
fn toucan_alpha() {
    // The contours file records the explicit alpha 13.755593 = 2 x the automatic 6.8778.
    check_alpha("Toucan", 6.8778, 1e-4);
}
