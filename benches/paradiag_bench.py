#!/usr/bin/env python3
"""ParaDiag benchmark: P_α⁻¹ with diagonal spatial blocks (``_core._ParadiagDiagonal.solve``,
the one-pass Rust kernel) against the numpy three-liner and the same with pyFFTW plans.

    python benches/paradiag_bench.py         # after `maturin develop --release`

For each size (N_t, N_x) (default (256, 16384), (1024, 4096) and (64, 65536)) the problem is
backward Euler for the heat equation with the spatial operator diagonalised (eigenvalues
λ_i of the 1-D Dirichlet Laplacian, Δt = 1/N_t): columns c_0 = e_0, c_1 = −e_1, diagonals
a_0 = 1 + Δt·λ, a_1 = 1, α = 1e-4; R is random complex of shape (N_t, N_x). Each round times,
in turn:

* ``numpy``: ``Γ⁻¹·ifft(fft(Γ·R, axis=0) / den, axis=0)`` with Γ (shape (N_t, 1); real, as
  a user writes it for real α > 0), Γ⁻¹ and den = d @ diagonals (shape (N_t, N_x))
  precomputed (the baseline);
* ``pyfftw``: the same with ``pyfftw.builders.fft`` / ``ifft`` plans along axis 0,
  threads=2, FFTW_MEASURE, planned once before timing (if pyfftw is installed);
* ``lambdacirc``: ``p.solve(R)`` (GIL released, the rayon pool over tiles of columns), and
  ``lambdacirc out=``: ``p.solve(R, out=buf)`` into one reused result array, as an iteration
  calls it.

The results are checked equal to the numpy three-liner (relative 2-norm error ≤
64·ε·log₂N_t·cond(V), the round-off floor of both)
before timing. The CPU column (``time.process_time``, all threads of this process) shows
the work itself when the machine is shared: wall-time ratios can only reach the cores
actually free. Ratios are taken within each round (the machine's speed drifts between
rounds) and their median over ROUNDS rounds is printed: numpy/lambdacirc (target ≥ 5) and
pyfftw/lambdacirc (target ≥ 2).

Environment: BENCH_ROUNDS (7), BENCH_SIZES ("256x16384,1024x4096,64x65536"), BENCH_ALPHA (1e-4).
"""

import os
import statistics
import time

import numpy as np

from lambdacirc import _core

ROUNDS = int(os.environ.get("BENCH_ROUNDS", "7"))
SIZES = [tuple(int(v) for v in s.split("x"))
         for s in os.environ.get("BENCH_SIZES", "256x16384,1024x4096,64x65536").split(",")]
ALPHA = float(os.environ.get("BENCH_ALPHA", "1e-4"))


def problem(nt, nx):
    c0 = np.zeros(nt)
    c0[0] = 1.0
    c1 = np.zeros(nt)
    c1[1] = -1.0
    h = 1.0 / (nx + 1)
    lam = 4.0 / h**2 * np.sin(np.pi * np.arange(1, nx + 1) * h / 2) ** 2
    dt = 1.0 / nt
    cols = np.array([c0, c1])
    diags = np.array([1.0 + dt * lam, np.ones(nx)])
    rng = np.random.default_rng(0)
    r = rng.standard_normal((nt, nx)) + 1j * rng.standard_normal((nt, nx))
    return cols, diags, r


def timed(f):
    """(wall time, this process's CPU time over all its threads, result) of f()."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = f()
    return time.perf_counter() - t0, time.process_time() - c0, out


def paths_for(nt, nx):
    cols, diags, r = problem(nt, nx)
    n = np.arange(nt)
    # As a user writes it: for real α > 0 the scaling Γ is real (a real-times-complex product).
    if ALPHA > 0:
        g = (ALPHA ** (n / nt))[:, None]
    else:
        g = np.exp(n / nt * (np.log(abs(ALPHA)) + 1j * np.angle(ALPHA)))[:, None]
    ginv = 1.0 / g
    d = np.fft.fft(g * cols.T, axis=0)
    den = d @ diags

    def numpy_path():
        return ginv * np.fft.ifft(np.fft.fft(g * r, axis=0) / den, axis=0)

    p = _core._ParadiagDiagonal(cols, diags, ALPHA)
    out = np.empty((nt, nx), dtype=np.complex128)
    paths = {"numpy": numpy_path, "lambdacirc": lambda: p.solve(r),
             "lambdacirc out=": lambda: p.solve(r, out=out)}
    try:
        import pyfftw
        import pyfftw.builders

        a = pyfftw.empty_aligned((nt, nx), dtype="complex128")
        b = pyfftw.empty_aligned((nt, nx), dtype="complex128")
        fwd = pyfftw.builders.fft(a, axis=0, threads=2, planner_effort="FFTW_MEASURE")
        bwd = pyfftw.builders.ifft(b, axis=0, threads=2, planner_effort="FFTW_MEASURE")

        def fftw_path():
            np.multiply(g, r, out=fwd.input_array)
            f = fwd()
            np.divide(f, den, out=bwd.input_array)
            return ginv * bwd()

        paths["pyfftw"] = fftw_path
    except ImportError:
        print("pyfftw is not installed: the pyFFTW column is skipped")
    ref = numpy_path()
    for k, f in paths.items():
        got = f()
        err = np.linalg.norm(got - ref) / np.linalg.norm(ref)
        # Both sides round; the transforms amplify by cond(V) = |α|^{-(N_t-1)/N_t}.
        assert err <= 64 * np.finfo(float).eps * np.log2(nt) * abs(ALPHA) ** (-(nt - 1) / nt), (k, err)
    return paths


def main():
    print(f"P_α⁻¹, diagonal blocks (J = 2), α = {ALPHA:g}, complex R, {ROUNDS} interleaved "
          f"rounds, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} at start\n")
    for nt, nx in SIZES:
        paths = paths_for(nt, nx)
        times = {k: [] for k in paths}
        cpu = {k: [] for k in paths}
        for _ in range(ROUNDS):
            for k, f in paths.items():
                wall, c, _ = timed(f)
                times[k].append(wall)
                cpu[k].append(c)
        print(f"(N_t, N_x) = ({nt}, {nx}), load average {os.getloadavg()[0]:.2f} after\n")
        print("| path | median wall time | median CPU time (this process) |")
        print("|---|---|---|")
        for k, ts in times.items():
            print(f"| {k} | {statistics.median(ts) * 1e3:.1f} ms | "
                  f"{statistics.median(cpu[k]) * 1e3:.1f} ms |")
        print()
        for lc_k in ("lambdacirc", "lambdacirc out="):
            lc_t = times[lc_k]
            r_np = statistics.median(a / b for a, b in zip(times["numpy"], lc_t))
            print(f"numpy / {lc_k} (median of per-round ratios): {r_np:.1f}× (target ≥ 5×)")
            if "pyfftw" in times:
                r_fw = statistics.median(a / b for a, b in zip(times["pyfftw"], lc_t))
                print(f"pyfftw / {lc_k} (median of per-round ratios): {r_fw:.2f}× "
                      "(target ≥ 2×)")
        print()


if __name__ == "__main__":
    main()
