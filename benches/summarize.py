#!/usr/bin/env python3
"""Print the medians of the last `cargo bench --bench apply` run (target/criterion) as
markdown tables, with ratios to the rustfft floor of the same N."""

import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")


def median_ns(group, fn, param):
    p = root / group / fn / str(param) / "new" / "estimates.json"
    if not p.exists():
        return None
    return json.loads(p.read_text())["median"]["point_estimate"]


def fmt(t):
    if t is None:
        return "–"
    if t < 1e4:
        return f"{t:.0f} ns"
    if t < 1e7:
        return f"{t / 1e3:.1f} µs"
    return f"{t / 1e6:.2f} ms"


def r(a, b):
    return "–" if a is None or b is None else f"{a / b:.2f}"


print("| N | floor (rustfft pair) | tfhe-fft unordered pair | fast λ=1 | fast λ=−1 | "
      "robust λ=1e-8 | dense | λ=1/floor | λ=−1/floor | robust/floor | dense/floor | "
      "λ=1/tfhe | λ=−1/tfhe |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for p in range(6, 21):
    n = 1 << p
    fl = median_ns("floor", "rustfft_pair", n)
    ft = median_ns("floor", "tfhe_unordered_pair", n)
    f1 = median_ns("fast", "lambda=1", n)
    fm = median_ns("fast", "lambda=-1", n)
    rb = median_ns("robust", "lambda=1e-8", n)
    de = median_ns("dense", "nalgebra", n)
    print(f"| 2^{p} | {fmt(fl)} | {fmt(ft)} | {fmt(f1)} | {fmt(fm)} | {fmt(rb)} | {fmt(de)} "
          f"| {r(f1, fl)} | {r(fm, fl)} | {r(rb, fl)} | {r(de, fl)} | {r(f1, ft)} | {r(fm, ft)} |")

print("\n| awkward N | op (λ=1) | rustfft pair of N | op / pair | nearest 2^k | op / fast(2^k, λ=1) |")
print("|---|---|---|---|---|---|")
for n, p2 in [(1000, 1024), (4099, 4096), (100003, 131072)]:
    op = median_ns("awkward", "lambda=1", n)
    fl = median_ns("awkward", "rustfft_pair", n)
    f2 = median_ns("fast", "lambda=1", p2)
    print(f"| {n} | {fmt(op)} | {fmt(fl)} | {r(op, fl)} | {p2} | {r(op, f2)} |")

print("\n| batch (B×N) | serial | parallel (default pool) | speed-up | ns per point (parallel) |")
print("|---|---|---|---|---|")
for b, n in [(4096, 64), (64, 16384)]:
    s = median_ns("batch", "serial", f"{b}x{n}")
    p = median_ns("batch", "parallel", f"{b}x{n}")
    print(f"| {b}×{n} | {fmt(s)} | {fmt(p)} | {r(s, p)} | {p / (b * n):.2f} |" if p else "")
