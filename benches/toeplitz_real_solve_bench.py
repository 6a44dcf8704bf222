"""The real-arithmetic Toeplitz solve against the complex one, same run (interleaved
repetitions, the minimum of each):

T = T_n(θ⁴ + 1) (lc.Toeplitz.from_symbol: an even symbol, so T is real), b = ones, Strang PCG
to rtol 1e-10, n = 2^16 and 2^20. "real": T.solve(b) with float64 b (Toeplitz::solve of f64:
real-FFT products, float64 x); "complex": the same T and the same b as complex128 (the complex
solve, which the real data took before). Also prints both solves' iteration counts and
residuals and the relative difference of the two solutions.

    python benches/toeplitz_real_solve_bench.py [--reps 11]
"""

import argparse
import time

import numpy as np

import lambdacirc as lc
from toeplitz_bench import interleaved  # benches/ is the script's directory, on sys.path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=11)
    a = ap.parse_args()
    print("| n | from_symbol (ms) | real solve (ms) | complex solve (ms) | complex / real | iterations real, complex | residual real, complex | ‖x_r − x_c‖/‖x_c‖ |")
    print("|---|---|---|---|---|---|---|---|")
    for n in (2**16, 2**20):
        t0 = time.perf_counter()
        T = lc.Toeplitz.from_symbol(lambda th: th**4 + 1, n)
        build = time.perf_counter() - t0
        assert T.is_real
        b = np.ones(n)
        bc = b.astype(np.complex128)
        opts = dict(preconditioner="strang", method="cg", rtol=1e-10)
        ir = T.solve(b, full_output=True, **opts)
        ic = T.solve(bc, full_output=True, **opts)
        xr, xc = ir.x, ic.x
        assert xr.dtype == np.float64 and xc.dtype == np.complex128
        for x in (xr, xc):
            res = np.linalg.norm(T @ x - b) / np.linalg.norm(b)
            assert res <= 1e-10, res
        diff = np.linalg.norm(xr - xc) / np.linalg.norm(xc)
        reps = a.reps if n < 2**20 else max(3, a.reps // 2)
        t = interleaved({"real": lambda: T.solve(b, **opts), "complex": lambda: T.solve(bc, **opts)}, reps)
        print(
            f"| 2^{n.bit_length() - 1} | {build * 1e3:.0f} | {t['real'] * 1e3:.1f} | {t['complex'] * 1e3:.1f} | "
            f"{t['complex'] / t['real']:.2f} | {ir.iterations}, {ic.iterations} | "
            f"{ir.residual:.1e}, {ic.residual:.1e} | {diff:.1e} |"
        )


if __name__ == "__main__":
    main()
