#!/usr/bin/env bash
# The whole test suite: the Rust workspace (release build), then the Python package built
# into ./.venv with maturin and tested with pytest (including the Ray tests on a local
# 2-worker cluster). Needs cargo and python3 (>= 3.9) with venv; pip fetches the pinned
# packages of crates/caustic-py/requirements-test.txt from PyPI the first time.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo test --release --workspace"
cargo test --release --workspace

echo "== Python package (maturin develop --release) and pytest"
PY="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
    "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r crates/caustic-py/requirements-test.txt
# maturin develop (pyproject.toml at the root) installs into the active virtual environment.
VIRTUAL_ENV="$PWD/.venv" PATH="$PWD/.venv/bin:$PATH" \
    .venv/bin/maturin develop --release --quiet
CAUSTIC_REQUIRE_RAY=1 CAUSTIC_CLI="$PWD/target/release/caustic" \
    .venv/bin/python -m pytest -q crates/caustic-py/tests
