//! Evolution to time t (cost independent of t) and trajectory steps (about one FFT each),
//! against one product with Φ in the same run.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use lambdacirc::dynamics::{self, Trajectory};
use lambdacirc::{presets, Complex64, Op};
use std::hint::black_box;
use std::time::Duration;

fn start(n: usize) -> Vec<Complex64> {
    (0..n)
        .map(|k| Complex64::new((k as f64 * 0.7).sin(), (k as f64 * 1.3).cos()))
        .collect()
}

fn evolve_vs_t(c: &mut Criterion) {
    let n = 4096;
    let op = presets::darboux(n, Complex64::new(0.0, 1.0)).unwrap();
    let p0 = start(n);
    let mut g = c.benchmark_group("evolve_discrete_n4096");
    g.bench_function("one_product", |b| {
        b.iter(|| black_box(op.apply(black_box(&p0), Op::Plain).unwrap()))
    });
    for t in [1i64, 1_000, 1_000_000] {
        g.bench_with_input(BenchmarkId::from_parameter(t), &t, |b, &t| {
            b.iter(|| black_box(dynamics::evolve_discrete(&op, black_box(&p0), t).unwrap()))
        });
    }
    g.finish();
}

fn trajectory_step(c: &mut Criterion) {
    let n = 4096;
    let op = presets::darboux(n, Complex64::new(0.0, 1.0)).unwrap();
    let p0 = start(n);
    let mut out = vec![Complex64::new(0.0, 0.0); n];
    let mut g = c.benchmark_group("trajectory_n4096");
    g.bench_function("one_product", |b| {
        let mut y = vec![Complex64::new(0.0, 0.0); n];
        b.iter(|| op.apply_into(black_box(&p0), &mut y, Op::Plain).unwrap())
    });
    g.bench_function("100_steps", |b| {
        b.iter(|| {
            let mut tr = Trajectory::discrete(&op, &p0, 99).unwrap();
            while tr.next_into(&mut out).unwrap() {}
            black_box(&out);
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300));
    targets = evolve_vs_t, trajectory_step
}
criterion_main!(benches);
