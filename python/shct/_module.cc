// The extension shct._shct: one Bind* per binding file (python/shct/_<part>.cc); the
// package python/shct/__init__.py is its public face.
#include <pybind11/pybind11.h>

#include "core/version.h"
#include "python/shct/_common.h"

PYBIND11_MODULE(_shct, m) {
  m.doc() = "SHCT bindings (use the package shct, python/shct/__init__.py)";
  // The interpreter the module was built for (CMake's SHCT_PYTHON_EXECUTABLE).
  m.attr("__python__") = SHCT_PYTHON_INTERPRETER;
  m.attr("__version__") = SHCT_VERSION;
  shct::python::BindCommon(m);
  shct::python::BindTrial(m);
  shct::python::BindCalibration(m);
  shct::python::BindKinematics(m);
  shct::python::BindImpact(m);
  shct::python::BindSim(m);
  shct::python::BindProcedures(m);
}
