// shct simulate --out=DIR [--seed=N] [options]: a complete synthetic campaign.

#include <cstdio>
#include <iostream>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/simulate_flags.h"
#include "sim/campaign.h"

namespace shct::apps {

sim::CampaignOptions CampaignOptionsFromFlags() {
  sim::CampaignOptions o;
  o.seed = FLAGS_seed;
  o.sessions = FLAGS_sessions;
  o.duration_scale = FLAGS_duration_scale;
  o.mp_free_swing = FLAGS_mp_free_swing;
  o.offset_drift_v = FLAGS_offset_drift_v;
  o.noise.acc_noise_v = FLAGS_acc_noise_mv * 1e-3;
  o.noise.gyro_noise_v = FLAGS_gyro_noise_mv * 1e-3;
  o.noise.marker_noise_mm = FLAGS_marker_noise_mm;
  o.noise.encoder_resolution_deg = FLAGS_encoder_resolution_deg;
  o.noise.adc_bits = FLAGS_adc_bits;
  o.noise.marker_outlier_fraction = FLAGS_marker_outlier_fraction;
  o.noise.acc_spike_fraction = FLAGS_acc_spike_fraction;
  if (FLAGS_c3d) o.so_format = sim::SoTrialFormat::kC3d;
  return o;
}

int RunSimulate() {
  const char* kName = "simulate";
  if (FLAGS_out.empty()) return Fail(kName, "--out=DIR is required");
  const sim::CampaignOptions options = CampaignOptionsFromFlags();
  const Status check = options.Check();
  if (!check.ok()) return Fail(kName, check.message());
  sim::CampaignSummary summary;
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  const Status s = sim::SimulateCampaign(options, FLAGS_out, &summary, progress.get());
  progress.reset();
  if (!s.ok()) return Fail(kName, s.message());
  if (!FLAGS_quiet) {
    std::printf("simulated campaign (seed %llu, %d session(s)) in %s\n",
                static_cast<unsigned long long>(options.seed), options.sessions,
                FLAGS_out.c_str());
    for (const sim::TrialSummary& t : summary.trials) {
      std::printf("  %-12s %-40s %8zu frames  %6.0f Hz  %3zu columns\n", t.kind.c_str(),
                  t.file.c_str(), t.frames, t.rate_hz, t.columns);
    }
    std::printf("%zu files written\n", summary.files_written.size());
  }
  return 0;
}

}  // namespace shct::apps
