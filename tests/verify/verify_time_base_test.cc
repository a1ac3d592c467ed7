// verify on files checks that both kinematics series share one time base (verify.h
// "One time base"): the same trial is accepted with its RMSE as defined (computed here
// by hand from the files), another trial's reference (20 s against 40 s), a shifted
// start and a resampled series are refused naming both files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "io/kinematics_csv.h"
#include "records/verification_json.h"
#include "verify/verify.h"

namespace shct {
namespace {

namespace fs = std::filesystem;

// A smooth DP-like motion of `seconds` at `rate_hz` from t0, plus (measured) an error
// ε = 0.1 sin(7 t) on ω_x and 50 mm/s² on a_z: ω = (sin t, 0.5 cos 2t, 0),
// ω̇ its derivative, a = (0, 200 sin 3t, 9810).
KinematicsSeries Motion(double seconds, double rate_hz, double t0, bool measured) {
  const size_t n = static_cast<size_t>(std::llround(seconds * rate_hz)) + 1;
  KinematicsSeries s(n);
  for (size_t k = 0; k < n; ++k) {
    const double t = t0 + static_cast<double>(k) / rate_hz;
    KinematicsSample& x = s[k];
    x.t = t;
    x.w = Eigen::Vector3d(std::sin(t), 0.5 * std::cos(2 * t), 0.0);
    x.wdot = Eigen::Vector3d(std::cos(t), -std::sin(2 * t), 0.0);
    x.a = Eigen::Vector3d(0.0, 200 * std::sin(3 * t), 9810.0);
    if (measured) {
      x.w.x() += 0.1 * std::sin(7 * t);
      x.a.z() += 50.0;
    }
  }
  return s;
}

std::string Write(const std::string& name, const KinematicsSeries& s) {
  const std::string path = (fs::temp_directory_path() /
                            ("shct_verify_tb_" + std::to_string(::getpid()) + "_" + name))
                               .string();
  EXPECT_TRUE(WriteKinematicsCsv(path, s).ok());
  return path;
}

std::string Refusal(const std::string& measured, const std::string& reference) {
  const std::string out = measured + ".rmse.json";
  const Status s = ComputeVerificationFile(measured, reference, out, VerifyOptions());
  EXPECT_FALSE(s.ok());
  EXPECT_FALSE(fs::exists(out)) << "nothing is written on a refusal";
  EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  return s.message();
}

TEST(VerifyTimeBaseTest, SameTrialIsAcceptedWithItsRmse) {
  const KinematicsSeries ref = Motion(20.0, 1000.0, 0.0, false);
  const KinematicsSeries meas = Motion(20.0, 1000.0, 0.0, true);
  const std::string rp = Write("same_ref.csv", ref), mp = Write("same_meas.csv", meas);
  // No filter, no trim: the RMSE is the definition (verify.h, seed eq. 30–32) over all
  // 20001 frames, computed here from the series as written (shortest round trip: the
  // same doubles).
  VerifyOptions plain;
  plain.cutoff_hz = 0.0;
  plain.trim_s = 0.0;
  const std::string out = mp + ".rmse.json";
  ASSERT_TRUE(ComputeVerificationFile(mp, rp, out, plain).ok());
  StatusOr<VerificationResult> r = ReadVerificationJson(out);
  ASSERT_TRUE(r.ok()) << r.status().message();
  double w_norm = 0, wx = 0, a_norm = 0;
  for (size_t k = 0; k < ref.size(); ++k) {
    w_norm += std::pow(meas[k].w.norm() - ref[k].w.norm(), 2);
    wx += std::pow(meas[k].w.x() - ref[k].w.x(), 2);
    a_norm += std::pow(meas[k].a.norm() - ref[k].a.norm(), 2);
  }
  const double n = static_cast<double>(ref.size());
  EXPECT_EQ(r->frames, ref.size());
  EXPECT_NEAR(r->w_norm, std::sqrt(w_norm / n), 1e-12);
  EXPECT_NEAR(r->w_xyz.x(), std::sqrt(wx / n), 1e-12);
  EXPECT_NEAR(r->w_xyz.x(), 0.1 / std::sqrt(2.0), 1e-3);  // rms of 0.1 sin(7t), 20 s
  EXPECT_NEAR(r->a_norm, std::sqrt(a_norm / n), 1e-9);
  EXPECT_NEAR(r->wdot_norm, 0.0, 1e-12);
  // The default options: the same frames less 0.5 s at each end.
  ASSERT_TRUE(ComputeVerificationFile(mp, rp, out, VerifyOptions()).ok());
  r = ReadVerificationJson(out);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->frames, ref.size() - 2 * 500);
  for (const std::string& p : {rp, mp, out}) fs::remove(p);
}

TEST(VerifyTimeBaseTest, AnotherTrialsReferenceIsRefusedNamingBoth) {
  // 20 s of helmet kinematics against the 40 s reference of another trial: they
  // share 20001 frames by t, which used to be compared.
  const std::string mp = Write("short_meas.csv", Motion(20.0, 1000.0, 0.0, true));
  const std::string rp = Write("long_ref.csv", Motion(40.0, 1000.0, 0.0, false));
  const std::string m = Refusal(mp, rp);
  EXPECT_NE(m.find("lengths differ (20001 vs 40001 frames)"), std::string::npos) << m;
  EXPECT_NE(m.find("measured " + mp + ": 1000 Hz from t = 0 s, 20001 frames (20 s)"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("reference " + rp + ": 1000 Hz from t = 0 s, 40001 frames (40 s)"),
            std::string::npos)
      << m;
  fs::remove(mp);
  fs::remove(rp);
}

TEST(VerifyTimeBaseTest, ShiftedStartIsRefused) {
  // Same rate and length, the measured series starting 0.1 s later (100 samples).
  const std::string mp = Write("shift_meas.csv", Motion(20.0, 1000.0, 0.1, true));
  const std::string rp = Write("shift_ref.csv", Motion(20.0, 1000.0, 0.0, false));
  const std::string m = Refusal(mp, rp);
  EXPECT_NE(m.find("starts 0.1 s apart (more than half a sample, 0.0005 s)"),
            std::string::npos)
      << m;
  EXPECT_EQ(m.find("lengths differ"), std::string::npos) << m;
  EXPECT_NE(m.find(mp), std::string::npos) << m;
  EXPECT_NE(m.find(rp), std::string::npos) << m;
  fs::remove(mp);
  fs::remove(rp);
}

TEST(VerifyTimeBaseTest, ResampledSeriesIsRefused) {
  const std::string rp = Write("resampled_ref.csv", Motion(20.0, 1000.0, 0.0, false));
  {  // at half the rate: 10001 frames over the same 20 s
    const std::string mp = Write("half_meas.csv", Motion(20.0, 500.0, 0.0, true));
    const std::string m = Refusal(mp, rp);
    EXPECT_NE(m.find("not sampled alike"), std::string::npos) << m;
    EXPECT_NE(m.find("500 Hz from t = 0 s, 10001 frames (20 s)"), std::string::npos) << m;
    fs::remove(mp);
  }
  {  // 1e-5 slower (a clock 10 ppm off), same frame count: by the end its frames are
     // 0.2 ms (0.4 sample) late, within the old half-sample pairing, which accepted it.
    KinematicsSeries s = Motion(20.0, 1000.0, 0.0, true);
    for (size_t k = 0; k < s.size(); ++k) s[k].t = k * (1e-3 * (1 + 1e-5));
    const std::string mp = Write("slow_meas.csv", s);
    const std::string m = Refusal(mp, rp);
    EXPECT_NE(
        m.find("not sampled alike (rates differ by 1e-05 relative, more than 1e-06)"),
        std::string::npos)
        << m;
    fs::remove(mp);
  }
  fs::remove(rp);
}

}  // namespace
}  // namespace shct
