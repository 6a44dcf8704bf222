"""preconditioners.superoptimal against one Toeplitz product T @ x of the same T, same run
(interleaved rounds, the minimum of each; the machine is shared), complex T and x.

    python benches/superoptimal_bench.py [--reps 5] [--sizes 4096 65536 1048576]
"""

import argparse

import numpy as np

import lambdacirc as lc
import lambdacirc.preconditioners as pc
from toeplitz_bench import interleaved  # benches/ is the script's directory


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--sizes", type=int, nargs="+", default=[4096, 2**16, 2**20])
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    print("| N | superoptimal (ms) | T @ x (ms) | ratio |")
    print("|---|---|---|---|")
    for n in args.sizes:
        c = rng.normal(size=n) + 1j * rng.normal(size=n)
        r = rng.normal(size=n) + 1j * rng.normal(size=n)
        c[0] = r[0] = n  # a dominant diagonal: T. Chan's circulant is far from singular
        T = lc.Toeplitz(c, r)
        x = rng.normal(size=n) + 1j * rng.normal(size=n)
        t = interleaved({"so": lambda: pc.superoptimal(T), "mv": lambda: T @ x}, args.reps)
        print(f"| 2^{int(np.log2(n))} | {t['so'] * 1e3:.1f} | {t['mv'] * 1e3:.2f} "
              f"| {t['so'] / t['mv']:.1f} |")


if __name__ == "__main__":
    main()
