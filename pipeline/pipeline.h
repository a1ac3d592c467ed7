#pragma once
// The standard linear pipeline of the seed (scripts I–VIII) on one session, as
// `shct demo` runs it and the pipeline benchmark times it:
//   SO → A_so.json;  MP (positions from SO) → A_mp.json;  DP → A_dp.json;
//   gyro → G.json;  save-cluster(A_dp, G) → helmet.json (+ helmet.mat);
//   kinematics(helmet, rest, dp_verify) → K_helmet.csv;
//   dp-reference(dp_verify) → K_reference.csv;  verify → rmse.json.
// Every output is written into `out_dir` through the same file-level functions the
// commands use, so the demo exercises exactly what users run.

#include <string>
#include <utility>
#include <vector>

#include "core/calibration.h"
#include "core/kinematics.h"
#include "core/progress.h"
#include "core/status.h"

namespace shct {

struct PipelineResult {
  Calibration so, mp, dp, gyro, helmet;
  VerificationResult rmse, reference_rms;
  std::string verification_table;
  Warnings warnings;
  std::vector<std::pair<std::string, double>> step_seconds;  // wall time per step
  std::vector<std::string> files_written;
};

// `progress` (may be null): "linear pipeline", steps done / 9, the running one named.
StatusOr<PipelineResult> RunLinearPipeline(const std::string& session_path,
                                           const std::string& out_dir,
                                           ProgressMeter* progress = nullptr);

}  // namespace shct
