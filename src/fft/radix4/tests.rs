//! Tests of the radix-4 form: its passes per SIMD tier and its products against direct sums.

use super::super::reference::check_against_sums;
use super::*;
use crate::pointwise::tests::data;

fn sides(m: usize) -> Vec<Side> {
    let s = Scaling::new(C::from_polar(1.5, 0.7), 4 * m, -1.0);
    vec![Side::new(Some(&s), m, 1.0), Side::new(None, m, -1.0)]
}

/// The input and output passes of one tier, on raw pointers (see [`pass_in`], [`pass_out`]).
type PassIn = unsafe fn(*mut C, *const C, usize, &Side);
type PassOut = unsafe fn(*mut C, *const C, usize, &Side, bool);

/// The tiers of the passes this CPU can run (`crate::simd::available_tiers`), the portable
/// loops first; the AVX-512 tier runs the AVX2 passes, so it adds no entry.
fn tiers() -> Vec<(&'static str, PassIn, PassOut)> {
    let mut t: Vec<(&'static str, PassIn, PassOut)> = vec![];
    for tier in crate::simd::available_tiers() {
        match tier {
            crate::simd::Tier::Portable => {
                t.push(("portable", portable::pass_in, portable::pass_out))
            }
            #[cfg(target_arch = "x86_64")]
            crate::simd::Tier::Avx2 => t.push(("avx2", avx::pass_in, avx::pass_out)),
            _ => {}
        }
    }
    t
}

/// The largest entrywise difference, at most `tol`.
fn close(a: &[C], b: &[C], tol: f64, what: &str) {
    let e = a
        .iter()
        .zip(b)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(e <= tol, "{what}: {e:e}");
}

/// The portable passes against their definitions (the sums over p and q with the powers
/// (s·i)^{qp} formed one by one), on every CPU. Both round a few ulps of terms of size
/// ≤ 4·1.5²·√2 ≈ 13 (entries ≤ √2, |ρ^{pM}|, |twists| ≤ 1.5, four terms), so 32ε.
#[test]
fn portable_passes_match_their_definitions() {
    let m = 512;
    let (x, y0) = (data(4 * m, 0.37), data(4 * m, 1.9));
    for side in &sides(m) {
        let unit = C::new(0.0, if side.positive { 1.0 } else { -1.0 });
        let c = |p: usize| {
            if p > 0 {
                side.factor[p - 1]
            } else {
                C::new(1.0, 0.0)
            }
        };
        let mut want_in = vec![C::default(); 4 * m];
        for k in 0..m {
            for q in 0..4 {
                let sum: C = (0..4)
                    .map(|p| c(p) * unit.powu((q * p) as u32) * x[k + p * m])
                    .sum();
                want_in[k + q * m] = side.twist[q].at(k) * sum;
            }
        }
        let mut got = vec![C::default(); 4 * m];
        // SAFETY: 4m entries each, disjoint.
        unsafe { portable::pass_in(got.as_mut_ptr(), x.as_ptr(), m, side) };
        close(&got, &want_in, 32.0 * f64::EPSILON, "pass_in");
        for add in [false, true] {
            let mut want = y0.clone();
            for k in 0..m {
                for p in 0..4 {
                    let sum: C = (0..4)
                        .map(|q| unit.powu((q * p) as u32) * side.twist[q].at(k) * x[k + q * m])
                        .sum();
                    let y = c(p) * sum;
                    let at = &mut want[k + p * m];
                    *at = if add { *at + y } else { y };
                }
            }
            let mut got = y0.clone();
            // SAFETY: as above.
            unsafe { portable::pass_out(got.as_mut_ptr(), x.as_ptr(), m, side, add) };
            close(&got, &want, 32.0 * f64::EPSILON, "pass_out");
        }
    }
}

/// Both passes of every tier the CPU has against the portable loops, in place and not,
/// storing and accumulating, and the dispatching passes in place against out of place.
/// They differ only in FMA rounding, a few ulps of terms of size ≤ 13 (see above), so 32ε.
#[test]
fn passes_agree_with_the_portable_loops() {
    let m = 512;
    let (x, y0) = (data(4 * m, 0.37), data(4 * m, 1.9));
    let tol = 32.0 * f64::EPSILON;
    for side in &sides(m) {
        let mut b = vec![C::default(); 4 * m];
        // SAFETY: 4m entries each, disjoint.
        unsafe { portable::pass_in(b.as_mut_ptr(), x.as_ptr(), m, side) };
        for &(name, pass_in_tier, pass_out_tier) in &tiers() {
            let mut a = vec![C::default(); 4 * m];
            // SAFETY: the tier runs on this CPU (tiers()); 4m entries each, disjoint.
            unsafe { pass_in_tier(a.as_mut_ptr(), x.as_ptr(), m, side) };
            close(&a, &b, tol, name);
            let mut a = x.clone();
            let p = a.as_mut_ptr();
            // SAFETY: as above, in place (each group reads its four entries first).
            unsafe { pass_in_tier(p, p as *const C, m, side) };
            close(&a, &b, tol, name);
            for add in [false, true] {
                let (mut a, mut b) = (y0.clone(), y0.clone());
                // SAFETY: as above.
                unsafe {
                    pass_out_tier(a.as_mut_ptr(), x.as_ptr(), m, side, add);
                    portable::pass_out(b.as_mut_ptr(), x.as_ptr(), m, side, add);
                }
                close(&a, &b, tol, name);
            }
        }
        let mut c = x.clone();
        pass_in(Operands::InPlace(&mut c), m, side, false);
        close(&c, &b, tol, "pass_in in place");
        let mut c = x.clone();
        pass_out(Operands::InPlace(&mut c), m, side, false, false);
        let mut b = vec![C::default(); 4 * m];
        pass_out(Operands::Separate(&mut b, &x), m, side, false, false);
        close(&c, &b, tol, "pass_out in place");
    }
}

/// A product flags a non-finite entry of x wherever it sits (every quarter, every lane of
/// a group), also when x is zero-padded, and not a finite x.
#[test]
fn products_flag_non_finite_entries() {
    let m = 512;
    let s = Scaling::new(C::new(-1.0, 0.0), 4 * m, -1.0);
    let w = data(4 * m, 0.8);
    let c = Radix4::new(&w, FftDirection::Inverse, Some(&s), None).unwrap();
    let mut scratch = vec![C::default(); c.scratch_len()];
    let mut work = vec![C::default(); 4 * m];
    for nx in [4 * m, 4 * m - 5] {
        let x = data(nx, 0.37);
        // ‖S_in ⊙ x‖² = ‖x‖² (|S_in| = 1 for λ = −1), to rounding.
        let q = c.apply(&x, &mut work, Dest::Work, &mut scratch);
        let xx: f64 = x.iter().map(|z| z.norm_sqr()).sum();
        assert!((q - xx).abs() <= 1e-12 * xx, "{q} against {xx}");
        for at in [0, 1, 2, 3, 517, 1026, 1535, nx - 1] {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut x = x.clone();
                x[at] = if at % 2 == 0 {
                    C::new(bad, 0.0)
                } else {
                    C::new(0.0, bad)
                };
                let q = c.apply(&x, &mut work, Dest::Work, &mut scratch);
                assert!(!q.is_finite(), "{nx} {at}");
            }
        }
    }
}

/// The radix-4 form at the smallest length it has on every CPU (L/4 = 512) and above, with
/// zero padding and truncation (which go through its in-place passes).
#[test]
fn radix4_matches_the_sums() {
    for &(len, nx, ny) in &[(2048, 2048, 2048), (2048, 1500, 1999), (4096, 4096, 3000)] {
        check_against_sums(len, nx, ny, |w, first, pre, post| {
            Box::new(Radix4::new(w, first, pre.as_ref(), post.as_ref()).unwrap())
        });
    }
}

/// The split product (passes in ranges of k', the four pairs two by two) on a pool of two
/// threads against the serial one: the same bits for every destination (in place, stored,
/// accumulated, truncated), zero padding, and the same squared norm.
#[test]
fn split_products_are_bit_identical_to_serial() {
    let len = PARALLEL_MIN;
    let s = Scaling::new(C::from_polar(1.2, 0.3), len, -1.0);
    let t = Scaling::new(C::from_polar(1.2, 0.3), len, 1.0);
    let w = data(len, 0.8);
    let pool = parallel::pool(2);
    for (pre, post) in [(None, None), (Some(&s), Some(&t))] {
        let c = Radix4::new(&w, FftDirection::Inverse, pre, post).unwrap();
        let mut scratch = vec![C::default(); c.scratch_len()];
        for (nx, ny) in [(len, len), (len - 3, len - 5)] {
            let x = data(nx, 0.37);
            let y0 = data(ny, 1.9);
            let run = |par: bool, dest: usize, scratch: &mut [C]| {
                let mut work = vec![C::default(); len];
                let mut y = y0.clone();
                let d = match dest {
                    0 => Dest::Work,
                    1 => Dest::Store(&mut y),
                    _ => Dest::Add(&mut y),
                };
                let q = pool.install(|| c.run(&x, &mut work, d, scratch, par));
                (q, work, y)
            };
            for dest in 0..3 {
                let a = run(false, dest, &mut scratch);
                let b = run(true, dest, &mut scratch);
                assert!(a == b, "{nx} {ny} {dest}");
            }
        }
    }
}
