#!/usr/bin/env bash
# ThreadSanitizer: builds the libraries and the concurrency tests
# (tests/<room>/*_threads_test.cc, CMake option SHCT_SANITIZE_THREAD) with clang and
# -fsanitize=thread in their own build folder, then runs them through ctest. Any data
# race TSan sees fails its test (halt_on_error), with both stacks in the output.
#
#   scripts/tsan.sh
#
# Environment: SHCT_TSAN_BUILD_DIR (default <repo>/build-tsan), SHCT_JOBS (default: the
# number of cores).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${SHCT_TSAN_BUILD_DIR:-$root/build-tsan}"
jobs="${SHCT_JOBS:-$(nproc)}"

# -O1 -g1: TSan wants optimised code for speed (it slows a program 5–15×) and line
# tables for its reports; no more, to keep the extra build short on CI's 2 cores.
CC=clang CXX=clang++ cmake -S "$root" -B "$build" \
  -DSHCT_SANITIZE_THREAD=ON -DSHCT_BUILD_TESTS=OFF -DSHCT_BUILD_BENCHMARKS=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" >/dev/null
cmake --build "$build" -j"$jobs" --target test_threads
# halt_on_error: the first race ends the program with exit 66 (a failed test);
# second_deadlock_stack: both stacks of a lock-order inversion.
cd "$build" && TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 ${TSAN_OPTIONS:-}" \
  ctest --output-on-failure -j"$jobs"
