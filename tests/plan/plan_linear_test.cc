// The prediction of the LINEAR commands (plan/plan_prediction.h "The LINEAR commands")
// against its witness: the same plan simulated WITH noise (sim/, the nominal helmet and
// exact descriptions with their σ stated, so the noise is the only thing drawn) and run
// through calibrate-so, -mp (positions from that SO), -dp and -gyro with their default
// options, which estimate the noise from their own residuals.
//
// Per command and class the MEDIAN over the channels of the reported std (the budget's
// total) must equal the predicted median within 5 %, and so must the median of the
// "statistical" component alone (the part the noise makes, the one the prediction
// states instead of estimating; the other components come from the stated σ in both).
// Why 5 % is a real test: the commands' σ̂ is estimated from ≥ 10³ residuals per channel
// (relative error 1/√(2N) ≲ 2 %), and the median over 20 channels reduces it further; a
// prediction ×1.2 is outside the band (checked explicitly below). SO's positions are
// compared on their total only: their statistical and marker_model parts come from
// the marker noise, which the prediction does not state (it predicts 0 for them);
// element_location (the helmet file's tolerance) dominates them, then tip_length.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/uncertainty_budget.h"
#include "plan/plan_prediction.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "rig/mp_calibration.h"
#include "so/so_calibration.h"
#include "tests/plan/plan_test_budget.h"
#include "tests/support/rig_campaign.h"

namespace shct::plan {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<std::string> Channels(const Calibration& c, ParameterClass k) {
  std::vector<std::string> names;
  const bool gyro = k == ParameterClass::kGyroSensitivity ||
                    k == ParameterClass::kGyroAxis || k == ParameterClass::kGyroOffset;
  if (gyro)
    for (const GyroscopeCalibration& g : c.gyroscopes) names.push_back(g.channel);
  else
    for (const AccelerometerCalibration& a : c.accelerometers) names.push_back(a.channel);
  return names;
}

// Median over the channels of the total (statistical: the component) σ of class k.
double MedianSigma(const Calibration& c, ParameterClass k, bool statistical) {
  std::vector<double> v;
  for (const std::string& ch : Channels(c, k)) {
    const double x =
        statistical ? testing_budget::StatisticalSigma(c, ch, k) : ClassSigma(c, ch, k);
    if (std::isfinite(x)) v.push_back(x);
  }
  return Median(v);
}

// rms over the channels of predicted / reported − 1 (printed: the per-channel spread
// the median's 5 % is taken over).
double RmsRatio(const Calibration& p, const Calibration& r, ParameterClass k, bool st) {
  double s = 0.0;
  int n = 0;
  for (const std::string& ch : Channels(p, k)) {
    const double a =
        st ? testing_budget::StatisticalSigma(p, ch, k) : ClassSigma(p, ch, k);
    const double b =
        st ? testing_budget::StatisticalSigma(r, ch, k) : ClassSigma(r, ch, k);
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    s += (a / b - 1) * (a / b - 1);
    ++n;
  }
  return n ? std::sqrt(s / n) : NAN;
}

bool Within(double predicted, double reported, double tolerance) {
  return std::abs(predicted / reported - 1.0) <= tolerance;
}

TEST(PlanLinear, PredictedSigmaEqualsTheCommandsOnANoisyRecording) {
  Plan plan = DefaultPlan();
  plan.campaign.seed = 7;
  plan.campaign.duration_scale = 0.25;
  PredictOptions o;
  o.linear = true;
  StatusOr<PlanPrediction> p = PredictPlan(plan, o);
  ASSERT_TRUE(p.ok()) << p.status().message();
  ASSERT_EQ(p->linear.size(), 4u);

  // The witness.
  StatusOr<testing_util::SimulatedSession> s =
      testing_util::SimulateSession(LinearCampaign(plan.campaign, true), "plan_linear");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Warnings w;
  StatusOr<SoResult> so = CalibrateSo(s->session, SoOptions(), &w);
  ASSERT_TRUE(so.ok()) << so.status().message();
  StatusOr<MpResult> mp = CalibrateMp(s->session, so->calibration, MpOptions(), &w);
  ASSERT_TRUE(mp.ok()) << mp.status().message();
  StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), &w);
  ASSERT_TRUE(dp.ok()) << dp.status().message();
  StatusOr<GyroResult> gyro = CalibrateGyro(s->session, GyroOptions(), &w);
  ASSERT_TRUE(gyro.ok()) << gyro.status().message();
  const Calibration* reported[4] = {&so->calibration, &mp->calibration, &dp->calibration,
                                    &gyro->calibration};

  int compared = 0;
  for (int c = 0; c < 4; ++c) {
    const LinearPrediction& l = p->linear[c];
    ASSERT_TRUE(l.error.empty()) << l.command << ": " << l.error;
    ASSERT_FALSE(l.classes.empty()) << l.command;
    for (const ClassSummary& cs : l.classes) {
      const ParameterClass k = cs.parameter_class;
      // MP copies SO's positions: left out of its summary (compared under SO).
      EXPECT_FALSE(c == 1 && k == ParameterClass::kAccPosition);
      const double pred = MedianSigma(l.calibration, k, false);
      const double rep = MedianSigma(*reported[c], k, false);
      std::printf("%-15s %-22s predicted %.4g reported %.4g (%+.1f %%)",
                  l.command.c_str(), ParameterClassName(k), pred, rep,
                  100 * (pred / rep - 1));
      EXPECT_TRUE(Within(pred, rep, 0.05)) << l.command << " " << ParameterClassName(k);
      EXPECT_FALSE(Within(1.2 * pred, rep, 0.05));
      const bool so_position = c == 0 && k == ParameterClass::kAccPosition;
      if (!so_position) {
        const double ps = MedianSigma(l.calibration, k, true);
        const double rs = MedianSigma(*reported[c], k, true);
        std::printf("; statistical %.4g vs %.4g (%+.1f %%, per channel rms %.1f %%)", ps,
                    rs, 100 * (ps / rs - 1),
                    100 * RmsRatio(l.calibration, *reported[c], k, true));
        EXPECT_TRUE(Within(ps, rs, 0.05))
            << l.command << " " << ParameterClassName(k) << " statistical";
        EXPECT_FALSE(Within(1.2 * ps, rs, 0.05));
      }
      std::printf("\n");
      ++compared;
    }
  }
  // so: S, axis, offset, position; mp: S, axis, offset; dp: the four; gyro: three.
  EXPECT_EQ(compared, 14);
  // Against the plan itself: the helmet file states each element within
  // element_offset_mm (1-σ per axis) of the point the wand touches, so the predicted
  // SO position σ holds at least that (calibrate-so's element_location component);
  // the rest of its budget (tip length, marker model) is well under it here.
  const double tolerance = plan.campaign.truth.element_offset_mm;
  ASSERT_GT(tolerance, 0.0);
  const double so_position =
      MedianSigma(p->linear[0].calibration, ParameterClass::kAccPosition, false);
  EXPECT_GE(so_position, tolerance);
  EXPECT_LT(so_position, 1.2 * tolerance);
}

// A command that refuses the plan's trials is answered with its own message, the other
// commands and refine's prediction still given: five DP attitudes, below
// DpOptions::min_attitudes (6).
TEST(PlanLinear, ACommandRefusingThePlanIsNamedNotFatal) {
  Plan plan = DefaultPlan();
  plan.campaign.duration_scale = 0.1;
  plan.campaign.truth.dp_static_attitudes.resize(5);
  PredictOptions o;
  o.linear = true;
  StatusOr<PlanPrediction> p = PredictPlan(plan, o);
  ASSERT_TRUE(p.ok()) << p.status().message();
  ASSERT_EQ(p->linear.size(), 4u);
  EXPECT_EQ(p->linear[2].command, "calibrate-dp");
  EXPECT_NE(p->linear[2].error.find("distinct attitude"), std::string::npos)
      << p->linear[2].error;
  EXPECT_TRUE(p->linear[3].error.empty()) << p->linear[3].error;  // gyro: dp_dynamic
  EXPECT_NE(FormatPrediction(*p).find("calibrate-dp: not predicted"), std::string::npos);
  EXPECT_TRUE(PredictionJson(*p)["linear"]["calibrate-dp"].contains("error"));
}

}  // namespace
}  // namespace shct::plan
