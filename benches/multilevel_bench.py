#!/usr/bin/env python3
"""Multilevel products against the FFT code users write, ratios in the same run.

    python benches/multilevel_bench.py        # after `maturin develop --release`

Cases (shape (1024, 1024), complex x unless stated; every baseline checked against the
library's product first):

* 2-level circulant, λ = (1, 1): ``op @ x`` (x flat, C order) against the scipy.fft
  three-liner ``fft2(w * ifft2(X))`` (w = the eigenvalues, precomputed as the library
  precomputes them; ``workers=2``) — the same cost as ``ifft2(fft2(m) * fft2(X))`` with
  fft2(m) precomputed, written for the row convention Φ[j,k] = m[(k − j) mod n] — and
  against pyFFTW's 2-threaded fft2/ifft2 pair (FFTW_MEASURE plans on aligned buffers, the
  product in place, 1/N folded into w), if pyFFTW is installed;
* λ = (−1, e^{0.3i}): against the three-liner with its scalings, ``D * fft2(w * ifft2(X / D))``
  (D = the outer product of the levels' γ_l^{j_l}, precomputed);
* BTTB, real t and x: ``T @ x`` against ``scipy.signal.fftconvolve(u, X, mode="valid")``
  (u = t reversed on both axes: the same T x).

Timing: ``interleaved_times`` of benches/python_bench.py (warm-up, interleaved repeats);
the ratio is the median over the rounds of baseline time / library time in the same round
(> 1: the library is faster). Environment: BENCH_REPEAT etc. as python_bench.py.
"""

import os
import sys

import numpy as np
import scipy.fft
import scipy.signal

import lambdacirc as lc

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from python_bench import fmt, interleaved_times, median  # noqa: E402

try:
    import pyfftw

    HAVE_FFTW = True
except ImportError:  # pragma: no cover - optional
    HAVE_FFTW = False

SHAPE = (1024, 1024)
RNG = np.random.default_rng(3)


def ratios(base, mine):
    return float(np.median(np.array(base) / np.array(mine)))


def check(got, want, what):
    err = np.linalg.norm(got - want) / np.linalg.norm(want)
    assert err <= 1e-12, f"{what}: {err:e}"


def circulant_case(lams):
    m = RNG.standard_normal(SHAPE) + 1j * RNG.standard_normal(SHAPE)
    op = lc.MultilevelCirculant(m, lams)
    X = RNG.standard_normal(SHAPE) + 1j * RNG.standard_normal(SHAPE)
    x = X.ravel()
    w = op.eigenvalues()
    n1, n2 = SHAPE
    g1 = np.exp(1j * np.angle(lams[0]) / n1 * np.arange(n1)) * abs(lams[0]) ** (np.arange(n1) / n1)
    g2 = np.exp(1j * np.angle(lams[1]) / n2 * np.arange(n2)) * abs(lams[1]) ** (np.arange(n2) / n2)
    D = np.outer(g1, g2)
    plain = all(l == 1 for l in lams)
    fns = {"op": lambda: op @ x}
    if plain:
        fns["scipy"] = lambda: scipy.fft.fft2(w * scipy.fft.ifft2(X, workers=2), workers=2)
    else:
        fns["scipy"] = lambda: D * scipy.fft.fft2(w * scipy.fft.ifft2(X / D, workers=2), workers=2)
    want = op @ x
    check(fns["scipy"]().ravel(), want, "scipy three-liner")
    if HAVE_FFTW and plain:
        a = pyfftw.empty_aligned(SHAPE, dtype="complex128")
        b = pyfftw.empty_aligned(SHAPE, dtype="complex128")
        c = pyfftw.empty_aligned(SHAPE, dtype="complex128")
        # Unnormalised FFTW transforms: ifft2 without 1/N, so w/N.
        bwd = pyfftw.FFTW(a, b, axes=(0, 1), direction="FFTW_BACKWARD", flags=("FFTW_MEASURE",), threads=2)
        fwd = pyfftw.FFTW(b, c, axes=(0, 1), direction="FFTW_FORWARD", flags=("FFTW_MEASURE",), threads=2)
        wn = w / (n1 * n2)

        def fftw_pair():
            a[...] = X
            bwd.execute()
            np.multiply(b, wn, out=b)
            fwd.execute()
            return c

        check(fftw_pair().ravel(), want, "pyFFTW")
        fns["fftw"] = fftw_pair
    return interleaved_times(fns)


def bttb_case():
    n1, n2 = SHAPE
    t = RNG.standard_normal((2 * n1 - 1, 2 * n2 - 1))
    T = lc.MultilevelToeplitz(t, SHAPE)
    X = RNG.standard_normal(SHAPE)
    x = X.ravel()
    u = np.ascontiguousarray(t[::-1, ::-1])
    fns = {
        "op": lambda: T @ x,
        "fftconvolve": lambda: scipy.signal.fftconvolve(u, X, mode="valid"),
    }
    check(fns["fftconvolve"]().ravel(), T @ x, "fftconvolve")
    return interleaved_times(fns)


def main():
    print(f"lambdacirc, numpy {np.__version__}, scipy {scipy.__version__}, pyFFTW "
          f"{pyfftw.__version__ if HAVE_FFTW else 'not installed'}; shape {SHAPE}; load average "
          f"{os.getloadavg()[0]:.1f}\n")
    print("| case | library | baseline | baseline time | ratio (baseline/library) |")
    print("|---|---|---|---|---|")
    t = circulant_case((1.0, 1.0))
    print(f"| circulant λ=(1,1) | {fmt(median(t['op']))} | scipy.fft three-liner, workers=2 "
          f"| {fmt(median(t['scipy']))} | {ratios(t['scipy'], t['op']):.2f} |")
    if "fftw" in t:
        print(f"| circulant λ=(1,1) | {fmt(median(t['op']))} | pyFFTW fft2 pair, 2 threads "
              f"| {fmt(median(t['fftw']))} | {ratios(t['fftw'], t['op']):.2f} |")
    t = circulant_case((-1.0, np.exp(0.3j)))
    print(f"| circulant λ=(−1,e^0.3i) | {fmt(median(t['op']))} | scipy.fft three-liner with "
          f"scalings, workers=2 | {fmt(median(t['scipy']))} | {ratios(t['scipy'], t['op']):.2f} |")
    t = bttb_case()
    print(f"| BTTB (real) | {fmt(median(t['op']))} | scipy.signal.fftconvolve valid "
          f"| {fmt(median(t['fftconvolve']))} | {ratios(t['fftconvolve'], t['op']):.2f} |")
    print(f"\nload average at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
