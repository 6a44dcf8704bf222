"""The real-data products against the complex path on the same real data.

For a real operator and real x, ``op @ x`` takes the real path (float64); the baseline is the
complex path on the same values, given as a complex128 array (so the baseline does not pay
the conversion of x: the ratio is the kernels' and the bindings'). Each round times both back
to back, in alternating order; the median ratio over the rounds and its 10th-90th percentile
range are printed (shared machines drift). Single product, one vector.

    python benches/real_bench.py            # 2^16 and 2^20, λ = 1, −1, 1e-6, 3
    python benches/real_bench.py --quick    # fewer rounds
"""

import argparse
import time

import numpy as np

import lambdacirc as lc


def per_call(f, reps):
    t = time.perf_counter()
    for _ in range(reps):
        f()
    return (time.perf_counter() - t) / reps


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    rounds = 7 if args.quick else 21
    rng = np.random.default_rng(1)
    print("| N | λ | real (median) | complex (median) | ratio real/complex | 10th–90th | speed-up |")
    print("|---|---|---|---|---|---|---|")
    for lg in (16, 20):
        n = 1 << lg
        m = rng.standard_normal(n)
        x = rng.standard_normal(n)
        xc = x.astype(np.complex128)
        reps = max(10, 3_000_000 // n)
        for lam in (1.0, -1.0, 1e-6, 3.0):
            op = lc.LambdaCirculant(m, lam=lam)
            real = lambda: op @ x  # noqa: E731
            cplx = lambda: op @ xc  # noqa: E731
            real()
            cplx()
            rs, ts_r, ts_c = [], [], []
            for r in range(rounds):
                if r % 2 == 0:
                    a = per_call(real, reps)
                    b = per_call(cplx, reps)
                else:
                    b = per_call(cplx, reps)
                    a = per_call(real, reps)
                rs.append(a / b)
                ts_r.append(a)
                ts_c.append(b)
            rs.sort()
            k = rounds // 10
            med = rs[rounds // 2]
            print(
                f"| 2^{lg} | {lam:g} | {np.median(ts_r) * 1e3:.3f} ms | {np.median(ts_c) * 1e3:.3f} ms "
                f"| {med:.2f}× | {rs[k]:.2f}–{rs[rounds - 1 - k]:.2f}× | {1 / med:.2f}× |"
            )


if __name__ == "__main__":
    main()
