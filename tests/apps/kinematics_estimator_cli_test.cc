// `shct kinematics --method --sigma --point_mm` (issue 12) on a simulated campaign.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"
#include "models/geometry.h"
#include "tests/apps/cli_util.h"

namespace shct {
namespace {

using testing_util::FileExists;
using testing_util::FreshDir;
using testing_util::ReadFile;
using testing_util::RunShct;

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

class KinematicsEstimatorCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(FreshDir("cli_kin_estimator"));
    // dp_verify 3 s, rest 1 s at 1 kHz (every trial at its floor).
    const auto r =
        RunShct("simulate --quiet --seed=3 --duration_scale=0.05 --out=" + *dir_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
  }
  static std::string Args(const std::string& out) {
    return "kinematics --calibration=" + *dir_ + "/truth.json --rest=" + *dir_ +
           "/rest.csv --trial=" + *dir_ + "/dp_verify.csv --out=" + out;
  }
  static std::string* dir_;
};
std::string* KinematicsEstimatorCli::dir_ = nullptr;

TEST_F(KinematicsEstimatorCli, DefaultIsThePinvUnchanged) {
  const std::string out = FreshDir("cli_kin_default");
  ASSERT_EQ(RunShct(Args(out + "/K0.csv") + " --quiet").exit_code, 0);
  ASSERT_EQ(RunShct(Args(out + "/K1.csv") + " --quiet --method=pinv").exit_code, 0);
  const std::string k0 = ReadFile(out + "/K0.csv");
  EXPECT_EQ(k0, ReadFile(out + "/K1.csv"));
  EXPECT_EQ(k0.rfind("# kinematics: consistency: ", 0), 0u);
  EXPECT_NE(k0.find("\nt,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z,saturated,"
                    "consistency_chi2\n"),
            std::string::npos);
}

// The σ columns of the ML against its actual error: truth.json is the true calibration
// (no covariance: the calibration part is 0, and a warning says so), so the per-frame
// error against dp_verify_truth.csv is the sensor noise (+ the rest offsets' error),
// whose rms the σ column predicts: with ~3000 frames the rms of white noise is within
// ±1.3 % (1σ), the rest offsets' constant error adds ≤ 1/√1000 of the variance; 15 %
// also covers the 16-bit ADC's share (q/√12 = 22 µV of 0.4 mV, in the measured σ).
TEST_F(KinematicsEstimatorCli, MlSigmaColumnsPredictTheError) {
  const std::string out = FreshDir("cli_kin_ml");
  const auto r = RunShct(Args(out + "/K.csv") + " --method=ml --sigma");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(r.err, "the calibration has no covariance or std")) << r.err;
  KinematicsSeries sigma;
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(
      out + "/K.csv", std::numeric_limits<double>::infinity(), nullptr, &sigma);
  ASSERT_TRUE(k.ok()) << k.status().message();
  StatusOr<KinematicsSeries> truth = ReadKinematicsCsv(*dir_ + "/dp_verify_truth.csv");
  ASSERT_TRUE(truth.ok());
  ASSERT_EQ(k->size(), truth->size());
  ASSERT_EQ(sigma.size(), k->size());
  double err2[9] = {0}, sig2[9] = {0};
  for (size_t f = 0; f < k->size(); ++f) {
    const KinematicsSample& a = (*k)[f];
    const KinematicsSample& b = (*truth)[f];
    const Eigen::Vector3d e[3] = {a.wdot - b.wdot, a.a - b.a, a.w - b.w};
    for (int i = 0; i < 9; ++i) {
      err2[i] += e[i / 3][i % 3] * e[i / 3][i % 3];
      sig2[i] += KinematicsComponent(sigma[f], i) * KinematicsComponent(sigma[f], i);
    }
  }
  for (int i = 0; i < 9; ++i) {
    const double ratio = std::sqrt(err2[i] / sig2[i]);
    EXPECT_NEAR(ratio, 1.0, 0.15) << kKinematicsSigmaColumns[i];
  }
  // The warning is kept in the file and reaches `impact` by both routes (issue 18);
  // dp_verify is sampled at 1 kHz, below what the default CFC classes need: no filters.
  const std::string said = "the calibration has no covariance or std";
  EXPECT_TRUE(Has(ReadFile(out + "/K.csv"), "# kinematics: " + said));
  const std::string filters = " --a_cfc=0 --w_cfc=0 --wdot_cfc=0 --sigma_draws=20";
  auto i =
      RunShct("impact --kinematics=" + out + "/K.csv --out=" + out + "/I1.csv" + filters);
  ASSERT_EQ(i.exit_code, 0) << i.err;
  EXPECT_TRUE(Has(i.err, out + "/K.csv: from kinematics: " + said)) << i.err;
  i = RunShct("impact --calibration=" + *dir_ + "/truth.json --rest=" + *dir_ +
              "/rest.csv --trial=" + *dir_ + "/dp_verify.csv --out=" + out + "/I2.csv" +
              filters);
  ASSERT_EQ(i.exit_code, 0) << i.err;
  EXPECT_TRUE(Has(i.err, "impact: " + said)) << i.err;
}

// --point_mm moves a_* by W p (SPEC §3) and leaves ω̇, ω as they are.
TEST_F(KinematicsEstimatorCli, PointMovesTheLinearAcceleration) {
  const std::string out = FreshDir("cli_kin_point");
  ASSERT_EQ(RunShct(Args(out + "/K0.csv") + " --quiet --method=ml").exit_code, 0);
  ASSERT_EQ(RunShct(Args(out + "/Kp.csv") + " --quiet --method=ml --point_mm=10,-20,-60")
                .exit_code,
            0);
  StatusOr<KinematicsSeries> k0 = ReadKinematicsCsv(out + "/K0.csv");
  StatusOr<KinematicsSeries> kp = ReadKinematicsCsv(out + "/Kp.csv");
  ASSERT_TRUE(k0.ok() && kp.ok());
  const Eigen::Vector3d p(10, -20, -60);
  for (size_t f = 0; f < k0->size(); f += 97) {
    const KinematicsSample& s = (*k0)[f];
    const Eigen::Matrix3d W = Skew(s.wdot) + Skew(s.w) * Skew(s.w);
    // The file's fixed decimals: ω̇ to 1e-4 rad/s², a to 1e-3 mm/s²: ≤ 0.5e-4·60 +
    // 0.5e-3 + round-off.
    EXPECT_LT(((*kp)[f].a - (s.a + W * p)).norm(), 0.02) << f;
    EXPECT_EQ((*kp)[f].wdot, s.wdot);
    EXPECT_EQ((*kp)[f].w, s.w);
  }
}

TEST_F(KinematicsEstimatorCli, RefusesBadFlagsWritingNothing) {
  const std::string out = FreshDir("cli_kin_bad");
  auto r = RunShct(Args(out + "/K.csv") + " --method=lsq");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err,
            "shct kinematics: --method=lsq: expected pinv (the seed's 12-unknown "
            "pseudo-inverse) or ml (gyro-aided maximum likelihood)\n");
  r = RunShct(Args(out + "/K.csv") + " --point_mm=1,2");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err,
            "shct kinematics: --point_mm=1,2: expected three numbers x,y,z (mm, in {H}), "
            "e.g. 0,0,-60\n");
  EXPECT_FALSE(FileExists(out + "/K.csv"));
}

TEST(KinematicsEstimatorHelp, ListsTheNewFlags) {
  const auto r = RunShct("kinematics --help");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string text = r.out + r.err;
  EXPECT_TRUE(Has(text, "-method")) << text;
  EXPECT_TRUE(Has(text, "-sigma")) << text;
  EXPECT_TRUE(Has(text, "-point_mm")) << text;
  EXPECT_TRUE(Has(text, "does not average")) << text;
}

}  // namespace
}  // namespace shct
