#!/usr/bin/env python3
"""Python-side product benchmark: ``op @ x`` against the FFT three-liner.

    python benches/python_bench.py            # after `maturin develop --release`

For each case it times (one product or one batch per call, in interleaved repeats: see
``interleaved_times``):

* ``op @ x`` for λ = −1 (the diagonalised kernel with its scaling D) and λ = 1 (D = I), and
  for the (B, N) cases ``op.apply(x)``, the product of each row (the last axis; ``op @ x``
  would map the columns, as numpy's matmul);
* the numpy.fft three-liner ``D * fft(w * ifft(x / D))`` (w = μ; numpy's ifft carries 1/N);
* the same with scipy.fft (``workers=1`` for one vector, ``workers=2`` for batches);
* pyFFTW, if installed: FFTW_MEASURE plans on preallocated aligned buffers, the pointwise
  steps done in place with numpy ``out=``, 1/N folded into w; 1 thread for one vector,
  2 threads for batches;
* the dense numpy product for N ≤ 1024.

It prints one markdown table of medians and the ratios (baseline time / ``op @ x`` time in
the same round, the median over the rounds, so > 1 means ``op @ x`` is faster). Every
baseline is checked against ``op @ x`` first.

A second table (``BENCH_TABLE=threads`` runs only it, ``BENCH_TABLE=products`` only the first)
compares one long product on every core with FFTW's: ``op @ x`` at N = 2^20 and 2^22 for
λ = 1, −1 and 1e-8 (lambdacirc splits one product over rayon's pool, two threads on a 2-core
machine) against pyFFTW's bare pair on 2 threads (backward FFT, the multiply by w in place,
forward FFT, FFTW_MEASURE plans on aligned buffers, no scaling passes: less work than any
λ-circulant product) and on 1 thread.

Environment: BENCH_REPEAT (rounds, 7), BENCH_SECONDS (per timed repeat, 0.05), BENCH_WARMUP
(seconds of calls before timing, 0.3), BENCH_ROUND_WARMUP (seconds of calls before each
timed repeat, 0.15), BENCH_MAX_N (skip cases with a longer last axis) and
BENCH_MAX_THREADS_N (the same for the second table; BENCH_MAX_N when unset, else 2^22).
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
MAX_N = int(os.environ.get("BENCH_MAX_N", str(1 << 20)))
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
# Untimed calls before each timed repeat. OpenBLAS's threads keep spinning for a while after
# the dense batch product returns: in the 40 calls right after it, the 2-thread (4096, 64)
# batch of `op @ x` took 2.0–2.4 ms against 1.0–1.3 ms after its own calls (1.0–1.3 ms both
# ways with OPENBLAS_NUM_THREADS=1; five rounds each).
ROUND_WARMUP_SECONDS = float(os.environ.get("BENCH_ROUND_WARMUP", "0.15"))


def interleaved_times(fns):
    """Seconds per call of each fn() in `fns` (a dict), one list of REPEAT entries each.

    Each fn is first called for WARMUP_SECONDS and its calls per repeat chosen to take about
    TARGET_SECONDS. The repeats are then interleaved: round r times every fn once, in turn,
    each after ROUND_WARMUP_SECONDS of untimed calls, so the entries r of two lists were
    measured within about a second of each other.

    The warm-up matters on the 2-core VM this was measured on: the first ~0.2 s of repeated
    2-thread batch calls in a fresh process ran at 2–3× the steady time (2.4–3.4 ms against
    1.12 ms for (4096, 64)), which moved a 7-repeat median. The interleaving matters because
    that VM's speed changes by up to 2× within seconds (numpy's ``x + x`` on 64 entries took
    0.9 µs and 1.8 µs in consecutive measurements): timed one after the other, two methods can be
    measured in different states and their ratio be off by that factor.
    """
    number = {}
    for k, fn in fns.items():
        end = timeit.default_timer() + WARMUP_SECONDS
        while timeit.default_timer() < end:
            fn()
        t = timeit.timeit(fn, number=1)
        number[k] = max(1, int(TARGET_SECONDS / max(t, 1e-9)))
    times = {k: [] for k in fns}
    for _ in range(REPEAT):
        for k, fn in fns.items():
            end = timeit.default_timer() + ROUND_WARMUP_SECONDS
            while timeit.default_timer() < end:
                fn()
            times[k].append(timeit.timeit(fn, number=number[k]) / number[k])
    return times


def median(ts):
    return None if ts is None else float(np.median(ts))


def fmt(t):
    if t is None:
        return "–"
    if t < 1e-6:
        return f"{t * 1e9:.0f} ns"
    if t < 1e-3:
        return f"{t * 1e6:.2f} µs"
    return f"{t * 1e3:.2f} ms"


def ratio(base, ours):
    """Median over the rounds of base/ours (the two timed seconds apart in each round)."""
    if base is None:
        return "–"
    return f"{np.median(np.asarray(base) / np.asarray(ours)):.2f}×"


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
    # A (B, N) batch holds its vectors as rows: op.apply maps the last axis.
    ref = op.apply(x) if batch else op @ x
    scale = np.linalg.norm(ref)

    def check(y, what):
        err = np.linalg.norm(y - ref) / scale
        assert err < 1e-10, f"{what}: relative difference {err:.2e}"

    if batch:
        fns = {"op": lambda: op.apply(x), "op1": lambda: op1.apply(x)}
    else:
        fns = {"op": lambda: op @ x, "op1": lambda: op1 @ x}

    def np_three():
        return d * np.fft.fft(mu * np.fft.ifft(x / d))

    check(np_three(), "numpy.fft")
    fns["numpy"] = np_three

    workers = 2 if batch else 1

    def sp_three():
        return d * scipy.fft.fft(mu * scipy.fft.ifft(x / d, workers=workers), workers=workers)

    check(sp_three(), "scipy.fft")
    fns["scipy"] = sp_three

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
        fns["fftw"] = fftw_three

    if n <= 1024:
        a_dense = np.asarray(op.to_dense())
        if batch:
            at = np.ascontiguousarray(a_dense.T)
            dense = lambda: x @ at  # noqa: E731
        else:
            dense = lambda: a_dense @ x  # noqa: E731
        check(dense(), "dense")
        fns["dense"] = dense
    times = interleaved_times(fns)
    return {k: times.get(k) for k in ("op", "op1", "numpy", "scipy", "fftw", "dense")}


THREAD_CASES = [1 << 20, 1 << 22]


def run_threads(n):
    """Times of ``op @ x`` for λ = 1, −1, 1e-8 and of pyFFTW's bare pair on 2 and 1 threads."""
    rng = np.random.default_rng(2)
    m = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    x = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    ops = {lam: lambdacirc.LambdaCirculant(m, lam) for lam in (1.0, -1.0, 1e-8)}
    fns = {f"op{lam:g}": (lambda op=op: op @ x) for lam, op in ops.items()}
    if HAVE_FFTW:
        # The bare pair is the circulant (λ = 1) product: checked against op @ x.
        mu = np.asarray(ops[1.0].eigenvalues())
        ref = ops[1.0] @ x
        for threads in (2, 1):
            a = pyfftw.empty_aligned(n, dtype="complex128")
            b = pyfftw.empty_aligned(n, dtype="complex128")
            c = pyfftw.empty_aligned(n, dtype="complex128")
            bwd = pyfftw.FFTW(a, b, direction="FFTW_BACKWARD", flags=("FFTW_MEASURE",),
                              threads=threads)
            fwd = pyfftw.FFTW(b, c, direction="FFTW_FORWARD", flags=("FFTW_MEASURE",),
                              threads=threads)
            w = mu / n
            a[:] = x

            def pair(bwd=bwd, fwd=fwd, b=b, c=c, w=w):
                bwd.execute()
                np.multiply(b, w, out=b)
                fwd.execute()
                return c

            err = np.linalg.norm(pair() - ref) / np.linalg.norm(ref)
            assert err < 1e-10, f"pyFFTW pair: relative difference {err:.2e}"
            fns[f"fftw{threads}"] = pair
    return interleaved_times(fns)


def threads_table():
    cases = [n for n in THREAD_CASES if n <= MAX_THREADS_N]
    if not cases:
        return
    print("\nOne product on every core: `op @ x` (rayon's pool) against pyFFTW's bare pair; "
          "ratio = median over the rounds of pyFFTW-2 / op @ x (> 1: op @ x faster)\n")
    print("| N | λ | op @ x | pyFFTW pair, 2 threads | pyFFTW pair, 1 thread "
          "| pyFFTW-2/op | pyFFTW-1/op |")
    print("|---|---|---|---|---|---|---|")
    for n in cases:
        t = run_threads(n)
        for lam in (1.0, -1.0, 1e-8):
            ours = t[f"op{lam:g}"]
            f2, f1 = t.get("fftw2"), t.get("fftw1")
            print(f"| 2^{n.bit_length() - 1} | {lam:g} | {fmt(median(ours))} "
                  f"| {fmt(median(f2))} | {fmt(median(f1))} | {ratio(f2, ours)} "
                  f"| {ratio(f1, ours)} |", flush=True)


# The second table's largest N: BENCH_MAX_THREADS_N, else BENCH_MAX_N when set, else 2^22.
MAX_THREADS_N = int(os.environ.get("BENCH_MAX_THREADS_N",
                                   os.environ.get("BENCH_MAX_N", str(1 << 22))))
TABLE = os.environ.get("BENCH_TABLE", "all")


def main():
    print(f"lambdacirc {getattr(lambdacirc, '__version__', '?')}, numpy {np.__version__}, "
          f"scipy {scipy.__version__}, pyFFTW "
          f"{pyfftw.__version__ if HAVE_FFTW else 'not installed'}; "
          f"medians of {REPEAT} interleaved repeats; ratio = median of baseline / (op @ x, "
          f"λ = −1) in the same repeat\n")
    if TABLE == "threads":
        threads_table()
        return
    print("| case | op @ x (λ=−1) | op @ x (λ=1) | numpy.fft | scipy.fft | pyFFTW | dense "
          "| numpy/op | scipy/op | pyFFTW/op | dense/op |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for shape, name in CASES:
        if shape[-1] > MAX_N:
            continue
        t = run_case(shape)
        med = {k: median(v) for k, v in t.items()}
        print(f"| {name} | {fmt(med['op'])} | {fmt(med['op1'])} | {fmt(med['numpy'])} "
              f"| {fmt(med['scipy'])} | {fmt(med['fftw'])} | {fmt(med['dense'])} "
              f"| {ratio(t['numpy'], t['op'])} | {ratio(t['scipy'], t['op'])} "
              f"| {ratio(t['fftw'], t['op'])} | {ratio(t['dense'], t['op'])} |", flush=True)
    if TABLE != "products":
        threads_table()


if __name__ == "__main__":
    main()
