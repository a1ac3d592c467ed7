#!/usr/bin/env bash
# Installs the Debian packages SHCT needs when they are missing, then configures and
# builds it (Release) in build/. Run as root, or as a user with sudo.
#   bash scripts/setup.sh            # library, shct, tests, benchmarks; then installs
#                                    # shct, its headers, libraries and CMake package
#                                    # into /usr/local (cmake --install build)
#   bash scripts/setup.sh --test     # also the tools the test suite uses (clang for the
#                                    # fuzz smoke, Chromium for the report's browser test,
#                                    # clang-format for the sources' format check);
#                                    # builds shct and the tests only (no benchmarks)
# The report's browser side (report/web: uPlot, and for the tests playwright-core and
# pngjs) comes from the npm registry at the exact versions of report/web/package-lock.json
# (`npm ci`), installed when report/web/node_modules is missing or older than the lock.
set -euo pipefail
cd "$(dirname "$0")/.."

pkgs=(build-essential cmake pkg-config libceres-dev libeigen3-dev libgflags-dev
      libgoogle-glog-dev libyaml-cpp-dev nlohmann-json3-dev libmatio-dev
      libgtest-dev libbenchmark-dev
      python3-dev pybind11-dev python3-numpy python3-pytest)
if [[ "${1:-}" == "--test" ]]; then
  pkgs+=(clang libclang-rt-14-dev chromium clang-format)
fi
# node and npm: Debian's, unless some node is already there (a NodeSource nodejs
# bundles npm and conflicts with Debian's npm package).
command -v node >/dev/null 2>&1 || pkgs+=(nodejs)
command -v npm >/dev/null 2>&1 || pkgs+=(npm)

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  sudo=""; [[ "$(id -u)" -eq 0 ]] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

web=report/web
if [[ ! -f $web/node_modules/.package-lock.json || $web/package-lock.json -nt $web/node_modules/.package-lock.json ]]; then
  echo "setup: npm ci in $web" >&2
  (cd "$web" && npm ci --no-audit --no-fund)
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
if [[ "${1:-}" == "--test" ]]; then
  # The test suite's programs and shct only (target shct_tests): the benchmarks are not
  # needed to test, and CI's 2 cores must run the whole suite well under 15 minutes.
  cmake --build build -j"$(nproc)" --target shct_tests
else
  cmake --build build -j"$(nproc)"
  # shct installed (docs/cpp-package.md): the command, the public headers, the libraries
  # and the CMake package (find_package(shct 0.1)) into /usr/local, as root.
  echo "setup: cmake --install build (prefix /usr/local)" >&2
  sudo=""; [[ "$(id -u)" -eq 0 ]] || sudo=sudo
  $sudo cmake --install build >/dev/null
fi
