#pragma once
// The geometry of `shct calibrate-so` (so/so_calibration.h, steps 1–3), per trial:
// the helmet markers in {H} from the reference cross (step 1), the helmet pose per
// frame by the rigid fit of the marker model, the wand tip in {H} (step 2), the sites'
// accelerations in {0} (step 3), and the robust mean of a cloud of points. Frames, units
// and rules are those of so/so_calibration.h; what is read, refused and reported is
// so/so_calibration.cc's. Internal to calibrate-so.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/trial.h"
#include "models/filters.h"
#include "models/geometry.h"

namespace shct::so {

// The markers SO needs besides the helmet's (SPEC §4): the reference cross that
// defines {H} and the wand's two markers.
inline constexpr const char* kCrossO = "CROSS_O";
inline constexpr const char* kCrossX = "CROSS_X";
inline constexpr const char* kCrossY = "CROSS_Y";
inline constexpr const char* kWand1 = "WAND_1";
inline constexpr const char* kWand2 = "WAND_2";

// Why frames were not used, per trial (provenance "frames").
struct FrameCounts {
  size_t frames = 0;
  size_t used = 0;
  size_t no_fit = 0;     // < 3 visible markers, or collinear
  size_t fit_rms = 0;    // fit rms > max_fit_rms_mm
  size_t point_gap = 0;  // the measured point (cross/wand marker) is a gap
  size_t outliers = 0;   // point far from the median
  size_t edges = 0;      // filter edge frames (so_motion)
  size_t inertial = 0;   // |p̈| too large (so_motion)
};

// Points farther than max_dev (mm) from the coordinate-wise median are dropped (and
// added to *dropped).
std::vector<Eigen::Vector3d> DropFarFromMedian(const std::vector<Eigen::Vector3d>& p,
                                               double max_dev,
                                               size_t* dropped);

Eigen::Vector3d Mean(const std::vector<Eigen::Vector3d>& p);

// Step 1 on one so_reference trial: per helmet marker `names[k]`, its samples in {H}
// (frames with the three cross markers visible, the marker visible, samples farther
// than max_point_deviation_mm from their median dropped). Counts frames, used (cross
// visible), point_gap (cross not) and outliers (marker samples, not frames).
std::vector<std::vector<Eigen::Vector3d>> MarkersInHelmet(
    const Trial& trial,
    const std::vector<std::string>& names,
    double max_point_deviation_mm,
    FrameCounts* counts);

// world_from_helmet per frame from the helmet markers `names` fitted to `model` (3 ×
// markers, {H}, mm); nullopt where dropped: no rigid fit (counted no_fit) or fit rms
// above max_rms_mm (counted fit_rms).
std::vector<std::optional<RigidTransform>> FitPoses(const Trial& trial,
                                                    const std::vector<std::string>& names,
                                                    const Eigen::Matrix3Xd& model,
                                                    double max_rms_mm,
                                                    FrameCounts* counts);

// Step 2 on one so_wand trial: the wand tip (tip_mm beyond WAND_2) in {H} per frame
// with a helmet pose, samples farther than max_point_deviation_mm from their median
// dropped. Counts frames, the pose drops (FitPoses), point_gap (wand marker gap),
// outliers, and used (the samples returned).
std::vector<Eigen::Vector3d> WandTipsInHelmet(const Trial& trial,
                                              const std::vector<std::string>& names,
                                              const Eigen::Matrix3Xd& model,
                                              double tip_mm,
                                              double max_fit_rms_mm,
                                              double max_point_deviation_mm,
                                              FrameCounts* counts);

// Step 3: p̈ in {0} (mm/s²) of every site [site][frame], from its trajectory
// p = R₀ₕ r + o₀ₕ (r = sites_mm[site], {H}) over the frames with a pose, bridged
// linearly over the others (valid[f] = poses[f] has a value), differentiated twice
// (models/filters.h SecondDerivative at rate_hz).
std::vector<std::vector<Eigen::Vector3d>> SiteAccelerations(
    const std::vector<std::optional<RigidTransform>>& poses,
    const std::vector<bool>& valid,
    const std::vector<Eigen::Vector3d>& sites_mm,
    double rate_hz,
    const LowPassOptions& differentiation);

}  // namespace shct::so
