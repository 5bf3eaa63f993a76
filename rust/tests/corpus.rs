//! End-to-end checks of the sketch shape on the shared corpus (`../shared`, skipped when
//! absent): the invariants on every sketch, and agreement with the original code's
//! published results on its own preprocessed curves.

use std::path::{Path, PathBuf};

use alphacontours::geom::{bbox_diagonal, Polyline};
use alphacontours::intersections::insert_intersections;
use alphacontours::io::matlab::read_curves_m;
use alphacontours::validate::validate;
use alphacontours::{alpha_contours_curves, ShapeOptions};

fn shared() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared");
    if p.join("sketches").is_dir() {
        Some(p)
    } else {
        eprintln!("../shared is absent: corpus test skipped");
        None
    }
}

fn curves_m(path: &Path) -> Vec<Polyline> {
    read_curves_m(path)
        .unwrap()
        .into_iter()
        .map(|s| s.to_polyline())
        .collect()
}

/// The three reference runs shipped with the paper's data: our shape at the same alpha
/// on the same curves, against the area the original binary reported.
#[test]
fn reference_curves_match_the_original_area() {
    let Some(sh) = shared() else { return };
    let dir = sh.join("sketches/alphacontours-paper");
    // (stem, alpha, original area = exterior - holes, from reference/original_cpp/SUMMARY.md)
    let cases = [
        ("Letter_A", 4.730351370021024, 11281.463),
        ("Flower_fig4", 14.44072616245186, 38372.067),
        ("Toucan", 13.755593, 49305.047),
    ];
    for (stem, alpha, area_orig) in cases {
        let curves = insert_intersections(&curves_m(&dir.join(format!("{stem}_curves.m"))));
        let t = std::time::Instant::now();
        let s = alpha_contours_curves(curves, alpha, &ShapeOptions::default()).unwrap();
        let dt = t.elapsed().as_secs_f64();
        eprintln!("{stem} timings: {:?}", s.timings);
        let tol = 1e-9 * bbox_diagonal(&s.strokes);
        let rep = validate(&s.contours, &s.strokes, tol);
        let rel = (s.area - area_orig) / area_orig;
        eprintln!(
            "{stem}: area {:.3} vs original {area_orig:.3} ({:+.2}%), {} contours, {} gaps, {:.3} s",
            s.area,
            100.0 * rel,
            s.contours.len(),
            s.gap_segments.len(),
            dt
        );
        assert!(rep.is_valid(), "{stem}: {}", rep.summary());
        assert!(
            rel.abs() < 0.05,
            "{stem}: area differs by {:.1}%",
            100.0 * rel
        );
    }
}

fn corpus_files(sh: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for dir in ["alphacontours-paper", "strokestrip-examples", "tu-berlin"] {
        let Ok(rd) = std::fs::read_dir(sh.join("sketches").join(dir)) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if matches!(p.extension().and_then(|s| s.to_str()), Some("svg" | "scap")) {
                v.push(p);
            }
        }
    }
    v.sort();
    v
}

/// Containment, simplicity and disjointness on every corpus sketch, with the default
/// (paper) options, at the given step.
fn check_corpus(step: alphacontours::preprocess::Step) {
    let Some(sh) = shared() else { return };
    let files = corpus_files(&sh);
    assert!(files.len() >= 50, "found only {} corpus files", files.len());
    let mut failures = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let strokes = match alphacontours::io::read_path(f) {
            Ok(s) => s,
            Err(e) => {
                failures.push(format!("{name}: read: {e}"));
                continue;
            }
        };
        let mut opts = ShapeOptions::default();
        opts.preprocess.step = step;
        let t = std::time::Instant::now();
        match alphacontours::alpha_contours(&strokes, &opts) {
            Ok(s) => {
                let dt = t.elapsed().as_secs_f64();
                let tol = 1e-9 * bbox_diagonal(&s.strokes);
                let rep = validate(&s.contours, &s.strokes, tol);
                let n: usize = s.strokes.iter().map(|c| c.len()).sum();
                eprintln!(
                    "{name:45} samples {n:6} alpha {:9.4} contours {:4} area {:12.1} {:.3} s {}",
                    s.alpha,
                    s.contours.len(),
                    s.area,
                    dt,
                    if rep.is_valid() {
                        "ok".to_string()
                    } else {
                        rep.summary()
                    }
                );
                if !rep.is_valid() {
                    failures.push(format!("{name}: {}", rep.summary()));
                }
            }
            Err(e) => failures.push(format!("{name}: {e}")),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} sketches failed:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
}

#[test]
fn corpus_invariants_default_step() {
    check_corpus(alphacontours::preprocess::Step::default());
}
