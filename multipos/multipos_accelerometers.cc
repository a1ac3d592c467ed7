#include "multipos/multipos_accelerometers.h"

#include <ceres/ceres.h>
#include <ceres/sphere_manifold.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>

#include "core/format.h"
#include "core/units.h"
#include "models/multipos.h"
#include "models/sensor_model.h"

// The one instantiation of the header's extern templates.
template class Eigen::JacobiSVD<Eigen::MatrixXd>;
template class Eigen::ColPivHouseholderQR<Eigen::MatrixXd>;

namespace shct {
namespace {

using Matrix5d = Eigen::Matrix<double, 5, 5>;

// Hold means V̄ (N×K) and their standard errors σ_i/√N_k.
void HoldMeans(const Trial& trial,
               const std::vector<std::string>& acc,
               const std::vector<Hold>& holds,
               const std::vector<double>& sigma,
               Eigen::MatrixXd* Vbar,
               Eigen::MatrixXd* se) {
  const size_t N = acc.size(), K = holds.size();
  Vbar->resize(N, K);
  se->resize(N, K);
  for (size_t i = 0; i < N; ++i) {
    const std::vector<double>& v = trial.Column(acc[i]);
    for (size_t k = 0; k < K; ++k) {
      (*Vbar)(i, k) = HoldMean(v, holds[k]);
      (*se)(i, k) = sigma[i] / std::sqrt(static_cast<double>(holds[k].frames()));
    }
  }
}

// The refusal of the header: the holds span gravity in fewer than three directions.
// `sv` and `U` the SVD of the centred, whitened hold means.
Status SpreadError(const std::string& path,
                   const std::vector<std::string>& acc,
                   size_t K,
                   const Eigen::VectorXd& sv,
                   const Eigen::MatrixXd& U,
                   double min_spread) {
  const double spread = sv(2) / sv(0);
  const bool one_direction = sv(1) / sv(0) < min_spread;
  const Eigen::VectorXd weak = U.col(one_direction ? 1 : 2);
  Eigen::Index imax = 0;
  weak.cwiseAbs().maxCoeff(&imax);
  return Status::Error(
      path + ": the " + std::to_string(K) + " holds span gravity in only " +
      (one_direction ? "one direction" : "two directions") +
      " (weakest/strongest spread " + internal::FormatFixed(spread, 3) + " < " +
      internal::FormatFixed(min_spread, 3) +
      (one_direction ? "" : "; e.g. all holds turned about one axis") +
      "): unobservable are each channel's axis component along the unseen direction "
      "(nearest " +
      acc[imax] +
      "'s axis) and its offset, which cannot be separated; "
      "add holds tilted about another axis");
}

// The channels' gauge (header): R n_1 = x, R n_2 in the x–y plane (+y), then the
// channel farthest from that plane gets +z (gravity alone cannot tell a reflection).
Eigen::Matrix3d ChannelGauge(const Eigen::MatrixXd& A) {
  const Eigen::Vector3d e1 = A.row(0).normalized();
  Eigen::Vector3d e2 = A.row(1).transpose() - A.row(1).dot(e1) * e1;
  if (e2.norm() < 1e-6 * A.row(1).norm()) e2 = e1.unitOrthogonal();
  e2.normalize();
  Eigen::Vector3d e3 = e1.cross(e2);
  Eigen::Index best = 0;
  double zmax = -1.0;
  for (Eigen::Index i = 2; i < A.rows(); ++i) {
    const double z = A.row(i).normalized().dot(e3);
    if (std::abs(z) > zmax) zmax = std::abs(z), best = i;
  }
  if (A.row(best).dot(e3) < 0.0) e3 = -e3;
  Eigen::Matrix3d R;
  R.row(0) = e1;
  R.row(1) = e2;
  R.row(2) = e3;
  return R;
}

// The linear initial guess (header), in the channels' gauge.
struct LinearGuess {
  Eigen::MatrixXd A;  // N×3, rows S_i n_iᵀ
  Eigen::VectorXd O;  // N
  std::vector<Eigen::Vector3d> u;
};

// The spread check and the ellipsoid fit in the 3 principal components (header).
StatusOr<LinearGuess> LinearInitialGuess(const std::string& path,
                                         const std::vector<std::string>& acc,
                                         const Eigen::MatrixXd& Vbar,
                                         const std::vector<double>& sigma,
                                         double g0,
                                         double min_spread) {
  const size_t N = acc.size(), K = Vbar.cols();
  const Eigen::VectorXd mean = Vbar.rowwise().mean();
  Eigen::MatrixXd Wc = Vbar.colwise() - mean;
  for (size_t i = 0; i < N; ++i) Wc.row(i) /= sigma[i];
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Wc, Eigen::ComputeThinU);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(sv(2) / sv(0) >= min_spread))
    return SpreadError(path, acc, K, sv, svd.matrixU(), min_spread);

  const Eigen::MatrixXd U3 = svd.matrixU().leftCols(3);
  const Eigen::MatrixXd Y = U3.transpose() * Wc;  // 3×K
  Eigen::MatrixXd D(K, 9);
  for (size_t k = 0; k < K; ++k) {
    const Eigen::Vector3d y = Y.col(k);
    D.row(k) << y(0) * y(0), y(1) * y(1), y(2) * y(2), 2 * y(0) * y(1), 2 * y(0) * y(2),
        2 * y(1) * y(2), 2 * y(0), 2 * y(1), 2 * y(2);
  }
  const Eigen::VectorXd q = D.colPivHouseholderQr().solve(Eigen::VectorXd::Ones(K));
  Eigen::Matrix3d Q;
  Q << q(0), q(3), q(4), q(3), q(1), q(5), q(4), q(5), q(2);
  const Eigen::Vector3d pvec(q(6), q(7), q(8));
  Eigen::LLT<Eigen::Matrix3d> llt(Q);
  if (llt.info() != Eigen::Success)
    return Status::Error(path +
                         ": the hold means do not lie on an ellipsoid (the linear "
                         "initial guess failed): are the holds really still?");
  const Eigen::Vector3d y0 = -Q.ldlt().solve(pvec);
  const double r = std::sqrt(1.0 + y0.dot(Q * y0));
  const Eigen::Matrix3d M = llt.matrixL().transpose();
  const Eigen::Map<const Eigen::VectorXd> sigma_v(sigma.data(), N);
  LinearGuess g;
  const Eigen::MatrixXd DU = sigma_v.asDiagonal() * U3;
  g.A = DU * (r / g0) * M.inverse();
  g.O = mean + sigma_v.asDiagonal() * (U3 * y0);
  g.u.resize(K);
  for (size_t k = 0; k < K; ++k) g.u[k] = (M * (Y.col(k) - y0)).normalized();
  const Eigen::Matrix3d R = ChannelGauge(g.A);
  g.A = g.A * R.transpose();
  for (auto& x : g.u) x = R * x;
  return g;
}

// The joint problem of models/multipos.h: its parameter blocks (s_i per unit_i, O_i,
// n_i, u_k) and data. Build adds it to a ceres::Problem; the blocks stay here, so the
// problems built from them must not outlive this. All blocks live in one buffer in a
// fixed order [s | O | n | u]: ceres::Covariance orders its Jacobian's columns by the
// blocks' addresses, so with separate allocations the covariance's last digits (~1e-9
// relative) depended on the heap's history.
class JointProblem {
 public:
  JointProblem(const LinearGuess& guess,
               const Eigen::MatrixXd& Vbar,
               const Eigen::MatrixXd& se,
               double g0,
               double huber_sigmas)
      : Vbar_(Vbar),
        se_(se),
        g0_(g0),
        huber_sigmas_(huber_sigmas),
        N_(Vbar.rows()),
        K_(Vbar.cols()),
        blocks_(5 * N_ + 3 * K_),
        unit_(N_),
        inflation_(N_, 1.0) {
    for (size_t i = 0; i < N_; ++i) {
      *s(i) = 1.0;
      unit_[i] = guess.A.row(i).norm();
      n(i) = guess.A.row(i).transpose() / unit_[i];
      *off(i) = guess.O(i);
    }
    for (size_t k = 0; k < K_; ++k) u(k) = guess.u[k];
    // Channels' gauge: n_1 held on x, n_2 on the x–y circle.
    n(0) = Eigen::Vector3d::UnitX();
    n(1).z() = 0.0;
    n(1).normalize();
  }
  size_t channels() const { return N_; }
  size_t holds() const { return K_; }
  double* s(size_t i) { return &blocks_[i]; }
  double* off(size_t i) { return &blocks_[N_ + i]; }
  Eigen::Map<Eigen::Vector3d> n(size_t i) { return Map3(2 * N_ + 3 * i); }
  Eigen::Map<Eigen::Vector3d> u(size_t k) { return Map3(5 * N_ + 3 * k); }
  double unit(size_t i) const { return unit_[i]; }
  const std::vector<double>& inflation() const { return inflation_; }

  void Build(ceres::Problem* problem, bool robust, bool gauge_free) {
    for (size_t i = 0; i < N_; ++i)
      for (size_t k = 0; k < K_; ++k)
        problem->AddResidualBlock(
            NewMultiposAccelerometerCost(Vbar_(i, k), se_(i, k) * inflation_[i], g0_,
                                         unit_[i]),
            robust ? new ceres::HuberLoss(huber_sigmas_) : nullptr, s(i), n(i).data(),
            off(i), u(k).data());
    for (size_t i = 0; i < N_; ++i) {
      if (!gauge_free && i == 0) {
        problem->SetParameterBlockConstant(n(0).data());
      } else if (!gauge_free && i == 1) {
        problem->SetManifold(n(1).data(), NewXyPlaneAxisManifold());
      } else {
        problem->SetManifold(n(i).data(), new ceres::SphereManifold<3>);
      }
      problem->SetParameterLowerBound(s(i), 0, 1e-6);
    }
    for (size_t k = 0; k < K_; ++k)
      problem->SetManifold(u(k).data(), new ceres::SphereManifold<3>);
  }

  // Inflation (header): each channel's whitened rms at the current parameters,
  // dof-corrected, at least 1.
  void SetInflation() {
    const double params = 4.0 * N_ + 2.0 * K_ - 3.0;
    const double dof_factor = (N_ * K_) / std::max(1.0, N_ * K_ - params);
    for (size_t i = 0; i < N_; ++i) {
      double ss = 0.0;
      for (size_t k = 0; k < K_; ++k) {
        const double e = (MultiposAccelerometerModel(s(i), n(i).data(), off(i),
                                                     u(k).data(), g0_, unit_[i]) -
                          Vbar_(i, k)) /
                         se_(i, k);
        ss += e * e;
      }
      inflation_[i] = std::max(1.0, std::sqrt(dof_factor * ss / K_));
    }
  }

 private:
  Eigen::Map<Eigen::Vector3d> Map3(size_t at) {
    return Eigen::Map<Eigen::Vector3d>(&blocks_[at]);
  }
  const Eigen::MatrixXd& Vbar_;
  const Eigen::MatrixXd& se_;
  const double g0_, huber_sigmas_;
  const size_t N_, K_;
  std::vector<double> blocks_;
  std::vector<double> unit_, inflation_;
};

// The two passes (header): plain, inflation, robust into `problem` (channels' gauge).
Status SolveJoint(const std::string& path,
                  JointProblem* joint,
                  ceres::Problem* problem,
                  ceres::Solver::Summary* summary) {
  const ceres::Solver::Options so = MultiposSolverOptions();
  {
    ceres::Problem plain;
    joint->Build(&plain, false, false);
    ceres::Solve(so, &plain, summary);
    if (!summary->IsSolutionUsable())
      return Status::Error(path + ": accelerometer solve failed: " + summary->message);
    joint->SetInflation();
  }
  joint->Build(problem, true, false);
  ceres::Solve(so, problem, summary);
  if (!summary->IsSolutionUsable())
    return Status::Error(path + ": accelerometer solve failed: " + summary->message);
  return Status::Ok();
}

// The rotation R that best aligns the axes n_i onto the reference's a_i, from
// H = Σ a_i n_iᵀ (Kabsch: R = U D Vᵀ of H's SVD). Reflections allowed (gravity cannot
// tell them) unless the common axes are coplanar, where the third direction is not
// determined: then proper.
Eigen::Matrix3d AlignAxes(const Eigen::Matrix3d& H) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  const Eigen::Vector3d sv = svd.singularValues();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if (sv(2) < 1e-6 * sv(0) && (U * V.transpose()).determinant() < 0) D(2, 2) = -1.0;
  return U * D * V.transpose();
}

// The final gauge (header): the rotation R onto the reference's frame (Kabsch on the
// common channels' axes) when it has at least 2 of them; else identity (channels').
Eigen::Matrix3d FinalGauge(const std::vector<std::string>& acc,
                           JointProblem* joint,
                           const Calibration* reference,
                           MultiposAccelerometerFit* fit,
                           Warnings* warnings) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  fit->by_reference = false;
  if (reference != nullptr) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    int common = 0;
    for (size_t i = 0; i < acc.size(); ++i)
      if (const AccelerometerCalibration* a = reference->FindAccelerometer(acc[i])) {
        H += a->axis * joint->n(i).transpose();
        ++common;
      }
    if (common >= 2) {
      R = AlignAxes(H);
      fit->by_reference = true;
      fit->gauge =
          "frame of the reference calibration: the rotation that best aligns "
          "the axes of the " +
          std::to_string(common) + " common channels";
    } else if (warnings) {
      warnings->push_back({"the reference calibration has " + std::to_string(common) +
                           " of these accelerometers (2 are needed to align the frame); "
                           "frame fixed by the channels instead"});
    }
  }
  if (!fit->by_reference)
    fit->gauge = "fixed by the channels: " + acc[0] + "'s axis is x, " + acc[1] +
                 "'s lies in the x-y plane (+y), the channel farthest from it has +z";
  return R;
}

// Covariance (header) of every channel's [S, n_x, n_y, n_z, O] (channel unit, ambient
// n, rotated by R) and Σ_u (3K×3K, rotated by R) from `problem` (channels' gauge) or,
// with a reference, the gauge-free problem. False when ceres::Covariance fails (then
// `cov` and `Su` stay zero).
bool JointCovariance(JointProblem* joint,
                     ceres::Problem* problem,
                     bool by_reference,
                     const Eigen::Matrix3d& R,
                     std::vector<Matrix5d>* cov,
                     Eigen::MatrixXd* Su) {
  JointProblem& p = *joint;
  const size_t N = p.channels(), K = p.holds();
  cov->assign(N, Matrix5d::Zero());
  *Su = Eigen::MatrixXd::Zero(3 * K, 3 * K);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.apply_loss_function = true;
  std::unique_ptr<ceres::Problem> free_problem;
  ceres::Problem* cov_problem = problem;
  if (by_reference) {
    free_problem = std::make_unique<ceres::Problem>();
    p.Build(free_problem.get(), true, true);
    cov_problem = free_problem.get();
    co.null_space_rank = 3;  // the common rotation (header)
  }
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (size_t i = 0; i < N; ++i) {
    const bool held = !by_reference && i == 0;
    std::vector<const double*> b = {p.s(i), p.off(i)};
    if (!held) b.push_back(p.n(i).data());
    for (size_t a = 0; a < b.size(); ++a)
      for (size_t c = a; c < b.size(); ++c) pairs.push_back({b[a], b[c]});
  }
  // The gravity directions' joint covariance too: the gyros inherit it.
  for (size_t k = 0; k < K; ++k)
    for (size_t l = k; l < K; ++l) pairs.push_back({p.u(k).data(), p.u(l).data()});
  if (!covariance.Compute(pairs, cov_problem)) return false;
  for (size_t i = 0; i < N; ++i) {
    const bool held = !by_reference && i == 0;
    double ss, so_, oo;
    covariance.GetCovarianceBlock(p.s(i), p.s(i), &ss);
    covariance.GetCovarianceBlock(p.s(i), p.off(i), &so_);
    covariance.GetCovarianceBlock(p.off(i), p.off(i), &oo);
    Matrix5d& C = (*cov)[i];  // [S, n_x, n_y, n_z, O]
    C(0, 0) = ss * p.unit(i) * p.unit(i);
    C(0, 4) = C(4, 0) = so_ * p.unit(i);
    C(4, 4) = oo;
    if (!held) {
      Eigen::Matrix3d nn;
      Eigen::Vector3d sn, no;
      covariance.GetCovarianceBlock(p.n(i).data(), p.n(i).data(), nn.data());
      covariance.GetCovarianceBlock(p.s(i), p.n(i).data(), sn.data());
      covariance.GetCovarianceBlock(p.n(i).data(), p.off(i), no.data());
      C.block<3, 3>(1, 1) = R * nn * R.transpose();
      C.block<1, 3>(0, 1) = (p.unit(i) * R * sn).transpose();
      C.block<3, 1>(1, 0) = p.unit(i) * R * sn;
      C.block<3, 1>(1, 4) = R * no;
      C.block<1, 3>(4, 1) = (R * no).transpose();
    }
  }
  // Σ_u in ambient coordinates, in the final frame (rotated by R as the axes).
  for (size_t k = 0; k < K; ++k)
    for (size_t l = k; l < K; ++l) {
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> b;
      covariance.GetCovarianceBlock(p.u(k).data(), p.u(l).data(), b.data());
      Su->block<3, 3>(3 * k, 3 * l) = R * b * R.transpose();
      Su->block<3, 3>(3 * l, 3 * k) = Su->block<3, 3>(3 * k, 3 * l).transpose();
    }
  return true;
}

// The calibrated channels (final frame) and, when covariance_ok, their std.
void Assemble(const std::vector<std::string>& acc,
              JointProblem* joint,
              MultiposAccelerometerFit* fit) {
  const std::vector<Matrix5d>& cov = fit->covariance;
  for (size_t i = 0; i < acc.size(); ++i) {
    AccelerometerCalibration a;
    a.channel = acc[i];
    a.sensitivity = *joint->s(i) * joint->unit(i);
    a.axis = joint->n(i).normalized();
    a.offset = *joint->off(i);
    if (fit->covariance_ok) {
      AccelerometerStd st;
      st.sensitivity = std::sqrt(cov[i](0, 0));
      st.axis_deg =
          std::sqrt(std::max(0.0, cov[i].block<3, 3>(1, 1).trace())) * kRadToDeg;
      st.offset = std::sqrt(cov[i](4, 4));
      a.std = st;
    }
    fit->accelerometers.push_back(a);
  }
}

// |a| − g₀ over the hold frames, a = A⁺(V − O) weighted by 1/σ_i²: the rms; `within`
// (may be null) its part about each hold's mean, `hold_mean` (may be null) the means.
double GravityNormRms(const Trial& trial,
                      const std::vector<std::string>& acc,
                      const std::vector<Hold>& holds,
                      const std::vector<double>& sigma,
                      double g0,
                      const Eigen::MatrixXd& Am,
                      const Eigen::VectorXd& Om,
                      std::vector<double>* hold_mean,
                      double* within) {
  const size_t N = acc.size();
  Eigen::VectorXd w(N);
  for (size_t i = 0; i < N; ++i) w(i) = 1.0 / (sigma[i] * sigma[i]);
  const Eigen::MatrixXd AtW = Am.transpose() * w.asDiagonal();
  const Eigen::Matrix3d P = (AtW * Am).inverse();
  double total = 0.0, wsum = 0.0;
  size_t count = 0;
  Eigen::VectorXd v(N);
  for (const Hold& hold : holds) {
    std::vector<double> e;
    for (size_t f = hold.start; f < hold.end; ++f) {
      for (size_t i = 0; i < N; ++i) v(i) = trial.Column(acc[i])[f];
      e.push_back((P * (AtW * (v - Om))).norm() - g0);
    }
    const double m = std::accumulate(e.begin(), e.end(), 0.0) / e.size();
    if (hold_mean) hold_mean->push_back(m);
    for (double x : e) total += x * x, wsum += (x - m) * (x - m);
    count += e.size();
  }
  if (within) *within = std::sqrt(wsum / count);
  return std::sqrt(total / count);
}

}  // namespace

ceres::Solver::Options MultiposSolverOptions() {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 200;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  return so;
}

StatusOr<MultiposAccelerometerFit> FitMultiposAccelerometers(
    const Trial& trial,
    const std::vector<std::string>& channels,
    const std::vector<Hold>& holds,
    const std::vector<double>& noise,
    double gravity_mm_s2,
    const MultiposOptions& options,
    const Calibration* reference,
    Warnings* warnings) {
  MultiposAccelerometerFit fit;
  Eigen::MatrixXd se;
  HoldMeans(trial, channels, holds, noise, &fit.hold_means, &se);
  StatusOr<LinearGuess> guess =
      LinearInitialGuess(trial.path, channels, fit.hold_means, noise, gravity_mm_s2,
                         options.min_spread_fraction);
  if (!guess.ok()) return guess.status();

  JointProblem joint(*guess, fit.hold_means, se, gravity_mm_s2, options.huber_sigmas);
  ceres::Problem problem;
  ceres::Solver::Summary summary;
  SHCT_RETURN_IF_ERROR(SolveJoint(trial.path, &joint, &problem, &summary));
  fit.iterations = summary.iterations.size();
  fit.final_cost = summary.final_cost;
  fit.inflation = joint.inflation();

  const Eigen::Matrix3d R = FinalGauge(channels, &joint, reference, &fit, warnings);
  fit.covariance_ok = JointCovariance(&joint, &problem, fit.by_reference, R,
                                      &fit.covariance, &fit.gravity_dirs_cov);
  if (!fit.covariance_ok && warnings)
    warnings->push_back({"ceres::Covariance failed; no std or covariance reported"});
  for (size_t i = 0; i < joint.channels(); ++i) joint.n(i) = R * joint.n(i);
  for (size_t k = 0; k < joint.holds(); ++k) {
    joint.u(k) = R * joint.u(k);
    fit.gravity_dirs.push_back(joint.u(k));
  }
  fit.initial_A = guess->A * R.transpose();
  fit.initial_O = guess->O;
  Assemble(channels, &joint, &fit);
  return fit;
}

void SummariseMultiposHolds(const Trial& trial,
                            const std::vector<std::string>& channels,
                            const std::vector<Hold>& holds,
                            const std::vector<double>& noise,
                            double gravity_mm_s2,
                            const MultiposAccelerometerFit& fit,
                            MultiposResult* result) {
  const size_t N = channels.size();
  Eigen::MatrixXd A(N, 3);
  Eigen::VectorXd O(N);
  for (size_t i = 0; i < N; ++i) {
    A.row(i) = fit.accelerometers[i].sensitivity * fit.accelerometers[i].axis.transpose();
    O(i) = fit.accelerometers[i].offset;
  }
  std::vector<double> hold_norm;
  result->norm_rms_mm_s2 = GravityNormRms(trial, channels, holds, noise, gravity_mm_s2, A,
                                          O, &hold_norm, &result->norm_within_mm_s2);
  result->norm_hold_mm_s2 =
      std::sqrt(std::max(0.0, result->norm_rms_mm_s2 * result->norm_rms_mm_s2 -
                                  result->norm_within_mm_s2 * result->norm_within_mm_s2));
  result->initial_norm_rms_mm_s2 =
      GravityNormRms(trial, channels, holds, noise, gravity_mm_s2, fit.initial_A,
                     fit.initial_O, nullptr, nullptr);
  for (size_t k = 0; k < holds.size(); ++k) {
    MultiposHoldResidual h;
    h.hold = holds[k];
    h.gravity_dir = fit.gravity_dirs[k];
    h.norm_error_mm_s2 = hold_norm[k];
    // V̄ − (M1) at the specific force g₀ u_k of the hold.
    for (size_t i = 0; i < N; ++i) {
      const AccelerometerCalibration& a = fit.accelerometers[i];
      h.residual.push_back(fit.hold_means(i, k) -
                           SingleAxisVoltage(a.sensitivity, a.axis, a.offset,
                                             gravity_mm_s2 * h.gravity_dir));
    }
    result->holds.push_back(h);
  }
}

}  // namespace shct
