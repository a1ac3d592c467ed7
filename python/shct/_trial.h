#pragma once
// shct.Trial (python/shct/_trial.cc): a trial in memory (core/trial.h) with the reader's
// warnings; its columns are numpy views of the C++ columns, no copy, each view keeping
// the Trial object alive (its `base`).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "core/trial.h"

namespace shct::python {

struct PyTrial {
  Trial trial;
  std::vector<std::string> warnings;
};

// Column `k` of the PyTrial held by `self`, as a read-only 1-D float64 view whose base
// is `self`.
pybind11::array ColumnView(const pybind11::object& self, size_t k);

// A float64 1-D array's values (a copy).
std::vector<double> ToVector(const pybind11::handle& array, const std::string& what);

}  // namespace shct::python
