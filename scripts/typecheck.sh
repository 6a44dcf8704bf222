#!/usr/bin/env bash
# The type checks: the stubs against the compiled module (mypy's stubtest, the whole package),
# then mypy --strict and basedpyright (standard mode) on tests/typing/: the assert_type file
# and the README's Python examples, extracted afresh. Needs lambdacirc installed in $PYTHON's
# environment with the test extras (mypy, basedpyright). Exit status non-zero on any error.
# LAMBDACIRC_README=path checks the examples of another README (a draft) instead.
set -euo pipefail
PY=${PYTHON:-python3}
# An absolute interpreter path: the checks run from tests/typing.
PY=$("$PY" -c 'import sys; print(sys.executable)')
README=${LAMBDACIRC_README:+$(realpath -m "$LAMBDACIRC_README")}
cd "$(dirname "$0")/../tests/typing"
# mypy's cache outside the tree (it would otherwise land in tests/typing/.mypy_cache).
MYPY_CACHE_DIR=$(mktemp -d)
export MYPY_CACHE_DIR
trap 'rm -rf "$MYPY_CACHE_DIR"' EXIT

echo "== stubtest lambdacirc (the stubs against the installed extension) =="
# From tests/typing, so the installed package is the one imported, not python/lambdacirc.
# Every check runs; the status is that of the first failure.
status=0
"$PY" -m mypy.stubtest lambdacirc --concise --mypy-config-file mypy.ini \
    --allowlist stubtest-allowlist.txt || status=1

echo "== mypy --strict: the stubs and typed modules, tests/typing (README examples included) =="
"$PY" extract_readme.py readme_examples.py ${README:+"$README"}
# The package's own typed files are checked as files (errors in an installed package are not
# reported when it is only imported).
(cd ../../python && "$PY" -m mypy --strict --config-file ../tests/typing/mypy.ini \
    lambdacirc/_core.pyi lambdacirc/_typing.py lambdacirc/presets.py lambdacirc/paradiag/ lambdacirc/_executor.py \
    lambdacirc/preconditioners.py lambdacirc/_linop.py lambdacirc/_choices.py lambdacirc/_result.py) || status=1
"$PY" -m mypy --strict --config-file mypy.ini check_types.py readme_examples.py || status=1

echo "== basedpyright (standard mode): the same files =="
"$PY" -m basedpyright --pythonpath "$PY" -p pyrightconfig.json || status=1
exit "$status"
