#!/usr/bin/env bash
# Sets up and runs every test of roughplan: the Rust unit, integration and doc tests, then the
# Python package (built and installed by pip, with its test extras) and its tests.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== pip install .[test] (builds the native extension in release mode)"
python3 -m pip install --quiet --disable-pip-version-check ".[test]"

echo "== cargo test"
cargo test --workspace --exclude roughplan-py

echo "== stub check of the native module"
python3 -m mypy.stubtest roughplan._native --ignore-missing-stub --ignore-disjoint-bases

echo "== pytest"
python3 -m pytest -q python/tests
