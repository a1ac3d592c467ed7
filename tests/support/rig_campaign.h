#pragma once
// Simulated campaigns for the rig calibration tests (MP, DP, gyro): a campaign written
// to a fresh temp folder, its manifest read back, and the truth to compare against.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/session.h"
#include "core/status.h"
#include "sim/options.h"

namespace shct::testing_util {

struct SimulatedSession {
  std::string dir;
  SessionManifest session;
  Calibration truth;  // sim::TrueCalibration: S, n, O (session 1), element positions
  // Removes `dir` when the last copy of this session goes.
  std::shared_ptr<const std::string> cleanup;
};

// Simulates `options` into <temp>/shct_rig_<name>_<pid> and reads the session manifest
// back.
StatusOr<SimulatedSession> SimulateSession(const sim::CampaignOptions& options,
                                           const std::string& name);

// A short campaign with the default truth and noise: every duration × scale (floored
// by the simulator, sim/campaign.h).
sim::CampaignOptions ShortCampaign(double duration_scale, uint64_t seed = 1);

// `options` with the rig descriptions exact (issue 18: no rig, g₀ or clock error
// drawn, none stated): for the accuracy checks derived from the sensor noise alone.
sim::CampaignOptions ExactRigs(sim::CampaignOptions options);

// Errors of an estimate against the truth, rms over channels.
struct ChannelErrors {
  double sensitivity_rel_rms = 0.0;  // |S − S_true| / S_true
  double axis_deg_rms = 0.0;         // angle(n, n_true)
  double offset_v_rms = 0.0;
  double position_mm_rms = 0.0;  // |r − r_true| (3-D), accelerometers only
  // Largest |error| / reported std over channels and parameters (sensitivity, offset,
  // position coordinates), to check that the std is honest.
  double max_normalised_error = 0.0;
  // The reported (predicted) std, rms over channels, in the units above.
  double sensitivity_std_rel_rms = 0.0;
  double axis_std_deg_rms = 0.0;
  double position_std_mm_rms = 0.0;  // 3-D
};
ChannelErrors AccelerometerErrors(const Calibration& estimate, const Calibration& truth);
ChannelErrors GyroscopeErrors(const Calibration& estimate, const Calibration& truth);

// The session without its trials of `kind` whose file is `file`.
SessionManifest WithoutTrial(const SessionManifest& session, const std::string& file);

}  // namespace shct::testing_util

namespace shct::testing_util {

// Errors divided by the reported std, one value per channel, to check the std from
// both sides (a std 10× too large passes `max |error|/σ < 5`; these do not).
struct NormalisedErrors {
  std::vector<double> sensitivity;  // (S − S_true) / std.sensitivity
  std::vector<double> offset;       // (O − O_true) / std.offset
  std::vector<double> axis;         // angle(n, n_true) / std.axis_deg (2-D: E[z²] = 1)
  std::vector<double> position;  // rms over x, y, z of (r − r_true)_k / std.position_k
  // The reported std, one per channel: std.offset (V) and the 3-D |std.position| (mm).
  std::vector<double> offset_std_v, position_std_mm;
};
// Appends the channels of `estimate` that have a std (gyros: no position).
void AddNormalisedErrors(const Calibration& estimate,
                         const Calibration& truth,
                         NormalisedErrors* z);
double Rms(const std::vector<double>& v);

// The two-sided 99.9 % band of sqrt(χ²_n / n), the rms of n independent N(0, 1) values
// (Wilson–Hilferty: χ²_p ≈ n (1 − 2/(9n) + z_p √(2/(9n)))³, z_p = ±3.29; slightly wider
// than the exact band: by < 1 % for n ≥ 20, by 5 % on the low side at n = 9). For the
// axis (a weighted sum of two χ²₁ per channel) and the position (the mean of three
// correlated z² per channel) the variance per channel is at most that of one χ²₁, so the
// band for n = channels is conservative.
struct RmsBand {
  double lo = 0.0, hi = 0.0;
};
RmsBand ChiSquareRmsBand(size_t n);

}  // namespace shct::testing_util
