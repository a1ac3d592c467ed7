#pragma once
// The true helmet of a simulated campaign: every channel's sensitivity S, unit
// sensitive axis n, offset O and position r (SPEC §3), all in {H}, mm, V.
//
// Accelerometer elements are grouped in sites (SPEC §5.2). The SO wand touches the
// site CENTRE; each element sits element_offset_mm (rms per coordinate) away from it,
// so the wand measurement has a real, small, systematic position error per element
// (a triaxial package has its three sensing elements a few mm apart). truth.json holds
// the element positions; the site centres go to its provenance.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/helmet.h"
#include "sim/options.h"

namespace shct::sim {

struct AccelerometerTruth {
  std::string channel;             // acc_1 ...
  std::string site;                // s1 ...
  Eigen::Vector3d site_centre_mm;  // {H}: where the wand tip touches
  Eigen::Vector3d position_mm;     // {H}: the element itself (r_i of SPEC §3)
  Eigen::Vector3d axis;            // unit, {H} (n_i)
  double sensitivity = 0.0;        // V/(mm/s²) (S_i)
  double offset_v = 0.0;           // V (O_i), session 1
};

struct GyroscopeTruth {
  std::string channel;       // gyro_1 ...
  Eigen::Vector3d axis;      // unit, {H}
  double sensitivity = 0.0;  // V/(rad/s)
  double offset_v = 0.0;     // V, session 1
};

struct HelmetTruth {
  std::vector<AccelerometerTruth> accelerometers;
  std::vector<GyroscopeTruth> gyroscopes;
  std::vector<Site> sites;                       // name, channels
  std::vector<Eigen::Vector3d> site_centres_mm;  // same order as sites, {H}
  std::vector<MarkerSpec> markers;               // H1.., {H}

  // SPEC §5.2 description (no path).
  HelmetDescription Description() const;
};

// Draws the helmet from its nominal design (TruthOptions) with the manufacturing
// spread seeded by `seed`: S = S_nom (1 + U(±spread)), O = O_nom + U(±spread_v),
// n = nominal axis tilted by U[min, max] degrees in a uniformly random direction,
// r = site centre + N(0, element_offset_mm²) per coordinate. Channels are numbered in
// site order: acc_1, acc_2, ... ; gyros gyro_1.. along x, y, z of {H}.
HelmetTruth MakeHelmetTruth(const TruthOptions& options, uint64_t seed);

// Per-session offsets (V), accelerometers then gyros, in channel order. Session 1 has
// the helmet's own offsets; each later session adds an independent N(0, drift_v²)
// step per channel (a random walk), seeded by `seed`.
struct SessionOffsetsTruth {
  std::vector<double> acc_v;
  std::vector<double> gyro_v;
};
std::vector<SessionOffsetsTruth> MakeSessionOffsets(const HelmetTruth& helmet,
                                                    int sessions,
                                                    double drift_v,
                                                    uint64_t seed);

// The calibration JSON content of the truth (SPEC §5.4): S, n, r of every channel and
// the offsets of the LAST session at top level; with more than one session,
// session_offsets holds each session's ("session_1", ...). Provenance: method
// "simulator truth", seed, options, site centres and helmet markers in {H}.
Calibration TruthCalibration(const HelmetTruth& helmet,
                             const std::vector<SessionOffsetsTruth>& offsets,
                             const std::vector<std::string>& session_names,
                             double gravity_mm_s2);

}  // namespace shct::sim
