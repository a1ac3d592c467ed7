// Kinematics at the noise bound; see kinematics/kinematics_ml.h for the equations.
#include "kinematics/kinematics_ml.h"

#include <glog/logging.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/parse.h"
#include "estimators/linear_least_squares.h"
#include "health/channel_selection.h"
#include "health/rest_check.h"
#include "models/geometry.h"

namespace shct {
namespace {

// The noise-free fallback (as PredictExclusionNoiseGrowth): a common σ, V.
constexpr double kAssumedSigmaV = 1e-3;

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

Eigen::VectorXd SigmaOf(const std::vector<RestChannelStats>& stats, bool* assumed) {
  std::vector<double> positive;
  for (const RestChannelStats& s : stats)
    if (s.noise_v > 0.0) positive.push_back(s.noise_v);
  double fill = Median(positive);
  if (!(fill > 0.0)) {
    fill = kAssumedSigmaV;
    *assumed = true;
  }
  Eigen::VectorXd sigma(stats.size());
  for (size_t i = 0; i < stats.size(); ++i)
    sigma[i] = stats[i].noise_v > 0.0 ? stats[i].noise_v : fill;
  return sigma;
}

std::string CalibrationName(const Calibration& c) {
  return c.path.empty() ? std::string("calibration") : c.path;
}

// ∂a_p/∂x (3×9) of the header's point move, at the frame's ω.
Eigen::Matrix<double, 3, kKinematicsOutputs> PointJacobian(const Eigen::Vector3d& w,
                                                           const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 3, kKinematicsOutputs> t;
  t.block<3, 3>(0, 0) = -Skew(p);
  t.block<3, 3>(0, 3).setIdentity();
  t.block<3, 3>(0, 6) = w.dot(p) * Eigen::Matrix3d::Identity() + w * p.transpose() -
                        2.0 * p * w.transpose();
  return t;
}

// The accelerometer geometry's Jacobian pieces: H (N×6) and G (N_g×3) of the header.
void Design(const Calibration& c, Eigen::MatrixXd* H, Eigen::MatrixXd* G) {
  const int n = static_cast<int>(c.accelerometers.size());
  const int ng = static_cast<int>(c.gyroscopes.size());
  H->resize(n, 6);
  G->resize(ng, 3);
  for (int i = 0; i < n; ++i) {
    const AccelerometerCalibration& a = c.accelerometers[i];
    const Eigen::Vector3d axis = a.axis.normalized();
    H->block<1, 3>(i, 0) = a.sensitivity * a.position_mm.cross(axis).transpose();
    H->block<1, 3>(i, 3) = a.sensitivity * axis.transpose();
  }
  for (int j = 0; j < ng; ++j)
    G->row(j) =
        c.gyroscopes[j].sensitivity * c.gyroscopes[j].axis.normalized().transpose();
}

// D(ω) = ∂h/∂ω (N×3).
void ModelJacobian(const Calibration& c, const Eigen::Vector3d& w, Eigen::MatrixXd* D) {
  D->resize(static_cast<Eigen::Index>(c.accelerometers.size()), 3);
  for (size_t i = 0; i < c.accelerometers.size(); ++i) {
    const AccelerometerCalibration& a = c.accelerometers[i];
    const Eigen::Vector3d n = a.axis.normalized();
    const Eigen::Vector3d& r = a.position_mm;
    D->row(i) =
        a.sensitivity * (r.dot(w) * n + n.dot(w) * r - 2.0 * n.dot(r) * w).transpose();
  }
}

// The full Jacobian J ((N + N_g) × 9) of the header.
void FullJacobian(const Eigen::MatrixXd& H,
                  const Eigen::MatrixXd& D,
                  const Eigen::MatrixXd& G,
                  Eigen::MatrixXd* J) {
  const Eigen::Index n = H.rows(), ng = G.rows();
  J->setZero(n + ng, kKinematicsOutputs);
  J->block(0, 0, n, 6) = H;
  J->block(0, 6, n, 3) = D;
  J->block(n, 6, ng, 3) = G;
}

// Parses one covariance block {"parameters": [...], "matrix": [[...]]} into `out`
// (rows/columns named in `names`; others left as they are). Returns which were found.
StatusOr<std::vector<bool>> ReadBlock(const nlohmann::ordered_json& block,
                                      const std::vector<std::string>& names,
                                      const std::string& where,
                                      Eigen::MatrixXd* out) {
  const auto bad = [&](const std::string& what) {
    return Status::Error(where + ": expected " + what);
  };
  if (!block.is_object() || !block.contains("parameters") || !block.contains("matrix"))
    return bad("an object with \"parameters\" and \"matrix\"");
  const nlohmann::ordered_json& p = block["parameters"];
  const nlohmann::ordered_json& m = block["matrix"];
  if (!p.is_array()) return bad("\"parameters\" to be an array of names");
  const size_t k = p.size();
  if (!m.is_array() || m.size() != k)
    return bad("a " + std::to_string(k) + "×" + std::to_string(k) + " matrix of numbers");
  std::vector<int> index(k, -1);
  for (size_t a = 0; a < k; ++a) {
    if (!p[a].is_string()) return bad("\"parameters\" to be an array of names");
    const auto it = std::find(names.begin(), names.end(), p[a].get<std::string>());
    if (it != names.end()) index[a] = static_cast<int>(it - names.begin());
  }
  for (size_t a = 0; a < k; ++a) {
    if (!m[a].is_array() || m[a].size() != k)
      return bad("a " + std::to_string(k) + "×" + std::to_string(k) +
                 " matrix of numbers");
    for (size_t b = 0; b < k; ++b)
      if (!m[a][b].is_number() || !std::isfinite(m[a][b].get<double>()))
        return bad("a " + std::to_string(k) + "×" + std::to_string(k) +
                   " matrix of finite numbers");
  }
  std::vector<bool> found(names.size(), false);
  for (size_t a = 0; a < k; ++a) {
    if (index[a] < 0) continue;
    found[index[a]] = true;
    for (size_t b = 0; b < k; ++b)
      if (index[b] >= 0) (*out)(index[a], index[b]) = m[a][b].get<double>();
  }
  return found;
}

// Tangent-isotropic covariance of a unit axis with rms angle axis_deg.
Eigen::Matrix3d AxisCovariance(const Eigen::Vector3d& axis, double axis_deg) {
  const Eigen::Vector3d n = axis.normalized();
  const double s = axis_deg * kPi / 180.0;
  return 0.5 * s * s * (Eigen::Matrix3d::Identity() - n * n.transpose());
}

// F with C = F Fᵀ for a symmetric positive semi-definite C (rank-deficient allowed:
// the axis blocks have rank 2). Dynamic-size: it runs once per channel when the
// perturbation is created, not per frame; the fixed-size 7×7 and 4×4 eigensolvers
// were two more instantiations, ~20 % of this file's compile time (same F to the bit).
Eigen::MatrixXd Factor(const Eigen::MatrixXd& c) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (c + c.transpose()));
  const Eigen::VectorXd root = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eig.eigenvectors() * root.asDiagonal();
}

}  // namespace

StatusOr<KinematicsMethod> ParseKinematicsMethod(const std::string& s) {
  if (s == "pinv") return KinematicsMethod::kPinv;
  if (s == "ml") return KinematicsMethod::kMl;
  return Status::Error("--method=" + s +
                       ": expected pinv (the seed's 12-unknown pseudo-inverse) or ml "
                       "(gyro-aided maximum likelihood)");
}

const char* KinematicsMethodName(KinematicsMethod m) {
  return m == KinematicsMethod::kMl ? "ml" : "pinv";
}

KinematicsVector ToVector(const KinematicsSample& s) {
  KinematicsVector x;
  x << s.wdot, s.a, s.w;
  return x;
}

StatusOr<ChannelNoise> MeasureChannelNoise(const Calibration& c, const Trial& rest) {
  std::vector<std::string> acc, gyro;
  for (const AccelerometerCalibration& a : c.accelerometers) acc.push_back(a.channel);
  for (const GyroscopeCalibration& g : c.gyroscopes) gyro.push_back(g.channel);
  StatusOr<std::vector<RestChannelStats>> sa = MeasureRestTrial(rest, acc);
  if (!sa.ok()) return sa.status();
  StatusOr<std::vector<RestChannelStats>> sg = MeasureRestTrial(rest, gyro);
  if (!sg.ok()) return sg.status();
  ChannelNoise out;
  out.acc_v = SigmaOf(*sa, &out.assumed);
  out.gyro_v = SigmaOf(*sg, &out.assumed);
  out.rest_frames = rest.frames();
  return out;
}

StatusOr<KinematicsCovariance> KinematicsCrb(const Calibration& c,
                                             const ChannelNoise& noise,
                                             const Eigen::Vector3d& w) {
  CHECK_EQ(noise.acc_v.size(), static_cast<Eigen::Index>(c.accelerometers.size()));
  CHECK_EQ(noise.gyro_v.size(), static_cast<Eigen::Index>(c.gyroscopes.size()));
  Eigen::MatrixXd H, G, D, J;
  Design(c, &H, &G);
  ModelJacobian(c, w, &D);
  FullJacobian(H, D, G, &J);
  Eigen::VectorXd weight(J.rows());
  weight << noise.acc_v.cwiseInverse().cwiseAbs2(),
      noise.gyro_v.cwiseInverse().cwiseAbs2();
  const KinematicsCovariance info = J.transpose() * weight.asDiagonal() * J;
  // Column-scaled inverse: the outputs' units differ by ~1e4.
  const KinematicsVector d = info.diagonal().cwiseSqrt();
  if (!(d.minCoeff() > 0.0))
    return Status::Error("kinematics: the sensors do not determine ω̇, a₀ − g and ω");
  const KinematicsCovariance scaled =
      d.cwiseInverse().asDiagonal() * info * d.cwiseInverse().asDiagonal();
  Eigen::LDLT<KinematicsCovariance> ldlt(scaled);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-12))
    return Status::Error(
        "kinematics: the Fisher information of ω̇, a₀ − g and ω is singular (the sensor "
        "geometry does not determine them)");
  return KinematicsCovariance(d.cwiseInverse().asDiagonal() *
                              ldlt.solve(KinematicsCovariance::Identity()) *
                              d.cwiseInverse().asDiagonal());
}

StatusOr<CalibrationUncertainty> CalibrationUncertainty::FromCalibration(
    const Calibration& c) {
  static const std::vector<std::string> kAcc = {"S",   "n_x", "n_y", "n_z",
                                                "r_x", "r_y", "r_z"};
  static const std::vector<std::string> kGyro = {"S", "n_x", "n_y", "n_z"};
  CalibrationUncertainty out;
  const nlohmann::ordered_json* channels = nullptr;
  if (c.covariance.is_object()) {
    if (c.covariance.contains("channels") && c.covariance["channels"].is_object())
      channels = &c.covariance["channels"];
    out.joint_ignored = c.covariance.contains("joint");
  }
  const std::string name = CalibrationName(c);
  // One channel: the covariance block's parameters, then std for the others.
  const auto fill = [&](const std::string& channel, const std::vector<std::string>& names,
                        Eigen::MatrixXd* m, const auto& from_std) -> Status {
    m->setZero(names.size(), names.size());
    std::vector<bool> found(names.size(), false);
    if (channels != nullptr && channels->contains(channel)) {
      StatusOr<std::vector<bool>> f =
          ReadBlock((*channels)[channel], names, name + ": covariance of " + channel, m);
      if (!f.ok()) return f.status();
      found = *f;
    }
    const bool any_block = std::find(found.begin(), found.end(), true) != found.end();
    const bool any_std = from_std(m, found);
    if (!any_block && !any_std) out.missing.push_back(channel);
    return Status::Ok();
  };
  // The modes, per channel in the calibration's order (zero where a mode lists none).
  for (const CalibrationMode& cm : c.modes) {
    Mode m;
    m.name = cm.name;
    m.acc.assign(c.accelerometers.size(), Eigen::Matrix<double, 7, 1>::Zero());
    m.gyro.assign(c.gyroscopes.size(), Eigen::Vector4d::Zero());
    for (size_t i = 0; i < c.accelerometers.size(); ++i)
      if (const ChannelModeDelta* d = cm.Find(c.accelerometers[i].channel))
        m.acc[i] << d->sensitivity, d->axis, d->position_mm;
    for (size_t j = 0; j < c.gyroscopes.size(); ++j)
      if (const ChannelModeDelta* d = cm.Find(c.gyroscopes[j].channel))
        m.gyro[j] << d->sensitivity, d->axis;
    out.modes.push_back(std::move(m));
  }
  // Σ_m d², per parameter of one channel: what a std-derived variance leaves to the
  // independent part (header).
  const auto mode_square = [&](bool acc, size_t i) {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(acc ? 7 : 4);
    for (const Mode& m : out.modes) {
      if (acc)
        v += m.acc[i].cwiseAbs2();
      else
        v += m.gyro[i].cwiseAbs2();
    }
    return v;
  };
  const auto less = [](double total, double common) {
    return std::max(0.0, total - common);
  };
  const auto axis_rad2 = [](double axis_deg) {
    const double a = axis_deg * kPi / 180.0;
    return a * a;
  };
  for (size_t i = 0; i < c.accelerometers.size(); ++i) {
    const AccelerometerCalibration& a = c.accelerometers[i];
    const Eigen::VectorXd common = mode_square(true, i);
    Eigen::MatrixXd m;
    SHCT_RETURN_IF_ERROR(fill(
        a.channel, kAcc, &m, [&](Eigen::MatrixXd* m, const std::vector<bool>& found) {
          if (!a.std) return false;
          bool any = false;
          if (!found[0]) {
            (*m)(0, 0) = less(a.std->sensitivity * a.std->sensitivity, common[0]);
            any = true;
          }
          if (!found[1]) {
            const double rest =
                less(axis_rad2(a.std->axis_deg), common.segment<3>(1).sum());
            m->block<3, 3>(1, 1) = AxisCovariance(a.axis, std::sqrt(rest) * 180.0 / kPi);
            any = true;
          }
          if (!found[4] && a.std->position_mm) {
            for (int k = 0; k < 3; ++k)
              (*m)(4 + k, 4 + k) = less(
                  (*a.std->position_mm)[k] * (*a.std->position_mm)[k], common[4 + k]);
            any = true;
          }
          return any;
        }));
    out.acc.push_back(m);
  }
  for (size_t j = 0; j < c.gyroscopes.size(); ++j) {
    const GyroscopeCalibration& g = c.gyroscopes[j];
    const Eigen::VectorXd common = mode_square(false, j);
    Eigen::MatrixXd m;
    SHCT_RETURN_IF_ERROR(fill(
        g.channel, kGyro, &m, [&](Eigen::MatrixXd* m, const std::vector<bool>& found) {
          if (!g.std) return false;
          if (!found[0])
            (*m)(0, 0) = less(g.std->sensitivity * g.std->sensitivity, common[0]);
          if (!found[1]) {
            const double rest =
                less(axis_rad2(g.std->axis_deg), common.segment<3>(1).sum());
            m->block<3, 3>(1, 1) = AxisCovariance(g.axis, std::sqrt(rest) * 180.0 / kPi);
          }
          return !found[0] || !found[1];
        }));
    out.gyro.push_back(m);
  }
  // A channel a mode moves has an uncertainty even without a std.
  std::vector<std::string> missing;
  for (const std::string& ch : out.missing) {
    bool moved = false;
    for (const CalibrationMode& cm : c.modes) moved = moved || cm.Find(ch) != nullptr;
    if (!moved) missing.push_back(ch);
  }
  out.missing = std::move(missing);
  return out;
}

StatusOr<KinematicsEstimator> KinematicsEstimator::Create(
    const Calibration& c,
    const Trial& rest,
    const Eigen::Vector3d& gravity_direction_in_helmet,
    const KinematicsEstimatorOptions& options) {
  StatusOr<HelmetKinematics> pinv =
      HelmetKinematics::Create(c, rest, gravity_direction_in_helmet);
  if (!pinv.ok()) return pinv.status();
  KinematicsEstimator e(std::move(*pinv));
  e.method_ = options.method;
  e.steps_ = std::max(0, options.gauss_newton_steps);
  if (options.noise) {
    e.noise_ = *options.noise;
  } else {
    StatusOr<ChannelNoise> noise = MeasureChannelNoise(c, rest);
    if (!noise.ok()) return noise.status();
    e.noise_ = std::move(*noise);
  }
  const int n = static_cast<int>(c.accelerometers.size());
  const int ng = static_cast<int>(c.gyroscopes.size());
  CHECK_EQ(e.noise_.acc_v.size(), n);
  CHECK_EQ(e.noise_.gyro_v.size(), ng);
  StatusOr<CalibrationUncertainty> u = CalibrationUncertainty::FromCalibration(c);
  if (!u.ok()) return u.status();
  e.uncertainty_ = std::move(*u);
  e.minus_g_ = -c.gravity_mm_s2 * gravity_direction_in_helmet.normalized();

  e.s_.resize(n);
  e.n_.resize(n, 3);
  e.r_.resize(n, 3);
  e.nr_.resize(n);
  for (int i = 0; i < n; ++i) {
    const AccelerometerCalibration& a = c.accelerometers[i];
    e.s_[i] = a.sensitivity;
    e.n_.row(i) = a.axis.normalized().transpose();
    e.r_.row(i) = a.position_mm.transpose();
    e.nr_[i] = e.n_.row(i).dot(e.r_.row(i));
  }
  e.sg_.resize(ng);
  e.ng_.resize(ng, 3);
  for (int j = 0; j < ng; ++j) {
    e.sg_[j] = c.gyroscopes[j].sensitivity;
    e.ng_.row(j) = c.gyroscopes[j].axis.normalized().transpose();
  }
  Design(c, &e.H_, &e.G_);

  // ---- ML constants: B and Q from the whitened design A = Σa^{-½} H by the
  // column-scaled QR + SVD (estimators/linear_least_squares.h).
  const Eigen::VectorXd wa = e.noise_.acc_v.cwiseInverse();  // Σa^{-½}
  const Eigen::VectorXd wg = e.noise_.gyro_v.cwiseInverse();
  StatusOr<LinearLeastSquares> ls = LinearLeastSquares::Factor(
      wa.asDiagonal() * e.H_,
      {"wdot_x", "wdot_y", "wdot_z", "(a0-g)_x", "(a0-g)_y", "(a0-g)_z"});
  if (!ls.ok())
    return Status::Error(
        "kinematics: the accelerometers do not determine ω̇ and a₀ − g: " +
        ls.status().message());
  const Eigen::MatrixXd a_pinv = ls->PseudoInverse();  // 6×N, A⁺
  e.B_ = a_pinv * wa.asDiagonal();
  const Eigen::MatrixXd proj =
      Eigen::MatrixXd::Identity(n, n) - (wa.asDiagonal() * e.H_) * a_pinv;  // Π⊥
  e.Q_ = wa.asDiagonal() * proj * wa.asDiagonal();
  e.Q_ = 0.5 * (e.Q_ + e.Q_.transpose());
  StatusOr<LinearLeastSquares> gls =
      LinearLeastSquares::Factor(wg.asDiagonal() * e.G_, {"w_x", "w_y", "w_z"});
  if (!gls.ok())
    return Status::Error("kinematics: the gyroscope axes do not determine ω: " +
                         gls.status().message());
  e.gyro_ls_ = gls->PseudoInverse() * wg.asDiagonal();
  e.gt_w_ = e.G_.transpose() * wg.cwiseAbs2().asDiagonal();
  e.gt_w_g_ = e.gt_w_ * e.G_;

  // ---- The pinv's constant L (header).
  const auto& P = e.pinv_.P();
  e.pinv_l_.setZero(kKinematicsOutputs, n + ng);
  e.pinv_l_.block(0, 0, 1, n) = 0.5 * (P.row(7) - P.row(5));
  e.pinv_l_.block(1, 0, 1, n) = 0.5 * (P.row(2) - P.row(6));
  e.pinv_l_.block(2, 0, 1, n) = 0.5 * (P.row(3) - P.row(1));
  e.pinv_l_.block(3, 0, 3, n) = P.bottomRows<3>();
  e.pinv_l_.block(6, n, 3, ng) = e.pinv_.G();

  return e;
}

void KinematicsEstimator::Model(const Eigen::Vector3d& w,
                                Eigen::VectorXd* h,
                                Eigen::Matrix<double, Eigen::Dynamic, 3>* D) const {
  const double ww = w.squaredNorm();
  for (Eigen::Index i = 0; i < s_.size(); ++i) {
    const double nw = n_.row(i).dot(w), rw = r_.row(i).dot(w);
    (*h)[i] = s_[i] * (nw * rw - ww * nr_[i]);
    if (D != nullptr)
      D->row(i) =
          s_[i] * (rw * n_.row(i) + nw * r_.row(i) - 2.0 * nr_[i] * w.transpose());
  }
}

KinematicsSample KinematicsEstimator::Apply(double t,
                                            const double* acc_v,
                                            const double* gyro_v,
                                            KinematicsWorkspace* ws,
                                            KinematicsLinearisation* lin) const {
  if (method_ == KinematicsMethod::kPinv) {
    if (lin != nullptr) lin->L = pinv_l_;
    return pinv_.Apply(t, acc_v, gyro_v);
  }
  CHECK(ws != nullptr) << "KinematicsEstimator::Apply: no workspace";
  const Eigen::Index n = s_.size(), ng = sg_.size();
  // Sized once per workspace; a no-op for one carried from frame to frame.
  ws->h.resize(n);
  ws->D.resize(n, 3);
  const Eigen::Map<const Eigen::VectorXd> v(acc_v, n), vg(gyro_v, ng);
  ws->ya = v - pinv_.accelerometer_offsets();
  ws->yg = vg - pinv_.gyroscope_offsets();
  const Eigen::VectorXd& yg = ws->yg;
  Eigen::Vector3d w = gyro_ls_ * yg;  // ω⁽⁰⁾: the gyros alone
  for (int k = 0; k < steps_; ++k) {
    Model(w, &ws->h, &ws->D);
    ws->r = ws->ya - ws->h;
    // Q D and Dᵀ (Q D) by plain loops, not Eigen's blocked matrix products (their
    // packing of a 20×20 by 20×3 and a 3×20 by 20×3 product was ~45 % of ml's time):
    // each entry the same sum in the same order (over k, from 0), so the same bits.
    ws->QD.setZero(n, 3);
    double* __restrict c0 = ws->QD.col(0).data();
    double* __restrict c1 = ws->QD.col(1).data();
    double* __restrict c2 = ws->QD.col(2).data();
    for (Eigen::Index k = 0; k < n; ++k) {
      const double* __restrict q = Q_.col(k).data();
      const double d0 = ws->D(k, 0), d1 = ws->D(k, 1), d2 = ws->D(k, 2);
      for (Eigen::Index i = 0; i < n; ++i) {
        c0[i] += q[i] * d0;
        c1[i] += q[i] * d1;
        c2[i] += q[i] * d2;
      }
    }
    Eigen::Matrix3d normal;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        double sum = 0.0;
        for (Eigen::Index i = 0; i < n; ++i) sum += ws->D(i, a) * ws->QD(i, b);
        normal(a, b) = sum;
      }
    }
    normal += gt_w_g_;
    const Eigen::Vector3d rhs = ws->QD.transpose() * ws->r + gt_w_ * yg - gt_w_g_ * w;
    w += normal.ldlt().solve(rhs);
  }
  Model(w, &ws->h, lin != nullptr ? &ws->D : nullptr);
  ws->r = ws->ya - ws->h;
  const Eigen::Matrix<double, 6, 1> phi = B_ * ws->r;
  KinematicsSample s;
  s.t = t;
  s.wdot = phi.head<3>();
  s.a = phi.tail<3>();
  s.w = w;
  if (lin != nullptr) {
    // L = I⁻¹ Jᵀ Σ⁻¹ at ω̂ (header).
    FullJacobian(H_, ws->D, G_, &ws->J);
    Eigen::VectorXd weight(n + ng);
    weight << noise_.acc_v.cwiseInverse().cwiseAbs2(),
        noise_.gyro_v.cwiseInverse().cwiseAbs2();
    const Eigen::MatrixXd jw = ws->J.transpose() * weight.asDiagonal();  // 9×(N+N_g)
    const KinematicsCovariance info = jw * ws->J;
    const KinematicsVector d = info.diagonal().cwiseSqrt().cwiseInverse();
    const KinematicsCovariance scaled = d.asDiagonal() * info * d.asDiagonal();
    lin->L = d.asDiagonal() * scaled.ldlt().solve(d.asDiagonal() * jw);
  }
  return s;
}

void KinematicsEstimator::CalibrationErrors(const KinematicsSample& s,
                                            Eigen::VectorXd* v,
                                            Eigen::MatrixXd* E) const {
  const Eigen::Index n = s_.size(), ng = sg_.size();
  const Eigen::Index nm = static_cast<Eigen::Index>(uncertainty_.modes.size());
  v->resize(n + ng);
  E->resize(n + ng, nm);
  const Eigen::Matrix3d W = Skew(s.wdot) + Skew(s.w) * Skew(s.w);
  const double rest_n = std::max<double>(1.0, static_cast<double>(noise_.rest_frames));
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d ni = n_.row(i).transpose(), ri = r_.row(i).transpose();
    const Eigen::Vector3d df = s.a + W * ri - minus_g_;  // fᵢ − f_rest
    Eigen::Matrix<double, 1, 7> j;
    j(0) = -ni.dot(df);
    j.segment<3>(1) = -s_[i] * df.transpose();
    j.segment<3>(4) = -s_[i] * ni.transpose() * W;
    (*v)[i] = (j * uncertainty_.acc[i] * j.transpose())(0, 0) +
              noise_.acc_v[i] * noise_.acc_v[i] / rest_n;
    for (Eigen::Index m = 0; m < nm; ++m)
      (*E)(i, m) = j.dot(uncertainty_.modes[m].acc[i]);
  }
  for (Eigen::Index j = 0; j < ng; ++j) {
    Eigen::Matrix<double, 1, 4> jc;
    jc(0) = -ng_.row(j).dot(s.w);
    jc.segment<3>(1) = -sg_[j] * s.w.transpose();
    (*v)[n + j] = (jc * uncertainty_.gyro[j] * jc.transpose())(0, 0) +
                  noise_.gyro_v[j] * noise_.gyro_v[j] / rest_n;
    for (Eigen::Index m = 0; m < nm; ++m)
      (*E)(n + j, m) = jc.dot(uncertainty_.modes[m].gyro[j]);
  }
}

KinematicsCovariance KinematicsEstimator::NoiseCovariance(
    const KinematicsLinearisation& lin) const {
  Eigen::VectorXd var(lin.L.cols());
  var << noise_.acc_v.cwiseAbs2(), noise_.gyro_v.cwiseAbs2();
  return lin.L * var.asDiagonal() * lin.L.transpose();
}

KinematicsCovariance KinematicsEstimator::CalibrationCovariance(
    const KinematicsSample& s, const KinematicsLinearisation& lin) const {
  Eigen::VectorXd v;
  Eigen::MatrixXd E;
  CalibrationErrors(s, &v, &E);
  const Eigen::Matrix<double, kKinematicsOutputs, Eigen::Dynamic> le = lin.L * E;
  return lin.L * v.asDiagonal() * lin.L.transpose() + le * le.transpose();
}

KinematicsVector KinematicsEstimator::Sigma(
    const KinematicsSample& s,
    const KinematicsLinearisation& lin,
    const std::optional<Eigen::Vector3d>& point_mm) const {
  Eigen::VectorXd var;
  Eigen::MatrixXd E;
  CalibrationErrors(s, &var, &E);
  var.head(s_.size()) += noise_.acc_v.cwiseAbs2();
  var.tail(sg_.size()) += noise_.gyro_v.cwiseAbs2();
  const Eigen::VectorXd root = var.cwiseSqrt();
  Eigen::Matrix<double, kKinematicsOutputs, Eigen::Dynamic> l = lin.L;
  if (point_mm) l.middleRows<3>(3) = PointJacobian(s.w, *point_mm) * lin.L;
  return ((l * root.asDiagonal()).rowwise().squaredNorm() +
          (l * E).rowwise().squaredNorm())
      .cwiseSqrt();
}

KinematicsEstimator::SigmaPartsResult KinematicsEstimator::SigmaParts(
    const KinematicsSample& s,
    const KinematicsLinearisation& lin,
    const std::optional<Eigen::Vector3d>& point_mm) const {
  Eigen::Matrix<double, kKinematicsOutputs, Eigen::Dynamic> l = lin.L;
  if (point_mm) l.middleRows<3>(3) = PointJacobian(s.w, *point_mm) * lin.L;
  Eigen::VectorXd noise(l.cols());
  noise << noise_.acc_v.cwiseAbs2(), noise_.gyro_v.cwiseAbs2();
  Eigen::VectorXd v;
  Eigen::MatrixXd E;
  CalibrationErrors(s, &v, &E);
  const Eigen::Matrix<double, kKinematicsOutputs, Eigen::Dynamic> le = l * E;
  SigmaPartsResult out;
  out.calibration = l * v.asDiagonal() * l.transpose() + le * le.transpose();
  out.noise = l * noise.asDiagonal() * l.transpose();
  return out;
}

void SigmaColumns(const KinematicsEstimator::SigmaPartsResult& parts,
                  double* total,
                  double* split) {
  for (int a = 0; a < kKinematicsOutputs; ++a) {
    const double c = std::max(0.0, parts.calibration(a, a));
    const double n = std::max(0.0, parts.noise(a, a));
    total[a] = std::sqrt(c + n);
    split[a] = std::sqrt(c);
    split[kKinematicsOutputs + a] = std::sqrt(n);
  }
  // Within each output (ω̇ 0–2, a 3–5, ω 6–8): xy, xz, yz.
  static const int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int q = 0; q < 3; ++q) {
    for (int k = 0; k < 3; ++k) {
      const int i = 3 * q + kPairs[k][0], j = 3 * q + kPairs[k][1];
      const double d = split[i] * split[j];
      const double r = d > 0.0 ? parts.calibration(i, j) / d : 0.0;
      split[2 * kKinematicsOutputs + 3 * q + k] = std::clamp(r, -1.0, 1.0);
    }
  }
}

std::vector<std::string> SigmaWarnings(const KinematicsEstimator& e,
                                       const Calibration& c,
                                       const std::string& who) {
  std::vector<std::string> out;
  const std::vector<std::string>& missing = e.uncertainty().missing;
  if (!missing.empty()) {
    const bool all = missing.size() == c.accelerometers.size() + c.gyroscopes.size();
    out.push_back(who + ": " +
                  (all ? std::string("the calibration has no covariance or std")
                       : JoinChannels(missing) + ": no covariance or std in the "
                                                 "calibration") +
                  "; the calibration part of the σ is 0 " + (all ? "" : "for them ") +
                  "(the sensor noise and the rest offsets' error remain)");
  }
  if (e.uncertainty().joint_ignored) {
    out.push_back(who +
                  ": the calibration's joint covariance (rig parameters) is not used: "
                  "the σ takes the channels as uncorrelated");
  }
  if (e.noise().assumed) {
    out.push_back(who +
                  ": the rest trial shows no noise on some kind of channel; a common 1 "
                  "mV is assumed for it in the σ");
  }
  return out;
}

KinematicsSample MoveToPoint(const KinematicsSample& s, const Eigen::Vector3d& p_mm) {
  KinematicsSample out = s;
  out.a = s.a + s.wdot.cross(p_mm) + s.w.cross(s.w.cross(p_mm));
  return out;
}

StatusOr<Eigen::Vector3d> ParsePointMm(const std::string& s) {
  return internal::ParseXyzFlag("point_mm", s, "(mm, in {H}), e.g. 0,0,-60");
}

// ---- KinematicsPerturbation ----

StatusOr<KinematicsPerturbation> KinematicsPerturbation::Create(
    const Calibration& c,
    const Trial& rest,
    const Eigen::Vector3d& gravity_direction_in_helmet,
    KinematicsMethod method,
    const std::optional<Eigen::Vector3d>& point_mm) {
  KinematicsPerturbation p;
  KinematicsEstimatorOptions options;
  options.method = method;
  StatusOr<KinematicsEstimator> est =
      KinematicsEstimator::Create(c, rest, gravity_direction_in_helmet, options);
  if (!est.ok()) return est.status();
  p.c_ = c;
  p.rest_ = rest;
  p.gravity_ = gravity_direction_in_helmet;
  p.method_ = method;
  p.point_ = point_mm;
  for (const auto& m : est->uncertainty().acc) p.acc_factor_.push_back(Factor(m));
  for (const auto& m : est->uncertainty().gyro) p.gyro_factor_.push_back(Factor(m));
  p.nominal_.emplace(std::move(*est));
  return p;
}

Status KinematicsPerturbation::CheckTrial(const Trial& trial) const {
  const std::string name = trial.path.empty() ? "trial" : trial.path;
  for (const std::string& ch : nominal_->pinv().accelerometer_channels())
    if (!trial.Has(ch)) return Status::Error(name + ": no column '" + ch + "'");
  for (const std::string& ch : nominal_->pinv().gyroscope_channels())
    if (!trial.Has(ch)) return Status::Error(name + ": no column '" + ch + "'");
  if (!trial.Has("t")) return Status::Error(name + ": no column 't'");
  return Status::Ok();
}

KinematicsSeries KinematicsPerturbation::Run(const KinematicsEstimator& est,
                                             const Trial& trial,
                                             const Eigen::VectorXd* extra_acc,
                                             const Eigen::VectorXd* extra_gyro,
                                             std::mt19937_64* rng) const {
  CHECK(CheckTrial(trial).ok()) << CheckTrial(trial).message();
  const auto& acc_ch = est.pinv().accelerometer_channels();
  const auto& gyro_ch = est.pinv().gyroscope_channels();
  const size_t n = acc_ch.size(), ng = gyro_ch.size();
  std::vector<const double*> acc(n), gyro(ng);
  for (size_t i = 0; i < n; ++i) acc[i] = trial.Column(acc_ch[i]).data();
  for (size_t j = 0; j < ng; ++j) gyro[j] = trial.Column(gyro_ch[j]).data();
  const std::vector<double>& t = trial.Column("t");
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<double> va(n), vg(ng);
  KinematicsWorkspace ws;  // this call's own: Run may be called from many threads
  KinematicsSeries out(trial.frames());
  for (size_t f = 0; f < trial.frames(); ++f) {
    for (size_t i = 0; i < n; ++i) {
      va[i] = acc[i][f];
      if (rng != nullptr) va[i] += (*extra_acc)[i] + est.noise().acc_v[i] * z(*rng);
    }
    for (size_t j = 0; j < ng; ++j) {
      vg[j] = gyro[j][f];
      if (rng != nullptr) vg[j] += (*extra_gyro)[j] + est.noise().gyro_v[j] * z(*rng);
    }
    out[f] = est.Apply(t[f], va.data(), vg.data(), &ws);
    if (point_) out[f] = MoveToPoint(out[f], *point_);
  }
  return out;
}

KinematicsSeries KinematicsPerturbation::Nominal(const Trial& trial) const {
  return Run(*nominal_, trial, nullptr, nullptr, nullptr);
}

KinematicsSeries KinematicsPerturbation::Draw(const Trial& trial,
                                              std::mt19937_64& rng) const {
  std::normal_distribution<double> z(0.0, 1.0);
  Calibration c = c_;
  for (size_t i = 0; i < c.accelerometers.size(); ++i) {
    Eigen::Matrix<double, 7, 1> u;
    for (int k = 0; k < 7; ++k) u[k] = z(rng);
    const Eigen::Matrix<double, 7, 1> d = acc_factor_[i] * u;
    AccelerometerCalibration& a = c.accelerometers[i];
    a.sensitivity += d[0];
    a.axis = (a.axis.normalized() + d.segment<3>(1)).normalized();
    a.position_mm += d.segment<3>(4);
  }
  for (size_t j = 0; j < c.gyroscopes.size(); ++j) {
    Eigen::Vector4d u;
    for (int k = 0; k < 4; ++k) u[k] = z(rng);
    const Eigen::Vector4d d = gyro_factor_[j] * u;
    GyroscopeCalibration& g = c.gyroscopes[j];
    g.sensitivity += d[0];
    g.axis = (g.axis.normalized() + d.segment<3>(1)).normalized();
  }
  // The cross-channel modes: one z per mode, the same for every channel it moves (the
  // axes, already drawn unit, take the mode's δn and are renormalised again).
  for (const CalibrationUncertainty::Mode& m : nominal_->uncertainty().modes) {
    const double zm = z(rng);
    for (size_t i = 0; i < c.accelerometers.size(); ++i) {
      AccelerometerCalibration& a = c.accelerometers[i];
      a.sensitivity += zm * m.acc[i][0];
      a.axis = (a.axis + zm * m.acc[i].segment<3>(1)).normalized();
      a.position_mm += zm * m.acc[i].segment<3>(4);
    }
    for (size_t j = 0; j < c.gyroscopes.size(); ++j) {
      GyroscopeCalibration& g = c.gyroscopes[j];
      g.sensitivity += zm * m.gyro[j][0];
      g.axis = (g.axis + zm * m.gyro[j].segment<3>(1)).normalized();
    }
  }
  KinematicsEstimatorOptions options;
  options.method = method_;
  options.noise = nominal_->noise();
  StatusOr<KinematicsEstimator> est =
      KinematicsEstimator::Create(c, rest_, gravity_, options);
  // The nominal calibration was accepted; a draw within its covariance keeps the rank
  // (a sensitivity drawn ≤ 0 would need a covariance of ~50 % relative).
  CHECK(est.ok()) << est.status().message();
  // The rest offsets' error (mean of N noisy rest frames): one draw per trial.
  const double rest_n =
      std::max<double>(1.0, static_cast<double>(nominal_->noise().rest_frames));
  Eigen::VectorXd da(c.accelerometers.size()), dg(c.gyroscopes.size());
  for (Eigen::Index i = 0; i < da.size(); ++i)
    da[i] = nominal_->noise().acc_v[i] / std::sqrt(rest_n) * z(rng);
  for (Eigen::Index j = 0; j < dg.size(); ++j)
    dg[j] = nominal_->noise().gyro_v[j] / std::sqrt(rest_n) * z(rng);
  return Run(*est, trial, &da, &dg, &rng);
}

}  // namespace shct
