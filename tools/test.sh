#!/usr/bin/env bash
# The test command (README, "Tests"): the Rust test suite, then the interop checks that read
# our outputs with the clients users have (pyarrow, pandas, DuckDB, mcap, rerun-sdk), from a venv.
#
#   tools/test.sh            # builds release once: the interop checks use the binary the tests built
#
# GEARDYN_VENV (default .venv) says where the venv lives; CARGO_TARGET_DIR is honoured.
set -euo pipefail
cd "$(dirname "$0")/.."

venv="${GEARDYN_VENV:-.venv}"
if [ ! -x "$venv/bin/python" ]; then
  echo "== creating Python venv $venv"
  python3 -m venv "$venv"
fi
echo "== installing interop clients (tools/requirements.txt)"
"$venv/bin/pip" install -q --disable-pip-version-check -r tools/requirements.txt

echo "== cargo test --release --workspace (geardyn-core's physics, then geardyn)"
cargo test --release --workspace

echo "== interop checks (pytest tools/interop)"
# The binary `cargo test` built for the integration tests: a separate `cargo build` would
# resolve the features without the dev-dependencies and compile much of the tree again.
export GEARDYN_BIN="${CARGO_TARGET_DIR:-$PWD/target}/release/geardyn"
"$venv/bin/python" -m pytest -q tools/interop
