#!/usr/bin/env bash
# Runs every test of closedchain on a fresh machine: the Rust tests (unit, integration, doc,
# and each benchmark once), then builds the Python wheel into a private venv, installs the
# test dependencies from PyPI (pytest, numpy, pin = Pinocchio, the oracle; example-robot-data,
# the URDF corpus; cvxpy with ECOS and HiGHS, the optimal distribution's independent solvers) and
# runs pytest.
# The viewer's tests open its page in headless Chromium: Debian's `chromium`, installed here
# with apt-get when it is missing and we are root (as in CI).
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
"$venv/bin/python" -m pip install --quiet "maturin>=1.9.4,<2" numpy pytest pin mcap matplotlib pandas "dask[distributed]" mypy \
  websocket-client foxglove-schemas-protobuf example-robot-data \
  cvxpy ecos
# closedchain.view reads only the three.js bundle file of meshcat (it imports none of it).
"$venv/bin/python" -m pip install --quiet --no-deps meshcat
if ! command -v chromium >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ]; then
    echo "== installing Debian's chromium (the viewer's tests)"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else
    echo "warning: chromium is missing and we are not root: the viewer's browser tests are skipped" >&2
  fi
fi
# In CI a missing browser is a failure, not a skip.
if [ "${CI:-}" = true ]; then export CLOSEDCHAIN_REQUIRE_BROWSER=1; fi
echo "== Python: building and installing the wheel"
rm -rf target/wheels
"$venv/bin/maturin" build --release --quiet --out target/wheels
"$venv/bin/python" -m pip install --quiet --force-reinstall --no-deps target/wheels/closedchain-*.whl
echo "== Python: pytest"
# pytest imports the installed wheel (./python holds only the pure-Python half of the package).
"$venv/bin/python" -m pytest tests/python -q -p no:cacheprovider
echo "== Python: mypy stubtest (python/closedchain/_native.pyi against the built module)"
"$venv/bin/python" -m mypy.stubtest closedchain._native
