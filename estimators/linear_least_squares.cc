#include "estimators/linear_least_squares.h"

#include <Eigen/SVD>
#include <cmath>
#include <cstdio>

namespace shct {

StatusOr<LinearLeastSquares> LinearLeastSquares::Factor(
    const Eigen::MatrixXd& A,
    const std::vector<std::string>& column_names,
    const LinearLeastSquaresOptions& options) {
  const Eigen::Index m = A.rows(), n = A.cols();
  if (static_cast<Eigen::Index>(column_names.size()) != n)
    return Status::Error("internal: column names do not match the design");
  if (m < n) {
    return Status::Error("too few equations: " + std::to_string(m) + " rows for " +
                         std::to_string(n) + " parameters");
  }
  if (!A.allFinite()) return Status::Error("the design holds non-finite values");
  LinearLeastSquares ls;
  ls.options_ = options;
  ls.names_ = column_names;
  ls.scale_ = A.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < n; ++j) {
    if (!(ls.scale_[j] > 0.0))
      return Status::Error("rank-deficient design: parameter " + column_names[j] +
                           " is not excited at all");
  }
  ls.qr_.compute(A * ls.scale_.cwiseInverse().asDiagonal());
  const Eigen::MatrixXd R = ls.qr_.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  ls.u_ = svd.matrixU();
  ls.v_ = svd.matrixV();
  ls.singular_values_ = svd.singularValues();
  const double smax = ls.singular_values_[0];
  int rank = 0;
  for (Eigen::Index j = 0; j < n; ++j)
    rank += ls.singular_values_[j] > options.min_reciprocal_condition * smax ? 1 : 0;
  if (rank < n) {
    return Status::Error("rank-deficient design (rank " + std::to_string(rank) + " of " +
                         std::to_string(n) + "): the data does not excite " +
                         ls.WeakestDirection());
  }
  return ls;
}

LinearFit LinearLeastSquares::Solve(const Eigen::VectorXd& b) const {
  const Eigen::Index m = qr_.rows(), n = cols();
  LinearFit fit;
  const Eigen::VectorXd qtb = (qr_.householderQ().transpose() * b).head(n);
  const Eigen::VectorXd xs =
      v_ * (singular_values_.cwiseInverse().asDiagonal() * (u_.transpose() * qtb));
  fit.x = scale_.cwiseInverse().asDiagonal() * xs;
  // Residuals from the scaled system (same as b − A x, without keeping A).
  const Eigen::MatrixXd R = qr_.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  Eigen::VectorXd Rxs = Eigen::VectorXd::Zero(m);
  Rxs.head(n) = R * xs;
  fit.residuals = b - qr_.householderQ() * Rxs;
  const double rss = fit.residuals.squaredNorm();
  fit.residual_rms = std::sqrt(rss / static_cast<double>(m));
  const double dof = static_cast<double>(m - n);
  fit.sigma = dof > 0 ? std::sqrt(rss / dof) : 0.0;
  const Eigen::MatrixXd vs = v_ * singular_values_.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd cov_scaled = vs * vs.transpose();
  const double s = options_.stated_sigma > 0.0 ? options_.stated_sigma : fit.sigma;
  fit.covariance = s * s *
                   (scale_.cwiseInverse().asDiagonal() * cov_scaled *
                    scale_.cwiseInverse().asDiagonal());
  fit.std = fit.covariance.diagonal().cwiseSqrt();
  return fit;
}

Eigen::MatrixXd LinearLeastSquares::SolveColumns(const Eigen::MatrixXd& B) const {
  const Eigen::Index n = cols();
  const Eigen::MatrixXd qtb = (qr_.householderQ().transpose() * B).topRows(n);
  return scale_.cwiseInverse().asDiagonal() * v_ *
         (singular_values_.cwiseInverse().asDiagonal() * (u_.transpose() * qtb));
}

Eigen::MatrixXd InputJacobian(const LinearLeastSquares& ls, const Eigen::MatrixXd& E) {
  return -ls.SolveColumns(E);
}

Eigen::MatrixXd PropagatedCovariance(const Eigen::MatrixXd& J,
                                     const Eigen::MatrixXd& input_covariance) {
  const Eigen::MatrixXd c = J * input_covariance * J.transpose();
  return 0.5 * (c + c.transpose());  // symmetric to rounding
}

Eigen::MatrixXd LinearLeastSquares::PseudoInverse() const {
  const Eigen::Index m = qr_.rows(), n = cols();
  // A⁺ = D⁻¹ V Σ⁻¹ Uᵀ [I_n 0] Qᵀ.
  Eigen::MatrixXd thin_q = qr_.householderQ() * Eigen::MatrixXd::Identity(m, n);
  return scale_.cwiseInverse().asDiagonal() * v_ *
         singular_values_.cwiseInverse().asDiagonal() * u_.transpose() *
         thin_q.transpose();
}

double LinearLeastSquares::condition_number() const {
  const double smin = singular_values_[singular_values_.size() - 1];
  return smin > 0 ? singular_values_[0] / smin : INFINITY;
}

std::string LinearLeastSquares::WeakestDirection() const {
  return Direction(v_.col(v_.cols() - 1), names_);
}

std::string LinearLeastSquares::Direction(const Eigen::VectorXd& v,
                                          const std::vector<std::string>& names) {
  std::string s;
  Eigen::Index imax = 0;
  const double vmax = v.cwiseAbs().maxCoeff(&imax);
  const double sign = v[imax] < 0 ? -1.0 : 1.0;  // largest weight reads positive
  for (Eigen::Index j = 0; j < v.size(); ++j) {
    const double w = sign * v[j];
    if (std::abs(w) < 0.1 * vmax) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s%.2f·%s",
                  s.empty() ? (w < 0 ? "−" : "") : (w < 0 ? " − " : " + "), std::abs(w),
                  names[j].c_str());
    s += buf;
  }
  return s;
}

}  // namespace shct
