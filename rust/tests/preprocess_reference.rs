//! Reference test against the original code's own files: `X.m` (the raw sketch) through
//! our preprocessing must give the original `X_curves.m` (the MATLAB script's output, the
//! input of the C++ binary), and the automatic alpha of those curves must be the
//! original C++ value.
//!
//! The reproduction uses [`PreprocessOptions::original`]; the default (paper) options are
//! checked to keep every drawn stroke of the same sketches.
//!
//! The shared data folder (`../shared` next to the checkout) is optional: without it the
//! tests print a note and pass.

use std::path::{Path, PathBuf};

use alphacontours::alpha::{alpha_stats, automatic_alpha};
use alphacontours::geom::{Polyline, Stroke};
use alphacontours::io::matlab::{read_curves_m, read_m};
use alphacontours::preprocess::{preprocess, PreprocessOptions, Preprocessed, Step};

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

/// Preprocess `X.m` with [`PreprocessOptions::original`] (the original script,
/// `contour_cpp.m`): 4-unit step, every stroke taken as open whatever its `openCurve` flag,
/// no densification, pieces with at most 2 edges dropped (whole short strokes included);
/// intersection insertion off, since `X_curves.m` is the script's output before the C++
/// code inserts them.
fn our_preprocessed(dir: &Path, name: &str) -> Preprocessed {
    let strokes = read_m(&dir.join(format!("{name}.m"))).expect("X.m");
    let opts = PreprocessOptions {
        insert_intersections: false,
        ..PreprocessOptions::original(4.0)
    };
    preprocess(&strokes, &opts).expect("preprocess")
}

fn check_same(name: &str, raw_count: usize, expected_count: usize, expected_warnings: &[&str]) {
    let Some(dir) = shared_dir() else { return };
    let raw = read_m(&dir.join(format!("{name}.m"))).expect("X.m");
    assert_eq!(raw.len(), raw_count, "{name}: strokes in X.m");
    let pre = our_preprocessed(&dir, name);
    // The original drops what it dropped: the same report.
    assert_eq!(pre.warnings, expected_warnings, "{name}: warnings");
    let ours = pre.curves;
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
    // 108 of the 340 strokes have fewer than 4 points: the original drops them whole.
    check_same(
        "Letter_A",
        340,
        231,
        &["sharp-angle split: 112 piece(s) with at most 2 edges dropped (340 curves in, 231 out)"],
    );
}

#[test]
fn flower_fig4_curves() {
    check_same("Flower_fig4", 41, 41, &[]);
}

#[test]
fn toucan_curves() {
    check_same(
        "Toucan",
        292,
        327,
        &["sharp-angle split: 34 piece(s) with at most 2 edges dropped (290 curves in, 326 out)"],
    );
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

/// Largest distance from a raw sample of `strokes` to the nearest sample of `curves`,
/// relative to `step` (brute force over a coarse grid of the output samples).
fn max_raw_distance(strokes: &[Stroke], curves: &[Polyline], step: f64) -> f64 {
    let cell = step;
    let mut grid: std::collections::HashMap<(i64, i64), Vec<[f64; 2]>> = Default::default();
    for p in curves.iter().flatten() {
        let k = ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
        grid.entry(k).or_default().push(*p);
    }
    let mut worst: f64 = 0.0;
    for p in strokes.iter().flat_map(|s| s.points.iter()) {
        let k = ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
        let mut best = f64::INFINITY;
        for dx in -3..=3 {
            for dy in -3..=3 {
                for q in grid.get(&(k.0 + dx, k.1 + dy)).into_iter().flatten() {
                    best = best.min(((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt());
                }
            }
        }
        worst = worst.max(best);
    }
    worst / step
}

/// The default (paper) options keep every drawn stroke: every raw sample is within one
/// step of the preprocessed samples (the only losses are hooks shorter than half a step
/// at sharp turns), and no stroke is dropped whole, while the original loses 108 strokes
/// of Letter_A.
#[test]
fn default_options_keep_every_stroke() {
    let Some(dir) = shared_dir() else { return };
    for name in ["Letter_A", "Flower_fig4", "Toucan"] {
        let raw = read_m(&dir.join(format!("{name}.m"))).expect("X.m");
        for step in [Step::Absolute(4.0), Step::default()] {
            let opts = PreprocessOptions {
                step,
                insert_intersections: false,
                ..PreprocessOptions::default()
            };
            let pre = preprocess(&raw, &opts).expect("preprocess");
            let d = max_raw_distance(&raw, &pre.curves, pre.step);
            eprintln!(
                "{name} {step:?}: {} curves, raw samples within {d:.3} step, {:?}",
                pre.curves.len(),
                pre.warnings
            );
            assert!(d <= 1.0, "{name} {step:?}: a raw sample is {d} steps away");
            assert!(pre
                .warnings
                .iter()
                .all(|w| w.contains("tiny hooks at sharp turns")));
        }
    }
    // The original drops 108 whole strokes of Letter_A (231 curves out of 340 strokes);
    // the default keeps them all (341 curves: one stroke is cut at a sharp turn).
    let raw = read_m(&dir.join("Letter_A.m")).expect("X.m");
    let pre = preprocess(
        &raw,
        &PreprocessOptions {
            step: Step::Absolute(4.0),
            insert_intersections: false,
            ..PreprocessOptions::default()
        },
    )
    .expect("preprocess");
    assert_eq!(pre.curves.len(), 341);
    assert_eq!(our_preprocessed(&dir, "Letter_A").curves.len(), 231);
}
