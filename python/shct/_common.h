#pragma once
// What every binding file of the extension shct._shct shares (python/shct/_*.cc):
//   - errors: a Status becomes OSError (Status::FileError: a file the system refused)
//     or ValueError (everything else: bad input, bad options), carrying the CLI's
//     one-line message unchanged; an interrupted call raises KeyboardInterrupt (or the
//     progress callback's own exception);
//   - long work: PythonProgress::Run runs it on a thread of its own with the GIL
//     released (py::gil_scoped_release: other Python threads run meanwhile), while the
//     calling thread waits and, every kWatchSeconds, takes the GIL briefly to check for
//     Ctrl-C (PyErr_CheckSignals, which only the main thread can do): an interrupt
//     cancels the work's ProgressMeter (core/progress.h Cancel), the work stops at its
//     next check and the call raises KeyboardInterrupt. The meter's observer re-acquires
//     the GIL at each draw (at most every 0.2 s) and calls the optional callback
//     `progress(line: str, final: bool)` (from the work's thread); an exception it
//     raises stops the work the same way and is re-raised.

#include <pybind11/pybind11.h>

#include <exception>
#include <future>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include "core/progress.h"
#include "core/status.h"

namespace shct::python {

namespace py = pybind11;

class PythonProgress {
 public:
  static constexpr double kWatchSeconds = 0.05;  // how often Ctrl-C is looked for

  // `callback`: None (Ctrl-C only) or a callable (line: str, final: bool).
  explicit PythonProgress(py::object callback);
  ~PythonProgress();
  PythonProgress(const PythonProgress&) = delete;
  PythonProgress& operator=(const PythonProgress&) = delete;
  ProgressMeter* meter() { return &meter_; }

  // With the GIL held: `work()` (no Python inside) on a thread of its own, the GIL
  // released, Ctrl-C watched (above); returns what it returns, rethrows what it throws.
  // Then RaiseIfStopped().
  template <typename Work>
  auto Run(Work work) -> decltype(work()) {
    using R = decltype(work());
    std::optional<R> result;
    std::exception_ptr failure;
    std::promise<void> finished;
    std::future<void> done = finished.get_future();
    {
      py::gil_scoped_release release;
      std::thread worker([&] {
        try {
          result.emplace(work());
        } catch (...) {
          failure = std::current_exception();
        }
        finished.set_value();
      });
      WatchUntil(done);
      worker.join();
    }
    if (failure) std::rethrow_exception(failure);
    RaiseIfStopped();
    return std::move(*result);
  }

  // With the GIL held, after the call: re-raises what stopped it (KeyboardInterrupt,
  // the callback's exception), if anything did.
  void RaiseIfStopped();

 private:
  // Without the GIL: waits for `done`, looking for Ctrl-C every kWatchSeconds.
  void WatchUntil(const std::future<void>& done);

  ProgressMeter meter_{nullptr};
  py::object callback_;
  std::optional<py::error_already_set> error_;  // accessed with the GIL held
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
