#pragma once
// The prediction of a campaign plan (issue 22, `shct plan`): the σ every parameter will
// have when the plan is recorded and refined, before anything is recorded.
//
// What is predicted: the σ `refine` (refine/refine.h) reports as its STATISTICAL part
// (provenance uncertainty_budget "statistical"; the gyros' rig part, the rig
// descriptions' stated σ, is not in it), i.e. the inverse of refine's Gauss–Newton
// normal matrix JᵀWJ, with
//   J  refine's own Jacobians (refine/refine_costs.h, built by BuildRefineProblem), at
//      the NOMINAL helmet (the plan's sites, axes and sensitivities; no manufacturing
//      spread) and along the plan's noise-free motions, with refine's own frame
//      selection (DP holds by its rest detection, edge trims, the SO frame pipeline)
//      and binning (AutoBinFrames);
//   W  the plan's stated noise: per sample σ² = noise² + q²/12 (q the ADC step), per
//      bin of m frames σ²/m (white noise, refine's κ = 1).
// No noise is drawn and nothing is fitted: the noise-free trials are simulated
// (sim/campaign.h, the plan's trajectories evaluated; into a temporary folder, removed
// after) only to give refine's collection the same frames it will see. The covariance
// is refine's (refine/refine_covariance.h, per channel), so the σ here are defined
// exactly as refine's: std.sensitivity, std.axis_deg (rms angle), std.position_mm,
// std.offset (the last session's).
//
// UNOBSERVABLE combinations, per channel, in refine's tangent coordinates S, n_t1,
// n_t2, r_x, r_y, r_z, O.<session>, each named as a combination ("0.71·r_x +
// 0.70·r_y", rig/rig_regression.h DirectionText):
//  (1) collinear columns: the column-scaled information D JᵀWJ D (D = diag(JᵀWJ)^-½)
//      is eigen-decomposed; every eigenvector whose eigenvalue is below
//      PredictOptions::null_tolerance × the largest is reported (with that ratio);
//  (2) else, columns too small (a parameter the motions hardly move, which column
//      scaling hides: e.g. a gyro's S when no trial turns about its axis): the
//      information in the parameters' own scales — S its nominal value, the axis
//      kAxisScaleRad, positions kPositionScaleMm, offsets kOffsetScaleV — every
//      eigenvector along which σ exceeds PredictOptions::max_scaled_sigma of those
//      scales (with that σ).
// refine holds a channel when its column-scaled rcond is below 1e-10 (then no std:
// the prediction has none either, never NaN); above, refine reports a std, however
// large, and so does the prediction, the combination being named besides.
//
// The LINEAR commands (PredictOptions::linear): the σ calibrate-so, -mp (positions from
// that SO), -dp and -gyro report on session 1 of the plan, each command run as it is
// (sim → files → command, default options) on LinearCampaign(plan, no noise): the
// nominal helmet, the plan's motions noise-free (encoders still quantised as the rig
// files state), every description exact but its σ stated (sim CampaignOptions::
// exact_descriptions). Their statistical component comes from the stated noise
// instead of the residuals (≈ 0 here): SoOptions::least_squares.stated_sigma, Mp/Dp/
// GyroOptions::stated_noise_v = the per-sample σ above (noise and ADC step); every
// other component of their budget (rig_geometry, encoder_zero, encoder_resolution,
// gravity, time_base, so_positions, element_location, tip_length) is the command's own,
// from the stated σ, which do not need noise. Not predicted (0 here): SO's position
// "statistical" and "marker_model" parts, which come from the marker noise (on the
// default plan the helmet file's element_location tolerance, 2 mm per axis, dominates
// the SO positions, then tip_length; tests/plan/plan_linear_test.cc). calibrate-mp's
// positions are SO's (copied): its class summary leaves them out.
//
// The kinematics σ: the ML estimator's per-axis 1-σ (kinematics/kinematics_ml.h
// KinematicsEstimator::SigmaParts) at the plan's reference frame, from the nominal
// calibration with the predicted covariance (calibration part) and the stated noise
// (noise part), the offsets from the plan's rest trial.
//
// Example usage:
//   StatusOr<Plan> plan = ReadPlanYaml("plan.yaml");
//   StatusOr<PlanPrediction> p = PredictPlan(*plan, PredictOptions());
//   std::cout << FormatPrediction(*p);
//   WriteFileAtomically("prediction.json", PredictionJson(*p).dump(2));

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/status.h"
#include "plan/plan_file.h"
#include "sim/options.h"

namespace shct::plan {

constexpr const char* kPredictionFormat = "shct-plan-prediction/1";

// The parameters' own scales of the unobservability test (2) (header).
constexpr double kAxisScaleRad = 1.0;  // an axis known to 0.1 rad (5.7°) is not known
constexpr double kPositionScaleMm = 100.0;  // the helmet's size
constexpr double kOffsetScaleV = 1.0;       // a fifth of the 0–5 V range

struct PredictOptions {
  // Eigenvalue ratio (of the column-scaled information) below which a direction is
  // unobservable: 1e-6, i.e. 1e-3 in σ against the best-determined combination of the
  // channel (refine's threshold for NAMING weak directions, refine_covariance.cc; it
  // HOLDS a channel only below 1e-10, min_reciprocal_condition, so a direction between
  // the two is named here while refine still reports a (huge) std for it).
  double null_tolerance = 1e-6;
  // The test (2): σ along a combination, in units of the parameters' scales, above
  // which it is unobservable (0.1: S to 10 %, an axis to 5.7°, a position to 10 mm).
  double max_scaled_sigma = 0.1;
  int num_threads = 2;
  // Where the noise-free trials are written while predicting (removed after); empty:
  // /dev/shm when writable, else the system's temporary folder.
  std::string scratch_dir;
  // Also predict the linear commands (header; ~3 s on the default plan, refine's
  // prediction < 1 s); false (default): refine's prediction alone (the optimiser's
  // candidates). `shct plan` sets it (--linear, default true).
  bool linear = false;
};

// The plan's campaign at the nominal helmet with every description exact (header,
// "The LINEAR commands"), session 1's trials as planned; with_noise false: noise-free
// (no voltage, ADC or marker noise, no gaps; the encoders quantised as stated), true:
// the plan's noise kept, the only thing drawn (the validation's noisy twin).
sim::CampaignOptions LinearCampaign(const sim::CampaignOptions& planned, bool with_noise);

// The classes of parameters the prediction (and its validation) is summarised by.
enum class ParameterClass {
  kAccSensitivity,   // σ(S)/S of the accelerometers, relative
  kAccAxis,          // std.axis_deg of the accelerometers, deg
  kAccPosition,      // std.position_mm, every coordinate, mm
  kAccOffset,        // std.offset, V
  kGyroSensitivity,  // σ(S)/S of the gyros, relative
  kGyroAxis,         // deg
  kGyroOffset,       // V
};
constexpr int kParameterClasses = 7;
const char* ParameterClassName(ParameterClass c);  // "acc_sensitivity_rel", ...
// The class by name; false when unknown.
bool ParseParameterClass(const std::string& name, ParameterClass* c);

// A channel's predicted σ of one class (position: the largest coordinate), NaN when
// the class does not apply or the channel is unobservable.
double ClassSigma(const Calibration& c, const std::string& channel, ParameterClass k);

struct UnobservableDirection {
  std::string channel;
  double eigenvalue_ratio = 0.0;  // of the column-scaled information (1), or of the
                                  //   scaled one (2)
  std::string combination;        // "1.00·r_x" ...
  double scaled_sigma = 0.0;      // (2): σ along it in the scales' units; NaN for (1)
};

struct ClassSummary {
  ParameterClass parameter_class;
  double worst = 0.0;   // the largest σ over the channels (NaN: none)
  double median = 0.0;  // over the channels
  std::string worst_channel;
};

// The summary of every class with a finite σ on some channel of `c` (worst, median).
std::vector<ClassSummary> SummariseClasses(const Calibration& c);

// One linear command's prediction (header): its calibration as it reports it (std =
// budget total; provenance "uncertainty_budget" the components), or its error.
struct LinearPrediction {
  std::string
      command;        // "calibrate-so", "calibrate-mp", "calibrate-dp", "calibrate-gyro"
  std::string error;  // non-empty: the command refused the plan's trials (this message)
  Calibration calibration;
  std::vector<ClassSummary> classes;  // the classes the command reports
  // Per class (same order): per budget component, its median over the channels (the
  // class's unit: relative for S, the largest coordinate for positions).
  std::vector<std::vector<std::pair<std::string, double>>> component_medians;
};

struct PlanPrediction {
  std::string plan_path;
  // The nominal calibration with the predicted std and covariance (refine's
  // statistical one); an unobservable channel has no std.
  Calibration calibration;
  std::vector<UnobservableDirection> unobservable;
  std::vector<std::string> held;  // refine's messages for the channels it holds
  std::vector<ClassSummary> classes;
  // Kinematics at the reference frame: (ω̇ rad/s², a₀ − g mm/s², ω rad/s), per axis.
  bool kinematics_ok = false;
  std::string kinematics_error;
  Eigen::Matrix<double, 9, 1> kinematics_sigma, kinematics_noise, kinematics_calibration;
  // Per trial kind: the residual entries (bins) and the frames they hold.
  std::vector<std::pair<std::string, size_t>> bins_per_kind, frames_per_kind;
  double recording_s_per_session = 0.0;        // session 1's (the plan's `trials`)
  std::vector<double> recording_s_by_session;  // every session's (session_trials)
  // Σ over the channels of log det of the information in the parameters' own scales
  // (the unobservability test (2) of the header): the D-optimal criterion, larger is
  // better (+2 = the product of the σ of one channel's eigen-combinations divided by e).
  double log_det_information = 0.0;
  double sigma_acc_v = 0.0, sigma_gyro_v = 0.0;  // per sample, as used for W
  std::vector<LinearPrediction> linear;  // PredictOptions::linear: so, mp, dp, gyro
  double linear_seconds = 0.0;
  double seconds = 0.0;  // wall time of the prediction
  double simulate_seconds = 0.0, collect_seconds = 0.0, covariance_seconds = 0.0;
};

// Errors: the plan's campaign options (Check), the scratch folder, refine's collection
// of the noise-free trials (e.g. a trial too short to keep a frame). A linear command
// refusing the plan's trials is not an error: its LinearPrediction::error says why.
StatusOr<PlanPrediction> PredictPlan(const Plan& plan, const PredictOptions& options);

// {"format": "shct-plan-prediction/1", "plan", "recording_s_per_session",
//  "noise_sigma_v", "channels": {acc_1: {sensitivity, sensitivity_rel, axis_deg,
//  offset, position_mm}}, "classes": {...: {worst, median, worst_channel}},
//  "unobservable": [...], "kinematics": {...}, "linear": {calibrate-so: {classes,
//  channels, uncertainty_budget} | {error}, ...} (only with PredictOptions::linear),
//  "timing_s"} (docs/data-contract.md §15).
nlohmann::ordered_json PredictionJson(const PlanPrediction& p);
// The table of stdout: per channel σ, the classes, unobservable, kinematics, and the
// linear commands' classes with their largest budget components (when predicted).
std::string FormatPrediction(const PlanPrediction& p);

}  // namespace shct::plan
