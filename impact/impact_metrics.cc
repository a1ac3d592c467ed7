// Head-impact criteria; see impact/impact_metrics.h.
#include "impact/impact_metrics.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "core/progress.h"

namespace shct {
namespace {

// FMVSS 208 S6.2 windows, s.
constexpr double kHic15WindowS = 0.015;
constexpr double kHic36WindowS = 0.036;
// FMVSS 218 S5.1 dwell thresholds, g.
constexpr double kDwellLowG = 150.0;
constexpr double kDwellHighG = 200.0;
// Largest accepted deviation of a time stamp from the uniform grid, in intervals: the
// project's reader default (core/trial.h, why a quarter).
constexpr double kMaxGridDeviation = 0.25;

constexpr double kMmS2PerG = 1000.0 * kStandardGravityMS2;

std::vector<double> Component(const KinematicsSeries& s,
                              Eigen::Vector3d KinematicsSample::*field,
                              int axis) {
  std::vector<double> v(s.size());
  for (size_t f = 0; f < s.size(); ++f) v[f] = (s[f].*field)(axis);
  return v;
}

std::string Num(double v, const char* format) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

}  // namespace

Status MonteCarloOptions::Check() const {
  if (draws < 0 || draws == 1)
    return Status::Error("--sigma_draws=" + std::to_string(draws) +
                         ": expected 0 (no σ) or at least 2");
  return Status::Ok();
}

StatusOr<CfcStandard> ParseCfcStandard(const std::string& name) {
  if (name == "sae") return CfcStandard::kSaeJ211;
  if (name == "iso") return CfcStandard::kIso6487;
  return Status::Error("--cfc_standard=" + name + ": expected sae or iso");
}

Status ImpactOptions::Check() const {
  const std::pair<const char*, double> cfcs[] = {{"linear acceleration", a_cfc},
                                                 {"angular velocity", w_cfc},
                                                 {"angular acceleration", wdot_cfc}};
  for (const auto& [what, cfc] : cfcs) {
    if (!(std::isfinite(cfc) && cfc >= 0.0)) {
      return Status::Error(std::string(what) +
                           ": CFC must be a number of Hz >= 0 (0 = no filter)");
    }
  }
  for (int i = 0; i < 3; ++i) {
    if (!(std::isfinite(bric_critical_rad_s(i)) && bric_critical_rad_s(i) > 0.0)) {
      return Status::Error("BrIC critical angular velocities must be > 0 rad/s");
    }
  }
  return Status::Ok();
}

double DurationAbove(const std::vector<double>& t,
                     const std::vector<double>& x,
                     double threshold) {
  CHECK_EQ(t.size(), x.size());
  double total = 0.0;
  for (size_t k = 0; k + 1 < t.size(); ++k) {
    const double h = t[k + 1] - t[k];
    const bool above0 = x[k] > threshold, above1 = x[k + 1] > threshold;
    if (above0 && above1) {
      total += h;
    } else if (above0 != above1) {
      // The interpolant crosses the threshold at fraction (thr − x0)/(x1 − x0).
      const double f = (threshold - x[k]) / (x[k + 1] - x[k]);
      total += above0 ? f * h : (1.0 - f) * h;
    }
  }
  return total;
}

SignedPeak PeakOf(const std::vector<double>& t, const std::vector<double>& x) {
  CHECK_EQ(t.size(), x.size());
  SignedPeak p;
  if (t.empty()) return p;
  p.t = t[0];
  for (size_t k = 0; k < x.size(); ++k) {
    if (std::abs(x[k]) > std::abs(p.value)) {
      p.value = x[k];
      p.t = t[k];
    }
  }
  return p;
}

double ComputeBric(const Eigen::Vector3d& peak_abs_w_rad_s,
                   const Eigen::Vector3d& critical_rad_s) {
  return peak_abs_w_rad_s.cwiseAbs().cwiseQuotient(critical_rad_s).norm();
}

StatusOr<double> UniformSampleRate(const KinematicsSeries& series) {
  const size_t n = series.size();
  if (n < 3) {
    return Status::Error(std::to_string(n) +
                         " frame(s): impact metrics need at least 3 frames");
  }
  const double t0 = series.front().t;
  const double interval = (series.back().t - t0) / static_cast<double>(n - 1);
  if (!(interval > 0.0)) return Status::Error("t does not increase");
  for (size_t f = 1; f + 1 < n; ++f) {
    const double off =
        (series[f].t - (t0 + static_cast<double>(f) * interval)) / interval;
    if (std::abs(off) > kMaxGridDeviation) {
      return Status::Error("frame " + std::to_string(f) +
                           " (t = " + Num(series[f].t, "%.6g") + " s) is " +
                           Num(std::abs(off), "%.2f") +
                           " intervals off the uniform grid of the record (mean " +
                           Num(interval * 1e3, "%.4g") +
                           " ms); the CFC filters need uniform sampling (a lost frame, "
                           "gap or rate change?)");
    }
  }
  return 1.0 / interval;
}

StatusOr<KinematicsSeries> FilterImpactKinematics(const KinematicsSeries& series,
                                                  const ImpactOptions& options,
                                                  Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(options.Check());
  StatusOr<double> rate = UniformSampleRate(series);
  if (!rate.ok()) return rate.status();
  struct Quantity {
    const char* what;
    double cfc;
    Eigen::Vector3d KinematicsSample::*field;
  };
  const Quantity quantities[] = {
      {"linear acceleration", options.a_cfc, &KinematicsSample::a},
      {"angular velocity", options.w_cfc, &KinematicsSample::w},
      {"angular acceleration", options.wdot_cfc, &KinematicsSample::wdot}};
  KinematicsSeries out = series;
  for (size_t f = 0; f < out.size(); ++f)
    out[f].t = series.front().t + static_cast<double>(f) / *rate;
  for (const Quantity& q : quantities) {
    SHCT_RETURN_IF_ERROR(CheckCfc(q.cfc, *rate, options.standard, q.what));
    if (warnings != nullptr) {
      if (auto w = CfcSampleRateWarning(q.cfc, *rate, q.what)) warnings->push_back({*w});
    }
    for (int axis = 0; axis < 3; ++axis) {
      const std::vector<double> y =
          CfcFilter(Component(series, q.field, axis), q.cfc, *rate, options.standard);
      for (size_t f = 0; f < out.size(); ++f) (out[f].*(q.field))(axis) = y[f];
    }
  }
  return out;
}

ImpactMetrics ComputeMetricsOfFiltered(const KinematicsSeries& filtered,
                                       const ImpactOptions& options) {
  ImpactMetrics m;
  const size_t n = filtered.size();
  std::vector<double> t(n), a_g(n), w(n), wdot(n);
  for (size_t f = 0; f < n; ++f) {
    t[f] = filtered[f].t;
    a_g[f] = filtered[f].a.norm() / kMmS2PerG;
    w[f] = filtered[f].w.norm();
    wdot[f] = filtered[f].wdot.norm();
  }
  m.hic15 = ComputeHic(t, a_g, kHic15WindowS);
  m.hic36 = ComputeHic(t, a_g, kHic36WindowS);
  const SignedPeak pa = PeakOf(t, a_g);
  m.peak_a_g = pa.value;
  m.peak_a_m_s2 = pa.value * kStandardGravityMS2;
  m.peak_a_t = pa.t;
  m.dwell_150g_s = DurationAbove(t, a_g, kDwellLowG);
  m.dwell_200g_s = DurationAbove(t, a_g, kDwellHighG);
  const SignedPeak pw = PeakOf(t, w);
  m.peak_w_rad_s = pw.value;
  m.peak_w_t = pw.t;
  const SignedPeak pwd = PeakOf(t, wdot);
  m.peak_wdot_rad_s2 = pwd.value;
  m.peak_wdot_t = pwd.t;
  Eigen::Vector3d w_abs;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> a_axis = Component(filtered, &KinematicsSample::a, axis);
    for (double& v : a_axis) v /= kMmS2PerG;
    m.a_g[axis] = PeakOf(t, a_axis);
    m.w_rad_s[axis] = PeakOf(t, Component(filtered, &KinematicsSample::w, axis));
    m.wdot_rad_s2[axis] = PeakOf(t, Component(filtered, &KinematicsSample::wdot, axis));
    w_abs(axis) = std::abs(m.w_rad_s[axis].value);
  }
  m.bric = ComputeBric(w_abs, options.bric_critical_rad_s);
  return m;
}

StatusOr<ImpactMetrics> ComputeImpactMetrics(const KinematicsSeries& series,
                                             const ImpactOptions& options,
                                             Warnings* warnings) {
  StatusOr<KinematicsSeries> filtered = FilterImpactKinematics(series, options, warnings);
  if (!filtered.ok()) return filtered.status();
  return ComputeMetricsOfFiltered(*filtered, options);
}

const std::vector<std::string>& ImpactMetricNames() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> v = {"hic15",    "hic15_t1_ms", "hic15_t2_ms",
                                  "hic36",    "hic36_t1_ms", "hic36_t2_ms",
                                  "peak_a_g", "peak_a_m_s2", "peak_a_t_ms"};
    const char* axes[] = {"x", "y", "z"};
    for (const char* x : axes) {
      v.push_back(std::string("peak_a_") + x + "_g");
      v.push_back(std::string("peak_a_") + x + "_t_ms");
    }
    v.push_back("dwell_150g_ms");
    v.push_back("dwell_200g_ms");
    v.push_back("peak_w_rad_s");
    v.push_back("peak_w_t_ms");
    for (const char* x : axes) {
      v.push_back(std::string("peak_w_") + x + "_rad_s");
      v.push_back(std::string("peak_w_") + x + "_t_ms");
    }
    v.push_back("peak_wdot_rad_s2");
    v.push_back("peak_wdot_t_ms");
    for (const char* x : axes) {
      v.push_back(std::string("peak_wdot_") + x + "_rad_s2");
      v.push_back(std::string("peak_wdot_") + x + "_t_ms");
    }
    v.push_back("bric");
    return v;
  }();
  return kNames;
}

std::vector<double> FlattenImpactMetrics(const ImpactMetrics& m) {
  constexpr double kMs = 1e3;
  std::vector<double> v = {m.hic15.value, m.hic15.t1 * kMs, m.hic15.t2 * kMs,
                           m.hic36.value, m.hic36.t1 * kMs, m.hic36.t2 * kMs,
                           m.peak_a_g,    m.peak_a_m_s2,    m.peak_a_t * kMs};
  for (const SignedPeak& p : m.a_g) {
    v.push_back(p.value);
    v.push_back(p.t * kMs);
  }
  v.push_back(m.dwell_150g_s * kMs);
  v.push_back(m.dwell_200g_s * kMs);
  v.push_back(m.peak_w_rad_s);
  v.push_back(m.peak_w_t * kMs);
  for (const SignedPeak& p : m.w_rad_s) {
    v.push_back(p.value);
    v.push_back(p.t * kMs);
  }
  v.push_back(m.peak_wdot_rad_s2);
  v.push_back(m.peak_wdot_t * kMs);
  for (const SignedPeak& p : m.wdot_rad_s2) {
    v.push_back(p.value);
    v.push_back(p.t * kMs);
  }
  v.push_back(m.bric);
  CHECK_EQ(v.size(), ImpactMetricNames().size());
  return v;
}

ImpactCurves CurvesOf(const KinematicsSeries& filtered) {
  ImpactCurves c;
  const size_t n = filtered.size();
  c.t_ms.resize(n);
  c.a_g.resize(n);
  for (int i = 0; i < 3; ++i) {
    c.w_rad_s[i].resize(n);
    c.wdot_rad_s2[i].resize(n);
  }
  for (size_t f = 0; f < n; ++f) {
    c.t_ms[f] = filtered[f].t * 1e3;
    c.a_g[f] = filtered[f].a.norm() / kMmS2PerG;
    for (int i = 0; i < 3; ++i) {
      c.w_rad_s[i][f] = filtered[f].w(i);
      c.wdot_rad_s2[i][f] = filtered[f].wdot(i);
    }
  }
  return c;
}

namespace {

// Welford's running mean and sum of squared deviations (no cancellation).
class RunningStd {
 public:
  explicit RunningStd(size_t k) : mean_(k, 0.0), m2_(k, 0.0) {}
  void Add(const std::vector<double>& v) {
    ++n_;
    for (size_t i = 0; i < mean_.size(); ++i) {
      const double delta = v[i] - mean_[i];
      mean_[i] += delta / static_cast<double>(n_);
      m2_[i] += delta * (v[i] - mean_[i]);
    }
  }
  std::vector<double> Std() const {
    std::vector<double> s(mean_.size());
    for (size_t i = 0; i < s.size(); ++i)
      s[i] = std::sqrt(m2_[i] / static_cast<double>(n_ - 1));
    return s;
  }

 private:
  std::vector<double> mean_, m2_;
  size_t n_ = 0;
};

// The curves as one vector (a_g, w x/y/z, wdot x/y/z) and back.
std::vector<double> FlattenCurves(const ImpactCurves& c) {
  std::vector<double> v(c.a_g);
  for (int i = 0; i < 3; ++i) v.insert(v.end(), c.w_rad_s[i].begin(), c.w_rad_s[i].end());
  for (int i = 0; i < 3; ++i)
    v.insert(v.end(), c.wdot_rad_s2[i].begin(), c.wdot_rad_s2[i].end());
  return v;
}

ImpactCurves UnflattenCurves(const std::vector<double>& v, std::vector<double> t_ms) {
  const size_t n = t_ms.size();
  ImpactCurves c;
  c.t_ms = std::move(t_ms);
  const auto part = [&](size_t k) {
    return std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(k * n),
                               v.begin() + static_cast<std::ptrdiff_t>((k + 1) * n));
  };
  c.a_g = part(0);
  for (int i = 0; i < 3; ++i) {
    c.w_rad_s[i] = part(1 + i);
    c.wdot_rad_s2[i] = part(4 + i);
  }
  return c;
}

}  // namespace

StatusOr<std::vector<double>> MonteCarloImpactSigma(const KinematicsDraw& draw,
                                                    const ImpactOptions& options,
                                                    const MonteCarloOptions& mc,
                                                    ImpactCurves* curves_sigma) {
  if (mc.draws < 2) return Status::Error("Monte Carlo σ needs at least 2 draws");
  std::mt19937_64 rng(mc.seed);
  RunningStd metrics(ImpactMetricNames().size());
  std::optional<RunningStd> curves;
  std::vector<double> t_ms;
  for (int d = 0; d < mc.draws; ++d) {
    if (mc.proceed && !mc.proceed()) return Status::Error(kCancelledMessage);
    const KinematicsSeries realisation = draw(rng);
    StatusOr<KinematicsSeries> filtered =
        FilterImpactKinematics(realisation, options, nullptr);
    if (!filtered.ok()) return filtered.status();
    metrics.Add(FlattenImpactMetrics(ComputeMetricsOfFiltered(*filtered, options)));
    if (curves_sigma != nullptr) {
      const ImpactCurves c = CurvesOf(*filtered);
      if (!curves) {
        curves.emplace(7 * c.t_ms.size());
        t_ms = c.t_ms;
      } else if (c.t_ms.size() != t_ms.size()) {
        return Status::Error("Monte Carlo draw " + std::to_string(d) + " has " +
                             std::to_string(c.t_ms.size()) + " frames, the first had " +
                             std::to_string(t_ms.size()));
      }
      curves->Add(FlattenCurves(c));
    }
  }
  if (curves_sigma != nullptr) *curves_sigma = UnflattenCurves(curves->Std(), t_ms);
  return metrics.Std();
}

KinematicsDraw MakeIndependentFrameDraw(KinematicsSeries nominal,
                                        KinematicsSeries sigma) {
  CHECK_EQ(nominal.size(), sigma.size()) << "MakeIndependentFrameDraw: lengths differ";
  return [nominal = std::move(nominal), sigma = std::move(sigma)](std::mt19937_64& rng) {
    std::normal_distribution<double> normal(0.0, 1.0);
    KinematicsSeries out = nominal;
    for (size_t f = 0; f < out.size(); ++f) {
      for (int i = 0; i < 3; ++i) {
        out[f].wdot(i) += sigma[f].wdot(i) * normal(rng);
        out[f].a(i) += sigma[f].a(i) * normal(rng);
        out[f].w(i) += sigma[f].w(i) * normal(rng);
      }
    }
    return out;
  };
}

namespace {

// Lower Cholesky factor of the 3×3 covariance with axis σ `sd` and correlations
// r = (xy, xz, yz); a pivot ≤ 0 (a zero σ, rounding of a singular matrix) gives a zero
// column from there, so the factor stays real and continuous in the inputs.
Eigen::Matrix3d CommonFactor(const Eigen::Vector3d& sd, const Eigen::Vector3d& r) {
  Eigen::Matrix3d c;
  c << sd[0] * sd[0], r[0] * sd[0] * sd[1], r[1] * sd[0] * sd[2],  //
      r[0] * sd[0] * sd[1], sd[1] * sd[1], r[2] * sd[1] * sd[2],   //
      r[1] * sd[0] * sd[2], r[2] * sd[1] * sd[2], sd[2] * sd[2];
  Eigen::Matrix3d l = Eigen::Matrix3d::Zero();
  for (int j = 0; j < 3; ++j) {
    double d = c(j, j);
    for (int k = 0; k < j; ++k) d -= l(j, k) * l(j, k);
    if (!(d > 1e-12 * c(j, j))) continue;  // column j stays 0
    l(j, j) = std::sqrt(d);
    for (int i = j + 1; i < 3; ++i) {
      double v = c(i, j);
      for (int k = 0; k < j; ++k) v -= l(i, k) * l(j, k);
      l(i, j) = v / l(j, j);
    }
  }
  return l;
}

}  // namespace

KinematicsDraw MakeCommonAndFrameDraw(KinematicsSeries nominal,
                                      const KinematicsSeries& common_sigma,
                                      const KinematicsSeries& common_correlation,
                                      KinematicsSeries frame_sigma) {
  CHECK(nominal.size() == common_sigma.size() &&
        nominal.size() == common_correlation.size() &&
        nominal.size() == frame_sigma.size())
      << "MakeCommonAndFrameDraw: lengths differ";
  // Per frame the three factors (ω̇, a, ω), built once.
  std::vector<std::array<Eigen::Matrix3d, 3>> factor(nominal.size());
  for (size_t f = 0; f < nominal.size(); ++f) {
    factor[f][0] = CommonFactor(common_sigma[f].wdot, common_correlation[f].wdot);
    factor[f][1] = CommonFactor(common_sigma[f].a, common_correlation[f].a);
    factor[f][2] = CommonFactor(common_sigma[f].w, common_correlation[f].w);
  }
  return [nominal = std::move(nominal), factor = std::move(factor),
          frame_sigma = std::move(frame_sigma)](std::mt19937_64& rng) {
    std::normal_distribution<double> normal(0.0, 1.0);
    // The common part: one z per output and axis for the whole draw.
    Eigen::Vector3d z[3];
    for (Eigen::Vector3d& v : z)
      v = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    KinematicsSeries out = nominal;
    for (size_t f = 0; f < out.size(); ++f) {
      out[f].wdot += factor[f][0] * z[0];
      out[f].a += factor[f][1] * z[1];
      out[f].w += factor[f][2] * z[2];
      for (int i = 0; i < 3; ++i) {
        out[f].wdot(i) += frame_sigma[f].wdot(i) * normal(rng);
        out[f].a(i) += frame_sigma[f].a(i) * normal(rng);
        out[f].w(i) += frame_sigma[f].w(i) * normal(rng);
      }
    }
    return out;
  };
}

}  // namespace shct
