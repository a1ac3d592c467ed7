#include "sim/impact.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/units.h"
#include "io/atomic_file.h"
#include "records/json_util.h"

namespace shct::sim {
namespace {

// Uniform in [0, 1) from 53 bits of the engine (as sim/random.h's Rng::Uniform).
double Uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);  // 2^-53
}
double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(rng);
}

Eigen::Matrix3d Rot(const Eigen::Vector3d& axis, double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, axis).toRotationMatrix();
}

nlohmann::ordered_json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// The scale-down search of the range rule stops at this width of the bracket.
constexpr double kScaleTolerance = 1e-4;
// Margin of every channel to the rails: this many σ of its noise (a 5σ excursion has
// probability 6e-7 per sample: ≈ 0.03 of the 46,000 samples of a trial) ...
constexpr double kMarginNoiseSigmas = 5.0;
// ... plus this many ADC steps (rounding to the nearest code).
constexpr double kMarginAdcSteps = 2.0;

}  // namespace

double HaversinePulse(double tau, double T) {
  if (tau <= 0.0 || tau >= T) return 0.0;
  return 0.5 * (1.0 - std::cos(2.0 * kPi * tau / T));
}

double HaversineVelocity(double tau, double T) {
  if (tau <= 0.0) return 0.0;
  if (tau >= T) return 0.5 * T;
  return 0.5 * (tau - T / (2.0 * kPi) * std::sin(2.0 * kPi * tau / T));
}

double HaversineDisplacement(double tau, double T) {
  if (tau <= 0.0) return 0.0;
  if (tau >= T) return 0.25 * T * T + 0.5 * T * (tau - T);
  const double c = T / (2.0 * kPi);
  return 0.5 * (0.5 * tau * tau + c * c * (std::cos(2.0 * kPi * tau / T) - 1.0));
}

double ImpactSpec::FinalSpeedMmS() const {
  return PeakAccelerationMmS2() * 0.5 * duration_s;
}
double ImpactSpec::FinalRateRadS() const { return peak_wdot_rad_s2 * 0.5 * duration_s; }

ImpactSpec DrawImpact(std::mt19937_64& rng, const ImpactOptions& o) {
  ImpactSpec s;
  s.peak_g = Uniform(rng, o.peak_g_min, o.peak_g_max);
  s.peak_wdot_rad_s2 =
      1e3 * Uniform(rng, o.peak_wdot_krad_s2_min, o.peak_wdot_krad_s2_max);
  s.duration_s = 1e-3 * Uniform(rng, o.duration_ms_min, o.duration_ms_max);
  s.start_s = o.pre_s;
  s.head_cg_mm = o.head_cg_mm;
  // Contact direction ρ̂: uniform over the band of the sphere (z = sin(elevation)
  // uniform is uniform in area, Archimedes).
  const double z = Uniform(rng, std::sin(o.contact_elevation_min_deg * kDegToRad),
                           std::sin(o.contact_elevation_max_deg * kDegToRad));
  const double azimuth = Uniform(rng, 0.0, 2.0 * kPi);
  const double r_xy = std::sqrt(std::max(0.0, 1.0 - z * z));
  const Eigen::Vector3d rho(r_xy * std::cos(azimuth), r_xy * std::sin(azimuth), z);
  // t̂ uniform in the tangent plane at ρ̂.
  const Eigen::Vector3d helper =
      std::abs(rho.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d e1 = rho.cross(helper).normalized();
  const Eigen::Vector3d e2 = rho.cross(e1);
  const double phi = Uniform(rng, 0.0, 2.0 * kPi);
  const Eigen::Vector3d tangent = std::cos(phi) * e1 + std::sin(phi) * e2;
  // e = k² α / a (isotropic rigid head, header), sin β = e / R.
  s.moment_arm_mm = o.radius_of_gyration_mm * o.radius_of_gyration_mm *
                    s.peak_wdot_rad_s2 / s.PeakAccelerationMmS2();
  const double sin_b = std::min(1.0, s.moment_arm_mm / o.shell_radius_mm);
  const double cos_b = std::sqrt(1.0 - sin_b * sin_b);
  s.contact_mm = o.head_cg_mm + o.shell_radius_mm * rho;
  s.force_direction = (-cos_b * rho + sin_b * tangent).normalized();
  s.rotation_axis = rho.cross(tangent).normalized();
  // R₀ = Rz(yaw) Ry(pitch) Rx(roll); the CG at start_position_mm.
  const double yaw = Uniform(rng, 0.0, 2.0 * kPi);
  const double pitch = Uniform(rng, -1.0, 1.0) * o.tilt_max_deg * kDegToRad;
  const double roll = Uniform(rng, -1.0, 1.0) * o.tilt_max_deg * kDegToRad;
  s.world_from_helmet_0.R = Rot(Eigen::Vector3d::UnitZ(), yaw) *
                            Rot(Eigen::Vector3d::UnitY(), pitch) *
                            Rot(Eigen::Vector3d::UnitX(), roll);
  s.world_from_helmet_0.t = o.start_position_mm - s.world_from_helmet_0.R * o.head_cg_mm;
  s.drawn_peak_g = s.peak_g;
  s.drawn_peak_wdot_rad_s2 = s.peak_wdot_rad_s2;
  return s;
}

ImpactSpec ScaledImpact(const ImpactSpec& spec, double scale) {
  ImpactSpec s = spec;
  s.peak_g = spec.drawn_peak_g * scale;
  s.peak_wdot_rad_s2 = spec.drawn_peak_wdot_rad_s2 * scale;
  s.scale = scale;
  return s;
}

PoseFunction ImpactPose(const ImpactSpec& spec) {
  const Eigen::Matrix3d r0 = spec.world_from_helmet_0.R;
  const Eigen::Vector3d cg = spec.head_cg_mm;
  const Eigen::Vector3d p_cg0 = r0 * cg + spec.world_from_helmet_0.t;
  const Eigen::Vector3d push = spec.PeakAccelerationMmS2() * (r0 * spec.force_direction);
  const Eigen::Vector3d axis = spec.rotation_axis;
  const double alpha = spec.peak_wdot_rad_s2, t0 = spec.start_s, T = spec.duration_s;
  return [=](double t) {
    const double d = HaversineDisplacement(t - t0, T);
    RigidTransform pose;
    pose.R = r0 * Rot(axis, alpha * d);
    pose.t = p_cg0 + d * push - pose.R * cg;
    return pose;
  };
}

KinematicsSample ImpactKinematics(const ImpactSpec& spec,
                                  double t,
                                  double gravity_mm_s2) {
  const double tau = t - spec.start_s, T = spec.duration_s;
  const double p = HaversinePulse(tau, T), v = HaversineVelocity(tau, T);
  const Eigen::Matrix3d turn =
      Rot(spec.rotation_axis, spec.peak_wdot_rad_s2 * HaversineDisplacement(tau, T));
  const Eigen::Matrix3d helmet_from_world =
      (spec.world_from_helmet_0.R * turn).transpose();
  KinematicsSample k;
  k.t = t;
  k.w = spec.peak_wdot_rad_s2 * v * spec.rotation_axis;
  k.wdot = spec.peak_wdot_rad_s2 * p * spec.rotation_axis;
  const Eigen::Vector3d a_cg =
      spec.PeakAccelerationMmS2() * p * (turn.transpose() * spec.force_direction);
  const Eigen::Vector3d r = -spec.head_cg_mm;  // the {H} origin seen from the CG
  const Eigen::Vector3d a0 = a_cg + k.wdot.cross(r) + k.w.cross(k.w.cross(r));
  k.a = a0 - helmet_from_world * Eigen::Vector3d(0.0, 0.0, -gravity_mm_s2);
  return k;
}

TrialPlan ImpactTrialPlan(const HelmetTruth& helmet,
                          const ImpactSpec& spec,
                          const ImpactOptions& options) {
  TrialPlan plan;
  plan.rate_hz = options.rate_hz;
  plan.frames = static_cast<size_t>(
      std::max<long long>(2, std::llround(options.duration_s * options.rate_hz)));
  plan.world_from_helmet = ImpactPose(spec);
  plan.sensors = true;
  plan.gyros = !helmet.gyroscopes.empty();
  plan.diff_step_s = options.diff_step_s;
  return plan;
}

namespace {

// ImpactRangeMarginV; with stop_when_clipping, returns as soon as the margin is < 0
// (the draws only need to know whether they fit).
double RangeMargin(const ImpactSpec& spec,
                   const ImpactOptions& options,
                   const SensorSetup& setup,
                   const NoiseOptions& noise,
                   bool stop_when_clipping) {
  CHECK(setup.helmet != nullptr);
  const HelmetTruth& h = *setup.helmet;
  const double q = noise.AdcStepV();
  const double acc_margin = kMarginNoiseSigmas * noise.acc_noise_v + kMarginAdcSteps * q;
  const double gyro_margin =
      kMarginNoiseSigmas * noise.gyro_noise_v + kMarginAdcSteps * q;
  const size_t frames = static_cast<size_t>(
      std::max<long long>(2, std::llround(options.duration_s * options.rate_hz)));
  double worst = std::numeric_limits<double>::infinity();
  auto rails = [&noise](double v) {
    return std::min(v - noise.adc_min_v, noise.adc_max_v - v);
  };
  for (size_t k = 0; k < frames; ++k) {
    const KinematicsSample s = ImpactKinematics(
        spec, static_cast<double>(k) / options.rate_hz, setup.gravity_mm_s2);
    for (size_t i = 0; i < h.accelerometers.size(); ++i) {
      const AccelerometerTruth& a = h.accelerometers[i];
      const Eigen::Vector3d& r = a.position_mm;
      // SPEC §3: aᵢ − g = (a₀ − g) + ω̇ × rᵢ + ω × (ω × rᵢ).
      const Eigen::Vector3d f = s.a + s.wdot.cross(r) + s.w.cross(s.w.cross(r));
      worst = std::min(
          worst, rails(AccelerometerVoltage(a, setup.offsets.acc_v[i], f)) - acc_margin);
    }
    for (size_t j = 0; j < h.gyroscopes.size(); ++j)
      worst = std::min(
          worst, rails(GyroscopeVoltage(h.gyroscopes[j], setup.offsets.gyro_v[j], s.w)) -
                     gyro_margin);
    if (stop_when_clipping && worst < 0.0) return worst;
  }
  return worst;
}

}  // namespace

double ImpactRangeMarginV(const ImpactSpec& spec,
                          const ImpactOptions& options,
                          const SensorSetup& setup,
                          const NoiseOptions& noise) {
  return RangeMargin(spec, options, setup, noise, /*stop_when_clipping=*/false);
}

ImpactSpec DrawImpactWithinRange(std::mt19937_64& rng,
                                 const ImpactOptions& options,
                                 const SensorSetup& setup,
                                 const NoiseOptions& noise) {
  ImpactSpec spec;
  for (int attempt = 0; attempt <= options.max_redraws; ++attempt) {
    spec = DrawImpact(rng, options);
    spec.redraws = attempt;
    if (RangeMargin(spec, options, setup, noise, true) >= 0.0) return spec;
  }
  // Every draw clipped: scale the last one down, keeping its geometry. The margin is
  // (for any helmet in practice) monotone in the scale: bisection on [0, 1].
  double lo = 0.0, hi = 1.0;
  while (hi - lo > kScaleTolerance) {
    const double mid = 0.5 * (lo + hi);
    if (RangeMargin(ScaledImpact(spec, mid), options, setup, noise, true) >= 0.0)
      lo = mid;
    else
      hi = mid;
  }
  return ScaledImpact(spec, lo);
}

nlohmann::ordered_json ImpactSpecJson(const ImpactSpec& s) {
  nlohmann::ordered_json j;
  j["peak_g"] = s.peak_g;
  j["peak_wdot_krad_s2"] = s.peak_wdot_rad_s2 * 1e-3;
  j["duration_ms"] = s.duration_s * 1e3;
  j["start_s"] = s.start_s;
  j["head_cg_mm"] = Vec(s.head_cg_mm);
  j["contact_point_mm"] = Vec(s.contact_mm);
  j["force_direction"] = Vec(s.force_direction);
  j["rotation_axis"] = Vec(s.rotation_axis);
  j["moment_arm_mm"] = s.moment_arm_mm;
  j["final_speed_mm_s"] = s.FinalSpeedMmS();
  j["final_rate_rad_s"] = s.FinalRateRadS();
  const Eigen::Matrix3d& r = s.world_from_helmet_0.R;
  j["world_from_helmet_0"] = {
      {"R",
       {Vec(r.row(0).transpose()), Vec(r.row(1).transpose()), Vec(r.row(2).transpose())}},
      {"o_mm", Vec(s.world_from_helmet_0.t)}};
  j["redraws"] = s.redraws;
  j["scale"] = s.scale;
  j["scaled_to_fit"] = s.scale < 1.0;
  j["drawn_peak_g"] = s.drawn_peak_g;
  j["drawn_peak_wdot_krad_s2"] = s.drawn_peak_wdot_rad_s2 * 1e-3;
  return j;
}

Status WriteImpactTruth(const std::string& path,
                        const std::vector<ImpactTruthEntry>& entries) {
  nlohmann::ordered_json doc;
  doc["format"] = "shct impacts truth 1";
  doc["units"] = {{"peak_g", "g_n = 9.80665 m/s² (the head's CG)"},
                  {"peak_wdot_krad_s2", "krad/s²"},
                  {"duration_ms", "ms"},
                  {"start_s", "s"},
                  {"lengths", "mm, {H} (world_from_helmet_0: {0})"},
                  {"final_speed_mm_s", "mm/s"},
                  {"final_rate_rad_s", "rad/s"}};
  doc["pulse"] =
      "haversine (1 - cos(2 pi tau / T)) / 2 from start_s for duration_ms, on both the "
      "CG's linear and the head's angular acceleration (sim/impact.h)";
  nlohmann::ordered_json trials = nlohmann::ordered_json::array();
  for (const ImpactTruthEntry& e : entries) {
    nlohmann::ordered_json t;
    t["file"] = e.file;
    t["truth"] = e.truth_file;
    const nlohmann::ordered_json spec = ImpactSpecJson(e.spec);
    for (auto it = spec.begin(); it != spec.end(); ++it) t[it.key()] = it.value();
    t["metrics"] = e.metrics.is_null() ? nlohmann::ordered_json::object() : e.metrics;
    if (!e.faults.is_null()) t["faults"] = e.faults;
    trials.push_back(std::move(t));
  }
  doc["trials"] = std::move(trials);
  StatusOr<std::string> text = json_io::FormatJson(doc, path);
  if (!text.ok()) return text.status();
  return WriteFileAtomically(path, *text);
}

}  // namespace shct::sim
