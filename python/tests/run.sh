#!/usr/bin/env bash
# The Python package's tests, as a user would meet it: a fresh virtual environment, pytest,
# numpy and pandas from the package registry, `pip install ./python` (maturin comes from the
# registry through the build's isolation), then pytest on python/tests and the examples.
#
# Exit 0: passed; 1: failed; 77: skipped (the reason is printed).
# Usage: python/tests/run.sh [path/to/entrain]   (the CLI to compare with; default
#        target/release/entrain, built by the tests when absent)
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
skip() { echo "python tests SKIPPED: $*"; exit 77; }

PY=${PYTHON:-python3}
command -v "$PY" >/dev/null || skip "no $PY on this machine"
"$PY" -c 'import sys; sys.exit(sys.version_info < (3, 9))' || skip "$PY is older than 3.9"

VENV=$(mktemp -d /tmp/entrain-venv.XXXXXX)
trap 'rm -rf "$VENV"' EXIT
echo "== a fresh virtual environment in $VENV"
"$PY" -m venv "$VENV" || skip "$PY -m venv failed (Debian: apt-get install python3-venv)"
if ! "$VENV/bin/pip" install --quiet --disable-pip-version-check pytest numpy pandas; then
    skip "pytest, numpy and pandas could not be installed from the package registry"
fi
echo "== pip install ./python"
"$VENV/bin/pip" install --quiet --disable-pip-version-check ./python
BIN=${1:-$ROOT/target/release/entrain}
case $BIN in /*) ;; *) BIN=$ROOT/$BIN ;; esac   # the tests run from another folder
export ENTRAIN_BIN=$BIN
echo "== pytest python/tests"
# From outside the source tree, so `import entrain` is the installed package, not python/entrain.
cd "$VENV"
"$VENV/bin/python" -m pytest -q -p no:cacheprovider "$ROOT/python/tests"
echo "== the examples"
"$VENV/bin/python" "$ROOT/python/examples/paper_thresholds.py" "$VENV/out-paper" | tail -4
"$VENV/bin/python" "$ROOT/python/examples/bench_vectorised.py" 2000 2
