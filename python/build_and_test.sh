#!/usr/bin/env bash
# Build the Python package `dyndiag` (crates/python with maturin) into a virtualenv, check its types
# and run its tests (python/tests), which compare it with the `dyndiag` command line.
#
#   python/build_and_test.sh [PYTEST ARGS...]
#
# The virtualenv is DYNDIAG_PYENV if given (created if missing), else target/pyenv; the packages of
# python/requirements.txt (maturin, pytest, numpy, pandas, python-control, mypy) are installed into it
# from PyPI. The command line the tests compare with is built first (`cargo build --release -p
# dyndiag`, nothing to do after the workspace's release tests); DYNDIAG_BIN names another one.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
venv=${DYNDIAG_PYENV:-$root/target/pyenv}
python=${PYTHON:-python3}

t0=$(date +%s)
echo "== python: virtualenv $venv"
if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
# pip's own notice of a newer pip is noise here.
export PIP_DISABLE_PIP_VERSION_CHECK=1
"$venv/bin/python" -m pip install --quiet -r python/requirements.txt
t1=$(date +%s)

echo "== python: the command line the tests compare with"
cargo build --release -p dyndiag
t2=$(date +%s)

echo "== python: maturin develop --release (crates/python)"
# maturin installs into the virtualenv it finds in VIRTUAL_ENV.
(cd crates/python && VIRTUAL_ENV=$venv PATH="$venv/bin:$PATH" "$venv/bin/maturin" develop --release --quiet)
t3=$(date +%s)

echo "== python: mypy --strict (the package's annotations against the native module's stubs)"
cd python
"$venv/bin/python" -m mypy --strict --no-incremental dyndiag
t4=$(date +%s)

echo "== python: pytest python/tests"
"$venv/bin/python" -m pytest tests "$@"
t5=$(date +%s)
echo "python: $((t5 - t0)) s (virtualenv and packages $((t1 - t0)) s, command line $((t2 - t1)) s, maturin $((t3 - t2)) s, mypy $((t4 - t3)) s, tests $((t5 - t4)) s)"
