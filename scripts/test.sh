#!/usr/bin/env bash
# The whole test suite on a fresh machine, in two tracks that run side by side:
#
#   Rust:   cargo fmt --check, clippy (every target, with the python feature), cargo doc;
#           then cargo test (unit, integration, the allocation-counting binaries, each bench
#           routine once, the doc tests with the README's Rust example);
#   Python: the sdist and the manylinux2014 wheel built and checked (scripts/wheel.sh), that
#           wheel installed into a fresh virtual environment, then the type checks, pytest
#           and the documentation site (scripts/docs.sh --check, in that environment) side
#           by side.
#
# Why side by side: pytest, the type checks and the wheel's final codegen-units = 1 crate use
# one core each; the Rust compiles fill the other (docs/performance.md, "The test loop").
# Each step prints its start time since the beginning; the Rust track's own output goes to
# target/test-logs/rust.log and is printed when the Python track is done (or as soon as the
# Rust track fails). The exit status is non-zero when either track fails.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
VENV=${LAMBDACIRC_TEST_VENV:-.venv-test}
LOGS=target/test-logs
mkdir -p "$LOGS"
RUST_LOG=$LOGS/rust.log
# Files that say a step of another job is done (the site's build waits for them).
RUSTDOC_DONE=$LOGS/cargo-doc.done
CHROMIUM_DONE=$LOGS/chromium.done
rm -f "$RUSTDOC_DONE" "$CHROMIUM_DONE"

step() {
    printf '== [%dm%02ds] %s\n' $((SECONDS / 60)) $((SECONDS % 60)) "$*"
}

# The Rust track (its output in $RUST_LOG; fd 3 is the terminal, where its steps are shown).
rust_track() {
    # Whatever happens, the site's build stops waiting for cargo doc when this track ends.
    trap 'touch "$RUSTDOC_DONE"' EXIT
    rstep() {
        step "rust: $*"
        step "rust: $*" >&3
    }
    rstep "cargo fmt --check, cargo clippy -D warnings, cargo doc"
    cargo fmt --check
    # One pass over every target with the bindings on: no code is compiled only without them.
    cargo clippy --all-targets --features python -- -D warnings
    RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --quiet
    touch "$RUSTDOC_DONE"
    rstep "cargo test (optimised, profile test-release: the accuracy tests sweep N up to 1e5)"
    cargo test --profile test-release --all-targets
    cargo test --profile test-release --doc
    rstep "done"
}

exec 3>&1
# The site's reader check needs Chromium: Debian's package when it is missing (as root), in
# the background from the start, so that its download overlaps the builds.
if [ -x "${CHROMIUM:-/usr/bin/chromium}" ]; then
    touch "$CHROMIUM_DONE"
elif [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    step "chromium is missing: apt-get install chromium, in the background ($LOGS/chromium.log)"
    # The whole group in the background (a bare `cmd; touch &` backgrounds the touch only).
    {
        { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends chromium
        } >"$LOGS/chromium.log" 2>&1 </dev/null
        touch "$CHROMIUM_DONE"
    } &
else
    step "chromium is missing and cannot be installed here (not root): the site's check will fail"
    touch "$CHROMIUM_DONE"
fi
# Its own process group (set -m), so that a failure of the Python track stops it whole.
set -m
rust_track >"$RUST_LOG" 2>&1 </dev/null &
RUST_PID=$!
set +m
RUST_STATUS=
DOCS_PID=
trap '[ -n "$RUST_STATUS" ] || kill -- -"$RUST_PID" 2>/dev/null || true
      [ -z "$DOCS_PID" ] || kill -- -"$DOCS_PID" 2>/dev/null || true' EXIT

# rust_status [wait]: sets RUST_STATUS once the Rust track has ended (waits for it with
# "wait"); a failure prints its log and ends the run.
rust_status() {
    if [ -z "$RUST_STATUS" ] && { [ "${1:-}" = wait ] || ! kill -0 "$RUST_PID" 2>/dev/null; }; then
        RUST_STATUS=0
        wait "$RUST_PID" || RUST_STATUS=$?
        if [ "$RUST_STATUS" != 0 ]; then
            cat "$RUST_LOG"
            step "the Rust track failed (exit $RUST_STATUS; its log above, also in $RUST_LOG)"
            exit 1
        fi
    fi
}

step "python: the sdist and the wheel, built and checked (scripts/wheel.sh)"
# Its own install check runs below, in the test environment (one environment, not two).
LAMBDACIRC_WHEEL_INSTALL_CHECK=0 bash scripts/wheel.sh target/dist
rust_status

step "python: fresh virtual environment: install that wheel with the test extras"
rm -rf "$VENV"
"$PY" -m venv "$VENV"
# Every package at the version scripts/constraints.txt pins (scripts/lock.py writes it), so a
# fresh machine resolves the same tools and gets the same answer.
"$VENV/bin/python" -m pip install --quiet -c scripts/constraints.txt --upgrade pip
WHEEL=$(ls target/dist/lambdacirc-*.whl)
# --no-compile: the bytecode of the modules a test imports is written when it is first
# imported; compiling every installed module up front costs 14 s of CPU.
"$VENV/bin/python" -m pip install --quiet --no-compile -c scripts/constraints.txt "$WHEEL[test,docs]"
"$VENV/bin/python" scripts/check_install.py Cargo.toml
rust_status

# The type checks beside pytest (each keeps one core busy; neither writes what the other
# reads), their output in $TYPES_LOG, printed when pytest is done.
TYPES_LOG=$LOGS/typecheck.log
step "python: type checks (stubtest, mypy --strict, basedpyright) and pytest, side by side"
PYTHON="$VENV/bin/python" bash scripts/typecheck.sh >"$TYPES_LOG" 2>&1 </dev/null &
TYPES_PID=$!
# The documentation site beside them, in the test environment (the wheel and the docs extra
# are there: no second build); the crate docs come from the Rust track's cargo doc (no second
# cargo for the build lock), the browser from the install above. Its output in $DOCS_LOG.
DOCS_LOG=$LOGS/docs.log
step "python: the documentation site (scripts/docs.sh --check), beside them"
set -m   # its own process group, stopped whole if the run ends early
# bash's own `time` (no /usr/bin/time needed): its line ends the log.
(
    TIMEFORMAT="docs: %R s wall, %U s user, %S s system (CPU, the browser's included)"
    time LAMBDACIRC_DOCS_PYTHON="$VENV/bin/python" LAMBDACIRC_DOCS_RUSTDOC_READY="$RUSTDOC_DONE" \
        LAMBDACIRC_DOCS_CHROMIUM_READY="$CHROMIUM_DONE" bash scripts/docs.sh --check
) >"$DOCS_LOG" 2>&1 </dev/null &
DOCS_PID=$!
set +m
PYTEST_STATUS=0
# numpy's BLAS on one thread: the Rust track and the type checks keep the other core busy, so
# BLAS worker threads would only spin (test_nonlinear.py: 16.6 → 11.8 s of CPU).
(cd tests/python && MPLBACKEND=Agg OPENBLAS_NUM_THREADS=1 "../../$VENV/bin/python" -m pytest -q \
    -p no:cacheprovider .) ||
    PYTEST_STATUS=$?
TYPES_STATUS=0
wait "$TYPES_PID" || TYPES_STATUS=$?
step "python: the type checks' log"
cat "$TYPES_LOG"
[ "$TYPES_STATUS" = 0 ] || { step "the type checks failed (exit $TYPES_STATUS; their log above)"; exit 1; }
DOCS_STATUS=0
wait "$DOCS_PID" || DOCS_STATUS=$?
step "python: the documentation site's log"
cat "$DOCS_LOG"
DOCS_PID=
[ "$DOCS_STATUS" = 0 ] || { step "the documentation site failed (exit $DOCS_STATUS; its log above)"; exit 1; }
[ "$PYTEST_STATUS" = 0 ] || { step "pytest failed (exit $PYTEST_STATUS)"; exit 1; }

step "python: done; waiting for the Rust track"
rust_status wait
cat "$RUST_LOG"
step "all passed (the Rust track's log above, also in $RUST_LOG)"
