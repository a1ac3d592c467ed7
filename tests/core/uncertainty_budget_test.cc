#include "core/uncertainty_budget.h"

#include <gtest/gtest.h>

#include <cmath>

namespace shct {
namespace {

TEST(UncertaintyBudget, TotalIsRootSumOfSquaresAndSameNameCombines) {
  QuantityBudget q;
  q.Add(budget::kStatistical, 3.0);
  q.Add(budget::kElementLocation, 4.0);
  EXPECT_DOUBLE_EQ(q.Sigma(), 5.0);  // 3-4-5 by hand
  EXPECT_EQ(q.Dominant(), budget::kElementLocation);
  q.Add(budget::kStatistical, 4.0);  // sqrt(9 + 16) = 5
  EXPECT_DOUBLE_EQ(q.Of(budget::kStatistical), 5.0);
  EXPECT_DOUBLE_EQ(q.Sigma(), std::sqrt(41.0));
  EXPECT_EQ(q.Of(budget::kGravity), 0.0);
}

TEST(UncertaintyBudget, JsonRoundTripKeepsChannelsQuantitiesAndOrder) {
  ChannelBudget a;
  a.channel = "acc_1";
  a[budget::kSensitivity].Add(budget::kStatistical, 1e-9);
  a[budget::kSensitivity].Add(budget::kSoPositions, 2e-9);
  a[budget::kPositionMm[0]].Add(budget::kElementLocation, 2.0);
  const nlohmann::ordered_json j = BudgetJson({a});
  EXPECT_DOUBLE_EQ(j["acc_1"]["sensitivity"]["so_positions"].get<double>(), 2e-9);
  const std::vector<ChannelBudget> back = BudgetFromJson(j);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].channel, "acc_1");
  ASSERT_EQ(back[0].quantities.size(), 2u);
  EXPECT_EQ(back[0].quantities[0].first, "sensitivity");
  EXPECT_DOUBLE_EQ(back[0].Find("sensitivity")->Sigma(), std::sqrt(5.0) * 1e-9);
  EXPECT_EQ(back[0].Find("offset"), nullptr);
}

TEST(UncertaintyBudget, MalformedJsonEntriesAreSkipped) {
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(
      R"({"acc_1": {"sensitivity": {"statistical": -1, "gravity": "x", "tip_length": 2}},
          "acc_2": 3})");
  const std::vector<ChannelBudget> back = BudgetFromJson(j);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_DOUBLE_EQ(back[0].Find("sensitivity")->Sigma(), 2.0);
}

}  // namespace
}  // namespace shct
