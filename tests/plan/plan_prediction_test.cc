// The prediction of a plan (plan/plan_prediction.h) against its witness: the plan
// simulated WITH noise (sim/, the independent truth) and refined. The prediction must
// equal the statistical σ refine reports (within 5 % per channel and class) and the
// spread of refine's errors against the simulator's truth (χ² band of
// tests/support/consistency.h).
#include "plan/plan_prediction.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/uncertainty_budget.h"
#include "io/trial_reader.h"
#include "kinematics/kinematics_ml.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "sim/campaign.h"
#include "tests/plan/plan_test_budget.h"
#include "tests/support/consistency.h"
#include "tests/support/rig_campaign.h"

namespace shct::plan {
namespace {

using testing_util::ZStatistics;

// A short default campaign (duration_scale 0.25, floored by the simulator) with a long
// rest: refine measures each channel's σ on the rest trial, and a 20 s rest keeps that
// estimate within ±0.7 % (1/√(2N), N = 20000 frames: the robust std's efficiency puts
// it nearer ±1 %), well inside the 5 % asked of the prediction; with the 1 s rest of
// the scaled default the estimate alone is ±2–3 % per channel, and the worst of 23
// channels exceeds 5 % often.
Plan ShortPlan(uint64_t seed) {
  Plan p = DefaultPlan();
  p.campaign.seed = seed;
  p.campaign.duration_scale = 0.25;
  p.campaign.truth.rest_s = 80.0;  // 20 s once scaled
  return p;
}

TEST(PlanPrediction, EqualsRefinesStatisticalSigmaAndTheErrorSpread) {
  ZStatistics z;
  for (uint64_t seed : {1u, 2u}) {
    const Plan plan = ShortPlan(seed);
    StatusOr<PlanPrediction> p = PredictPlan(plan, PredictOptions());
    ASSERT_TRUE(p.ok()) << p.status().message();
    EXPECT_TRUE(p->unobservable.empty());
    // The witness: the same plan recorded with noise (the default helmet's spread,
    // the rig descriptions exact so that refine's errors are its statistical part).
    StatusOr<testing_util::SimulatedSession> s = testing_util::SimulateSession(
        testing_util::ExactRigs(plan.campaign), "plan_" + std::to_string(seed));
    ASSERT_TRUE(s.ok()) << s.status().message();
    Warnings w;
    StatusOr<RefineResult> r = Refine({s->session}, std::nullopt, RefineOptions(), &w);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const Calibration& c = r->calibration;
    for (int k = 0; k < kParameterClasses; ++k) {
      const ParameterClass pc = static_cast<ParameterClass>(k);
      double worst = 0.0;
      std::string at;
      const bool gyro = pc == ParameterClass::kGyroSensitivity ||
                        pc == ParameterClass::kGyroAxis ||
                        pc == ParameterClass::kGyroOffset;
      std::vector<std::string> names;
      if (gyro)
        for (const GyroscopeCalibration& g : c.gyroscopes) names.push_back(g.channel);
      else
        for (const AccelerometerCalibration& a : c.accelerometers)
          names.push_back(a.channel);
      for (const std::string& ch : names) {
        const double pred = ClassSigma(p->calibration, ch, pc);
        const double got = testing_budget::StatisticalSigma(c, ch, pc);
        ASSERT_TRUE(std::isfinite(pred) && std::isfinite(got)) << ch;
        if (std::abs(pred / got - 1.0) > std::abs(worst)) {
          worst = pred / got - 1.0;
          at = ch;
        }
      }
      EXPECT_LT(std::abs(worst), 0.05)
          << "seed " << seed << " " << ParameterClassName(pc) << ": " << at;
    }
    // The errors against the simulator's truth in units of the PREDICTED σ.
    for (const AccelerometerCalibration& a : c.accelerometers) {
      const AccelerometerCalibration* t = s->truth.FindAccelerometer(a.channel);
      const AccelerometerCalibration* q = p->calibration.FindAccelerometer(a.channel);
      z.Add(a.sensitivity - t->sensitivity, q->std->sensitivity);
      z.Add(a.offset - t->offset, q->std->offset);
      for (int i = 0; i < 3; ++i)
        z.Add(a.position_mm[i] - t->position_mm[i], (*q->std->position_mm)[i]);
    }
    for (const GyroscopeCalibration& g : c.gyroscopes) {
      const GyroscopeCalibration* t = s->truth.FindGyroscope(g.channel);
      const GyroscopeCalibration* q = p->calibration.FindGyroscope(g.channel);
      z.Add(g.sensitivity - t->sensitivity, q->std->sensitivity);
      z.Add(g.offset - t->offset, q->std->offset);
    }
  }
  EXPECT_TRUE(z.InBand(1e-3)) << z.Text();
  EXPECT_TRUE(z.BandFailsWhenScaled(1e-3)) << z.Text();
}

// A plan whose DP never turns its second axis: every turn of the helmet (the MP about
// x and, remounted, y of {H}; the DP's first joint about x) leaves ω in the x–y plane
// of {H}, so the z gyro's S and the x and y gyros' tilts towards z are not observable
// (hand-derived: V = S nᵀω + O with ω_z = 0 moves neither with S of n = z nor with the
// z component of n = x, y). The prediction names them in the scales' test (2) of
// plan_prediction.h, and writes no NaN (refine still reports a std for them: above its
// rcond 1e-10, the channel is not held).
TEST(PlanPrediction, UnobservableCombinationIsNamed) {
  Plan plan = ShortPlan(1);
  plan.campaign.truth.rest_s = 4.0;
  plan.campaign.truth.dp_dynamic.second.components.clear();
  StatusOr<PlanPrediction> p = PredictPlan(plan, PredictOptions());
  ASSERT_TRUE(p.ok()) << p.status().message();
  std::map<std::string, std::string> named;
  for (const UnobservableDirection& u : p->unobservable) named[u.channel] = u.combination;
  EXPECT_EQ(named["gyro_3"], "1.00·S");
  EXPECT_EQ(named["gyro_1"], "1.00·n_z");
  EXPECT_EQ(named["gyro_2"], "1.00·n_z");
  const std::string json = PredictionJson(*p).dump();
  EXPECT_EQ(json.find("null"), std::string::npos);  // nlohmann writes NaN as null
  EXPECT_NE(FormatPrediction(*p).find("UNOBSERVABLE gyro_3: 1.00·S"), std::string::npos);
  // The default plan leaves nothing unobservable.
  Plan d = ShortPlan(1);
  d.campaign.truth.rest_s = 4.0;
  StatusOr<PlanPrediction> pd = PredictPlan(d, PredictOptions());
  ASSERT_TRUE(pd.ok());
  EXPECT_TRUE(pd->unobservable.empty())
      << pd->unobservable[0].channel << ": " << pd->unobservable[0].combination;
}

// Sessions that record different trials (session_trials). A two-session plan whose
// session 2 never turns the DP's second axis (and swings the MP twice as long):
//  (1) the prediction equals refine's statistical σ on the campaign simulated with
//      noise (rigs exact), every channel within 5 % as for one session (above);
//  (2) hand-derived: only the DP's second axis turns the helmet about its z (the MP
//      swings about x and y of {H}, the DP's first joint about x: the test
//      UnobservableCombinationIsNamed), so the z gyro's S, shared by the sessions, is
//      informed by session 1's dp_dynamic alone: its σ is √2 that of the same plan
//      with both sessions recording the default trials (to the per-session offsets'
//      small correlation with S: 2 %).
TEST(PlanPrediction, SessionsWithDifferentTrials) {
  Plan plan = ShortPlan(3);
  plan.campaign.sessions = 2;
  sim::TruthOptions second = plan.campaign.truth;
  second.dp_dynamic.second.components.clear();
  second.mp_s *= 2.0;
  plan.campaign.session_trials = {std::nullopt, second};
  ASSERT_TRUE(plan.campaign.Check().ok()) << plan.campaign.Check().message();
  StatusOr<PlanPrediction> p = PredictPlan(plan, PredictOptions());
  ASSERT_TRUE(p.ok()) << p.status().message();
  ASSERT_EQ(p->recording_s_by_session.size(), 2u);
  EXPECT_GT(p->recording_s_by_session[1], p->recording_s_by_session[0]);
  // (1)
  StatusOr<testing_util::SimulatedSession> s1 = testing_util::SimulateSession(
      testing_util::ExactRigs(plan.campaign), "plan_sessions");
  ASSERT_TRUE(s1.ok()) << s1.status().message();
  StatusOr<SessionManifest> m2 = ReadSessionYaml(s1->dir + "/session_2/session.yaml");
  ASSERT_TRUE(m2.ok()) << m2.status().message();
  Warnings w;
  StatusOr<RefineResult> r =
      Refine({s1->session, *m2}, std::nullopt, RefineOptions(), &w);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (int k = 0; k < kParameterClasses; ++k) {
    const ParameterClass pc = static_cast<ParameterClass>(k);
    const bool gyro = pc == ParameterClass::kGyroSensitivity ||
                      pc == ParameterClass::kGyroAxis ||
                      pc == ParameterClass::kGyroOffset;
    std::vector<std::string> names;
    if (gyro)
      for (const GyroscopeCalibration& g : r->calibration.gyroscopes)
        names.push_back(g.channel);
    else
      for (const AccelerometerCalibration& a : r->calibration.accelerometers)
        names.push_back(a.channel);
    for (const std::string& ch : names) {
      const double pred = ClassSigma(p->calibration, ch, pc);
      const double got = testing_budget::StatisticalSigma(r->calibration, ch, pc);
      EXPECT_NEAR(pred / got, 1.0, 0.05) << ParameterClassName(pc) << " " << ch;
    }
  }
  // (2)
  Plan same = plan;
  same.campaign.session_trials.clear();
  StatusOr<PlanPrediction> q = PredictPlan(same, PredictOptions());
  ASSERT_TRUE(q.ok());
  const double ratio =
      ClassSigma(p->calibration, "gyro_3", ParameterClass::kGyroSensitivity) /
      ClassSigma(q->calibration, "gyro_3", ParameterClass::kGyroSensitivity);
  EXPECT_NEAR(ratio, std::sqrt(2.0), 0.02 * std::sqrt(2.0));
}

// The kinematics σ at the reference frame: its calibration part is the calibration's
// covariance carried through (every σ of a plan twice as long is 1/√2 of the plan's, to
// the floors' and the fades' few %), its noise part the stated noise (the same in
// both).
TEST(PlanPrediction, KinematicsSigmaScalesWithTheCalibration) {
  Plan a = ShortPlan(1);
  a.campaign.truth.rest_s = 4.0;
  a.reference.omega_rad_s = Eigen::Vector3d(0, 0, 10);
  a.reference.omegadot_rad_s2 = Eigen::Vector3d(500, 0, 0);
  Plan b = a;
  b.campaign.sessions = 2;  // the shared parameters: twice the information
  StatusOr<PlanPrediction> pa = PredictPlan(a, PredictOptions());
  StatusOr<PlanPrediction> pb = PredictPlan(b, PredictOptions());
  ASSERT_TRUE(pa.ok() && pb.ok());
  ASSERT_TRUE(pa->kinematics_ok) << pa->kinematics_error;
  for (int k = 0; k < 9; ++k) {
    EXPECT_GT(pa->kinematics_calibration[k], 0.0);
    EXPECT_NEAR(pb->kinematics_noise[k] / pa->kinematics_noise[k], 1.0, 1e-9);
  }
  // S, n, r shared by the two sessions: their σ fall by √2 (the offsets, per session,
  // do not).
  const double s1 = ClassSigma(pa->calibration, "acc_1", ParameterClass::kAccSensitivity);
  const double s2 = ClassSigma(pb->calibration, "acc_1", ParameterClass::kAccSensitivity);
  EXPECT_NEAR(s2 / s1, 1.0 / std::sqrt(2.0), 0.01);
}

// The predicted per-frame σ of the kinematics (ω̇, a₀ − g, ω) at the reference frame
// against independent truth: the plan's campaign simulated with noise on several seeds
// (the rigs exact, so that refine's errors are its statistical part, which is what the
// prediction carries), refined, and the ML kinematics of the middle frame of each
// seed's dp_verify trial (offsets from that seed's noisy rest trial) compared with the
// simulator's true kinematics of the frame; the plan's reference_motion is that true
// frame (the DP's motion is deterministic: the same in every seed). One prediction
// serves every seed (the seeds change the SO tumble's draw, a fraction of a % of the
// σ; the noise and the helmet's spread are not in it). Two checks, each a χ² band
// both sides that must fail at σ ×3 or ÷3:
//  (1) the total σ, on the recorded (noisy) frame: at this frame the sensor noise is
//      nearly all of it;
//  (2) the calibration part alone (what does not average out over frames): the same
//      frame's voltages simulated without noise (the seed's helmet, the same rest
//      trial), so that the error is the calibration's and the rest offsets' only.
TEST(PlanPrediction, KinematicsSigmaEqualsTheErrorSpreadAgainstTruth) {
  Plan plan = ShortPlan(1);
  StatusOr<sim::Campaign> truth_campaign =
      sim::Campaign::Create(testing_util::ExactRigs(plan.campaign));
  ASSERT_TRUE(truth_campaign.ok());
  const sim::SimulatedTrial verify = truth_campaign->Simulate(
      truth_campaign->FindTrial(0, "dp_verify.csv"), sim::NoiseOptions::NoiseFree());
  const size_t k = verify.truth_kinematics.size() / 2;
  const KinematicsSample truth = verify.truth_kinematics[k];
  ASSERT_GT(truth.w.norm(), 0.5);  // a frame that turns: the calibration part matters
  plan.reference.omega_rad_s = truth.w;
  plan.reference.omegadot_rad_s2 = truth.wdot;
  plan.reference.a0_minus_g_mm_s2 = truth.a;
  StatusOr<PlanPrediction> p = PredictPlan(plan, PredictOptions());
  ASSERT_TRUE(p.ok()) << p.status().message();
  ASSERT_TRUE(p->kinematics_ok) << p->kinematics_error;
  ZStatistics total, calibration;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const sim::CampaignOptions options =
        testing_util::ExactRigs(ShortPlan(seed).campaign);
    StatusOr<testing_util::SimulatedSession> s =
        testing_util::SimulateSession(options, "plan_kin_" + std::to_string(seed));
    ASSERT_TRUE(s.ok()) << s.status().message();
    Warnings w;
    StatusOr<RefineResult> r = Refine({s->session}, std::nullopt, RefineOptions(), &w);
    ASSERT_TRUE(r.ok()) << r.status().message();
    StatusOr<Trial> rest = ReadTrial(s->dir + "/rest.csv", TrialReadOptions(), &w);
    StatusOr<Trial> trial = ReadTrial(s->dir + "/dp_verify.csv", TrialReadOptions(), &w);
    ASSERT_TRUE(rest.ok() && trial.ok());
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
    ASSERT_TRUE(campaign.ok());
    const Trial clean = campaign
                            ->Simulate(campaign->FindTrial(0, "dp_verify.csv"),
                                       sim::NoiseOptions::NoiseFree())
                            .trial;
    KinematicsEstimatorOptions o;
    o.method = KinematicsMethod::kMl;
    StatusOr<KinematicsEstimator> est =
        KinematicsEstimator::Create(r->calibration, *rest, Eigen::Vector3d(0, 0, -1), o);
    ASSERT_TRUE(est.ok()) << est.status().message();
    ASSERT_NEAR(trial->Column("t")[k], truth.t, 1e-9);
    const auto frame = [&](const Trial& t, ZStatistics* z, const auto& sigma) {
      std::vector<double> acc, gyro;
      for (const AccelerometerCalibration& a : r->calibration.accelerometers)
        acc.push_back(t.Column(a.channel)[k]);
      for (const GyroscopeCalibration& g : r->calibration.gyroscopes)
        gyro.push_back(t.Column(g.channel)[k]);
      KinematicsWorkspace ws;
      const KinematicsSample e = est->Apply(truth.t, acc.data(), gyro.data(), &ws);
      for (int i = 0; i < 3; ++i) {
        z->Add(e.wdot[i] - truth.wdot[i], sigma[i]);
        z->Add(e.a[i] - truth.a[i], sigma[3 + i]);
        z->Add(e.w[i] - truth.w[i], sigma[6 + i]);
      }
    };
    frame(*trial, &total, p->kinematics_sigma);
    frame(clean, &calibration, p->kinematics_calibration);
  }
  EXPECT_TRUE(total.InBand(1e-3)) << total.Text();
  EXPECT_TRUE(total.BandFailsWhenScaled(1e-3)) << total.Text();
  EXPECT_TRUE(calibration.InBand(1e-3)) << calibration.Text();
  EXPECT_TRUE(calibration.BandFailsWhenScaled(1e-3)) << calibration.Text();
  std::printf("kinematics at the dp_verify frame: total %s; calibration part %s\n",
              total.Text().c_str(), calibration.Text().c_str());
}

}  // namespace
}  // namespace shct::plan
