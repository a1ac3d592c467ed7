#pragma once
// The geometry of `shct calibrate-so` (so/so_calibration.h, steps 1–3), per trial:
// the helmet markers in {H} from the reference cross (step 1), the helmet pose per
// frame by the rigid fit of the marker model, the wand tip in {H} (step 2), the SO-motion
// frame pipeline (step 3: poses, ö and R̈, edges, bumps; also refine's so_motion input,
// refine/refine_data.cc), and the robust mean of a cloud of points. Frames, units and
// rules are those of so/so_calibration.h; what is read, refused and reported is
// so/so_calibration.cc's.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"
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
  size_t edges = 0;      // filter edge frames (so_motion, MotionFrames)
  size_t inertial = 0;   // bumps: p̈ too large (so_motion, MotionFrames)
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
// outliers, and used (the samples returned). `directions_in_helmet` (may be null)
// receives, for each sample returned, the unit wand direction u_H = R₀ₕᵀ (W₂ − W₁)/
// |W₂ − W₁| in {H}: a tip length error δd moves that sample by δd·u_H.
std::vector<Eigen::Vector3d> WandTipsInHelmet(
    const Trial& trial,
    const std::vector<std::string>& names,
    const Eigen::Matrix3Xd& model,
    double tip_mm,
    double max_fit_rms_mm,
    double max_point_deviation_mm,
    FrameCounts* counts,
    std::vector<Eigen::Vector3d>* directions_in_helmet = nullptr);

// The covariance (mm², {H}) of a point p_mm of {H} located through the rigid fit of
// the marker model `model` (3 × markers, {H}), caused by the model's own errors
// (`model_std_mm`, 3 × markers, 1-σ per coordinate, independent), which are common to
// every frame fitted with that model and so do not average out (calibrate-so step 2,
// budget component "marker_model"). First order, by the linearised rigid fit: a model
// error δm_k makes the fit of observations y_k = T m_k return T' with T'⁻¹T ≈ the
// small motion (δθ, δt) of {H} that best moves m_k to m_k + δm_k,
//     min Σ_k |δθ × m_k + δt − δm_k|²,
// and the point mapped back into {H} moves by δp = δθ × p + δt. So δp = L δm with
//     L = [−[p]ₓ  I] (AᵀA)⁻¹ Aᵀ,   A = rows [−[m_k]ₓ  I] (3N × 6),
// and Cov(p) = L diag(σ²) Lᵀ. For isotropic, equal σ this is Fitzpatrick's target
// registration error, σ²/N I + σ² [p−c]ₓ (Σ_k [m_k−c]ₓᵀ [m_k−c]ₓ)⁻¹ [p−c]ₓᵀ (c the
// markers' centroid); the form above also takes each marker's own σ per coordinate.
Eigen::Matrix3d MarkerModelPointCovariance(const Eigen::Matrix3Xd& model,
                                           const Eigen::Matrix3Xd& model_std_mm,
                                           const Eigen::Vector3d& p_mm);

// The acceleration of the helmet's pose in one frame, in {0}: every point r of {H} (mm)
// moves as p = R₀ₕ r + o₀ₕ, so p̈ = R̈₀ₕ r + ö₀ₕ.
struct PoseAcceleration {
  Eigen::Vector3d origin_mm_s2 = Eigen::Vector3d::Zero();  // ö₀ₕ, mm/s²
  Eigen::Matrix3d rotation_s2 = Eigen::Matrix3d::Zero();   // R̈₀ₕ, s⁻²
  // p̈ in {0} (mm/s²) of the point r_mm of {H}.
  Eigen::Vector3d At(const Eigen::Vector3d& r_mm) const {
    return rotation_s2 * r_mm + origin_mm_s2;
  }
};

// Step 3: ö₀ₕ and R̈₀ₕ per frame from the twelve pose signals (o₀ₕ, and R₀ₕ row-major)
// over the frames with a pose, bridged linearly over the others (valid[f] = poses[f]
// has a value), differentiated twice (models/filters.h SecondDerivative at rate_hz).
// Bridging, filter and differences are all linear, so PoseAcceleration::At(r) is the
// very p̈ that differentiating the trajectory p = R₀ₕ r + o₀ₕ itself would give.
std::vector<PoseAcceleration> PoseAccelerations(
    const std::vector<std::optional<RigidTransform>>& poses,
    const std::vector<bool>& valid,
    double rate_hz,
    const LowPassOptions& differentiation);

// The rules of the SO-motion frame pipeline (MotionFrames), one set for calibrate-so
// and refine (SoOptions::MotionFrames() gives them; so/so_calibration.h step 3).
struct MotionFrameRules {
  double max_fit_rms_mm = 3.0;  // pose fit (FitPoses)
  LowPassOptions differentiation{/*order=*/4, /*cutoff_hz=*/2.0};
  // Bump: a frame in which some point within inertial_radius_mm of the origin of {H}
  // may accelerate by more than this, mm/s² (see MotionFrames).
  double max_inertial_acceleration_mm_s2 = 500.0;
  double inertial_radius_mm = 200.0;
  // Whether the caller's model uses p̈ itself (calibrate-so's inertial compensation;
  // always for refine, whose so_motion input is ö and R̈).
  bool inertial_compensation = true;
  size_t min_frames = 10;  // good poses, and frames kept, per trial
};

// One frame kept by MotionFrames.
struct MotionFrame {
  size_t frame = 0;                  // index in the trial
  RigidTransform world_from_helmet;  // R₀ₕ, o₀ₕ (FitPoses)
  PoseAcceleration acceleration;     // ö₀ₕ, R̈₀ₕ (PoseAccelerations)
};

// The SO-motion frame pipeline, the one calibrate-so (step 3) and refine (so_motion)
// both read a so_motion trial with:
//  1. poses: FitPoses of the helmet markers `names` to `model` (counted no_fit,
//     fit_rms); fewer than min_frames good poses is an error;
//  2. ö₀ₕ, R̈₀ₕ: PoseAccelerations, gaps bridged linearly (the filter check of
//     `differentiation` at the trial's rate is an error when it fails);
//  3. edges: where p̈ is read at all (inertial_compensation, or a finite bump
//     threshold), the first and last ceil(f_s/f_c) frames are dropped (counted edges).
//     The odd extension of the filter (models/filters.h) takes p̈ towards 0 there: it
//     would bias the compensated model AND hide a bump from the test below, so no use
//     of p̈ may read them; a caller that reads no p̈ (quasi-static model, no bump test)
//     keeps them;
//  4. bumps: a frame is dropped (counted inertial) when
//         |ö₀ₕ| + ‖R̈₀ₕ‖₂ · inertial_radius_mm > max_inertial_acceleration_mm_s2,
//     the exact bound of |p̈| = |R̈ r + ö| over every point |r| ≤ inertial_radius_mm
//     (‖·‖₂ the spectral norm: max |R̈ r| over |r| = 1): no element inside that ball,
//     wherever it is, feels more than the threshold. A rule of the ball, not of the
//     sites, because refine reads the trial before any position is known (positions
//     are its unknowns) and the same data must give the same frames to both.
// Frames kept (counted used) in order; fewer than min_frames is an error naming `file`
// with the counts (DroppedSummary).
StatusOr<std::vector<MotionFrame>> MotionFrames(const Trial& trial,
                                                const std::string& file,
                                                const std::vector<std::string>& names,
                                                const Eigen::Matrix3Xd& model,
                                                const MotionFrameRules& rules,
                                                FrameCounts* counts);

// "N of M frames not used (a without a rigid fit, b fit rms too large, ...)".
std::string DroppedSummary(const FrameCounts& counts);
// Whether a trial's drops are worth a warning: outliers, bad fits and bumps more than
// 5 % of its frames (marker gaps are normal, and the readers warn about long ones), or
// less than half of its frames used.
bool DropsWorthAWarning(const FrameCounts& counts);

}  // namespace shct::so
