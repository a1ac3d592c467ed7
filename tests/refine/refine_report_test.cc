// refine/refine.h TrialsWithRows: the trials a channel has residuals in, per session of
// the provenance, on a hand-made result.
#include <gtest/gtest.h>

#include <string>

#include "refine/refine.h"

namespace shct {
namespace {

TEST(TrialsWithRows, PerSessionTheFilesOfTheChannelOrNone) {
  RefineResult r;
  r.calibration.provenance = {{"sessions", {"S1", "S2"}}};
  r.residuals = {{"mp_x.csv", 0, "gyro_1", 10, 0, 0, 0},
                 {"mp_x.csv", 0, "acc_1", 10, 0, 0, 0},
                 {"dp_dynamic.csv", 0, "gyro_1", 10, 0, 0, 0},
                 {"rest.csv", 1, "acc_1", 10, 0, 0, 0}};
  EXPECT_EQ(TrialsWithRows(r, "gyro_1"), "S1: mp_x.csv, dp_dynamic.csv; S2: none");
  EXPECT_EQ(TrialsWithRows(r, "acc_1"), "S1: mp_x.csv; S2: rest.csv");
  EXPECT_EQ(TrialsWithRows(r, "acc_9"), "S1: none; S2: none");
  RefineResult none;  // a provenance without sessions
  none.calibration.provenance = nlohmann::ordered_json::object();
  EXPECT_EQ(TrialsWithRows(none, "acc_1"), "");
}

}  // namespace
}  // namespace shct
