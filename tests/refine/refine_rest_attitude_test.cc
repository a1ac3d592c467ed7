// A rest trial not in its stated attitude, where refine (with --init) and report read
// it (refine/refine_data.cc, RefineOptions::rest_attitude_reference; the check itself:
// health/rest_attitude.h, tested in tests/kinematics/kinematics_rest_attitude_test.cc).
// The simulator tilts the rest 12° about x of {H} while the manifest states upright.
#include <gtest/gtest.h>

#include <string>

#include "refine/refine.h"
#include "refine/refine_data.h"
#include "sim/campaign.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(RefineRestAttitude, TiltedRestIsRefusedAgainstTheReference) {
  sim::CampaignOptions options = ShortCampaign(0.05, 11);
  options.truth.rest_tilt_deg = 12.0;
  StatusOr<SimulatedSession> s = SimulateSession(options, "refine_rest_tilt");
  ASSERT_TRUE(s.ok()) << s.status().message();
  // Without a reference (refine without --init): read as before.
  StatusOr<RefineData> plain = CollectRefineData({s->session}, RefineOptions(), nullptr);
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  // Against the truth (what report passes, and refine's --init): refused, naming the
  // trial and ≈ 12°.
  RefineOptions checked;
  checked.rest_attitude_reference = &s->truth;
  StatusOr<RefineData> data = CollectRefineData({s->session}, checked, nullptr);
  ASSERT_FALSE(data.ok());
  EXPECT_TRUE(
      Has(data.status().message(), "rest.csv: the rest's offsets put the helmet 12."))
      << data.status().message();
  // Refine with --init: the same refusal, before any solve.
  StatusOr<RefineResult> r = Refine({s->session}, s->truth, RefineOptions(), nullptr);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Has(r.status().message(), "turned about [1.00, 0.00, 0.00] of {H}"))
      << r.status().message();
}

TEST(RefineRestAttitude, UprightRestPassesAgainstTheReference) {
  StatusOr<SimulatedSession> s =
      SimulateSession(ShortCampaign(0.05, 12), "refine_rest_up");
  ASSERT_TRUE(s.ok()) << s.status().message();
  RefineOptions checked;
  checked.rest_attitude_reference = &s->truth;
  Warnings warnings;
  StatusOr<RefineData> data = CollectRefineData({s->session}, checked, &warnings);
  ASSERT_TRUE(data.ok()) << data.status().message();
  for (const Warning& w : warnings)
    EXPECT_FALSE(Has(w.message, "do not agree on one attitude")) << w.message;
}

}  // namespace
}  // namespace shct
