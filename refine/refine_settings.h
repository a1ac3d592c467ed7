#pragma once
// The options of `shct refine` as a user gives them (apps/flags.cc --loss ... --threads,
// and shct.refine's keyword arguments: the same names, text forms and defaults), and
// their one translation into RefineOptions, checked. Both front ends fill a
// RefineSettings and call RefineOptionsFrom, so that a value the CLI refuses is refused
// by Python with the same one-line message.

#include <string>

#include "core/status.h"
#include "refine/refine_options.h"

namespace shct {

struct RefineSettings {
  std::string loss = "huber";     // --loss: huber, cauchy or none
  double loss_scale_sigma = 3.0;  // --loss_scale_sigma: the loss's scale, channel σ
  int bin_frames = RefineOptions().bin_frames;  // 0 = automatic per trial, 1 = none
  bool refine_encoder_zeros = false;            // each rig's encoder zeros, deg
  bool refine_mount_rotation = false;  // a small rotation of each rig's mount, deg
  bool refine_mount_origin = false;    // each rig's mount origin, mm
  bool refine_dp_slider = false;       // the DP slider, mm (not with mount_origin)
  int rig_max_passes = RigParameterOptions().max_passes;  // with a refine_* flag
  double rest_max_noise_ratio = RestCheckOptions().max_noise_ratio;
  double rest_offset_tolerance_mm_s2 = RestAttitudeOptions().offset_tolerance_mm_s2;
  double rest_attitude_false_alarm = RestAttitudeOptions().false_alarm;
  int threads = 0;  // Ceres' threads for the covariance; 0 = one per core
};

// The refinement's options from `s`, checked (RefineOptions::Check). Errors, one line
// each naming the flag: "--loss=<x>: expected huber, cauchy or none", "--threads=<n>:
// expected 0 (one per core) or more", and Check's. options.progress stays null.
StatusOr<RefineOptions> RefineOptionsFrom(const RefineSettings& s);

}  // namespace shct
