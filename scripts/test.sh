#!/usr/bin/env bash
# Builds SHCT and runs the whole test suite: a short fuzz smoke of the file readers,
# then every unit/integration test through ctest (its summary is the last output).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --test
if [[ -f scripts/fuzz.sh ]]; then
  bash scripts/fuzz.sh "${SHCT_FUZZ_SECONDS:-20}"
fi
cd build && ctest --output-on-failure -j"$(nproc)"
