// refine's own cross-channel rig modes (refine/refine_modes.h), against a re-solve of
// refine with the rig description moved (the independent truth of a linearisation), and
// refine's σ with them against the simulator's truth over seeds.
#include "refine/refine_modes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "models/geometry.h"
#include "refine/refine.h"
#include "rig/rig_regression.h"
#include "sim/campaign.h"
#include "tests/support/consistency.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

constexpr double kScale = 0.25;

// Every trial entry of `session` whose rig file is `key`, its description moved by
// `step` of the named parameter (as a rig file moved by that much).
SessionManifest Moved(const SessionManifest& session,
                      const std::string& label,
                      double step) {
  SessionManifest out = session;
  for (TrialEntry& e : out.trials) {
    if (!e.rig_description) continue;
    if (label == "g0") {
      e.rig_description->gravity_mm_s2 += step;
      continue;
    }
    for (const RigDescriptionParameter& p :
         RigDescriptionParameters(RigFileKey(e), *e.rig_description))
      if (p.label == label) p.move(&*e.rig_description, step);
  }
  if (label == "g0") out.gravity_mm_s2 += step;
  return out;
}

TEST(RefineModes, EqualACentralDifferenceReSolve) {
  // δθ_p = −C Δg (the linearisation) against (θ̂(p + σ) − θ̂(p − σ))/2 of two full
  // re-solves of refine on the session with the rig description moved. The re-solve
  // includes what the linearisation leaves out: the response's odd higher orders (O(σ³)
  // relative σ², below 1e-3 for a σ of 0.05 mm against lever arms of ~100 mm) and the
  // change of the robust weights; and the solver's own convergence noise (function
  // tolerance 1e-10 of the cost: far below 1e-3 of a channel's statistical σ). The
  // tolerance: 5 % of the largest |δ| of the quantity over the channels (the brief's
  // linearisation margin), plus 1 % of the quantity's statistical σ.
  StatusOr<SimulatedSession> s =
      SimulateSession(ShortCampaign(kScale, 71), "refine_modes_resolve");
  ASSERT_TRUE(s.ok()) << s.status().message();
  RefineOptions options;
  StatusOr<RefineResult> r = Refine({s->session}, std::nullopt, options, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Calibration& cal = r->calibration;
  ASSERT_FALSE(cal.modes.empty());
  // Two or three parameters: a DP mount origin coordinate (lengths: moves the
  // positions), an MP axis tilt (angles: moves the axes and S) and g₀ (every trial).
  std::vector<const CalibrationMode*> picked;
  auto pick = [&](const std::string& contains) {
    for (const CalibrationMode& m : cal.modes)
      if (m.name.find(contains) != std::string::npos) {
        picked.push_back(&m);
        return;
      }
  };
  pick("mount origin y");
  pick("joint 1 axis tilt 1");
  pick("g0");
  ASSERT_GE(picked.size(), 2u);
  for (const CalibrationMode* m : picked) {
    // The mode's σ: the rig file's, as the name says (RigDescriptionParameters).
    double sigma = 0.0;
    for (const TrialEntry& e : s->session.trials) {
      if (!e.rig_description) continue;
      if (m->name == "g0") sigma = std::max(sigma, e.rig_description->gravity_std_mm_s2);
      for (const RigDescriptionParameter& p :
           RigDescriptionParameters(RigFileKey(e), *e.rig_description))
        if (p.label == m->name) sigma = p.sigma;
    }
    ASSERT_GT(sigma, 0.0) << m->name;
    StatusOr<RefineResult> rp =
        Refine({Moved(s->session, m->name, sigma)}, std::nullopt, options, nullptr);
    StatusOr<RefineResult> rm =
        Refine({Moved(s->session, m->name, -sigma)}, std::nullopt, options, nullptr);
    ASSERT_TRUE(rp.ok() && rm.ok()) << m->name;
    double max_s = 0, max_r = 0, max_n = 0;
    for (const auto& [ch, d] : m->channels) {
      max_s = std::max(max_s, std::abs(d.sensitivity));
      max_r = std::max(max_r, d.position_mm.cwiseAbs().maxCoeff());
      max_n = std::max(max_n, d.axis.norm());
    }
    for (const auto& [ch, d] : m->channels) {
      if (const AccelerometerCalibration* a = cal.FindAccelerometer(ch)) {
        const AccelerometerCalibration* p = rp->calibration.FindAccelerometer(ch);
        const AccelerometerCalibration* q = rm->calibration.FindAccelerometer(ch);
        ASSERT_TRUE(p && q && a->std);
        const double ds = 0.5 * (p->sensitivity - q->sensitivity);
        EXPECT_NEAR(d.sensitivity, ds, 0.05 * max_s + 0.01 * a->std->sensitivity)
            << m->name << " " << ch;
        for (int k = 0; k < 3; ++k)
          EXPECT_NEAR(d.position_mm[k], 0.5 * (p->position_mm[k] - q->position_mm[k]),
                      0.05 * max_r + 0.01 * (*a->std->position_mm)[k])
              << m->name << " " << ch << " r" << k;
        const Eigen::Vector3d dn = 0.5 * (p->axis - q->axis);
        EXPECT_LT((d.axis - dn).norm(),
                  0.05 * max_n + 0.01 * a->std->axis_deg * M_PI / 180.0)
            << m->name << " " << ch;
      } else if (const GyroscopeCalibration* g = cal.FindGyroscope(ch)) {
        const GyroscopeCalibration* p = rp->calibration.FindGyroscope(ch);
        const GyroscopeCalibration* q = rm->calibration.FindGyroscope(ch);
        ASSERT_TRUE(p && q && g->std);
        EXPECT_NEAR(d.sensitivity, 0.5 * (p->sensitivity - q->sensitivity),
                    0.05 * max_s + 0.01 * g->std->sensitivity)
            << m->name << " " << ch;
        const Eigen::Vector3d dn = 0.5 * (p->axis - q->axis);
        EXPECT_LT((d.axis - dn).norm(),
                  0.05 * max_n + 0.01 * g->std->axis_deg * M_PI / 180.0)
            << m->name << " " << ch;
      }
    }
    std::printf("%s: largest |δS| %.3g, |δr| %.3g mm, |δn| %.3g rad\n", m->name.c_str(),
                max_s, max_r, max_n);
  }
}

TEST(RefineModes, StdHoldsTheDrawnRigsOverSeeds) {
  // The simulator draws every rig description within its stated σ (sim/options.h);
  // refine's std of each quantity = its statistical σ ⊕ its own modes. Σ z² of the gyro
  // axis angle (2-D: E[angle²] = σ²) and S, and of the accelerometers' S, axis and
  // position (a channel's mean z² of its three coordinates, whose variance is at most
  // χ²₁'s: conservative), over short campaigns, in the two-sided 99.9 % χ² band and out
  // of it with σ ×3 or ÷3. Pooled over seeds and channels (the rig errors are common to
  // one campaign's channels: the band's width is optimistic by that correlation, its
  // centre is right).
  testing_util::ZStatistics gs, ga, as, aa, ap;
  for (uint64_t seed = 81; seed <= 84; ++seed) {
    StatusOr<SimulatedSession> s =
        SimulateSession(ShortCampaign(kScale, seed), "refine_modes_seeds");
    ASSERT_TRUE(s.ok()) << s.status().message();
    StatusOr<RefineResult> r =
        Refine({s->session}, std::nullopt, RefineOptions(), nullptr);
    ASSERT_TRUE(r.ok()) << r.status().message();
    for (const GyroscopeCalibration& g : r->calibration.gyroscopes) {
      const GyroscopeCalibration* t = s->truth.FindGyroscope(g.channel);
      ASSERT_TRUE(t && g.std);
      gs.Add(g.sensitivity - t->sensitivity, g.std->sensitivity);
      ga.Add(AngleBetweenDeg(g.axis, t->axis), g.std->axis_deg);
    }
    for (const AccelerometerCalibration& a : r->calibration.accelerometers) {
      const AccelerometerCalibration* t = s->truth.FindAccelerometer(a.channel);
      ASSERT_TRUE(t && a.std && a.std->position_mm);
      as.Add(a.sensitivity - t->sensitivity, a.std->sensitivity);
      aa.Add(AngleBetweenDeg(a.axis, t->axis), a.std->axis_deg);
      double z2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double z =
            (a.position_mm[k] - t->position_mm[k]) / (*a.std->position_mm)[k];
        z2 += z * z / 3.0;
      }
      ap.Add(std::sqrt(z2), 1.0);
      // What `kinematics` and `impact` draw holds the same σ: the block (the part
      // independent between channels) + Σ_m d dᵀ = std² (S, O, each position).
      const nlohmann::ordered_json& m =
          r->calibration.covariance["channels"][a.channel]["matrix"];
      double s2 = m[0][0].get<double>(), o2 = m[7][7].get<double>();
      Eigen::Vector3d r2(m[4][4].get<double>(), m[5][5].get<double>(),
                         m[6][6].get<double>());
      for (const CalibrationMode& mode : r->calibration.modes)
        if (const ChannelModeDelta* d = mode.Find(a.channel)) {
          s2 += d->sensitivity * d->sensitivity;
          o2 += d->offset * d->offset;
          r2 += d->position_mm.cwiseAbs2();
        }
      EXPECT_NEAR(std::sqrt(s2), a.std->sensitivity, 1e-9 * a.std->sensitivity);
      EXPECT_NEAR(std::sqrt(o2), a.std->offset, 1e-9 * a.std->offset);
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(std::sqrt(r2[k]), (*a.std->position_mm)[k],
                    1e-9 * (*a.std->position_mm)[k]);
    }
  }
  for (const auto& [name, z] :
       {std::pair<const char*, const testing_util::ZStatistics*>{"gyro S", &gs},
        {"gyro axis", &ga},
        {"acc S", &as},
        {"acc axis", &aa},
        {"acc position", &ap}}) {
    std::printf("refine over 4 campaigns, %s: %s\n", name, z->Text().c_str());
    EXPECT_TRUE(z->InBand(1e-3)) << name << ": " << z->Text();
    EXPECT_TRUE(z->BandFailsWhenScaled(1e-3)) << name << ": " << z->Text();
  }
}

}  // namespace
}  // namespace shct
