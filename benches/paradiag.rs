//! ParaDiag's P_α⁻¹ with diagonal spatial blocks against its floor, as ratios measured in
//! interleaved rounds (`cargo bench --bench paradiag [-- FILTER]`; see `benches/targets.rs`
//! for why per-round ratios).
//!
//! The floor: a bare, planned rustfft forward + inverse pair along time of the same (N_t, N_x)
//! array, its N_x time vectors contiguous (the layout rustfft wants, so no transposition),
//! plus one pass over memory (the input copied into the buffer, so that the input is kept as
//! P_α⁻¹ keeps it); on t threads each thread takes N_x/t whole vectors with its own scratch.
//! P_α⁻¹ (`DiagonalPreconditioner::solve_into`, backward Euler for the heat equation with the
//! spatial operator diagonalised, J = 2, α = 1e-4) writes into a reused output; the
//! allocating `solve` is the second row of each size. Target ≤ 1.3× the floor at (256, 16384),
//! (1024, 4096) and (64, 65536), 1 and 2 threads (a pool of that many threads runs both sides).

mod common;

use common::{vec, Run, RustfftPair};
use lambdacirc::paradiag::collocation::{Family, Tableau};
use lambdacirc::paradiag::{DiagonalPreconditioner, Spatial, StageModes, StageTerm};
use lambdacirc::Complex64 as C;
use rayon::prelude::*;
use rayon::ThreadPool;
use std::hint::black_box;
use std::sync::Arc;

/// P_α⁻¹ of backward Euler for u' = u_xx on N_x interior points (eigenvalues of the 1-D
/// Dirichlet Laplacian), Δt = 1/N_t.
fn preconditioner(n_t: usize, n_x: usize) -> DiagonalPreconditioner {
    let c = |re: f64| C::new(re, 0.0);
    let mut c0 = vec![c(0.0); n_t];
    c0[0] = c(1.0);
    let mut c1 = vec![c(0.0); n_t];
    c1[1 % n_t] = c(-1.0);
    let h = 1.0 / (n_x + 1) as f64;
    let dt = 1.0 / n_t as f64;
    let a0 = (1..=n_x)
        .map(|i| {
            let s = (std::f64::consts::PI * i as f64 * h / 2.0).sin();
            c(1.0 + dt * 4.0 / (h * h) * s * s)
        })
        .collect();
    DiagonalPreconditioner::new(&[c0, c1], &[a0, vec![c(1.0); n_x]], c(1e-4)).unwrap()
}

/// out = P_α⁻¹ r into a reused output (`reuse`), or a fresh result per call.
fn kernel(n_t: usize, n_x: usize, pool: Arc<ThreadPool>, reuse: bool) -> impl FnMut() {
    let p = preconditioner(n_t, n_x);
    let r = vec(n_t * n_x, 1);
    let mut out = vec![C::new(0.0, 0.0); n_t * n_x];
    move || {
        pool.install(|| {
            if reuse {
                p.solve_into(black_box(&r), black_box(&mut out)).unwrap();
            } else {
                black_box(p.solve(black_box(&r)).unwrap());
            }
        })
    }
}

/// The floor on the pool's threads: each thread copies its share of whole time vectors from
/// the input and transforms them forward and back in place.
fn floor(n_t: usize, n_x: usize, pool: Arc<ThreadPool>) -> impl FnMut() {
    let threads = pool.current_num_threads();
    let share = n_x.div_ceil(threads) * n_t;
    let src = vec(n_t * n_x, 1);
    let mut buf = vec![C::new(0.0, 0.0); n_t * n_x];
    let mut pairs: Vec<RustfftPair> = (0..threads).map(|_| RustfftPair::new(n_t)).collect();
    move || {
        let one = |((b, s), pair): ((&mut [C], &[C]), &mut RustfftPair)| {
            b.copy_from_slice(s);
            pair.run(b);
        };
        if threads == 1 {
            one(((&mut buf, &src), &mut pairs[0]));
        } else {
            pool.install(|| {
                buf.par_chunks_mut(share)
                    .zip(src.par_chunks(share))
                    .zip(pairs.par_iter_mut())
                    .for_each(one)
            });
        }
        black_box(&mut buf);
    }
}

/// The s-stage P_α⁻¹ of Radau IIA with diagonal M = I, A = diag(λ) (the same heat equation,
/// Δt = 1/N_t), on an (N_t, s, N_x) array into a reused output.
fn stages(n_t: usize, n_x: usize, s: usize, pool: Arc<ThreadPool>) -> impl FnMut() {
    let t = Tableau::new(Family::RadauIIA, s).unwrap();
    let dt = 1.0 / n_t as f64;
    let c = |re: f64| C::new(re, 0.0);
    let unit = |i: usize, v: f64| (0..n_t).map(|n| c(if n == i { v } else { 0.0 })).collect();
    let eye: Vec<C> = (0..s * s)
        .map(|i| c(if i % (s + 1) == 0 { 1.0 } else { 0.0 }))
        .collect();
    let q: Vec<C> = t.q().iter().map(|&v| c(dt * v)).collect();
    // Δt·(Q − 1bᵀ)
    let q1: Vec<C> = (0..s * s)
        .map(|i| c(dt * (t.q()[i] - t.b()[i % s])))
        .collect();
    let term = |column, stage, spatial| StageTerm {
        column,
        stage,
        spatial,
    };
    let terms = [
        term(unit(0, 1.0), eye.clone(), Spatial::Mass),
        term(unit(0, 1.0), q, Spatial::Stiffness),
        term(unit(1, -1.0), eye, Spatial::Mass),
        term(unit(1, -1.0), q1, Spatial::Stiffness),
    ];
    let modes = StageModes::new(n_t, s, &terms, c(1e-4)).unwrap();
    let p = preconditioner(n_t, n_x);
    let (m, a) = (vec![c(1.0); n_x], p.diagonals()[..n_x].to_vec());
    let r = vec(n_t * s * n_x, 1);
    let mut out = vec![C::new(0.0, 0.0); r.len()];
    move || {
        pool.install(|| {
            modes
                .solve_diagonal_into(black_box(&r), &m, &a, black_box(&mut out))
                .unwrap()
        })
    }
}

fn main() {
    let run = Run::from_args("P_α⁻¹", "paradiag");
    for threads in [1usize, 2] {
        let pool = Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap(),
        );
        for (n_t, n_x) in [(256usize, 16384usize), (1024, 4096), (64, 65536)] {
            let n_x = run.columns(n_t, n_x);
            let n = n_t * n_x;
            for (reuse, how) in [(true, "solve_into"), (false, "solve (new result)")] {
                let p = pool.clone();
                run.row(
                    format!("{how}, ({n_t}, {n_x}), {threads} thread(s)"),
                    "rustfft pair + one pass",
                    if reuse { "≤ 1.3×" } else { "—" },
                    n,
                    || (kernel(n_t, n_x, p.clone(), reuse), floor(n_t, n_x, p)),
                );
            }
        }
        // The s-stage P_α⁻¹ against backward Euler's at the same (N_t, N_x).
        let n_t = 256usize;
        for s in 1..=5 {
            let n_x = run.columns(n_t * s, 4096);
            let p = pool.clone();
            run.row(
                format!("Radau IIA s = {s}, ({n_t}, {n_x}), {threads} thread(s)"),
                "backward Euler's P_α⁻¹",
                &format!("≤ {}×", s + 1),
                n_t * n_x,
                || (stages(n_t, n_x, s, p.clone()), kernel(n_t, n_x, p, true)),
            );
        }
    }
}
