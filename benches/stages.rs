//! `cargo bench --bench stages`: time of every pipeline stage on corpus sketches (when
//! `../shared` is present) and on generated sketches, so a profile shows where time goes.
//!
//! Stages: preprocess (validation, merge, splits, resampling), intersections (insertion of
//! every stroke-stroke crossing), alpha (automatic alpha), gaps (gap segments), arrangement
//! (noding + constrained Delaunay triangulation + faces), ball (empty-ball test), contours
//! (boundary walk + manifold fix), and the whole pipeline.

use std::path::{Path, PathBuf};
use std::time::Duration;

use alphacontours::alpha::automatic_alpha;
use alphacontours::arrangement::Arrangement;
use alphacontours::ball::empty_ball_test;
use alphacontours::contours::boundary_cycles;
use alphacontours::gaps::gap_segments;
use alphacontours::geom::{bbox_diagonal, Polyline, Stroke};
use alphacontours::intersections::insert_intersections;
use alphacontours::manifold::manifold_fix;
use alphacontours::options::{BallDistance, GapRule, GapTargets};
use alphacontours::preprocess::{preprocess, PreprocessOptions};
use alphacontours::snap::snap_curves;
use alphacontours::{alpha_contours, alpha_contours_from_curves, ShapeOptions};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

/// A deterministic generated sketch: `n_strokes` wiggly open strokes and a block of
/// hatching in a square of side `size`.
pub fn generated_sketch(n_strokes: usize, size: f64, seed: u64) -> Vec<Stroke> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut rnd = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64) / ((1u64 << 53) as f64)
    };
    let mut out = Vec::with_capacity(n_strokes);
    for k in 0..n_strokes {
        let mut pts = Vec::new();
        if k % 3 == 0 {
            // hatching line across a cell
            let (cx, cy) = (rnd() * size, rnd() * size);
            let len = size * (0.02 + 0.03 * rnd());
            for i in 0..=20 {
                let t = i as f64 / 20.0;
                pts.push([cx + t * len, cy + t * len * 0.6 + 0.3 * rnd()]);
            }
        } else {
            let (mut x, mut y) = (rnd() * size, rnd() * size);
            let mut a = rnd() * std::f64::consts::TAU;
            for _ in 0..60 {
                pts.push([x, y]);
                a += 0.3 * (rnd() - 0.5);
                x += 0.004 * size * a.cos();
                y += 0.004 * size * a.sin();
            }
        }
        out.push(Stroke::open(pts));
    }
    out
}

struct Prepared {
    name: String,
    strokes: Vec<Stroke>,
    curves: Vec<Polyline>,
    noded: Vec<Polyline>,
    alpha: f64,
}

fn prepare(name: &str, strokes: Vec<Stroke>) -> Prepared {
    let popts = PreprocessOptions {
        insert_intersections: false,
        ..Default::default()
    };
    let curves = preprocess(&strokes, &popts).unwrap().curves;
    let alpha = automatic_alpha(&curves);
    let mut noded = insert_intersections(&curves);
    let diag = bbox_diagonal(&noded);
    snap_curves(&mut noded, 1e-9 * diag);
    Prepared {
        name: name.to_string(),
        strokes,
        curves,
        noded,
        alpha,
    }
}

/// The shared data directory: `ALPHACONTOURS_SHARED`, else `../shared` next to the checkout.
fn shared_dir() -> PathBuf {
    std::env::var_os("ALPHACONTOURS_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared"))
}

fn inputs() -> Vec<Prepared> {
    let mut v = Vec::new();
    let shared = shared_dir().join("sketches/alphacontours-paper");
    for f in [
        "Art_freeform_DR_05_norm_full.svg",
        "Toucan.svg",
        "Letter_A.svg",
    ] {
        let p = shared.join(f);
        if let Ok(s) = alphacontours::io::read_path(&p) {
            v.push(prepare(f, s));
        }
    }
    if v.is_empty() {
        eprintln!("../shared is absent: benchmarking generated sketches only");
    }
    v.push(prepare(
        "generated_2k_strokes",
        generated_sketch(2000, 2000.0, 7),
    ));
    v
}

fn stages(c: &mut Criterion) {
    let mut g = c.benchmark_group("stage");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    for p in inputs() {
        let n: usize = p.noded.iter().map(|c| c.len()).sum();
        let id = |stage: &str| BenchmarkId::new(stage, format!("{} ({n} samples)", p.name));
        let opts = ShapeOptions::default();
        g.bench_function(id("preprocess"), |b| {
            b.iter(|| {
                preprocess(
                    &p.strokes,
                    &PreprocessOptions {
                        insert_intersections: false,
                        ..Default::default()
                    },
                )
                .unwrap()
            })
        });
        g.bench_function(id("intersections"), |b| {
            b.iter(|| insert_intersections(&p.curves))
        });
        g.bench_function(id("alpha"), |b| b.iter(|| automatic_alpha(&p.curves)));
        g.bench_function(id("gaps"), |b| {
            b.iter(|| {
                gap_segments(
                    &p.noded,
                    p.alpha,
                    GapRule::PerComponent,
                    GapTargets::Continuous,
                )
            })
        });
        let gaps = gap_segments(
            &p.noded,
            p.alpha,
            GapRule::PerComponent,
            GapTargets::Continuous,
        );
        let tol = 1e-9 * bbox_diagonal(&p.noded);
        g.bench_function(id("arrangement"), |b| {
            b.iter(|| Arrangement::build_noded(&p.noded, &gaps, tol).unwrap())
        });
        let arr = Arrangement::build_noded(&p.noded, &gaps, tol).unwrap();
        g.bench_function(id("ball"), |b| {
            b.iter(|| empty_ball_test(&arr, p.alpha, BallDistance::Segments).unwrap())
        });
        let t = empty_ball_test(&arr, p.alpha, BallDistance::Segments).unwrap();
        let eps = 1e-5 * bbox_diagonal(&p.noded);
        g.bench_function(id("contours"), |b| {
            b.iter(|| boundary_cycles(&arr, &t.exterior, &p.noded).unwrap())
        });
        let cycles = boundary_cycles(&arr, &t.exterior, &p.noded).unwrap();
        g.bench_function(id("manifold"), |b| {
            b.iter(|| manifold_fix(&arr, &cycles, eps).unwrap())
        });
        g.bench_function(id("pipeline"), |b| {
            b.iter(|| alpha_contours(&p.strokes, &opts).unwrap())
        });
    }
    g.finish();
}

/// Whole pipeline on generated sketches of growing size (10k to 1M samples after
/// preprocessing): `cargo bench --bench stages -- scaling`.
fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("scaling");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_millis(200));
    for n_strokes in [250usize, 2_500, 25_000] {
        // the square grows with the stroke count so that the density stays comparable and
        // the 0.5 % step keeps about 60 samples per stroke
        let size = 2000.0 * (n_strokes as f64 / 2500.0).sqrt();
        let strokes = generated_sketch(n_strokes, size, 11);
        let mut opts = ShapeOptions::default();
        opts.preprocess.step = alphacontours::preprocess::Step::Absolute(size * 0.004 * 0.5);
        // (the largest generated sketch crosses itself more often than the core accepts)
        let shape = match alpha_contours(&strokes, &opts) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("scaling, {n_strokes} strokes: skipped ({e})");
                continue;
            }
        };
        let n: usize = shape.strokes.iter().map(|c| c.len()).sum();
        g.bench_function(BenchmarkId::new("pipeline", format!("{n} samples")), |b| {
            b.iter(|| alpha_contours(&strokes, &opts).unwrap())
        });
    }
    g.finish();
}

/// The original code's preprocessed curves and alpha of a reference sketch
/// (`reference/original_cpp/alphacontours-paper__NAME.json`), if present.
fn reference_curves(name: &str) -> Option<(Vec<Polyline>, f64)> {
    let p = shared_dir()
        .join("reference/original_cpp")
        .join(format!("alphacontours-paper__{name}.json"));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok()?;
    let alpha = v.get("alpha")?.as_f64()?;
    let curves = v
        .get("curves")?
        .as_array()?
        .iter()
        .map(|c| {
            c.as_array()
                .into_iter()
                .flatten()
                .filter_map(|p| Some([p.get(0)?.as_f64()?, p.get(1)?.as_f64()?]))
                .collect()
        })
        .collect();
    Some((curves, alpha))
}

/// Like for like (`benches/delaunay_floor.py`): the original's curves at its alpha, as
/// `alpha_contours(curves, alpha=alpha, preprocess=False)`, stage by stage:
/// `cargo bench --bench stages -- like_for_like`. DR_05 (the densest) and dancer2 (the
/// median sample count of the reference sketches).
fn like_for_like(c: &mut Criterion) {
    let mut g = c.benchmark_group("like_for_like");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    for name in ["Art_freeform_DR_05_norm_full", "dancer2"] {
        let Some((curves, alpha)) = reference_curves(name) else {
            eprintln!("no reference curves for {name}: skipped");
            continue;
        };
        let opts = ShapeOptions {
            alpha: Some(alpha),
            ..Default::default()
        };
        let diag = bbox_diagonal(&curves);
        let tol = 1e-9 * diag;
        // as the pipeline: snapped, intersections inserted, snapped again
        let mut snapped = curves.clone();
        snap_curves(&mut snapped, tol);
        let mut noded = insert_intersections(&snapped);
        snap_curves(&mut noded, tol);
        let n: usize = noded.iter().map(|c| c.len()).sum();
        let id = |stage: &str| BenchmarkId::new(stage, format!("{name} ({n} samples)"));
        g.bench_function(id("intersections"), |b| {
            b.iter(|| insert_intersections(&curves))
        });
        let rule = (GapRule::PerComponent, GapTargets::Continuous);
        g.bench_function(id("gaps"), |b| {
            b.iter(|| gap_segments(&noded, alpha, rule.0, rule.1))
        });
        let gaps = gap_segments(&noded, alpha, rule.0, rule.1);
        g.bench_function(id("arrangement"), |b| {
            b.iter(|| Arrangement::build_noded(&noded, &gaps, tol).unwrap())
        });
        let arr = Arrangement::build_noded(&noded, &gaps, tol).unwrap();
        g.bench_function(id("ball"), |b| {
            b.iter(|| empty_ball_test(&arr, alpha, BallDistance::Segments).unwrap())
        });
        let t = empty_ball_test(&arr, alpha, BallDistance::Segments).unwrap();
        g.bench_function(id("contours"), |b| {
            b.iter(|| boundary_cycles(&arr, &t.exterior, &noded).unwrap())
        });
        let cycles = boundary_cycles(&arr, &t.exterior, &noded).unwrap();
        g.bench_function(id("manifold"), |b| {
            b.iter(|| manifold_fix(&arr, &cycles, 1e-5 * diag).unwrap())
        });
        g.bench_function(id("pipeline"), |b| {
            b.iter(|| alpha_contours_from_curves(curves.clone(), &opts).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, stages, scaling, like_for_like);
criterion_main!(benches);
