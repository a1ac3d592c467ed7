#!/usr/bin/env bash
# Builds SHCT and runs the whole test suite: a short fuzz smoke of the file readers, the
# concurrency tests under ThreadSanitizer, then every unit/integration test through
# ctest (its summary is the last output).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --test
# 10 s per fuzzer (the four side by side on 2 cores) keeps CI (2 cores, fresh machine,
# Chromium installed for the report test) under 15 minutes; `bash scripts/fuzz.sh 600`
# fuzzes for real.
if [[ -f scripts/fuzz.sh ]]; then
  bash scripts/fuzz.sh "${SHCT_FUZZ_SECONDS:-10}"
fi
# The concurrency tests (tests/*/*_threads_test.cc) under ThreadSanitizer: a data race
# fails the run here, as a fuzzer's crash does.
bash scripts/tsan.sh
cd build && ctest --output-on-failure -j"$(nproc)"
