# The Python module `shct` (docs/python.md): one extension, shct._shct, from one binding
# file per part of the API beside its test (python/shct/_<part>.cc,
# python/tests/test_<part>.py, as pycolmap keeps them), and the pure-Python package
# python/shct/__init__.py. Built for ${Python3_EXECUTABLE} only (the top CMakeLists.txt
# chooses it: Debian's /usr/bin/python3 unless SHCT_PYTHON_EXECUTABLE says otherwise).
#
# In the build tree the package is build/python/shct/ (PYTHONPATH=build/python); the
# pytest suite runs from there under ctest (test `python`). `cmake --install` puts it in
# SHCT_PYTHON_INSTALL_DIR: by default where that interpreter looks for the packages of
# the install prefix: for /usr/local Debian's /usr/local/lib/python3.X/dist-packages,
# for /usr /usr/lib/python3/dist-packages, else <prefix>/lib/python3.X/site-packages.
file(GLOB shct_python_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shct/*.cc)
# NO_EXTRAS: no LTO (the rooms are not LTO objects) and no strip (debuggable).
pybind11_add_module(shct_python MODULE NO_EXTRAS ${shct_python_srcs})
set_target_properties(shct_python PROPERTIES OUTPUT_NAME _shct
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/shct)
target_include_directories(shct_python PRIVATE ${Python3_NumPy_INCLUDE_DIRS})
# The rooms the bindings include (docs/architecture.md "What is public"); never apps/.
target_link_libraries(shct_python PRIVATE shct_core shct_io shct_records shct_sim
                      shct_session shct_health shct_so shct_rig shct_multipos
                      shct_kinematics shct_verify shct_cluster shct_refine shct_impact
                      shct_impact_batch)
target_compile_definitions(shct_python PRIVATE
                           SHCT_PYTHON_INTERPRETER="${Python3_EXECUTABLE}")
# The package's pure-Python part beside the extension in the build tree.
file(GLOB shct_python_py CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shct/*.py)
foreach(py ${shct_python_py})
  get_filename_component(py_name ${py} NAME)
  configure_file(${py} ${CMAKE_BINARY_DIR}/python/shct/${py_name} COPYONLY)
endforeach()
if(TARGET shct_tests)
  add_dependencies(shct_tests shct_python)
endif()

if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(shct_python_default_dir lib/python3/dist-packages)
elseif(CMAKE_INSTALL_PREFIX STREQUAL "/usr/local" AND EXISTS /etc/debian_version)
  set(shct_python_default_dir
      lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
else()
  set(shct_python_default_dir
      lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages)
endif()
set(SHCT_PYTHON_INSTALL_DIR ${shct_python_default_dir} CACHE STRING
    "where cmake --install puts the Python package shct (relative: to the prefix)")
install(TARGETS shct_python LIBRARY DESTINATION ${SHCT_PYTHON_INSTALL_DIR}/shct COMPONENT python)
install(FILES ${shct_python_py} DESTINATION ${SHCT_PYTHON_INSTALL_DIR}/shct COMPONENT python)

if(SHCT_BUILD_TESTS)
  # pytest with the module's own interpreter (never the python3 first on PATH), on the
  # build tree's package, with the shct binary of this build for the CLI comparisons.
  add_test(NAME python
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
                   SHCT_BINARY=$<TARGET_FILE:shct> SHCT_SOURCE_DIR=${CMAKE_SOURCE_DIR}
                   SHCT_BUILD_DIR=${CMAKE_BINARY_DIR}
                   PYTHONDONTWRITEBYTECODE=1
                   ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python PROPERTIES TIMEOUT 300)
endif()
