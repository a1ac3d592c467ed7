#pragma once
// Provenance of a calibration output (SPEC §5.4 "provenance"): method, trials and
// frames used, residual RMS per channel, warnings, tool version. One shape for every
// procedure so that users' scripts can read it the same way.
//
//   "provenance": {
//     "method": "SO (wand positions + quasi-static gravity)",
//     "tool_version": "0.1.0",
//     "session": "2026-12-01",
//     "trials": [{"kind": "so_motion", "file": "so_motion.csv", "frames_used": 8000}],
//     "residual_rms_v": {"acc_1": 4.1e-4, ...},
//     "warnings": ["..."],
//     "channel_health": [{"channel": "acc_7", "state": "dead", "trial": "dp_static.csv",
//                         "detail": "constant 2.5013 V over 16000 frames"}],
//     "excluded_channels": ["acc_7"]     // when the session's helmet had channels left
//   }                                     //   out (health/channel_selection.h)
// channel_health (health/channel_health.h) lists every broken channel found, [] if none;
// "trial" is absent for a finding on the fit (implausible sensitivity or residual).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/session.h"

namespace shct {

class Provenance {
 public:
  Provenance(std::string method, const SessionManifest* session);
  void AddTrial(const TrialEntry& entry, size_t frames_used);
  void AddResidualRms(const std::string& channel, double rms_v);
  void AddWarning(const std::string& warning);
  // A broken channel found (health/channel_health.h); `trial` may be empty.
  void AddChannelHealth(const std::string& channel,
                        const std::string& state,
                        const std::string& trial,
                        const std::string& detail);
  // Extra, procedure-specific entries (extend, never break).
  nlohmann::ordered_json& extra() { return extra_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  nlohmann::ordered_json ToJson() const;

 private:
  std::string method_;
  std::string session_;
  nlohmann::ordered_json trials_ = nlohmann::ordered_json::array();
  nlohmann::ordered_json residuals_ = nlohmann::ordered_json::object();
  std::vector<std::string> warnings_;
  nlohmann::ordered_json channel_health_ = nlohmann::ordered_json::array();
  std::vector<std::string> excluded_channels_;  // the session helmet's
  nlohmann::ordered_json extra_ = nlohmann::ordered_json::object();
};

}  // namespace shct
