//! The crate's one choice of SIMD kernels (a [`Tier`]), for the passes of [`crate::pointwise`],
//! [`crate::direct`], the radix-4 FFT passes and ParaDiag's tile passes: the best the CPU has, capped by the environment variable `LAMBDACIRC_SIMD`, chosen
//! once per process; in unit tests a thread may force any tier the CPU has (`with_tier`).

use std::sync::atomic::{AtomicU8, Ordering};

/// A set of kernels, ordered by the instructions they need (each tier's CPU runs every lower
/// tier too).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Tier {
    /// Plain Rust, on every CPU.
    Portable = 0,
    /// AVX2 + FMA (x86_64).
    Avx2 = 1,
    /// AVX-512F besides AVX2 + FMA (x86_64): the passes that have an AVX-512 form run it, the
    /// others their AVX2 form.
    Avx512 = 2,
}

impl Tier {
    /// Every tier, lowest first.
    const ALL: [Tier; 3] = [Tier::Portable, Tier::Avx2, Tier::Avx512];

    /// Whether this CPU has the instructions of the tier.
    fn runs_here(self) -> bool {
        match self {
            Tier::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Tier::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Tier::Avx512 => {
                Tier::Avx2.runs_here() && std::arch::is_x86_feature_detected!("avx512f")
            }
            #[cfg(not(target_arch = "x86_64"))]
            Tier::Avx2 | Tier::Avx512 => false,
        }
    }

    /// The tier `LAMBDACIRC_SIMD` names (`portable`, `avx2` or `avx512`, any case), if any.
    fn from_name(name: &str) -> Option<Tier> {
        match name.trim().to_ascii_lowercase().as_str() {
            "portable" => Some(Tier::Portable),
            "avx2" => Some(Tier::Avx2),
            "avx512" => Some(Tier::Avx512),
            _ => None,
        }
    }
}

/// The tiers this CPU has, lowest (always [`Tier::Portable`]) first.
pub(crate) fn available_tiers() -> Vec<Tier> {
    Tier::ALL.into_iter().filter(|t| t.runs_here()).collect()
}

/// The process's tier as a `Tier as u8`, or [`UNSET`] before the first pass.
static SELECTED: AtomicU8 = AtomicU8::new(UNSET);
const UNSET: u8 = u8::MAX;

/// The tier the passes run on this thread: the forced one inside `with_tier` (unit tests
/// only), else the process's. One relaxed atomic load per pass call (the dispatch of a pass,
/// not of an element), no more than the feature checks it replaces.
#[inline]
pub(crate) fn tier() -> Tier {
    #[cfg(test)]
    if let Some(t) = FORCED.with(std::cell::Cell::get) {
        return t;
    }
    match SELECTED.load(Ordering::Relaxed) {
        0 => Tier::Portable,
        1 => Tier::Avx2,
        2 => Tier::Avx512,
        _ => select(),
    }
}

/// The process's tier, chosen at the first pass: the highest the CPU has, at most the one
/// `LAMBDACIRC_SIMD` names (an unknown name is ignored, a tier above the CPU's is its best).
/// Threads racing here compute the same value.
#[cold]
#[inline(never)]
fn select() -> Tier {
    let best = available_tiers()
        .into_iter()
        .max()
        .unwrap_or(Tier::Portable);
    let t = capped(best, std::env::var("LAMBDACIRC_SIMD").ok().as_deref());
    SELECTED.store(t as u8, Ordering::Relaxed);
    t
}

/// `best`, at most the tier `name` names (an unknown or absent name: `best`).
fn capped(best: Tier, name: Option<&str>) -> Tier {
    name.and_then(Tier::from_name)
        .map_or(best, |cap| cap.min(best))
}

#[cfg(test)]
thread_local! {
    /// The tier `with_tier` forces on this thread.
    static FORCED: std::cell::Cell<Option<Tier>> = const { std::cell::Cell::new(None) };
}

/// `f()` with every pass on this thread run on tier `t` (which the CPU must have), for tests
/// that compare the tiers. Work `f` hands to other threads (rayon) runs the process's tier.
#[cfg(test)]
pub(crate) fn with_tier<R>(t: Tier, f: impl FnOnce() -> R) -> R {
    assert!(t.runs_here(), "this CPU cannot run {t:?}");
    /// Restores the previous tier, also when `f` panics.
    struct Restore(Option<Tier>);
    impl Drop for Restore {
        fn drop(&mut self) {
            FORCED.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(FORCED.with(|c| c.replace(Some(t))));
    f()
}

/// Whether the thread's tier runs the AVX2 + FMA kernels (it is [`Tier::Avx2`] or above).
#[inline]
pub(crate) fn avx2() -> bool {
    tier() >= Tier::Avx2
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every tier the CPU has can be forced and restored, nested; the portable tier is always
    /// among them and the process's tier is one of them.
    #[test]
    fn tiers_can_be_forced() {
        let all = available_tiers();
        assert_eq!(all[0], Tier::Portable);
        assert!(all.contains(&tier()));
        let outer = tier();
        for &t in &all {
            with_tier(t, || {
                assert_eq!(tier(), t);
                with_tier(Tier::Portable, || assert_eq!(tier(), Tier::Portable));
                assert_eq!(tier(), t);
            });
        }
        assert_eq!(tier(), outer);
    }

    /// The names `LAMBDACIRC_SIMD` takes, and the cap they set.
    #[test]
    fn names_parse() {
        assert_eq!(Tier::from_name("portable"), Some(Tier::Portable));
        assert_eq!(Tier::from_name(" AVX2\n"), Some(Tier::Avx2));
        assert_eq!(Tier::from_name("avx512"), Some(Tier::Avx512));
        assert_eq!(Tier::from_name("sse"), None);
        assert_eq!(capped(Tier::Avx2, Some("avx512")), Tier::Avx2);
        assert_eq!(capped(Tier::Avx512, Some("avx2")), Tier::Avx2);
        assert_eq!(capped(Tier::Avx2, Some("portable")), Tier::Portable);
        assert_eq!(capped(Tier::Avx2, Some("AVX-2")), Tier::Avx2);
        assert_eq!(capped(Tier::Avx512, None), Tier::Avx512);
    }
}
