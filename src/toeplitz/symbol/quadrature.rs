//! The adaptive rule: the Romberg levels one at a time, each block's FFT added into the
//! running sums, the real/even detection and the Romberg table with its error estimate
//! (the module docs of `symbol`).

use super::blocks::{Blocks, Twiddles};
use super::endpoint::{estimates, EndSamples};
use super::*;
/// The adaptive rule (module docs): `sample(j)` returns f at the symmetric-grid indices j of
/// one call. Level 0 (the coarsest grid) first; each further level adds the odd points of
/// the next grid, block by block; Romberg extrapolation after each level, stopping once the
/// Romberg difference is at most [`TARGET`]·max|t_k|.
pub(super) fn quadrature<S>(n: usize, mut sample: S) -> Result<SymbolCoefficients>
where
    S: FnMut(&[usize]) -> Result<Vec<C>>,
{
    let b = Blocks::new(n);
    let m0 = b.m >> LEVELS;
    let per_call = (BLOCK / b.len).max(1);
    // Everything below at once, checked before anything is filled (a MemoryError naming the
    // bytes rather than an abort inside a later allocation or the FFT's plan): LEVELS + 3
    // coefficient sets of 2n − 1 values (the Romberg row, the running sums, the result), and
    // per call its points (index, θ, value, a copy for the mirror check) plus the FFT
    // buffers and the plan's twiddles and scratch, 4 values per block point.
    let coeffs =
        crate::alloc::checked_len::<C>("the symbol's quadrature", "", LEVELS + 3, 2 * n - 1)?;
    let call =
        crate::alloc::checked_len::<C>("the symbol's quadrature", "", 3, per_call * b.len + 1)?;
    let fft = crate::alloc::checked_len::<C>("the symbol's quadrature", "", 4, b.len)?;
    let total = coeffs
        .checked_add(call)
        .and_then(|t| t.checked_add(fft))
        .ok_or(Error::TooLarge {
            what: "the symbol's quadrature",
            bytes: u128::MAX,
            hint: "",
        })?;
    drop(try_with_capacity::<C>(
        "the symbol's quadrature",
        "",
        total,
    )?);
    let tw = Twiddles::new(b.m);
    let mut real = true;
    let mut even = true;
    // Running sums S(k) = Σ_i g_i e^{−2πiik/M} over the points so far: t_0…t_{n−1}, and for
    // complex samples t_{−1}…t_{−(n−1)} after them (for real ones S(−k) = conj(S(k))).
    let mut acc: Vec<C> =
        crate::alloc::try_filled("the symbol's quadrature", "", n, C::new(0.0, 0.0))?;
    // The last row of the Romberg table (module docs).
    let mut row: Vec<Vec<C>> = Vec::with_capacity(LEVELS + 1);
    let mut est = 0.0;
    let mut ffts = 0;
    // Samples scaled by 2^−shift when the largest lies outside 2^±256 (module docs).
    let mut top: Option<i32> = None;
    let mut shift = 0;
    // The block buffers, allocated fallibly once (the complex one when first needed).
    let what = "the quadrature's FFT buffers";
    let mut real_in: Vec<f64> = try_with_capacity(what, "", b.len)?;
    let mut real_out: Vec<C> = try_with_capacity(what, "", b.len / 2 + 1)?;
    let mut cbuf: Vec<C> = Vec::new();
    let mut pending: Vec<f64> = try_with_capacity(what, "", b.len)?;
    let mut idx: Vec<usize> = Vec::new();
    let mut levels = 0;
    // The samples next to 0 and ±π, and the endpoint-corrected coefficients once accepted.
    let mut ends = EndSamples::new(b.m);
    let mut corrected = None;
    // The plans are held for the whole rule (the cache may evict a long plan between blocks,
    // and planning 2^22 points again per block cost more than its transform).
    let mut real_plan = None;
    let mut complex_plan = None;
    let mut scratch: Vec<C> = Vec::new();
    for l in 0..=LEVELS {
        let blocks = b.level(l);
        for group in blocks.chunks(per_call) {
            idx.clear();
            idx.try_reserve_exact(group.len() * b.len + 1)
                .map_err(|_| Error::TooLarge {
                    what: "the symbol's quadrature grid",
                    bytes: crate::alloc::bytes_of::<usize>((group.len() * b.len + 1) as u128),
                    hint: "",
                })?;
            for &p in group {
                b.indices(p, &mut idx);
            }
            let values = sample(&idx)?;
            ends.record(&idx, &values);
            if let Some(e) = max_exponent(&values) {
                let e = top.map_or(e, |t| t.max(e));
                top = Some(e);
                let s = if (-256..=256).contains(&e) { 0 } else { e };
                if s != shift {
                    // Exact (a sum that underflows is below ε of the largest).
                    scale_pow2(&mut acc, shift - s);
                    row.iter_mut().for_each(|r| scale_pow2(r, shift - s));
                    shift = s;
                }
            }
            let mut at = 0;
            for &p in group {
                let count = b.len + usize::from(p == 0);
                let v = &values[at..at + count];
                at += count;
                if real && v.iter().any(|z| z.im != 0.0) {
                    real = false;
                    even = false;
                    // Complex from here on: the negative frequencies of the sums so far.
                    let conj: Vec<C> = acc[1..n].iter().map(|z| z.conj()).collect();
                    acc.extend(conj);
                    for r in row.iter_mut() {
                        let conj: Vec<C> = r[1..n].iter().map(|z| z.conj()).collect();
                        r.extend(conj);
                    }
                }
                if even {
                    even = mirror_check(&b, p, v, &mut pending);
                }
                let g = |q: usize| {
                    let z = if p == 0 && q == b.len / 2 {
                        // Halves first: (f(−π) + f(π))/2 even where the sum overflows.
                        v[q] * 0.5 + v[b.len] * 0.5
                    } else {
                        v[q]
                    };
                    if shift == 0 {
                        z
                    } else {
                        scalbn_c(z, -shift)
                    }
                };
                ffts += 1;
                if real {
                    real_in.clear();
                    real_in.extend((0..b.len).map(|q| g(q).re));
                    real_out.clear();
                    real_out.resize(b.len / 2 + 1, C::new(0.0, 0.0));
                    // The buffers have the plan's lengths, realfft's only error.
                    let plan = real_plan.get_or_insert_with(|| crate::fft::real_plans(b.len).fwd);
                    let need = plan.get_scratch_len();
                    grow(&mut scratch, need)?;
                    let status = plan.process_with_scratch(
                        &mut real_in,
                        &mut real_out,
                        &mut scratch[..need],
                    );
                    debug_assert!(status.is_ok(), "{status:?}");
                    let y = |k: usize| {
                        if k <= b.len / 2 {
                            real_out[k]
                        } else {
                            real_out[b.len - k].conj()
                        }
                    };
                    // Block p: Σ_q g_{qP+p} e^{−2πi(qP+p)k/M} = e^{−2πipk/M}·Y_p(k).
                    let mut m = 0;
                    for (k, a) in acc.iter_mut().enumerate() {
                        *a += tw.get(m) * y(k);
                        m = wrap_add(m, p, b.m);
                    }
                } else {
                    cbuf.clear();
                    grow(&mut cbuf, b.len)?;
                    cbuf.clear();
                    cbuf.extend((0..b.len).map(g));
                    let plan = complex_plan
                        .get_or_insert_with(|| crate::fft::plan(b.len, FftDirection::Forward));
                    let need = plan.get_inplace_scratch_len();
                    grow(&mut scratch, need)?;
                    plan.process_with_scratch(&mut cbuf, &mut scratch[..need]);
                    let mut m = 0;
                    for k in 0..n {
                        let w = tw.get(m);
                        acc[k] += w * cbuf[k];
                        if k > 0 {
                            acc[n - 1 + k] += w.conj() * cbuf[b.len - k];
                        }
                        m = wrap_add(m, p, b.m);
                    }
                }
            }
        }
        // The trapezoid sums of level l and one more row of the Romberg table.
        let inv = 1.0 / (m0 << l) as f64;
        let mut last = 0.0f64;
        let width = acc.len();
        // Level 0's trapezoid sums, which the update below overwrites, for the corrected
        // rule at level 1.
        let coarse = if l == 1 {
            let mut c = try_with_capacity("the symbol's quadrature", "", width)?;
            c.extend_from_slice(&row[0]);
            Some(c)
        } else {
            None
        };
        row.push(crate::alloc::try_filled(
            "the symbol's quadrature",
            "",
            width,
            C::new(0.0, 0.0),
        )?);
        for (k, a) in acc.iter().enumerate() {
            let mut carry = a * inv;
            for j in 1..=l {
                let w = 4f64.powi(j as i32);
                let old = row[j - 1][k];
                row[j - 1][k] = carry;
                let before = carry;
                carry = (carry * w - old) / (w - 1.0);
                if j == l {
                    // |T_{l,l} − T_{l,l−1}|²: the last row's two best entries (squares:
                    // no hypot per k, the same maximum).
                    last = last.max((carry - before).norm_sqr());
                }
            }
            row[l][k] = carry;
        }
        levels = l;
        let last = last.sqrt();
        let big = row[l]
            .iter()
            .map(|z| z.norm_sqr())
            .fold(0.0, f64::max)
            .sqrt();
        // The FFT sums' own rounding, ε·log₂M·max|t_k|: the estimate never claims less.
        let floor = f64::EPSILON * ((m0 << l).trailing_zeros() as f64) * big;
        est = last.max(floor);
        if l > 0 && last <= TARGET * big {
            break;
        }
        if let Some(coarse) = coarse {
            // Romberg has not converged at level 1: the endpoint-corrected rule on the
            // grids of levels 0 and 1, accepted when the two agree to TARGET.
            let (fine, diff) = estimates(&coarse, &row[0], n, m0, &ends, shift, &tw)?;
            let big = fine.iter().map(|z| z.norm_sqr()).fold(0.0, f64::max).sqrt();
            if diff <= TARGET * big {
                est = diff.max(f64::EPSILON * ((2 * m0).trailing_zeros() as f64) * big);
                corrected = Some(fine);
                break;
            }
        }
    }
    let endpoint_corrected = corrected.is_some();
    let mut best = match corrected {
        Some(c) => c,
        None => row.pop().unwrap_or_default(),
    };
    drop(row);
    let big = best.iter().map(|z| z.norm()).fold(0.0, f64::max);
    if est > REL_TOL * big {
        return Err(Error::InvalidArgument(format!(
            "from_symbol: the quadrature of the symbol's Fourier coefficients did not converge \
             (estimated error {est:e} against max|t_k| = {big:e}); the symbol must be smooth on \
             [-pi, 0] and [0, pi] and continuous at 0 (kinks at 0 and ±pi are fine)"
        )));
    }
    scale_pow2(&mut best, shift);
    if !best.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        return Err(Error::Overflow {
            what: "the symbol's Fourier coefficients",
        });
    }
    let est = scalbn(est, shift);
    let column: Vec<C> = if real {
        // Real samples: t_0 real; even ones: the cosine sums, imaginary parts exactly 0.
        best[..n]
            .iter()
            .enumerate()
            .map(|(k, z)| {
                if even || k == 0 {
                    C::new(z.re, 0.0)
                } else {
                    *z
                }
            })
            .collect()
    } else {
        best[..n].to_vec()
    };
    let row = if even {
        // Real and symmetric (a copy: conj would write −0 imaginary parts).
        column.clone()
    } else if real {
        // Hermitian by construction.
        column.iter().map(|z| z.conj()).collect()
    } else {
        let mut row = Vec::with_capacity(n);
        row.push(best[0]);
        row.extend_from_slice(&best[n..]);
        row
    };
    Ok(SymbolCoefficients {
        column,
        row,
        error_estimate: est,
        levels,
        endpoint_corrected,
        transforms: ffts,
        transform_len: b.len,
    })
}

/// `v` with at least `len` values (zeros appended), allocated fallibly.
pub(super) fn grow(v: &mut Vec<C>, len: usize) -> Result<()> {
    if v.len() < len {
        v.try_reserve_exact(len - v.len())
            .map_err(|_| Error::TooLarge {
                what: "the quadrature's FFT buffers",
                bytes: crate::alloc::bytes_of::<C>(len as u128),
                hint: "",
            })?;
        v.resize(len, C::new(0.0, 0.0));
    }
    Ok(())
}

/// (m + p) mod M for m < M, p < M.
pub(super) fn wrap_add(m: usize, p: usize, modulus: usize) -> usize {
    let s = m + p;
    if s >= modulus {
        s - modulus
    } else {
        s
    }
}

/// Whether block p's real samples `v` keep the symbol even: f(θ) == f(−θ) compared as
/// numbers. Block 0 and block P/2 are their own mirrors; for the pair (p, P − p) the first
/// one's samples wait in `pending` for the second's.
pub(super) fn mirror_check(b: &Blocks, p: usize, v: &[C], pending: &mut Vec<f64>) -> bool {
    let len = b.len;
    if p == 0 {
        // θ_{qP} mirrors θ_{(L−q)P}; at q = L/2 f(π) (v[L/2]) against f(−π) (v[L]).
        return (0..len).all(|q| v[q].re == v[(len - q) % len].re) && v[len / 2].re == v[len].re;
    }
    // θ of block p, point q, mirrors block P − p, point L − 1 − q.
    if 2 * p == b.count {
        return (0..len).all(|q| v[q].re == v[len - 1 - q].re);
    }
    if p < b.count / 2 {
        pending.clear();
        pending.extend(v.iter().map(|z| z.re));
        true
    } else {
        let ok = (0..len).all(|q| v[q].re == pending[len - 1 - q]);
        pending.clear();
        ok
    }
}

/// Romberg extrapolation of trapezoid results on grids of M_0, 2M_0, …, 2^L·M_0 points
/// (`levels[l]` on 2^l·M_0, each a set of coefficients): column j eliminates the M^{−2j}
/// term. Returns the extrapolated set and the estimate max|R^{(L)} − R^{(L−1)}| (the last
/// two diagonal entries of the table); one level: no extrapolation, estimate 0.
pub(crate) fn romberg(levels: Vec<Vec<C>>) -> (Vec<C>, f64) {
    let depth = levels.len().saturating_sub(1);
    let mut prev = levels;
    let mut second = Vec::new();
    for j in 1..=depth {
        let w = 4f64.powi(j as i32);
        let cur: Vec<Vec<C>> = prev
            .windows(2)
            .map(|p| {
                p[1].iter()
                    .zip(&p[0])
                    .map(|(fine, coarse)| (fine * w - coarse) / (w - 1.0))
                    .collect()
            })
            .collect();
        if j == depth {
            // The previous column's finest entry R^{(L−1)}.
            second = prev.pop().unwrap_or_default();
        }
        prev = cur;
    }
    let best = prev.pop().unwrap_or_default();
    let est = best
        .iter()
        .zip(&second)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    (best, est)
}
