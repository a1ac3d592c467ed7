// Kinematics that checks itself; see kinematics/consistency.h.
#include "kinematics/consistency.h"

#include <glog/logging.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "estimators/chi_square.h"
#include "health/channel_selection.h"
#include "models/geometry.h"

namespace shct {
namespace {

constexpr int kX = 12;  // x̃ = (W row-major, a₀ − g − (−g_rest))
constexpr int kXX = kX * (kX + 1) / 2;
// The header's thresholds on c.
constexpr double kSkipCalibration = 1e-3, kFirstOrderCalibration = 0.02;
// An offset is named instead of a gain only when it explains more by this much (χ²,
// 3σ of a 1-dof difference): a span where ŝ barely varies cannot tell them apart.
constexpr double kGainOffsetMargin = 9.0;
// The share of the calibration fit's excess (χ²_cal − dof) its gain must explain to
// be named (CheckTrialConsistency): a gain explains ≥ 0.9 of it on the benchmark's
// impacts, extra noise up to ~0.67.
constexpr double kGainExplains = 0.8;

std::string Fixed(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

std::string Sig(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// x̃ of a frame.
Eigen::Matrix<double, kX, 1> StateOf(const KinematicsSample& s,
                                     const Eigen::Vector3d& minus_g) {
  const Eigen::Matrix3d W = Skew(s.wdot) + Skew(s.w) * Skew(s.w);
  Eigen::Matrix<double, kX, 1> x;
  for (int l = 0; l < 3; ++l)
    for (int m = 0; m < 3; ++m) x[3 * l + m] = W(l, m);
  x.tail<3>() = s.a - minus_g;
  return x;
}

}  // namespace

Status ConsistencyOptions::Check() const {
  if (!(false_alarm > 0.0 && false_alarm < 0.5))
    return Status::Error("--consistency_false_alarm=" + Sig(false_alarm) +
                         ": expected a probability in (0, 0.5)");
  if (window_frames < static_cast<int>(kMinConsistencyWindowFrames))
    return Status::Error("--consistency_window_frames=" + std::to_string(window_frames) +
                         ": expected at least " +
                         std::to_string(kMinConsistencyWindowFrames) + " frames");
  if (!(calibration_allowance >= 0.0) || !std::isfinite(calibration_allowance))
    return Status::Error("consistency calibration allowance " +
                         Sig(calibration_allowance) + ": expected >= 0");
  return Status::Ok();
}

StatusOr<ConsistencyModel> ConsistencyModel::Create(const Calibration& c,
                                                    const KinematicsEstimator& e) {
  ConsistencyModel m;
  m.method_ = e.method();
  const int n = static_cast<int>(c.accelerometers.size());
  const int k = m.method_ == KinematicsMethod::kPinv ? kKinematicsUnknowns : 6;
  m.dof_ = std::max(0, n - k);
  m.channels_ = e.pinv().accelerometer_channels();
  m.offsets_ = e.pinv().accelerometer_offsets();
  m.minus_g_ = e.rest_specific_force();
  CHECK_EQ(static_cast<int>(m.channels_.size()), n);
  if (m.dof_ == 0) return m;

  // The design A in volts per unknown, and the geometry of h(ω).
  Eigen::MatrixXd A(n, k);
  m.s_.resize(n);
  m.nr_.resize(n);
  m.n_.resize(n, 3);
  m.rpos_.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    const AccelerometerCalibration& a = c.accelerometers[i];
    const Eigen::Vector3d axis = a.axis.normalized();
    const Eigen::Vector3d& r = a.position_mm;
    m.s_[i] = a.sensitivity;
    m.n_.row(i) = axis.transpose();
    m.rpos_.row(i) = r.transpose();
    m.nr_[i] = axis.dot(r);
    if (k == kKinematicsUnknowns) {
      const Eigen::Matrix3d kmat = axis * r.transpose();
      for (int l = 0; l < 3; ++l)
        for (int q = 0; q < 3; ++q) A(i, 3 * l + q) = a.sensitivity * kmat(l, q);
      A.block<1, 3>(i, 9) = a.sensitivity * axis.transpose();
    } else {
      A.block<1, 3>(i, 0) = a.sensitivity * r.cross(axis).transpose();
      A.block<1, 3>(i, 3) = a.sensitivity * axis.transpose();
    }
  }
  // Σb = σ² (1 + 1/N_rest) (header).
  const double rest_n = std::max<double>(1.0, static_cast<double>(e.noise().rest_frames));
  m.sigma_b_ = e.noise().acc_v * std::sqrt(1.0 + 1.0 / rest_n);
  m.noise_scale_sd_ = std::sqrt(3.0 / rest_n) / std::sqrt(static_cast<double>(n));
  m.offset_var_ = e.noise().acc_v.array().square() / rest_n;
  const Eigen::VectorXd w = m.sigma_b_.cwiseInverse();
  // Column-scaled, pivoted QR of Σb^{-½} A: the last N − k columns of its Q span the
  // whitened residual space.
  Eigen::MatrixXd aw = w.asDiagonal() * A;
  const Eigen::VectorXd scale = aw.colwise().norm().cwiseMax(1e-300).cwiseInverse();
  aw = aw * scale.asDiagonal();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(aw);
  if (qr.rank() < k)
    return Status::Error(
        "kinematics: consistency: the accelerometers do not determine the " +
        std::to_string(k) + " unknowns (rank " + std::to_string(qr.rank()) + ")");
  const Eigen::MatrixXd qfull = qr.householderQ();
  m.k_ = k;
  if (k == 6)
    m.a6_ = A * (A.colwise().norm().cwiseMax(1e-300).cwiseInverse().asDiagonal());
  m.u_ = qfull.rightCols(n - k).transpose() * w.asDiagonal();
  m.q_ = m.u_.transpose() * m.u_;

  // Tᵢ = Jᵢᵀ Cᵢ Jᵢ (header): j = (−n·df, −S df, −S nᵀW), df = E x̃.
  m.t_all_.setZero(n, kXX);
  m.j_.reserve(n);
  // C of the calibration fit: the independent blocks and every mode's d dᵀ across
  // channels.
  m.cal_cov_.setZero(7 * n, 7 * n);
  for (int i = 0; i < n; ++i)
    m.cal_cov_.block<7, 7>(7 * i, 7 * i) = e.uncertainty().acc[i];
  for (const CalibrationUncertainty::Mode& mode : e.uncertainty().modes) {
    Eigen::VectorXd d(7 * n);
    for (int i = 0; i < n; ++i) d.segment<7>(7 * i) = mode.acc[i];
    m.cal_cov_.selfadjointView<Eigen::Lower>().rankUpdate(d);
  }
  {
    const Eigen::MatrixXd full = m.cal_cov_.selfadjointView<Eigen::Lower>();
    m.cal_cov_ = full;
  }
  m.t_bar_.setZero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d axis = m.n_.row(i).transpose();
    const Eigen::Vector3d r = m.rpos_.row(i).transpose();
    Eigen::Matrix<double, 3, kX> E = Eigen::Matrix<double, 3, kX>::Zero();
    for (int l = 0; l < 3; ++l) {
      for (int q = 0; q < 3; ++q) E(l, 3 * l + q) = r[q];
      E(l, 9 + l) = 1.0;
    }
    Eigen::Matrix<double, 7, kX> J = Eigen::Matrix<double, 7, kX>::Zero();
    J.row(0) = -axis.transpose() * E;
    J.middleRows<3>(1) = -m.s_[i] * E;
    for (int q = 0; q < 3; ++q)
      for (int l = 0; l < 3; ++l) J(4 + q, 3 * l + q) = -m.s_[i] * axis[l];
    // The channel's whole calibration variance: its independent part and its share of
    // the cross-channel modes (issue 18; the check weighs each channel on its own, so
    // the modes' correlation between channels is left out, which is conservative).
    Eigen::Matrix<double, 7, 7> C = e.uncertainty().acc[i];
    for (const CalibrationUncertainty::Mode& mode : e.uncertainty().modes)
      C += mode.acc[i] * mode.acc[i].transpose();
    m.j_.push_back(J);
    const Eigen::Matrix<double, kX, kX> T = J.transpose() * C * J;
    m.t_bar_ += m.q_(i, i) * T;
    int idx = 0;
    for (int a = 0; a < kX; ++a)
      for (int b = a; b < kX; ++b) m.t_all_(i, idx++) = a == b ? T(a, a) : 2.0 * T(a, b);
  }
  return m;
}

void ConsistencyModel::Whitened(const double* acc_v,
                                const KinematicsSample& s,
                                ConsistencyScratch* ws) const {
  const Eigen::Index n = offsets_.size();
  const Eigen::Map<const Eigen::VectorXd> v(acc_v, n);
  ws->y = v - offsets_;
  if (method_ == KinematicsMethod::kMl) {
    // r = y − h(ω̂).
    ws->r.resize(n);
    const double ww = s.w.squaredNorm();
    for (Eigen::Index i = 0; i < n; ++i) {
      const double nw = n_.row(i).dot(s.w), rw = rpos_.row(i).dot(s.w);
      ws->r[i] = ws->y[i] - s_[i] * (nw * rw - ww * nr_[i]);
    }
    ws->z.noalias() = u_ * ws->r;
  } else {
    ws->z.noalias() = u_ * ws->y;
  }
}

double ConsistencyModel::Chi2(const double* acc_v,
                              const KinematicsSample& s,
                              ConsistencyScratch* ws,
                              double* calibration_part) const {
  if (calibration_part != nullptr) *calibration_part = 0.0;
  if (dof_ == 0) return 0.0;
  Whitened(acc_v, s, ws);
  return Chi2OfZ(s, ws, calibration_part);
}

double ConsistencyModel::Chi2OfChange(const double* delta_v,
                                      const KinematicsSample& s,
                                      ConsistencyScratch* ws) const {
  if (dof_ == 0) return 0.0;
  const Eigen::Index n = offsets_.size();
  ws->y = Eigen::Map<const Eigen::VectorXd>(delta_v, n);
  ws->z.noalias() = u_ * ws->y;
  return Chi2OfZ(s, ws, nullptr);
}

Eigen::Matrix<double, 12, 1> ConsistencyModel::State(const KinematicsSample& s) const {
  return StateOf(s, minus_g_);
}

double ConsistencyModel::Chi2OfZ(const KinematicsSample& s,
                                 ConsistencyScratch* ws,
                                 double* calibration_part) const {
  const double chi2n = ws->z.squaredNorm();
  const Eigen::Matrix<double, kX, 1> x = StateOf(s, minus_g_);
  const double c = std::max(0.0, x.dot(t_bar_ * x));
  if (calibration_part != nullptr) *calibration_part = c;
  if (c <= kSkipCalibration) return chi2n;
  ws->xx.resize(kXX);
  int idx = 0;
  for (int a = 0; a < kX; ++a)
    for (int b = a; b < kX; ++b) ws->xx[idx++] = x[a] * x[b];
  ws->v.noalias() = t_all_ * ws->xx;
  ws->v = ws->v.cwiseMax(0.0);
  if (c <= kFirstOrderCalibration) {
    ws->p.noalias() = u_.transpose() * ws->z;
    return std::max(0.0, chi2n - ws->v.dot(ws->p.cwiseAbs2()));
  }
  const Eigen::Index n = offsets_.size();
  if (k_ > dof_ || k_ != 6) {
    // Parity space: zᵀ (I + U V Uᵀ)⁻¹ z, a dof × dof Cholesky (pinv: 8 < 12).
    ws->cz.setIdentity(dof_, dof_);
    for (Eigen::Index i = 0; i < n; ++i)
      ws->cz.selfadjointView<Eigen::Lower>().rankUpdate(u_.col(i), ws->v[i]);
    ws->llt.compute(ws->cz);
    ws->b = ws->llt.solve(ws->z);
    return std::max(0.0, ws->z.dot(ws->b));
  }
  // The weighted fit itself, k × k (ml: 6 < 14), on the noise-weighted residual
  // e₀ = Σb Uᵀ z (the same minimum: A θ̂₀ is in A's range; small numbers, no
  // cancellation): χ² = Σ eᵢ²/Dᵢ − bᵀ (Aᵀ D⁻¹ A)⁻¹ b, b = Aᵀ D⁻¹ e₀.
  ws->p.noalias() = u_.transpose() * ws->z;
  // Fixed 6×6 (ml's k): no per-call overhead of dynamic sizes.
  CHECK_EQ(k_, 6);
  Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  double sum = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double sb2 = sigma_b_[i] * sigma_b_[i];
    const double e = sb2 * ws->p[i];
    const double wi = 1.0 / (sb2 + ws->v[i]);
    sum += wi * e * e;
    const Eigen::Matrix<double, 6, 1> ai = a6_.row(i).transpose();
    normal.noalias() += (wi * ai) * ai.transpose();
    b += (wi * e) * ai;
  }
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(normal);
  return std::max(0.0, sum - b.dot(llt.solve(b)));
}

double ConsistencyModel::Residual(const double* acc_v,
                                  const KinematicsSample& s,
                                  ConsistencyScratch* ws) const {
  if (dof_ == 0) return 0.0;
  Whitened(acc_v, s, ws);
  ws->p.noalias() = u_.transpose() * ws->z;
  return ws->z.squaredNorm();
}

// ---- The detector ----

ConsistencyWindows::ConsistencyWindows(int dof,
                                       double rate_hz,
                                       const ConsistencyOptions& options,
                                       KinematicsMethod method,
                                       double noise_scale_sd)
    : dof_(dof), noise_scale_sd_(noise_scale_sd), options_(options), method_(method) {
  (void)rate_hz;
  window_frames_ = std::max(kMinConsistencyWindowFrames,
                            static_cast<size_t>(std::max(0, options.window_frames)));
}

void ConsistencyWindows::Add(double t, double chi2, double calibration_part) {
  if (windows_.empty() || windows_.back().n == window_frames_) {
    Window w;
    w.first = frames_;
    w.t_first = t;
    windows_.push_back(w);
  }
  Window& w = windows_.back();
  w.t_last = t;
  w.chi2 += chi2;
  w.cal += calibration_part;
  ++w.n;
  ++frames_;
}

ConsistencyVerdict ConsistencyWindows::Decide() const {
  ConsistencyVerdict v;
  v.dof = dof_;
  v.method = method_;
  v.frames = frames_;
  v.window_frames = window_frames_;
  v.false_alarm = options_.false_alarm;
  // A short last window joins the one before it (its test would be weak and its
  // quantile less exact).
  std::vector<Window> windows = windows_;
  if (windows.size() >= 2 && windows.back().n < window_frames_ / 2) {
    Window last = windows.back();
    windows.pop_back();
    windows.back().t_last = last.t_last;
    windows.back().chi2 += last.chi2;
    windows.back().cal += last.cal;
    windows.back().n += last.n;
  }
  v.windows = windows.size();
  double cal = 0.0;
  for (const Window& w : windows) {
    v.chi2_sum += w.chi2;
    cal += w.cal;
  }
  v.checked = dof_ > 0 && frames_ > 0;
  if (!v.checked) return v;
  const double a = options_.calibration_allowance;
  const double alpha = options_.false_alarm;
  const double nd = static_cast<double>(frames_) * dof_;
  v.trial_threshold = ChiSquareUpperQuantile(nd, alpha / 2.0) + a * cal +
                      NormalQuantile(1.0 - alpha / 2.0) * noise_scale_sd_ * nd;
  v.trial_flagged = v.chi2_sum > v.trial_threshold;
  const double alpha_w = alpha / (2.0 * static_cast<double>(windows.size()));
  bool any = false;
  for (const Window& w : windows) {
    const double wd = static_cast<double>(w.n) * dof_;
    const double thr = ChiSquareUpperQuantile(wd, alpha_w) + a * w.cal +
                       NormalQuantile(1.0 - alpha_w) * noise_scale_sd_ * wd;
    if (!(w.chi2 > thr)) continue;
    ++v.flagged_windows;
    if (!any) {
      v.first_frame = w.first;
      v.t_start = w.t_first;
      any = true;
    }
    v.end_frame = w.first + w.n;
    v.t_end = w.t_last;
  }
  v.consistent = !any && !v.trial_flagged;
  if (!any && v.trial_flagged) {
    v.first_frame = 0;
    v.end_frame = frames_;
    v.t_start = windows.front().t_first;
    v.t_end = windows.back().t_last;
  }
  return v;
}

// ---- Isolation ----

ConsistencyIsolation::ConsistencyIsolation(const ConsistencyModel& m) : m_(&m) {
  const Eigen::Index n = static_cast<Eigen::Index>(m.channels().size());
  se_.setZero(n);
  see_.setZero(n);
  ss_.setZero(n);
  sss_.setZero(n);
  sse_.setZero(n);
  swap_.setZero(n, n);
  last_v_.setConstant(n, std::numeric_limits<double>::quiet_NaN());
  run_t_.setZero(n);
  run_see_.setZero(n);
  run_n_.assign(n, 0);
}

void ConsistencyIsolation::Add(double t,
                               const double* acc_v,
                               const ConsistencyScratch& ws,
                               double chi2n) {
  const Eigen::MatrixXd& Q = m_->Q();
  const Eigen::Index n = se_.size();
  ++n_;
  chi2n_ += chi2n;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double qi = Q(i, i);
    const double e = qi > 0.0 ? ws.p[i] / qi : 0.0;  // êᵢ
    const double s = ws.y[i] - e;                    // ŝᵢ
    se_[i] += e;
    see_[i] += e * e;
    ss_[i] += s;
    sss_[i] += s * s;
    sse_[i] += s * e;
    // The column's constant run (a stuck ADC channel repeats its code exactly).
    if (acc_v[i] == last_v_[i]) {
      ++run_n_[i];
      run_see_[i] += e * e;
    } else {
      last_v_[i] = acc_v[i];
      run_t_[i] = t;
      run_n_[i] = 1;
      run_see_[i] = e * e;
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      const double d = acc_v[j] - acc_v[i];
      swap_(i, j) +=
          2.0 * d * (ws.p[i] - ws.p[j]) + d * d * (Q(i, i) + Q(j, j) - 2.0 * Q(i, j));
    }
  }
}

void ConsistencyIsolation::Decide(ConsistencyVerdict* v) const {
  v->kind.clear();
  v->channels.clear();
  if (n_ == 0 || m_->dof() == 0) return;
  const Eigen::MatrixXd& Q = m_->Q();
  const std::vector<std::string>& names = m_->channels();
  const double n = static_cast<double>(n_);
  const double excess = std::max(1e-12, chi2n_ - n * m_->dof());
  double best = 0.0;
  // A column exactly constant over most of the span is an ADC holding its code: no
  // noise or calibration error makes one, so the stuck hypothesis, when it is the
  // channel's best, wins over every other channel's (the largest drop among stuck).
  bool stuck_found = false;
  const auto consider = [&](double drop, const char* kind, std::vector<std::string> ch,
                            double value, double t_fault) {
    const bool is_stuck = std::string(kind) == "stuck";
    if (stuck_found && !is_stuck) return;
    if (is_stuck && !stuck_found) {
      stuck_found = true;
      best = drop;
      v->kind = kind;
      v->channels = std::move(ch);
      v->value = value;
      v->t_fault = t_fault;
      return;
    }
    if (!(drop > best)) return;
    best = drop;
    v->kind = kind;
    v->channels = std::move(ch);
    v->value = value;
    v->t_fault = t_fault;
  };
  for (Eigen::Index i = 0; i < se_.size(); ++i) {
    const double qi = Q(i, i);
    if (!(qi > 0.0)) continue;
    // One parameter each, weight Qᵢᵢ (header): gain êᵢ = α ŝᵢ (the offset is the
    // rest's), offset êᵢ = β, no signal êᵢ = −ŝᵢ + β (yᵢ = β: stuck or dead). A span
    // whose ŝᵢ barely varies cannot tell a gain from an offset: gain, unless the
    // offset explains kGainOffsetMargin more.
    const double drop_gain = sss_[i] > 0.0 ? qi * sse_[i] * sse_[i] / sss_[i] : 0.0;
    const double drop_offset = qi * se_[i] * se_[i] / n;
    const double sy = ss_[i] + se_[i];                     // Σ y
    const double syy = sss_[i] + 2.0 * sse_[i] + see_[i];  // Σ y²
    const double drop_flat = qi * (see_[i] - (syy - sy * sy / n));
    const bool stuck = static_cast<double>(run_n_[i]) >= 0.25 * n && run_n_[i] >= 10;
    const double alpha = sss_[i] > 0.0 ? sse_[i] / sss_[i] : 0.0;
    // Over the run the column is exactly constant: no signal fits it to 0, its drop
    // is Qᵢᵢ Σ_run êᵢ² (over the whole span, drop_flat, the signal before the run
    // would count against it).
    const double drop_run = qi * run_see_[i];
    if (stuck && drop_run > 0.0) {
      consider(std::max(drop_run, drop_flat), "stuck", {names[i]}, last_v_[i], run_t_[i]);
    } else if (drop_gain + kGainOffsetMargin >= drop_offset) {
      // A gain of ≈ 0 (α ≈ −1) is a dead channel at its offset.
      consider(drop_gain, std::abs(alpha + 1.0) < 0.25 ? "dead" : "gain", {names[i]},
               1.0 + alpha, 0.0);
    } else {
      consider(drop_offset, "offset", {names[i]}, se_[i] / n, 0.0);
    }
    // Noisy: Var êᵢ = 1/Qᵢᵢ + κ σb²: the channel's σ ×√(1 + (m − 1)/(Qᵢᵢ σb²)).
    const double mm = qi * see_[i] / n;
    const double qs = qi * m_->sigma_b()[i] * m_->sigma_b()[i];
    if (mm > 1.0)
      consider(n * (mm - 1.0 - std::log(mm)), "noise", {names[i]},
               std::sqrt(1.0 + (mm - 1.0) / qs), 0.0);
  }
  for (Eigen::Index i = 0; i < se_.size(); ++i)
    for (Eigen::Index j = i + 1; j < se_.size(); ++j)
      consider(-swap_(i, j), "swap", {names[i], names[j]}, 0.0, 0.0);
  v->explained = std::clamp(best / excess, 0.0, 10.0);
}

// ---- The calibration fit ----

ConsistencyCalibrationFit::ConsistencyCalibrationFit(const ConsistencyModel& m,
                                                     size_t block_frames)
    : m_(&m), block_frames_(std::max<size_t>(1, block_frames)) {
  xx_.setZero();
  sx_.setZero();
  sp_.setZero(static_cast<Eigen::Index>(m.channels().size()));
  px_.setZero(static_cast<Eigen::Index>(m.channels().size()), kX);
}

void ConsistencyCalibrationFit::Add(const KinematicsSample& s, const Eigen::VectorXd& z) {
  if (m_->dof() == 0) return;
  const Eigen::Matrix<double, kX, 1> x = m_->State(s);
  xx_.selfadjointView<Eigen::Lower>().rankUpdate(x);
  sx_ += x;
  if (n_ % block_frames_ == 0) {
    block_sx_.push_back(Eigen::Matrix<double, kX, 1>::Zero());
    block_n_.push_back(0);
  }
  block_sx_.back() += x;
  ++block_n_.back();
  p_.noalias() = m_->U().transpose() * z;
  px_.noalias() += p_ * x.transpose();
  sp_ += p_;
  ++n_;
}

ConsistencyCalibrationFit::Result ConsistencyCalibrationFit::Decide(
    double alpha, size_t offset_from_frame) const {
  Result r;
  if (n_ == 0 || m_->dof() == 0) return r;
  // The parameters: δ(S, n, r) of each channel (7N), then each channel's rest offset
  // error (N: common to the frames too, variance σᵢ²/N_rest; its column of G is
  // U eᵢ in every frame).
  const Eigen::Index n = px_.rows(), nc = 7 * n, np = nc + n;
  const double frames = static_cast<double>(n_);
  const Eigen::Matrix<double, kX, kX> X = xx_.selfadjointView<Eigen::Lower>();
  const Eigen::MatrixXd& Q = m_->Q();
  const std::vector<Eigen::Matrix<double, 7, kX>>& J = m_->calibration_jacobians();
  // M = Σ Gᵀ G: block (i, j) = Qᵢⱼ Jᵢ X Jⱼᵀ; b = Σ Gᵀ z: bᵢ = Jᵢ Σ x̃ pᵢ.
  Eigen::MatrixXd M(np, np);
  Eigen::VectorXd b(np);
  std::vector<Eigen::Matrix<double, 7, kX>> jx(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    jx[i] = J[i] * X;
    b.segment<7>(7 * i) = J[i] * px_.row(i).transpose();
  }
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j <= i; ++j) {
      const Eigen::Matrix<double, 7, 7> blk = Q(i, j) * jx[i] * J[j].transpose();
      M.block<7, 7>(7 * i, 7 * j) = blk;
      M.block<7, 7>(7 * j, 7 * i) = blk.transpose();
    }
  // The offsets: M(oᵢ, oⱼ) = F Qᵢⱼ, M((j, ·), oᵢ) = Qⱼᵢ Jⱼ Σ x̃, b(oᵢ) = Σ pᵢ.
  for (Eigen::Index i = 0; i < n; ++i) {
    b[nc + i] = sp_[i];
    for (Eigen::Index j = 0; j < n; ++j) {
      M(nc + i, nc + j) = frames * Q(i, j);
      const Eigen::Matrix<double, 7, 1> c = Q(j, i) * (J[j] * sx_);
      M.block<7, 1>(7 * j, nc + i) = c;
      M.block<1, 7>(nc + i, 7 * j) = c.transpose();
    }
  }
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(np, np);
  C.topLeftCorner(nc, nc) = m_->calibration_covariance();
  C.bottomRightCorner(n, n).diagonal() = m_->offset_variances();
  // Unit diagonal (s = diag(M)^-½; a parameter no frame moves is left out), then the
  // eigenvectors of M'' = s M s kept above a relative 1e-9 (the rest are directions
  // the trial does not see): u = Λ^-½ Vᵀ s b ~ N(0, I + K), K = Λ^½ Vᵀ s⁻¹Cs⁻¹ V Λ^½.
  Eigen::VectorXd sc(np);
  for (Eigen::Index k = 0; k < np; ++k)
    sc[k] = M(k, k) > 0.0 ? 1.0 / std::sqrt(M(k, k)) : 0.0;
  const Eigen::MatrixXd Mn = sc.asDiagonal() * M * sc.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Mn);
  if (eig.info() != Eigen::Success) return r;
  const double lmax = eig.eigenvalues().maxCoeff();
  if (!(lmax > 0.0)) return r;
  std::vector<Eigen::Index> keep;
  for (Eigen::Index k = 0; k < np; ++k)
    if (eig.eigenvalues()[k] > 1e-9 * lmax) keep.push_back(k);
  const Eigen::Index rk = static_cast<Eigen::Index>(keep.size());
  Eigen::MatrixXd V(np, rk);
  Eigen::VectorXd lam(rk);
  for (Eigen::Index k = 0; k < rk; ++k) {
    V.col(k) = eig.eigenvectors().col(keep[k]);
    lam[k] = eig.eigenvalues()[keep[k]];
  }
  const Eigen::VectorXd root = lam.cwiseSqrt();
  // s⁻¹ C s⁻¹ = diag(M)^½ C diag(M)^½ (sc = 0: that parameter's row and column 0).
  Eigen::VectorXd sinv(np);
  for (Eigen::Index k = 0; k < np; ++k) sinv[k] = sc[k] > 0.0 ? 1.0 / sc[k] : 0.0;
  const Eigen::MatrixXd Cn = sinv.asDiagonal() * C * sinv.asDiagonal();
  const Eigen::MatrixXd RV = root.asDiagonal() * V.transpose();  // Λ^½ Vᵀ
  Eigen::MatrixXd IK = RV * Cn * RV.transpose();
  IK.diagonal().array() += 1.0;
  const Eigen::VectorXd u =
      root.cwiseInverse().asDiagonal() * (V.transpose() * (sc.asDiagonal() * b));
  const Eigen::LLT<Eigen::MatrixXd> llt(IK);
  if (llt.info() != Eigen::Success) return r;
  const Eigen::VectorXd wu = llt.solve(u);
  r.checked = true;
  r.dof = static_cast<int>(rk);
  r.chi2 = u.dot(wu);
  r.threshold = ChiSquareUpperQuantile(static_cast<double>(rk), alpha);
  r.flagged = r.chi2 > r.threshold;
  // Gain of channel i, ε_S of its S (parameter k = 7i) free, two ways (header): its
  // b-signature M eₖ (the gain was there at the rest too, or the calibration's S is
  // wrong), or M eₖ − (nᵢ·f_rest) hᵢ, hᵢ = (Qⱼᵢ Jⱼ Σx̃)ⱼ (the sensor's gain changed after
  // the rest: the rest's specific force f_rest is scaled too, a constant of every
  // frame). In u: g = Λ^-½ Vᵀ s(signature); drop = (gᵀWu)² / gᵀWg, ε̂ = gᵀWu / gᵀWg.
  const Eigen::MatrixXd ViL = root.cwiseInverse().asDiagonal() * V.transpose();
  const Eigen::Vector3d& f_rest = m_->rest_specific_force();
  // Σ x̃ and the frames from the offset's first block on.
  Eigen::Matrix<double, kX, 1> sx_offset = Eigen::Matrix<double, kX, 1>::Zero();
  double frames_offset = 0.0;
  for (size_t blk = offset_from_frame / block_frames_; blk < block_sx_.size(); ++blk) {
    sx_offset += block_sx_[blk];
    frames_offset += static_cast<double>(block_n_[blk]);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index k = 7 * i;
    if (!(sc[k] > 0.0)) continue;
    // A constant on channel i in every frame: the signature of its offset, M's column.
    const Eigen::VectorXd h = M.col(nc + i);
    const double nf = m_->axes().row(i).dot(f_rest);
    {  // An offset step of channel i (a constant from offset_from_frame on).
      Eigen::VectorXd ho(np);
      for (Eigen::Index j = 0; j < n; ++j) {
        ho.segment<7>(7 * j) = Q(j, i) * (J[j] * sx_offset);
        ho[nc + j] = frames_offset * Q(j, i);
      }
      const Eigen::VectorXd g = ViL * sc.cwiseProduct(ho);
      const double gwg = g.dot(llt.solve(g));
      if (gwg > 0.0)
        r.offset_drop = std::max(r.offset_drop, std::pow(g.dot(wu), 2) / gwg);
    }
    for (int way = 0; way < 2; ++way) {
      const Eigen::VectorXd sig =
          way == 0 ? Eigen::VectorXd(M.col(k)) : Eigen::VectorXd(M.col(k) - nf * h);
      const Eigen::VectorXd g = ViL * sc.cwiseProduct(sig);
      const Eigen::VectorXd wg = llt.solve(g);
      const double gwg = g.dot(wg);
      if (!(gwg > 0.0)) continue;
      const double gwu = g.dot(wu);
      const double drop = gwu * gwu / gwg;
      if (drop > r.drop) {
        r.drop = drop;
        r.channel = static_cast<int>(i);
        // z = G ε is the truth less the prediction, j = −∂ prediction/∂S: a gain ×k
        // is ε_S = −(k − 1) S.
        r.gain = 1.0 - gwu / gwg / m_->sensitivities()[i];
        r.gain_sigma = 1.0 / std::sqrt(gwg) / std::abs(m_->sensitivities()[i]);
        r.after_rest = way == 1;
      }
    }
  }
  r.explained = r.drop / std::max(1e-12, r.chi2 - r.dof);
  return r;
}

// ---- The verdict in text ----

std::string ConsistencyVerdict::Summary() const {
  std::string s = "consistency: ";
  std::string tail;  // the exclusion, if any
  if (!excluded.empty()) {
    std::string list;
    for (const std::string& c : excluded) list += (list.empty() ? "" : ",") + c;
    tail = "; re-estimated without " + JoinChannels(excluded) +
           " (as --exclude_channels=" + list + ")";
  }
  if (!after_exclusion.empty()) tail += "; without them: " + after_exclusion;
  if (!rest_finding.empty()) {
    s += rest_finding;
    if (frames == 0) return s + tail;  // the trial was not read (exclude)
    s += "; the trial: ";
  }
  if (!checked)
    return s + "not checked (" + std::to_string(dof) +
           " degrees of freedom: the accelerometers have no redundancy to check)" + tail;
  const std::string stats =
      "mean χ² " + Fixed(mean_chi2(), 2) + " for " + std::to_string(dof) + " dof (" +
      KinematicsMethodName(method) + "), " + std::to_string(frames) + " frames, " +
      std::to_string(windows) + " windows of " + std::to_string(window_frames) +
      " frames, false-alarm rate " + Sig(100.0 * false_alarm) + " % per trial";
  if (consistent) return s + "consistent (" + stats + ")" + tail;
  const std::string cal =
      calibration_flagged ? ", the calibration fit's χ² " + Fixed(calibration_chi2, 1) +
                                " above " + Fixed(calibration_threshold, 1) + " for " +
                                std::to_string(calibration_dof) + " dof"
                          : "";
  s += "inconsistent (" + stats + "; " + std::to_string(flagged_windows) +
       " windows flagged" + (trial_flagged ? ", the trial's sum too" : "") + cal +
       ") over t " + Fixed(t_start, 3) + "–" + Fixed(t_end, 3) + " s: ";
  if (kind.empty()) {
    s += "not isolated";
  } else {
    s += JoinChannels(channels) + " ";
    if (kind == "gain") {
      s += "gain ×" + Fixed(value, 4);
    } else if (kind == "offset") {
      s += "offset " + Sig(value) + " V";
    } else if (kind == "stuck") {
      s += "stuck from t = " + Fixed(t_fault, 3) + " s";
    } else if (kind == "dead") {
      s += "dead (no signal)";
    } else if (kind == "noise") {
      s += "noise ×" + Fixed(value, 2);
    } else {
      s += kind;
    }
    s += " (explains " + Fixed(100.0 * std::min(1.0, explained), 0) + " % of the excess)";
  }
  s += tail;
  return s;
}

std::string ConsistencyVerdict::AfterExclusion() const {
  if (checked && consistent)
    return "consistent (mean χ² " + Fixed(mean_chi2(), 2) + " for " +
           std::to_string(dof) + " dof)";
  return Summary().substr(std::string("consistency: ").size());
}

std::string ConsistencyVerdict::Short() const {
  if (!checked) return "not checked";
  if (consistent) return "ok";
  std::string s;
  for (const std::string& c : channels) s += (s.empty() ? "" : "+") + c;
  if (s.empty()) s = "unisolated";
  s += " " + (kind.empty() ? std::string("inconsistent") : kind) + " " +
       Fixed(t_start, 3) + "-" + Fixed(t_end, 3) + "s";
  if (!excluded.empty()) s += " excluded";
  return s;
}

ConsistencyVerdict CheckTrialConsistency(const ConsistencyModel& m,
                                         const KinematicsEstimator& e,
                                         const Trial& trial,
                                         const ConsistencyOptions& options,
                                         std::vector<double>* chi2) {
  const auto& acc_ch = e.pinv().accelerometer_channels();
  const auto& gyro_ch = e.pinv().gyroscope_channels();
  const size_t n = acc_ch.size(), ng = gyro_ch.size();
  std::vector<const double*> acc(n), gyro(ng);
  for (size_t i = 0; i < n; ++i) acc[i] = trial.Column(acc_ch[i]).data();
  for (size_t j = 0; j < ng; ++j) gyro[j] = trial.Column(gyro_ch[j]).data();
  const std::vector<double>& t = trial.Column("t");
  std::vector<double> va(n), vg(ng);
  KinematicsWorkspace kw;
  ConsistencyScratch ws;
  // Three tests share the false-alarm rate (header): the trial's sum and the windows
  // 2/3 of it (ConsistencyWindows halves it between them), the calibration fit 1/3.
  ConsistencyOptions window_options = options;
  window_options.false_alarm = options.false_alarm * (2.0 / 3.0);
  ConsistencyWindows windows(m.dof(), trial.sample_rate_hz, window_options, m.method(),
                             m.noise_scale_sd());
  ConsistencyCalibrationFit fit(m, windows.window_frames());
  KinematicsSeries samples(trial.frames());
  if (chi2 != nullptr) chi2->resize(trial.frames());
  for (size_t f = 0; f < trial.frames(); ++f) {
    for (size_t i = 0; i < n; ++i) va[i] = acc[i][f];
    for (size_t j = 0; j < ng; ++j) vg[j] = gyro[j][f];
    samples[f] = e.Apply(t[f], va.data(), vg.data(), &kw);
    double c = 0.0;
    const double x = m.Chi2(va.data(), samples[f], &ws, &c);
    if (chi2 != nullptr) (*chi2)[f] = x;
    windows.Add(t[f], x, c);
    if (m.dof() > 0) fit.Add(samples[f], ws.z);
  }
  ConsistencyVerdict v = windows.Decide();
  v.false_alarm = options.false_alarm;
  // The offset hypothesis from where the windows' span starts (0 when they did not
  // fire).
  const ConsistencyCalibrationFit::Result cal = fit.Decide(
      options.false_alarm / 3.0, v.checked && !v.consistent ? v.first_frame : 0);
  v.calibration_checked = cal.checked;
  v.calibration_flagged = cal.flagged;
  v.calibration_dof = cal.dof;
  v.calibration_chi2 = cal.chi2;
  v.calibration_threshold = cal.threshold;
  if (cal.channel >= 0) {
    v.calibration_channel = m.channels()[static_cast<size_t>(cal.channel)];
    v.calibration_gain = cal.gain;
    v.calibration_explained = cal.explained;
    v.calibration_after_rest = cal.after_rest;
    v.calibration_gain_sigma = cal.gain_sigma;
  }
  const bool windows_flagged = v.checked && !v.consistent;
  if (v.checked && cal.flagged && !windows_flagged) {  // the whole trial is the span
    v.consistent = false;
    v.first_frame = 0;
    v.end_frame = trial.frames();
    v.t_start = t.front();
    v.t_end = t.back();
  }
  if (v.checked && !v.consistent) {
    ConsistencyIsolation iso(m);
    for (size_t f = v.first_frame; f < v.end_frame; ++f) {
      for (size_t i = 0; i < n; ++i) va[i] = acc[i][f];
      const double x = m.Residual(va.data(), samples[f], &ws);
      iso.Add(t[f], va.data(), ws, x);
    }
    iso.Decide(&v);
  }
  if (v.checked && cal.flagged) {
    // A gain is the calibration fit's to name (its own S against its covariance)
    // when it explains most of the fit's excess (kGainExplains; else the windows'
    // isolation, over the whole trial when only the fit fired, stands), unless that
    // isolation found a fault no gain makes: an exactly constant column (stuck), or a
    // swap when the windows fired too (its "dead", a gain ≈ 0 over a short span, and
    // "offset", "noise" give way). (On a pulse a gain's residual looks like
    // extra variance to the windows' isolation: its "noise" gives way.)
    const bool exact = v.kind == "stuck";
    const bool swap = windows_flagged && v.kind == "swap";
    // In a quiet trial a gain changed after the rest is mostly an offset (k − 1) S
    // n·f_rest: the fit names a gain only when it explains more than every channel's
    // offset (from the span's start).
    const bool gain_over_offset = cal.drop > cal.offset_drop;
    if (cal.channel >= 0 && cal.explained >= kGainExplains && gain_over_offset &&
        !exact && !swap) {
      v.kind = "gain";
      v.channels = {m.channels()[static_cast<size_t>(cal.channel)]};
      v.value = cal.gain;
      v.t_fault = 0.0;
      v.explained = std::clamp(cal.explained, 0.0, 10.0);
    }
  }
  return v;
}

const char* InconsistencyPolicyName(InconsistencyPolicy p) {
  return p == InconsistencyPolicy::kRefuse    ? "refuse"
         : p == InconsistencyPolicy::kExclude ? "exclude"
                                              : "warn";
}

StatusOr<InconsistencyPolicy> ParseInconsistencyPolicy(const std::string& s) {
  if (s == "warn") return InconsistencyPolicy::kWarn;
  if (s == "refuse") return InconsistencyPolicy::kRefuse;
  if (s == "exclude") return InconsistencyPolicy::kExclude;
  return Status::Error("--on_inconsistent=" + s +
                       ": expected warn (write, and record the verdict), refuse (write "
                       "nothing) or exclude (re-estimate without the isolated channels)");
}

}  // namespace shct
