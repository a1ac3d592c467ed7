#pragma once
// The inputs shct.kinematics and shct.impact_metrics share (python/shct/_inputs.cc): a
// calibration given as a Calibration or a path; a trial given as a path, a Trial, or
// arrays ({name: 1-D array}, checked as a file by io/trial_reader.h TrialFromColumns);
// a direction or a point given as three numbers or the CLI's "x,y,z"; the rest checks.

#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "health/rest_check.h"
#include "kinematics/kinematics.h"
#include "python/shct/_trial.h"

namespace shct::python {

Calibration CalibrationArg(const pybind11::handle& calibration);

// A trial argument made into what ComputeKinematics takes; holds an arrays trial.
struct TrialArg {
  KinematicsTrialInput input;
  std::unique_ptr<PyTrial> from_arrays;
};
// `what` names an arrays trial in messages ("rest (arrays)"); `required` its columns.
TrialArg TrialArgOf(const pybind11::handle& trial,
                    const std::string& what,
                    const std::vector<std::string>& required,
                    double max_time_jitter,
                    std::vector<std::string>* warnings);

// --rest_gravity_in_helmet: three numbers or "x,y,z", non-zero, normalised.
Eigen::Vector3d DirectionArg(const pybind11::handle& v, const std::string& flag);
// --point_mm as the CLI's text (kinematics/kinematics_settings.h parses it): None → "",
// a str as it is, numbers joined by "," in their repr (exact).
std::string PointText(const pybind11::handle& v);
// The rest checks of the CLI's --rest_* flags, checked.
RestCheckOptions RestCheckArg(double max_noise_ratio,
                              double offset_tolerance_mm_s2,
                              double false_alarm);
// --threads: 0 (one per core) or more.
int ThreadsArg(int threads);
// Every channel of `c`, accelerometers first.
std::vector<std::string> ChannelsOf(const Calibration& c);

}  // namespace shct::python
