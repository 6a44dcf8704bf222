#!/usr/bin/env bash
# The main job on a fresh machine: build and install lambdacirc (with plotting) into a
# virtual environment, then regenerate every figure of the paper with its summary table.
#
#   bash scripts/main.sh [outdir]      (default ./figures)
#
# PYTHON picks the interpreter (default python3), LAMBDACIRC_VENV the environment (default
# .venv). Each step is announced with the time since the start; the build's full output goes
# to $VENV/build.log, and its progress (crates compiled, a line whenever it is quiet for
# 30 s) to the terminal. The exit status is that of `lambdacirc figures` (1 when a
# prediction disagrees with its simulation).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
VENV=${LAMBDACIRC_VENV:-.venv}
OUT=${1:-figures}
# Every package, the build's maturin included, at the version scripts/constraints.txt pins
# (PIP_CONSTRAINT reaches pip's isolated build environment, where -c does not).
export PIP_CONSTRAINT=$PWD/scripts/constraints.txt

elapsed() {
    printf '%dm%02ds' $((SECONDS / 60)) $((SECONDS % 60))
}
step() {
    printf '== [%s] %s\n' "$(elapsed)" "$*"
}

# The build's output (pip --verbose, cargo) reduced to its milestones: pip's collecting and
# installing lines, every 20th crate cargo compiles, the crate itself, cargo's "Finished";
# and a line when nothing has come for 30 s, so that a long compile never looks like a hang.
show_build() {
    local line text n=0
    while true; do
        if IFS= read -r -t 30 line; then
            text=${line#"${line%%[![:space:]]*}"}  # without its indentation
            case $text in
                "Compiling lambdacirc "*)
                    n=$((n + 1))
                    echo "   [$(elapsed)] compiling the lambdacirc crate itself (the longest step, then linking)" ;;
                "Compiling "*)
                    n=$((n + 1))
                    if ((n % 20 == 0)); then echo "   [$(elapsed)] $n crates compiled"; fi ;;
                "Finished "*)
                    echo "   [$(elapsed)] Rust core compiled (crates: $n): ${text#Finished }" ;;
                "Collecting "* | "Installing build dependencies: started"* | "Building wheel for "*": started"* | \
                    "Installing collected packages"* | "Successfully installed"*)
                    echo "   [$(elapsed)] $text" ;;
            esac
        elif (($? > 128)); then
            echo "   [$(elapsed)] ... still building (crates compiled so far: $n)"
        else
            break
        fi
    done
}

step "1/4 virtual environment $VENV"
if [ -x "$VENV/bin/python" ]; then
    echo "   reusing $VENV"
else
    "$PY" -m venv "$VENV"
    echo "   created $VENV"
fi

step "2/4 upgrading pip"
"$VENV/bin/python" -m pip install --quiet --upgrade pip

step "3/4 building and installing lambdacirc with matplotlib (compiles the Rust core, about 5 minutes)..."
LOG="$VENV/build.log"
echo "   full output: $LOG"
if ! "$VENV/bin/python" -m pip install --verbose ".[plot]" 2>&1 | tee "$LOG" | show_build; then
    echo "lambdacirc: the build failed; the last lines of $LOG:" >&2
    tail -n 40 "$LOG" >&2
    exit 1
fi

step "4/4 regenerating the paper's 14 figures and summary.md into $OUT..."
status=0
MPLBACKEND=Agg "$VENV/bin/lambdacirc" figures --out "$OUT" || status=$?
if [ -f "$OUT/summary.md" ]; then
    echo
    cat "$OUT/summary.md"
fi
step "done (exit status $status)"
exit "$status"
