#pragma once
// What every binding file of the extension shct._shct shares (python/shct/_*.cc):
//   - errors: a Status becomes OSError (Status::FileError: a file the system refused)
//     or ValueError (everything else: bad input, bad options), carrying the CLI's
//     one-line message unchanged; an interrupted call raises KeyboardInterrupt (or the
//     progress callback's own exception);
//   - long work: PythonProgress, a ProgressMeter (core/progress.h) whose observer
//     re-acquires the GIL briefly at each draw (at most every 0.2 s), checks for
//     Ctrl-C (PyErr_CheckSignals) and calls the optional callback
//     `progress(line: str, final: bool)`; the call itself runs with the GIL released
//     (py::gil_scoped_release), so other Python threads run meanwhile.

#include <pybind11/pybind11.h>

#include <optional>
#include <string>
#include <utility>

#include "core/progress.h"
#include "core/status.h"

namespace shct::python {

namespace py = pybind11;

class PythonProgress {
 public:
  // `callback`: None (Ctrl-C only) or a callable (line: str, final: bool).
  explicit PythonProgress(py::object callback);
  ~PythonProgress();
  PythonProgress(const PythonProgress&) = delete;
  PythonProgress& operator=(const PythonProgress&) = delete;
  ProgressMeter* meter() { return &meter_; }
  // With the GIL held, after the call: re-raises what stopped it (KeyboardInterrupt,
  // the callback's exception), if anything did.
  void RaiseIfStopped();

 private:
  ProgressMeter meter_{nullptr};
  py::object callback_;
  std::optional<py::error_already_set> error_;
};

// Raises `s` (not OK) as OSError or ValueError; with `progress` that was stopped, what
// stopped it instead.
[[noreturn]] void Raise(const Status& s, PythonProgress* progress = nullptr);
inline void Check(const Status& s, PythonProgress* progress = nullptr) {
  if (progress != nullptr) progress->RaiseIfStopped();
  if (!s.ok()) Raise(s, progress);
}
template <typename T>
T Unwrap(StatusOr<T> v, PythonProgress* progress = nullptr) {
  if (progress != nullptr) progress->RaiseIfStopped();
  if (!v.ok()) Raise(v.status(), progress);
  return std::move(*v);
}

// A str or os.PathLike as a path (os.fspath).
std::string PathOf(const py::handle& path);

void BindCommon(py::module_& m);
void BindTrial(py::module_& m);
void BindCalibration(py::module_& m);
void BindKinematics(py::module_& m);
void BindImpact(py::module_& m);
void BindSim(py::module_& m);
void BindProcedures(py::module_& m);

}  // namespace shct::python
