#!/usr/bin/env bash
# Build the Python package `mbd` (mbd-py) into .venv and run its tests (pytest). Run
# scripts/setup.sh --python first (it makes .venv). The extension is built with cargo's dev profile,
# which builds what the test profile of `cargo test --workspace` builds (the root
# Cargo.toml), so after the Rust tests little more compiles; the release build for real
# work is
# `maturin develop --release -m mbd-py/Cargo.toml` (docs/python.md).
set -euo pipefail
cd "$(dirname "$0")/.."
venv="$PWD/.venv"
[ -x "$venv/bin/maturin" ] || { echo "test-python: $venv has no maturin; run scripts/setup.sh --python" >&2; exit 1; }
export VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH"
start=$SECONDS
maturin develop --quiet -m mbd-py/Cargo.toml
echo "test-python: extension built in $((SECONDS - start)) s"
python -m pytest -q mbd-py/tests "$@"
