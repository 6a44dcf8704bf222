#!/usr/bin/env python3
"""Python-side product benchmark: ``op @ x`` against the FFT three-liner.

    python benches/python_bench.py            # after `maturin develop --release`

For each case it times (median of ``timeit.repeat``, one product or one batch per call):

* ``op @ x`` for λ = −1 (the diagonalised kernel with its scaling D) and λ = 1 (D = I);
* the numpy.fft three-liner ``D * fft(w * ifft(x / D))`` (w = μ; numpy's ifft carries 1/N);
* the same with scipy.fft (``workers=1`` for one vector, ``workers=2`` for batches);
* pyFFTW, if installed: FFTW_MEASURE plans on preallocated aligned buffers, the pointwise
  steps done in place with numpy ``out=``, 1/N folded into w; 1 thread for one vector,
  2 threads for batches;
* the dense numpy product for N ≤ 1024.

It prints one markdown table of medians and the ratios (baseline time / ``op @ x`` time, so
> 1 means ``op @ x`` is faster). Every baseline is checked against ``op @ x`` first.
"""

import os
import timeit

import numpy as np
import scipy.fft

import lambdacirc

try:
    import pyfftw

    HAVE_FFTW = True
except ImportError:  # pragma: no cover - optional
    HAVE_FFTW = False

REPEAT = int(os.environ.get("BENCH_REPEAT", "7"))
TARGET_SECONDS = float(os.environ.get("BENCH_SECONDS", "0.05"))  # per repeat

CASES = [
    ((64,), "N = 64"),
    ((1 << 10,), "N = 2^10"),
    ((1 << 16,), "N = 2^16"),
    ((1 << 20,), "N = 2^20"),
    ((4096, 64), "(B, N) = (4096, 64)"),
    ((64, 16384), "(B, N) = (64, 16384)"),
]


WARMUP_SECONDS = float(os.environ.get("BENCH_WARMUP", "0.3"))


def median_time(fn):
    """Median seconds per call of fn(), after WARMUP_SECONDS of calls.

    The warm-up matters on the 2-core VM this was measured on: the first ~0.2 s of repeated
    2-thread batch calls in a fresh process ran at 2–3× the steady time (2.4–3.4 ms against
    1.12 ms for (4096, 64)), which moved a 7-repeat median.
    """
    end = timeit.default_timer() + WARMUP_SECONDS
    while timeit.default_timer() < end:
        fn()
    t = timeit.timeit(fn, number=1)
    number = max(1, int(TARGET_SECONDS / max(t, 1e-9)))
    times = timeit.repeat(fn, number=number, repeat=REPEAT)
    return float(np.median(times)) / number


def fmt(t):
    if t is None:
        return "–"
    if t < 1e-6:
        return f"{t * 1e9:.0f} ns"
    if t < 1e-3:
        return f"{t * 1e6:.2f} µs"
    return f"{t * 1e3:.2f} ms"


def ratio(base, ours):
    return "–" if base is None else f"{base / ours:.2f}×"


def run_case(shape):
    rng = np.random.default_rng(1)
    n = shape[-1]
    batch = len(shape) > 1
    m = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    x = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    op = lambdacirc.LambdaCirculant(m, -1.0)
    op1 = lambdacirc.LambdaCirculant(m, 1.0)
    # D = diag(γ^k), γ = e^{iπ/N}; μ = eigenvalues (paper's order: μ_l = Σ m_k γ^k e^{−2πikl/N}).
    d = np.exp(1j * np.pi * np.arange(n) / n)
    mu = np.asarray(op.eigenvalues())
    ref = op @ x
    scale = np.linalg.norm(ref)

    def check(y, what):
        err = np.linalg.norm(y - ref) / scale
        assert err < 1e-10, f"{what}: relative difference {err:.2e}"

    times = {}
    times["op"] = median_time(lambda: op @ x)
    times["op1"] = median_time(lambda: op1 @ x)

    def np_three():
        return d * np.fft.fft(mu * np.fft.ifft(x / d))

    check(np_three(), "numpy.fft")
    times["numpy"] = median_time(np_three)

    workers = 2 if batch else 1

    def sp_three():
        return d * scipy.fft.fft(mu * scipy.fft.ifft(x / d, workers=workers), workers=workers)

    check(sp_three(), "scipy.fft")
    times["scipy"] = median_time(sp_three)

    times["fftw"] = None
    if HAVE_FFTW:
        a = pyfftw.empty_aligned(shape, dtype="complex128")
        b = pyfftw.empty_aligned(shape, dtype="complex128")
        c = pyfftw.empty_aligned(shape, dtype="complex128")
        threads = 2 if batch else 1
        bwd = pyfftw.FFTW(a, b, axes=(-1,), direction="FFTW_BACKWARD",
                          flags=("FFTW_MEASURE",), threads=threads)
        fwd = pyfftw.FFTW(b, c, axes=(-1,), direction="FFTW_FORWARD",
                          flags=("FFTW_MEASURE",), threads=threads)
        w = mu / n
        dinv = 1.0 / d

        def fftw_three():
            np.multiply(x, dinv, out=a)
            bwd.execute()
            np.multiply(b, w, out=b)
            fwd.execute()
            np.multiply(c, d, out=c)
            return c

        check(fftw_three(), "pyFFTW")
        times["fftw"] = median_time(fftw_three)

    times["dense"] = None
    if n <= 1024:
        a_dense = np.asarray(op.to_dense())
        if batch:
            at = np.ascontiguousarray(a_dense.T)
            dense = lambda: x @ at  # noqa: E731
        else:
            dense = lambda: a_dense @ x  # noqa: E731
        check(dense(), "dense")
        times["dense"] = median_time(dense)
    return times


def main():
    print(f"lambdacirc {getattr(lambdacirc, '__version__', '?')}, numpy {np.__version__}, "
          f"scipy {scipy.__version__}, pyFFTW "
          f"{pyfftw.__version__ if HAVE_FFTW else 'not installed'}; "
          f"medians of {REPEAT} repeats; ratio = baseline / (op @ x, λ = −1)\n")
    print("| case | op @ x (λ=−1) | op @ x (λ=1) | numpy.fft | scipy.fft | pyFFTW | dense "
          "| numpy/op | scipy/op | pyFFTW/op | dense/op |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for shape, name in CASES:
        t = run_case(shape)
        print(f"| {name} | {fmt(t['op'])} | {fmt(t['op1'])} | {fmt(t['numpy'])} "
              f"| {fmt(t['scipy'])} | {fmt(t['fftw'])} | {fmt(t['dense'])} "
              f"| {ratio(t['numpy'], t['op'])} | {ratio(t['scipy'], t['op'])} "
              f"| {ratio(t['fftw'], t['op'])} | {ratio(t['dense'], t['op'])} |", flush=True)


if __name__ == "__main__":
    main()
