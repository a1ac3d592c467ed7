// `shct plan --optimize` (plan/plan_optimize.h): the optimised plan keeps the recording
// time, is no worse by its criterion than the input, reads back as a plan, and its
// prediction is the one `shct plan` gives for it.
#include "plan/plan_optimize.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/campaign.h"

namespace shct::plan {
namespace {

TEST(PlanOptimize, BetterOrEqualWithinTheBudgetAndReadsBack) {
  Plan plan = DefaultPlan();
  plan.campaign.duration_scale = 0.25;
  OptimizeOptions o;
  o.criterion = OptimizeCriterion::kWorstClass;
  o.worst_class = ParameterClass::kAccSensitivity;
  o.max_evaluations = 6;  // the amplitudes and one time move (a short test)
  StatusOr<OptimizeResult> r = OptimizePlan(plan, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_LE(r->optimised_criterion, r->input_criterion);
  EXPECT_LE(SessionRecordingSeconds(r->plan), SessionRecordingSeconds(plan) + 1e-6);
  // The criterion is the prediction's worst σ of the class.
  double worst = 0.0;
  for (const ClassSummary& s : r->optimised.classes)
    if (s.parameter_class == ParameterClass::kAccSensitivity) worst = s.worst;
  EXPECT_DOUBLE_EQ(r->optimised_criterion, worst);
  // The plan written reads back, and predicts the same.
  StatusOr<Plan> back = ParsePlanYaml(PlanYamlText(r->plan), "optimised.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  StatusOr<PlanPrediction> again = PredictPlan(*back, PredictOptions());
  ASSERT_TRUE(again.ok());
  for (const ClassSummary& s : again->classes) {
    if (s.parameter_class == ParameterClass::kAccSensitivity) {
      EXPECT_NEAR(s.worst / worst, 1.0, 1e-6);
    }
  }
  EXPECT_NE(FormatOptimizeGain(*r).find("acc_sensitivity_rel"), std::string::npos);
}

// A plan whose two MP mountings are the same (both upright: both swings about x of
// {H}) leaves the y gyro's sensitivity weak: gyro_2 (nominal axis y) sees no rate in
// either MP trial (V = S nᵀω + O, nᵀω = 0 for ω ∥ x), only the DP dynamic trial informs
// it. --optimize over the mountings alone (9 candidates for mp_y in the first round)
// must remount mp_y so that the class improves. Independent checks:
//  (a) hand-derived: the MP information about S of a y gyro is ∝ (a·y)², a the swing
//      axis in {H}, largest for a = ±y: the chosen mounting's |a·y| is 1;
//  (b) the predicted gain against the information the remounted trial adds, from the
//      simulator's true ω of the new mp_y (noise-free): 1/σ²_opt − 1/σ²_weak of S/S₀ ≈
//      S₀² Σ_t (yᵀω_t)² / σ_v² (σ_v the per-sample noise). The S column alone: in a
//      swing about y, ω is ⟂ the two tilts of n = y and has zero mean, so to first order
//      the S information correlates with neither n nor O. Refine trims the
//      trial's edges (the faded ends, where ω is small) and bins; that moves Σ ω² by a
//      few % (measured: 2 %); 10 %.
TEST(PlanOptimize, MountingsRepairTheClassTheInputMountingsLeaveWeak) {
  Plan weak = DefaultPlan();
  weak.campaign.duration_scale = 0.25;
  weak.campaign.truth.mp_y_mount = sim::MpMount{};  // upright, as mp_x
  OptimizeOptions o;
  o.criterion = OptimizeCriterion::kWorstClass;
  o.worst_class = ParameterClass::kGyroSensitivity;
  o.amplitudes = o.times = o.attitudes = false;
  o.max_evaluations = 9;  // the first round: mp_y's candidates
  StatusOr<OptimizeResult> r = OptimizePlan(weak, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->steps.size(), 1u);
  EXPECT_NE(r->steps[0].find("mp_y mounting"), std::string::npos) << r->steps[0];
  // The weak class is gyro_2's, and it improves.
  const ClassSummary* in = nullptr;
  for (const ClassSummary& s : r->input.classes)
    if (s.parameter_class == ParameterClass::kGyroSensitivity) in = &s;
  ASSERT_NE(in, nullptr);
  EXPECT_EQ(in->worst_channel, "gyro_2");
  EXPECT_LT(r->optimised_criterion, 0.7 * r->input_criterion);
  // (a)
  const sim::MpMount m = r->plan.campaign.truth.mp_y_mount;
  const Eigen::Vector3d a =
      sim::MpMountRotation(m).transpose() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(std::abs(a.y()), 1.0, 1e-9) << r->steps[0];
  EXPECT_EQ(r->plan.campaign.truth.mp_x_mount, sim::MpMount{});
  EXPECT_NEAR(SessionRecordingSeconds(r->plan), SessionRecordingSeconds(weak), 1e-9);
  // (b)
  StatusOr<sim::Campaign> c = sim::Campaign::Create(r->plan.campaign);
  ASSERT_TRUE(c.ok());
  const sim::SimulatedTrial mp_y =
      c->Simulate(c->FindTrial(0, "mp_y.csv"), sim::NoiseOptions::NoiseFree());
  double sum = 0.0;
  for (const KinematicsSample& k : mp_y.truth_kinematics) sum += k.w.y() * k.w.y();
  const double s0 = r->plan.campaign.truth.gyro_sensitivity;
  const double added = s0 * s0 * sum / (r->input.sigma_gyro_v * r->input.sigma_gyro_v);
  const double sigma_weak = ClassSigma(r->input.calibration, "gyro_2", o.worst_class);
  const double sigma_opt = ClassSigma(r->optimised.calibration, "gyro_2", o.worst_class);
  const double predicted_added =
      1.0 / (sigma_opt * sigma_opt) - 1.0 / (sigma_weak * sigma_weak);
  EXPECT_NEAR(predicted_added / added, 1.0, 0.10)
      << "predicted " << predicted_added << ", hand-derived " << added;

  // A rig that cannot tilt the helmet (mp_mount_max_tilt_deg 0): the tilted candidates
  // are refused unevaluated (CheckPlanMotions), the three upright ones not mounted yet
  // are evaluated, and the choice is the upright swing about y (yaw 90).
  weak.range.mp_mount_max_tilt_deg = 0.0;
  o.max_evaluations = 3;
  StatusOr<OptimizeResult> upright = OptimizePlan(weak, o);
  ASSERT_TRUE(upright.ok()) << upright.status().message();
  EXPECT_EQ(upright->evaluations, 1 + 3);  // the input's prediction and 3 candidates
  EXPECT_EQ(upright->plan.campaign.truth.mp_y_mount, (sim::MpMount{90, 0, 0}));
  EXPECT_NEAR(upright->optimised_criterion / r->optimised_criterion, 1.0, 0.05);
}

// A plan whose session 2 records its own trials: a mounting candidate is the shared
// rig's, so it is given to every session's trials (else the campaign is refused and
// no candidate would be evaluated), and the sessions' own trials are kept.
TEST(PlanOptimize, MountingsOfSessionsWithTheirOwnTrials) {
  Plan plan = DefaultPlan();
  plan.campaign.duration_scale = 0.25;
  plan.campaign.sessions = 2;
  plan.campaign.truth.mp_y_mount = sim::MpMount{};  // weak, as above
  sim::TruthOptions second = plan.campaign.truth;
  second.mp_s *= 2.0;
  plan.campaign.session_trials = {std::nullopt, second};
  OptimizeOptions o;
  o.criterion = OptimizeCriterion::kWorstClass;
  o.worst_class = ParameterClass::kGyroSensitivity;
  o.amplitudes = o.times = o.attitudes = false;
  o.max_evaluations = 2;  // [90, 0, 0] (about y) and [45, 0, 0]
  StatusOr<OptimizeResult> r = OptimizePlan(plan, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->evaluations, 1 + 2);
  ASSERT_EQ(r->steps.size(), 1u);
  const sim::CampaignOptions& c = r->plan.campaign;
  EXPECT_EQ(c.truth.mp_y_mount, (sim::MpMount{90, 0, 0}));
  ASSERT_EQ(c.session_trials.size(), 2u);
  ASSERT_TRUE(c.session_trials[1].has_value());
  EXPECT_EQ(c.session_trials[1]->mp_y_mount, c.truth.mp_y_mount);
  EXPECT_DOUBLE_EQ(c.session_trials[1]->mp_s, second.mp_s);
  EXPECT_TRUE(c.Check().ok());
}

TEST(PlanOptimize, CriterionParsing) {
  OptimizeCriterion c;
  ParameterClass k;
  EXPECT_TRUE(ParseOptimizeCriterion("d", &c, &k).ok());
  EXPECT_EQ(c, OptimizeCriterion::kDOptimal);
  EXPECT_TRUE(ParseOptimizeCriterion("worst:gyro_axis_deg", &c, &k).ok());
  EXPECT_EQ(k, ParameterClass::kGyroAxis);
  const Status bad = ParseOptimizeCriterion("worst:acc_sens", &c, &k);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("acc_sensitivity_rel"), std::string::npos);
}

}  // namespace
}  // namespace shct::plan
