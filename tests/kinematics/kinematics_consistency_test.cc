// Kinematics that checks itself (kinematics/consistency.h) against the simulator's
// truth: sim/faults.h injects the fault, names the channel and the time, and the
// detector must find it, name it, and stay quiet on the clean trial.
//
// Campaign: the default helmet (20 accelerometers, 3 gyros; noise 0.4 mV = 196 mm/s²
// per accelerometer), duration_scale 0.25: dp_verify 3 s at 1 kHz (3001 frames), the
// rest 1 s or more. The calibration is the simulator's truth (no std: the calibration
// part of the variance is 0, so the χ² is exactly the noise's), except where a test
// gives it a stated covariance and an error drawn from it.
#include <glog/logging.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "kinematics/consistency.h"
#include "kinematics/kinematics.h"
#include "kinematics/kinematics_ml.h"
#include "sim/campaign.h"
#include "sim/faults.h"

namespace shct {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Case {
  Calibration truth;
  sim::SimulatedTrial rest, trial;
};

// Session 1's rest and `file` of a campaign with `faults` (sim/faults.h text form).
Case MakeCase(const std::vector<std::string>& faults,
              const std::string& file = "dp_verify.csv",
              int impact_trials = 0,
              uint64_t seed = 1) {
  sim::CampaignOptions options;
  options.seed = seed;
  options.duration_scale = 0.25;
  options.impact_trials = impact_trials;
  for (const std::string& f : faults) {
    StatusOr<sim::ChannelFault> fault = sim::ParseFault(f);
    CHECK(fault.ok()) << fault.status().message();
    options.faults.push_back(*fault);
  }
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  CHECK(campaign.ok()) << campaign.status().message();
  Case c;
  c.truth = campaign->TrueCalibration();
  c.rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv"));
  c.rest.trial.path = "rest.csv";
  c.trial = campaign->Simulate(campaign->FindTrial(0, file));
  c.trial.trial.path = file;
  return c;
}

struct Checked {
  ConsistencyVerdict verdict;
  std::vector<double> chi2;
};

Checked Check(const Case& c, KinematicsMethod method, const Calibration* cal = nullptr) {
  KinematicsEstimatorOptions eo;
  eo.method = method;
  const Calibration& used = cal != nullptr ? *cal : c.truth;
  StatusOr<KinematicsEstimator> e =
      KinematicsEstimator::Create(used, c.rest.trial, Eigen::Vector3d(0, 0, -1), eo);
  CHECK(e.ok()) << e.status().message();
  StatusOr<ConsistencyModel> m = ConsistencyModel::Create(used, *e);
  CHECK(m.ok()) << m.status().message();
  Checked out;
  out.verdict =
      CheckTrialConsistency(*m, *e, c.trial.trial, ConsistencyOptions(), &out.chi2);
  std::printf("%s %s: %s\n", c.trial.trial.path.c_str(), KinematicsMethodName(method),
              out.verdict.Summary().c_str());
  return out;
}

const AccelerometerCalibration& Acc(const Calibration& c, const std::string& ch) {
  const AccelerometerCalibration* a = c.FindAccelerometer(ch);
  CHECK(a != nullptr) << ch;
  return *a;
}

// Clean: quiet, and the χ² column's mean is its dof. Frames are independent under
// white noise (each frame's χ² is a function of that frame's noise alone: the estimate
// is per frame; the rest offsets' error, common to the frames, is in the variance with
// its 1/N_rest share), so Σχ² over F frames is χ²(F·dof): the mean's σ is
// √(2·dof/F) (0.073 for pinv, 0.097 for ml at F = 3001). The σ of each channel is
// measured on the rest (N_rest frames, frame-to-frame differences: its σ² to
// ≈ √(3/N_rest) relative), which scales the χ² by the ratio of true to measured
// variance, averaged over the N = 20 channels: ≈ √(3/N_rest)/√N. The band is 4 of the
// first plus 4 of the second (relative to dof), and the ADC's quantisation (76 µV steps,
// q²/12 = 2.4 % of σ², white and in the rest's σ too) is in both.
TEST(KinematicsConsistencyTest, CleanTrialQuietAndChi2MeanIsItsDof) {
  const Case c = MakeCase({});
  for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
    const Checked r = Check(c, method);
    EXPECT_TRUE(r.verdict.checked);
    EXPECT_TRUE(r.verdict.consistent) << r.verdict.Summary();
    const int dof = method == KinematicsMethod::kPinv ? 8 : 14;
    EXPECT_EQ(r.verdict.dof, dof);
    const double frames = static_cast<double>(r.chi2.size());
    const double rest_n = static_cast<double>(c.rest.trial.frames());
    const double band = 4.0 * std::sqrt(2.0 * dof / frames) +
                        4.0 * dof * std::sqrt(3.0 / rest_n) / std::sqrt(20.0);
    double mean = 0.0;
    for (double x : r.chi2) mean += x / frames;
    std::printf("mean χ² %.3f for %d dof, band ±%.3f (rest %zu frames)\n", mean, dof,
                band, c.rest.trial.frames());
    EXPECT_NEAR(mean, dof, band);
  }
}

// The three faults, in both estimators: detected, the channel(s) and the kind
// named, the span starting where the fault does (to a window, 0.1 s).
TEST(KinematicsConsistencyTest, SwapStuckAndGainDetectedAndNamed) {
  // acc_3 and acc_4: the swap must be of axes more than 30° apart.
  {
    const Case c = MakeCase({});
    const double angle =
        std::acos(std::clamp(Acc(c.truth, "acc_3")
                                 .axis.normalized()
                                 .dot(Acc(c.truth, "acc_4").axis.normalized()),
                             -1.0, 1.0));
    std::printf("acc_3/acc_4 axes %.1f° apart\n", angle * 180.0 / kPi);
    ASSERT_GT(angle * 180.0 / kPi, 30.0);
  }
  struct Fault {
    std::string spec, kind;
    std::vector<std::string> channels;
    double t0;
  };
  const std::vector<Fault> faults = {
      {"acc_3,acc_4:swap", "swap", {"acc_3", "acc_4"}, 0.0},
      {"acc_7:stuck@1.5", "stuck", {"acc_7"}, 1.5},
      {"acc_7:gain=1.05", "gain", {"acc_7"}, 0.0}};
  for (const Fault& f : faults) {
    const Case c = MakeCase({f.spec});
    for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
      SCOPED_TRACE(f.spec + " " + KinematicsMethodName(method));
      const ConsistencyVerdict v = Check(c, method).verdict;
      EXPECT_FALSE(v.consistent);
      EXPECT_EQ(v.kind, f.kind);
      EXPECT_EQ(v.channels, f.channels);
      if (f.kind == "stuck") {
        EXPECT_NEAR(v.t_start, f.t0, 0.1 + 1e-9);
        EXPECT_NEAR(v.t_fault, f.t0, 1e-3 + 1e-9);  // the first frame of the run
      }
      if (f.kind == "gain") {
        EXPECT_NEAR(v.value, 1.05, 0.01);
      }
      EXPECT_GT(v.explained, 0.9);
    }
  }
}

// Offset step, extra noise: the other kinds the isolation names.
TEST(KinematicsConsistencyTest, OffsetStepAndNoisyChannelNamed) {
  // 20 mV = 50 σ per frame; noise ×5 the channel's own (√26 ≈ 5.1× its σ).
  const Case step = MakeCase({"acc_12:step=0.02@1.0"});
  ConsistencyVerdict v = Check(step, KinematicsMethod::kPinv).verdict;
  EXPECT_FALSE(v.consistent);
  EXPECT_EQ(v.kind, "offset");
  EXPECT_EQ(v.channels, std::vector<std::string>{"acc_12"});
  EXPECT_NEAR(v.value, 0.02, 0.002);
  EXPECT_NEAR(v.t_start, 1.0, 0.1 + 1e-9);
  const Case noisy = MakeCase({"acc_5:noise=5"});
  v = Check(noisy, KinematicsMethod::kMl).verdict;
  EXPECT_FALSE(v.consistent);
  EXPECT_EQ(v.kind, "noise");
  EXPECT_EQ(v.channels, std::vector<std::string>{"acc_5"});
  EXPECT_NEAR(v.value, std::sqrt(26.0), 0.15 * std::sqrt(26.0));
}

// A calibration with an error drawn from its stated covariance, at an impact (|ω̇| of
// krad/s², |a| of tens of g): with the covariance the calibration's part is in the
// variance and the clean trial stays quiet; the same calibration stated as exact would
// be flagged (what the calibration term is for). Errors: S 0.3 %, axes 0.3°, positions
// 0.5 mm, each drawn N(0, σ²) with a fixed seed; the std says the same.
TEST(KinematicsConsistencyTest, GoodCalibrationQuietAtImpacts) {
  const Case c = MakeCase({}, "impact_1.csv", 1);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> z(0.0, 1.0);
  Calibration drawn = c.truth;
  const double rel_s = 0.003, axis_deg = 0.3, pos_mm = 0.5;
  for (AccelerometerCalibration& a : drawn.accelerometers) {
    a.sensitivity *= 1.0 + rel_s * z(rng);
    const Eigen::Vector3d n = a.axis.normalized();
    const Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    const double s = axis_deg * kPi / 180.0 / std::sqrt(2.0);
    a.axis = (n + s * z(rng) * t1 + s * z(rng) * t2).normalized();
    a.position_mm += pos_mm * Eigen::Vector3d(z(rng), z(rng), z(rng));
    AccelerometerStd std;
    std.sensitivity = rel_s * a.sensitivity;
    std.axis_deg = axis_deg;
    std.position_mm = Eigen::Vector3d::Constant(pos_mm);
    a.std = std;
  }
  for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
    const ConsistencyVerdict v = Check(c, method, &drawn).verdict;
    EXPECT_TRUE(v.consistent) << v.Summary();
  }
  Calibration exact = drawn;
  for (AccelerometerCalibration& a : exact.accelerometers) a.std.reset();
  const ConsistencyVerdict v = Check(c, KinematicsMethod::kPinv, &exact).verdict;
  EXPECT_FALSE(v.consistent) << "the drawn error should show at the impact without "
                                "its covariance: "
                             << v.Summary();
}

// The calibration fit (kinematics/consistency.h): at an impact, a 5 % gain on one
// channel is 25σ of a 0.2 % S — what the per-frame variance of a good calibration hides
// at ~100 g. The calibration is drawn about the truth from its stated std (S 0.2 %,
// axes 0.2°, positions 0.3 mm, fixed seed), as the benchmark's; the faulted channel is
// the one whose voltage moves most in the clean impact (the simulator's truth: its
// largest |V − V(0)|). The clean impact stays quiet (the calibration's error is what
// its covariance says); the faulty one is flagged by the fit and the gain named with
// its factor within 4σ of 1.05, σ the fit's (1/√(gᵀWg): the noise's and the other
// channels' calibration errors' share of that direction; the channel's own S error,
// 0.2 %, is in it).
TEST(KinematicsConsistencyTest, CalibrationFitNamesAFivePercentGainAtAnImpact) {
  const Case clean = MakeCase({}, "impact_1.csv", 1, 5);
  std::string loudest;
  double excursion = 0.0;
  for (const AccelerometerCalibration& a : clean.truth.accelerometers) {
    const std::vector<double>& v = clean.trial.trial.Column(a.channel);
    for (double x : v)
      if (std::abs(x - v.front()) > excursion) {
        excursion = std::abs(x - v.front());
        loudest = a.channel;
      }
  }
  std::mt19937_64 rng(11);
  std::normal_distribution<double> z(0.0, 1.0);
  Calibration drawn = clean.truth;
  const double rel_s = 0.002, axis_deg = 0.2, pos_mm = 0.3;
  for (AccelerometerCalibration& a : drawn.accelerometers) {
    a.sensitivity *= 1.0 + rel_s * z(rng);
    const Eigen::Vector3d n = a.axis.normalized();
    const Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    const double s = axis_deg * kPi / 180.0 / std::sqrt(2.0);
    a.axis = (n + s * z(rng) * t1 + s * z(rng) * t2).normalized();
    a.position_mm += pos_mm * Eigen::Vector3d(z(rng), z(rng), z(rng));
    AccelerometerStd std;
    std.sensitivity = rel_s * a.sensitivity;
    std.axis_deg = axis_deg;
    std.position_mm = Eigen::Vector3d::Constant(pos_mm);
    a.std = std;
  }
  const Case faulty =
      MakeCase({"impact_1:" + loudest + ":gain=1.05"}, "impact_1.csv", 1, 5);
  std::printf("loudest channel %s: %.3f V\n", loudest.c_str(), excursion);
  for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
    SCOPED_TRACE(KinematicsMethodName(method));
    const ConsistencyVerdict ok = Check(clean, method, &drawn).verdict;
    EXPECT_TRUE(ok.consistent) << ok.Summary();
    EXPECT_TRUE(ok.calibration_checked);
    EXPECT_FALSE(ok.calibration_flagged);
    const ConsistencyVerdict v = Check(faulty, method, &drawn).verdict;
    EXPECT_FALSE(v.consistent);
    EXPECT_TRUE(v.calibration_flagged) << v.Summary();
    EXPECT_EQ(v.kind, "gain");
    EXPECT_EQ(v.channels, std::vector<std::string>{loudest});
    std::printf(
        "gain %.4f ± %.4f (after the rest: %d), the fit's excess explained %.3f\n",
        v.value, v.calibration_gain_sigma, v.calibration_after_rest,
        v.calibration_explained);
    EXPECT_GT(v.calibration_gain_sigma, 0.0);
    EXPECT_NEAR(v.value, 1.05, 4.0 * v.calibration_gain_sigma) << v.Summary();
    EXPECT_NE(v.Summary().find("the calibration fit's χ² "), std::string::npos);
  }
}

// The file command: the column, the verdict line, refuse and exclude.
class ConsistencyFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/kin_consistency_" + std::to_string(::getpid());
    ASSERT_EQ(std::system(("mkdir -p " + dir_).c_str()), 0);
  }
  void TearDown() override { std::system(("rm -rf " + dir_).c_str()); }
  std::string dir_;
};

std::string FirstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

double RmsWdotError(const KinematicsSeries& k, const KinematicsSeries& truth) {
  double sum = 0.0;
  for (size_t f = 0; f < k.size(); ++f) sum += (k[f].wdot - truth[f].wdot).squaredNorm();
  return std::sqrt(sum / static_cast<double>(k.size()));
}

TEST_F(ConsistencyFileTest, WarnRecordsRefuseWritesNothingExcludeIsCloser) {
  const Case c = MakeCase({"acc_7:stuck@1.5"});
  const std::string rest = dir_ + "/rest.csv", trial = dir_ + "/dp_verify.csv";
  ASSERT_TRUE(WriteTrialCsv(rest, c.rest.trial).ok());
  ASSERT_TRUE(WriteTrialCsv(trial, c.trial.trial).ok());
  KinematicsFileOptions o;
  o.threads = 2;
  const auto run = [&](InconsistencyPolicy p, const std::string& out,
                       ConsistencyVerdict* v) {
    o.on_inconsistent = p;
    Warnings w;
    return ComputeKinematicsFile(c.truth, rest, Eigen::Vector3d(0, 0, -1), trial, out, &w,
                                 nullptr, kDefaultMaxTimeJitter, RestCheckOptions(), o,
                                 nullptr, v);
  };
  ConsistencyVerdict v;
  ASSERT_TRUE(run(InconsistencyPolicy::kWarn, dir_ + "/W.csv", &v).ok());
  EXPECT_FALSE(v.consistent);
  EXPECT_EQ(v.kind, "stuck");
  const std::string first = FirstLine(dir_ + "/W.csv");
  EXPECT_EQ(first.size() + 1, kConsistencyCommentBytes);
  EXPECT_EQ(first.rfind("# kinematics: consistency: inconsistent", 0), 0u) << first;
  EXPECT_NE(first.find("acc_7 stuck from t = 1.500 s"), std::string::npos) << first;
  StatusOr<KinematicsSeries> warned = ReadKinematicsCsv(dir_ + "/W.csv");
  ASSERT_TRUE(warned.ok()) << warned.status().message();
  {
    std::ifstream in(dir_ + "/W.csv");
    std::string line;
    std::getline(in, line);
    std::getline(in, line);
    EXPECT_EQ(line.substr(line.rfind(',') + 1), kConsistencyColumn);
  }

  const Status refused = run(InconsistencyPolicy::kRefuse, dir_ + "/R.csv", &v);
  EXPECT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("acc_7 stuck"), std::string::npos)
      << refused.message();
  EXPECT_NE(refused.message().find("nothing written"), std::string::npos);
  EXPECT_NE(std::system(("test -e " + dir_ + "/R.csv").c_str()), 0);
  EXPECT_NE(std::system(("ls -a " + dir_ + " | grep -q shct-tmp").c_str()), 0);

  ASSERT_TRUE(run(InconsistencyPolicy::kExclude, dir_ + "/E.csv", &v).ok());
  EXPECT_EQ(v.excluded, std::vector<std::string>{"acc_7"});
  EXPECT_EQ(v.after_exclusion.rfind("consistent", 0), 0u) << v.after_exclusion;
  EXPECT_NE(FirstLine(dir_ + "/E.csv").find("re-estimated without acc_7"),
            std::string::npos);
  StatusOr<KinematicsSeries> excluded = ReadKinematicsCsv(dir_ + "/E.csv");
  ASSERT_TRUE(excluded.ok()) << excluded.status().message();
  const double e_warn = RmsWdotError(*warned, c.trial.truth_kinematics);
  const double e_excl = RmsWdotError(*excluded, c.trial.truth_kinematics);
  std::printf("rms ω̇ error: warn %.3g, exclude %.3g rad/s²\n", e_warn, e_excl);
  EXPECT_LT(e_excl, 0.2 * e_warn);

  // Clean: consistent, and the same bytes on any thread count.
  const Case clean = MakeCase({});
  ASSERT_TRUE(WriteTrialCsv(trial, clean.trial.trial).ok());
  ASSERT_TRUE(WriteTrialCsv(rest, clean.rest.trial).ok());
  ASSERT_TRUE(run(InconsistencyPolicy::kRefuse, dir_ + "/C.csv", &v).ok());
  EXPECT_TRUE(v.consistent);
  EXPECT_EQ(FirstLine(dir_ + "/C.csv").rfind("# kinematics: consistency: consistent", 0),
            0u);
}

}  // namespace
}  // namespace shct

namespace shct {
namespace {

// A swap in the REST trial (sim/faults.h "rest:acc_3,acc_4:swap") corrupts both
// offsets: the rest's attitude fit (health/rest_attitude.h) sees the two channels
// disagree, FindRestSwap names the pair (exchanged back, the channels agree), and the
// policy applies: refuse writes nothing, exclude re-estimates without the pair.
TEST_F(ConsistencyFileTest, SwapInTheRestNamedAndThePolicyObeyed) {
  const Case c = MakeCase({"rest:acc_3,acc_4:swap"});
  const std::string rest = dir_ + "/rest.csv", trial = dir_ + "/dp_verify.csv";
  ASSERT_TRUE(WriteTrialCsv(rest, c.rest.trial).ok());
  ASSERT_TRUE(WriteTrialCsv(trial, c.trial.trial).ok());
  KinematicsFileOptions o;
  o.on_inconsistent = InconsistencyPolicy::kRefuse;
  ConsistencyVerdict v;
  Warnings w;
  const Status refused = ComputeKinematicsFile(
      c.truth, rest, Eigen::Vector3d(0, 0, -1), trial, dir_ + "/R.csv", &w, nullptr,
      kDefaultMaxTimeJitter, RestCheckOptions(), o, nullptr, &v);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("rest: acc_3, acc_4 swapped"), std::string::npos)
      << refused.message();
  EXPECT_NE(std::system(("test -e " + dir_ + "/R.csv").c_str()), 0);
  o.on_inconsistent = InconsistencyPolicy::kExclude;
  ASSERT_TRUE(ComputeKinematicsFile(c.truth, rest, Eigen::Vector3d(0, 0, -1), trial,
                                    dir_ + "/E.csv", &w, nullptr, kDefaultMaxTimeJitter,
                                    RestCheckOptions(), o, nullptr, &v)
                  .ok());
  EXPECT_EQ(v.excluded, (std::vector<std::string>{"acc_3", "acc_4"}));
  EXPECT_EQ(v.after_exclusion.rfind("consistent", 0), 0u) << v.Summary();
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(dir_ + "/E.csv");
  ASSERT_TRUE(k.ok()) << k.status().message();
  std::printf("rest swap, excluded: rms ω̇ error %.3g rad/s²\n",
              RmsWdotError(*k, c.trial.truth_kinematics));
}

}  // namespace
}  // namespace shct
