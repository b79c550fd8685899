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

echo "== type check of the Python package"
python3 -m mypy python/roughplan

echo "== a headless browser for the 3D view's test (Debian's chromium)"
if command -v chromium >/dev/null 2>&1; then
    echo "chromium is installed"
elif command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
        || echo "could not install chromium with apt-get: the browser test will skip"
else
    echo "chromium is missing and apt-get cannot install it here (needs root): the browser test will skip"
fi

echo "== pytest"
python3 -m pytest -q python/tests
