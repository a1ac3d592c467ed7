// Errors, progress and the GIL for every binding file; see python/shct/_common.h.
#include "python/shct/_common.h"

#include <Python.h>

namespace shct::python {

PythonProgress::PythonProgress(py::object callback) : callback_(std::move(callback)) {
  meter_.set_observer([this](const std::string& line, bool final_line) {
    py::gil_scoped_acquire gil;
    if (error_) return false;
    if (PyErr_CheckSignals() != 0) {  // Ctrl-C: KeyboardInterrupt is now set
      error_.emplace();
      return false;
    }
    if (!callback_.is_none()) {
      try {
        callback_(line, final_line);
      } catch (py::error_already_set& e) {
        error_.emplace(std::move(e));
        return false;
      }
    }
    return true;
  });
}

PythonProgress::~PythonProgress() {
  // The meter's phase may still be open (an error): close it without a callback.
  meter_.set_observer(nullptr);
  meter_.Abandon();
}

void PythonProgress::RaiseIfStopped() {
  if (!error_) return;
  py::error_already_set e = std::move(*error_);
  error_.reset();
  throw e;
}

void Raise(const Status& s, PythonProgress* progress) {
  if (progress != nullptr) progress->RaiseIfStopped();
  if (s.is_file_error()) {
    PyErr_SetString(PyExc_OSError, s.message().c_str());
    throw py::error_already_set();
  }
  throw py::value_error(s.message());
}

std::string PathOf(const py::handle& path) {
  py::object os = py::module_::import("os");
  return os.attr("fspath")(path).cast<std::string>();
}

void BindCommon(py::module_& m) { m.attr("kCancelledMessage") = kCancelledMessage; }

}  // namespace shct::python
