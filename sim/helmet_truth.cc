#include "sim/helmet_truth.h"

#include <cmath>

#include "core/units.h"
#include "sim/random.h"

namespace shct::sim {
namespace {

// Streams of the helmet seed (sim/random.h).
constexpr uint64_t kStreamHelmet = 1;
constexpr uint64_t kStreamOffsets = 2;

// `nominal` tilted by `angle_rad` towards a uniformly random perpendicular direction.
Eigen::Vector3d Tilt(const Eigen::Vector3d& nominal, double angle_rad, Rng* rng) {
  const Eigen::Vector3d n0 = nominal.normalized();
  Eigen::Vector3d p;
  do {
    const Eigen::Vector3d v = rng->UnitVector();
    p = v - v.dot(n0) * n0;
  } while (p.norm() < 1e-3);
  p.normalize();
  return (std::cos(angle_rad) * n0 + std::sin(angle_rad) * p).normalized();
}

}  // namespace

HelmetDescription HelmetTruth::Description() const {
  HelmetDescription d;
  for (const AccelerometerTruth& a : accelerometers)
    d.accelerometers.push_back(a.channel);
  for (const GyroscopeTruth& g : gyroscopes) d.gyroscopes.push_back(g.channel);
  d.sites = sites;
  for (const MarkerSpec& m : markers) d.markers.push_back(m.name);
  return d;
}

HelmetTruth MakeHelmetTruth(const TruthOptions& options, uint64_t seed) {
  Rng rng(StreamSeed(seed, kStreamHelmet));
  HelmetTruth h;
  int channel = 0;
  for (const SiteSpec& spec : options.sites) {
    Site site{spec.name, {}};
    for (const Eigen::Vector3d& nominal : spec.nominal_axes) {
      AccelerometerTruth a;
      a.channel = "acc_" + std::to_string(++channel);
      a.site = spec.name;
      a.site_centre_mm = spec.centre_mm;
      a.position_mm = spec.centre_mm +
                      options.element_offset_mm *
                          Eigen::Vector3d(rng.Gaussian(), rng.Gaussian(), rng.Gaussian());
      const double tilt_deg =
          rng.Uniform(options.acc_misalignment_min_deg, options.acc_misalignment_max_deg);
      a.axis = Tilt(nominal, tilt_deg * kDegToRad, &rng);
      a.sensitivity = options.acc_sensitivity *
                      (1.0 + rng.Uniform(-1.0, 1.0) * options.acc_sensitivity_spread);
      a.offset_v =
          options.acc_offset_v + rng.Uniform(-1.0, 1.0) * options.acc_offset_spread_v;
      site.channels.push_back(a.channel);
      h.accelerometers.push_back(a);
    }
    h.sites.push_back(site);
    h.site_centres_mm.push_back(spec.centre_mm);
  }
  for (int j = 0; j < options.gyroscopes; ++j) {
    GyroscopeTruth g;
    g.channel = "gyro_" + std::to_string(j + 1);
    const double tilt_deg =
        rng.Uniform(options.gyro_misalignment_min_deg, options.gyro_misalignment_max_deg);
    g.axis = Tilt(Eigen::Vector3d::Unit(j), tilt_deg * kDegToRad, &rng);
    g.sensitivity = options.gyro_sensitivity *
                    (1.0 + rng.Uniform(-1.0, 1.0) * options.gyro_sensitivity_spread);
    g.offset_v =
        options.gyro_offset_v + rng.Uniform(-1.0, 1.0) * options.gyro_offset_spread_v;
    h.gyroscopes.push_back(g);
  }
  h.markers = options.markers;
  return h;
}

std::vector<SessionOffsetsTruth> MakeSessionOffsets(const HelmetTruth& helmet,
                                                    int sessions,
                                                    double drift_v,
                                                    uint64_t seed) {
  Rng rng(StreamSeed(seed, kStreamOffsets));
  std::vector<SessionOffsetsTruth> out;
  SessionOffsetsTruth current;
  for (const AccelerometerTruth& a : helmet.accelerometers)
    current.acc_v.push_back(a.offset_v);
  for (const GyroscopeTruth& g : helmet.gyroscopes) current.gyro_v.push_back(g.offset_v);
  for (int s = 0; s < sessions; ++s) {
    if (s > 0) {
      for (double& o : current.acc_v) o += drift_v * rng.Gaussian();
      for (double& o : current.gyro_v) o += drift_v * rng.Gaussian();
    }
    out.push_back(current);
  }
  return out;
}

Calibration TruthCalibration(const HelmetTruth& helmet,
                             const std::vector<SessionOffsetsTruth>& offsets,
                             const std::vector<std::string>& session_names,
                             double gravity_mm_s2) {
  Calibration c;
  c.gravity_mm_s2 = gravity_mm_s2;
  const SessionOffsetsTruth& last = offsets.back();
  for (size_t i = 0; i < helmet.accelerometers.size(); ++i) {
    const AccelerometerTruth& a = helmet.accelerometers[i];
    AccelerometerCalibration ac;
    ac.channel = a.channel;
    ac.sensitivity = a.sensitivity;
    ac.axis = a.axis;
    ac.offset = last.acc_v[i];
    ac.position_mm = a.position_mm;
    c.accelerometers.push_back(ac);
  }
  for (size_t j = 0; j < helmet.gyroscopes.size(); ++j) {
    const GyroscopeTruth& g = helmet.gyroscopes[j];
    GyroscopeCalibration gc;
    gc.channel = g.channel;
    gc.sensitivity = g.sensitivity;
    gc.axis = g.axis;
    gc.offset = last.gyro_v[j];
    c.gyroscopes.push_back(gc);
  }
  if (offsets.size() > 1) {
    for (size_t s = 0; s < offsets.size(); ++s) {
      SessionOffsets so;
      so.session = session_names[s];
      for (size_t i = 0; i < helmet.accelerometers.size(); ++i)
        so.channels.push_back(
            {helmet.accelerometers[i].channel, {offsets[s].acc_v[i], {}}});
      for (size_t j = 0; j < helmet.gyroscopes.size(); ++j)
        so.channels.push_back({helmet.gyroscopes[j].channel, {offsets[s].gyro_v[j], {}}});
      c.session_offsets.push_back(so);
    }
  }
  nlohmann::ordered_json& p = c.provenance;
  p["method"] = "simulator truth";
  nlohmann::ordered_json centres = nlohmann::ordered_json::object();
  for (size_t k = 0; k < helmet.sites.size(); ++k) {
    const Eigen::Vector3d& v = helmet.site_centres_mm[k];
    centres[helmet.sites[k].name] = {v.x(), v.y(), v.z()};
  }
  p["site_centres_mm"] = centres;
  nlohmann::ordered_json markers = nlohmann::ordered_json::object();
  for (const MarkerSpec& m : helmet.markers)
    markers[m.name] = {m.position_mm.x(), m.position_mm.y(), m.position_mm.z()};
  p["helmet_markers_mm"] = markers;
  return c;
}

}  // namespace shct::sim
