// shct.kinematics (the C++ side: shct._shct._kinematics; python/shct/__init__.py wraps
// it in shct.Kinematics): kinematics/kinematics.h ExcludeKinematicsChannels and
// ComputeKinematics, the work of `shct kinematics` in memory, with the GIL released.
#include <pybind11/stl.h>

#include "health/rest_attitude.h"
#include "kinematics/consistency.h"
#include "kinematics/kinematics.h"
#include "kinematics/kinematics_ml.h"
#include "kinematics/kinematics_settings.h"
#include "python/shct/_common.h"
#include "python/shct/_inputs.h"

namespace shct::python {

void BindKinematics(py::module_& m) {
  m.def(
      "_kinematics",
      [](const py::object& calibration, const py::object& rest, const py::object& trial,
         const std::string& method, bool sigma, const py::object& point_mm,
         const py::object& rest_gravity_in_helmet,
         const std::vector<std::string>& exclude_channels, double max_time_jitter,
         double rest_max_noise_ratio, double rest_offset_tolerance_mm_s2,
         double rest_attitude_false_alarm, int threads,
         const std::string& on_inconsistent, double consistency_false_alarm,
         int consistency_window_frames, const py::object& progress_callback) {
        // The CLI's order of checks: the options, then the files.
        const Eigen::Vector3d g =
            DirectionArg(rest_gravity_in_helmet, "rest_gravity_in_helmet");
        KinematicsSettings settings;  // the CLI's translation (kinematics_settings.h)
        settings.method = method;
        settings.sigma = sigma;
        settings.point_mm = PointText(point_mm);
        settings.threads = threads;
        settings.on_inconsistent = on_inconsistent;
        settings.consistency_false_alarm = consistency_false_alarm;
        settings.consistency_window_frames = consistency_window_frames;
        const KinematicsFileOptions output = Unwrap(KinematicsFileOptionsFrom(settings));
        const RestCheckOptions rest_check = RestCheckArg(
            rest_max_noise_ratio, rest_offset_tolerance_mm_s2, rest_attitude_false_alarm);
        const Calibration c = CalibrationArg(calibration);
        std::vector<std::string> warnings;
        const std::vector<std::string> channels = ChannelsOf(c);
        TrialArg rest_arg =
            TrialArgOf(rest, "rest (arrays)", channels, max_time_jitter, &warnings);
        TrialArg trial_arg =
            TrialArgOf(trial, "trial (arrays)", channels, max_time_jitter, &warnings);
        PythonProgress progress(progress_callback);
        Warnings w;
        RestAttitudeFit attitude;
        ConsistencyVerdict verdict;
        StatusOr<KinematicsExclusion> exclusion = Status::Ok();
        StatusOr<Trial> result = Status::Ok();
        progress.Run([&] {
          exclusion = ExcludeKinematicsChannels(c, exclude_channels, rest_arg.input,
                                                rest_check, &w, max_time_jitter);
          if (exclusion.ok()) {
            result =
                ComputeKinematics(exclusion->remaining, rest_arg.input, g,
                                  trial_arg.input, &w, progress.meter(), max_time_jitter,
                                  rest_check, output, &attitude, &verdict);
          }
          return true;
        });
        if (!exclusion.ok()) Raise(exclusion.status());
        PyTrial columns;
        columns.trial = Unwrap(std::move(result), &progress);
        columns.trial.path = trial_arg.input.trial != nullptr
                                 ? trial_arg.input.trial->path
                                 : trial_arg.input.path;
        for (const Warning& x : w) warnings.push_back(x.message);
        py::dict info;
        info["warnings"] = warnings;
        info["exclusion"] = exclusion->note;
        info["rest_attitude"] = attitude.Summary();
        info["consistency"] = verdict.Summary();
        info["method"] = KinematicsMethodName(output.method);
        info["sigma"] = sigma;
        info["point_mm"] =
            output.point_mm ? py::cast(std::vector<double>(output.point_mm->data(),
                                                           output.point_mm->data() + 3))
                            : py::none();
        return py::make_tuple(std::move(columns), info);
      },
      py::arg("calibration"), py::arg("rest"), py::arg("trial"), py::arg("method"),
      py::arg("sigma"), py::arg("point_mm"), py::arg("rest_gravity_in_helmet"),
      py::arg("exclude_channels"), py::arg("max_time_jitter"),
      py::arg("rest_max_noise_ratio"), py::arg("rest_offset_tolerance_mm_s2"),
      py::arg("rest_attitude_false_alarm"), py::arg("threads"),
      py::arg("on_inconsistent"), py::arg("consistency_false_alarm"),
      py::arg("consistency_window_frames"), py::arg("progress"),
      "shct.kinematics's work (use shct.kinematics)");
  m.def("kinematics_column_names", &KinematicsColumnNames, py::arg("sigma") = false,
        "the columns of the kinematics CSV (`shct kinematics`), in order");
}

}  // namespace shct::python
