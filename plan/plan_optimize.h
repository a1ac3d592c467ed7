#pragma once
// `shct plan --optimize` (issue 22): a better plan at the same recording time, by
// local search over candidate changes of the plan, each judged by its full prediction
// (plan/plan_prediction.h; no surrogate, so the optimised plan's prediction is the
// one `shct plan` gives for the plan written).
//
// The candidates (each kept only when the rigs' range allows it and the session's
// recording time, SessionRecordingSeconds, stays within the budget):
//   - the DP's dynamic amplitudes: every component of both axes scaled by 0.7 … 1.5;
//   - the time of each trial kind that informs the parameters (rest, so_motion, mp,
//     dp_static holds, dp_dynamic): one lengthened by kTimeStepS (per session; the
//     holds by kTimeStepS over all attitudes), paid for by the one whose shortening
//     loses least (a pair of moves, evaluated together);
//   - the DP static attitudes: each of kCandidateAttitudes not yet held added in place
//     of the held attitude whose removal loses least (the count, hence the time, kept).
//   - the MP mountings (sim/options.h MpMount, the plan's trials.mp.mountings): each of
//     kCandidateMounts (plan_optimize.cc; yaw, pitch, roll in deg, the swing axis in
//     {H} in brackets) — [0,0,0] upright (x), [90,0,0] (y), [45,0,0] and [135,0,0]
//     (the horizontal diagonals), [0,90,0] on its side (z), [90,90,0] on its side (y),
//     [0,0,90] rolled on its side (x), [0,45,0] tilted (x+z), [90,45,0] tilted (y),
//     [0,0,180] upside down (x) — not already mounted, in place of the mounting of one
//     trial (mp_y in even rounds, mp_x in odd ones); the time is unchanged. Each is kept
//     only within RigRange::mp_mount_max_tilt_deg.
// The candidates change the plan's `trials` (session 1 and every session without its own
// trials); the sessions' own trials (Plan session_trials) are kept as written, and the
// budget is session 1's recording time.
// Greedy: each round evaluates the candidates of every kind in turn (amplitudes, times,
// mountings, attitudes) and keeps, per kind, the best that improves the criterion;
// rounds repeat until none improves or max_evaluations is spent.
// Not optimised: the SO wand poses (sites, cone, precession): refine does not use the
// wand trials (refine/refine.h "Kinematic input"), so they do not change the predicted
// σ (which is refine's). The criteria are refine's: every prediction here runs with
// PredictOptions::linear false (the linear commands' σ, calibrate-so's among them, are
// not optimised; `shct plan` without --optimize predicts them).
//
// The criterion (lower is better):
//   kDOptimal     −log_det_information (D-optimal);
//   kWorstClass   the worst channel's σ of a named class (ParameterClass);
//   kKinematics   Σ over the 9 outputs of (σ / the input plan's σ)² at the plan's
//                 reference frame (the kinematics σ at a point).
//
// Example usage:
//   OptimizeOptions o;
//   o.criterion = OptimizeCriterion::kWorstClass;
//   o.worst_class = ParameterClass::kAccSensitivity;
//   StatusOr<OptimizeResult> r = OptimizePlan(plan, o);
//   WritePlanYaml(r->plan, "optimised.yaml");

#include <string>
#include <vector>

#include "core/status.h"
#include "plan/plan_file.h"
#include "plan/plan_prediction.h"

namespace shct::plan {

enum class OptimizeCriterion { kDOptimal, kWorstClass, kKinematics };

// "d" (D-optimal), "worst:<class>" (e.g. worst:acc_sensitivity_rel), "kinematics";
// else an error naming the choices.
Status ParseOptimizeCriterion(const std::string& text,
                              OptimizeCriterion* criterion,
                              ParameterClass* worst_class);

constexpr double kTimeStepS = 4.0;

struct OptimizeOptions {
  OptimizeCriterion criterion = OptimizeCriterion::kDOptimal;
  ParameterClass worst_class = ParameterClass::kAccSensitivity;
  double budget_s = 0.0;     // per session, s; 0: the input plan's recording time
  int max_evaluations = 32;  // ~30 s of CPU for the default campaign
  // The candidate kinds searched (all by default; a test or a lab may restrict them).
  bool amplitudes = true;  // the DP's dynamic amplitudes
  bool times = true;       // the time moved between trial kinds
  bool mountings = true;   // the MP mountings
  bool attitudes = true;   // the DP static attitudes
  PredictOptions predict;
};

struct OptimizeResult {
  Plan plan;  // the optimised plan
  PlanPrediction input, optimised;
  double input_criterion = 0.0, optimised_criterion = 0.0;
  int evaluations = 0;
  double seconds = 0.0;
  std::vector<std::string> steps;  // one line per accepted change
};

// Errors: the input plan's own prediction failing; a budget below the input plan's
// floors.
StatusOr<OptimizeResult> OptimizePlan(const Plan& input, const OptimizeOptions& options);

// Per class: worst σ of the input, of the optimised plan, and the gain (input /
// optimised: > 1 is better), as a table; and as JSON.
std::string FormatOptimizeGain(const OptimizeResult& r);
nlohmann::ordered_json OptimizeJson(const OptimizeResult& r);

}  // namespace shct::plan
