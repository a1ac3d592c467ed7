#include "refine/refine_costs.h"

#include <cmath>

#include "models/sensor_model.h"

namespace shct {
namespace {

// ρ(s) and ρ'(s) of the loss (Ceres' HuberLoss, CauchyLoss; header).
void Rho(const RefineRobust& robust, double s, double* rho, double* rho1) {
  const double a = robust.scale, a2 = a * a;
  switch (robust.loss) {
    case RobustLoss::kHuber:
      if (s > a2) {
        const double r = std::sqrt(s);
        *rho = 2.0 * a * r - a2;
        *rho1 = a / r;
      } else {
        *rho = s;
        *rho1 = 1.0;
      }
      return;
    case RobustLoss::kCauchy:
      *rho = a2 * std::log1p(s / a2);
      *rho1 = 1.0 / (1.0 + s / a2);
      return;
    case RobustLoss::kNone:
      break;
  }
  *rho = s;
  *rho1 = 1.0;
}

// The residual the mode asks for and the factor by which it scales ∂e.
double Robustify(const RefineRobust& robust, double e, double* factor) {
  *factor = 1.0;
  if (robust.mode == RefineRobust::Mode::kRaw || robust.loss == RobustLoss::kNone)
    return e;
  double rho = 0.0, rho1 = 1.0;
  Rho(robust, e * e, &rho, &rho1);
  if (robust.mode == RefineRobust::Mode::kCorrected) {
    *factor = std::sqrt(rho1);
    return *factor * e;
  }
  // kSolve: r̂ = sign(e) sqrt(ρ), ∂r̂/∂e = ρ' e / r̂ (→ 1 as e → 0, where ρ = e²).
  const double r = std::copysign(std::sqrt(rho), e);
  if (r != 0.0) *factor = rho1 * e / r;
  return r;
}

class ChunkCost : public ceres::CostFunction {
 public:
  ChunkCost(const RefineTrial* t,
            size_t channel,
            size_t first,
            int count,
            double unit,
            bool gyro,
            bool rig,
            const RefineRobust* robust)
      : t_(t),
        channel_(channel),
        first_(first),
        unit_(unit),
        gyro_(gyro),
        rig_(rig),
        robust_(robust) {
    set_num_residuals(count);
    std::vector<int32_t>* sizes = mutable_parameter_block_sizes();
    *sizes = gyro ? std::vector<int32_t>{1, 3, 1} : std::vector<int32_t>{1, 3, 1, 3};
    if (rig) sizes->push_back(kMaxRigParameters);
  }

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override {
    const double s = parameters[0][0];
    const Eigen::Map<const Eigen::Vector3d> n(parameters[1]);
    const double offset = parameters[2][0];
    const int dp_index = gyro_ ? 3 : 4;
    using DeltaP = Eigen::Matrix<double, kMaxRigParameters, 1>;
    const DeltaP dp =
        rig_ ? DeltaP(Eigen::Map<const DeltaP>(parameters[dp_index])) : DeltaP::Zero();
    const Eigen::Vector3d r =
        gyro_ ? Eigen::Vector3d::Zero()
              : Eigen::Vector3d(Eigen::Map<const Eigen::Vector3d>(parameters[3]));
    const double sigma = gyro_ ? t_->gyro_sigma_v[channel_] : t_->acc_sigma_v[channel_];
    const double inv_sigma = 1.0 / sigma;
    const std::vector<double>& volts = gyro_ ? t_->gyro_v[channel_] : t_->acc_v[channel_];
    const double us = unit_ * s * inv_sigma;
    const int m = num_residuals();
    Eigen::Matrix<double, 9, 1> nr;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) nr[3 * a + b] = n[a] * r[b];
    for (int k = 0; k < m; ++k) {
      const size_t f = first_ + static_cast<size_t>(k);
      // The input of the model (f for an accelerometer, ω' for a gyro) and, for the
      // Jacobians, W' (accelerometers).
      Eigen::Vector3d x;
      Eigen::Matrix3d W;
      if (gyro_) {
        x = t_->omega_rad_s[f];
        if (rig_) x += t_->omega_jacobians[f] * dp;
      } else {
        const AccelerometerFrame& fr = t_->frames[f];
        W = fr.W;
        x = fr.a0_minus_g;
        if (rig_) {
          const AccelerometerFrameJacobian& J = t_->frame_jacobians[f];
          const Eigen::Matrix<double, 9, 1> dw = J.W * dp;
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) W(a, b) += dw[3 * a + b];  // row-major vec
          x += J.a0_minus_g * dp;
        }
        x = SpecificForceAtSensor(x, W, r);  // (M2) at the perturbed (a₀ − g), W
      }
      // (M1) or (M4): the prediction of models/sensor_model.h, whitened.
      const double e =
          (SingleAxisVoltage(unit_ * s, n, offset, x) - volts[f]) * inv_sigma;
      double g = 1.0;
      residuals[k] = Robustify(*robust_, e, &g);
      if (jacobians == nullptr) continue;
      if (jacobians[0]) jacobians[0][k] = g * unit_ * n.dot(x) * inv_sigma;
      if (jacobians[1]) Eigen::Map<Eigen::Vector3d>(jacobians[1] + 3 * k) = g * us * x;
      if (jacobians[2]) jacobians[2][k] = g * inv_sigma;
      if (!gyro_ && jacobians[3])
        Eigen::Map<Eigen::Vector3d>(jacobians[3] + 3 * k) = g * us * (W.transpose() * n);
      if (rig_ && jacobians[dp_index]) {
        Eigen::Map<DeltaP> jd(jacobians[dp_index] + kMaxRigParameters * k);
        if (gyro_)
          jd = g * us * (t_->omega_jacobians[f].transpose() * n);
        else
          jd = g * us *
               (t_->frame_jacobians[f].a0_minus_g.transpose() * n +
                t_->frame_jacobians[f].W.transpose() * nr);
      }
    }
    return true;
  }

 private:
  const RefineTrial* t_;
  size_t channel_, first_;
  double unit_;
  bool gyro_, rig_;
  const RefineRobust* robust_;
};

}  // namespace

ceres::CostFunction* NewAccelerometerChunkCost(const RefineTrial* t,
                                               size_t channel,
                                               size_t first,
                                               int count,
                                               double unit,
                                               bool rig,
                                               const RefineRobust* robust) {
  return new ChunkCost(t, channel, first, count, unit, /*gyro=*/false, rig, robust);
}

ceres::CostFunction* NewGyroscopeChunkCost(const RefineTrial* t,
                                           size_t channel,
                                           size_t first,
                                           int count,
                                           double unit,
                                           bool rig,
                                           const RefineRobust* robust) {
  return new ChunkCost(t, channel, first, count, unit, /*gyro=*/true, rig, robust);
}

}  // namespace shct
