// `shct convert`, `shct inspect --trial=X.c3d` and `shct simulate --c3d` on the real
// binary. Expected values: tests/data/c3d/README.md (decode_c3d.py, an independent
// decoder).

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "io/trial_csv.h"
#include "tests/apps/cli_util.h"

namespace shct {
namespace {

using testing_util::FileExists;
using testing_util::FreshDir;
using testing_util::RunShct;

std::string Data(const std::string& name) {
  return std::string(SHCT_SOURCE_DIR) + "/tests/data/c3d/" + name;
}

TEST(C3dCli, ConvertWritesTheSpecCsv) {
  const std::string dir = FreshDir("c3d_convert");
  const auto r =
      RunShct("convert --trial=" + Data("Vicon.c3d") + " --out=" + dir + "/v.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  StatusOr<Trial> t = ReadTrialCsv(dir + "/v.csv", {}, nullptr);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t->frames(), 11600u);  // 580 frames × 20 analog samples
  EXPECT_DOUBLE_EQ(t->sample_rate_hz, 2000.0);
  EXPECT_EQ(t->Column("boite:gauche_ext_x")[0], 44.16278839111328);  // exact round trip
  EXPECT_EQ(t->Column("Voltage.1")[0], -0.022051572799682617);
  EXPECT_TRUE(std::isnan(t->Column("boite:gauche_ext_x")[206 * 20]));  // invalid point
  // A file that is no trial: one line, nothing written.
  const auto bad =
      RunShct("convert --trial=" + Data("README.md") + " --out=" + dir + "/x.csv");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("README.md: expected a trial file"), std::string::npos)
      << bad.err;
  EXPECT_FALSE(FileExists(dir + "/x.csv"));
}

TEST(C3dCli, InspectDescribesAC3dFile) {
  const auto r = RunShct("inspect --trial=" + Data("Optotrak.c3d"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* s : {"points 54 at 30 Hz, 29 frames", "1149 declared", "Marker_52",
                        "100.0 %", "declares 1149 frames"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  }
  const auto q = RunShct("inspect --trial=" + Data("Qualisys.c3d"));
  ASSERT_EQ(q.exit_code, 0) << q.err;
  for (const char* s :
       {"analog 69 channels at 2000 Hz", "first frame 705", "Nmm", "not a voltage"}) {
    EXPECT_NE(q.out.find(s), std::string::npos) << s;
  }
}

TEST(C3dCli, SimulateC3dCampaignIsValid) {
  const std::string dir = FreshDir("c3d_sim");
  const auto r = RunShct("simulate --c3d --quiet --duration_scale=0.1 --out=" + dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(FileExists(dir + "/so_motion.c3d"));
  const auto i = RunShct("inspect --session=" + dir + "/session.yaml");
  EXPECT_EQ(i.exit_code, 0) << i.out << i.err;
  EXPECT_NE(i.out.find("processor DEC"), std::string::npos);
  EXPECT_NE(i.out.find("16-bit integer"), std::string::npos);
  const auto so = RunShct("calibrate-so --quiet --session=" + dir +
                          "/session.yaml --out=" + dir + "/A_so.json");
  EXPECT_EQ(so.exit_code, 0) << so.err;
}

}  // namespace
}  // namespace shct
