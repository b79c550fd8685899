#!/usr/bin/env bash
# Sets up and runs every test of roughplan: the Rust unit, integration and doc tests, then the
# Python package (built and installed by pip, with its test extras) and its tests.
set -euo pipefail
cd "$(dirname "$0")/.."

# The property tests (proptest in Rust, Hypothesis in Python) draw their cases from a fixed seed
# here, so that this command gives the same verdict on every run of the same code; set
# PROPTEST_RNG_SEED to another number, or ROUGHPLAN_HYPOTHESIS_PROFILE=random, to explore other
# cases (plain `cargo test` and `pytest` draw fresh cases each run). Failures found either way
# are kept in the *.proptest-regressions files and replayed first.
export PROPTEST_RNG_SEED="${PROPTEST_RNG_SEED:-20261225}"
export ROUGHPLAN_HYPOTHESIS_PROFILE="${ROUGHPLAN_HYPOTHESIS_PROFILE:-fixed}"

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
