// refine/refine: every number of the refined calibration is the same, to the byte,
// whatever RefineOptions::num_threads (issue 23). Before, the solve ran on num_threads:
// Ceres sums the cost per evaluation thread, and the recorded initial and final cost and
// the termination message (|cost_change|/cost) differed with the thread count (measured
// on the default campaign: 116717.22525130471 on 1 thread, …457 on 2). The covariance's
// Jacobians are evaluated on num_threads threads, through the cost functions
// (refine/refine_costs.cc ChunkCost), which must share nothing writable: ThreadSanitizer
// (scripts/tsan.sh) runs this test too and reports a race inside them.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "records/calibration_json.h"
#include "refine/refine.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

// The calibration JSON as written, without the wall times (provenance "timing_s" and
// the solver's "seconds").
std::string Numbers(const RefineResult& r) {
  nlohmann::ordered_json j = CalibrationToJson(r.calibration);
  nlohmann::ordered_json& p = j["provenance"];
  EXPECT_TRUE(p["solver"].is_object() && p.contains("timing_s"))
      << p.dump().substr(0, 400);
  p["solver"].erase("seconds");
  p.erase("timing_s");
  return j.dump(1);
}

TEST(RefineThreadsTest, EveryNumberIsTheSameWhateverTheThreadCount) {
  StatusOr<testing_util::SimulatedSession> s = testing_util::SimulateSession(
      testing_util::ShortCampaign(0.1, 43), "refine_threads");
  ASSERT_TRUE(s.ok()) << s.status().message();
  std::optional<std::string> one;
  for (int threads : {1, 2, 8, 2, 8}) {
    RefineOptions o;
    o.num_threads = threads;
    StatusOr<RefineResult> r = Refine({s->session}, std::nullopt, o, nullptr);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_TRUE(r->covariance_computed);
    const std::string numbers = Numbers(*r);
    if (!one) {
      one = numbers;
      continue;
    }
    EXPECT_TRUE(numbers == *one) << threads << " threads: the calibration differs";
  }
}

}  // namespace
}  // namespace shct
