// The options of `shct refine` as given, translated once; see refine/refine_settings.h.
#include "refine/refine_settings.h"

#include <algorithm>
#include <thread>

namespace shct {

StatusOr<RefineOptions> RefineOptionsFrom(const RefineSettings& s) {
  RefineOptions o;
  if (!ParseRobustLoss(s.loss, &o.loss))
    return Status::Error("--loss=" + s.loss + ": expected huber, cauchy or none");
  o.loss_scale_sigma = s.loss_scale_sigma;
  o.bin_frames = s.bin_frames;
  o.rig.encoder_zeros = s.refine_encoder_zeros;
  o.rig.mount_rotation = s.refine_mount_rotation;
  o.rig.mount_origin = s.refine_mount_origin;
  o.rig.dp_slider = s.refine_dp_slider;
  o.rig.max_passes = s.rig_max_passes;
  o.rest_check.max_noise_ratio = s.rest_max_noise_ratio;
  o.rest_check.attitude.offset_tolerance_mm_s2 = s.rest_offset_tolerance_mm_s2;
  o.rest_check.attitude.false_alarm = s.rest_attitude_false_alarm;
  if (s.threads < 0)
    return Status::Error("--threads=" + std::to_string(s.threads) +
                         ": expected 0 (one per core) or more");
  o.num_threads =
      s.threads > 0 ? s.threads
                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  SHCT_RETURN_IF_ERROR(o.Check());
  return o;
}

}  // namespace shct
