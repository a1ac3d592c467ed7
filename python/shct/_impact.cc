// shct.impact_metrics (C++ side shct._shct._impact_metrics; python/shct/__init__.py
// wraps it): impact_batch/impact_batch.h RunImpactBatch on trial files through a
// calibration (CalibratedTrialSource) or on kinematics CSVs (KinematicsFileSource), the
// work of `shct impact` without its files, with the GIL released.
#include <pybind11/stl.h>

#include "health/channel_selection.h"
#include "health/rest_attitude.h"
#include "impact/impact_metrics.h"
#include "impact/impact_results.h"
#include "impact_batch/impact_batch.h"
#include "kinematics/kinematics_ml.h"
#include "python/shct/_common.h"
#include "python/shct/_inputs.h"

namespace shct::python {
namespace {

std::vector<std::string> Paths(const py::object& list) {
  std::vector<std::string> out;
  if (list.is_none()) return out;
  if (py::isinstance<py::str>(list) || py::hasattr(list, "__fspath__"))
    return {PathOf(list)};
  for (const py::handle& p : list) out.push_back(PathOf(p));
  return out;
}

// One row of the CSV of FormatImpactCsv as a dict: the same keys, numbers unrounded.
py::dict Row(const ImpactTrialResult& r, bool any_sigma, bool any_consistency) {
  const std::vector<std::string>& names = ImpactMetricNames();
  const std::vector<double> v = FlattenImpactMetrics(r.metrics);
  py::dict d;
  d["trial"] = r.trial;
  for (size_t i = 0; i < v.size(); ++i) {
    d[py::str(names[i])] = v[i];
    if (any_sigma)
      d[py::str(names[i] + "_sigma")] =
          r.sigma.empty() ? py::none() : py::cast(r.sigma[i]);
  }
  d["sigma_draws"] = r.sigma.empty() ? 0 : r.sigma_draws;
  d["sigma_source"] = r.sigma.empty() ? std::string("none") : r.sigma_source;
  // The trial's consistency verdict (issue 19), as the CSV's `consistency` column.
  if (any_consistency)
    d["consistency"] = r.consistency.empty() ? std::string("not checked") : r.consistency;
  return d;
}

}  // namespace

void BindImpact(py::module_& m) {
  m.def(
      "_impact_metrics",
      [](const py::object& trial, const py::object& kinematics,
         const py::object& calibration, const py::object& rest,
         const std::string& cfc_standard, double a_cfc, double w_cfc, double wdot_cfc,
         const py::object& bric_critical_rad_s, int sigma_draws, int threads,
         const std::string& method, const py::object& point_mm,
         const py::object& rest_gravity_in_helmet,
         const std::vector<std::string>& exclude_channels, double max_time_jitter,
         double rest_max_noise_ratio, double rest_offset_tolerance_mm_s2,
         double rest_attitude_false_alarm) {
        const std::vector<std::string> kinematics_files = Paths(kinematics);
        const std::vector<std::string> trial_files = Paths(trial);
        const bool from_kinematics = !kinematics.is_none();
        const bool from_trials =
            !calibration.is_none() || !rest.is_none() || !trial.is_none();
        if (from_kinematics == from_trials ||
            (from_trials && (calibration.is_none() || rest.is_none() || trial.is_none())))
          throw py::value_error(
              "either calibration, rest and trial=[T1.csv, ...] or kinematics=[K1.csv, "
              "...] are required");
        const std::vector<std::string>& trials =
            from_kinematics ? kinematics_files : trial_files;
        if (trials.empty()) throw py::value_error("no trial given");
        ImpactBatchOptions options;
        options.impact.standard = Unwrap(ParseCfcStandard(cfc_standard));
        options.impact.a_cfc = a_cfc;
        options.impact.w_cfc = w_cfc;
        options.impact.wdot_cfc = wdot_cfc;
        {
          const std::vector<double> b = bric_critical_rad_s.cast<std::vector<double>>();
          if (b.size() != 3)
            throw py::value_error("bric_critical_rad_s: expected three numbers x,y,z");
          options.impact.bric_critical_rad_s = Eigen::Vector3d(b[0], b[1], b[2]);
        }
        Check(options.impact.Check());
        options.monte_carlo.draws = sigma_draws;
        Check(options.monte_carlo.Check());
        options.threads = ThreadsArg(threads);

        Warnings warnings;
        ImpactKinematicsSource source;
        std::string rest_attitude;
        if (from_kinematics) {
          source = KinematicsFileSource();
        } else {
          const Eigen::Vector3d g =
              DirectionArg(rest_gravity_in_helmet, "rest_gravity_in_helmet");
          const RestCheckOptions rest_check =
              RestCheckArg(rest_max_noise_ratio, rest_offset_tolerance_mm_s2,
                           rest_attitude_false_alarm);
          Calibration c = CalibrationArg(calibration);
          Check(ExcludeChannels(exclude_channels, &c, c.path));
          CalibratedSourceOptions source_options;
          source_options.method = Unwrap(ParseKinematicsMethod(method));
          source_options.point_mm = PointArg(point_mm);
          source_options.sigma = sigma_draws > 0;
          const std::string rest_path = PathOf(rest);
          RestAttitudeFit attitude;
          StatusOr<ImpactKinematicsSource> s = Status::Ok();
          {
            py::gil_scoped_release release;
            s = CalibratedTrialSource(c, rest_path, g, max_time_jitter, rest_check,
                                      &warnings, source_options, &attitude);
          }
          source = Unwrap(std::move(s));
          rest_attitude = attitude.Summary();
        }
        StatusOr<std::vector<ImpactTrialResult>> results = Status::Ok();
        {
          py::gil_scoped_release release;
          results = RunImpactBatch(trials, source, options);
        }
        const std::vector<ImpactTrialResult> r = Unwrap(std::move(results));
        const bool any_sigma =
            std::any_of(r.begin(), r.end(),
                        [](const ImpactTrialResult& x) { return !x.sigma.empty(); });
        const bool any_consistency = std::any_of(
            r.begin(), r.end(),
            [](const ImpactTrialResult& x) { return !x.consistency.empty(); });
        py::list rows;
        std::vector<std::string> summaries;
        for (const ImpactTrialResult& x : r) {
          rows.append(Row(x, any_sigma, any_consistency));
          summaries.push_back(FormatImpactSummary(x));
          for (const Warning& w : x.warnings) warnings.push_back(w);
        }
        std::vector<std::string> warning_lines;
        for (const Warning& w : warnings) warning_lines.push_back(w.message);
        py::dict info;
        info["warnings"] = warning_lines;
        info["summaries"] = summaries;
        info["rest_attitude"] = rest_attitude;
        info["sigma"] = DescribeImpactSigma(r);
        info["csv"] = FormatImpactCsv(r);
        return py::make_tuple(rows, info);
      },
      py::arg("trial"), py::arg("kinematics"), py::arg("calibration"), py::arg("rest"),
      py::arg("cfc_standard"), py::arg("a_cfc"), py::arg("w_cfc"), py::arg("wdot_cfc"),
      py::arg("bric_critical_rad_s"), py::arg("sigma_draws"), py::arg("threads"),
      py::arg("method"), py::arg("point_mm"), py::arg("rest_gravity_in_helmet"),
      py::arg("exclude_channels"), py::arg("max_time_jitter"),
      py::arg("rest_max_noise_ratio"), py::arg("rest_offset_tolerance_mm_s2"),
      py::arg("rest_attitude_false_alarm"), "shct.impact_metrics's work");
  m.def("impact_metric_names", &ImpactMetricNames,
        "the metrics of the impact CSV, in order (units in the names)");
}

}  // namespace shct::python
