//! The process-wide cache of FFT plans, so that building many operators of one size (e.g. in
//! the algebra or a λ-plane sweep) plans each length once: rustfft's plans for every length,
//! and tfhe-fft's unordered plans for the powers of two that use them.
//!
//! The cache is bounded: a byte budget with least-recently-used eviction. Plans are `Arc`s,
//! shared by every operator built while they are cached; evicting one drops only the cache's
//! reference, so the operators that hold it keep it. A plan stays alive as long as an
//! operator holds it; the budget bounds what the cache keeps for operators yet to be built,
//! so a long-lived process that builds operators of many sizes holds at most the budget (plus
//! the plans of its live operators). rustfft's own planner caches every plan it makes and
//! cannot evict, so each length is planned with a fresh planner (its sub-plans live as long
//! as the plan that uses them).
//!
//! A plan's bytes are estimated from its length n (checked against the allocator's live
//! bytes in `tests/plan_cache.rs`): rustfft's 20·(n + s) + 1280, s its scratch length (1.25
//! times 16·(n + s) + 1024, its twiddles and inner plans), tfhe-fft's unordered plans
//! 64·n + 33792 (its twiddles, 56·n + 32768, and our permutation, 8·n).

use super::sizes::unordered_min;
use super::unordered::Unordered;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::FftPlanner;
/// rustfft's plan trait and direction, re-exported for [`plan`]'s callers.
pub use rustfft::{Fft, FftDirection};
use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// Sets the cache's budget in bytes (default 64 MiB) and evicts least-recently-used
/// plans until the cache fits it. 0 keeps no plan beyond the operators that hold one.
pub fn set_cache_budget(bytes: usize) {
    let mut c = cache();
    c.budget = bytes;
    c.evict();
}

/// The cache's budget in bytes.
pub fn cache_budget() -> usize {
    cache().budget
}

/// The estimated bytes of the plans the cache holds now (at most the budget).
pub fn cache_bytes() -> usize {
    cache().bytes
}

/// The most the cache has held, in estimated bytes, since the process started or the
/// last [`reset_cache_peak`].
pub fn cache_peak_bytes() -> usize {
    cache().peak
}

/// Restarts [`cache_peak_bytes`] from the bytes held now.
pub fn reset_cache_peak() {
    let mut c = cache();
    c.peak = c.bytes;
}

/// The default budget, 64 MiB: the plans of a few products of length 2^20 (a radix-4
/// product of 2^20 plans 2^18, 16.8 MB) or of about 500 distinct lengths near 4096.
pub const DEFAULT_CACHE_BUDGET: usize = DEFAULT_BUDGET;

const DEFAULT_BUDGET: usize = 64 << 20;

/// What the cache holds under one key.
#[derive(Clone)]
enum Cached {
    Rust(Arc<dyn Fft<f64>>),
    /// `None`: the length has no unordered plan.
    Unordered(Option<Arc<Unordered>>),
    /// realfft's forward and inverse plans of one length (the real-data products).
    Real(RealPlans),
}

/// realfft's real-to-complex and complex-to-real plans of one length n (unnormalised; the
/// half spectrum has n/2 + 1 entries).
#[derive(Clone)]
pub(crate) struct RealPlans {
    /// x (n reals) to X_0 … X_{n/2}, X_l = Σ_k x_k e^{−2πikl/n}.
    pub(crate) fwd: Arc<dyn RealToComplex<f64>>,
    /// The inverse: X_0 … X_{n/2} to Σ_l X_l e^{+2πikl/n} over the whole Hermitian spectrum.
    pub(crate) inv: Arc<dyn ComplexToReal<f64>>,
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Key {
    Rust(usize, bool),
    Unordered(usize),
    Real(usize),
}

struct Entry {
    plan: Cached,
    bytes: usize,
    used: u64,
}

/// The cache: entries by key, and their keys by last use (oldest first).
struct Cache {
    budget: usize,
    bytes: usize,
    peak: usize,
    tick: u64,
    entries: HashMap<Key, Entry>,
    lru: BTreeMap<u64, Key>,
}

impl Cache {
    /// The cached plan for `key`, marked as just used.
    fn get(&mut self, key: Key) -> Option<Cached> {
        self.tick += 1;
        let e = self.entries.get_mut(&key)?;
        self.lru.remove(&e.used);
        e.used = self.tick;
        self.lru.insert(self.tick, key);
        Some(e.plan.clone())
    }

    /// Adds `plan` (estimated at `bytes`) and evicts down to the budget, the new plan too
    /// if it alone exceeds it (its operator still holds it).
    fn put(&mut self, key: Key, plan: Cached, bytes: usize) {
        self.tick += 1;
        if let Some(old) = self.entries.insert(
            key,
            Entry {
                plan,
                bytes,
                used: self.tick,
            },
        ) {
            // Another thread planned the same length meanwhile: replace its entry.
            self.lru.remove(&old.used);
            self.bytes -= old.bytes;
        }
        self.lru.insert(self.tick, key);
        self.bytes += bytes;
        self.evict();
        self.peak = self.peak.max(self.bytes);
    }

    fn evict(&mut self) {
        while self.bytes > self.budget {
            let Some((_, key)) = self.lru.pop_first() else {
                break;
            };
            if let Some(e) = self.entries.remove(&key) {
                self.bytes -= e.bytes;
            }
        }
    }
}

fn cache() -> MutexGuard<'static, Cache> {
    static C: OnceLock<Mutex<Cache>> = OnceLock::new();
    C.get_or_init(|| {
        Mutex::new(Cache {
            budget: DEFAULT_BUDGET,
            bytes: 0,
            peak: 0,
            tick: 0,
            entries: HashMap::new(),
            lru: BTreeMap::new(),
        })
    })
    .lock()
    .unwrap_or_else(|e| e.into_inner())
}

/// Estimated bytes of a rustfft plan of length n with scratch length s (see the module docs).
fn rust_bytes(n: usize, scratch: usize) -> usize {
    n.saturating_add(scratch)
        .saturating_mul(20)
        .saturating_add(1280)
}

/// Estimated bytes of an [`Unordered`] plan of length n (see the module docs).
fn unordered_bytes(n: usize) -> usize {
    n.saturating_mul(64).saturating_add(33792)
}

/// rustfft's plan of length `n` in direction `dir`, from this cache: the plan every operator
/// of length n uses (planned by a fresh [`rustfft::FftPlanner`], unnormalised, rustfft's sign
/// convention: forward uses e^{−2πi jk/n}). For code that runs its own transforms beside the
/// operators' without planning them again (the benches' bare-rustfft floor takes its plans
/// here, so that the bench binaries do not compile rustfft's planner a second time).
pub fn plan(n: usize, dir: FftDirection) -> Arc<dyn Fft<f64>> {
    let key = Key::Rust(n, dir == FftDirection::Forward);
    if let Some(Cached::Rust(p)) = cache().get(key) {
        return p;
    }
    // Planned outside the lock (planning a long length takes milliseconds).
    let p = FftPlanner::new().plan_fft(n, dir);
    let s = p
        .get_inplace_scratch_len()
        .max(p.get_outofplace_scratch_len());
    cache().put(key, Cached::Rust(p.clone()), rust_bytes(n, s));
    p
}

/// realfft's plans of length `n` (the real-data products of `src/kernel/real/`), planned
/// with a fresh planner like [`plan`], and counted against the budget as a rustfft plan of
/// n/2 with its scratch, plus n/2 complex twiddles for the two plans' post- and pre-passes.
pub(crate) fn real_plans(n: usize) -> RealPlans {
    let key = Key::Real(n);
    if let Some(Cached::Real(p)) = cache().get(key) {
        return p;
    }
    let mut planner = RealFftPlanner::<f64>::new();
    let p = RealPlans {
        fwd: planner.plan_fft_forward(n),
        inv: planner.plan_fft_inverse(n),
    };
    let s = p.fwd.get_scratch_len().max(p.inv.get_scratch_len());
    let bytes = rust_bytes(n / 2 + 1, s)
        .saturating_mul(2)
        .saturating_add(n.saturating_mul(16));
    cache().put(key, Cached::Real(p.clone()), bytes);
    p
}

/// The shared [`Unordered`] plan of length `n`, if `n` is a power of two ≥
/// [`unordered_min`].
pub(crate) fn unordered(n: usize) -> Option<Arc<Unordered>> {
    if !n.is_power_of_two() || n < unordered_min() {
        return None;
    }
    let key = Key::Unordered(n);
    if let Some(Cached::Unordered(u)) = cache().get(key) {
        return u;
    }
    let u = Unordered::new(n).map(Arc::new);
    let bytes = if u.is_some() { unordered_bytes(n) } else { 64 };
    cache().put(key, Cached::Unordered(u.clone()), bytes);
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unordered plans exist exactly for the powers of two from unordered_min().
    #[test]
    fn unordered_plans_start_at_unordered_min() {
        let min = unordered_min();
        assert!(unordered(min).is_some());
        assert!(unordered(2 * min).is_some());
        assert!(unordered(min / 2).is_none());
        assert!(unordered(3 * 512).is_none());
    }
}
