# A project outside SHCT that uses the installed package (docs/cpp-package.md), built by
# the ctest install_consumer (tests/install/install_consumer_test.sh) against an install
# into a temporary prefix (CMAKE_PREFIX_PATH=<prefix>). Its app checks the installed
# libraries against hand-derived values (app.cc) and exits non-zero otherwise.
cmake_minimum_required(VERSION 3.16)
project(shct_consumer LANGUAGES CXX)

find_package(shct 0.1 REQUIRED)

add_executable(app app.cc)
target_link_libraries(app PRIVATE shct::shct)
# The version the package says it is, to compare with core/version.h's SHCT_VERSION.
target_compile_definitions(app PRIVATE SHCT_PACKAGE_VERSION="${shct_VERSION}")

# With -DSHCT_CHECK_HEADERS=<the install's include/shct>: every installed header
# compiled alone, each the only include of its own translation unit, against the
# installed tree and the Debian packages only, with -Wall -Wextra -Wpedantic -Werror.
# The tree is given with -I, not through shct::shct (whose include directory, an imported
# one, is a system directory: its warnings would be hidden); the app above checks
# shct::shct's. The standard and third-party headers they use are precompiled (one PCH
# for all), which takes ~a quarter off the check's CPU (measured on the 77 headers:
# 165 s -> 123 s of CPU); what is checked is the project's side: every header an
# installed one includes is installed, and each header holds what it uses of SHCT.
if(SHCT_CHECK_HEADERS)
  file(GLOB_RECURSE headers RELATIVE ${SHCT_CHECK_HEADERS} ${SHCT_CHECK_HEADERS}/*.h)
  set(sources "")
  foreach(header ${headers})
    string(MAKE_C_IDENTIFIER ${header} name)
    set(source ${CMAKE_BINARY_DIR}/headers/${name}.cc)
    file(WRITE ${source} "#include \"${header}\"\n")
    list(APPEND sources ${source})
  endforeach()
  add_library(headers OBJECT ${sources})
  target_include_directories(headers PRIVATE ${SHCT_CHECK_HEADERS})
  target_link_libraries(headers PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json
                                        Ceres::ceres)
  target_compile_features(headers PRIVATE cxx_std_17)
  target_compile_options(headers PRIVATE -Wall -Wextra -Wpedantic -Werror)
  target_precompile_headers(headers PRIVATE <Eigen/Core> <Eigen/Dense> <ceres/problem.h>
                            <nlohmann/json.hpp> <array> <complex> <cstddef> <cstdint>
                            <functional> <iosfwd> <limits> <map> <memory> <optional>
                            <ostream> <random> <set> <string> <string_view> <utility>
                            <variant> <vector>)
endif()
