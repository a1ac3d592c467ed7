// `shct plan --optimize` (plan/plan_optimize.h): the optimised plan keeps the recording
// time, is no worse by its criterion than the input, reads back as a plan, and its
// prediction is the one `shct plan` gives for it.
#include "plan/plan_optimize.h"

#include <gtest/gtest.h>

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
  for (const ClassSummary& s : again->classes)
    if (s.parameter_class == ParameterClass::kAccSensitivity)
      EXPECT_NEAR(s.worst / worst, 1.0, 1e-6);
  EXPECT_NE(FormatOptimizeGain(*r).find("acc_sensitivity_rel"), std::string::npos);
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
