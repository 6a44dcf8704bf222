//! Inputs, the floor and the interleaved timing shared by the benches.

// Each bench uses a part of this module.
#![allow(dead_code)]

use lambdacirc::plans::{self, Fft, FftDirection};
use lambdacirc::Complex64 as C;
use std::sync::Arc;
use std::time::Instant;

/// Deterministic pseudo-random complex vector (SplitMix64).
pub fn vec(n: usize, seed: u64) -> Vec<C> {
    let mut s = seed;
    let mut unit = move || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    (0..n).map(|_| C::new(unit(), unit())).collect()
}

/// The floor: a bare rustfft forward + inverse pair of length N, in place, with its plans
/// and scratch made once (rustfft's plans, through lambdacirc's plan cache: the planning is
/// the same, and the benches do not compile rustfft's planner again).
pub struct RustfftPair {
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    scratch: Vec<C>,
}

impl RustfftPair {
    /// The pair of length `n`.
    pub fn new(n: usize) -> Self {
        let fwd = plans::plan(n, FftDirection::Forward);
        let inv = plans::plan(n, FftDirection::Inverse);
        let len = fwd
            .get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len());
        Self {
            fwd,
            inv,
            scratch: vec![C::new(0.0, 0.0); len],
        }
    }

    /// One forward and one inverse transform of `buf`, unnormalised: the values grow by N per
    /// pair and eventually overflow, which costs nothing on x86 (no inf/NaN penalty; values
    /// never become subnormal).
    pub fn run(&mut self, buf: &mut [C]) {
        self.fwd.process_with_scratch(buf, &mut self.scratch);
        self.inv.process_with_scratch(buf, &mut self.scratch);
    }
}

/// Rounds per pair of [`interleaved`].
pub const ROUNDS: usize = 21;

/// Seconds per call of `f`, over `reps` calls.
pub fn time(reps: usize, f: &mut dyn FnMut()) -> f64 {
    let t = Instant::now();
    for _ in 0..reps {
        f();
    }
    t.elapsed().as_secs_f64() / reps as f64
}

/// Median and 10th/90th percentiles of the per-round ratios a/b over [`ROUNDS`] rounds (a
/// and b timed back to back, in alternating order), and the medians of a and b; `n` values
/// per call set the calls per round.
pub fn interleaved(n: usize, a: &mut dyn FnMut(), b: &mut dyn FnMut()) -> ([f64; 3], f64, f64) {
    // About 50 ms per side per round; one warm-up call each (plans, scratch pools).
    let reps = (3_000_000 / n).clamp(2, 100_000);
    a();
    b();
    let (mut r, mut ta, mut tb) = (vec![], vec![], vec![]);
    for round in 0..ROUNDS {
        let (x, y) = if round % 2 == 0 {
            let x = time(reps, a);
            (x, time(reps, b))
        } else {
            let y = time(reps, b);
            (time(reps, a), y)
        };
        r.push(x / y);
        ta.push(x);
        tb.push(y);
    }
    let sort = |v: &mut Vec<f64>| v.sort_by(|p, q| p.total_cmp(q));
    sort(&mut r);
    sort(&mut ta);
    sort(&mut tb);
    let k = ROUNDS / 10;
    (
        [r[ROUNDS / 2], r[k], r[ROUNDS - 1 - k]],
        ta[ROUNDS / 2],
        tb[ROUNDS / 2],
    )
}

/// A time in ms or µs.
pub fn us(t: f64) -> String {
    if t >= 1e-3 {
        format!("{:.2} ms", t * 1e3)
    } else {
        format!("{:.1} µs", t * 1e6)
    }
}

/// The most values a row may have in test mode: rows above it are skipped there.
///
/// Rule: under `cargo test` a bench only shows that each routine runs, and every code path
/// of the library is taken from 2^18 values (the largest threshold, `SUM_FOUR_STEP_MIN`, is
/// 2^18; one product splits over threads from 2^17): the set-up and planning of the rows at
/// 2^20 and 2^22 cost 20 s of the test command's CPU for nothing more.
pub const TEST_MAX_VALUES: usize = 1 << 18;

/// How this run was invoked: `cargo bench` passes `--bench` (measure); `cargo test
/// --all-targets` runs the binary without it, and then each pair with at most
/// [`TEST_MAX_VALUES`] values is only called once, as criterion does in that mode. A further
/// argument filters the rows by substring.
pub struct Run {
    pub measure: bool,
    pub filter: Option<String>,
}

impl Run {
    /// `n_x`, or in test mode the largest `n_x / 2^k` with `n_t · n_x / 2^k` ≤
    /// [`TEST_MAX_VALUES`] (at least 1): the spatial extent of an (N_t, N_x) row, so that a
    /// bench of large arrays still runs its routines once under `cargo test`.
    pub fn columns(&self, n_t: usize, mut n_x: usize) -> usize {
        while !self.measure && n_x > 1 && n_t * n_x > TEST_MAX_VALUES {
            n_x /= 2;
        }
        n_x
    }

    /// From the command line; prints the table's header (`what` names the first column,
    /// `bench` the bench's name for the test-mode note).
    pub fn from_args(what: &str, bench: &str) -> Self {
        let args: Vec<String> = std::env::args().skip(1).collect();
        let run = Run {
            measure: args.iter().any(|a| a == "--bench"),
            filter: args.into_iter().find(|a| !a.starts_with("--")),
        };
        if run.measure {
            println!(
                "| {what} | baseline | ratio (median) | 10th–90th percentile | {what} | baseline | target |"
            );
            println!("|---|---|---|---|---|---|---|");
        } else {
            println!("(test mode: each pair called once; `cargo bench --bench {bench}` measures)");
        }
        run
    }

    /// One row: `make` builds the timed call and its baseline (only for rows the filter
    /// keeps, and in test mode only when `n` ≤ [`TEST_MAX_VALUES`]); `n` values per call.
    pub fn row<A: FnMut(), B: FnMut()>(
        &self,
        name: String,
        base: &str,
        target: &str,
        n: usize,
        make: impl FnOnce() -> (A, B),
    ) {
        if self
            .filter
            .as_ref()
            .is_some_and(|f| !name.contains(f.as_str()))
        {
            return;
        }
        if !self.measure && n > TEST_MAX_VALUES {
            println!("{name}: skipped in test mode ({n} values > {TEST_MAX_VALUES})");
            return;
        }
        let (mut a, mut b) = make();
        if !self.measure {
            a();
            b();
            println!("{name} against {base}: ran");
            return;
        }
        let ([m, lo, hi], ta, tb) = interleaved(n, &mut a, &mut b);
        println!(
            "| {name} | {base} | {m:.2}× | {lo:.2}–{hi:.2}× | {} | {} | {target} |",
            us(ta),
            us(tb)
        );
    }
}
