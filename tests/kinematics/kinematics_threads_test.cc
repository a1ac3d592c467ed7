// kinematics/kinematics_ml: one KinematicsEstimator shared by many threads (issue 23).
// The estimator is immutable after Create and each caller owns its KinematicsWorkspace,
// so concurrent Apply calls give, frame by frame, the very bits one thread gives. Before
// the fix the ML scratch lived in `mutable` members: threads overwrote each other's
// residuals mid-frame (a race ThreadSanitizer reports, scripts/tsan.sh, and outputs that
// differ here).
#include <glog/logging.h>
#include <gtest/gtest.h>

#include <cstring>
#include <thread>
#include <vector>

#include "kinematics/kinematics_ml.h"
#include "sim/campaign.h"

namespace shct {
namespace {

// The default campaign's rest trial and first impact (20 kHz, 0.1 s), simulated.
struct Fixture {
  Calibration c;
  Trial rest, impact;
};

const Fixture& Data() {
  static const Fixture* f = [] {
    sim::CampaignOptions o;
    o.impact_trials = 1;
    o.duration_scale = 0.05;
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(o);
    CHECK(campaign.ok()) << campaign.status().message();
    auto* out = new Fixture;
    out->c = campaign->TrueCalibration();
    out->rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv")).trial;
    out->impact = campaign->Simulate(campaign->FindTrial(0, "impact_1.csv")).trial;
    return out;
  }();
  return *f;
}

// Every frame of `trial` through `est`, with this call's own workspace; the values and
// the per-frame σ, flattened (18 numbers a frame).
std::vector<double> RunTrial(const KinematicsEstimator& est, const Trial& trial) {
  const auto& ac = est.pinv().accelerometer_channels();
  const auto& gc = est.pinv().gyroscope_channels();
  std::vector<double> va(ac.size()), vg(gc.size()), out;
  KinematicsWorkspace ws;
  KinematicsLinearisation lin;
  for (size_t f = 0; f < trial.frames(); ++f) {
    for (size_t i = 0; i < ac.size(); ++i) va[i] = trial.Column(ac[i])[f];
    for (size_t j = 0; j < gc.size(); ++j) vg[j] = trial.Column(gc[j])[f];
    const KinematicsSample s =
        est.Apply(trial.Column("t")[f], va.data(), vg.data(), &ws, &lin);
    const KinematicsVector x = ToVector(s), sigma = est.Sigma(s, lin, std::nullopt);
    out.insert(out.end(), x.data(), x.data() + x.size());
    out.insert(out.end(), sigma.data(), sigma.data() + sigma.size());
  }
  return out;
}

bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(KinematicsThreadsTest, OneEstimatorManyThreadsGivesOneThreadsBits) {
  const Fixture& d = Data();
  for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
    SCOPED_TRACE(KinematicsMethodName(method));
    KinematicsEstimatorOptions o;
    o.method = method;
    StatusOr<KinematicsEstimator> est =
        KinematicsEstimator::Create(d.c, d.rest, {0, 0, -1}, o);
    ASSERT_TRUE(est.ok()) << est.status().message();
    const std::vector<double> one = RunTrial(*est, d.impact);
    ASSERT_EQ(one.size(), d.impact.frames() * 18);
    // 8 threads on the same estimator at once (on 2 cores they interleave within
    // frames), three rounds.
    for (int round = 0; round < 3; ++round) {
      std::vector<std::vector<double>> got(8);
      std::vector<std::thread> pool;
      for (size_t k = 0; k < got.size(); ++k)
        pool.emplace_back([&, k] { got[k] = RunTrial(*est, d.impact); });
      for (std::thread& t : pool) t.join();
      for (size_t k = 0; k < got.size(); ++k)
        EXPECT_TRUE(SameBits(got[k], one)) << "round " << round << ", thread " << k;
    }
  }
}

// A workspace carried between estimators of different sizes (a channel excluded) is
// resized, not misread.
TEST(KinematicsThreadsTest, AWorkspaceServesEstimatorsOfAnySize) {
  const Fixture& d = Data();
  KinematicsEstimatorOptions o;
  o.method = KinematicsMethod::kMl;
  Calibration fewer = d.c;
  fewer.accelerometers.pop_back();
  StatusOr<KinematicsEstimator> all =
      KinematicsEstimator::Create(d.c, d.rest, {0, 0, -1}, o);
  StatusOr<KinematicsEstimator> less =
      KinematicsEstimator::Create(fewer, d.rest, {0, 0, -1}, o);
  ASSERT_TRUE(all.ok() && less.ok());
  std::vector<double> va, vg;
  for (const auto& a : d.c.accelerometers) va.push_back(d.impact.Column(a.channel)[1000]);
  for (const auto& g : d.c.gyroscopes) vg.push_back(d.impact.Column(g.channel)[1000]);
  KinematicsWorkspace shared, fresh_all, fresh_less;
  const KinematicsVector a1 = ToVector(all->Apply(0, va.data(), vg.data(), &shared));
  const KinematicsVector l1 = ToVector(less->Apply(0, va.data(), vg.data(), &shared));
  const KinematicsVector a2 = ToVector(all->Apply(0, va.data(), vg.data(), &shared));
  EXPECT_EQ(a1, ToVector(all->Apply(0, va.data(), vg.data(), &fresh_all)));
  EXPECT_EQ(l1, ToVector(less->Apply(0, va.data(), vg.data(), &fresh_less)));
  EXPECT_EQ(a1, a2);
}

}  // namespace
}  // namespace shct
