#pragma once
// Simulated campaigns for the rig calibration tests (MP, DP, gyro): a campaign written
// to a fresh temp folder, its manifest read back, and the truth to compare against.

#include <Eigen/Core>
#include <string>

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
