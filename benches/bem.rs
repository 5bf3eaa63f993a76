//! `cargo bench --bench bem`: assembly of the boundary-element matrices of the Steklov
//! operator (`bem::layer_potentials`, both the single- and double-layer matrix) on a
//! circle of N elements, N = 1,000 and 5,000, with 1 and 2 threads. The dense LU solve
//! and the eigenpairs run in LAPACK from Python: `python benches/operators_bench.py
//! --only bem` times the whole Steklov operator.

use std::time::Duration;

use alphacontours::bem::layer_potentials;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

fn circle(n: usize) -> (Vec<[f64; 2]>, Vec<usize>, Vec<[f64; 2]>) {
    let nodes: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let t = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            [0.2 * t.cos(), 0.2 * t.sin()]
        })
        .collect();
    let end: Vec<usize> = (0..n).map(|k| (k + 1) % n).collect();
    let mid = (0..n)
        .map(|k| {
            let (a, b) = (nodes[k], nodes[end[k]]);
            [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]
        })
        .collect();
    (nodes, end, mid)
}

fn assembly(c: &mut Criterion) {
    let mut g = c.benchmark_group("bem_layer_potentials");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_millis(300));
    for n in [1_000usize, 5_000] {
        let (nodes, end, mid) = circle(n);
        for threads in [1usize, 2] {
            g.bench_function(
                BenchmarkId::new(format!("{threads} thread(s)"), format!("{n} elements")),
                |b| b.iter(|| layer_potentials(&nodes, &end, &mid, true, threads).unwrap()),
            );
        }
    }
    g.finish();
}

criterion_group!(benches, assembly);
criterion_main!(benches);
