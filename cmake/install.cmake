# The C++ package (docs/cpp-package.md): what `cmake --install build [--prefix P]` puts in
# P (default CMAKE_INSTALL_PREFIX, /usr/local):
#   include/shct/<room>/<file>.h     the public headers: exactly docs/architecture.md
#                                    "What is public" (the API, and the headers the API
#                                    includes), core/version.h (generated) among them;
#                                    with include/shct on the include path,
#                                    `#include "core/calibration.h"` works as in the tree
#   lib/libshct_<room>.a             every room but apps/ (the command's own code)
#   bin/shct                         the command
#   lib/cmake/shct/                  shctConfig.cmake, shctConfigVersion.cmake and the
#                                    exported targets shct::<room> and shct::shct
# Every rule below is of the install component `cpp` (`cmake --install build --component
# cpp` installs these alone; the ctest does, so that other components' rules, e.g. the
# Python module's into the system's site-packages, are not run into its prefix).
# Consumers: find_package(shct 0.1 REQUIRED) and
# target_link_libraries(app PRIVATE shct::shct). The ctest install_consumer
# (tests/install/) installs into a temporary prefix and checks all of it from outside.
# Included by CMakeLists.txt after the rooms and the shct executable are defined.
include(CMakePackageConfigHelpers)

# The rooms whose libraries are installed: those the public headers belong to or include
# (all but apps/). Their link interface is the rooms' DEPS, so shct::<room> links the
# installed rooms below it and the Debian packages cmake/shctConfig.cmake.in finds.
set(SHCT_INSTALLED_ROOMS core io records models estimators impact sim session health so rig
    multipos kinematics verify cluster refine impact_batch pipeline plan report)

# The API (docs/architecture.md "What is public", its table). core/version.h is generated
# into the build tree and installed below.
set(SHCT_API_HEADERS
    core/trial.h core/calibration.h core/helmet.h core/rig.h core/session.h
    core/kinematics.h core/status.h core/units.h core/progress.h
    io/trial_reader.h io/trial_source.h io/trial_csv.h io/trial_mat.h io/c3d_reader.h
    io/c3d_writer.h io/kinematics_csv.h session/session_trials.h session/trial_options.h
    records/calibration_json.h records/calibration_mat.h records/session_yaml.h
    records/helmet_yaml.h records/rig_yaml.h records/verification_json.h
    health/inspect.h health/channel_selection.h health/rest_check.h health/rest_attitude.h
    so/so_calibration.h rig/mp_calibration.h rig/dp_calibration.h rig/gyro_calibration.h
    multipos/multipos_calibration.h multipos/multipos_drift.h cluster/cluster.h
    refine/refine.h refine/refine_settings.h pipeline/pipeline.h
    kinematics/kinematics.h kinematics/kinematics_ml.h kinematics/consistency.h
    verify/verify.h verify/dp_reference.h verify/summary.h
    impact/impact_metrics.h impact/hic.h impact/cfc_filter.h impact/impact_results.h
    impact_batch/impact_batch.h
    sim/campaign.h sim/options.h sim/simulate_settings.h
    plan/plan_file.h plan/plan_prediction.h plan/plan_optimize.h
    report/report.h report/impact_page.h)
# Installed because the API headers include them (docs/architecture.md: not API, they may
# change without notice). The ctest install_consumer compiles every installed header
# alone against the installed tree only, so a header missing here fails it.
set(SHCT_INCLUDED_HEADERS
    estimators/linear_least_squares.h health/channel_health.h io/atomic_file.h
    io/c3d_format.h io/trial_block.h kinematics/consistency_options.h models/cost_functions.h models/filters.h models/geometry.h
    models/rig_kinematics.h models/sensor_model.h multipos/multipos_holds.h
    multipos/multipos_types.h refine/refine_data.h refine/refine_options.h
    refine/refine_result.h refine/rig_parameters.h rig/rig_budget_options.h
    session/provenance.h sim/faults.h sim/helmet_truth.h sim/impact.h sim/motions.h
    sim/multipos_trial.h sim/random.h sim/trial_simulation.h so/so_poses.h)

foreach(header ${SHCT_API_HEADERS} ${SHCT_INCLUDED_HEADERS})
  get_filename_component(dir ${header} DIRECTORY)
  install(FILES ${CMAKE_SOURCE_DIR}/${header}
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/shct/${dir} COMPONENT cpp)
endforeach()
install(FILES ${CMAKE_BINARY_DIR}/generated/core/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/shct/core COMPONENT cpp)

# The umbrella target: every installed room (shct::shct; shct::shct in the build tree
# too, for the project's own consumers).
add_library(shct_all INTERFACE)
set_target_properties(shct_all PROPERTIES EXPORT_NAME shct)
foreach(room ${SHCT_INSTALLED_ROOMS})
  target_link_libraries(shct_all INTERFACE shct_${room})
endforeach()
add_library(shct::shct ALIAS shct_all)

set(SHCT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/shct)
list(TRANSFORM SHCT_INSTALLED_ROOMS PREPEND shct_ OUTPUT_VARIABLE installed_targets)
install(TARGETS ${installed_targets} shct_all EXPORT shctTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT cpp)
install(TARGETS shct RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cpp)
install(EXPORT shctTargets NAMESPACE shct:: DESTINATION ${SHCT_CMAKE_DIR}
        FILE shctTargets.cmake COMPONENT cpp)

configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/shctConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/generated/cmake/shctConfig.cmake
                              INSTALL_DESTINATION ${SHCT_CMAKE_DIR})
# 0.x: a minor version may break the API (docs/cpp-package.md), so a request for 0.1
# accepts 0.1.z (z ≥ the requested patch) and nothing else: not 0.2, not 1.0.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/generated/cmake/shctConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/generated/cmake/shctConfig.cmake
              ${CMAKE_BINARY_DIR}/generated/cmake/shctConfigVersion.cmake
        DESTINATION ${SHCT_CMAKE_DIR} COMPONENT cpp)
