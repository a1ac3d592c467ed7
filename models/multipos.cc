#include "models/multipos.h"

#include <ceres/autodiff_cost_function.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/manifold.h>
#include <ceres/rotation.h>
#include <glog/logging.h>

#include <Eigen/LU>
#include <cmath>

namespace shct {
namespace {

class MultiposAccelerometerResidual {
 public:
  MultiposAccelerometerResidual(double mean, double sigma, double g0, double unit)
      : mean_(mean), inv_sigma_(1.0 / sigma), g0_(g0), unit_(unit) {}
  template <typename T>
  bool operator()(const T* s, const T* n, const T* offset, const T* u, T* e) const {
    e[0] = (MultiposAccelerometerModel(s, n, offset, u, g0_, unit_) - T(mean_)) *
           T(inv_sigma_);
    return true;
  }

 private:
  double mean_, inv_sigma_, g0_, unit_;
};

// The integration of the header, for any scalar (double or Jet).
template <typename T>
Eigen::Matrix<T, 3, 1> Predict(const GyroMove& move, const T* a, double unit) {
  const int g = static_cast<int>(move.rates_minus_offset.cols());
  Eigen::Matrix<T, Eigen::Dynamic, 3> A(g, 3);
  for (int j = 0; j < g; ++j)
    for (int c = 0; c < 3; ++c) A(j, c) = T(unit) * a[3 * j + c];
  const Eigen::Matrix<T, 3, 3> AtA = A.transpose() * A;
  const Eigen::Matrix<T, 3, Eigen::Dynamic> B = AtA.inverse() * A.transpose();  // A⁺
  const Eigen::Index frames = move.rates_minus_offset.rows();
  auto rate = [&](Eigen::Index f) -> Eigen::Matrix<T, 3, 1> {
    return B * move.rates_minus_offset.row(f).transpose().template cast<T>();
  };
  T q[4] = {T(1), T(0), T(0), T(0)};
  Eigen::Matrix<T, 3, 1> w0 = rate(0);
  for (Eigen::Index f = 0; f + 1 < frames; ++f) {
    const Eigen::Matrix<T, 3, 1> w1 = rate(f + 1);
    const double dt = move.t[f + 1] - move.t[f];
    const Eigen::Matrix<T, 3, 1> step = (w0 + w1) * T(0.5 * dt);  // rotation vector
    T dq[4], next[4];
    ceres::AngleAxisToQuaternion(step.data(), dq);
    ceres::QuaternionProduct(q, dq, next);
    for (int c = 0; c < 4; ++c) q[c] = next[c];
    w0 = w1;
  }
  using std::sqrt;
  const T norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const T conj[4] = {q[0] / norm, -q[1] / norm, -q[2] / norm, -q[3] / norm};  // Rᵀ
  const T u[3] = {T(move.u_from.x()), T(move.u_from.y()), T(move.u_from.z())};
  Eigen::Matrix<T, 3, 1> out;
  ceres::UnitQuaternionRotatePoint(conj, u, out.data());
  return out;
}

class GyroMoveResidual {
 public:
  GyroMoveResidual(const GyroMove* move, double sigma, double unit)
      : move_(move), inv_sigma_(1.0 / sigma), unit_(unit) {}
  template <typename T>
  bool operator()(T const* const* params, T* e) const {
    const Eigen::Matrix<T, 3, 1> p = Predict(*move_, params[0], unit_);
    for (int c = 0; c < 3; ++c) e[c] = (p[c] - T(move_->u_to[c])) * T(inv_sigma_);
    return true;
  }

 private:
  const GyroMove* move_;
  double inv_sigma_, unit_;
};

// x ⊞ δ = Rot(z, δ) x for x in the x–y plane (header).
class XyPlaneAxisManifold : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 3; }
  int TangentSize() const override { return 1; }
  bool Plus(const double* x, const double* delta, double* out) const override {
    const double c = std::cos(delta[0]), s = std::sin(delta[0]);
    out[0] = c * x[0] - s * x[1];
    out[1] = s * x[0] + c * x[1];
    out[2] = 0.0;
    return true;
  }
  bool PlusJacobian(const double* x, double* j) const override {
    j[0] = -x[1];
    j[1] = x[0];
    j[2] = 0.0;
    return true;
  }
  bool Minus(const double* y, const double* x, double* delta) const override {
    delta[0] = std::atan2(x[0] * y[1] - x[1] * y[0], x[0] * y[0] + x[1] * y[1]);
    return true;
  }
  bool MinusJacobian(const double* x, double* j) const override {
    const double r2 = x[0] * x[0] + x[1] * x[1];
    j[0] = -x[1] / r2;
    j[1] = x[0] / r2;
    j[2] = 0.0;
    return true;
  }
};

}  // namespace

ceres::CostFunction* NewMultiposAccelerometerCost(double mean,
                                                  double sigma,
                                                  double gravity_mm_s2,
                                                  double unit) {
  CHECK_GT(sigma, 0.0);
  CHECK_GT(unit, 0.0);
  return new ceres::AutoDiffCostFunction<MultiposAccelerometerResidual, 1, 1, 3, 1, 3>(
      new MultiposAccelerometerResidual(mean, sigma, gravity_mm_s2, unit));
}

Eigen::Vector3d PredictGravityAfterMove(const GyroMove& move, const Eigen::MatrixXd& A) {
  CHECK_EQ(A.cols(), 3);
  CHECK_EQ(A.rows(), move.rates_minus_offset.cols());
  std::vector<double> a(3 * A.rows());
  for (Eigen::Index j = 0; j < A.rows(); ++j)
    for (int c = 0; c < 3; ++c) a[3 * j + c] = A(j, c);
  return Predict<double>(move, a.data(), 1.0);
}

ceres::CostFunction* NewGyroMoveCost(const GyroMove* move,
                                     int gyros,
                                     double sigma_rad,
                                     double unit) {
  CHECK_GT(sigma_rad, 0.0);
  CHECK_GT(unit, 0.0);
  CHECK_EQ(move->rates_minus_offset.cols(), gyros);
  CHECK_GE(move->rates_minus_offset.rows(), 2);
  // Stride = the whole block: one pass of the integration per evaluation.
  auto* cost = new ceres::DynamicAutoDiffCostFunction<GyroMoveResidual, 12>(
      new GyroMoveResidual(move, sigma_rad, unit));
  cost->AddParameterBlock(3 * gyros);
  cost->SetNumResiduals(3);
  return cost;
}

ceres::Manifold* NewXyPlaneAxisManifold() { return new XyPlaneAxisManifold; }

}  // namespace shct
