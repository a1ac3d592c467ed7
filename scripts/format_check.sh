#!/usr/bin/env bash
# Checks that every tracked C++ source is clang-format clean (.clang-format at the root):
# lists the files that are not and exits 1. Run by ctest (test `clang_format`); fix with
#   git ls-files -z '*.cc' '*.h' '*.cpp' | xargs -0 clang-format -i
# Exits 77 (ctest: skipped) outside a git checkout, where no file is tracked; fails when
# clang-format is missing (scripts/setup.sh --test installs it).
set -uo pipefail
cd "$(dirname "$0")/.."
if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "format_check: not a git checkout, nothing tracked to check" >&2
  exit 77
fi
if ! command -v clang-format >/dev/null 2>&1; then
  echo "format_check: clang-format not found (install it: bash scripts/setup.sh --test)" >&2
  exit 1
fi
# One clang-format per batch of files (a process per file costs minutes on 2 cores); the
# files are those its diagnostics name ("FILE:LINE:COL: error: code should be ...").
out="$(git ls-files -z '*.cc' '*.h' '*.cpp' | xargs -0 clang-format --dry-run -Werror 2>&1)"
rc=$?
mapfile -t bad < <(printf '%s\n' "$out" |
  sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error: code should be clang-formatted.*/\1/p' |
  sort -u)
if ((rc != 0 && ${#bad[@]} == 0)); then  # clang-format itself failed
  printf '%s\n' "$out" | head -n 20 >&2
  echo "format_check: clang-format failed (exit $rc)" >&2
  exit 1
fi
if ((${#bad[@]})); then
  echo "format_check: ${#bad[@]} file(s) not clang-format clean ($(clang-format --version)):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  echo "fix: clang-format -i FILE" >&2
  exit 1
fi
echo "format_check: $(git ls-files '*.cc' '*.h' '*.cpp' | wc -l) files clean"
