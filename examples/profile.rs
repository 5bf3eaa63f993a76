//! `cargo run --release --example profile -- SKETCH [ALPHA]`: stage timings of one sketch
//! (set ALPHACONTOURS_PROFILE=1 for the sub-stage timings of the arrangement and the
//! empty-ball test). A `*_curves.m` file is taken as already preprocessed curves (as
//! `preprocess=False` in Python: only the intersections are inserted), at `ALPHA` when
//! given (the automatic alpha otherwise). Set WORK=1 to print the work counts too.
use alphacontours::{alpha_contours, alpha_contours_from_curves, ShapeOptions};

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("usage: profile SKETCH [ALPHA]");
    let alpha: Option<f64> = args.next().map(|a| a.parse().expect("ALPHA: a number"));
    let strokes = alphacontours::io::read_path(std::path::Path::new(&path)).unwrap();
    let opts = ShapeOptions {
        alpha,
        ..Default::default()
    };
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(2);
    for _ in 0..reps {
        let s = if path.ends_with("_curves.m") {
            let curves = strokes.iter().map(|s| s.points.clone()).collect();
            alpha_contours_from_curves(curves, &opts).unwrap()
        } else {
            alpha_contours(&strokes, &opts).unwrap()
        };
        let n: usize = s.strokes.iter().map(|c| c.len()).sum();
        // a digest of the exact output, to compare runs bit for bit
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |v: u64| h = (h ^ v).wrapping_mul(0x0000_0100_0000_01b3);
        for c in &s.contours {
            eat(c.exterior as u64);
            for p in &c.points {
                eat(p[0].to_bits());
                eat(p[1].to_bits());
            }
        }
        println!(
            "{n} samples, {} gaps, {} contours, area {:.6}, digest {h:016x}",
            s.gap_segments.len(),
            s.contours.len(),
            s.area
        );
        for (k, v) in &s.timings {
            println!("  {k:14} {v:.4}");
        }
        if std::env::var_os("WORK").is_some() {
            for (k, v) in &s.work {
                println!("  {k:24} {v}");
            }
        }
    }
}
