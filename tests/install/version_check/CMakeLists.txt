# find_package(shct <SHCT_REQUEST> REQUIRED) against the install in CMAKE_PREFIX_PATH
# only (no system path: an shct in /usr/local must not answer for it). Run by
# tests/install/install_consumer_test.sh with the requests the package must refuse
# (it is 0.1.0, SameMinorVersion: cmake/install.cmake): 0.2, 1.0, 0.0, 0.1.1. It
# expects this configure to fail naming the installed shctConfig.cmake and its version
# 0.1.0 as "considered but not accepted". No language: the refusal comes from
# shctConfigVersion.cmake, before any dependency is looked for. (The consumer, which
# asks for 0.1, is the accepted case.)
cmake_minimum_required(VERSION 3.16)
project(shct_version_check LANGUAGES NONE)
find_package(shct ${SHCT_REQUEST} REQUIRED CONFIG NO_CMAKE_SYSTEM_PATH
             NO_SYSTEM_ENVIRONMENT_PATH NO_CMAKE_PACKAGE_REGISTRY
             NO_CMAKE_SYSTEM_PACKAGE_REGISTRY)
message(FATAL_ERROR "shct ${SHCT_REQUEST} was accepted: shct ${shct_VERSION} in ${shct_DIR}")
