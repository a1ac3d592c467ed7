#pragma once
// Linear least squares for the standard calibration (SPEC §4): min_x |A x − b|², solved
// without normal equations and with the diagnostics a calibration needs.
//
// Method. The columns of A are scaled to unit 2-norm (A_s = A D⁻¹), A_s is factorised
// by Householder QR (A_s = Q R), and R (n×n) by SVD (R = U Σ Vᵀ). Σ are the singular
// values of A_s: the rank is the number above min_reciprocal_condition·σ_max, and the
// condition number κ = σ_max/σ_min is that of the scaled design (column scaling makes
// it independent of the parameters' units). Then
//     x = D⁻¹ V Σ⁻¹ Uᵀ Qᵀ b,
//     Cov(x) = σ̂² D⁻¹ V Σ⁻² Vᵀ D⁻¹,   σ̂² = |A x − b|² / (m − n),
// the regression's predicted covariance for independent, equal-variance errors in b
// (σ̂ replaced by LinearLeastSquaresOptions::stated_sigma when that is set).
// A rank-deficient design is refused (Factor returns an error naming the combination of
// parameters that the data does not excite), so callers never get a minimum-norm
// "solution" a pinv would silently return.
//
// Example usage:
//   StatusOr<LinearLeastSquares> ls = LinearLeastSquares::Factor(A, {"Sn_x", "Sn_y",
//   "Sn_z", "O"}); if (!ls.ok()) return Status::Error("so_motion.csv: " +
//   ls.status().message()); LinearFit fit = ls->Solve(v);   // one factorisation, many
//   right-hand sides

#include <Eigen/Core>
#include <Eigen/QR>
#include <string>
#include <vector>

#include "core/status.h"

namespace shct {

struct LinearLeastSquaresOptions {
  // Singular values of the scaled design below this fraction of the largest count as
  // zero (rank deficiency). 1e-9 is far above double round-off (~1e-16·√m) and far
  // below any design a real trial produces.
  double min_reciprocal_condition = 1e-9;
  // Above this condition number of the scaled design the fit is marked ill-conditioned
  // (LinearLeastSquares::ill_conditioned()); callers warn and name the weak direction.
  double warn_condition_number = 1e4;
  // > 0: the noise σ of b is stated, not estimated: Cov(x) = stated_sigma² (AᵀA)⁻¹
  // instead of σ̂² (AᵀA)⁻¹ (LinearFit::sigma stays σ̂). `shct plan` predicts the linear
  // commands' σ on noise-free data this way (plan/plan_prediction.h); 0 (default): σ̂.
  double stated_sigma = 0.0;
};

struct LinearFit {
  Eigen::VectorXd x;           // solution, in the columns' units
  Eigen::VectorXd std;         // 1-σ predicted standard deviation of each x
  Eigen::MatrixXd covariance;  // σ̂² (AᵀA)⁻¹ (or stated_sigma² (AᵀA)⁻¹)
  double residual_rms = 0.0;   // sqrt(|A x − b|² / m)
  double sigma = 0.0;  // σ̂ = sqrt(|A x − b|² / (m − n)), the noise estimate
  Eigen::VectorXd residuals;  // b − A x
};

class LinearLeastSquares {
 public:
  // `column_names` (one per column of A) are used in the diagnostics. Fails if A has
  // fewer rows than columns, non-finite entries, a zero column, or rank < n.
  static StatusOr<LinearLeastSquares> Factor(
      const Eigen::MatrixXd& A,
      const std::vector<std::string>& column_names,
      const LinearLeastSquaresOptions& options = LinearLeastSquaresOptions());

  LinearFit Solve(const Eigen::VectorXd& b) const;
  // A⁺ B (n × k) for the k columns of B (m × k) at once: the solutions alone, without
  // residuals or covariance (InputJacobian below).
  Eigen::MatrixXd SolveColumns(const Eigen::MatrixXd& B) const;
  // x = P b for every b: P = A⁺ (n×m), for designs applied to many frames (SPEC §4
  // kinematics, M⁺).
  Eigen::MatrixXd PseudoInverse() const;

  int rows() const { return static_cast<int>(qr_.rows()); }
  int cols() const { return static_cast<int>(scale_.size()); }
  double condition_number() const;  // κ of the column-scaled design
  bool ill_conditioned() const {
    return condition_number() > options_.warn_condition_number;
  }
  const Eigen::VectorXd& singular_values() const { return singular_values_; }
  // The least-excited combination of parameters, e.g. "0.71·Sn_x − 0.70·O" (terms
  // with |weight| ≥ 0.1 of the right singular vector of σ_min, in scaled units).
  std::string WeakestDirection() const;

 private:
  LinearLeastSquares() = default;
  static std::string Direction(const Eigen::VectorXd& v,
                               const std::vector<std::string>& names);

  LinearLeastSquaresOptions options_;
  std::vector<std::string> names_;
  Eigen::VectorXd scale_;  // D: column norms
  Eigen::HouseholderQR<Eigen::MatrixXd> qr_;
  Eigen::MatrixXd u_, v_;  // SVD of R
  Eigen::VectorXd singular_values_;
};

// First-order propagation of an input error common to every row of a regression (an
// "error in the variables": the positions an MP design was built with, the static S n
// that DP subtracts from its data), issue 18. With residuals e(x, u) = A(u) x − b(u)
// and E = ∂e/∂u (m × k) at the solution x̂, the normal equations AᵀA x = Aᵀb give
//     dx̂ = −A⁺ E du            (the term (∂A/∂u)ᵀ e, residuals times a design change,
//                                has zero mean and is dropped: first order),
// so an input of covariance C_u adds J C_u Jᵀ to the fit's covariance, J = −A⁺ E.
// InputJacobian returns J (n × k); PropagatedCovariance returns J C_u Jᵀ (n × n).
Eigen::MatrixXd InputJacobian(const LinearLeastSquares& ls, const Eigen::MatrixXd& E);
Eigen::MatrixXd PropagatedCovariance(const Eigen::MatrixXd& J,
                                     const Eigen::MatrixXd& input_covariance);

}  // namespace shct
