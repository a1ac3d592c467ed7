// shct.simulate: sim/simulate_settings.h (the options of `shct simulate`, one
// translation) and sim/campaign.h SimulateCampaign, with the GIL released; the truth
// metrics of impacts_truth.json from impact/impact_results.h, as the CLI's.
#include <pybind11/stl.h>

#include "impact/impact_results.h"
#include "io/output_path.h"
#include "python/shct/_common.h"
#include "sim/campaign.h"
#include "sim/simulate_settings.h"

namespace shct::python {

namespace {

const char* kSimulateDoc =
    R"(simulate(out_dir, *, seed=1, sessions=1, duration_scale=1.0, ...) -> dict

Writes a complete synthetic campaign into out_dir (created if missing), as
`shct simulate --out=DIR`: helmet.yaml, the rigs, session.yaml and its trials, truth.json
(the true calibration), dp_verify_truth.csv; see docs/data-contract.md. Keywords (the
CLI's flags, same names, units and defaults):

  seed=1                      random seed (same seed, same files)
  sessions=1                  calibration sessions (days) with drifted offsets
  duration_scale=1.0          multiplies every trial's duration (0 < x <= 10)
  mp_free_swing=False         the single pendulum swings freely (ill-conditioned case)
  acc_noise_mv=None           accelerometer noise, mV rms (None: 0.4; impact helmet 0.5)
  gyro_noise_mv=None          gyroscope noise, mV rms (None: 0.3; impact helmet 1)
  marker_noise_mm=0.4         marker noise, mm rms per coordinate
  encoder_resolution_deg=0.01 encoder quantisation step, deg
  adc_bits=16                 ADC resolution over 0-5 V (0 = no quantisation)
  marker_outlier_fraction=0.0 SO marker frames with one marker jumped by tens of mm
  acc_spike_fraction=0.0      accelerometer samples spiked
  offset_drift_v=0.02         rms drift of the offsets between sessions, V
  rest_tilt_deg=0.0           rest trials turned about x of {H} from the stated attitude
  accelerometer_only_sessions=""  e.g. "2" or "2,3": sessions without gyro columns
  c3d=False                   SO trials as C3D (200 Hz markers, 1000 Hz analog)
  multipos=False              a multipos trial in every session (calibrate-static)
  helmet_seed=0               seed of the helmet's manufacturing spread (0 = seed)
  sensitivity_change=""       CHANNEL:PERCENT, e.g. "acc_5:1" (+1 %)
  impact_trials=0             head-impact trials impact_k.csv in session 1
  impact_helmet=False         an impact-grade helmet (2.5 mV/g, 0.01 V/(rad/s))
  fault=""                    channel faults, e.g. "acc_7:gain=1.05" (docs/data-contract.md)
  progress=None               callable progress(line: str, final: bool)

Returns {"files": [...], "trials": [{"file", "kind", "frames", "rate_hz", "columns"}],
"impacts", "impacts_redrawn", "impacts_scaled"}. ValueError for bad options (the CLI's
messages), OSError when out_dir cannot be made.)";

}  // namespace

void BindSim(py::module_& m) {
  // The defaults are SimulateSettings' (those of `shct simulate`).
  const sim::SimulateSettings d;
  m.def(
      "simulate",
      [](const py::object& out_dir, uint64_t seed, int sessions, double duration_scale,
         bool mp_free_swing, std::optional<double> acc_noise_mv,
         std::optional<double> gyro_noise_mv, double marker_noise_mm,
         double encoder_resolution_deg, int adc_bits, double marker_outlier_fraction,
         double acc_spike_fraction, double offset_drift_v, double rest_tilt_deg,
         const std::string& accelerometer_only_sessions, bool c3d, bool multipos,
         uint64_t helmet_seed, const std::string& sensitivity_change, int impact_trials,
         bool impact_helmet, const std::string& fault,
         const py::object& progress_callback) {
        const std::string out = PathOf(out_dir);
        Check(CheckOutputFolder("out", out));
        sim::SimulateSettings s;
        s.seed = seed;
        s.sessions = sessions;
        s.duration_scale = duration_scale;
        s.mp_free_swing = mp_free_swing;
        s.acc_noise_mv = acc_noise_mv;
        s.gyro_noise_mv = gyro_noise_mv;
        s.marker_noise_mm = marker_noise_mm;
        s.encoder_resolution_deg = encoder_resolution_deg;
        s.adc_bits = adc_bits;
        s.marker_outlier_fraction = marker_outlier_fraction;
        s.acc_spike_fraction = acc_spike_fraction;
        s.offset_drift_v = offset_drift_v;
        s.rest_tilt_deg = rest_tilt_deg;
        s.accelerometer_only_sessions = accelerometer_only_sessions;
        s.c3d = c3d;
        s.multipos = multipos;
        s.helmet_seed = helmet_seed;
        s.sensitivity_change = sensitivity_change;
        s.impact_trials = impact_trials;
        s.impact_helmet = impact_helmet;
        s.fault = fault;
        const sim::CampaignOptions options = Unwrap(sim::CampaignOptionsFrom(s));
        Check(options.Check());
        PythonProgress progress(progress_callback);
        sim::CampaignSummary summary;
        const Status st = progress.Run([&] {
          return sim::SimulateCampaign(options, out, &summary, progress.meter(),
                                       [](const KinematicsSeries& truth) {
                                         return ImpactMetricsJson(truth, ImpactOptions());
                                       });
        });
        Check(st, &progress);
        py::dict d;
        d["files"] = summary.files_written;
        py::list trials;
        for (const sim::TrialSummary& t : summary.trials) {
          py::dict x;
          x["file"] = t.file;
          x["kind"] = t.kind;
          x["frames"] = t.frames;
          x["rate_hz"] = t.rate_hz;
          x["columns"] = t.columns;
          trials.append(x);
        }
        d["trials"] = trials;
        d["impacts"] = summary.impacts;
        d["impacts_redrawn"] = summary.impacts_redrawn;
        d["impacts_scaled"] = summary.impacts_scaled;
        return d;
      },
      kSimulateDoc, py::arg("out_dir"), py::kw_only(), py::arg("seed") = d.seed,
      py::arg("sessions") = d.sessions, py::arg("duration_scale") = d.duration_scale,
      py::arg("mp_free_swing") = d.mp_free_swing, py::arg("acc_noise_mv") = py::none(),
      py::arg("gyro_noise_mv") = py::none(),
      py::arg("marker_noise_mm") = d.marker_noise_mm,
      py::arg("encoder_resolution_deg") = d.encoder_resolution_deg,
      py::arg("adc_bits") = d.adc_bits,
      py::arg("marker_outlier_fraction") = d.marker_outlier_fraction,
      py::arg("acc_spike_fraction") = d.acc_spike_fraction,
      py::arg("offset_drift_v") = d.offset_drift_v,
      py::arg("rest_tilt_deg") = d.rest_tilt_deg,
      py::arg("accelerometer_only_sessions") = d.accelerometer_only_sessions,
      py::arg("c3d") = d.c3d, py::arg("multipos") = d.multipos,
      py::arg("helmet_seed") = d.helmet_seed,
      py::arg("sensitivity_change") = d.sensitivity_change,
      py::arg("impact_trials") = d.impact_trials,
      py::arg("impact_helmet") = d.impact_helmet, py::arg("fault") = d.fault,
      py::arg("progress") = py::none());
}

}  // namespace shct::python
