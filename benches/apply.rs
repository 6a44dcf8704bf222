//! Product benchmarks (`cargo bench --bench apply`; filter with e.g.
//! `cargo bench --bench apply -- fast`).
//!
//! Groups (throughput in elements = N per product, or B·N per batch):
//! * `fast/{lambda=1,lambda=-1}/N`: [`LambdaCirculant::apply_into`] on the diagonalised kernel,
//!   N = 2^6 … 2^20 (single thread).
//! * `robust/lambda=1e-8/N`: the convolution kernel (|λ| far from 1) at the same sizes.
//! * `floor/rustfft_pair/N`: a bare rustfft forward + inverse pair of length N, in place,
//!   reused plans and scratch: the cost the fast kernel is compared against.
//! * `floor/tfhe_unordered_pair/N`: the same with tfhe-fft's unordered plan (the spectrum left
//!   permuted), the pair the kernels use for powers of two ≥ 512, N ≥ 2^9; with the plan the
//!   crate picks (Dif8 with base 512 at 2^9 and 2^14, Dif4 with base 1024 otherwise).
//! * `dense/N`: the dense nalgebra product, N ≤ 1024.
//! * `awkward/{lambda=1,floor}/N`: N = 1000, 4099 (prime), 100003 (prime): the operator (the
//!   convolution kernel for the primes) beside rustfft's own pair of that length
//!   (Rader/Bluestein for primes).
//! * `batch/{serial,parallel}/BxN`: [`LambdaCirculant::apply_into`] for (4096, 64) and
//!   (64, 16384), on one rayon thread and on the default pool.
//!
//! The run is kept short (10 samples, 1 s each) so the whole bench finishes in a few minutes;
//! `python3 benches/summarize.py` prints the medians as a table with ratios to the floor.

mod common;

use common::{vec, RustfftPair};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use lambdacirc::{Complex64 as C, LambdaCirculant, Method, Op};
use nalgebra::{DMatrix, DVector};
use std::hint::black_box;
use std::time::Duration;
use tfhe_fft::ordered::FftAlgo;
use tfhe_fft::unordered::{Method as TfheMethod, Plan};

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .without_plots()
}

const POW2: std::ops::RangeInclusive<u32> = 6..=20;

fn bench_op(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: BenchmarkId,
    op: &LambdaCirculant,
) {
    let n = op.n();
    let x = vec(n, 1);
    let mut y = vec![C::new(0.0, 0.0); n];
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function(id, |b| {
        b.iter(|| {
            op.apply_into(black_box(&x), black_box(&mut y), Op::Plain)
                .unwrap()
        })
    });
}

fn bench_floor(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: BenchmarkId,
    n: usize,
) {
    let mut pair = RustfftPair::new(n);
    let mut buf = vec(n, 1);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function(id, |b| b.iter(|| pair.run(black_box(&mut buf))));
}

fn bench_tfhe_floor(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: BenchmarkId,
    n: usize,
) {
    let (base_algo, base_n) = if n == 512 || n == 16384 {
        (FftAlgo::Dif8, 512)
    } else {
        (FftAlgo::Dif4, n.min(1024))
    };
    let plan = Plan::new(n, TfheMethod::UserProvided { base_algo, base_n });
    let mut mem = dyn_stack::PodBuffer::try_new(plan.fft_scratch()).unwrap();
    let mut buf = vec(n, 1);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function(id, |b| {
        b.iter(|| {
            plan.fwd(black_box(&mut buf), dyn_stack::PodStack::new(&mut mem));
            plan.inv(black_box(&mut buf), dyn_stack::PodStack::new(&mut mem));
        })
    });
}

fn products(c: &mut Criterion) {
    let mut fast = c.benchmark_group("fast");
    for p in POW2 {
        let n = 1usize << p;
        let m = vec(n, 7);
        for (name, lam) in [
            ("lambda=1", C::new(1.0, 0.0)),
            ("lambda=-1", C::new(-1.0, 0.0)),
        ] {
            let op = LambdaCirculant::new(m.clone(), lam).unwrap();
            assert_eq!(op.method(), Method::Diagonal);
            bench_op(&mut fast, BenchmarkId::new(name, n), &op);
        }
    }
    fast.finish();

    let mut robust = c.benchmark_group("robust");
    for p in POW2 {
        let n = 1usize << p;
        let op = LambdaCirculant::new(vec(n, 7), C::new(1e-8, 0.0)).unwrap();
        assert_eq!(op.method(), Method::Convolution);
        bench_op(&mut robust, BenchmarkId::new("lambda=1e-8", n), &op);
        // |λ| > 1: the whole-symbol zero-padded convolution (length 2N).
        let op = LambdaCirculant::new(vec(n, 7), C::new(1e8, 0.0)).unwrap();
        assert_eq!(op.method(), Method::Convolution);
        bench_op(&mut robust, BenchmarkId::new("lambda=1e8", n), &op);
    }
    robust.finish();

    let mut floor = c.benchmark_group("floor");
    for p in POW2 {
        let n = 1usize << p;
        bench_floor(&mut floor, BenchmarkId::new("rustfft_pair", n), n);
        if n >= 512 {
            bench_tfhe_floor(&mut floor, BenchmarkId::new("tfhe_unordered_pair", n), n);
        }
    }
    floor.finish();
}

fn dense(c: &mut Criterion) {
    let mut g = c.benchmark_group("dense");
    for p in 6..=10 {
        let n = 1usize << p;
        let op = LambdaCirculant::new(vec(n, 7), C::new(-1.0, 0.0)).unwrap();
        let a: DMatrix<C> = op.to_dense();
        let x = DVector::from_vec(vec(n, 1));
        let mut y = DVector::from_element(n, C::new(0.0, 0.0));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::new("nalgebra", n), |b| {
            b.iter(|| a.mul_to(black_box(&x), black_box(&mut y)))
        });
    }
    g.finish();
}

fn awkward(c: &mut Criterion) {
    let mut g = c.benchmark_group("awkward");
    for n in [1000usize, 4099, 100003] {
        let op = LambdaCirculant::new(vec(n, 7), C::new(1.0, 0.0)).unwrap();
        bench_op(&mut g, BenchmarkId::new("lambda=1", n), &op);
        bench_floor(&mut g, BenchmarkId::new("rustfft_pair", n), n);
    }
    g.finish();
}

fn batches(c: &mut Criterion) {
    let mut g = c.benchmark_group("batch");
    let serial = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for (rows, n) in [(4096usize, 64usize), (64, 16384)] {
        let op = LambdaCirculant::new(vec(n, 7), C::new(1.0, 0.0)).unwrap();
        let x = vec(rows * n, 1);
        let mut y = vec![C::new(0.0, 0.0); rows * n];
        let id = format!("{rows}x{n}");
        g.throughput(Throughput::Elements((rows * n) as u64));
        g.bench_function(BenchmarkId::new("serial", &id), |b| {
            serial.install(|| {
                b.iter(|| {
                    op.apply_into(black_box(&x), black_box(&mut y), Op::Plain)
                        .unwrap()
                })
            })
        });
        g.bench_function(BenchmarkId::new("parallel", &id), |b| {
            b.iter(|| {
                op.apply_into(black_box(&x), black_box(&mut y), Op::Plain)
                    .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = products, dense, awkward, batches
}
criterion_main!(benches);
