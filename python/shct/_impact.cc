// shct.impact_metrics (C++ side shct._shct._impact_metrics; python/shct/__init__.py
// wraps it): impact_batch/impact_batch.h RunImpactBatch on trials through a
// calibration (CalibratedTrialSource: files, or Trials and arrays in memory by name,
// CalibratedSourceOptions::in_memory) or on kinematics CSVs (KinematicsFileSource), the
// work of `shct impact` without its files, with the GIL released, Ctrl-C and a progress
// callback (python/shct/_common.h).
#include <pybind11/stl.h>

#include <map>

#include "health/channel_selection.h"
#include "health/rest_attitude.h"
#include "impact/impact_metrics.h"
#include "impact/impact_results.h"
#include "impact_batch/impact_batch.h"
#include "kinematics/kinematics_ml.h"
#include "kinematics/kinematics_settings.h"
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

bool IsPath(const py::handle& x) {
  return py::isinstance<py::str>(x) || py::hasattr(x, "__fspath__");
}

// One trial (a path, a Trial, a dict of arrays), not a list of them.
bool IsOneTrial(const py::handle& x) {
  return IsPath(x) || py::isinstance<PyTrial>(x) || py::isinstance<py::dict>(x);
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
         double rest_attitude_false_alarm, const std::string& on_inconsistent,
         double consistency_false_alarm, int consistency_window_frames,
         const py::object& progress_callback) {
        PythonProgress progress(progress_callback);
        const std::vector<std::string> kinematics_files = Paths(kinematics);
        // Trials: paths, or (in memory) Trials and arrays, named for the batch.
        std::vector<py::object> trial_items;
        if (!trial.is_none()) {
          if (IsOneTrial(trial))
            trial_items.push_back(trial);
          else
            for (const py::handle& t : trial)
              trial_items.push_back(py::reinterpret_borrow<py::object>(t));
        }
        const bool from_kinematics = !kinematics.is_none();
        const bool from_trials =
            !calibration.is_none() || !rest.is_none() || !trial.is_none();
        if (from_kinematics == from_trials ||
            (from_trials && (calibration.is_none() || rest.is_none() || trial.is_none())))
          throw py::value_error(
              "either calibration, rest and trial=[T1.csv, ...] or kinematics=[K1.csv, "
              "...] are required");
        if ((from_kinematics ? kinematics_files.size() : trial_items.size()) == 0)
          throw py::value_error("no trial given");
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
        std::vector<std::string> trials;
        Calibration c;
        std::map<std::string, const Trial*> in_memory;
        std::vector<TrialArg> held;  // the arrays trials
        std::string rest_name;
        if (from_kinematics) {
          trials = kinematics_files;
          source = KinematicsFileSource();
        } else {
          const Eigen::Vector3d g =
              DirectionArg(rest_gravity_in_helmet, "rest_gravity_in_helmet");
          const RestCheckOptions rest_check =
              RestCheckArg(rest_max_noise_ratio, rest_offset_tolerance_mm_s2,
                           rest_attitude_false_alarm);
          c = CalibrationArg(calibration);
          Check(ExcludeChannels(exclude_channels, &c, c.path));
          // Trials in memory by name: a Trial's path (else "trial[k] (arrays)"), made
          // unique; the rest's likewise.
          const std::vector<std::string> channels = ChannelsOf(c);
          std::vector<std::string> array_warnings;
          const auto add = [&](const py::handle& item, const std::string& what) {
            if (IsPath(item)) return PathOf(item);
            TrialArg arg =
                TrialArgOf(item, what, channels, max_time_jitter, &array_warnings);
            std::string name =
                arg.input.trial->path.empty() ? what : arg.input.trial->path;
            while (in_memory.count(name) != 0 || name == rest_name) name += "'";
            in_memory[name] = arg.input.trial;
            held.push_back(std::move(arg));
            return name;
          };
          rest_name = add(rest, "rest (arrays)");
          for (size_t k = 0; k < trial_items.size(); ++k)
            trials.push_back(
                add(trial_items[k], "trial[" + std::to_string(k) + "] (arrays)"));
          for (const std::string& x : array_warnings) warnings.push_back({x});
          KinematicsSettings settings;  // as shct.kinematics (kinematics_settings.h)
          settings.method = method;
          settings.point_mm = PointText(point_mm);
          settings.on_inconsistent = on_inconsistent;
          settings.consistency_false_alarm = consistency_false_alarm;
          settings.consistency_window_frames = consistency_window_frames;
          const KinematicsFileOptions k = Unwrap(KinematicsFileOptionsFrom(settings));
          CalibratedSourceOptions source_options;
          source_options.method = k.method;
          source_options.point_mm = k.point_mm;
          source_options.sigma = sigma_draws > 0;
          source_options.on_inconsistent = k.on_inconsistent;
          source_options.consistency = k.consistency;
          if (!in_memory.empty())
            source_options.in_memory =
                [&in_memory](const std::string& name) -> const Trial* {
              auto it = in_memory.find(name);
              return it == in_memory.end() ? nullptr : it->second;
            };
          const std::string rest_path = rest_name;
          RestAttitudeFit attitude;
          source = Unwrap(progress.Run([&] {
            return CalibratedTrialSource(c, rest_path, g, max_time_jitter, rest_check,
                                         &warnings, source_options, &attitude);
          }),
                          &progress);
          rest_attitude = attitude.Summary();
        }
        options.progress = progress.meter();
        const std::vector<ImpactTrialResult> r =
            Unwrap(progress.Run([&] { return RunImpactBatch(trials, source, options); }),
                   &progress);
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
      py::arg("rest_attitude_false_alarm"), py::arg("on_inconsistent"),
      py::arg("consistency_false_alarm"), py::arg("consistency_window_frames"),
      py::arg("progress"), "shct.impact_metrics's work");
  m.def("impact_metric_names", &ImpactMetricNames,
        "the metrics of the impact CSV, in order (units in the names)");
}

}  // namespace shct::python
