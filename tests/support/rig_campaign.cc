#include "tests/support/rig_campaign.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "estimators/channel_fit.h"
#include "models/geometry.h"
#include "records/session_yaml.h"
#include "sim/campaign.h"

namespace shct::testing_util {

StatusOr<SimulatedSession> SimulateSession(const sim::CampaignOptions& options,
                                           const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) /
      ("shct_rig_" + name + "_" + std::to_string(::getpid()));
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::shared_ptr<const std::string> cleanup(new std::string(dir.string()),
                                             [](const std::string* d) {
                                               std::error_code ignored;
                                               std::filesystem::remove_all(*d, ignored);
                                               delete d;
                                             });
  SHCT_RETURN_IF_ERROR(sim::SimulateCampaign(options, dir.string(), nullptr));
  StatusOr<SessionManifest> session = ReadSessionYaml((dir / "session.yaml").string());
  if (!session.ok()) return session.status();
  SimulatedSession s;
  s.dir = dir.string();
  s.session = std::move(session).value();
  s.truth = sim::TrueCalibration(options);
  s.cleanup = std::move(cleanup);
  return s;
}

sim::CampaignOptions ShortCampaign(double duration_scale, uint64_t seed) {
  sim::CampaignOptions o;
  o.seed = seed;
  o.duration_scale = duration_scale;
  return o;
}

sim::CampaignOptions ExactRigs(sim::CampaignOptions o) {
  o.noise.rig_axis_std_deg = 0.0;
  o.noise.rig_point_std_mm = 0.0;
  o.noise.rig_zero_std_deg = 0.0;
  o.noise.rig_mount_rotation_std_deg = 0.0;
  o.noise.rig_mount_origin_std_mm = 0.0;
  o.noise.gravity_std_mm_s2 = 0.0;
  o.noise.sample_rate_std_ppm = 0.0;
  return o;
}

namespace {

void Accumulate(double error, double std, ChannelErrors* e) {
  if (std > 0)
    e->max_normalised_error = std::max(e->max_normalised_error, std::abs(error) / std);
}

}  // namespace

ChannelErrors AccelerometerErrors(const Calibration& estimate, const Calibration& truth) {
  ChannelErrors e;
  double s2 = 0, a2 = 0, o2 = 0, r2 = 0, ss2 = 0, as2 = 0, rs2 = 0;
  for (const AccelerometerCalibration& a : estimate.accelerometers) {
    const AccelerometerCalibration* t = truth.FindAccelerometer(a.channel);
    EXPECT_NE(t, nullptr) << a.channel;
    if (t == nullptr) continue;
    const double ds = (a.sensitivity - t->sensitivity) / t->sensitivity;
    s2 += ds * ds;
    const double da = AngleBetweenDeg(a.axis, t->axis);
    a2 += da * da;
    o2 += (a.offset - t->offset) * (a.offset - t->offset);
    r2 += (a.position_mm - t->position_mm).squaredNorm();
    if (a.std) {
      ss2 += std::pow(a.std->sensitivity / t->sensitivity, 2);
      as2 += std::pow(a.std->axis_deg, 2);
      if (a.std->position_mm) rs2 += a.std->position_mm->squaredNorm();
      Accumulate(a.sensitivity - t->sensitivity, a.std->sensitivity, &e);
      Accumulate(a.offset - t->offset, a.std->offset, &e);
      if (a.std->position_mm)
        for (int k = 0; k < 3; ++k)
          Accumulate(a.position_mm[k] - t->position_mm[k], (*a.std->position_mm)[k], &e);
    }
  }
  const double n =
      static_cast<double>(std::max<size_t>(1, estimate.accelerometers.size()));
  e.sensitivity_rel_rms = std::sqrt(s2 / n);
  e.axis_deg_rms = std::sqrt(a2 / n);
  e.offset_v_rms = std::sqrt(o2 / n);
  e.position_mm_rms = std::sqrt(r2 / n);
  e.sensitivity_std_rel_rms = std::sqrt(ss2 / n);
  e.axis_std_deg_rms = std::sqrt(as2 / n);
  e.position_std_mm_rms = std::sqrt(rs2 / n);
  return e;
}

ChannelErrors GyroscopeErrors(const Calibration& estimate, const Calibration& truth) {
  ChannelErrors e;
  double s2 = 0, a2 = 0, o2 = 0, ss2 = 0, as2 = 0;
  for (const GyroscopeCalibration& g : estimate.gyroscopes) {
    const GyroscopeCalibration* t = truth.FindGyroscope(g.channel);
    EXPECT_NE(t, nullptr) << g.channel;
    if (t == nullptr) continue;
    const double ds = (g.sensitivity - t->sensitivity) / t->sensitivity;
    s2 += ds * ds;
    const double da = AngleBetweenDeg(g.axis, t->axis);
    a2 += da * da;
    o2 += (g.offset - t->offset) * (g.offset - t->offset);
    if (g.std) {
      ss2 += std::pow(g.std->sensitivity / t->sensitivity, 2);
      as2 += std::pow(g.std->axis_deg, 2);
      Accumulate(g.sensitivity - t->sensitivity, g.std->sensitivity, &e);
      Accumulate(g.offset - t->offset, g.std->offset, &e);
    }
  }
  const double n = static_cast<double>(std::max<size_t>(1, estimate.gyroscopes.size()));
  e.sensitivity_rel_rms = std::sqrt(s2 / n);
  e.axis_deg_rms = std::sqrt(a2 / n);
  e.offset_v_rms = std::sqrt(o2 / n);
  e.sensitivity_std_rel_rms = std::sqrt(ss2 / n);
  e.axis_std_deg_rms = std::sqrt(as2 / n);
  return e;
}

SessionManifest WithoutTrial(const SessionManifest& session, const std::string& file) {
  SessionManifest s = session;
  s.trials.erase(std::remove_if(s.trials.begin(), s.trials.end(),
                                [&](const TrialEntry& e) { return e.file == file; }),
                 s.trials.end());
  return s;
}

}  // namespace shct::testing_util

namespace shct::testing_util {

void AddNormalisedErrors(const Calibration& estimate,
                         const Calibration& truth,
                         NormalisedErrors* z) {
  for (const AccelerometerCalibration& a : estimate.accelerometers) {
    const AccelerometerCalibration* t = truth.FindAccelerometer(a.channel);
    if (t == nullptr || !a.std) continue;
    z->sensitivity.push_back((a.sensitivity - t->sensitivity) / a.std->sensitivity);
    z->offset.push_back((a.offset - t->offset) / a.std->offset);
    z->axis.push_back(AngleBetweenDeg(a.axis, t->axis) / a.std->axis_deg);
    z->offset_std_v.push_back(a.std->offset);
    if (a.std->position_mm) {
      const Eigen::Vector3d d =
          (a.position_mm - t->position_mm).cwiseQuotient(*a.std->position_mm);
      z->position.push_back(d.norm() / std::sqrt(3.0));
      z->position_std_mm.push_back(a.std->position_mm->norm());
    }
  }
  for (const GyroscopeCalibration& g : estimate.gyroscopes) {
    const GyroscopeCalibration* t = truth.FindGyroscope(g.channel);
    if (t == nullptr || !g.std) continue;
    z->sensitivity.push_back((g.sensitivity - t->sensitivity) / g.std->sensitivity);
    z->offset.push_back((g.offset - t->offset) / g.std->offset);
    z->axis.push_back(AngleBetweenDeg(g.axis, t->axis) / g.std->axis_deg);
    z->offset_std_v.push_back(g.std->offset);
  }
}

double Rms(const std::vector<double>& v) {
  double ss = 0.0;
  for (double x : v) ss += x * x;
  return std::sqrt(ss / static_cast<double>(std::max<size_t>(1, v.size())));
}

RmsBand ChiSquareRmsBand(size_t n) {
  const double k = 2.0 / (9.0 * static_cast<double>(n));
  const double z = 3.29;  // two-sided 99.9 %
  auto q = [&](double zp) {
    return std::pow(std::max(0.0, 1.0 - k + zp * std::sqrt(k)), 3);
  };
  return {std::sqrt(q(-z)), std::sqrt(q(z))};
}

}  // namespace shct::testing_util
