#!/usr/bin/env bash
# Builds the distributions and checks them:
#
#   bash scripts/wheel.sh [outdir]      (default target/dist)
#
# 1. the sdist (`maturin sdist`; any warning fails), its contents checked against the files
#    a build needs and the files it must not ship;
# 2. the wheel, built from the unpacked sdist (so the sdist is shown to build, without a
#    second compile), with zig as the linker against glibc 2.17: one manylinux2014 abi3
#    wheel for every CPython >= 3.9 (`auditwheel show` must report manylinux_2_17, and no
#    symbol of the extension may need a GLIBC version above 2.17);
# 3. the wheel installed into a fresh virtual environment: import, the version, one product
#    against numpy's dense product.
#
# LAMBDACIRC_SDIST_INSTALL=1 also installs the sdist itself into a fresh environment with
# pip (a second full compile, so not the default). PYTHON picks the interpreter (default
# python3). The build tools (maturin, ziglang, auditwheel) come from PyPI into their own
# environment; the Rust build cache is target/wheel.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
PY=${PYTHON:-python3}
OUT=${1:-target/dist}
case $OUT in /*) ;; *) OUT=$ROOT/$OUT ;; esac
WORK=$ROOT/target/wheel-check
TOOLS=$WORK/tools

step() {
    printf '== [wheel %dm%02ds] %s\n' $((SECONDS / 60)) $((SECONDS % 60)) "$*"
}
fail() {
    echo "scripts/wheel.sh: $*" >&2
    exit 1
}

rm -rf "$OUT" "$WORK"
mkdir -p "$OUT" "$WORK"

step "build tools (maturin, ziglang, auditwheel) into $TOOLS"
"$PY" -m venv "$TOOLS"
# At the versions scripts/constraints.txt pins (their ranges: BUILD_TOOLS in scripts/lock.py).
CONSTRAINTS=$ROOT/scripts/constraints.txt
"$TOOLS/bin/python" -m pip install --quiet -c "$CONSTRAINTS" --upgrade pip
"$TOOLS/bin/python" -m pip install --quiet --no-compile -c "$CONSTRAINTS" maturin ziglang auditwheel
# maturin --zig runs `python -m ziglang` with the python it finds first on PATH.
export PATH="$TOOLS/bin:$PATH"

step "sdist"
maturin sdist --out "$OUT" 2>&1 | tee "$WORK/sdist.log"
if grep -qi 'warn' "$WORK/sdist.log"; then
    fail "maturin sdist warned (see above)"
fi
SDIST=$(ls "$OUT"/lambdacirc-*.tar.gz)
TOP=$(basename "$SDIST" .tar.gz)
tar -tzf "$SDIST" | sed "s|^$TOP/||" | sort >"$WORK/sdist.files"
for f in PKG-INFO pyproject.toml Cargo.toml Cargo.lock build.rs README.md LICENSE-MIT \
    LICENSE-APACHE src/lib.rs src/python/mod.rs python/lambdacirc/__init__.py \
    python/lambdacirc/_core.pyi python/lambdacirc/py.typed; do
    grep -qx "$f" "$WORK/sdist.files" || fail "the sdist lacks $f"
done
if grep -E '^(target|scripts|\.ci|\.venv[^/]*|benches/.*\.py|tests/python)(/|$)' "$WORK/sdist.files"; then
    fail "the sdist ships the files listed above"
fi
echo "   $(wc -l <"$WORK/sdist.files") files, $(du -k "$SDIST" | cut -f1) kB: $SDIST"

step "wheel from the unpacked sdist (release build with zig for manylinux2014; several minutes)"
# --touch: the sources get the time of unpacking, so that cargo's cache (compared by mtime)
# rebuilds what changed since the last run.
tar -xzf "$SDIST" --touch -C "$WORK"
(cd "$WORK/$TOP" && CARGO_TARGET_DIR="$ROOT/target/wheel" \
    maturin build --release --zig --compatibility manylinux2014 --out "$OUT")
WHEEL=$(ls "$OUT"/lambdacirc-*.whl)
ARCH=$(uname -m)
case $(basename "$WHEEL") in
    *-cp39-abi3-*manylinux_2_17_$ARCH*.whl) ;;
    *) fail "not a cp39-abi3 manylinux_2_17 wheel: $WHEEL" ;;
esac

step "auditwheel show"
auditwheel show "$WHEEL" | tee "$WORK/auditwheel.log"
grep -q "\"manylinux_2_17_$ARCH\"" "$WORK/auditwheel.log" ||
    fail "auditwheel does not find the wheel consistent with manylinux_2_17 (manylinux2014)"
mkdir "$WORK/unzipped"
"$TOOLS/bin/python" -m zipfile -e "$WHEEL" "$WORK/unzipped"
SO=$(ls "$WORK"/unzipped/lambdacirc/_core*.so)
if command -v objdump >/dev/null; then
    GLIBC_MAX=$(objdump -T "$SO" | grep -o 'GLIBC_[0-9.]*' | sort -uV | tail -n 1)
    echo "   highest GLIBC symbol version needed: $GLIBC_MAX"
    [ "$(printf '%s\n' "$GLIBC_MAX" GLIBC_2.17 | sort -V | tail -n 1)" = GLIBC_2.17 ] ||
        fail "$SO needs $GLIBC_MAX (> 2.17)"
fi

# check_install VENV: the installed package imports, reports Cargo.toml's version, and one
# product matches numpy's dense product (scripts/check_install.py).
check_install() {
    (cd "$WORK" && "$1/bin/python" "$ROOT/scripts/check_install.py" "$ROOT/Cargo.toml")
}

# LAMBDACIRC_WHEEL_INSTALL_CHECK=0 leaves this check to the caller (scripts/test.sh runs it
# in its own test environment).
if [ "${LAMBDACIRC_WHEEL_INSTALL_CHECK:-1}" != 0 ]; then
    step "fresh environment: install the wheel, import, one product"
    "$PY" -m venv "$WORK/venv-wheel"
    "$WORK/venv-wheel/bin/python" -m pip install --quiet -c "$CONSTRAINTS" --upgrade pip
    "$WORK/venv-wheel/bin/python" -m pip install --quiet --no-compile -c "$CONSTRAINTS" "$WHEEL"
    check_install "$WORK/venv-wheel"
fi

if [ "${LAMBDACIRC_SDIST_INSTALL:-0}" = 1 ]; then
    step "fresh environment: install the sdist with pip (compiles again)"
    "$PY" -m venv "$WORK/venv-sdist"
    "$WORK/venv-sdist/bin/python" -m pip install --quiet -c "$CONSTRAINTS" --upgrade pip
    # PIP_CONSTRAINT (not -c) so that the isolated build environment's maturin is pinned too.
    PIP_CONSTRAINT=$CONSTRAINTS "$WORK/venv-sdist/bin/python" -m pip install --quiet "$SDIST"
    check_install "$WORK/venv-sdist"
fi
step "done: $WHEEL and $SDIST"
