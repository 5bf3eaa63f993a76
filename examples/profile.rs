//! `cargo run --release --example profile -- SKETCH`: stage timings of one sketch
//! (set ALPHACONTOURS_PROFILE=1 for the sub-stage timings of the arrangement).
fn main() {
    let path = std::env::args().nth(1).expect("usage: profile SKETCH");
    let strokes = alphacontours::io::read_path(std::path::Path::new(&path)).unwrap();
    for _ in 0..2 {
        let s = alphacontours::pipeline::alpha_contours(&strokes, &Default::default()).unwrap();
        let n: usize = s.strokes.iter().map(|c| c.len()).sum();
        println!(
            "{n} samples, {} gaps, {} contours",
            s.gap_segments.len(),
            s.contours.len()
        );
        for (k, v) in &s.timings {
            println!("  {k:14} {v:.4}");
        }
    }
}
