// Arguments shared by the kinematics and impact bindings; see python/shct/_inputs.h.
#include "python/shct/_inputs.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "core/parse.h"
#include "io/trial_reader.h"
#include "kinematics/kinematics_ml.h"
#include "python/shct/_common.h"
#include "records/calibration_json.h"

namespace shct::python {

Calibration CalibrationArg(const py::handle& calibration) {
  if (py::isinstance<Calibration>(calibration)) return calibration.cast<Calibration>();
  return Unwrap(ReadCalibrationJson(PathOf(calibration)));
}

std::vector<std::string> ChannelsOf(const Calibration& c) {
  std::vector<std::string> names;
  for (const auto& a : c.accelerometers) names.push_back(a.channel);
  for (const auto& g : c.gyroscopes) names.push_back(g.channel);
  return names;
}

TrialArg TrialArgOf(const py::handle& trial,
                    const std::string& what,
                    const std::vector<std::string>& required,
                    double max_time_jitter,
                    std::vector<std::string>* warnings) {
  TrialArg arg;
  if (py::isinstance<PyTrial>(trial)) {
    arg.input.trial = &trial.cast<const PyTrial&>().trial;
    return arg;
  }
  if (py::isinstance<py::dict>(trial)) {
    std::vector<std::string> names;
    std::vector<std::vector<double>> columns;
    for (const auto& [k, v] : trial.cast<py::dict>()) {
      names.push_back(py::str(k));
      columns.push_back(ToVector(v, what + " column " + names.back()));
    }
    TrialReadOptions options;
    options.required_columns = required;
    options.required_columns.insert(options.required_columns.begin(), "t");
    options.wanted_columns = options.required_columns;
    options.warn_ignored_columns = false;
    options.max_time_jitter = max_time_jitter;
    Warnings w;
    arg.from_arrays = std::make_unique<PyTrial>();
    arg.from_arrays->trial =
        Unwrap(TrialFromColumns(what, names, std::move(columns), options, &w));
    for (const Warning& x : w) warnings->push_back(x.message);
    arg.input.trial = &arg.from_arrays->trial;
    return arg;
  }
  arg.input.path = PathOf(trial);
  return arg;
}

Eigen::Vector3d DirectionArg(const py::handle& v, const std::string& flag) {
  Eigen::Vector3d d;
  std::string shown;
  if (py::isinstance<py::str>(v)) {
    shown = v.cast<std::string>();
    d = Unwrap(internal::ParseXyzFlag(flag, shown, "of a non-zero direction"));
  } else {
    const std::vector<double> x = v.cast<std::vector<double>>();
    if (x.size() != 3)
      throw py::value_error(flag +
                            ": expected three numbers x,y,z of a non-zero direction");
    d = Eigen::Vector3d(x[0], x[1], x[2]);
    shown = py::str(v);
  }
  if (!(d.norm() > 0.0) || !d.allFinite())
    throw py::value_error("--" + flag + "=" + shown +
                          ": expected three numbers x,y,z of a non-zero direction");
  return d.normalized();
}

std::string PointText(const py::handle& v) {
  if (v.is_none()) return "";
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  std::string text;
  for (const py::handle& x : v) {
    if (!text.empty()) text += ",";
    text +=
        py::repr(py::float_(py::reinterpret_borrow<py::object>(x))).cast<std::string>();
  }
  return text;
}

RestCheckOptions RestCheckArg(double max_noise_ratio,
                              double offset_tolerance_mm_s2,
                              double false_alarm) {
  RestCheckOptions o;
  o.max_noise_ratio = max_noise_ratio;
  o.attitude.offset_tolerance_mm_s2 = offset_tolerance_mm_s2;
  o.attitude.false_alarm = false_alarm;
  Check(o.Check());
  return o;
}

int ThreadsArg(int threads) {
  if (threads < 0)
    throw py::value_error("--threads=" + std::to_string(threads) +
                          ": expected 0 (one per core) or more");
  return threads;
}

}  // namespace shct::python
