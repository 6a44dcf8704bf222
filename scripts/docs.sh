#!/usr/bin/env bash
# The documentation site, built from the sources into target/docs/html:
#
#   bash scripts/docs.sh            build (Sphinx -W, nitpicky; the gallery's examples run)
#   bash scripts/docs.sh --check    build, then check it as a reader would
#                                   (scripts/check_site.py: links, Chromium, screenshots in
#                                   target/docs/screenshots)
#
# The environment: LAMBDACIRC_DOCS_PYTHON names an interpreter whose environment already has
# lambdacirc with its `docs` extra (scripts/test.sh passes its test environment's), else
# LAMBDACIRC_DOCS_VENV (default .venv-docs) is created or reused and lambdacirc[docs] built
# and installed there (compiles the Rust core, about 5 minutes; again only when src/, python/,
# Cargo.toml, Cargo.lock or pyproject.toml changed since), every package at the version
# scripts/constraints.txt pins. PYTHON picks the interpreter for it (default python3; Sphinx 9
# needs >= 3.11).
#
# The Rust API documentation (cargo doc, target/doc) is copied into target/docs/html/rust;
# `cargo doc --no-deps` runs when target/doc has no lambdacirc. With
# LAMBDACIRC_DOCS_RUSTDOC_READY=FILE, the script waits for FILE to exist instead (another job
# runs cargo doc: no second cargo fighting for the build lock). LAMBDACIRC_DOCS_CHROMIUM_READY
# =FILE likewise waits for FILE before the check (the browser being installed meanwhile).
set -euo pipefail
cd "$(dirname "$0")/.."
CHECK=0
case ${1:-} in
    --check) CHECK=1 ;;
    "") ;;
    *) echo "usage: bash scripts/docs.sh [--check]" >&2; exit 2 ;;
esac
OUT=target/docs/html
SHOTS=target/docs/screenshots
export PIP_CONSTRAINT=$PWD/scripts/constraints.txt

step() {
    printf '== [docs %dm%02ds] %s\n' $((SECONDS / 60)) $((SECONDS % 60)) "$*"
}
# wait_for FILE WHAT: until FILE exists (at most 20 minutes).
wait_for() {
    local n=0
    until [ -e "$1" ]; do
        if ((n == 0)); then step "waiting for $2 ($1)"; fi
        if ((n >= 1200)); then echo "scripts/docs.sh: $2 never came ($1)" >&2; exit 1; fi
        sleep 1
        n=$((n + 1))
    done
}

if [ -n "${LAMBDACIRC_DOCS_PYTHON:-}" ]; then
    DPY=$LAMBDACIRC_DOCS_PYTHON
    step "environment: $DPY"
else
    VENV=${LAMBDACIRC_DOCS_VENV:-.venv-docs}
    DPY=$VENV/bin/python
    if [ ! -x "$DPY" ]; then
        step "virtual environment $VENV"
        "${PYTHON:-python3}" -m venv "$VENV"
    fi
    # (Re)installed when the package's sources changed since the last install: the pages
    # show the installed docstrings.
    STAMP=$VENV/.lambdacirc-installed
    if [ ! -f "$STAMP" ] || [ -n "$(find src python Cargo.toml Cargo.lock pyproject.toml \
            -newer "$STAMP" -print -quit)" ]; then
        step "lambdacirc[docs] into $VENV (compiles the Rust core; output in $VENV/build.log)"
        "$DPY" -m pip install --quiet --upgrade pip
        if ! "$DPY" -m pip install ".[docs]" >"$VENV/build.log" 2>&1; then
            tail -n 40 "$VENV/build.log" >&2
            echo "scripts/docs.sh: installing lambdacirc[docs] failed (log: $VENV/build.log)" >&2
            exit 1
        fi
        touch "$STAMP"
    else
        step "reusing $VENV (lambdacirc installed from the current sources)"
    fi
fi
"$DPY" -c 'import sys; sys.exit(sys.version_info < (3, 11))' ||
    { echo "scripts/docs.sh: Sphinx 9 needs Python >= 3.11 ($DPY is older)" >&2; exit 1; }

step "sphinx-build -W (warnings are errors) into $OUT"
rm -rf "$OUT"
# -E: every page from the sources (no stale environment); the gallery still reuses the output
# of examples that did not change (its own checksums in docs/auto_examples).
MPLBACKEND=Agg OPENBLAS_NUM_THREADS=1 "$DPY" -m sphinx -b html -E -W --keep-going -q \
    docs "$OUT"

if [ -n "${LAMBDACIRC_DOCS_RUSTDOC_READY:-}" ]; then
    wait_for "$LAMBDACIRC_DOCS_RUSTDOC_READY" "cargo doc"
elif [ ! -f target/doc/lambdacirc/index.html ]; then
    step "cargo doc --no-deps (the Rust API documentation)"
    RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --quiet
fi
rm -rf "$OUT/rust"
cp -r target/doc "$OUT/rust"
# cargo doc --no-deps writes no index of its crates; rustdoc's help and settings pages link one.
cat >"$OUT/rust/index.html" <<'EOF'
<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>lambdacirc: Rust API</title>
<meta http-equiv="refresh" content="0; url=lambdacirc/index.html"></head>
<body><p>The Rust API: <a href="lambdacirc/index.html">the crate lambdacirc</a>.</p></body></html>
EOF
step "built: $(find "$OUT" -name '*.html' -not -path "$OUT/rust/*" | wc -l) pages, the crate docs in $OUT/rust"

if ((CHECK)); then
    if [ -n "${LAMBDACIRC_DOCS_CHROMIUM_READY:-}" ]; then
        wait_for "$LAMBDACIRC_DOCS_CHROMIUM_READY" "the Chromium install"
    fi
    # The reader's tour: the index, an API page, a guide page and a gallery example (the
    # first, or the gallery's index when there is none).
    GALLERY=$(cd "$OUT" && ls auto_examples/plot_*.html 2>/dev/null | head -n 1 || true)
    step "checking the site as a reader would (scripts/check_site.py; screenshots in $SHOTS)"
    rm -rf "$SHOTS"
    "$DPY" scripts/check_site.py "$OUT" index.html api/operators.html contract.html \
        "${GALLERY:-auto_examples/index.html}" --screenshots "$SHOTS" --foreign rust
fi
step "done: $OUT/index.html"
