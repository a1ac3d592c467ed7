// The plan section of `shct report` (report/plan_section.h): predicted σ against the
// calibration's statistical σ, on hand-made values.
#include "report/plan_section.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/uncertainty_budget.h"

namespace shct {
namespace {

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            (name + std::to_string(::getpid()) + ".json"))
                               .string();
  std::ofstream(path) << text;
  return path;
}

TEST(PlanSection, RatioOfObtainedStatisticalToPredicted) {
  const std::string path =
      WriteTemp("shct_plan_section_",
                R"({"format": "shct-plan-prediction/1", "plan": "lab.yaml", "channels": {
          "acc_1": {"sensitivity_rel": 1e-4, "axis_deg": 0.01, "offset": 2e-6,
                    "position_mm": [0.1, 0.2, 0.4]},
          "gyro_1": {"sensitivity_rel": 2e-5, "axis_deg": 0.002, "offset": 1e-6}}})");
  Calibration c;
  AccelerometerCalibration a;
  a.channel = "acc_1";
  a.sensitivity = 2e-6;
  a.std = AccelerometerStd{2.2e-10, 0.011, 2e-6, Eigen::Vector3d(0.1, 0.2, 0.5)};
  c.accelerometers.push_back(a);
  GyroscopeCalibration g;
  g.channel = "gyro_1";
  g.sensitivity = 0.08;
  g.std = GyroscopeStd{5e-6, 0.004, 1e-6};  // with a rig part: its std is larger
  c.gyroscopes.push_back(g);
  ChannelBudget ba = StatisticalBudget(a, true);
  ChannelBudget bg = StatisticalBudget(g);
  bg[budget::kSensitivity] = QuantityBudget();
  bg[budget::kSensitivity].Add(budget::kStatistical, 1.6e-6);  // 2e-5 of S
  bg[budget::kSensitivity].Add(budget::kRigGeometry, 4.7e-6);
  c.provenance[kUncertaintyBudgetKey] = BudgetJson({ba, bg});
  StatusOr<nlohmann::ordered_json> s = PlanSection(path, c);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ((*s)["obtained"], "statistical");
  std::map<std::string, double> ratio;
  for (const auto& r : (*s)["rows"])
    ratio[r["channel"].get<std::string>() + " " + r["quantity"].get<std::string>()] =
        r["ratio"].get<double>();
  EXPECT_NEAR(ratio["acc_1 acc_sensitivity_rel"], 1.1, 1e-12);  // 2.2e-10 / 2e-6 / 1e-4
  EXPECT_NEAR(ratio["acc_1 acc_axis_deg"], 1.1, 1e-12);
  EXPECT_NEAR(ratio["acc_1 position_z_mm"], 1.25, 1e-12);
  EXPECT_NEAR(ratio["gyro_1 gyro_sensitivity_rel"], 1.0, 1e-12);  // the rig part left out
  std::filesystem::remove(path);
  const std::string bad = WriteTemp("shct_plan_section_bad_", R"({"format": "x"})");
  StatusOr<nlohmann::ordered_json> b = PlanSection(bad, c);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().message().rfind(bad + ": not a plan prediction", 0), 0u);
  std::filesystem::remove(bad);
}

}  // namespace
}  // namespace shct
