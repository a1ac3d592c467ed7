#!/usr/bin/env bash
# The ctest install_consumer: the installed C++ package seen from outside
# (docs/cpp-package.md, cmake/install.cmake).
#   bash tests/install/install_consumer_test.sh CMAKE BUILD_DIR WORK_DIR
# 1. `cmake --install BUILD_DIR --prefix WORK_DIR/prefix --component cpp` (the C++
#    package's rules only; BUILD_DIR built: target shct builds every installed room).
# 2. The installed headers are exactly the ones docs/architecture.md "What is public"
#    names (the API table and the headers installed with it), under include/shct; the
#    libraries are libshct_<room>.a of every room but apps; bin/shct runs.
# 3. tests/install/consumer configured with CMAKE_PREFIX_PATH=WORK_DIR/prefix (it must
#    find that install's shctConfig.cmake, not another), with the compiler of BUILD_DIR
#    (not its launcher: ccache does not cache the header check's precompiled header);
#    every installed header compiled alone (SHCT_CHECK_HEADERS); the app built and run:
#    its checks against hand-derived values (consumer/app.cc) must pass.
# 4. find_package(shct 0.2 | 1.0 | 0.1.1 | 0.0) refused by the version file
#    (tests/install/version_check).
# Prints each step's wall and CPU time. Exits 1 naming the first failed step (its log is shown).
set -euo pipefail
cmake="$1"
build="$(cd "$2" && pwd)"
work="$3"
src="$(cd "$(dirname "$0")/../.." && pwd)"
rm -rf "$work"
mkdir -p "$work"
work="$(cd "$work" && pwd)"
prefix="$work/prefix"

fail() {
  echo "install_consumer: FAILED: $*" >&2
  exit 1
}
# A step's wall time, and its CPU (user + system of the processes it ran: on a loaded
# machine the wall time says little).
# (`times` into a file and cpu_now set: in a pipe or $(...) it would run in a subshell,
# which has no children.)
cpu() {
  times >"$work/times"
  cpu_now=$(awk 'NR == 2 { split($1, u, /[ms]/); split($2, s, /[ms]/);
    print u[1] * 60 + u[2] + s[1] * 60 + s[2] }' "$work/times")
}
start=$(date +%s.%N)
cpu
start_cpu=$cpu_now
step_start=$start
step_cpu=$start_cpu
lap() {
  local now now_cpu
  now=$(date +%s.%N)
  cpu
  now_cpu=$cpu_now
  awk -v a="$step_start" -v b="$now" -v c="$step_cpu" -v d="$now_cpu" -v what="$1" \
    'BEGIN { printf "install_consumer: %-50s %6.1f s (CPU %6.1f s)\n", what, b - a, d - c }'
  step_start=$now
  step_cpu=$now_cpu
}
# Runs a step's command with its output in WORK_DIR/<log>; shows the log on failure.
run() {
  local log="$work/$1"
  shift
  if ! "$@" >"$log" 2>&1; then
    tail -n 40 "$log" >&2
    fail "$* (log: $log)"
  fi
}

# The install's library folder (GNUInstallDirs: lib, or lib/<multiarch> for prefix /usr).
libdir="$(sed -n 's/^CMAKE_INSTALL_LIBDIR:[A-Z]*=//p' "$build/CMakeCache.txt")"
[[ -n $libdir && $libdir != /* ]] || fail "CMAKE_INSTALL_LIBDIR '$libdir' in $build/CMakeCache.txt"

# ---- 1. Install.
run install.log "$cmake" --install "$build" --prefix "$prefix" --component cpp
lap "cmake --install into a temporary prefix"

# ---- 2. What was installed.
[[ -d $prefix/include/shct ]] || fail "no $prefix/include/shct"
installed="$(cd "$prefix/include/shct" && find . -type f | sed 's|^\./||' | sort)"
# Every room of CMakeLists.txt (shct_room(<room> ...)) but apps.
rooms="$(grep -o '^shct_room([a-z_]*' "$src/CMakeLists.txt" | sed 's/shct_room(//' |
  grep -vx apps | sort)"
# The headers "What is public" names, up to its "Private, never installed" paragraph:
# <room>/<file>.h (a room's folder: ceres/problem.h is not one of ours).
documented="$(sed -n '/^## What is public/,/^Private, never installed/{/^Private, never installed/!p}' \
  "$src/docs/architecture.md" | grep -o '[a-z_]*/[a-z_0-9]*\.h' |
  grep -E "^($(tr '\n' '|' <<<"$rooms" | sed 's/|$//'))/" | sort -u)"
if [[ $installed != "$documented" ]]; then
  diff <(echo "$documented") <(echo "$installed") | sed 's/^</  documented, not installed:/; s/^>/  installed, not documented:/' |
    grep -v '^[0-9]' >&2 || true
  fail "the installed headers are not docs/architecture.md's \"What is public\""
fi
libs="$(cd "$prefix/$libdir" && ls libshct_*.a | sed 's/^libshct_//; s/\.a$//' | sort)"
[[ $libs == "$rooms" ]] || fail "installed libraries [$(echo $libs)], expected [$(echo $rooms)]"
[[ $libs != *apps* ]] || fail "libshct_apps.a installed (apps/ is private)"
for f in shctConfig.cmake shctConfigVersion.cmake shctTargets.cmake; do
  [[ -f $prefix/$libdir/cmake/shct/$f ]] || fail "no lib/cmake/shct/$f"
done
run shct_help.log "$prefix/bin/shct" help
lap "$(wc -l <<<"$installed") headers, $(wc -l <<<"$libs") libraries, bin/shct"

# ---- 3. The consumer project, with the compiler SHCT was built with (a static
# library's C++ ABI is its compiler's).
cxx="$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build/CMakeCache.txt")"
run consumer_configure.log "$cmake" -S "$src/tests/install/consumer" -B "$work/consumer" \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER="$cxx" \
  -DSHCT_CHECK_HEADERS="$prefix/include/shct"
found="$(sed -n 's/^shct_DIR:[A-Z]*=//p' "$work/consumer/CMakeCache.txt")"
[[ $found == "$prefix/$libdir/cmake/shct" ]] ||
  fail "find_package(shct) found $found, not the temporary install $prefix/$libdir/cmake/shct"
lap "consumer: find_package(shct 0.1) (configure)"
run headers_build.log "$cmake" --build "$work/consumer" --target headers -j2
lap "consumer: each installed header compiled alone"
run consumer_build.log "$cmake" --build "$work/consumer" --target app -j2
lap "consumer: app built (links shct::shct)"
mkdir -p "$work/run"
if ! "$work/consumer/app" "$work/run"; then fail "the consumer's checks (above)"; fi
lap "consumer: app run"

# ---- 4. Versions the package must refuse: X.Y.Z (core/version.h) with SameMinorVersion
# accepts X.Y and X.Y.z for z ≤ Z only; for 0.1.0: 0.2, 1.0, 0.1.1 and 0.0 refused.
version="$(sed -n 's/^#define SHCT_VERSION "\(.*\)"/\1/p' "$prefix/include/shct/core/version.h")"
IFS=. read -r major minor patch <<<"$version"
requests=("$major.$((minor + 1))" "$((major + 1)).0" "$major.$minor.$((patch + 1))")
((minor == 0)) || requests+=("$major.$((minor - 1))")
for request in "${requests[@]}"; do
  log="$work/version_$request.log"
  if "$cmake" -S "$src/tests/install/version_check" -B "$work/version_$request" \
    -DCMAKE_PREFIX_PATH="$prefix" -DSHCT_REQUEST="$request" >"$log" 2>&1; then
    fail "find_package(shct $request) configured (log: $log)"
  fi
  # The refusal names the install's config and its version (not "not found").
  if ! tr '\n' ' ' <"$log" | grep -q "considered but not accepted: *$prefix/$libdir/cmake/shct/shctConfig.cmake, *version: ${version//./\\.}"; then
    tail -n 20 "$log" >&2
    fail "find_package(shct $request): not refused for its version (log: $log)"
  fi
done
lap "find_package(shct ${requests[*]}) refused ($version)"
step_start=$start
step_cpu=$start_cpu
lap "total"
