// shct simulate --out=DIR [--seed=N] [options]: a complete synthetic campaign.

#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/simulate_flags.h"
#include "impact/impact_results.h"
#include "io/output_path.h"
#include "sim/campaign.h"
#include "sim/simulate_settings.h"

namespace shct::apps {

nlohmann::ordered_json ImpactTruthMetrics(const KinematicsSeries& truth) {
  return ImpactMetricsJson(truth, ImpactOptions());
}

StatusOr<sim::CampaignOptions> CampaignOptionsFromFlags() {
  sim::SimulateSettings s;
  s.seed = FLAGS_seed;
  s.sessions = FLAGS_sessions;
  s.duration_scale = FLAGS_duration_scale;
  s.mp_free_swing = FLAGS_mp_free_swing;
  // The impact helmet keeps its own noise unless the flags are given.
  if (!FLAGS_impact_helmet ||
      !gflags::GetCommandLineFlagInfoOrDie("acc_noise_mv").is_default)
    s.acc_noise_mv = FLAGS_acc_noise_mv;
  if (!FLAGS_impact_helmet ||
      !gflags::GetCommandLineFlagInfoOrDie("gyro_noise_mv").is_default)
    s.gyro_noise_mv = FLAGS_gyro_noise_mv;
  s.marker_noise_mm = FLAGS_marker_noise_mm;
  s.encoder_resolution_deg = FLAGS_encoder_resolution_deg;
  s.adc_bits = FLAGS_adc_bits;
  s.marker_outlier_fraction = FLAGS_marker_outlier_fraction;
  s.acc_spike_fraction = FLAGS_acc_spike_fraction;
  s.offset_drift_v = FLAGS_offset_drift_v;
  s.rest_tilt_deg = FLAGS_rest_tilt_deg;
  s.accelerometer_only_sessions = FLAGS_accelerometer_only_sessions;
  s.c3d = FLAGS_c3d;
  s.multipos = FLAGS_multipos;
  s.helmet_seed = FLAGS_helmet_seed;
  s.sensitivity_change = FLAGS_sensitivity_change;
  s.impact_trials = FLAGS_impact_trials;
  s.impact_helmet = FLAGS_impact_helmet;
  s.fault = FLAGS_fault;
  return sim::CampaignOptionsFrom(s);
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
