#include "refine/refine_options.h"

#include <cmath>

namespace shct {
namespace {

Status Bad(const std::string& what) { return Status::Error("refine options: " + what); }

}  // namespace

const char* RobustLossName(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
    case RobustLoss::kNone:
      return "none";
  }
  return "?";
}

bool ParseRobustLoss(const std::string& name, RobustLoss* loss) {
  for (RobustLoss l : {RobustLoss::kHuber, RobustLoss::kCauchy, RobustLoss::kNone}) {
    if (name == RobustLossName(l)) {
      *loss = l;
      return true;
    }
  }
  return false;
}

Status RefineOptions::Check() const {
  if (!(loss_scale_sigma > 0.0) || !std::isfinite(loss_scale_sigma))
    return Bad("loss_scale_sigma must be > 0 (units of σ)");
  if (!use_rest && !use_dp_static && !use_dp_dynamic && !use_mp && !use_so_motion)
    return Bad("no trial kind selected");
  if (lowpass.order < 0 || !(lowpass.cutoff_hz >= 0.0))
    return Bad("lowpass order and cutoff_hz must be >= 0");
  if (!(edge_trim_s >= 0.0)) return Bad("edge_trim_s must be >= 0 s");
  SHCT_RETURN_IF_ERROR(dp.Check());
  SHCT_RETURN_IF_ERROR(so.Check());
  SHCT_RETURN_IF_ERROR(rig.Check());
  SHCT_RETURN_IF_ERROR(health.Check());
  SHCT_RETURN_IF_ERROR(rest_check.Check());
  if (!(min_sigma_v > 0.0)) return Bad("min_sigma_v must be > 0 V");
  if (max_iterations < 1) return Bad("max_iterations must be >= 1");
  if (num_threads < 1) return Bad("num_threads must be >= 1");
  if (bin_frames < 0) return Bad("bin_frames must be >= 0 (0 = automatic)");
  if (!(function_tolerance > 0.0) || !(parameter_tolerance > 0.0))
    return Bad("function_tolerance and parameter_tolerance must be > 0");
  if (!(min_reciprocal_condition > 0.0 && min_reciprocal_condition < 1.0))
    return Bad("min_reciprocal_condition must be in (0, 1)");
  return Status::Ok();
}

}  // namespace shct
