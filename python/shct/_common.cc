// Errors, progress and the GIL for every binding file; see python/shct/_common.h.
#include "python/shct/_common.h"

#include <Python.h>

#include <chrono>

namespace shct::python {

PythonProgress::PythonProgress(py::object callback) : callback_(std::move(callback)) {
  meter_.set_observer([this](const std::string& line, bool final_line) {
    py::gil_scoped_acquire gil;
    if (error_) return false;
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

void PythonProgress::WatchUntil(const std::future<void>& done) {
  const auto step = std::chrono::duration<double>(kWatchSeconds);
  bool interrupted = false;
  while (done.wait_for(step) != std::future_status::ready) {
    if (interrupted) continue;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {  // Ctrl-C: KeyboardInterrupt is now set
      if (!error_)
        error_.emplace();  // fetched (cleared from the interpreter)
      else
        PyErr_Clear();
      meter_.Cancel();
      interrupted = true;
    }
  }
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
    // OSError(errno, message, path) when the system's errno is known: Python makes it
    // the subclass of that errno (FileNotFoundError for ENOENT, PermissionError, ...);
    // .strerror is the CLI's one-line message, .filename the path, and str() of it
    // "[Errno 2] <message>: '<path>'". Without errno: OSError(message).
    if (s.error_number() != 0) {
      py::object e = py::reinterpret_borrow<py::object>(PyExc_OSError)(
          s.error_number(), s.message(), s.file());
      PyErr_SetObject(reinterpret_cast<PyObject*>(Py_TYPE(e.ptr())), e.ptr());
    } else {
      PyErr_SetString(PyExc_OSError, s.message().c_str());
    }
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
