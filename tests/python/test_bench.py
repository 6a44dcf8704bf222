"""Smoke tests of the benchmark scripts: benches/python_bench.py runs, every baseline agrees
with ``op @ x`` (the script asserts this before timing), and it prints one table row per case;
benches/simulate_bench.py runs and prints both approaches' ms per frame.

The timings themselves are not checked (tests check correctness; speed is the benchmark's).
"""

import os
import pathlib
import subprocess
import sys

BENCH = pathlib.Path(__file__).resolve().parents[2] / "benches" / "python_bench.py"


def test_python_bench_runs_and_prints_a_row_per_case():
    env = dict(os.environ, BENCH_REPEAT="2", BENCH_SECONDS="0.001", BENCH_WARMUP="0",
               BENCH_ROUND_WARMUP="0", BENCH_MAX_N="1024")
    res = subprocess.run([sys.executable, str(BENCH)], env=env, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    rows = [line for line in res.stdout.splitlines() if line.startswith("| ")]
    names = [r.split("|")[1].strip() for r in rows[1:]]
    assert names == ["N = 64", "N = 2^10", "(B, N) = (4096, 64)"]
    for r in rows[1:]:
        cells = [c.strip() for c in r.strip("|").split("|")]
        assert len(cells) == 11
        # op @ x for both λ, numpy.fft and scipy.fft were timed in every case.
        assert all(c.endswith("s") for c in cells[1:5]), r
        assert cells[7].endswith("×"), r


def test_python_bench_threads_table_prints_a_row_per_lambda():
    """The second table alone (BENCH_TABLE=threads) at N = 2^20: one row per λ, each with
    ``op @ x`` timed (pyFFTW's pairs, when installed, were checked against ``op @ x``)."""
    env = dict(os.environ, BENCH_REPEAT="1", BENCH_SECONDS="0.001", BENCH_WARMUP="0",
               BENCH_ROUND_WARMUP="0", BENCH_TABLE="threads", BENCH_MAX_THREADS_N=str(1 << 20))
    res = subprocess.run([sys.executable, str(BENCH)], env=env, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    rows = [line for line in res.stdout.splitlines() if line.startswith("| ")]
    cells = [[c.strip() for c in r.strip("|").split("|")] for r in rows[1:]]
    assert [c[:2] for c in cells] == [["2^20", "1"], ["2^20", "-1"], ["2^20", "1e-08"]]
    assert all(len(c) == 7 and c[2].endswith("s") for c in cells), rows


SIMULATE_BENCH = BENCH.with_name("simulate_bench.py")


def test_simulate_bench_runs_and_compares_both_approaches():
    """benches/simulate_bench.py on a short run: it writes the GIF (and checks its frames),
    and prints ms per frame of animate and of the former per-frame approach."""
    env = dict(os.environ, BENCH_STEPS="8", BENCH_OLD_FRAMES="3", BENCH_ROUNDS="1",
               MPLBACKEND="Agg")
    res = subprocess.run([sys.executable, str(SIMULATE_BENCH)], env=env, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert "9 frames" in lines[0]
    for name in ("animate", "old"):
        (row,) = [ln for ln in lines if ln.split()[:1] == [name] and len(ln.split()) == 3]
        assert all(float(v) > 0 for v in row.split()[1:]), row
    assert any(ln.startswith("old / animate") for ln in lines)
