//! The passes against their definitions and the vector tiers against the portable one, on
//! every tier this CPU has.

use super::*;
use crate::simd::{available_tiers, with_tier};

/// Deterministic test data of length n.
pub(crate) fn data(n: usize, seed: f64) -> Vec<C> {
    (0..n)
        .map(|k| {
            C::new(
                (seed * (k as f64 + 1.0)).sin(),
                (seed * 0.7 * k as f64).cos(),
            )
        })
        .collect()
}

/// Elementwise within 8ε of the scale of the product (the AVX path rounds with FMA, the
/// reference without: each complex product differs by a few ulps of |a||b|).
fn close(got: &[C], want: &[C], scale: f64) {
    assert_eq!(got.len(), want.len());
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).norm() <= 8.0 * f64::EPSILON * scale,
            "k={k}: {g} vs {w}"
        );
    }
}

/// `f(t)` on every tier t this CPU has, with t forced; checks that the tiers run are exactly
/// the available ones, the portable tier first.
fn on_every_tier(mut f: impl FnMut(Tier)) {
    let tiers = available_tiers();
    assert_eq!(tiers[0], Tier::Portable);
    let mut ran = Vec::new();
    for &t in &tiers {
        with_tier(t, || {
            assert_eq!(tier(), t);
            f(t);
        });
        ran.push(t);
    }
    assert_eq!(ran, tiers);
}

/// A table of blocks of 2^shift covering n entries (hi\[0\] = 1, the tables' precondition).
fn table(n: usize, shift: u32) -> Powers {
    let mut hi = data(n.div_ceil(1 << shift).max(1), 1.7);
    hi[0] = C::new(1.0, 0.0);
    Powers::new(hi, &data(1 << shift, 0.9))
}

/// Every pass against its scalar definition on every tier, for every length up to 40 (the
/// 8/4/2-wide loops and their tails) and two-level tables of blocks 4 and 8 (one and two
/// groups of four per block, many blocks, a partial last one) and of a single block. The
/// portable tier gives the definitions bit for bit (it is their loop).
#[test]
fn passes_match_their_definitions() {
    on_every_tier(|tier| {
        let exact = tier == Tier::Portable;
        for n in 0..=40 {
            let (a, b, t) = (data(n, 0.3), data(n.max(1), 1.1), data(n, 2.3));
            let mut d = vec![C::new(9.0, 9.0); n];
            let check = |got: &[C], want: &[C], scale: f64| {
                if exact {
                    assert_eq!(got, want, "n={n}");
                } else {
                    close(got, want, scale);
                }
            };

            // The squared norm the checked passes return (summed in another order).
            let sq: f64 = a.iter().map(|z| z.norm_sqr()).sum();
            let norm_ok = |v: f64| {
                assert!((v - sq).abs() <= 1e-14 * sq.max(1.0), "n={n}: {v}");
            };
            let mut y = a.clone();
            norm_ok(mul_assign(&mut y, &b));
            check(&y, &(0..n).map(|k| a[k] * b[k]).collect::<Vec<_>>(), 4.0);
            norm_ok(copy_to(&mut d, &a));
            assert_eq!(d, a);
            norm_ok(norm_sqr(&a));

            let single = n.next_power_of_two().max(4).trailing_zeros();
            for shift in [2, 3, single] {
                let bl = 1usize << shift;
                let lo = data(bl, 0.9);
                let mut hi = data(n.div_ceil(bl).max(1), 1.7);
                hi[0] = C::new(1.0, 0.0); // the tables' precondition
                let g = Powers::new(hi.clone(), &lo);
                let want: Vec<C> = (0..n)
                    .map(|k| a[k] * (hi[k >> shift] * lo[k % bl]))
                    .collect();
                norm_ok(mul_powers_to(&mut d, &a, &g));
                check(&d, &want, 16.0);
                let mut y = a.clone();
                mul_powers_assign(&mut y, &g);
                check(&y, &want, 16.0);
                let mut y = t.clone();
                mul_powers_add(&mut y, &a, &g);
                check(
                    &y,
                    &(0..n).map(|k| t[k] + want[k]).collect::<Vec<_>>(),
                    16.0,
                );
                let mut c = vec![C::new(9.0, 9.0); n];
                norm_ok(copy_and_mul_powers_to(&mut c, &mut d, &a, &g));
                assert_eq!(c, a);
                check(&d, &want, 16.0);
            }
        }
    });
}

/// The strided copies against their definitions on every tier: every length up to 12,
/// strides 1 … 5, with and without a factor, storing and accumulating; nothing outside the
/// strided positions is written. The portable tier gives the definitions bit for bit.
#[test]
fn strided_copies_match_their_definitions() {
    let p = C::new(0.6, -0.8);
    on_every_tier(|tier| {
        let tol = |e: f64| if tier == Tier::Portable { 0.0 } else { e };
        for n in 0..=12 {
            for stride in 1..=5 {
                let len = if n == 0 { 0 } else { (n - 1) * stride + 1 };
                let (row, col) = (data(n, 0.4), data(len, 1.3));
                for f in [None, Some(p)] {
                    let g = |v: C| f.map_or(v, |p| p * v);
                    let mut d = vec![C::new(9.0, 9.0); len];
                    to_strided(&mut d, stride, &row, f);
                    for (i, v) in d.iter().enumerate() {
                        let want = if i % stride == 0 {
                            g(row[i / stride])
                        } else {
                            C::new(9.0, 9.0)
                        };
                        assert!(
                            (v - want).norm() <= tol(4.0 * f64::EPSILON),
                            "{n} {stride} {i}"
                        );
                    }
                    for add in [false, true] {
                        let mut d = data(n, 2.1);
                        from_strided(&mut d, &col, stride, f, add);
                        let base = data(n, 2.1);
                        for (j, v) in d.iter().enumerate() {
                            let t = g(col[j * stride]);
                            let want = if add { base[j] + t } else { t };
                            let e = tol(8.0 * f64::EPSILON);
                            assert!((v - want).norm() <= e, "{n} {stride} {j}");
                        }
                    }
                }
            }
        }
    });
}

/// A non-finite entry makes every checked pass's squared norm non-finite, wherever it sits,
/// on every tier.
#[test]
fn passes_flag_non_finite_inputs() {
    let n = 37;
    let b = data(n, 1.1);
    let mut hi = data(10, 1.7);
    hi[0] = C::new(1.0, 0.0);
    let tables = [
        Powers::new(hi.clone(), &data(4, 0.9)),
        Powers::new(hi[..5].to_vec(), &data(8, 0.9)),
        Powers::new(vec![C::new(1.0, 0.0)], &data(64, 0.9)),
    ];
    on_every_tier(|_| {
        for at in 0..n {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut a = data(n, 0.3);
                a[at] = if at % 2 == 0 {
                    C::new(bad, 0.0)
                } else {
                    C::new(0.5, bad)
                };
                let (mut d, mut c) = (vec![C::default(); n], vec![C::default(); n]);
                let bad = |v: f64| !v.is_finite();
                assert!(bad(norm_sqr(&a)), "{at}");
                assert!(bad(mul_assign(&mut a.clone(), &b)), "{at}");
                assert!(bad(copy_to(&mut d, &a)), "{at}");
                for g in &tables {
                    assert!(bad(mul_powers_to(&mut d, &a, g)), "{at}");
                    assert!(bad(copy_and_mul_powers_to(&mut c, &mut d, &a, g)), "{at}");
                }
            }
        }
    });
}

/// The results of the passes that have a vector form, on the thread's tier, for length n and
/// a table of blocks 2^shift; and their squared norms.
fn results(n: usize, shift: u32) -> (Vec<Vec<C>>, Vec<f64>) {
    let (a, b, t) = (data(n, 0.3), data(n, 1.1), data(n, 2.3));
    let g = table(n, shift);
    let (mut out, mut norms) = (Vec::new(), Vec::new());
    let mut y = a.clone();
    norms.push(mul_assign(&mut y, &b));
    out.push(y);
    let mut d = vec![C::default(); n];
    norms.push(mul_powers_to(&mut d, &a, &g));
    out.push(d);
    let mut y = a.clone();
    mul_powers_assign(&mut y, &g);
    out.push(y);
    let mut y = t.clone();
    mul_powers_add(&mut y, &a, &g);
    out.push(y);
    let (mut c, mut d) = (vec![C::default(); n], vec![C::default(); n]);
    norms.push(copy_and_mul_powers_to(&mut c, &mut d, &a, &g));
    out.extend([c, d]);
    let mut d = vec![C::default(); n];
    norms.push(copy_to(&mut d, &a));
    out.push(d);
    norms.push(norm_sqr(&a));
    let mut d = vec![C::default(); 3 * n];
    to_strided(&mut d, 3, &a, Some(C::new(0.6, -0.8)));
    out.push(d);
    let mut d = t.clone();
    from_strided(&mut d[..n / 2], &a, 2, Some(C::new(0.6, -0.8)), true);
    out.push(d);
    (out, norms)
}

/// Every vector tier against the portable tier, whose results are checked to be the
/// definitions' loops bit for bit (so the portable tier ran): equal to rounding (the squared
/// norms summed in other orders, the products rounded with FMA), and not the portable
/// results bit for bit (so the vector kernels ran). The AVX-512 passes give the AVX2 passes'
/// results bit for bit on lengths that are multiples of 4 (which the AVX2 passes run
/// entirely in their vector loops), for one-block and two-level tables.
#[test]
fn vector_tiers_match_the_portable_tier() {
    let cases: Vec<(usize, u32)> = (0..=72)
        .flat_map(|n: usize| {
            [2, 3, 4, n.next_power_of_two().max(8).trailing_zeros()].map(|s| (n, s))
        })
        .collect();
    let on = |t: Tier| -> Vec<_> {
        with_tier(t, || cases.iter().map(|&(n, s)| results(n, s)).collect())
    };
    let portable = on(Tier::Portable);
    for (&(n, shift), (out, norms)) in cases.iter().zip(&portable) {
        let (a, b, t) = (data(n, 0.3), data(n, 1.1), data(n, 2.3));
        let g = table(n, shift);
        let ag: Vec<C> = (0..n).map(|k| a[k] * g.at(k)).collect();
        let sq: f64 = a.iter().map(|z| z.norm_sqr()).sum();
        let mut strided = vec![C::default(); 3 * n];
        let p = C::new(0.6, -0.8);
        (0..n).for_each(|j| strided[3 * j] = p * a[j]);
        let mut gathered = t.clone();
        (0..n / 2).for_each(|j| gathered[j] += p * a[2 * j]);
        let want = [
            (0..n).map(|k| a[k] * b[k]).collect(),
            ag.clone(),
            ag.clone(),
            (0..n).map(|k| t[k] + ag[k]).collect(),
            a.clone(),
            ag,
            a.clone(),
            strided,
            gathered,
        ];
        assert_eq!(out[..], want[..], "n = {n}, shift {shift}");
        let mut acc = 0.0;
        a.iter().for_each(|z| acc += z.norm_sqr());
        assert_eq!(norms[..4], [acc; 4], "n = {n}");
        assert_eq!(norms[4], sq);
    }
    let mut avx2 = None;
    for tier in available_tiers().into_iter().skip(1) {
        let got = on(tier);
        let mut differs = false;
        for (((n, shift), (o1, q1)), (o0, q0)) in cases.iter().zip(&got).zip(&portable) {
            for (k, (x, y)) in o1.iter().zip(o0).enumerate() {
                close(x, y, 16.0);
                differs |= x != y;
                assert_eq!(
                    x.len(),
                    y.len(),
                    "{tier:?} pass {k}, n = {n}, shift {shift}"
                );
            }
            for (x, y) in q1.iter().zip(q0) {
                assert!((x - y).abs() <= 1e-14 * y.max(1.0), "{tier:?} n = {n}");
            }
        }
        assert!(
            differs,
            "{tier:?} gave the portable results bit for bit: did it run?"
        );
        if tier == Tier::Avx512 {
            let avx2: &Vec<_> = avx2.as_ref().expect("a CPU with AVX-512 has AVX2");
            for (((n, shift), (o1, _)), (o2, _)) in cases.iter().zip(&got).zip(avx2) {
                if n % 4 == 0 {
                    assert_eq!(o1, o2, "AVX-512 against AVX2, n = {n}, shift {shift}");
                }
            }
        }
        avx2 = Some(got);
    }
}
