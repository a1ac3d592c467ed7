// shct simulate --out=DIR [--seed=N] [options]: a complete synthetic campaign.

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/simulate_flags.h"
#include "impact/impact_results.h"
#include "io/output_path.h"
#include "sim/campaign.h"

namespace shct::apps {

namespace {

// "2" or "2,3" → {2, 3}; an empty list is none.
Status ParseSessionNumbers(const std::string& flag,
                           const std::string& text,
                           std::vector<int>* out) {
  out->clear();
  if (text.empty()) return Status::Ok();
  std::stringstream list(text);
  for (std::string item; std::getline(list, item, ',');) {
    size_t used = 0;
    int n = 0;
    try {
      n = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || n < 1)
      return Status::Error("--" + flag + ": \"" + item +
                           "\" is not a session number (expected e.g. 2 or 2,3; 1 = the "
                           "first session)");
    out->push_back(n);
  }
  if (!text.empty() && text.back() == ',')
    return Status::Error("--" + flag + ": empty item at the end of \"" + text + "\"");
  return Status::Ok();
}

// "acc_5:1" → {acc_5, 0.01}; empty is none.
Status ParseSensitivityChange(const std::string& flag,
                              const std::string& text,
                              sim::CampaignOptions::SensitivityChange* out) {
  *out = {};
  if (text.empty()) return Status::Ok();
  const size_t colon = text.find(':');
  double percent = 0.0;
  size_t used = 0;
  if (colon != std::string::npos && colon > 0) {
    try {
      percent = std::stod(text.substr(colon + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
  }
  if (colon == std::string::npos || colon == 0 || used == 0 ||
      used != text.size() - colon - 1 || !std::isfinite(percent))
    return Status::Error("--" + flag + ": \"" + text +
                         "\" is not CHANNEL:PERCENT (expected e.g. acc_5:1 for +1 %)");
  out->channel = text.substr(0, colon);
  out->fraction = percent / 100.0;
  return Status::Ok();
}

}  // namespace

nlohmann::ordered_json ImpactTruthMetrics(const KinematicsSeries& truth) {
  return ImpactMetricsJson(truth, ImpactOptions());
}

StatusOr<sim::CampaignOptions> CampaignOptionsFromFlags() {
  sim::CampaignOptions o =
      FLAGS_impact_helmet ? sim::CampaignOptions::ImpactHelmet() : sim::CampaignOptions();
  o.seed = FLAGS_seed;
  o.sessions = FLAGS_sessions;
  o.duration_scale = FLAGS_duration_scale;
  o.mp_free_swing = FLAGS_mp_free_swing;
  o.offset_drift_v = FLAGS_offset_drift_v;
  o.truth.rest_tilt_deg = FLAGS_rest_tilt_deg;
  // The impact helmet keeps its own noise unless the flags are given.
  if (!FLAGS_impact_helmet ||
      !gflags::GetCommandLineFlagInfoOrDie("acc_noise_mv").is_default)
    o.noise.acc_noise_v = FLAGS_acc_noise_mv * 1e-3;
  if (!FLAGS_impact_helmet ||
      !gflags::GetCommandLineFlagInfoOrDie("gyro_noise_mv").is_default)
    o.noise.gyro_noise_v = FLAGS_gyro_noise_mv * 1e-3;
  o.impact_trials = FLAGS_impact_trials;
  o.noise.marker_noise_mm = FLAGS_marker_noise_mm;
  o.noise.encoder_resolution_deg = FLAGS_encoder_resolution_deg;
  o.noise.adc_bits = FLAGS_adc_bits;
  o.noise.marker_outlier_fraction = FLAGS_marker_outlier_fraction;
  o.noise.acc_spike_fraction = FLAGS_acc_spike_fraction;
  SHCT_RETURN_IF_ERROR(ParseSessionNumbers("accelerometer_only_sessions",
                                           FLAGS_accelerometer_only_sessions,
                                           &o.accelerometer_only_sessions));
  if (FLAGS_c3d) o.so_format = sim::SoTrialFormat::kC3d;
  o.multipos_trial = FLAGS_multipos;
  o.truth.seed = FLAGS_helmet_seed;
  SHCT_RETURN_IF_ERROR(ParseSensitivityChange(
      "sensitivity_change", FLAGS_sensitivity_change, &o.sensitivity_change));
  StatusOr<std::vector<sim::ChannelFault>> faults = sim::ParseFaults(FLAGS_fault);
  if (!faults.ok()) return Status::Error("--fault: " + faults.status().message());
  o.faults = *faults;
  return o;
}

int RunSimulate() {
  const char* kName = "simulate";
  if (FLAGS_out.empty()) return Fail(kName, "--out=DIR is required");
  // A folder (created if missing): checked before anything is simulated.
  if (const Status s = CheckOutputFolder("out", FLAGS_out); !s.ok())
    return Fail(kName, s.message());
  StatusOr<sim::CampaignOptions> from_flags = CampaignOptionsFromFlags();
  if (!from_flags.ok()) return Fail(kName, from_flags.status().message());
  const sim::CampaignOptions& options = *from_flags;
  const Status check = options.Check();
  if (!check.ok()) return Fail(kName, check.message());
  sim::CampaignSummary summary;
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  const Status s = sim::SimulateCampaign(options, FLAGS_out, &summary, progress.get(),
                                         ImpactTruthMetrics);
  progress.reset();
  if (!s.ok()) return Fail(kName, s.message());
  if (!FLAGS_quiet) {
    std::printf("simulated campaign (seed %llu, %d session(s)) in %s\n",
                static_cast<unsigned long long>(options.seed), options.sessions,
                FLAGS_out.c_str());
    size_t impacts_listed = 0;
    for (const sim::TrialSummary& t : summary.trials) {
      // Impact trials: the first three, then one line for the rest (there may be
      // thousands).
      if (t.kind == "impact" && ++impacts_listed > 3) continue;
      std::printf("  %-12s %-40s %8zu frames  %6.0f Hz  %3zu columns\n", t.kind.c_str(),
                  t.file.c_str(), t.frames, t.rate_hz, t.columns);
    }
    if (impacts_listed > 3)
      std::printf("  %-12s … %zu more impact trials (impact_4.csv … impact_%zu.csv)\n",
                  "impact", impacts_listed - 3, impacts_listed);
    if (summary.impacts > 0)
      std::printf(
          "%d impact trial(s): %d redrawn to fit the ADC range, %d scaled down to "
          "fit (impacts_truth.json)\n",
          summary.impacts, summary.impacts_redrawn, summary.impacts_scaled);
    std::printf("%zu files written\n", summary.files_written.size());
  }
  return 0;
}

}  // namespace shct::apps
