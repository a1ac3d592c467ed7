// The C3D campaign (`shct simulate --c3d`, sim/motion_capture.h) calibrates like the
// same data in CSV (CampaignOptions::so_format kC3dTableCsv: the very tables, same
// seed, same noise, written as CSV doubles), to the precision of the storage format.
//
// What the C3D files lose (sim/motion_capture.h):
//   - so_motion voltages: nothing (16-bit integers on the ADC's own 5 V / 2¹⁶ grid);
//   - so_motion and so_wand markers: 16-bit integers at max|x| / 32000 ≈ 0.04–0.045 mm
//     per count, i.e. at most a half step h ≈ 0.023 mm per coordinate and frame;
//   - so_reference markers: DEC floats, 2⁻²⁴ relative (≈ 1e-4 mm at 1.5 m).
// Bounds (worst case, no credit taken for the averaging over hundreds of frames):
//   - a site position is a wand tip mapped into {H} by the helmet-marker fit: the tip
//     is WAND_2 + tip/length·(WAND_2 − WAND_1), so its error ≤ (1 + 2·100/250)·h ≈
//     2.8·h, and the fit of 4 markers ~0.1 m apart adds ≤ ~2·h at a 0.2 m lever:
//     |Δp| ≤ 5·h ≈ 0.12 mm;
//   - a helmet pose in so_motion is off by ≤ 2·h / 0.1 m ≈ 5e-4 rad per frame, which
//     tilts the gravity each voltage is regressed on: |Δaxis| ≤ 5e-4 rad ≈ 0.03°,
//     |ΔS|/S ≤ 5e-4 (the cosine of the tilt, plus the same tilt's leakage), and
//     |ΔO| ≤ S·g₀·5e-4 ≈ 1e-5 V.
// The measured differences are far below these bounds (printed).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/units.h"
#include "records/session_yaml.h"
#include "sim/campaign.h"
#include "so/so_calibration.h"

namespace shct {
namespace {

std::string Simulate(sim::SoTrialFormat format, const std::string& name) {
  const std::string dir =
      ::testing::TempDir() + "/shct_c3d_" + name + "_" + std::to_string(::getpid());
  std::system(("rm -rf " + dir).c_str());
  sim::CampaignOptions o;
  o.seed = 11;
  o.duration_scale = 0.3;
  o.so_format = format;
  const Status s = sim::SimulateCampaign(o, dir, nullptr);
  EXPECT_TRUE(s.ok()) << s.message();
  return dir;
}

TEST(C3dCampaign, CalibratesLikeTheSameDataInCsv) {
  const std::string c3d_dir = Simulate(sim::SoTrialFormat::kC3d, "c3d");
  const std::string csv_dir = Simulate(sim::SoTrialFormat::kC3dTableCsv, "csv");
  StatusOr<SessionManifest> c3d = ReadSessionYaml(c3d_dir + "/session.yaml");
  StatusOr<SessionManifest> csv = ReadSessionYaml(csv_dir + "/session.yaml");
  ASSERT_TRUE(c3d.ok()) << c3d.status().message();
  ASSERT_TRUE(csv.ok()) << csv.status().message();
  // The C3D session really reads C3D files, with Vicon-like labels mapped by the helmet.
  ASSERT_EQ(c3d->TrialsOfKind(TrialKind::kSoMotion).front()->file, "so_motion.c3d");
  ASSERT_FALSE(c3d->helmet_description.channel_labels.empty());

  Warnings w1, w2;
  StatusOr<SoResult> a = CalibrateSo(*c3d, SoOptions(), &w1);
  StatusOr<SoResult> b = CalibrateSo(*csv, SoOptions(), &w2);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  const auto& ca = a->calibration.accelerometers;
  const auto& cb = b->calibration.accelerometers;
  ASSERT_EQ(ca.size(), cb.size());
  double max_ds = 0, max_axis = 0, max_do = 0, max_dp = 0;
  for (size_t i = 0; i < ca.size(); ++i) {
    ASSERT_EQ(ca[i].channel, cb[i].channel);
    max_ds = std::max(max_ds, std::fabs(ca[i].sensitivity / cb[i].sensitivity - 1.0));
    max_axis = std::max(max_axis, std::acos(std::min(1.0, ca[i].axis.dot(cb[i].axis))));
    max_do = std::max(max_do, std::fabs(ca[i].offset - cb[i].offset));
    max_dp = std::max(max_dp, (ca[i].position_mm - cb[i].position_mm).norm());
  }
  std::printf("C3D vs CSV: |dS/S| %.2e, axis %.2e deg, offset %.2e V, position %.2e mm\n",
              max_ds, max_axis * kRadToDeg, max_do, max_dp);
  EXPECT_LE(max_dp, 0.12);    // 5·h, h = 0.023 mm (header)
  EXPECT_LE(max_axis, 5e-4);  // rad
  EXPECT_LE(max_ds, 5e-4);
  EXPECT_LE(max_do, 1e-5);  // V
  std::system(("rm -rf " + c3d_dir + " " + csv_dir).c_str());
}

}  // namespace
}  // namespace shct
