// calibrate-static (issue 11): the multi-position calibration on a small synthetic
// helmet with known truth (generated here: constant-rate turns between still holds, so
// the ground truth of every sample is exact), and on the real Xsens recording of
// tests/data/xsens/ end to end.

#include "multipos/multipos_calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/units.h"
#include "io/trial_reader.h"
#include "records/session_yaml.h"

namespace shct {
namespace {

namespace fs = std::filesystem;

fs::path NewDir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("shct_multipos_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

struct Truth {
  Calibration cal;
  size_t holds = 0;  // including the rest period
};

constexpr double kG0 = 9810.0;
constexpr double kRate = 100.0;
constexpr double kAccNoiseV = 1e-3, kGyroNoiseV = 3e-4;

// 6 accelerometers with random axes, 3 gyros near x, y, z; a rest period of 5 s, then
// `holds` attitudes of 2 s each, reached by 1.5 s turns at a constant body rate
// (random axis, 60–120°). `one_axis`: every turn about the helmet's x (gravity then
// stays in one plane). Writes trial.csv, helmet.yaml, session.yaml into `dir`.
Truth WriteSession(const fs::path& dir, unsigned seed, int holds, bool one_axis) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  Truth truth;
  truth.cal.gravity_mm_s2 = kG0;
  for (int i = 0; i < 6; ++i) {
    AccelerometerCalibration a;
    a.channel = "acc_" + std::to_string(i + 1);
    a.sensitivity = 2e-4 * (1.0 + 0.05 * g(rng));  // V/(mm/s²): ~2 V per g
    a.axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    a.offset = 2.5 + 0.05 * g(rng);
    truth.cal.accelerometers.push_back(a);
  }
  for (int j = 0; j < 3; ++j) {
    GyroscopeCalibration c;
    c.channel = "gyro_" + std::to_string(j + 1);
    c.sensitivity = 0.076 * (1.0 + 0.05 * g(rng));
    c.axis = (Eigen::Vector3d::Unit(j) + 0.05 * Eigen::Vector3d(g(rng), g(rng), g(rng)))
                 .normalized();
    c.offset = 2.5 + 0.05 * g(rng);
    truth.cal.gyroscopes.push_back(c);
  }
  std::ofstream csv(dir / "trial.csv");
  csv << "t,acc_1,acc_2,acc_3,acc_4,acc_5,acc_6,gyro_1,gyro_2,gyro_3\n";
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // helmet → world
  size_t frame = 0;
  auto emit = [&](const Eigen::Vector3d& omega_body) {
    const Eigen::Vector3d f = R.transpose() * Eigen::Vector3d(0, 0, kG0);  // −g in {H}
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%.5f", frame / kRate);
    csv << buf;
    for (const auto& a : truth.cal.accelerometers)
      csv << "," << a.sensitivity * a.axis.dot(f) + a.offset + kAccNoiseV * g(rng);
    for (const auto& c : truth.cal.gyroscopes)
      csv << ","
          << c.sensitivity * c.axis.dot(omega_body) + c.offset + kGyroNoiseV * g(rng);
    csv << "\n";
    ++frame;
  };
  csv.precision(10);
  for (int f = 0; f < 500; ++f) emit(Eigen::Vector3d::Zero());
  for (int k = 0; k < holds; ++k) {
    const Eigen::Vector3d axis =
        one_axis ? Eigen::Vector3d::UnitX()
                 : Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const double angle = (60.0 + 60.0 * uni(rng)) * kDegToRad;
    const int steps = 150;
    const Eigen::Vector3d omega = axis * angle / (steps / kRate);
    const Eigen::Matrix3d dR = Eigen::AngleAxisd(angle / steps, axis).toRotationMatrix();
    for (int f = 0; f < steps; ++f) {
      emit(omega);
      R = R * dR;
    }
    for (int f = 0; f < 200; ++f) emit(Eigen::Vector3d::Zero());
  }
  truth.holds = holds + 1;
  std::ofstream(dir / "helmet.yaml")
      << "accelerometers: [acc_1, acc_2, acc_3, acc_4, acc_5, acc_6]\n"
         "gyroscopes: [gyro_1, gyro_2, gyro_3]\n";
  std::ofstream(dir / "session.yaml") << "session: field\nhelmet: helmet.yaml\n"
                                         "gravity_mm_s2: 9810\ntrials:\n"
                                         "  - {kind: multipos, file: trial.csv}\n";
  return truth;
}

TEST(Multipos, RecoversTheTruthWithinThePredictedSigma) {
  const fs::path dir = NewDir("truth");
  const Truth truth = WriteSession(dir, 5, 16, false);
  StatusOr<SessionManifest> session = ReadSessionYaml((dir / "session.yaml").string());
  ASSERT_TRUE(session.ok()) << session.status().message();
  Warnings warnings;
  // The truth as the reference fixes the frame; it has no std, so the drift z-values are
  // the errors in units of the predicted σ.
  StatusOr<MultiposResult> r =
      CalibrateMultipos(*session, MultiposOptions(), &truth.cal, &warnings);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->holds.size(), truth.holds);
  ASSERT_EQ(r->calibration.gyroscopes.size(), 3u);
  const std::vector<ChannelDrift> d = CompareCalibrations(r->calibration, truth.cal);
  ASSERT_EQ(d.size(), 9u);
  // 9 channels × 3 quantities: |z| < 4.5 for all of them fails by chance with
  // probability < 27 · 7e-6 for Gaussian errors.
  for (const ChannelDrift& c : d) {
    EXPECT_LT(std::abs(c.z_sensitivity), 4.5) << c.channel;
    EXPECT_LT(std::abs(c.z_axis), 4.5) << c.channel;
    EXPECT_LT(std::abs(c.z_offset), 4.5) << c.channel;
    EXPECT_FALSE(c.flagged) << c.channel;
  }
  // Gravity carried by the gyros: exact turns, so only noise (≪ 1°).
  EXPECT_LT(r->gyro_angle_rms_deg, 0.2);
}

TEST(Multipos, DriftVerdictFlagsTheChannelChangedByOnePercentOnly) {
  const fs::path dir = NewDir("drift");
  // 27 quantities at 3σ: a false flag has probability ~7 % per seed for Gaussian
  // errors (seeds 6–15 gave one, on seed 6: gyro_3's S at 3.2σ); the seed is fixed.
  const Truth truth = WriteSession(dir, 7, 16, false);
  Calibration reference = truth.cal;
  reference.accelerometers[1].sensitivity *= 1.01;  // acc_2 "drifted" by 1 %
  StatusOr<SessionManifest> session = ReadSessionYaml((dir / "session.yaml").string());
  ASSERT_TRUE(session.ok());
  StatusOr<MultiposResult> r =
      CalibrateMultipos(*session, MultiposOptions(), &reference, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const ChannelDrift& c : CompareCalibrations(r->calibration, reference, 3.0))
    EXPECT_EQ(c.flagged, c.channel == "acc_2") << c.channel << " z_S " << c.z_sensitivity;
}

TEST(Multipos, RefusesHoldsAboutOneAxisNamingWhatIsUnobservable) {
  const fs::path dir = NewDir("one_axis");
  WriteSession(dir, 7, 16, true);
  StatusOr<SessionManifest> session = ReadSessionYaml((dir / "session.yaml").string());
  ASSERT_TRUE(session.ok());
  StatusOr<MultiposResult> r =
      CalibrateMultipos(*session, MultiposOptions(), nullptr, nullptr);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("two directions"), std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find("unobservable"), std::string::npos);
  EXPECT_NE(r.status().message().find("trial.csv"), std::string::npos);
}

// The real recording (tests/data/xsens/README.md): raw counts, 100 Hz host-stamped.
TEST(Multipos, CalibratesTheRealXsensRecording) {
  const fs::path dir = NewDir("xsens");
  std::ofstream(dir / "helmet.yaml") << "accelerometers: [acc_1, acc_2, acc_3]\n"
                                        "gyroscopes: [gyro_1, gyro_2, gyro_3]\n";
  std::ofstream(dir / "session.yaml")
      << "session: xsens\nhelmet: helmet.yaml\ngravity_mm_s2: 9817.44\ntrials:\n"
         "  - {kind: multipos, file: \""
      << SHCT_SOURCE_DIR << "/tests/data/xsens/xsens_multipos.csv\", unit: counts}\n";
  StatusOr<SessionManifest> session = ReadSessionYaml((dir / "session.yaml").string());
  ASSERT_TRUE(session.ok()) << session.status().message();
  Warnings warnings;
  StatusOr<MultiposResult> r =
      CalibrateMultipos(*session, MultiposOptions(), nullptr, &warnings);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const Warning& w : warnings)  // counts: no saturation warning (rails are volts)
    EXPECT_EQ(w.message.find("saturat"), std::string::npos) << w.message;
  // ~37 hand-placed holds after the rest period (README).
  EXPECT_GE(r->holds.size(), 36u);
  EXPECT_LE(r->holds.size(), 40u);
  EXPECT_GT(r->holds.front().hold.end_s, 45.0);  // the 50 s rest period, end detected

  // |a| − g independently of the calibration: an ideal triad (axes x, y, z, offsets at
  // mid-scale 32768, one scale making the rest period's |a| = g), over the same frames.
  const Calibration& c = r->calibration;
  {
    TrialReadOptions o;
    o.rail_low_v = -std::numeric_limits<double>::infinity();
    o.rail_high_v = std::numeric_limits<double>::infinity();
    StatusOr<Trial> t = ReadTrial(session->trials[0].file_path, o, nullptr);
    ASSERT_TRUE(t.ok());
    auto raw = [&](size_t f) -> Eigen::Vector3d {
      return Eigen::Vector3d(t->Column("acc_1")[f], t->Column("acc_2")[f],
                             t->Column("acc_3")[f]) -
             Eigen::Vector3d::Constant(32768.0);
    };
    const Hold& rest = r->holds.front().hold;
    double m = 0.0;
    for (size_t f = rest.start; f < rest.end; ++f) m += raw(f).norm();
    const double k = session->gravity_mm_s2 / (m / rest.frames());
    double ss = 0.0;
    size_t n = 0;
    for (const auto& h : r->holds)
      for (size_t f = h.hold.start; f < h.hold.end; ++f, ++n)
        ss += std::pow(k * raw(f).norm() - session->gravity_mm_s2, 2);
    const double ideal_rms = std::sqrt(ss / n);
    EXPECT_LT(r->norm_rms_mm_s2, 0.1 * ideal_rms) << "ideal triad " << ideal_rms;
    std::printf(
        "|a| - g rms: ideal triad %.1f mm/s², calibrated %.2f (within %.2f, hold "
        "means %.2f)\n",
        ideal_rms, r->norm_rms_mm_s2, r->norm_within_mm_s2, r->norm_hold_mm_s2);
  }
  // Axes near-orthogonal (a MEMS triad: within 2° of 90°).
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) {
      const double angle =
          std::acos(c.accelerometers[a].axis.dot(c.accelerometers[b].axis)) * kRadToDeg;
      EXPECT_NEAR(angle, 90.0, 2.0);
      const double gangle =
          std::acos(c.gyroscopes[a].axis.dot(c.gyroscopes[b].axis)) * kRadToDeg;
      // The raw gyro triad is less orthogonal (measured: 86.85° between gyro_2 and
      // gyro_3, each axis to ±0.07°): within 5°.
      EXPECT_NEAR(gangle, 90.0, 5.0);
    }
  // After calibration |a| − g is near the noise: the within-hold part is the sample
  // noise (~8 mm/s² for ~3.5 counts at 0.41 counts per mm/s²), the hold-mean part much
  // smaller than the ideal triad's error below.
  EXPECT_LT(r->norm_hold_mm_s2, 5.0);
  // Gyros: gravity carried from hold to hold by the integrated gyros agrees with the
  // accelerometers' to better than 1° rms (a 1 % scale error would give ~1° on 90°
  // turns).
  EXPECT_EQ(c.gyroscopes.size(), 3u);
  EXPECT_LT(r->gyro_angle_rms_deg, 1.0);
  // Sensitivities: the three gyros agree to 1 %, and lie within 30 % of the nominal
  // 6258 counts per rad/s imu_tk's example starts from (README).
  for (const auto& gy : c.gyroscopes) {
    EXPECT_NEAR(gy.sensitivity / c.gyroscopes[0].sensitivity, 1.0, 0.01);
    EXPECT_NEAR(gy.sensitivity / 6258.0, 1.0, 0.3);
  }
}

// FormatMultiposSummary: what `calibrate-static` prints before the calibration
// table, on a hand-made result.
TEST(FormatMultiposSummary, HoldsGaugeNormsAndGyrosWhenThereAreMoves) {
  MultiposResult r;
  for (int k = 0; k < 2; ++k) {
    MultiposHoldResidual h;
    h.gravity_dir = Eigen::Vector3d::UnitZ();
    h.hold.start_s = 0.5 + 7 * k;
    h.hold.end_s = 5.994 + 7 * k;
    h.hold.start = 50 + 700 * k;
    h.hold.end = h.hold.start + 550;
    r.holds.push_back(h);
  }
  r.gauge = "fixed by the channels";
  r.norm_rms_mm_s2 = 79.481;
  r.norm_within_mm_s2 = 79.43;
  r.norm_hold_mm_s2 = 2.834;
  r.initial_norm_rms_mm_s2 = 79.48;
  const std::string without = FormatMultiposSummary(r);
  EXPECT_EQ(without,
            "holds found: 2 (start s, end s, frames):\n"
            "   1      0.50      5.99     550\n"
            "   2      7.50     12.99     550\n"
            "frame: fixed by the channels\n"
            "|a| - g over the holds: 79.48 mm/s^2 rms (within holds 79.43, hold means "
            "2.83; linear initial guess 79.48)\n");
  r.gyro_moves = 1;
  r.gyro_angle_rms_deg = 0.0604;
  r.initial_gyro_angle_rms_deg = 0.0711;
  EXPECT_EQ(FormatMultiposSummary(r),
            without +
                "gyros: 1 moves, gravity carried by the gyros vs measured: 0.060 deg rms "
                "(initial 0.071 deg)\n");
}

}  // namespace
}  // namespace shct
