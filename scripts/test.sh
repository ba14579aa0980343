#!/usr/bin/env bash
# Runs every test of closedchain on a fresh machine: the Rust tests (unit, integration, doc,
# and each benchmark once), then builds the Python wheel into a private venv, installs the
# test dependencies from PyPI (pytest, numpy, pin = Pinocchio, the oracle; example-robot-data,
# the URDF corpus) and runs pytest.
#
# Usage: scripts/test.sh            (from anywhere)
# Env:   CC_VENV=path  venv to use/create (default: .venv in the repository)
#        PYTHON=python3 interpreter for the venv (CPython ≥ 3.9)
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust: cargo test (all targets, then doc tests)"
cargo test --all-targets
cargo test --doc

venv="${CC_VENV:-.venv}"
python="${PYTHON:-python3}"
echo "== Python: venv at $venv"
if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet "maturin>=1.9.4,<2" numpy pytest pin mcap matplotlib pandas "dask[distributed]" mypy example-robot-data
echo "== Python: building and installing the wheel"
rm -rf target/wheels
"$venv/bin/maturin" build --release --quiet --out target/wheels
"$venv/bin/python" -m pip install --quiet --force-reinstall --no-deps target/wheels/closedchain-*.whl
echo "== Python: pytest"
# pytest imports the installed wheel (./python holds only the pure-Python half of the package).
"$venv/bin/python" -m pytest tests/python -q -p no:cacheprovider
echo "== Python: mypy stubtest (python/closedchain/_native.pyi against the built module)"
"$venv/bin/python" -m mypy.stubtest closedchain._native
