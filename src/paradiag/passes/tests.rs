//! The AVX2 and portable forms of the passes against each other.

use super::*;

/// The AVX2 pass agrees with the portable one (to a few ulps: FMA) for odd and even
/// lengths and J = 1…3.
#[test]
fn avx2_matches_portable() {
    for n in [1usize, 2, 3, 6, 7, 8, 17] {
        for j in 1..=3usize {
            let s: Vec<C> = (0..j * n)
                .map(|m| C::new(1.0 + (m as f64).sin(), (m as f64 * 0.3).cos()))
                .collect();
            let a: Vec<C> = (0..j).map(|m| C::new(0.5 + m as f64, -0.25)).collect();
            let v0: Vec<C> = (0..n).map(|m| C::new(m as f64, 1.0 - m as f64)).collect();
            let mut want = v0.clone();
            portable::divide(&mut want, &s, &a);
            let mut got = v0.clone();
            divide(&mut got, &s, &a);
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).norm() <= 1e-15 * w.norm().max(1.0), "{g} {w}");
            }
            // The quotient itself: v·den = v0.
            for k in 0..n {
                let mut den = C::new(0.0, 0.0);
                for m in 0..j {
                    den += s[m * n + k] * a[m];
                }
                assert!((got[k] * den - v0[k]).norm() <= 1e-14 * v0[k].norm().max(1.0));
            }
        }
    }
}

/// The AVX2 pass's four-entry steps give the bits of its two-entry steps (the same
/// operations, four |den|² in one division): each pair of a long vector against the pass
/// on that pair alone.
#[test]
fn four_entry_steps_are_the_two_entry_steps() {
    let (n, j) = (12usize, 3usize);
    let s: Vec<C> = (0..j * n)
        .map(|m| C::new(1.0 + (m as f64).sin(), (m as f64 * 0.7).cos()))
        .collect();
    let a: Vec<C> = (0..j).map(|m| C::new(0.5 + m as f64, -0.25)).collect();
    let v0: Vec<C> = (0..n)
        .map(|m| C::new(m as f64 - 3.5, 1.0 / (1.0 + m as f64)))
        .collect();
    let mut whole = v0.clone();
    divide(&mut whole, &s, &a);
    for k in (0..n).step_by(2) {
        let mut pair = v0[k..k + 2].to_vec();
        let sp: Vec<C> = (0..j)
            .flat_map(|m| s[m * n + k..m * n + k + 2].to_vec())
            .collect();
        divide(&mut pair, &sp, &a);
        assert_eq!(pair, whole[k..k + 2], "entries {k}, {}", k + 1);
    }
}

/// The AVX2 and portable copies agree exactly in layout and to an ulp in value (FMA), and
/// the check finds a non-finite value wherever it is, for odd and even N_t and nb.
#[test]
fn transposes_agree_and_find_non_finite_values() {
    for (n_t, n_x, i0, nb) in [
        (1, 3, 0, 3),
        (2, 5, 1, 3),
        (5, 7, 2, 4),
        (6, 9, 0, 9),
        (7, 4, 3, 1),
    ] {
        let ld = n_t + 3;
        let s = Span {
            n_t,
            n_x,
            i0,
            nb,
            ld,
        };
        let src: Vec<C> = (0..n_t * n_x)
            .map(|k| C::new(k as f64, -(k as f64) * 0.5))
            .collect();
        let g: Vec<C> = (0..n_t)
            .map(|n| C::from_polar(1.0 + n as f64 * 0.1, n as f64))
            .collect();
        for pre in [None, Some(&g[..])] {
            let mut a = vec![C::new(0.0, 0.0); nb * ld];
            let mut b = a.clone();
            // SAFETY: the sizes match the Span.
            unsafe {
                portable::gather(src.as_ptr(), s, &mut a, pre);
                gather(src.as_ptr(), s, &mut b, pre);
            }
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).norm() <= 1e-15 * x.norm().max(1.0));
            }
            for bb in 0..nb {
                for n in 0..n_t {
                    let want = src[n * n_x + i0 + bb] * pre.map_or(C::new(1.0, 0.0), |p| p[n]);
                    assert!((a[bb * ld + n] - want).norm() <= 1e-15 * want.norm().max(1.0));
                }
            }
            let (mut d1, mut d2) = (
                vec![C::new(9.0, 9.0); n_t * n_x],
                vec![C::new(9.0, 9.0); n_t * n_x],
            );
            // SAFETY: as above.
            let (f1, f2) = unsafe {
                (
                    portable::scatter(&a, d1.as_mut_ptr(), s, pre),
                    scatter(&a, d2.as_mut_ptr(), s, pre),
                )
            };
            assert!(f1 && f2);
            for (x, y) in d1.iter().zip(&d2) {
                assert!((x - y).norm() <= 1e-15 * x.norm().max(1.0));
            }
            for k in 0..n_t * nb {
                let (n, bb) = (k % n_t, k / n_t);
                let mut bad = a.clone();
                bad[bb * ld + n] = C::new(0.0, if k % 2 == 0 { f64::INFINITY } else { f64::NAN });
                // SAFETY: as above.
                let (f1, f2) = unsafe {
                    (
                        portable::scatter(&bad, d1.as_mut_ptr(), s, pre),
                        scatter(&bad, d2.as_mut_ptr(), s, pre),
                    )
                };
                assert!(!f1 && !f2, "n_t={n_t} nb={nb} k={k}");
            }
        }
    }
}
