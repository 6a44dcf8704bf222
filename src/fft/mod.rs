//! Shared FFT plans, cached process-wide so that building many operators of one size (e.g.
//! in the algebra or a λ-plane sweep) plans each length once: rustfft's for every length,
//! and for powers of two from [`unordered_min`] tfhe-fft's *unordered* plans, whose forward
//! transform leaves the spectrum in a permuted order that its inverse transform reads back.
//! A product never needs the spectrum in natural order, so it uses the unordered pair and
//! stores its multiplier in the permuted order ([`Unordered::spectrum_order`]).
//!
//! The cache is bounded ([`plans`]): a byte budget with least-recently-used eviction. Plans
//! are `Arc`s, shared by every operator built while they are cached; evicting one drops only
//! the cache's reference, so the operators that hold it keep it. rustfft's own planner
//! caches every plan it makes and cannot evict, so each length is planned with a fresh
//! planner (its sub-plans live as long as the plan that uses them).

mod crt;
pub(crate) mod product;

use dyn_stack::PodStack;
use num_complex::Complex64 as C;
use rustfft::{Fft, FftDirection, FftPlanner};
use std::collections::{BTreeMap, HashMap};
use std::f64::consts::PI;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};
use tfhe_fft::ordered::FftAlgo;
use tfhe_fft::unordered::{Method, Plan};

pub mod plans {
    //! The process-wide cache of FFT plans (see `src/fft/mod.rs`): a byte budget with
    //! least-recently-used eviction. A plan stays alive as long as an operator holds it;
    //! the budget bounds what the cache keeps for operators yet to be built, so a long-lived
    //! process that builds operators of many sizes holds at most the budget (plus the plans
    //! of its live operators).
    //!
    //! A plan's bytes are estimated from its length n (checked against the allocator's
    //! live bytes in `tests/plan_cache.rs`): rustfft's 20·(n + s) + 1280, s its scratch
    //! length (measured for every n < 600 and 18 lengths to 10⁶: at most 1.25 of
    //! 16·(n + s) + 1024, its twiddles and inner plans), tfhe-fft's unordered plans
    //! 64·n + 33792 (its twiddles, measured 56·n + 32768 from n = 2048 and below that for
    //! n ≤ 1024, and our permutation, 8·n).

    use super::{cache, DEFAULT_BUDGET};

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
}

const DEFAULT_BUDGET: usize = 64 << 20;

/// What the cache holds under one key.
#[derive(Clone)]
enum Cached {
    Rust(Arc<dyn Fft<f64>>),
    /// `None`: the length has no unordered plan.
    Unordered(Option<Arc<Unordered>>),
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Key {
    Rust(usize, bool),
    Unordered(usize),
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

/// Estimated bytes of a rustfft plan of length n with scratch length s (see [`plans`]).
fn rust_bytes(n: usize, scratch: usize) -> usize {
    n.saturating_add(scratch)
        .saturating_mul(20)
        .saturating_add(1280)
}

/// Estimated bytes of an [`Unordered`] plan of length n (see [`plans`]).
fn unordered_bytes(n: usize) -> usize {
    n.saturating_mul(64).saturating_add(33792)
}

/// An FFT plan of length `n` (unnormalised, rustfft's sign convention: forward uses e^{−2πi jk/n}).
pub(crate) fn plan(n: usize, dir: FftDirection) -> Arc<dyn Fft<f64>> {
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

/// Smallest length transformed by an [`Unordered`] plan on this CPU
/// ([`unordered_min_for`]`(`[`tfhe_uses_avx512`]`())`).
pub(crate) fn unordered_min() -> usize {
    unordered_min_for(tfhe_uses_avx512())
}

/// Smallest length transformed by an [`Unordered`] plan, where `avx512` says whether tfhe-fft
/// runs its AVX-512 kernels: 2^6 with them, 2^9 without. Measured (one thread, forward +
/// inverse pair, median of a standalone harness), tfhe-fft's unordered pair against rustfft's:
///
/// * on the 2-core EPYC (AVX2; one run): below 2^9 its fastest plan was slower (2^5 1.25×,
///   2^6 1.09×, 2^7 1.11×, 2^8 1.01×); with the plans [`Unordered::new`] picks, 2^9 0.91×,
///   2^10 0.89×, 2^12 0.86×, 2^14 0.87×, 2^16 0.85× (944 against 1116 µs), 2^18 0.70×,
///   2^20 0.68× (23.5 against 34.8 ms);
/// * on the 2-core Xeon (Skylake-SP, AVX-512; median ratio of 21–41 interleaved rounds, two
///   to four runs): 2^5 0.97–0.99× at best (Dif8), 2^6 0.79–0.87× (Dif8), 2^7 0.68–0.86× and
///   2^8 0.64–0.70× (Dif16), 2^9 0.52–0.61× (Dif8).
pub(crate) fn unordered_min_for(avx512: bool) -> usize {
    if avx512 {
        64
    } else {
        512
    }
}

/// A tfhe-fft unordered plan of a power-of-two length n, with the order of its spectrum.
///
/// `fwd` computes X_k = Σ_j x_j e^{−2πi jk/n} (rustfft's forward) but stores X_{perm[i]} in
/// slot i; `inv` reads that order and computes Σ_k X_k e^{+2πi jk/n} in natural order. Both
/// are unnormalised.
pub(crate) struct Unordered {
    plan: Plan,
    perm: Vec<usize>,
    scratch_len: usize,
}

impl Unordered {
    /// The plan of length `n` (a power of two ≥ 64), or `None` if its spectrum order cannot be
    /// read off (not expected; products then use rustfft).
    fn new(n: usize) -> Option<Self> {
        // The base algorithm and size were measured (unordered pair, same harness as
        // unordered_min_for): Dif8 with base 512 was the fastest at 2^9, and Dif4 with base 1024
        // the fastest or within 3% of it for every n from 2^10 to 2^20. A fixed choice (not
        // tfhe-fft's timed Method::Measure, ~0.4 s per plan) keeps results reproducible.
        // At 2^14, the quarter length of N = 2^16's radix-4 products, Dif8 with base 512 was
        // the fastest alone (208.0 against 210.4 µs) and inside the λ = −1 product at 2^16
        // (1080–1085 against 1090–1096 µs, five runs; of ten plans tried, the others took
        // 1112–1235 µs); as the quarter of other sizes it was no better (2^18: 5363–5396
        // against 5276–5298 µs), so it is used at 2^14 only.
        // Below 2^9 (planned only where tfhe-fft has AVX-512, see unordered_min_for): Dif8 at
        // 2^6 and Dif16 at 2^7 and 2^8 were the fastest of Dif2/4/8/16 and Dit2/4.
        let method = match n {
            64 => Method::UserProvided {
                base_algo: FftAlgo::Dif8,
                base_n: 64,
            },
            128 | 256 => Method::UserProvided {
                base_algo: FftAlgo::Dif16,
                base_n: n,
            },
            512 | 16384 => Method::UserProvided {
                base_algo: FftAlgo::Dif8,
                base_n: 512,
            },
            _ => Method::UserProvided {
                base_algo: FftAlgo::Dif4,
                base_n: n.min(1024),
            },
        };
        let plan = Plan::new(n, method);
        // Slot i of the transform of x_j = δ_{j1} holds e^{−2πi·perm[i]/n}; the entries are
        // exact to an ulp, their spacing is 2π/n, so rounding the angle recovers perm[i].
        let mut e1 = vec![C::new(0.0, 0.0); n];
        plan.fwd_monomial(1, &mut e1);
        let mut seen = vec![false; n];
        let mut perm = Vec::with_capacity(n);
        for z in &e1 {
            let k = ((-z.im.atan2(z.re) * n as f64 / (2.0 * PI)).round() as i64)
                .rem_euclid(n as i64) as usize;
            if std::mem::replace(&mut seen[k], true) {
                return None;
            }
            perm.push(k);
        }
        let scratch_len = plan
            .fft_scratch()
            .unaligned_bytes_required()
            .div_ceil(std::mem::size_of::<C>());
        Some(Self {
            plan,
            perm,
            scratch_len,
        })
    }

    /// Slot i of the spectrum holds frequency perm[i].
    #[cfg(test)]
    fn perm(&self) -> &[usize] {
        &self.perm
    }

    /// The multiplier of a pair F_τ(w ⊙ F_σ ·) (F_σ in direction `first`, w(j) its value at
    /// frequency j of F_σ's output), in the order in which [`fwd`](Self::fwd) then w then
    /// [`inv`](Self::inv) compute that pair: slot i holds w(perm\[i\]) for σ = −, and
    /// w(−perm\[i\] mod n) for σ = +, since F₋ = F₊R with R the reversal (Rv)_k = v_{−k mod n},
    /// so F₋(w ⊙ F₊x) = F₊R(w ⊙ F₊x) = F₊((Rw) ⊙ RF₊x) = F₊((Rw) ⊙ F₋x).
    pub(crate) fn spectrum_order<'a>(
        &'a self,
        first: FftDirection,
        w: impl Fn(usize) -> C + 'a,
    ) -> impl Iterator<Item = C> + 'a {
        let n = self.perm.len();
        self.perm.iter().map(move |&k| match first {
            FftDirection::Forward => w(k),
            FftDirection::Inverse => w((n - k) % n),
        })
    }

    /// Length of the scratch [`fwd`](Self::fwd) and [`inv`](Self::inv) need.
    pub(crate) fn scratch_len(&self) -> usize {
        self.scratch_len
    }

    /// The forward transform, in place, into the permuted order.
    pub(crate) fn fwd(&self, buf: &mut [C], scratch: &mut [C]) {
        self.plan.fwd(buf, PodStack::new_any(scratch));
    }

    /// The inverse transform, in place, from the permuted order.
    pub(crate) fn inv(&self, buf: &mut [C], scratch: &mut [C]) {
        self.plan.inv(buf, PodStack::new_any(scratch));
    }
}

/// The shared [`Unordered`] plan of length `n`, if `n` is a power of two ≥ [`unordered_min`].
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

/// Whether tfhe-fft runs its AVX-512 kernels here: the x86-v4 level of `pulp`, which it
/// checks (AVX-512 F, BW, CD, DQ and VL; every such CPU has the x86-v3 features too).
pub(crate) fn tfhe_uses_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512cd")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512vl")
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Whether every prime factor of `n` is at most 7 (lengths rustfft transforms fastest).
pub(crate) fn is_smooth(mut n: usize) -> bool {
    if n == 0 {
        return false;
    }
    for p in [2, 3, 5, 7] {
        while n.is_multiple_of(p) {
            n /= p;
        }
    }
    n == 1
}

/// The smallest 7-smooth integer ≥ `n` that is even (rustfft is fastest on even lengths).
pub(crate) fn next_smooth(n: usize) -> usize {
    let mut m = n.max(2);
    loop {
        if m.is_multiple_of(2) && is_smooth(m) {
            return m;
        }
        m += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_sizes() {
        assert!(is_smooth(1024));
        assert!(is_smooth(2 * 3 * 5 * 7 * 7));
        assert!(!is_smooth(4099));
        assert_eq!(next_smooth(2 * 4099 - 1), 8232);
        assert_eq!(next_smooth(127), 128);
    }

    /// The unordered forward transform is rustfft's forward transform permuted by `perm`, and
    /// the inverse undoes it (n times the identity), for every length from unordered_min()
    /// (2^6 with AVX-512, 2^9 without) to 2^16: up to 2^10 one base transform (Dif8 or Dif16
    /// below 2^9), 2^11 … 2^16 add radix-2, 4 and 8 levels. Tolerance: both transforms are
    /// backward stable with normwise errors below c·ε·log₂n (3.6e-15 at 2^16 for c = 1);
    /// measured, 2.5e-16 (2^9) to 4.4e-16 (2^16), so 1e-14 catches any wrong slot (an O(1)
    /// error).
    #[test]
    fn unordered_is_a_permuted_rustfft() {
        let min = unordered_min();
        assert!(min == 64 || min == 512);
        assert!(unordered(min / 2).is_none());
        assert!(unordered(3 * 512).is_none());
        for lg in min.trailing_zeros()..=16 {
            let n = 1usize << lg;
            let u = unordered(n).expect("a power of two");
            let x: Vec<C> = (0..n)
                .map(|k| C::new((0.37 * k as f64).sin(), (1.1 * k as f64 + 0.2).cos()))
                .collect();
            let mut want = x.clone();
            plan(n, FftDirection::Forward).process(&mut want);
            let mut got = x.clone();
            let mut s = vec![C::default(); u.scratch_len()];
            u.fwd(&mut got, &mut s);
            let norm = want.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            let err = got
                .iter()
                .zip(u.perm())
                .map(|(g, &k)| (g - want[k]).norm_sqr())
                .sum::<f64>()
                .sqrt();
            assert!(err < 1e-14 * norm, "fwd n={n}: {err:e}");
            u.inv(&mut got, &mut s);
            let err = got
                .iter()
                .zip(&x)
                .map(|(g, x)| (g / n as f64 - x).norm_sqr())
                .sum::<f64>()
                .sqrt();
            let xn = x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
            assert!(err < 1e-14 * xn, "inv n={n}: {err:e}");
        }
    }
}
