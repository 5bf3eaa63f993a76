//! Preprocessing benchmark: `preprocess` (with intersection insertion) and
//! `automatic_alpha`, on the largest corpus sketch (`Art_freeform_DR_05_norm_full.svg`:
//! 1796 strokes, 826k points after SVG flattening) when `../shared` is present, and always
//! on a generated sketch of ~40k samples.
//!
//! Cases: the default options at the paper's step (0.5% of the diagonal) and at step 4,
//! and [`PreprocessOptions::original`] at step 4 (the original script's rules, the same
//! output as before the default changed: the like-for-like speed comparison).
//!
//! `cargo bench --bench preprocess` (`-- DR_05` for the corpus cases only)

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

use alphacontours::alpha::automatic_alpha;
use alphacontours::geom::{Point, Stroke};
use alphacontours::preprocess::{preprocess, PreprocessOptions, Step};

/// Tiny deterministic PRNG (xorshift64*).
struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random wiggly strokes and hatching in a 1000 x 1000 square, ~2 units between samples
/// (like the original's `svg_to_matlab` output): about 40k samples.
fn generated_sketch() -> Vec<Stroke> {
    let mut rng = Rng(0x1234_5678_9ABC_DEF1);
    let mut strokes = Vec::new();
    // 300 wiggly strokes of ~100 samples
    for _ in 0..300 {
        let mut p: Point = [rng.f() * 1000.0, rng.f() * 1000.0];
        let mut heading = rng.f() * std::f64::consts::TAU;
        let mut pts = vec![p];
        for _ in 0..100 {
            heading += (rng.f() - 0.5) * 0.4;
            p = [p[0] + 2.0 * heading.cos(), p[1] + 2.0 * heading.sin()];
            pts.push(p);
        }
        strokes.push(Stroke::open(pts));
    }
    // 100 hatching lines of ~100 samples, slightly jittered
    for k in 0..100 {
        let y0 = 200.0 + k as f64 * 6.0;
        let pts = (0..100)
            .map(|i| {
                [
                    300.0 + i as f64 * 2.0 + rng.f() * 0.1,
                    y0 + i as f64 * 0.7 + rng.f() * 0.1,
                ]
            })
            .collect();
        strokes.push(Stroke::open(pts));
    }
    strokes
}

/// The original script's options at step 4.
fn original_opts() -> PreprocessOptions {
    PreprocessOptions::original(4.0)
}

fn run(c: &mut Criterion, name: &str, strokes: &[Stroke], step: Step) {
    let opts = PreprocessOptions {
        step,
        ..Default::default()
    };
    run_with(c, name, strokes, opts)
}

fn run_with(c: &mut Criterion, name: &str, strokes: &[Stroke], opts: PreprocessOptions) {
    let samples: usize = strokes.iter().map(|s| s.points.len()).sum();
    let pre = preprocess(strokes, &opts).expect("preprocess");
    let no_ins = PreprocessOptions {
        insert_intersections: false,
        ..opts.clone()
    };
    let curves = preprocess(strokes, &no_ins).expect("preprocess").curves;
    let out_samples: usize = pre.curves.iter().map(|c| c.len()).sum();
    eprintln!(
        "{name}: {} strokes, {samples} samples -> {} curves, {out_samples} samples (step {:.3}), alpha {:.4}",
        strokes.len(),
        pre.curves.len(),
        pre.step,
        automatic_alpha(&curves)
    );
    let mut g = c.benchmark_group(name);
    g.sample_size(10);
    g.bench_function("preprocess", |b| {
        b.iter(|| preprocess(strokes, &opts).expect("preprocess"))
    });
    g.bench_function("automatic_alpha", |b| b.iter(|| automatic_alpha(&curves)));
    g.bench_function("insert_intersections", |b| b.iter(|| crate_insert(&curves)));
    g.bench_function("preprocess+alpha+insert", |b| {
        b.iter(|| {
            let c = preprocess(strokes, &no_ins).expect("preprocess").curves;
            let a = automatic_alpha(&c);
            (crate_insert(&c), a)
        })
    });
    g.finish();
}

fn crate_insert(c: &[alphacontours::geom::Polyline]) -> usize {
    alphacontours::intersections::insert_intersections(c).len()
}

fn bench(c: &mut Criterion) {
    let corpus = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/sketches/alphacontours-paper/Art_freeform_DR_05_norm_full.svg"
    ));
    if corpus.is_file() {
        match alphacontours::io::svg::read_svg(corpus) {
            Ok(strokes) => {
                run(c, "DR_05_step4", &strokes, Step::Absolute(4.0));
                run(c, "DR_05_default", &strokes, Step::default());
                // (The original ignores `closed`: the same as open strokes.)
                let open: Vec<Stroke> = strokes
                    .iter()
                    .map(|s| Stroke {
                        closed: false,
                        ..s.clone()
                    })
                    .collect();
                run_with(c, "DR_05_original4", &open, original_opts());
            }
            Err(e) => eprintln!(
                "note: cannot read {}: {e}; corpus case skipped",
                corpus.display()
            ),
        }
    } else {
        eprintln!("note: {} not found; corpus case skipped", corpus.display());
    }
    run(c, "generated_40k", &generated_sketch(), Step::Absolute(4.0));
}

criterion_group!(benches, bench);
criterion_main!(benches);
