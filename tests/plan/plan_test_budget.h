// The statistical component of one channel's σ in a calibration's provenance
// "uncertainty_budget" (core/uncertainty_budget.h), per parameter class of plan/ in
// that class's unit: what a plan's prediction states instead of estimating, read back
// from the calibration a command or refine reported. Shared by the plan tests.
#ifndef SHCT_TESTS_PLAN_PLAN_TEST_BUDGET_H_
#define SHCT_TESTS_PLAN_PLAN_TEST_BUDGET_H_

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/uncertainty_budget.h"
#include "plan/plan_prediction.h"

namespace shct::plan::testing_budget {

// NaN when the channel has no budget (or the quantity no statistical part).
inline double StatisticalSigma(const Calibration& c,
                               const std::string& ch,
                               ParameterClass k) {
  const std::vector<ChannelBudget> budgets = ProvenanceBudgets(c.provenance);
  const ChannelBudget* b = FindBudget(budgets, ch);
  if (b == nullptr) return NAN;
  auto stat = [&](const char* q) {
    const QuantityBudget* x = b->Find(q);
    return x ? x->Of(budget::kStatistical) : NAN;
  };
  switch (k) {
    case ParameterClass::kAccSensitivity:
      return stat(budget::kSensitivity) / c.FindAccelerometer(ch)->sensitivity;
    case ParameterClass::kGyroSensitivity:
      return stat(budget::kSensitivity) / c.FindGyroscope(ch)->sensitivity;
    case ParameterClass::kAccAxis:
    case ParameterClass::kGyroAxis:
      return stat(budget::kAxisDeg);
    case ParameterClass::kAccPosition:  // the worst coordinate
      return std::max({stat(budget::kPositionMm[0]), stat(budget::kPositionMm[1]),
                       stat(budget::kPositionMm[2])});
    default:
      return stat(budget::kOffset);
  }
}

}  // namespace shct::plan::testing_budget

#endif  // SHCT_TESTS_PLAN_PLAN_TEST_BUDGET_H_
