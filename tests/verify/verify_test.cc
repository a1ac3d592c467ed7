#include "verify/verify.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "io/kinematics_csv.h"
#include "records/verification_json.h"

namespace shct {
namespace {

// n frames at 100 Hz from t0: ω̇ = (3, 0, 0)… constant vectors make every RMSE a
// hand-derived number (a low-pass reproduces a constant exactly, models/filters.h).
KinematicsSeries Constant(size_t n,
                          double t0,
                          const Eigen::Vector3d& wdot,
                          const Eigen::Vector3d& a,
                          const Eigen::Vector3d& w) {
  KinematicsSeries s(n);
  for (size_t f = 0; f < n; ++f) s[f] = {t0 + 0.01 * f, wdot, a, w};
  return s;
}

TEST(VerifyTest, ConstantOffsetsGiveHandDerivedRmse) {
  const KinematicsSeries ref = Constant(300, 0.0, {3, 0, 0}, {0, 0, 9810}, {0, 4, 0});
  // measured: ω̇ = (3, 4, 0) → |.| 5 vs 3: E = 2, per axis (0, 4, 0);
  //           a = (0, 0, 9800)  → E = 10, per axis (0, 0, 10);
  //           ω = (0, −4, 0)    → |.| equal: E = 0, per axis (0, 8, 0).
  const KinematicsSeries meas = Constant(300, 0.0, {3, 4, 0}, {0, 0, 9800}, {0, -4, 0});
  VerifyOptions options;  // default filter and trim: constants pass unchanged
  VerificationResult ref_rms;
  StatusOr<VerificationResult> r = Verify(meas, ref, options, &ref_rms);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frames, 300u - 2 * 50);  // 0.5 s at 100 Hz trimmed at each end
  // The filter reproduces constants to rounding (models/filters.h): 1e-9.
  EXPECT_NEAR(r->wdot_norm, 2.0, 1e-9);
  EXPECT_NEAR(r->a_norm, 10.0, 1e-9);
  EXPECT_NEAR(r->w_norm, 0.0, 1e-9);
  EXPECT_NEAR(r->wdot_xyz.y(), 4.0, 1e-9);
  EXPECT_NEAR(r->a_xyz.z(), 10.0, 1e-9);
  EXPECT_NEAR(r->w_xyz.y(), 8.0, 1e-9);
  EXPECT_NEAR(r->w_xyz.x(), 0.0, 1e-9);
  EXPECT_NEAR(ref_rms.wdot_norm, 3.0, 1e-9);
  EXPECT_NEAR(ref_rms.a_norm, 9810.0, 1e-8);
  EXPECT_NEAR(ref_rms.w_xyz.y(), 4.0, 1e-9);
  const std::string table = FormatVerification(*r, &ref_rms);
  EXPECT_NE(table.find("angular acceleration"), std::string::npos) << table;
  EXPECT_NE(table.find("66.6667%"), std::string::npos) << table;  // 2 / 3
}

TEST(VerifyTest, AlternatingErrorWithoutFilterMatchesDefinition) {
  // No filter, no trim: measured |ω| alternates 1 ± 0.5 about the reference's 1, so
  // E_|ω| = 0.5 exactly; the per-axis RMSE along x likewise.
  KinematicsSeries ref = Constant(10, 2.0, {0, 0, 0}, {0, 0, 0}, {1, 0, 0});
  KinematicsSeries meas = ref;
  for (size_t f = 0; f < meas.size(); ++f) meas[f].w.x() += (f % 2 == 0 ? 0.5 : -0.5);
  VerifyOptions options;
  options.cutoff_hz = 0.0;
  options.trim_s = 0.0;
  StatusOr<VerificationResult> r = Verify(meas, ref, options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frames, 10u);
  EXPECT_DOUBLE_EQ(r->w_norm, 0.5);
  EXPECT_DOUBLE_EQ(r->w_xyz.x(), 0.5);
  EXPECT_DOUBLE_EQ(r->wdot_norm, 0.0);
}

TEST(VerifyTest, FilterRemovesWhiteNoiseButNotASlowError) {
  // measured = reference + a slow 0.5 Hz error of amplitude 1 (rms 1/√2) + fast ±1
  // alternation (Nyquist, 50 Hz). The 5 Hz zero-phase low-pass removes the latter
  // (|H(50 Hz)|² ≈ 1e-8) and keeps the former (|H(0.5 Hz)|² = 1 − 1e-8).
  const size_t n = 2000;  // 20 s
  KinematicsSeries ref = Constant(n, 0.0, {0, 0, 0}, {0, 0, 0}, {0, 0, 0});
  KinematicsSeries meas = ref;
  for (size_t f = 0; f < n; ++f) {
    meas[f].a.x() = std::sin(2 * M_PI * 0.5 * ref[f].t) + (f % 2 == 0 ? 1.0 : -1.0);
  }
  VerifyOptions options;
  options.trim_s = 1.0;
  StatusOr<VerificationResult> r = Verify(meas, ref, options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  // Over 18 s (9 whole periods of the slow error) its rms is 1/√2; what is left of the
  // alternation is < 1e-4.
  EXPECT_NEAR(r->a_xyz.x(), std::sqrt(0.5), 1e-3);
  options.cutoff_hz = 0.0;
  r = Verify(meas, ref, options);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->a_xyz.x(), std::sqrt(1.5), 1e-2);  // both, uncorrelated: √(½ + 1)
}

TEST(VerifyTest, PairsFrameByFrameWithinHalfASample) {
  // The measured times are a quarter sample late throughout (a re-stamped series of
  // the same trial): accepted, every frame compared with its own.
  KinematicsSeries ref = Constant(200, 0.0, {1, 0, 0}, {0, 0, 0}, {0, 0, 0});
  KinematicsSeries meas = Constant(200, 0.0025, {2, 0, 0}, {0, 0, 0}, {0, 0, 0});
  VerifyOptions options;
  options.trim_s = 0.0;
  StatusOr<VerificationResult> r = Verify(meas, ref, options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frames, 200u);
  EXPECT_NEAR(r->wdot_norm, 1.0, 1e-9);
}

TEST(VerifyTest, RefusesASeriesThatOnlyOverlapsTheOther) {
  // The reference starts 1 s earlier and ends later: another trial, or a cut of one.
  // It used to be compared over the 200 frames both cover; now it is refused.
  KinematicsSeries ref = Constant(500, -1.0, {1, 0, 0}, {0, 0, 0}, {0, 0, 0});
  KinematicsSeries meas = Constant(200, 0.0025, {2, 0, 0}, {0, 0, 0}, {0, 0, 0});
  VerifyOptions options;
  options.trim_s = 0.0;
  StatusOr<VerificationResult> r = Verify(meas, ref, options);
  ASSERT_FALSE(r.ok());
  const std::string& m = r.status().message();
  EXPECT_NE(m.find("do not share one time base"), std::string::npos) << m;
  EXPECT_NE(m.find("starts 1.0025 s apart"), std::string::npos) << m;
  EXPECT_NE(m.find("lengths differ (200 vs 500 frames)"), std::string::npos) << m;
  EXPECT_NE(m.find("measured: 100 Hz from t = 0.0025 s, 200 frames (1.99 s)"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("reference: 100 Hz from t = -1 s, 500 frames (4.99 s)"),
            std::string::npos)
      << m;
}

TEST(VerifyTest, RefusesMismatchedSeries) {
  const KinematicsSeries ref = Constant(300, 0.0, {1, 0, 0}, {0, 0, 0}, {0, 0, 0});
  VerifyOptions options;
  {  // different rate
    KinematicsSeries meas(150);
    for (size_t f = 0; f < meas.size(); ++f) meas[f].t = 0.02 * f;
    StatusOr<VerificationResult> r = Verify(meas, ref, options);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("not sampled alike"), std::string::npos);
  }
  {  // a frame off by more than half a sample (same mean rate)
    KinematicsSeries meas = ref;
    meas[100].t += 0.006;
    StatusOr<VerificationResult> r = Verify(meas, ref, options);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("measured frame 100"), std::string::npos)
        << r.status().message();
  }
  {  // disjoint spans
    const KinematicsSeries meas = Constant(300, 10.0, {1, 0, 0}, {0, 0, 0}, {0, 0, 0});
    StatusOr<VerificationResult> r = Verify(meas, ref, options);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("starts 10 s apart"), std::string::npos)
        << r.status().message();
  }
  {  // trimmed away
    VerifyOptions o;
    o.trim_s = 1.5;
    StatusOr<VerificationResult> r = Verify(ref, ref, o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("leaves none"), std::string::npos);
  }
  {  // cut-off above Nyquist (50 Hz)
    VerifyOptions o;
    o.cutoff_hz = 60.0;
    StatusOr<VerificationResult> r = Verify(ref, ref, o);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().message().rfind("verify: ", 0), 0u);
  }
  {  // non-finite
    KinematicsSeries meas = ref;
    meas[7].a.y() = NAN;
    StatusOr<VerificationResult> r = Verify(meas, ref, options);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("frame 7"), std::string::npos);
  }
}

TEST(VerifyTest, FileVersionWritesJson) {
  const std::string dir = ::testing::TempDir();
  const KinematicsSeries ref = Constant(300, 0.0, {3, 0, 0}, {0, 0, 9810}, {0, 4, 0});
  const KinematicsSeries meas = Constant(300, 0.0, {3, 4, 0}, {0, 0, 9800}, {0, -4, 0});
  ASSERT_TRUE(WriteKinematicsCsv(dir + "/verify_meas.csv", meas).ok());
  ASSERT_TRUE(WriteKinematicsCsv(dir + "/verify_ref.csv", ref).ok());
  std::string table;
  const Status st =
      ComputeVerificationFile(dir + "/verify_meas.csv", dir + "/verify_ref.csv",
                              dir + "/verify_rmse.json", VerifyOptions(), &table);
  ASSERT_TRUE(st.ok()) << st.message();
  StatusOr<VerificationResult> r = ReadVerificationJson(dir + "/verify_rmse.json");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NEAR(r->wdot_norm, 2.0, 1e-9);
  EXPECT_FALSE(table.empty());
}

}  // namespace
}  // namespace shct
