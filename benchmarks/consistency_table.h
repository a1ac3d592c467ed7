#pragma once
// The table the consistency benchmarks print (issue 18, "Measured, not asserted"):
// per class of calibrated quantity, how the errors against the simulator's truth
// compare with the σ the command reported. Shared by benchmarks/consistency_benchmark.cc
// (every command), refine_consistency_benchmark.cc and multipos_consistency_benchmark.cc
// (one command each, with their own knobs), so that the statistics and the
// calibration-against-truth comparison exist once. Header-only: benchmarks are single
// files (CMakeLists.txt globs benchmarks/*_benchmark.cc).
//
// A sample is one (seed, channel, coordinate) error e with its reported σ. Columns:
//   n        samples;  seeds: the seeds that gave any
//   rms_e    sqrt(mean e²)
//   rms_s    sqrt(mean σ²)
//   ratio    rms_e / rms_σ (pooled over channels of different σ, so the comparison
//            is with the rms σ)                                     target 0.8 – 1.25
//   mean_z2  mean (e/σ)²                                            target 0.7 – 1.4
//   +-       the standard error of mean_z2 from the seeds: the std over seeds of each
//            seed's own mean z², / √seeds (see below)
//   bias_z   mean e/σ (scalars; "-" for an axis angle, which is ≥ 0)
//   max|z|   largest |e/σ|
//   verdict  "ok" when both ratio and mean_z² are in target, else "OUT OF TARGET"
// An axis sample is the angle between the estimated and the true axis, e ≥ 0, with σ =
// std.axis_deg = sqrt(trace of the 2×2 tangent covariance), so that E[e²] = σ² when
// consistent (SPEC §5.4).
//
// Errors common to the channels of a campaign. Some errors are one draw per seed and
// shared by every channel (and frame) of it: g₀, the rig geometry and encoder zeros
// when they are not refined, the tip length, the marker model, the calibration part
// of a kinematics σ (the same in every frame of a trial), the calibration of the
// helmet under the impacts. Pooled over the channels of a seed such errors are not
// independent samples: mean_z2 is still right in expectation (E[z²] = 1 for each
// sample whatever the correlation), but it spreads as if there were about `seeds`
// samples, not `n`. Hence the +- column, computed from the seeds alone (independent
// by construction), and `seeds` itself: read a class against its +-, not against n.
// With one seed the +- is left out ("-").
//
// Class names, units and column heads are ASCII, so that printf's widths align them.
//
// Example:
//   ConsistencyTable table;
//   AddAccelerometerSamples(&table, "dp", seed, dp.calibration, truth, kAllAccParams);
//   table.Print(stdout);

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "models/geometry.h"

namespace shct::bench {

// The targets (issue 18): ratio and mean z².
constexpr double kRatioLo = 0.8, kRatioHi = 1.25;
constexpr double kMeanZ2Lo = 0.7, kMeanZ2Hi = 1.4;

inline int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}
inline double EnvDouble(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atof(v) : fallback;
}
inline std::string EnvString(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

struct ClassStats {
  std::string name, unit;
  bool angle = false;
  size_t n = 0;
  double e2 = 0.0, s2 = 0.0, z = 0.0, z2 = 0.0, zmax = 0.0;
  std::map<int, std::pair<double, size_t>> per_seed;  // seed → (Σ z², n)
  void Add(int seed, double e, double sigma) {
    const double zz = e / sigma;
    ++n;
    e2 += e * e;
    s2 += sigma * sigma;
    z += zz;
    z2 += zz * zz;
    zmax = std::max(zmax, std::abs(zz));
    auto& p = per_seed[seed];
    p.first += zz * zz;
    ++p.second;
  }
  double MeanZ2() const { return n ? z2 / static_cast<double>(n) : 0.0; }
  double Ratio() const { return s2 > 0 ? std::sqrt(e2 / s2) : 0.0; }
  // Standard error of MeanZ2 from the seeds' own means (header); < 0 with < 2 seeds.
  double SeedStandardError() const {
    const size_t k = per_seed.size();
    if (k < 2) return -1.0;
    double m = 0.0, m2 = 0.0;
    for (const auto& [seed, p] : per_seed) {
      const double v = p.first / static_cast<double>(p.second);
      m += v;
      m2 += v * v;
    }
    m /= static_cast<double>(k);
    const double var = std::max(0.0, (m2 - k * m * m) / static_cast<double>(k - 1));
    return std::sqrt(var / static_cast<double>(k));
  }
  bool InTarget() const {
    const double r = Ratio(), m = MeanZ2();
    return r >= kRatioLo && r <= kRatioHi && m >= kMeanZ2Lo && m <= kMeanZ2Hi;
  }
};

// Classes in the order first used.
class ConsistencyTable {
 public:
  ClassStats& Class(const std::string& name,
                    const std::string& unit,
                    bool angle = false) {
    for (ClassStats& c : classes_)
      if (c.name == name) return c;
    ClassStats c;
    c.name = name;
    c.unit = unit;
    c.angle = angle;
    classes_.push_back(c);
    return classes_.back();
  }
  // One sample; a σ that is not > 0 and finite is counted (NonPositiveSigma) instead.
  void Add(int seed,
           const std::string& name,
           const std::string& unit,
           double e,
           double sigma,
           bool angle = false) {
    if (!(sigma > 0.0) || !std::isfinite(sigma) || !std::isfinite(e)) {
      ++bad_sigma_[name];
      return;
    }
    Class(name, unit, angle).Add(seed, e, sigma);
    if (samples_ != nullptr)
      std::fprintf(samples_, "%s,%d,%.9g,%.9g\n", name.c_str(), seed, e, sigma);
  }
  // Every sample also written as a CSV line "class,seed,e,sigma" (null: none).
  void SetSampleFile(std::FILE* f) {
    samples_ = f;
    if (f) std::fprintf(f, "class,seed,e,sigma\n");
  }
  const std::vector<ClassStats>& classes() const { return classes_; }
  const std::map<std::string, int>& bad_sigma() const { return bad_sigma_; }
  bool AllInTarget() const {
    for (const ClassStats& c : classes_)
      if (!c.InTarget()) return false;
    return !classes_.empty();
  }
  // The table (header comment), then the targets' line.
  void Print(std::FILE* out) const {
    std::fprintf(out, "%-20s %-6s %6s %5s %11s %11s %6s %7s %6s %7s %6s  %s\n", "class",
                 "unit", "n", "seeds", "rms_e", "rms_s", "ratio", "mean_z2", "+-",
                 "bias_z", "max|z|", "verdict");
    for (const ClassStats& s : classes_) {
      if (s.n == 0) continue;
      const double nn = static_cast<double>(s.n);
      char bias[32], se[32];
      if (s.angle)
        std::snprintf(bias, sizeof bias, "%7s", "-");
      else
        std::snprintf(bias, sizeof bias, "%+7.3f", s.z / nn);
      const double sse = s.SeedStandardError();
      if (sse < 0)
        std::snprintf(se, sizeof se, "%6s", "-");
      else
        std::snprintf(se, sizeof se, "%6.3f", sse);
      std::fprintf(out,
                   "%-20s %-6s %6zu %5zu %11.4g %11.4g %6.3f %7.3f %s %s %6.2f  %s\n",
                   s.name.c_str(), s.unit.c_str(), s.n, s.per_seed.size(),
                   std::sqrt(s.e2 / nn), std::sqrt(s.s2 / nn), s.Ratio(), s.MeanZ2(), se,
                   bias, s.zmax, s.InTarget() ? "ok" : "OUT OF TARGET");
    }
    for (const auto& [name, count] : bad_sigma_)
      std::fprintf(out, "%s: %d samples without a σ > 0 (left out)\n", name.c_str(),
                   count);
    std::fprintf(out, "targets: ratio %.2f - %.2f, mean_z2 %.1f - %.1f: %s\n", kRatioLo,
                 kRatioHi, kMeanZ2Lo, kMeanZ2Hi,
                 AllInTarget() ? "all met" : "NOT all met");
  }

 private:
  std::vector<ClassStats> classes_;
  std::map<std::string, int> bad_sigma_;
  std::FILE* samples_ = nullptr;
};

// Which parameters of a channel to compare (a procedure that does not estimate one
// copies it, e.g. MP's positions from SO).
struct ParamSet {
  bool sensitivity = true, axis = true, offset = true, position = true;
};
constexpr ParamSet kAllParams{};
constexpr ParamSet kNoPosition{true, true, true, false};
constexpr ParamSet kPositionOnly{false, false, false, true};

// Samples of every accelerometer of `estimate` found in `truth` and carrying a std,
// into classes "<prefix> S" (% of S_true), "<prefix> n" (deg), "<prefix> O" (mV),
// "<prefix> r_x/y/z" (mm; only with std.position_mm). Returns the channels without a
// std (or, for positions, without std.position_mm).
inline int AddAccelerometerSamples(ConsistencyTable* t,
                                   const std::string& prefix,
                                   int seed,
                                   const Calibration& estimate,
                                   const Calibration& truth,
                                   ParamSet p = kAllParams) {
  int no_std = 0;
  for (const AccelerometerCalibration& a : estimate.accelerometers) {
    const AccelerometerCalibration* tr = truth.FindAccelerometer(a.channel);
    if (tr == nullptr) continue;
    if (!a.std || (p.position && !a.std->position_mm)) {
      ++no_std;
      if (!a.std) continue;
    }
    const AccelerometerStd& s = *a.std;
    if (p.sensitivity)
      t->Add(seed, prefix + " S", "%",
             100.0 * (a.sensitivity - tr->sensitivity) / tr->sensitivity,
             100.0 * s.sensitivity / tr->sensitivity);
    if (p.axis)
      t->Add(seed, prefix + " n", "deg", AngleBetweenDeg(a.axis, tr->axis), s.axis_deg,
             /*angle=*/true);
    if (p.offset)
      t->Add(seed, prefix + " O", "mV", 1e3 * (a.offset - tr->offset), 1e3 * s.offset);
    if (p.position && s.position_mm) {
      static const char* kAxis[] = {" r_x", " r_y", " r_z"};
      for (int k = 0; k < 3; ++k)
        t->Add(seed, prefix + kAxis[k], "mm", a.position_mm[k] - tr->position_mm[k],
               (*s.position_mm)[k]);
    }
  }
  return no_std;
}

// As above for the gyros: "<prefix> S" (%), "<prefix> n" (deg), "<prefix> O" (mV).
inline int AddGyroscopeSamples(ConsistencyTable* t,
                               const std::string& prefix,
                               int seed,
                               const Calibration& estimate,
                               const Calibration& truth) {
  int no_std = 0;
  for (const GyroscopeCalibration& g : estimate.gyroscopes) {
    const GyroscopeCalibration* tr = truth.FindGyroscope(g.channel);
    if (tr == nullptr) continue;
    if (!g.std) {
      ++no_std;
      continue;
    }
    t->Add(seed, prefix + " S", "%",
           100.0 * (g.sensitivity - tr->sensitivity) / tr->sensitivity,
           100.0 * g.std->sensitivity / tr->sensitivity);
    t->Add(seed, prefix + " n", "deg", AngleBetweenDeg(g.axis, tr->axis), g.std->axis_deg,
           /*angle=*/true);
    t->Add(seed, prefix + " O", "mV", 1e3 * (g.offset - tr->offset), 1e3 * g.std->offset);
  }
  return no_std;
}

}  // namespace shct::bench
