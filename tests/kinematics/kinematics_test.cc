#include "kinematics/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "models/geometry.h"

namespace shct {
namespace {

constexpr double kG = 9810.0;

// A helmet like the simulator's default (SPEC §3): 4 triaxial sites and 8 single-axis
// ones on a head-sized shell, sensitivities and offsets spread, axes tilted.
Calibration SyntheticHelmet(int accelerometers = 20) {
  using V = Eigen::Vector3d;
  const std::vector<std::pair<V, V>> elements = {
      {V(0, 0, 115), V(1, 0, 0)},       {V(2, 1, 114), V(0, 1, 0)},
      {V(-1, 2, 116), V(0, 0, 1)},      {V(98, 0, 45), V(1, 0.02, 0)},
      {V(97, 2, 46), V(0, 1, 0.03)},    {V(99, -1, 44), V(0.01, 0, 1)},
      {V(-15, 95, 50), V(1, 0, 0)},     {V(-14, 96, 49), V(0, 1, 0)},
      {V(-16, 94, 51), V(0, 0, 1)},     {V(-15, -95, 50), V(1, 0, 0)},
      {V(-13, -96, 52), V(0, 1, 0)},    {V(-16, -94, 48), V(0, 0, 1)},
      {V(-105, 0, 35), V(0, 1, 0.3)},   {V(62, 62, 75), V(-1, 1, 0)},
      {V(62, -62, 75), V(1, 1, 0.5)},   {V(-62, 62, 75), V(0, 0.4, 1)},
      {V(-62, -62, 75), V(1, 0, 0.6)},  {V(85, 45, -15), V(0.3, 0, 1)},
      {V(-75, 50, -20), V(1, -0.5, 0)}, {V(5, -100, -15), V(1, 0, 1)},
  };
  Calibration c;
  for (int i = 0; i < accelerometers; ++i) {
    AccelerometerCalibration a;
    a.channel = "acc_" + std::to_string(i + 1);
    a.sensitivity = 2.04e-6 * (1.0 + 0.01 * ((i * 7) % 5 - 2));
    a.axis = elements[i % elements.size()].second.normalized();
    a.offset = 2.5 + 0.01 * ((i * 3) % 7 - 3);
    a.position_mm = elements[i % elements.size()].first;
    c.accelerometers.push_back(a);
  }
  const V gyro_axes[3] = {V(1, 0.01, -0.005).normalized(),
                          V(-0.008, 1, 0.01).normalized(),
                          V(0.004, -0.01, 1).normalized()};
  for (int j = 0; j < 3; ++j) {
    GyroscopeCalibration g;
    g.channel = "gyro_" + std::to_string(j + 1);
    g.sensitivity = 0.076 * (1.0 + 0.01 * (j - 1));
    g.axis = gyro_axes[j];
    g.offset = 2.5 - 0.02 * j;
    c.gyroscopes.push_back(g);
  }
  return c;
}

struct Motion {
  Eigen::Vector3d w, wdot, a;  // ω rad/s, ω̇ rad/s², a₀ − g mm/s², {H}
};

// SPEC §3 forward model: V_i = S_i n_iᵀ (a₀ − g + W r_i) + O_i, V_j = S_j n_jᵀ ω + O_j.
void Voltages(const Calibration& c,
              const Motion& m,
              std::vector<double>* acc,
              std::vector<double>* gyro) {
  const Eigen::Matrix3d W = Skew(m.wdot) + Skew(m.w) * Skew(m.w);
  acc->clear();
  gyro->clear();
  for (const auto& a : c.accelerometers) {
    acc->push_back(a.sensitivity * a.axis.dot(m.a + W * a.position_mm) + a.offset);
  }
  for (const auto& g : c.gyroscopes)
    gyro->push_back(g.sensitivity * g.axis.dot(m.w) + g.offset);
}

// A still trial in attitude `gravity_dir` (unit direction of g in {H}).
Trial RestTrial(const Calibration& c,
                const Eigen::Vector3d& gravity_dir,
                int frames = 10) {
  Motion still{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), -kG * gravity_dir};
  std::vector<double> acc, gyro;
  Voltages(c, still, &acc, &gyro);
  Trial t;
  t.path = "rest.csv";
  std::vector<double> time(frames);
  for (int f = 0; f < frames; ++f) time[f] = f * 1e-3;
  t.SetColumn("t", time);
  for (size_t i = 0; i < acc.size(); ++i) {
    t.SetColumn(c.accelerometers[i].channel, std::vector<double>(frames, acc[i]));
  }
  for (size_t j = 0; j < gyro.size(); ++j) {
    t.SetColumn(c.gyroscopes[j].channel, std::vector<double>(frames, gyro[j]));
  }
  t.sample_rate_hz = 1000.0;
  return t;
}

TEST(HelmetKinematicsTest, RecoversKnownRigidMotionExactly) {
  const Calibration c = SyntheticHelmet();
  const Eigen::Vector3d upright(0, 0, -1);
  StatusOr<HelmetKinematics> kin =
      HelmetKinematics::Create(c, RestTrial(c, upright), upright);
  ASSERT_TRUE(kin.ok()) << kin.status().message();
  // Offsets from the rest trial (eq. 27, 29) are the calibration's own here.
  for (size_t i = 0; i < c.accelerometers.size(); ++i) {
    EXPECT_NEAR(kin->accelerometer_offsets()[i], c.accelerometers[i].offset, 1e-12);
  }
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    Motion m;
    m.w = 5.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));       // rad/s
    m.wdot = 200.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));  // rad/s²
    m.a = 3e4 * Eigen::Vector3d(u(rng), u(rng), u(rng));       // mm/s²
    std::vector<double> acc, gyro;
    Voltages(c, m, &acc, &gyro);
    Eigen::Matrix3d W;
    const KinematicsSample s = kin->ApplyWithW(0.25, acc.data(), gyro.data(), &W);
    EXPECT_EQ(s.t, 0.25);
    // Noise-free: only round-off. The voltages are ~2.5 V, the signal (V − O) ≥ ~1e-3 V,
    // so ε·2.5/1e-3 ≈ 1e-12 relative, times κ(M) ≈ 10: 1e-9 of each quantity's scale.
    EXPECT_LT((s.wdot - m.wdot).norm(), 1e-9 * 200.0 + 1e-9 * 3e4 / 100.0);
    EXPECT_LT((s.a - m.a).norm(), 1e-9 * 3e4 + 1e-9 * 200.0 * 100.0);
    EXPECT_LT((s.w - m.w).norm(), 1e-10 * 5.0);
    // W's symmetric part is F(ω)² (the consistency check of the header).
    const Eigen::Matrix3d sym = 0.5 * (W + W.transpose());
    const Eigen::Matrix3d F2 = Skew(m.w) * Skew(m.w);
    EXPECT_LT((sym - F2).norm(), 1e-6 * (25.0 + 200.0));
  }
}

TEST(HelmetKinematicsTest, StillHelmetGivesMinusGravity) {
  const Calibration c = SyntheticHelmet();
  const Eigen::Vector3d upright(0, 0, -1);
  StatusOr<HelmetKinematics> kin =
      HelmetKinematics::Create(c, RestTrial(c, upright), upright);
  ASSERT_TRUE(kin.ok());
  // Tilted 90° (nose down: g along +x of {H}): a₀ − g = −g = (−g₀, 0, 0), nothing turns.
  std::vector<double> acc, gyro;
  Voltages(c,
           {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d(-kG, 0, 0)},
           &acc, &gyro);
  const KinematicsSample s = kin->Apply(0.0, acc.data(), gyro.data());
  EXPECT_NEAR(s.a.x(), -kG, 1e-7 * kG);  // round-off, as above
  EXPECT_NEAR(s.a.y(), 0.0, 1e-7 * kG);
  EXPECT_NEAR(s.a.z(), 0.0, 1e-7 * kG);
  EXPECT_LT(s.wdot.norm(), 1e-7);
  EXPECT_LT(s.w.norm(), 1e-12);
}

TEST(HelmetKinematicsTest, RestInAnotherAttitudeGivesTheSameOffsets) {
  // Offsets drift: shift every one, rest on the right side (g along +y of {H}).
  Calibration c = SyntheticHelmet();
  Calibration drifted = c;
  for (auto& a : drifted.accelerometers) a.offset += 0.013;
  for (auto& g : drifted.gyroscopes) g.offset -= 0.007;
  const Eigen::Vector3d side(0, 1, 0);
  StatusOr<HelmetKinematics> kin =
      HelmetKinematics::Create(c, RestTrial(drifted, side), side);
  ASSERT_TRUE(kin.ok()) << kin.status().message();
  for (size_t i = 0; i < c.accelerometers.size(); ++i) {
    EXPECT_NEAR(kin->accelerometer_offsets()[i], drifted.accelerometers[i].offset, 1e-12);
  }
  for (size_t j = 0; j < c.gyroscopes.size(); ++j) {
    EXPECT_NEAR(kin->gyroscope_offsets()[j], drifted.gyroscopes[j].offset, 1e-15);
  }
}

TEST(HelmetKinematicsTest, RefusesTooFewChannels) {
  const Calibration c = SyntheticHelmet(11);
  const Eigen::Vector3d up(0, 0, -1);
  StatusOr<HelmetKinematics> kin = HelmetKinematics::Create(c, RestTrial(c, up), up);
  ASSERT_FALSE(kin.ok());
  EXPECT_NE(kin.status().message().find("11 accelerometers"), std::string::npos)
      << kin.status().message();
  EXPECT_NE(kin.status().message().find("12"), std::string::npos);
}

TEST(HelmetKinematicsTest, RefusesCollinearPositions) {
  // 20 channels with varied axes but every position on the line x = z = 0: W u = 0 with
  // a₀ − g = −W c is invisible (rank ≤ 6).
  Calibration c = SyntheticHelmet();
  for (size_t i = 0; i < c.accelerometers.size(); ++i) {
    c.accelerometers[i].position_mm = Eigen::Vector3d(0, -100.0 + 10.0 * i, 0);
  }
  const Eigen::Vector3d up(0, 0, -1);
  StatusOr<HelmetKinematics> kin = HelmetKinematics::Create(c, RestTrial(c, up), up);
  ASSERT_FALSE(kin.ok());
  EXPECT_NE(kin.status().message().find("rank 12"), std::string::npos)
      << kin.status().message();
}

TEST(HelmetKinematicsTest, RefusesBadGyrosGravityAndMissingChannels) {
  const Eigen::Vector3d up(0, 0, -1);
  {
    Calibration c = SyntheticHelmet();
    c.gyroscopes.clear();
    StatusOr<HelmetKinematics> kin = HelmetKinematics::Create(c, RestTrial(c, up), up);
    ASSERT_FALSE(kin.ok());
    EXPECT_NE(kin.status().message().find("no gyroscopes"), std::string::npos);
  }
  {
    Calibration c = SyntheticHelmet();
    c.gyroscopes[2].axis = c.gyroscopes[0].axis;  // two parallel gyros: rank 2
    StatusOr<HelmetKinematics> kin = HelmetKinematics::Create(c, RestTrial(c, up), up);
    ASSERT_FALSE(kin.ok());
    EXPECT_NE(kin.status().message().find("gyroscope axes"), std::string::npos);
  }
  {
    const Calibration c = SyntheticHelmet();
    StatusOr<HelmetKinematics> kin =
        HelmetKinematics::Create(c, RestTrial(c, up), Eigen::Vector3d(0, 0, -9.81));
    ASSERT_FALSE(kin.ok());
    EXPECT_NE(kin.status().message().find("unit vector"), std::string::npos);
  }
  {
    const Calibration c = SyntheticHelmet();
    Trial rest = RestTrial(c, up);
    const int k = rest.ColumnIndex("acc_7");
    rest.names.erase(rest.names.begin() + k);
    rest.columns.erase(rest.columns.begin() + k);
    StatusOr<HelmetKinematics> kin = HelmetKinematics::Create(c, rest, up);
    ASSERT_FALSE(kin.ok());
    EXPECT_EQ(kin.status().message().rfind("rest.csv: no column 'acc_7'", 0), 0u)
        << kin.status().message();
  }
}

class KinematicsFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "kinematics_file_test_" +
           std::to_string(reinterpret_cast<uintptr_t>(this));
    ASSERT_EQ(std::system(("mkdir -p " + dir_).c_str()), 0);
  }
  void TearDown() override { std::system(("rm -rf " + dir_).c_str()); }
  std::string dir_;
};

TEST_F(KinematicsFileTest, StreamsTrialToKinematicsCsv) {
  const Calibration c = SyntheticHelmet();
  const Eigen::Vector3d up(0, 0, -1);
  Trial rest = RestTrial(c, up, 200);  // ≥ 100 frames: a shorter rest is refused
  ASSERT_TRUE(WriteTrialCsv(dir_ + "/rest.csv", rest).ok());
  // A spinning, accelerating helmet, 1.5 chunks long (so a chunk boundary is crossed),
  // columns shuffled (gyros first, accelerometers reversed) and an extra column.
  const size_t frames = kKinematicsChunkFrames * 3 / 2;
  std::vector<Motion> motion(frames);
  Trial trial;
  std::vector<std::vector<double>> acc_cols(20, std::vector<double>(frames)),
      gyro_cols(3, std::vector<double>(frames));
  std::vector<double> t(frames), extra(frames, 1.0);
  for (size_t f = 0; f < frames; ++f) {
    t[f] = 1e-3 * f;
    const double s = std::sin(2.0 * t[f]), co = std::cos(3.0 * t[f]);
    motion[f] = {Eigen::Vector3d(2 * s, -co, 0.5), Eigen::Vector3d(30 * co, 10 * s, -5),
                 Eigen::Vector3d(1000 * s, 200 * co, kG + 500 * s * co)};
    std::vector<double> acc, gyro;
    Voltages(c, motion[f], &acc, &gyro);
    for (int i = 0; i < 20; ++i) acc_cols[i][f] = acc[i];
    for (int j = 0; j < 3; ++j) gyro_cols[j][f] = gyro[j];
  }
  trial.SetColumn("t", t);
  for (int j = 0; j < 3; ++j)
    trial.SetColumn("gyro_" + std::to_string(j + 1), gyro_cols[j]);
  trial.SetColumn("enc_1", extra);
  for (int i = 19; i >= 0; --i)
    trial.SetColumn("acc_" + std::to_string(i + 1), acc_cols[i]);
  ASSERT_TRUE(WriteTrialCsv(dir_ + "/trial.csv", trial).ok());

  Warnings warnings;
  const Status st = ComputeKinematicsFile(c, dir_ + "/rest.csv", up, dir_ + "/trial.csv",
                                          dir_ + "/K.csv", &warnings);
  ASSERT_TRUE(st.ok()) << st.message();
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(dir_ + "/K.csv");
  ASSERT_TRUE(k.ok()) << k.status().message();
  ASSERT_EQ(k->size(), frames);
  for (size_t f = 0; f < frames; f += 997) {
    EXPECT_DOUBLE_EQ((*k)[f].t, t[f]);
    // Round-off (see RecoversKnownRigidMotionExactly: < 1e-6, 1e-5, 1e-9) plus the
    // streamed output's fixed decimals (io/kinematics_csv.h: half a unit of 1e-4 rad/s²,
    // 1e-3 mm/s², 1e-7 rad/s per component, √3 of it for the norm).
    const double r3 = std::sqrt(3.0);
    EXPECT_LT(((*k)[f].wdot - motion[f].wdot).norm(), r3 * 0.5e-4 + 1e-6) << f;
    EXPECT_LT(((*k)[f].a - motion[f].a).norm(), r3 * 0.5e-3 + 1e-5) << f;
    EXPECT_LT(((*k)[f].w - motion[f].w).norm(), r3 * 0.5e-7 + 1e-9) << f;
  }
}

TEST_F(KinematicsFileTest, WritesNothingOnError) {
  const Calibration c = SyntheticHelmet();
  const Eigen::Vector3d up(0, 0, -1);
  Trial rest = RestTrial(c, up, 200);  // ≥ 100 frames (health/rest_check.h)
  ASSERT_TRUE(WriteTrialCsv(dir_ + "/rest.csv", rest).ok());
  // The trial lacks gyro_3: refused before anything is written.
  Trial trial = rest;
  const int k = trial.ColumnIndex("gyro_3");
  trial.names.erase(trial.names.begin() + k);
  trial.columns.erase(trial.columns.begin() + k);
  ASSERT_TRUE(WriteTrialCsv(dir_ + "/trial.csv", trial).ok());
  const std::string out = dir_ + "/K.csv";
  Status st =
      ComputeKinematicsFile(c, dir_ + "/rest.csv", up, dir_ + "/trial.csv", out, nullptr);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("trial.csv"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("gyro_3"), std::string::npos) << st.message();
  EXPECT_EQ(std::fopen(out.c_str(), "r"), nullptr);
  // A bad number on a late line of the trial: the error names the line, and the rows
  // already computed are not left behind.
  std::string text = "t";
  for (const auto& n : rest.names) {
    if (n != "t") text += "," + n;
  }
  text += "\n";
  for (int f = 0; f < 40; ++f) {
    text += std::to_string(f * 1e-3);
    for (size_t col = 0; col < rest.names.size(); ++col) {
      if (rest.names[col] == "t") continue;
      text += "," + (f == 37 && col == 3 ? std::string("x1")
                                         : std::to_string(rest.columns[col][f]));
    }
    text += "\n";
  }
  FILE* fp = std::fopen((dir_ + "/bad.csv").c_str(), "w");
  std::fputs(text.c_str(), fp);
  std::fclose(fp);
  st = ComputeKinematicsFile(c, dir_ + "/rest.csv", up, dir_ + "/bad.csv", out, nullptr);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("bad.csv:39:"), std::string::npos) << st.message();
  EXPECT_EQ(std::fopen(out.c_str(), "r"), nullptr);
}

}  // namespace
}  // namespace shct
