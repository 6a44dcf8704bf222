#!/usr/bin/env bash
# The whole test suite on a fresh machine: Rust (unit, integration, doc tests, README
# example), then the sdist and the manylinux2014 wheel built and checked (scripts/wheel.sh),
# then that wheel installed into a fresh virtual environment, the type checks, then pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
VENV=${LAMBDACIRC_TEST_VENV:-.venv-test}

# Each step with the time since the start, so a slow step shows where the time goes.
step() {
    printf '== [%dm%02ds] %s\n' $((SECONDS / 60)) $((SECONDS % 60)) "$*"
}

step "cargo fmt --check, cargo clippy -D warnings"
cargo fmt --check
cargo clippy --all-targets -- -D warnings
cargo clippy --features python -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --quiet

step "cargo test (optimised, profile test-release: the accuracy tests sweep N up to 1e5)"
cargo test --profile test-release --all-targets
cargo test --profile test-release --doc

step "the sdist and the wheel, built and checked (scripts/wheel.sh)"
bash scripts/wheel.sh target/dist

step "fresh virtual environment: install that wheel with the test extras"
rm -rf "$VENV"
"$PY" -m venv "$VENV"
# Every package at the version scripts/constraints.txt pins (scripts/lock.py writes it), so a
# fresh machine resolves the same tools and gets the same answer.
"$VENV/bin/python" -m pip install --quiet -c scripts/constraints.txt --upgrade pip
WHEEL=$(ls target/dist/lambdacirc-*.whl)
"$VENV/bin/python" -m pip install --quiet -c scripts/constraints.txt "$WHEEL[test]"

step "type checks (stubtest, mypy --strict, basedpyright)"
PYTHON="$VENV/bin/python" bash scripts/typecheck.sh

step "pytest"
cd tests/python
MPLBACKEND=Agg "../../$VENV/bin/python" -m pytest -q -p no:cacheprovider .
