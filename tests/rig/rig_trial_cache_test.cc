// rig/rig_regression.h RigTrialCache: a marked trial is read from its file once and
// served from memory after, identical; an unmarked one, or one asked for with another
// filter, is read from the file again. The file is removed between the two loads, so a
// second read from disk cannot pass unnoticed.
#include <gtest/gtest.h>

#include <cstdio>

#include "rig/rig_regression.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

const TrialEntry& EntryOf(const SessionManifest& session, TrialKind kind) {
  for (const TrialEntry& e : session.trials)
    if (e.kind == kind) return e;
  ADD_FAILURE() << "no trial of kind " << TrialKindName(kind);
  return session.trials.front();
}

TEST(RigTrialCache, AMarkedTrialIsReadOnceAndServedIdentical) {
  StatusOr<SimulatedSession> s = SimulateSession(ShortCampaign(0.05, 31), "trial_cache");
  ASSERT_TRUE(s.ok()) << s.status().message();
  const SessionManifest& session = s->session;
  const TrialEntry& dyn = EntryOf(session, TrialKind::kDpDynamic);
  const TrialEntry& stat = EntryOf(session, TrialKind::kDpStatic);
  const std::vector<std::string>& channels = session.helmet_description.accelerometers;
  const LowPassOptions lowpass{4, 10.0};

  RigTrialCache cache;
  cache.Keep(dyn.file_path);
  Warnings w1;
  StatusOr<RigTrial> first =
      LoadRigTrial(session, dyn, channels, lowpass, &w1, nullptr, &cache);
  ASSERT_TRUE(first.ok()) << first.status().message();
  // An unmarked trial passes through the cache without being kept.
  StatusOr<RigTrial> unmarked =
      LoadRigTrial(session, stat, channels, lowpass, nullptr, nullptr, &cache);
  ASSERT_TRUE(unmarked.ok()) << unmarked.status().message();

  ASSERT_EQ(std::remove(dyn.file_path.c_str()), 0);
  ASSERT_EQ(std::remove(stat.file_path.c_str()), 0);
  Warnings w2;
  StatusOr<RigTrial> second =
      LoadRigTrial(session, dyn, channels, lowpass, &w2, nullptr, &cache);
  ASSERT_TRUE(second.ok()) << second.status().message();
  EXPECT_EQ(second->entry, &dyn);
  ASSERT_EQ(second->trial.frames(), first->trial.frames());
  ASSERT_EQ(second->states.size(), first->states.size());
  for (const std::string& c : channels)
    EXPECT_EQ(second->trial.Column(c), first->trial.Column(c)) << c;
  for (size_t f = 0; f < first->states.size(); f += 97)
    EXPECT_EQ(second->states[f].a0_minus_g_in_helmet,
              first->states[f].a0_minus_g_in_helmet)
        << f;
  // The reader's warnings again, as a second read would have given them.
  ASSERT_EQ(w2.size(), w1.size());
  for (size_t k = 0; k < w1.size(); ++k) EXPECT_EQ(w2[k].message, w1[k].message);

  // Not kept: read again, and the file is gone.
  EXPECT_FALSE(
      LoadRigTrial(session, stat, channels, lowpass, nullptr, nullptr, &cache).ok());
  // Another filter: other encoder kinematics, so read again.
  EXPECT_FALSE(
      LoadRigTrial(session, dyn, channels, {4, 5.0}, nullptr, nullptr, &cache).ok());
  // A channel the trial lacks is refused from memory as from the file.
  StatusOr<RigTrial> missing =
      LoadRigTrial(session, dyn, {"no_such_channel"}, lowpass, nullptr, nullptr, &cache);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("missing channel column `no_such_channel`"),
            std::string::npos)
      << missing.status().message();
  // Cleared: nothing left to serve.
  cache.Clear();
  EXPECT_FALSE(
      LoadRigTrial(session, dyn, channels, lowpass, nullptr, nullptr, &cache).ok());
}

}  // namespace
}  // namespace shct
