cmake_minimum_required(VERSION 3.16)
project(shct VERSION 0.1.0 LANGUAGES CXX)

# SHCT — Software Helmet Calibration and Testing. See README.md and docs/data-contract.md.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SHCT_BUILD_TESTS "Build the unit tests" ON)
option(SHCT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SHCT_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(SHCT_SANITIZE_THREAD
       "ThreadSanitizer build of the libraries and the concurrency tests (scripts/tsan.sh)"
       OFF)

add_compile_options(-Wall -Wextra -Wpedantic)

if(SHCT_BUILD_FUZZERS)
  # libFuzzer (scripts/fuzz.sh): clang only. Every target is instrumented — coverage
  # for the fuzzer, AddressSanitizer, UndefinedBehaviorSanitizer (fatal) — so the
  # fuzzers see into the io/ and core/ libraries they call, not just their own file.
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SHCT_BUILD_FUZZERS needs clang: "
                        "CC=clang CXX=clang++ cmake -DSHCT_BUILD_FUZZERS=ON ...")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

if(SHCT_SANITIZE_THREAD)
  # ThreadSanitizer (scripts/tsan.sh): every library and the concurrency tests are
  # instrumented, so a race between two of our threads — or between Ceres' evaluation
  # threads inside our cost functions — is reported and fails the test. Ceres, glog and
  # GoogleTest themselves are Debian's, not instrumented: their pthread locks are still
  # seen through TSan's interceptors.
  if(SHCT_BUILD_FUZZERS)
    message(FATAL_ERROR "SHCT_SANITIZE_THREAD and SHCT_BUILD_FUZZERS: one sanitizer a build")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(gflags REQUIRED)
find_package(glog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)

# The Python module `shct` (python/, docs/python.md): pybind11 bindings of the public
# headers (docs/architecture.md "What is public") for ONE interpreter, Debian's
# /usr/bin/python3 unless SHCT_PYTHON_EXECUTABLE names another (another python3 may come
# first on PATH: the module is built for, tested with and installed for this one).
# SHCT_PYTHON: AUTO (default: on when python3-dev, python3-numpy and pybind11-dev are
# found for it, else off with a message naming the packages), ON (missing packages are
# an error) or OFF. With the module on, the rooms' static libraries are compiled as
# position-independent code (they are linked into the module's shared object).
set(SHCT_PYTHON AUTO CACHE STRING "Python module shct: AUTO, ON or OFF")
set(SHCT_PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH
    "the interpreter the Python module shct is built, tested and installed for")
set(SHCT_PYTHON_ENABLED OFF)
if(NOT SHCT_PYTHON STREQUAL "OFF")
  set(Python3_EXECUTABLE ${SHCT_PYTHON_EXECUTABLE} CACHE FILEPATH "" FORCE)
  find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
  if(Python3_FOUND AND Python3_NumPy_FOUND)
    find_package(pybind11 2.6 CONFIG)
  endif()
  if(Python3_FOUND AND Python3_NumPy_FOUND AND pybind11_FOUND)
    set(SHCT_PYTHON_ENABLED ON)
    message(STATUS "Python module shct: for ${Python3_EXECUTABLE} (Python "
                   "${Python3_VERSION}, numpy ${Python3_NumPy_VERSION}, pybind11 "
                   "${pybind11_VERSION})")
  elseif(SHCT_PYTHON STREQUAL "ON")
    message(FATAL_ERROR "SHCT_PYTHON=ON but ${SHCT_PYTHON_EXECUTABLE} lacks its headers, "
                        "numpy or pybind11: apt-get install python3-dev python3-numpy "
                        "pybind11-dev (or -DSHCT_PYTHON_EXECUTABLE=...)")
  else()
    message(STATUS "Python module shct: off (${SHCT_PYTHON_EXECUTABLE} lacks its headers, "
                   "numpy or pybind11; for Debian's python3: apt-get install python3-dev "
                   "python3-numpy pybind11-dev, which scripts/setup.sh installs)")
  endif()
else()
  message(STATUS "Python module shct: off (SHCT_PYTHON=OFF)")
endif()

configure_file(core/version.h.in ${CMAKE_BINARY_DIR}/generated/core/version.h @ONLY)

# One static library per room (docs/architecture.md): a folder per idea, and its DEPS
# are exactly the rooms its files include, so the link lines are the allowed import
# directions: an include against them fails the ctest `rooms` (scripts/check_rooms.sh),
# and to link when it needs the other room's code. Bottom to top:
#   core                                   trial, calibration, session, status, units
#   io, models, estimators, impact         streamed files; physics; solvers; impact criteria
#   records                                the whole-file records: YAML, JSON, .mat
#   sim                                    the simulator (models, io, records; no solver)
#   session, health                        loading a session's trials; is the data fit
#   so, rig, multipos, kinematics, verify, cluster    the procedures
#   refine                                 (uses the linear rig and SO procedures)
#   impact_batch, pipeline                 batches over files of the procedures above
#   report, apps                           pages; the shct command
# Installed (cmake/install.cmake, docs/cpp-package.md), a room is the target shct::<room>
# and its headers are found under include/shct, as `#include "<room>/<file>.h"`.
include(GNUInstallDirs)
function(shct_room name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${name}/*.cc)
  add_library(shct_${name} STATIC ${srcs})
  target_include_directories(shct_${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}>
                             $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/shct>)
  target_compile_features(shct_${name} PUBLIC cxx_std_17)
  target_link_libraries(shct_${name} PUBLIC ${ARG_DEPS})
  set_target_properties(shct_${name} PROPERTIES EXPORT_NAME ${name})
  if(SHCT_PYTHON_ENABLED)
    set_target_properties(shct_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
endfunction()

shct_room(core DEPS Eigen3::Eigen nlohmann_json::nlohmann_json glog::glog)
shct_room(io DEPS shct_core PkgConfig::MATIO)
shct_room(records DEPS shct_core shct_io yaml-cpp PkgConfig::MATIO)
shct_room(models DEPS shct_core Ceres::ceres)
shct_room(estimators DEPS shct_core Ceres::ceres)
shct_room(impact DEPS shct_core)
shct_room(sim DEPS shct_core shct_io shct_records shct_models)
shct_room(session DEPS shct_core shct_io)
shct_room(health DEPS shct_core shct_io shct_estimators shct_session)
shct_room(so DEPS shct_core shct_models shct_estimators shct_session shct_health)
shct_room(rig DEPS shct_core shct_models shct_estimators shct_session shct_health)
shct_room(multipos DEPS shct_core shct_models shct_estimators shct_session Ceres::ceres)
shct_room(kinematics DEPS shct_core shct_io shct_models shct_estimators shct_health)
shct_room(verify DEPS shct_core shct_io shct_records shct_models shct_estimators)
shct_room(cluster DEPS shct_core shct_io shct_records shct_health)
shct_room(refine DEPS shct_core shct_models shct_estimators shct_session shct_health
                      shct_so shct_rig Ceres::ceres)
shct_room(impact_batch DEPS shct_core shct_io shct_impact shct_health shct_kinematics)
# plan/: `shct plan`, the predicted σ of a campaign plan from refine's Jacobians along the
# plan's noise-free trajectories (the simulator's), and the kinematics σ it implies.
shct_room(plan DEPS shct_core shct_io shct_records shct_models shct_estimators shct_sim
                    shct_so shct_rig shct_kinematics shct_refine Ceres::ceres)
shct_room(pipeline DEPS shct_core shct_io shct_records shct_so shct_rig shct_kinematics shct_verify
                        shct_cluster)
# report/: `shct report`, an offline HTML page, and the impact pages of `shct impact
# --plots`. Their browser side (uPlot from the npm registry, the pages' own scripts and
# style) lives in report/web/ and is embedded into
# the library at build time (report/embed_assets.cmake); `npm ci` there (run by
# scripts/setup.sh) installs uPlot at the version pinned in package-lock.json.
set(SHCT_WEB ${CMAKE_SOURCE_DIR}/report/web)
set(SHCT_REPORT_ASSETS
  ${SHCT_WEB}/node_modules/uplot/dist/uPlot.iife.min.js
  ${SHCT_WEB}/node_modules/uplot/dist/uPlot.min.css
  ${SHCT_WEB}/report.js
  ${SHCT_WEB}/report.css
  ${SHCT_WEB}/impact.js)
foreach(asset ${SHCT_REPORT_ASSETS})
  if(NOT EXISTS ${asset})
    message(FATAL_ERROR "${asset} is missing: run scripts/setup.sh (it runs `npm ci` in report/web)")
  endif()
endforeach()
set(SHCT_REPORT_ASSETS_CC ${CMAKE_BINARY_DIR}/generated/report/assets.cc)
add_custom_command(
  OUTPUT ${SHCT_REPORT_ASSETS_CC}
  COMMAND ${CMAKE_COMMAND} -DOUT=${SHCT_REPORT_ASSETS_CC}
          -DUPLOT_JS=${SHCT_WEB}/node_modules/uplot/dist/uPlot.iife.min.js
          -DUPLOT_CSS=${SHCT_WEB}/node_modules/uplot/dist/uPlot.min.css
          -DREPORT_JS=${SHCT_WEB}/report.js -DREPORT_CSS=${SHCT_WEB}/report.css
          -DIMPACT_JS=${SHCT_WEB}/impact.js
          -P ${CMAKE_SOURCE_DIR}/report/embed_assets.cmake
  DEPENDS ${SHCT_REPORT_ASSETS} ${CMAKE_SOURCE_DIR}/report/embed_assets.cmake
  COMMENT "Embedding the report's web assets (uPlot, report.js, report.css, impact.js)")
shct_room(report DEPS shct_core shct_io shct_records shct_models shct_estimators shct_session
                      shct_health shct_multipos shct_refine shct_verify shct_impact)
target_sources(shct_report PRIVATE ${SHCT_REPORT_ASSETS_CC})
shct_room(apps DEPS shct_core shct_io shct_records shct_sim shct_session shct_health shct_so
                    shct_rig shct_multipos shct_kinematics shct_verify shct_cluster
                    shct_refine shct_impact shct_impact_batch shct_pipeline shct_plan
                    shct_report
                    gflags glog::glog)

add_executable(shct apps/main.cpp)
target_link_libraries(shct PRIVATE shct_apps)

# `cmake --install build [--prefix P]`: the public headers, the rooms' libraries, the
# `shct` binary and the CMake package shct (find_package(shct 0.1), target shct::shct).
include(cmake/install.cmake)

if(SHCT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One test program per room: tests/<room>/*.cc (tests are *_test.cc, helpers beside).
  # The test programs share one precompiled header of the third-party and standard
  # headers every test parses (GoogleTest, Eigen, nlohmann-json): on 2 cores it takes
  # about a third off each test file's compile time (measured 10.4–11.1 s -> 6.5–8.0 s
  # of CPU per file), and the tests are most of the build. Only headers outside the
  # project, so that no test sees a project name it did not include.
  set(SHCT_TEST_PCH <gtest/gtest.h> <Eigen/Core> <Eigen/Dense> <nlohmann/json.hpp>
      <algorithm> <cmath> <filesystem> <fstream> <functional> <map> <memory> <optional>
      <random> <sstream> <string> <vector>)
  set(SHCT_TEST_PCH_TARGET "")
  # What the test suite needs and nothing more (scripts/test.sh builds this target, not
  # the benchmarks: on CI's 2 cores the suite must stay well under 15 minutes; the
  # benchmarks are built by scripts/setup.sh, the README's first command).
  add_custom_target(shct_tests)
  add_dependencies(shct_tests shct)
  # Simulated campaigns for the procedures' tests (tests/support/): a campaign in a temp
  # folder, its manifest read back, errors against the truth. The simulator is their
  # independent witness of the physics (ARCHITECTURE.md).
  add_library(shct_test_support STATIC ${CMAKE_SOURCE_DIR}/tests/support/rig_campaign.cc)
  target_link_libraries(shct_test_support PUBLIC shct_sim shct_estimators GTest::gtest)
  target_compile_options(shct_test_support PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O1>)
  # What a room's tests link besides the room itself: the simulator and the campaign
  # helpers for the procedures tested end to end on simulated campaigns, and the rooms
  # a test checks its room against.
  # consistency_section_test writes the verdict line with kinematics/ (as `shct
  # kinematics` does) for the report to read back.
  set(SHCT_TEST_LINKS_report shct_sim shct_kinematics)
  # so_calibration_test checks that calibrate-so and refine keep the same motion frames.
  set(SHCT_TEST_LINKS_so shct_refine shct_sim shct_test_support)
  # mp_position_budget_test gives calibrate-mp the positions calibrate-so measured.
  # rig_modes_test checks the modes through save-cluster and the kinematics' σ.
  set(SHCT_TEST_LINKS_rig shct_so shct_cluster shct_kinematics shct_sim shct_test_support)
  set(SHCT_TEST_LINKS_multipos shct_sim)
  # faults_test checks the extra noise's σ in the χ² band (tests/support/consistency.h).
  set(SHCT_TEST_LINKS_sim shct_estimators)
  # kinematics_end_to_end_test and kinematics_exclusion_test compare with the encoder
  # reference (verify/).
  set(SHCT_TEST_LINKS_kinematics shct_verify shct_sim)
  # refine_test compares with the linear methods against the truth (verify/summary.h).
  set(SHCT_TEST_LINKS_refine shct_verify shct_sim shct_test_support)
  # impact_threads_test runs the batch on simulated impacts written to files.
  set(SHCT_TEST_LINKS_impact_batch shct_records shct_sim)
  # plan_validation_test simulates the plan with noise and refines it (the prediction's
  # witness), with the consistency band of tests/support/.
  set(SHCT_TEST_LINKS_plan shct_sim shct_test_support)
  # channel_health_test also runs the procedures that find broken channels on them.
  set(SHCT_TEST_LINKS_health shct_rig shct_refine shct_kinematics shct_sim shct_test_support)
  foreach(room core io records models estimators impact sim session health so rig multipos
               kinematics verify cluster refine impact_batch pipeline plan report apps)
    file(GLOB test_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${room}/*.cc)
    if(test_srcs)
      add_executable(test_${room} ${test_srcs})
      # Each room's tests link that room only (and what it depends on), so one room's
      # tests build while another room is half-written.
      target_link_libraries(test_${room} PRIVATE shct_${room} ${SHCT_TEST_LINKS_${room}}
                                                 GTest::gtest GTest::gtest_main)
      target_compile_definitions(test_${room} PRIVATE SHCT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
      # The test files themselves at -O1 (it follows Release's -O3 on the command line,
      # so it wins): the code under test is the libraries, still -O3; the tests' own code
      # is set-up and assertions. Measured side by side (with the PCH, s of CPU):
      # trial_csv_test 12.5 -> 9.0, kinematics_sigma_test 9.5 -> 8.6, campaign_test
      # 21.3 -> 20.0; the same numbers (no -ffast-math, -std=c++17 contracts no FMA, so
      # -O1 and -O3 round identically) and the same test run times. Debug keeps -O0.
      target_compile_options(test_${room} PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O1>)
      if(SHCT_TEST_PCH_TARGET STREQUAL "")
        target_precompile_headers(test_${room} PRIVATE ${SHCT_TEST_PCH})
        set(SHCT_TEST_PCH_TARGET test_${room})
      else()
        target_precompile_headers(test_${room} REUSE_FROM ${SHCT_TEST_PCH_TARGET})
      endif()
      if(room STREQUAL "apps")
        # The command-line tests run the real binary.
        target_compile_definitions(test_${room} PRIVATE SHCT_BINARY="$<TARGET_FILE:shct>")
        add_dependencies(test_${room} shct)
        # forkpty (progress on a terminal): in libc since glibc 2.34, libutil before.
        find_library(SHCT_UTIL_LIBRARY util)
        if(SHCT_UTIL_LIBRARY)
          target_link_libraries(test_${room} PRIVATE ${SHCT_UTIL_LIBRARY})
        endif()
      endif()
      add_dependencies(shct_tests test_${room})
      gtest_discover_tests(test_${room} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
    endif()
  endforeach()
  # The report of `shct demo` in headless Chromium (tests/report/chromium_test.js):
  # no console error, no request, every section and plot drawn, a screenshot that is
  # not blank. Needs node, report/web/node_modules and /usr/bin/chromium
  # (scripts/setup.sh --test); without them it FAILS, saying so.
  find_program(SHCT_NODE node)
  if(NOT SHCT_NODE)
    set(SHCT_NODE node)  # ctest then reports it missing: a failure, not a skip
  endif()
  add_test(NAME report_chromium
           COMMAND ${SHCT_NODE} ${CMAKE_SOURCE_DIR}/tests/report/chromium_test.js
                   --shct=$<TARGET_FILE:shct> --work=${CMAKE_BINARY_DIR}/report_chromium)
  set_tests_properties(report_chromium PROPERTIES TIMEOUT 300)
  # Every tracked C++ source clang-format clean (scripts/format_check.sh; skipped outside
  # a git checkout, fails without clang-format, which scripts/setup.sh --test installs).
  add_test(NAME clang_format COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/format_check.sh)
  set_tests_properties(clang_format PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
  # The installed package from outside: `cmake --install` into a temporary prefix, every
  # installed header compiled alone, the headers the same set as docs/architecture.md
  # "What is public", and a consumer project (tests/install/consumer) found with
  # find_package(shct 0.1), built and run; 0.2 and 1.0 refused (tests/install/).
  add_test(NAME install_consumer
           COMMAND bash ${CMAKE_SOURCE_DIR}/tests/install/install_consumer_test.sh
                   ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR} ${CMAKE_BINARY_DIR}/install_consumer)
  # ~2 min of CPU, most of it the header check (docs/cpp-package.md "The test"); ~8 min
  # of wall time on a loaded machine, which the timeout allows for.
  set_tests_properties(install_consumer PROPERTIES TIMEOUT 1200)
  # The map of the rooms stays true: each room includes exactly the rooms of its DEPS,
  # and docs/architecture.md says the same (scripts/check_rooms.sh).
  add_test(NAME rooms COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check_rooms.sh)
  set_tests_properties(rooms PROPERTIES TIMEOUT 60)
endif()

# The Python module (python/CMakeLists.txt): after the tests, so that its pytest suite
# joins ctest and the shct_tests target builds it.
if(SHCT_PYTHON_ENABLED)
  add_subdirectory(python)
endif()

if(SHCT_SANITIZE_THREAD)
  # The concurrency tests, one program: every tests/<room>/*_threads_test.cc (a test of
  # objects that threads share: the impact batch, the kinematics estimator, refine's
  # Ceres evaluation), built and run with ThreadSanitizer by scripts/tsan.sh, which
  # the README's test command calls. The ordinary build runs them too (their room's
  # test program), without the sanitizer.
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB tsan_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*/*_threads_test.cc)
  add_executable(test_threads ${tsan_srcs} ${CMAKE_SOURCE_DIR}/tests/support/rig_campaign.cc)
  target_link_libraries(test_threads PRIVATE shct_kinematics shct_impact_batch shct_refine
                                             shct_records shct_sim GTest::gtest
                                             GTest::gtest_main)
  target_compile_definitions(test_threads PRIVATE SHCT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(test_threads DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 900)
endif()

if(SHCT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/benchmarks/*_benchmark.cc)
  # Each benchmark links the rooms it includes.
  set(SHCT_BENCH_LINKS_c3d_reader_benchmark shct_io)
  set(SHCT_BENCH_LINKS_consistency_benchmark shct_so shct_rig shct_refine shct_multipos
      shct_cluster shct_kinematics shct_impact_batch shct_records shct_sim)
  set(SHCT_BENCH_LINKS_trial_reader_benchmark shct_io)
  set(SHCT_BENCH_LINKS_impact_simulation_benchmark shct_sim)
  set(SHCT_BENCH_LINKS_impact_benchmark shct_impact_batch shct_sim)
  set(SHCT_BENCH_LINKS_kinematics_benchmark shct_kinematics shct_sim)
  set(SHCT_BENCH_LINKS_consistency_detection_benchmark shct_kinematics shct_estimators
      shct_sim)
  set(SHCT_BENCH_LINKS_kinematics_estimator_benchmark shct_kinematics shct_pipeline
      shct_verify shct_sim)
  set(SHCT_BENCH_LINKS_multipos_consistency_benchmark shct_multipos shct_sim)
  set(SHCT_BENCH_LINKS_kinematics_impact_consistency_benchmark shct_impact_batch
      shct_kinematics shct_sim)
  set(SHCT_BENCH_LINKS_plan_benchmark shct_plan shct_refine shct_sim)
  set(SHCT_BENCH_LINKS_refine_benchmark shct_refine shct_sim)
  set(SHCT_BENCH_LINKS_refine_consistency_benchmark shct_refine shct_rig shct_sim)
  set(SHCT_BENCH_LINKS_seed_octave_benchmark shct_io shct_models shct_records shct_sim)
  foreach(src ${bench_srcs})
    get_filename_component(name ${src} NAME_WE)
    if(NOT DEFINED SHCT_BENCH_LINKS_${name})
      message(FATAL_ERROR "benchmarks/${name}.cc: set SHCT_BENCH_LINKS_${name} to the rooms it includes")
    endif()
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${SHCT_BENCH_LINKS_${name}} benchmark::benchmark)
  endforeach()
endif()

if(SHCT_BUILD_FUZZERS)
  file(GLOB fuzz_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/fuzz/*_fuzzer.cc)
  foreach(src ${fuzz_srcs})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    # The sanitizers come from the global options above; this adds libFuzzer's main.
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name} PRIVATE shct_io shct_records)
  endforeach()
endif()
