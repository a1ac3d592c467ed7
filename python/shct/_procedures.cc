// The calibration procedures: calibrate_so/mp/dp/gyro/static and refine, each as its
// `shct` command without the file it writes: the session manifest(s) read and the
// channels excluded as the CLI does, the procedure's options from the CLI's flags (same
// names, same defaults: the options structs' own), checked by the structs' Check(),
// run with the GIL released. Each returns a Calibration with two more attributes:
// `warnings` (list of str) and `summary` (what the command prints before "written").
#include <pybind11/stl.h>

#include <thread>

#include "health/channel_selection.h"
#include "multipos/multipos_calibration.h"
#include "multipos/multipos_drift.h"
#include "python/shct/_common.h"
#include "python/shct/_inputs.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "refine/refine_settings.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "rig/mp_calibration.h"
#include "so/so_calibration.h"
#include "verify/summary.h"

namespace shct::python {
namespace {

SessionManifest SessionArg(const py::handle& session,
                           const std::vector<std::string>& exclude_channels,
                           double max_time_jitter) {
  SessionManifest s = Unwrap(ReadSessionYaml(PathOf(session)));
  s.max_time_jitter = max_time_jitter;
  Check(ExcludeChannels(exclude_channels, &s));
  return s;
}

LowPassOptions LowPass(double cutoff_hz, int order) {
  LowPassOptions o;
  o.cutoff_hz = cutoff_hz;
  o.order = order;
  return o;
}

// Runs `work` (returning StatusOr<R>) without the GIL, with a progress meter: Ctrl-C
// and the callback's exception stop it (python/shct/_common.h).
template <typename Options, typename Work>
auto Run(Options* options, const py::object& callback, Work work) {
  PythonProgress progress(callback);
  options->progress = progress.meter();
  return Unwrap(progress.Run(work), &progress);
}

py::object WithReport(Calibration c, const Warnings& warnings, std::string summary) {
  summary += FormatCalibrationTable(c);
  py::object out = py::cast(std::move(c));
  std::vector<std::string> lines;
  for (const Warning& w : warnings) lines.push_back(w.message);
  out.attr("warnings") = lines;
  out.attr("summary") = summary;
  return out;
}

const char* kCommon = R"(
  session           session manifest (YAML, SPEC §5.7), str or os.PathLike
  exclude_channels  channels left out everywhere, e.g. ["acc_7"] (dropped from the
                    helmet, listed in the provenance "excluded_channels")
  max_time_jitter   largest deviation of a timestamp from its uniform grid, fraction of
                    the sampling interval (default 0.25)
  progress          None, or a callable progress(line: str, final: bool)

Returns a Calibration (SPEC §5.4), with .warnings (list of str) and .summary (the text
the command prints). ValueError for bad input or options (the CLI's one-line message),
OSError for files that cannot be read.)";

}  // namespace

void BindProcedures(py::module_& m) {
  const SoOptions so;
  m.def(
      "calibrate_so",
      [](const py::object& session, double max_fit_rms_mm,
         const std::vector<std::string>& exclude_channels, double max_time_jitter,
         const py::object& progress) {
        SessionManifest s = SessionArg(session, exclude_channels, max_time_jitter);
        SoOptions options;
        options.max_fit_rms_mm = max_fit_rms_mm;
        Check(options.Check());
        Warnings w;
        SoResult r = Run(&options, progress, [&] { return CalibrateSo(s, options, &w); });
        return WithReport(std::move(r.calibration), w, "");
      },
      py::arg("session"), py::kw_only(), py::arg("max_fit_rms_mm") = so.max_fit_rms_mm,
      py::arg("exclude_channels") = std::vector<std::string>(),
      py::arg("max_time_jitter") = kDefaultMaxTimeJitter,
      py::arg("progress") = py::none(),
      (std::string(
           "calibrate_so(session, *, max_fit_rms_mm=3.0, ...) -> Calibration\n\n"
           "`shct calibrate-so`: accelerometer positions from the wand, S, n, O "
           "from quasi-static motion (seed I).\n\n"
           "  max_fit_rms_mm    frames whose helmet-marker rigid fit has a larger "
           "rms are dropped, mm (default 3)") +
       kCommon)
          .c_str());

  const MpOptions mp;
  m.def(
      "calibrate_mp",
      [](const py::object& session, const py::object& positions, double encoder_cutoff_hz,
         int encoder_filter_order, const std::vector<std::string>& exclude_channels,
         double max_time_jitter, const py::object& progress) {
        SessionManifest s = SessionArg(session, exclude_channels, max_time_jitter);
        if (positions.is_none())
          throw py::value_error(
              "--positions=A_so.json is required (accelerometer positions)");
        const Calibration p = CalibrationArg(positions);
        MpOptions options;
        options.lowpass = LowPass(encoder_cutoff_hz, encoder_filter_order);
        Check(options.Check());
        Warnings w;
        MpResult r =
            Run(&options, progress, [&] { return CalibrateMp(s, p, options, &w); });
        return WithReport(std::move(r.calibration), w, "");
      },
      py::arg("session"), py::kw_only(), py::arg("positions") = py::none(),
      py::arg("encoder_cutoff_hz") = mp.lowpass.cutoff_hz,
      py::arg("encoder_filter_order") = mp.lowpass.order,
      py::arg("exclude_channels") = std::vector<std::string>(),
      py::arg("max_time_jitter") = kDefaultMaxTimeJitter,
      py::arg("progress") = py::none(),
      (std::string(
           "calibrate_mp(session, *, positions, encoder_cutoff_hz=10, "
           "encoder_filter_order=4, ...) -> Calibration\n\n"
           "`shct calibrate-mp`: accelerometers on the single pendulum (seed II).\n\n"
           "  positions         Calibration (or its JSON path) whose accelerometer "
           "positions are used (e.g. calibrate_so's), required\n"
           "  encoder_cutoff_hz cut-off of the zero-phase Butterworth low-pass of "
           "the encoder angles before differentiating, Hz (0 = none; default 10)\n"
           "  encoder_filter_order  its order per pass (default 4)") +
       kCommon)
          .c_str());

  const DpOptions dp;
  m.def(
      "calibrate_dp",
      [](const py::object& session, double encoder_cutoff_hz, int encoder_filter_order,
         const std::vector<std::string>& exclude_channels, double max_time_jitter,
         const py::object& progress) {
        SessionManifest s = SessionArg(session, exclude_channels, max_time_jitter);
        DpOptions options;
        options.lowpass = LowPass(encoder_cutoff_hz, encoder_filter_order);
        Check(options.Check());
        Warnings w;
        DpResult r = Run(&options, progress, [&] { return CalibrateDp(s, options, &w); });
        std::string holds = FormatDpHolds(r);
        return WithReport(std::move(r.calibration), w, holds);
      },
      py::arg("session"), py::kw_only(),
      py::arg("encoder_cutoff_hz") = dp.lowpass.cutoff_hz,
      py::arg("encoder_filter_order") = dp.lowpass.order,
      py::arg("exclude_channels") = std::vector<std::string>(),
      py::arg("max_time_jitter") = kDefaultMaxTimeJitter,
      py::arg("progress") = py::none(),
      (std::string(
           "calibrate_dp(session, *, encoder_cutoff_hz=10, encoder_filter_order=4, "
           "...) -> Calibration\n\n"
           "`shct calibrate-dp`: accelerometers on the double pendulum (seed III).\n\n"
           "  encoder_cutoff_hz, encoder_filter_order  the encoder low-pass (Hz; "
           "0 = none), as calibrate_mp") +
       kCommon)
          .c_str());

  const GyroOptions gyro;
  m.def(
      "calibrate_gyro",
      [](const py::object& session, double encoder_cutoff_hz, int encoder_filter_order,
         const std::vector<std::string>& exclude_channels, double max_time_jitter,
         const py::object& progress) {
        SessionManifest s = SessionArg(session, exclude_channels, max_time_jitter);
        GyroOptions options;
        options.lowpass = LowPass(encoder_cutoff_hz, encoder_filter_order);
        Check(options.Check());
        Warnings w;
        GyroResult r =
            Run(&options, progress, [&] { return CalibrateGyro(s, options, &w); });
        return WithReport(std::move(r.calibration), w, "");
      },
      py::arg("session"), py::kw_only(),
      py::arg("encoder_cutoff_hz") = gyro.lowpass.cutoff_hz,
      py::arg("encoder_filter_order") = gyro.lowpass.order,
      py::arg("exclude_channels") = std::vector<std::string>(),
      py::arg("max_time_jitter") = kDefaultMaxTimeJitter,
      py::arg("progress") = py::none(),
      (std::string("calibrate_gyro(session, *, encoder_cutoff_hz=10, "
                   "encoder_filter_order=4, ...) -> Calibration\n\n"
                   "`shct calibrate-gyro`: gyroscopes on the rigs (seed IV).\n\n"
                   "  encoder_cutoff_hz, encoder_filter_order  the encoder low-pass") +
       kCommon)
          .c_str());

  m.def(
      "calibrate_static",
      [](const py::object& session, const py::object& reference, double drift_sigmas,
         const std::vector<std::string>& exclude_channels, double max_time_jitter,
         const py::object& progress) {
        SessionManifest s = SessionArg(session, exclude_channels, max_time_jitter);
        std::optional<Calibration> ref;
        std::string reference_path;
        if (!reference.is_none()) {
          ref = CalibrationArg(reference);
          reference_path = ref->path;
        }
        if (!(drift_sigmas > 0.0)) throw py::value_error("--drift_sigmas must be > 0");
        MultiposOptions options;
        Check(options.Check());
        Warnings w;
        MultiposResult r = Run(&options, progress, [&] {
          return CalibrateMultipos(s, options, ref ? &*ref : nullptr, &w);
        });
        std::string summary = FormatMultiposSummary(r);
        std::string drift_table;
        if (ref) {
          const std::vector<ChannelDrift> drift =
              CompareCalibrations(r.calibration, *ref, drift_sigmas);
          r.calibration.provenance["drift"] =
              DriftJson(drift, drift_sigmas, reference_path);
          drift_table = FormatDriftTable(drift, drift_sigmas);
        }
        py::object out = WithReport(std::move(r.calibration), w, summary);
        out.attr("summary") = out.attr("summary").cast<std::string>() + drift_table;
        return out;
      },
      py::arg("session"), py::kw_only(), py::arg("reference") = py::none(),
      py::arg("drift_sigmas") = 3.0,
      py::arg("exclude_channels") = std::vector<std::string>(),
      py::arg("max_time_jitter") = kDefaultMaxTimeJitter,
      py::arg("progress") = py::none(),
      (std::string(
           "calibrate_static(session, *, reference=None, drift_sigmas=3.0, ...) -> "
           "Calibration\n\n"
           "`shct calibrate-static`: the field check without a rig (holds, "
           "accelerometers from gravity, gyros from the moves, drift).\n\n"
           "  reference         Calibration (or JSON path) to compare with: frame "
           "and drift verdict (provenance \"drift\")\n"
           "  drift_sigmas      with reference: a channel whose change exceeds this "
           "many combined σ is flagged (default 3)") +
       kCommon)
          .c_str());

  const RefineSettings refine;
  m.def(
      "refine",
      [](const py::object& sessions, const py::object& init, const std::string& loss,
         double loss_scale_sigma, int bin_frames, bool refine_encoder_zeros,
         bool refine_mount_rotation, bool refine_mount_origin, bool refine_dp_slider,
         int rig_max_passes, double rest_max_noise_ratio,
         double rest_offset_tolerance_mm_s2, double rest_attitude_false_alarm,
         int threads, const std::vector<std::string>& exclude_channels,
         double max_time_jitter, const py::object& progress) {
        std::vector<SessionManifest> list;
        if (py::isinstance<py::str>(sessions) || py::hasattr(sessions, "__fspath__")) {
          list.push_back(SessionArg(sessions, exclude_channels, max_time_jitter));
        } else {
          for (const py::handle& s : sessions)
            list.push_back(SessionArg(s, exclude_channels, max_time_jitter));
        }
        std::optional<Calibration> start;
        if (!init.is_none()) start = CalibrationArg(init);
        RefineSettings settings;  // the CLI's translation (refine/refine_settings.h)
        settings.loss = loss;
        settings.loss_scale_sigma = loss_scale_sigma;
        settings.bin_frames = bin_frames;
        settings.refine_encoder_zeros = refine_encoder_zeros;
        settings.refine_mount_rotation = refine_mount_rotation;
        settings.refine_mount_origin = refine_mount_origin;
        settings.refine_dp_slider = refine_dp_slider;
        settings.rig_max_passes = rig_max_passes;
        settings.rest_max_noise_ratio = rest_max_noise_ratio;
        settings.rest_offset_tolerance_mm_s2 = rest_offset_tolerance_mm_s2;
        settings.rest_attitude_false_alarm = rest_attitude_false_alarm;
        settings.threads = threads;
        RefineOptions options = Unwrap(RefineOptionsFrom(settings));
        Warnings w;
        RefineResult r =
            Run(&options, progress, [&] { return Refine(list, start, options, &w); });
        std::string report = FormatRefineReport(r);
        py::object out = WithReport(std::move(r.calibration), w, "");
        out.attr("summary") = report;
        return out;
      },
      py::arg("sessions"), py::kw_only(), py::arg("init") = py::none(),
      py::arg("loss") = refine.loss,
      py::arg("loss_scale_sigma") = refine.loss_scale_sigma,
      py::arg("bin_frames") = refine.bin_frames,
      py::arg("refine_encoder_zeros") = refine.refine_encoder_zeros,
      py::arg("refine_mount_rotation") = refine.refine_mount_rotation,
      py::arg("refine_mount_origin") = refine.refine_mount_origin,
      py::arg("refine_dp_slider") = refine.refine_dp_slider,
      py::arg("rig_max_passes") = refine.rig_max_passes,
      py::arg("rest_max_noise_ratio") = refine.rest_max_noise_ratio,
      py::arg("rest_offset_tolerance_mm_s2") = refine.rest_offset_tolerance_mm_s2,
      py::arg("rest_attitude_false_alarm") = refine.rest_attitude_false_alarm,
      py::arg("threads") = refine.threads,
      py::arg("exclude_channels") = std::vector<std::string>(),
      py::arg("max_time_jitter") = kDefaultMaxTimeJitter,
      py::arg("progress") = py::none(),
      R"(refine(sessions, *, init=None, loss="huber", loss_scale_sigma=3.0, ...) -> Calibration

`shct refine`: the joint robust refinement over sessions, with the rig parameters.

  sessions              one session manifest or a list of them (YAML paths)
  init                  initial Calibration (or JSON path); None: the linear DP + gyro
                        calibration of the first session
  loss                  robust loss: huber, cauchy or none (default huber)
  loss_scale_sigma      its scale in units of each channel's σ (default 3)
  bin_frames            file frames averaged per residual; 0 = automatic per trial
                        (default), 1 = no binning
  refine_encoder_zeros  also refine every rig's encoder zeros, deg (default False)
  refine_mount_rotation also refine a small rotation of every rig's mount, deg
  refine_mount_origin   also refine every rig's mount origin, mm
  refine_dp_slider      also refine the DP slider, mm (not with refine_mount_origin)
  rig_max_passes        re-linearisation passes at most with a refine_* flag (default 4)
  rest_max_noise_ratio, rest_offset_tolerance_mm_s2, rest_attitude_false_alarm
                        the rest checks (defaults 1.5, 500 mm/s², 1e-4), as kinematics
  threads               Ceres' threads for the covariance (0 = one per core)
  exclude_channels, max_time_jitter, progress   as the calibrate_* functions

Returns a Calibration with .warnings and .summary (the refinement report).)");
}

}  // namespace shct::python
