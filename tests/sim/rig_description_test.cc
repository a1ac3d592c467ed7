// The simulator's rig descriptions (issue 18, sim/campaign.h "Rig descriptions"): the
// files state the nominal rig and the σ of NoiseOptions, the rig simulated differs
// by N(0, σ²) per parameter, truth.json records the true values, and the clock error
// moves the physics, not the stamps.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "core/units.h"
#include "models/geometry.h"
#include "records/calibration_json.h"
#include "records/rig_yaml.h"
#include "records/session_yaml.h"
#include "sim/campaign.h"
#include "tests/support/consistency.h"

namespace shct::sim {
namespace {

using testing_util::ZStatistics;

Campaign MustCreate(const CampaignOptions& options) {
  StatusOr<Campaign> c = Campaign::Create(options);
  EXPECT_TRUE(c.ok()) << c.status().message();
  return std::move(c).value();
}

TEST(SimRigDescription, FilesStateTheNominalRigAndTheSigma) {
  CampaignOptions o;
  o.duration_scale = 0.05;
  const Campaign c = MustCreate(o);
  const RigDescription nominal = MakeDpRig(o.truth);
  const RigDescription& file = c.dp_rig_file();
  ASSERT_EQ(file.joints.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(file.joints[k].axis, nominal.joints[k].axis);
    EXPECT_EQ(file.joints[k].point_mm, nominal.joints[k].point_mm);
    EXPECT_EQ(file.joints[k].zero_deg, nominal.joints[k].zero_deg);
    EXPECT_EQ(file.joints[k].axis_std_deg, o.noise.rig_axis_std_deg);
    EXPECT_EQ(file.joints[k].point_std_mm, o.noise.rig_point_std_mm);
    EXPECT_EQ(file.joints[k].zero_std_deg, o.noise.rig_zero_std_deg);
    ASSERT_TRUE(file.joints[k].resolution_deg.has_value());
    EXPECT_EQ(*file.joints[k].resolution_deg, o.noise.encoder_resolution_deg);
    // The rig simulated differs (default σ > 0), its axis still a unit vector.
    EXPECT_NE(c.dp_rig().joints[k].zero_deg, file.joints[k].zero_deg);
    EXPECT_NEAR(c.dp_rig().joints[k].axis.norm(), 1.0, 1e-15);
  }
  EXPECT_EQ(file.mount.rotation_std_deg, o.noise.rig_mount_rotation_std_deg);
  EXPECT_EQ(file.mount.origin_std_mm, o.noise.rig_mount_origin_std_mm);
  EXPECT_EQ(file.gravity_mm_s2, o.truth.gravity_mm_s2);
  EXPECT_EQ(file.gravity_std_mm_s2, o.noise.gravity_std_mm_s2);
  EXPECT_NE(c.true_gravity_mm_s2(), o.truth.gravity_mm_s2);
  EXPECT_NE(c.clock_error(), 0.0);

  // Written and read back: the stated rig; the session states the clock's σ; truth.json
  // the true rigs, g₀ and clock.
  const std::string dir =
      ::testing::TempDir() + "/shct_sim_rigs_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(SimulateCampaign(o, dir, nullptr).ok());
  StatusOr<RigDescription> dp = ReadRigYaml(dir + "/dp.yaml");
  ASSERT_TRUE(dp.ok()) << dp.status().message();
  EXPECT_EQ(dp->joints[1].zero_deg, nominal.joints[1].zero_deg);
  EXPECT_EQ(dp->joints[1].zero_std_deg, o.noise.rig_zero_std_deg);
  StatusOr<SessionManifest> m = ReadSessionYaml(dir + "/session.yaml");
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_EQ(m->sample_rate_std_ppm, o.noise.sample_rate_std_ppm);
  StatusOr<Calibration> truth = ReadCalibrationJson(dir + "/truth.json");
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  const nlohmann::ordered_json& rigs = truth->provenance["rigs"];
  EXPECT_EQ(rigs["dp.yaml"]["joints"][1]["zero_deg"].get<double>(),
            c.dp_rig().joints[1].zero_deg);
  EXPECT_EQ(rigs["mp_y.yaml"]["mount"]["origin_mm"][2].get<double>(),
            c.mp_y_rig().mount.origin_mm.z());
  EXPECT_EQ(truth->gravity_mm_s2, c.true_gravity_mm_s2());
  EXPECT_DOUBLE_EQ(truth->provenance["sample_rate_error_ppm"].get<double>(),
                   1e6 * c.clock_error());
  std::filesystem::remove_all(dir);
}

// exact_descriptions (issue 22): the σ still stated, nothing applied; the helmet the
// same campaign draws is unchanged (the streams are).
TEST(SimRigDescription, ExactDescriptionsStateTheSigmaButDrawNothing) {
  CampaignOptions o;
  o.seed = 3;
  const Campaign drawn = MustCreate(o);
  o.exact_descriptions = true;
  const Campaign c = MustCreate(o);
  for (const auto& [file, rig] : {std::pair{&c.mp_x_rig_file(), &c.mp_x_rig()},
                                  {&c.mp_y_rig_file(), &c.mp_y_rig()},
                                  {&c.dp_rig_file(), &c.dp_rig()}}) {
    for (size_t k = 0; k < file->joints.size(); ++k) {
      EXPECT_EQ(rig->joints[k].zero_deg, file->joints[k].zero_deg);
      EXPECT_EQ(rig->joints[k].point_mm, file->joints[k].point_mm);
      EXPECT_EQ(rig->joints[k].axis, file->joints[k].axis);
      EXPECT_EQ(file->joints[k].zero_std_deg, o.noise.rig_zero_std_deg);
    }
    EXPECT_EQ(rig->mount.origin_mm, file->mount.origin_mm);
    EXPECT_EQ(file->mount.origin_std_mm, o.noise.rig_mount_origin_std_mm);
  }
  EXPECT_EQ(c.true_gravity_mm_s2(), o.truth.gravity_mm_s2);
  EXPECT_NE(drawn.true_gravity_mm_s2(), o.truth.gravity_mm_s2);
  EXPECT_EQ(c.clock_error(), 0.0);
  EXPECT_EQ(c.true_tip_mm(0), o.truth.tip_mm);
  EXPECT_EQ(c.helmet().accelerometers[0].sensitivity,
            drawn.helmet().accelerometers[0].sensitivity);
}

TEST(SimRigDescription, ErrorsAreDrawnWithTheStatedSigma) {
  // Over 150 campaigns (no trial simulated: Create only), true − stated divided by the
  // stated σ, per parameter kind, pooled over the rigs: N(0, 1), from both sides.
  ZStatistics zero, point, tilt, rotation, origin, gravity, clock;
  for (uint64_t seed = 1; seed <= 150; ++seed) {
    CampaignOptions o;
    o.seed = seed;
    o.noise.rig_point_std_mm = o.noise.rig_mount_origin_std_mm = kRigLengthStdMm;
    const Campaign c = MustCreate(o);
    const NoiseOptions& n = o.noise;
    for (const auto& [file, rig] : {std::pair{&c.mp_x_rig_file(), &c.mp_x_rig()},
                                    {&c.mp_y_rig_file(), &c.mp_y_rig()},
                                    {&c.dp_rig_file(), &c.dp_rig()}}) {
      for (size_t k = 0; k < file->joints.size(); ++k) {
        const RevoluteJoint &s = file->joints[k], &t = rig->joints[k];
        zero.Add(t.zero_deg - s.zero_deg, n.rig_zero_std_deg);
        for (int i = 0; i < 3; ++i)
          point.Add(t.point_mm[i] - s.point_mm[i], n.rig_point_std_mm);
        // The tilt: a 2-D angle, E[angle²] = 2σ².
        tilt.Add(AngleBetweenDeg(t.axis, s.axis), std::sqrt(2.0) * n.rig_axis_std_deg);
      }
      const Eigen::AngleAxisd d(rig->mount.rotation * file->mount.rotation.transpose());
      rotation.Add(d.angle() * kRadToDeg, std::sqrt(3.0) * n.rig_mount_rotation_std_deg);
      for (int i = 0; i < 3; ++i)
        origin.Add(rig->mount.origin_mm[i] - file->mount.origin_mm[i],
                   n.rig_mount_origin_std_mm);
    }
    gravity.Add(c.true_gravity_mm_s2() - o.truth.gravity_mm_s2, n.gravity_std_mm_s2);
    clock.Add(1e6 * c.clock_error(), n.sample_rate_std_ppm);
  }
  for (const auto& [name, z] : {std::pair<const char*, ZStatistics*>{"zero", &zero},
                                {"point", &point},
                                {"tilt", &tilt},
                                {"rotation", &rotation},
                                {"origin", &origin},
                                {"gravity", &gravity},
                                {"clock", &clock}}) {
    EXPECT_TRUE(z->InBand(1e-3)) << name << ": " << z->Text();
    EXPECT_TRUE(z->BandFailsWhenScaled(1e-3)) << name << ": " << z->Text();
  }
}

TEST(SimRigDescription, TheClockErrorMovesThePhysicsNotTheStamps) {
  CampaignOptions o;
  o.duration_scale = 0.05;
  o.noise = NoiseOptions::NoiseFree();
  o.noise.sample_rate_std_ppm = 1000.0;  // a draw of ~1e-3
  const Campaign c = MustCreate(o);
  const double eps = c.clock_error();
  ASSERT_GT(std::abs(eps), 1e-5);
  const PlannedTrial planned = c.FindTrial(0, "dp_dynamic.csv");
  const SimulatedTrial sim = c.Simulate(planned);
  const std::vector<double>& t = sim.trial.Column("t");
  const std::vector<double>& enc = sim.trial.Column("enc_1");
  const EncoderTrack& e = planned.plan.encoders[0];
  for (size_t k : {size_t{0}, size_t{1000}, size_t{2500}}) {
    EXPECT_DOUBLE_EQ(t[k], static_cast<double>(k) / planned.plan.rate_hz);
    const double t_true = static_cast<double>(k) / (planned.plan.rate_hz * (1.0 + eps));
    EXPECT_NEAR(enc[k], e.angle(t_true) * kRadToDeg + e.zero_deg, 1e-9) << k;
  }
}

}  // namespace
}  // namespace shct::sim
