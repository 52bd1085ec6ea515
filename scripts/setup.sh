#!/usr/bin/env bash
# Install what the build needs on a fresh Debian machine: cmake and libclang (sundials-sys
# builds the vendored SUNDIALS with cmake and generates its bindings with bindgen), and a
# Python virtual environment .venv with what the Python package `mbd` (mbd-py) needs to be
# built and tested (scripts/python-requirements.txt: maturin, pytest, numpy, pandas, dask,
# distributed, matplotlib). Idempotent: a second run installs nothing and takes a second.
set -euo pipefail
missing=()
command -v cmake >/dev/null 2>&1 || missing+=(cmake)
if ! ls /usr/lib/llvm-*/lib/libclang.so* /usr/lib/x86_64-linux-gnu/libclang*.so* >/dev/null 2>&1; then
  missing+=(libclang-dev)
fi
command -v cc >/dev/null 2>&1 || missing+=(build-essential)
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi
command -v cargo >/dev/null 2>&1 || { echo "setup: cargo not found; install Rust (rustup) first" >&2; exit 1; }

# The Python package's environment, with --python only (the test command; the main job
# needs no Python).
if [ "${1:-}" != "--python" ]; then
  exit 0
fi
# The Python package's environment. python3 -m venv needs Debian's python3-venv (and pip
# inside the venv comes from ensurepip); install it when venv creation fails.
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="$root/.venv"
requirements="$root/scripts/python-requirements.txt"
command -v python3 >/dev/null 2>&1 || {
  echo "setup: installing python3"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq python3 >/dev/null
}
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -m pip --version >/dev/null 2>&1; then
  rm -rf "$venv"
  if ! python3 -m venv "$venv" >/dev/null 2>&1; then
    echo "setup: installing python3-venv"
    rm -rf "$venv"
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq python3-venv >/dev/null
    python3 -m venv "$venv"
  fi
fi
# Installed already when the stamp holds the requirements it was made from.
stamp="$venv/.mbd-requirements"
if ! cmp -s "$requirements" "$stamp" 2>/dev/null; then
  echo "setup: installing the Python requirements into $venv"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$requirements"
  cp "$requirements" "$stamp"
fi
