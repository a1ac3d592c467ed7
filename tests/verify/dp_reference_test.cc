#include "verify/dp_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "core/units.h"
#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "records/rig_yaml.h"

namespace shct {
namespace {

constexpr double kG = 9810.0;
constexpr double kL = 700.0;  // pivot → helmet origin, mm

// MP: axis x through (0, 0, 500), helmet origin kL below the pivot, mount identity,
// encoder zero 3°.
RigDescription Pendulum() {
  RigDescription rig;
  rig.path = "mp.yaml";
  RevoluteJoint j;
  j.axis = Eigen::Vector3d::UnitX();
  j.point_mm = Eigen::Vector3d(0, 0, 500);
  j.encoder = "enc_1";
  j.zero_deg = 3.0;
  rig.joints.push_back(j);
  rig.mount.origin_mm = Eigen::Vector3d(0, 0, 500 - kL);
  return rig;
}

// θ = A sin(2π f t) sampled at 1 kHz for `seconds`.
Trial Swing(double seconds, double amplitude_rad, double f_hz) {
  Trial t;
  t.path = "mp_swing.csv";
  const size_t n = static_cast<size_t>(seconds * 1000.0);
  std::vector<double> time(n), enc(n);
  for (size_t k = 0; k < n; ++k) {
    time[k] = 1e-3 * k;
    enc[k] = kRadToDeg * amplitude_rad * std::sin(2 * kPi * f_hz * time[k]) + 3.0;
  }
  t.SetColumn("t", time);
  t.SetColumn("enc_1", enc);
  t.sample_rate_hz = 1000.0;
  return t;
}

TEST(DpReferenceTest, PendulumMatchesHandDerivedKinematics) {
  // Hand-derived (link = helmet axes, R = R_x(θ)): ω = (θ̇, 0, 0), ω̇ = (θ̈, 0, 0),
  // a₀ − g = (0, L θ̈ + g₀ sin θ, L θ̇² + g₀ cos θ) (tangential, centripetal, gravity).
  const double A = 0.5, f = 0.8, w0 = 2 * kPi * f;
  const Trial trial = Swing(4.0, A, f);
  StatusOr<KinematicsSeries> k = DpReference(Pendulum(), trial, LowPassOptions());
  ASSERT_TRUE(k.ok()) << k.status().message();
  ASSERT_EQ(k->size(), trial.frames());
  double worst_w = 0, worst_wd = 0, worst_a = 0;
  // Skip the filter's edge region (≈ f_s/f_c = 50 frames; 200 to be clear of it).
  for (size_t i = 200; i + 200 < k->size(); ++i) {
    const KinematicsSample& s = (*k)[i];
    EXPECT_EQ(s.t, trial.Column("t")[i]);
    const double th = A * std::sin(w0 * s.t), thd = A * w0 * std::cos(w0 * s.t),
                 thdd = -A * w0 * w0 * std::sin(w0 * s.t);
    worst_w = std::max(worst_w, (s.w - Eigen::Vector3d(thd, 0, 0)).norm());
    worst_wd = std::max(worst_wd, (s.wdot - Eigen::Vector3d(thdd, 0, 0)).norm());
    const Eigen::Vector3d a(0, kL * thdd + kG * std::sin(th),
                            kL * thd * thd + kG * std::cos(th));
    worst_a = std::max(worst_a, (s.a - a).norm());
  }
  // Errors of the filtered central differences at 0.8 Hz, 1 kHz (models/filters.h):
  // relative (ωh)²/6 ≈ 4e-6 for θ̇, (ωh)²/12 for θ̈, plus the 20 Hz order-4 filter's
  // gain loss (f/f_c)^8 ≈ 7e-12; ×10 margin: 4e-5 of A w0 (2.5 rad/s), A w0² (12.6).
  EXPECT_LT(worst_w, 4e-5 * A * w0);
  EXPECT_LT(worst_wd, 4e-5 * A * w0 * w0);
  EXPECT_LT(worst_a, 4e-5 * kL * A * w0 * w0 + 1e-9 * kG);
}

TEST(DpReferenceTest, FileVersionAndErrors) {
  const std::string dir = ::testing::TempDir();
  ASSERT_TRUE(WriteRigYaml(dir + "/dp_ref_mp.yaml", Pendulum()).ok());
  Trial trial = Swing(1.0, 0.3, 1.0);
  trial.SetColumn("acc_1", std::vector<double>(trial.frames(), 2.5));  // not read
  ASSERT_TRUE(WriteTrialCsv(dir + "/dp_ref_trial.csv", trial).ok());
  const Status st =
      ComputeDpReferenceFile(dir + "/dp_ref_mp.yaml", dir + "/dp_ref_trial.csv",
                             dir + "/dp_ref_K.csv", LowPassOptions());
  ASSERT_TRUE(st.ok()) << st.message();
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(dir + "/dp_ref_K.csv");
  ASSERT_TRUE(k.ok()) << k.status().message();
  StatusOr<KinematicsSeries> direct = DpReference(Pendulum(), trial, LowPassOptions());
  ASSERT_TRUE(direct.ok());
  ASSERT_EQ(k->size(), direct->size());
  for (size_t i = 0; i < k->size(); i += 101) EXPECT_EQ((*k)[i].wdot, (*direct)[i].wdot);

  // A trial without the rig's encoder: refused, naming the file and the column; nothing
  // written.
  Trial no_enc;
  no_enc.SetColumn("t", trial.Column("t"));
  no_enc.SetColumn("enc_2", trial.Column("enc_1"));
  ASSERT_TRUE(WriteTrialCsv(dir + "/dp_ref_noenc.csv", no_enc).ok());
  const std::string out = dir + "/dp_ref_never.csv";
  std::remove(out.c_str());
  const Status bad = ComputeDpReferenceFile(
      dir + "/dp_ref_mp.yaml", dir + "/dp_ref_noenc.csv", out, LowPassOptions());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("dp_ref_noenc.csv"), std::string::npos) << bad.message();
  EXPECT_NE(bad.message().find("enc_1"), std::string::npos) << bad.message();
  EXPECT_EQ(std::fopen(out.c_str(), "r"), nullptr);
  // A cut-off above Nyquist is refused.
  LowPassOptions too_high;
  too_high.cutoff_hz = 600.0;
  EXPECT_FALSE(DpReference(Pendulum(), trial, too_high).ok());
}

}  // namespace
}  // namespace shct
