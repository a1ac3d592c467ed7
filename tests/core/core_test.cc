#include <gtest/gtest.h>

#include <cmath>

#include "core/session.h"
#include "core/status.h"
#include "core/trial.h"

namespace shct {
namespace {

TEST(Status, FormatsLocations) {
  EXPECT_EQ(InputError("a.csv", 3, 7, "expected a number").message(),
            "a.csv:3:7: expected a number");
  EXPECT_EQ(InputError("a.csv", 3, 0, "x").message(), "a.csv:3: x");
  EXPECT_EQ(InputError("a.csv", "empty file").message(), "a.csv: empty file");
  EXPECT_TRUE(Status::Ok().ok());
}

TEST(StatusOr, StatusMessageDoesNotDangle) {
  StatusOr<int> e = Status::Error("boom");
  const std::string& m = e.status().message();  // a reference into e, not a temporary
  EXPECT_EQ(m, "boom");
  StatusOr<int> v = 3;
  EXPECT_TRUE(v.ok());
  EXPECT_EQ(*v, 3);
}

TEST(ClassifyColumn, FollowsTheContractNames) {
  EXPECT_EQ(ClassifyColumn("t"), ColumnClass::kTime);
  EXPECT_EQ(ClassifyColumn("acc_12"), ColumnClass::kAccelerometer);
  EXPECT_EQ(ClassifyColumn("gyro_3"), ColumnClass::kGyroscope);
  EXPECT_EQ(ClassifyColumn("enc_1"), ColumnClass::kEncoder);
  EXPECT_EQ(ClassifyColumn("H1_x"), ColumnClass::kMarker);
  EXPECT_EQ(ClassifyColumn("CROSS_O_z"), ColumnClass::kMarker);
  EXPECT_EQ(ClassifyColumn("acc_"), ColumnClass::kOther);
  EXPECT_EQ(ClassifyColumn("acc_1b"), ColumnClass::kOther);
  EXPECT_EQ(ClassifyColumn("temperature"), ColumnClass::kOther);
}

TEST(Trial, MarkersFromTriples) {
  Trial t;
  t.SetColumn("t", {0.0, 0.01});
  t.SetColumn("H1_x", {1, 2});
  t.SetColumn("H1_y", {3, 4});
  t.SetColumn("H1_z", {5, NAN});
  t.SetColumn("H2_x", {0, 0});  // incomplete triple: not a marker
  EXPECT_EQ(t.MarkerNames(), std::vector<std::string>{"H1"});
  EXPECT_EQ(t.Marker("H1", 0), Eigen::Vector3d(1, 3, 5));
  EXPECT_TRUE(std::isnan(t.Marker("H1", 1).z()));
  EXPECT_EQ(t.frames(), 2u);
}

TEST(TrialKind, NamesRoundTrip) {
  for (TrialKind k : {TrialKind::kSoReference, TrialKind::kSoWand, TrialKind::kSoMotion,
                      TrialKind::kMp, TrialKind::kDpStatic, TrialKind::kDpDynamic,
                      TrialKind::kDpVerify, TrialKind::kRest}) {
    TrialKind back;
    ASSERT_TRUE(ParseTrialKind(TrialKindName(k), &back));
    EXPECT_EQ(back, k);
  }
  TrialKind k;
  EXPECT_FALSE(ParseTrialKind("dp_wobble", &k));
  EXPECT_TRUE(TrialKindNeedsRig(TrialKind::kMp));
  EXPECT_FALSE(TrialKindNeedsRig(TrialKind::kRest));
}

}  // namespace
}  // namespace shct
