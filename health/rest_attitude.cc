// The rest trial's attitude against the calibration's offsets; see
// health/rest_attitude.h.
#include "health/rest_attitude.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>

#include "core/units.h"
#include "estimators/chi_square.h"
#include "health/channel_selection.h"
#include "health/rest_check.h"

namespace shct {
namespace {

std::string Name(const Trial& t) { return t.path.empty() ? "rest trial" : t.path; }

std::string Fmt(const char* format, double x) {
  char b[64];
  std::snprintf(b, sizeof b, format, x);
  return b;
}

// "[0.00, 0.21, -0.98]"
std::string Vec(const Eigen::Vector3d& v) {
  // Rounded first, then + 0.0: no "-0.00".
  const auto r = [](double x) { return std::round(100.0 * x) / 100.0 + 0.0; };
  char b[96];
  std::snprintf(b, sizeof b, "[%.2f, %.2f, %.2f]", r(v.x()), r(v.y()), r(v.z()));
  return b;
}

// Two unit vectors completing u to an orthonormal basis.
void TangentBasis(const Eigen::Vector3d& u, Eigen::Vector3d* b1, Eigen::Vector3d* b2) {
  const Eigen::Vector3d seed =
      std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  *b1 = (seed - seed.dot(u) * u).normalized();
  *b2 = u.cross(*b1);
}

// The σ' used by the Birge-scaled test and its angle: "1.1°".
std::string Deg(double d) { return Fmt(d >= 10.0 ? "%.1f°" : "%.2g°", d); }

}  // namespace

Status RestAttitudeOptions::Check() const {
  if (!(offset_tolerance_mm_s2 > 0.0) || !std::isfinite(offset_tolerance_mm_s2))
    return Status::Error(
        "rest attitude check: offset_tolerance_mm_s2 (--rest_offset_tolerance_mm_s2) "
        "must be a finite number > 0 (mm/s²), got " +
        Fmt("%g", offset_tolerance_mm_s2));
  if (!(false_alarm > 0.0 && false_alarm <= 0.5))
    return Status::Error(
        "rest attitude check: false_alarm (--rest_attitude_false_alarm) must be in "
        "(0, 0.5], got " +
        Fmt("%g", false_alarm));
  return Status::Ok();
}

double RestAttitudeOptions::TiltThreshold() const { return -2.0 * std::log(false_alarm); }

std::string RestAttitudeFit::Summary() const {
  std::string s =
      "rest attitude: " + Deg(tilt_deg) + " ± " + Deg(tilt_sigma_deg) +
      " from the stated one (χ² " + Fmt("%.3g", chi2_tilt) + " of 2, refused above " +
      Fmt("%.3g", tilt_threshold) + "); detects ≥ " + Deg(detectable_deg) +
      "; offsets' day-to-day σ " + Fmt("%.3g", tau_mm_s2) + " mm/s² (" +
      (sessions >= 2 ? "from the calibration's " + std::to_string(sessions) + " sessions"
                     : std::string("stated tolerance")) +
      ")";
  if (!residual_consistent)
    s += "; the channels disagree (residual χ² " + Fmt("%.3g", chi2_residual) + " of " +
         std::to_string(dof) + ")";
  return s;
}

StatusOr<RestAttitudeFit> FitRestAttitude(
    const Calibration& c,
    const Trial& rest,
    const std::vector<RestChannelStats>& stats,
    const Eigen::Vector3d& gravity_direction_in_helmet,
    const RestAttitudeOptions& options) {
  SHCT_RETURN_IF_ERROR(options.Check());
  const std::string name = Name(rest);
  const int n = static_cast<int>(c.accelerometers.size());
  if (n < 3)
    return Status::Error(name +
                         ": the rest attitude check needs at least 3 accelerometers, the "
                         "calibration has " +
                         std::to_string(n));
  if (!gravity_direction_in_helmet.allFinite() ||
      !(gravity_direction_in_helmet.norm() > 0.0))
    return Status::Error(name +
                         ": the stated direction of gravity in {H} is not a "
                         "non-zero finite vector");
  if (rest.frames() == 0) return Status::Error(name + ": the rest trial has no frames");
  const double g0 = c.gravity_mm_s2;

  RestAttitudeFit fit;
  fit.stated_gravity = gravity_direction_in_helmet.normalized();
  fit.channels = static_cast<size_t>(n);

  // ---- τ and the reference offsets (header).
  // Sessions' offsets per accelerometer, in the calibration's listing order.
  std::vector<std::vector<double>> per_session(n);
  for (const SessionOffsets& s : c.session_offsets)
    for (int i = 0; i < n; ++i)
      if (std::optional<double> o =
              c.SessionOffset(s.session, c.accelerometers[i].channel))
        per_session[i].push_back(*o);
  double ss = 0.0;
  int dof_tau = 0;
  for (int i = 0; i < n; ++i) {
    const std::vector<double>& o = per_session[i];
    if (o.size() < 2) continue;
    const double mean = std::accumulate(o.begin(), o.end(), 0.0) / o.size();
    for (double x : o) {
      const double d = (x - mean) / c.accelerometers[i].sensitivity;
      ss += d * d;
    }
    dof_tau += static_cast<int>(o.size()) - 1;
  }
  Eigen::VectorXd reference(n), tau2(n);
  if (dof_tau > 0) {
    fit.sessions = static_cast<int>(c.session_offsets.size());
    fit.tau_mm_s2 = std::sqrt(ss / dof_tau);
    for (int i = 0; i < n; ++i) {
      const std::vector<double>& o = per_session[i];
      if (o.size() >= 2) {
        reference[i] = std::accumulate(o.begin(), o.end(), 0.0) / o.size();
        tau2[i] = fit.tau_mm_s2 * fit.tau_mm_s2 * (1.0 + 1.0 / o.size());
      } else {  // a channel not in two sessions: its own offset, scattering by 2τ²
        reference[i] = c.accelerometers[i].offset;
        tau2[i] = 2.0 * fit.tau_mm_s2 * fit.tau_mm_s2;
      }
    }
  } else {
    fit.sessions = 0;
    fit.tau_mm_s2 = options.offset_tolerance_mm_s2;
    for (int i = 0; i < n; ++i) {
      reference[i] = c.accelerometers[i].offset;
      tau2[i] = fit.tau_mm_s2 * fit.tau_mm_s2;
    }
  }

  // ---- y_i, σ_i², n_i.
  const double frames = static_cast<double>(rest.frames());
  Eigen::VectorXd y(n), w(n);
  Eigen::MatrixXd axes(n, 3);
  for (int i = 0; i < n; ++i) {
    const AccelerometerCalibration& a = c.accelerometers[i];
    if (!rest.Has(a.channel))
      return Status::Error(name + ": no column '" + a.channel +
                           "' (the rest trial must hold every channel of the "
                           "calibration)");
    const std::vector<double>& v = rest.Column(a.channel);
    const double mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
    if (!std::isfinite(mean))
      return Status::Error(name + ": column '" + a.channel + "' is not finite");
    const RestChannelStats* st = nullptr;
    for (const RestChannelStats& s : stats)
      if (s.channel == a.channel) st = &s;
    if (st == nullptr)
      return Status::Error(name + ": no rest statistics for '" + a.channel +
                           "' (internal: measure the rest trial first)");
    if (!(a.sensitivity > 0.0) || !std::isfinite(a.sensitivity))
      return Status::Error(name + ": " + a.channel +
                           " has a non-positive sensitivity in the calibration");
    y[i] = (mean - reference[i]) / a.sensitivity;
    const double noise = st->noise_v / a.sensitivity;
    w[i] = 1.0 / (tau2[i] + noise * noise / frames);
    axes.row(i) = a.axis.normalized().transpose();
  }

  // ---- Start: the free 3-vector f (weighted), normalised.
  const Eigen::VectorXd sw = w.cwiseSqrt();
  const Eigen::MatrixXd aw = sw.asDiagonal() * axes;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(aw, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv[2] > 1e-6 * sv[0]))
    return Status::Error(name +
                         ": the accelerometer axes do not span 3 dimensions; the rest's "
                         "attitude cannot be checked");
  const Eigen::Vector3d f_free = svd.solve(sw.cwiseProduct(y));
  Eigen::Vector3d u =
      f_free.norm() > 0.0 ? Eigen::Vector3d(-f_free.normalized()) : fit.stated_gravity;

  // ---- Gauss–Newton on the sphere.
  Eigen::Vector3d b1, b2;
  Eigen::Matrix2d normal = Eigen::Matrix2d::Identity();
  for (int iter = 0; iter < 100; ++iter) {
    TangentBasis(u, &b1, &b2);
    Eigen::MatrixXd J(n, 2);
    J.col(0) = -g0 * axes * b1;
    J.col(1) = -g0 * axes * b2;
    const Eigen::VectorXd r = y - (-g0) * axes * u;
    normal = J.transpose() * w.asDiagonal() * J;
    const Eigen::Vector2d eps = normal.ldlt().solve(J.transpose() * w.cwiseProduct(r));
    u = (u + eps[0] * b1 + eps[1] * b2).normalized();
    if (eps.norm() < 1e-12) break;
  }
  TangentBasis(u, &b1, &b2);
  {
    Eigen::MatrixXd J(n, 2);
    J.col(0) = -g0 * axes * b1;
    J.col(1) = -g0 * axes * b2;
    normal = J.transpose() * w.asDiagonal() * J;
  }
  const Eigen::Matrix2d cov = normal.inverse();
  fit.fitted_gravity = u;
  fit.basis1 = b1;
  fit.basis2 = b2;
  fit.covariance_rad2 = cov;

  // ---- Residuals.
  const Eigen::VectorXd r = y - (-g0) * axes * u;
  const Eigen::VectorXd z = r.cwiseProduct(sw);
  fit.chi2_residual = z.squaredNorm();
  fit.dof = n - 2;
  fit.residual_threshold =
      fit.dof >= 1 ? ChiSquareUpperQuantile(fit.dof, options.false_alarm) : 0.0;
  fit.residual_consistent = fit.dof < 1 || fit.chi2_residual <= fit.residual_threshold;
  if (!fit.residual_consistent)
    fit.birge_scale = std::max(1.0, std::sqrt(fit.chi2_residual / fit.dof));
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return std::abs(z[a]) > std::abs(z[b]); });
  for (int i : order) {
    fit.worst_channels.push_back(c.accelerometers[i].channel);
    fit.worst_z.push_back(z[i]);
  }

  // ---- The tilt and its test.
  const Eigen::Vector3d& u0 = fit.stated_gravity;
  const double cross = u.cross(u0).norm();
  fit.tilt_deg = std::atan2(cross, u.dot(u0)) * kRadToDeg;
  const Eigen::Matrix2d cov_test = fit.birge_scale * fit.birge_scale * cov;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov_test);
  const double lambda_max = eig.eigenvalues()[1];
  fit.tilt_threshold = options.TiltThreshold();
  fit.detectable_deg = std::sqrt(fit.tilt_threshold * lambda_max) * kRadToDeg;
  if (cross > 0.0) {
    fit.tilt_axis = u.cross(u0) / cross;
    // δ: from û toward u₀ in the tangent plane at û, of length θ (the log map).
    const Eigen::Vector3d toward = (u0 - u.dot(u0) * u).normalized();
    const Eigen::Vector2d d(toward.dot(b1), toward.dot(b2));
    const Eigen::Vector2d delta = (fit.tilt_deg * kDegToRad) * d;
    fit.chi2_tilt = delta.dot(cov_test.ldlt().solve(delta));
    fit.tilt_sigma_deg = std::sqrt(d.dot(cov_test * d)) * kRadToDeg;
  } else {
    fit.chi2_tilt = 0.0;
    fit.tilt_sigma_deg = std::sqrt(lambda_max) * kRadToDeg;
  }
  fit.refused = fit.chi2_tilt > fit.tilt_threshold;
  return fit;
}

Status CheckRestAttitude(const Calibration& c,
                         const Trial& rest,
                         const std::vector<RestChannelStats>& stats,
                         const Eigen::Vector3d& gravity_direction_in_helmet,
                         const RestAttitudeOptions& options,
                         RestAttitudeFit* fit_out,
                         Warnings* warnings) {
  if (!options.enabled) return Status::Ok();
  StatusOr<RestAttitudeFit> fit =
      FitRestAttitude(c, rest, stats, gravity_direction_in_helmet, options);
  if (!fit.ok()) return fit.status();
  if (fit_out != nullptr) *fit_out = *fit;
  const std::string name = Name(rest);
  const std::string tau =
      "offsets' day-to-day σ " + Fmt("%.3g", fit->tau_mm_s2) + " mm/s² " +
      (fit->sessions >= 2
           ? "from the calibration's " + std::to_string(fit->sessions) + " sessions"
           : std::string("(--rest_offset_tolerance_mm_s2)"));
  if (!fit->residual_consistent && warnings != nullptr) {
    std::string worst;
    const size_t named = std::min<size_t>(3, fit->worst_channels.size());
    for (size_t k = 0; k < named; ++k)
      worst += std::string(k ? ", " : "") + fit->worst_channels[k] + " " +
               Fmt("%+.1fσ", fit->worst_z[k]);
    warnings->push_back(
        {name +
         ": the accelerometers' rest voltages do not agree on one attitude "
         "(residual χ² " +
         Fmt("%.3g", fit->chi2_residual) + " of " + std::to_string(fit->dof) +
         " channels' worth, above " + Fmt("%.3g", fit->residual_threshold) + "; " + tau +
         "): largest " + worst +
         " — a swapped, rescaled or drifted channel corrupts every output; or the "
         "tolerance is too small. The attitude test's σ is scaled by " +
         Fmt("%.2f", fit->birge_scale)});
  }
  if (!fit->refused) return Status::Ok();
  return Status::Error(
      name + ": the rest's offsets put the helmet " + Deg(fit->tilt_deg) + " ± " +
      Deg(fit->tilt_sigma_deg) + " from its stated attitude (gravity in {H} " +
      Vec(fit->stated_gravity) + "), turned about " + Vec(fit->tilt_axis) +
      " of {H}: gravity in {H} was " + Vec(fit->fitted_gravity) +
      ". A rest in its stated attitude stays below χ² " +
      Fmt("%.3g", fit->tilt_threshold) + " (false alarm " +
      Fmt("%g", options.false_alarm) + "; here " + Fmt("%.3g", fit->chi2_tilt) +
      "; tilts ≥ " + Deg(fit->detectable_deg) + " are told from drift, " + tau +
      "). State the attitude the rest was recorded in (--rest_gravity_in_helmet, or "
      "the session's gravity_in_helmet) or record the rest in the stated one");
}

std::string RestSwap::Summary(const std::string& rest_name) const {
  char b[200];
  std::snprintf(b, sizeof b,
                " swapped in %s (exchanged back, the channels agree on one attitude: "
                "residual χ² %.4g → %.4g, threshold %.4g)",
                rest_name.c_str(), chi2_before, chi2_after, threshold);
  return JoinChannels(channels) + b;
}

StatusOr<std::optional<RestSwap>> FindRestSwap(
    const Calibration& c,
    const Trial& rest,
    const std::vector<RestChannelStats>& stats,
    const Eigen::Vector3d& gravity_direction_in_helmet,
    const RestAttitudeOptions& options,
    const RestAttitudeFit& fit,
    size_t candidates) {
  std::optional<RestSwap> best;
  if (fit.residual_consistent) return best;
  const size_t k = std::min(candidates, fit.worst_channels.size());
  for (size_t a = 0; a < k; ++a) {
    for (size_t b = a + 1; b < k; ++b) {
      const std::string& ca = fit.worst_channels[a];
      const std::string& cb = fit.worst_channels[b];
      if (!rest.Has(ca) || !rest.Has(cb)) continue;
      Trial swapped = rest;
      std::swap(swapped.MutableColumn(ca), swapped.MutableColumn(cb));
      std::vector<RestChannelStats> s2 = stats;
      for (RestChannelStats& st : s2) {
        if (st.channel == ca)
          st.channel = cb;
        else if (st.channel == cb)
          st.channel = ca;
      }
      StatusOr<RestAttitudeFit> f =
          FitRestAttitude(c, swapped, s2, gravity_direction_in_helmet, options);
      if (!f.ok()) return f.status();
      if (!f->residual_consistent) continue;
      if (best && !(f->chi2_residual < best->chi2_after)) continue;
      RestSwap r;
      r.channels = {ca, cb};
      std::sort(r.channels.begin(), r.channels.end(),
                [](const std::string& x, const std::string& y) {
                  return x.size() != y.size() ? x.size() < y.size() : x < y;
                });
      r.chi2_before = fit.chi2_residual;
      r.chi2_after = f->chi2_residual;
      r.threshold = f->residual_threshold;
      best = r;
    }
  }
  return best;
}

}  // namespace shct
