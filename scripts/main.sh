#!/usr/bin/env bash
# The main job on a fresh machine: build and install lambdacirc (with plotting) into a
# virtual environment, then regenerate every figure of the paper with its summary table.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
VENV=${LAMBDACIRC_VENV:-.venv}
[ -x "$VENV/bin/python" ] || "$PY" -m venv "$VENV"
"$VENV/bin/python" -m pip install --quiet --upgrade pip
"$VENV/bin/python" -m pip install --quiet ".[plot]"
MPLBACKEND=Agg "$VENV/bin/lambdacirc" figures --out "${1:-figures}"
cat "${1:-figures}/summary.md"
