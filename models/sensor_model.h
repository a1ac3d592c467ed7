#pragma once
// The sensor models of SPEC §3, written once. Every prediction of a channel's voltage
// in SHCT calls these functions: the Ceres cost functions (models/cost_functions.h),
// the linear calibrations' design rows (rig/mp_calibration, dp_calibration,
// gyro_calibration), the refinement and the report's residuals.
//
// SPEC §3 (its equations are not numbered there; labelled M1–M4 here), every vector
// in the helmet frame {H}:
//   (M1) accelerometer channel i:   Vᵢ = Sᵢ nᵢᵀ (aᵢ − g) + Oᵢ
//   (M2) specific force at element i:
//            aᵢ − g = (a₀ − g) + ω̇ × rᵢ + ω × (ω × rᵢ) = (a₀ − g) + W rᵢ
//   (M3) W = F(ω̇) + F(ω)²          (F the skew matrix of SPEC §2: F(m) r = m × r)
//   (M4) gyroscope channel j:       Vⱼ = Sⱼ nⱼᵀ ω + Oⱼ
// Units: V volts; Sᵢ V/(mm/s²), Sⱼ V/(rad/s) (> 0); n unit (dimensionless); O volts;
// rᵢ mm; (a₀ − g) the specific force of the helmet origin, mm/s²; ω, ω̇ the absolute
// angular velocity and acceleration of the helmet expressed in {H}, rad/s and rad/s²;
// W s⁻². W may come from (M3) (rig encoders) or, for a marker-fitted pose R = R₀ₕ,
// as Rᵀ R̈ (the same matrix for a rigid body; refine/refine.h).
//
// Linear design rows (SPEC §4). (M1) and (M4) are linear in (S n, O) at a known input,
// and (M1) is linear in (rᵢ, Oᵢ) at a known S n, so the linear calibrations regress the
// voltages on the exact partial derivatives of the same expressions:
//   (L1) V = [xᵀ 1] [S n; O]     x = aᵢ − g (MP, at known rᵢ), x = −g (SO and DP static:
//                                 the helmet at rest), x = ω (gyro)
//   (L2) V − S nᵀ (a₀ − g) = [S nᵀ W  1] [rᵢ; Oᵢ]     (DP positions, seed eq. 15)
// (the left-hand term of L2 is (M1) at rᵢ = 0, Oᵢ = 0).
//
// Header-only templates: T is double or a ceres::Jet (the autodiff cost functions of
// models/cost_functions.cc instantiate them; this header does not include Ceres).
// Vector arguments are any Eigen 3-vector expressions of scalar T (Map, cast, …); cast
// double inputs to T where T is a Jet: `frame.W.cast<T>()`.

#include <Eigen/Core>

namespace shct {

// The kinematic input of one accelerometer frame, in {H}: what (M2) needs besides rᵢ.
struct AccelerometerFrame {
  Eigen::Vector3d a0_minus_g = Eigen::Vector3d::Zero();  // (a₀ − g), mm/s²
  Eigen::Matrix3d W = Eigen::Matrix3d::Zero();           // F(ω̇) + F(ω)², s⁻²
};

// (M3) W = F(ω̇) + F(ω)², s⁻².
template <typename T>
Eigen::Matrix<T, 3, 3> AngularAccelerationMatrix(
    const Eigen::Matrix<T, 3, 1>& omega_rad_s,
    const Eigen::Matrix<T, 3, 1>& omegadot_rad_s2) {
  auto skew = [](const Eigen::Matrix<T, 3, 1>& m) {
    Eigen::Matrix<T, 3, 3> f;
    f << T(0), -m.z(), m.y(),  //
        m.z(), T(0), -m.x(),   //
        -m.y(), m.x(), T(0);
    return f;
  };
  const Eigen::Matrix<T, 3, 3> Fw = skew(omega_rad_s);
  return skew(omegadot_rad_s2) + Fw * Fw;
}
inline Eigen::Matrix3d AngularAccelerationMatrix(const Eigen::Vector3d& omega_rad_s,
                                                 const Eigen::Vector3d& omegadot_rad_s2) {
  return AngularAccelerationMatrix<double>(omega_rad_s, omegadot_rad_s2);
}

// (M2) aᵢ − g = (a₀ − g) + W rᵢ, mm/s².
template <typename DerivedA, typename DerivedW, typename DerivedR>
Eigen::Matrix<typename DerivedR::Scalar, 3, 1> SpecificForceAtSensor(
    const Eigen::MatrixBase<DerivedA>& a0_minus_g_mm_s2,
    const Eigen::MatrixBase<DerivedW>& W_s2,
    const Eigen::MatrixBase<DerivedR>& r_in_helmet_mm) {
  return a0_minus_g_mm_s2 + W_s2 * r_in_helmet_mm;
}

// The single-axis sensor of (M1) and (M4): V = S nᵀ x + O, x the input the sensor
// feels (specific force at the element, or ω), volts.
template <typename T, typename DerivedN, typename DerivedX>
T SingleAxisVoltage(const T& sensitivity,
                    const Eigen::MatrixBase<DerivedN>& axis,
                    const T& offset_v,
                    const Eigen::MatrixBase<DerivedX>& input) {
  return sensitivity * axis.dot(input) + offset_v;
}

// (M1) with (M2): Vᵢ = Sᵢ nᵢᵀ ((a₀ − g) + W rᵢ) + Oᵢ, volts.
template <typename T,
          typename DerivedN,
          typename DerivedR,
          typename DerivedA,
          typename DerivedW>
T PredictAccelerometerVoltage(const T& sensitivity,
                              const Eigen::MatrixBase<DerivedN>& axis,
                              const T& offset_v,
                              const Eigen::MatrixBase<DerivedR>& r_in_helmet_mm,
                              const Eigen::MatrixBase<DerivedA>& a0_minus_g_mm_s2,
                              const Eigen::MatrixBase<DerivedW>& W_s2) {
  return SingleAxisVoltage(sensitivity, axis, offset_v,
                           SpecificForceAtSensor(a0_minus_g_mm_s2, W_s2, r_in_helmet_mm));
}

// (M4) Vⱼ = Sⱼ nⱼᵀ ω + Oⱼ, volts.
template <typename T, typename DerivedN, typename DerivedW>
T PredictGyroscopeVoltage(const T& sensitivity,
                          const Eigen::MatrixBase<DerivedN>& axis,
                          const T& offset_v,
                          const Eigen::MatrixBase<DerivedW>& omega_rad_s) {
  return SingleAxisVoltage(sensitivity, axis, offset_v, omega_rad_s);
}

// (L1) ∂V/∂(S n, O) = [xᵀ 1]: x = aᵢ − g (mm/s²) or ω (rad/s).
inline Eigen::Matrix<double, 1, 4> AxisOffsetDesignRow(const Eigen::Vector3d& input) {
  Eigen::Matrix<double, 1, 4> row;
  row << input.transpose(), 1.0;
  return row;
}

// (L2) ∂V/∂(rᵢ, Oᵢ) = [Sᵢ nᵢᵀ W  1] (V/mm, 1) at a known Sᵢ nᵢ.
inline Eigen::Matrix<double, 1, 4> PositionOffsetDesignRow(double sensitivity,
                                                           const Eigen::Vector3d& axis,
                                                           const Eigen::Matrix3d& W_s2) {
  Eigen::Matrix<double, 1, 4> row;
  row << sensitivity * (axis.transpose() * W_s2), 1.0;
  return row;
}

// Plain (double) forms for one frame.
inline Eigen::Vector3d SpecificForceAt(const AccelerometerFrame& frame,
                                       const Eigen::Vector3d& r_in_helmet_mm) {
  return SpecificForceAtSensor(frame.a0_minus_g, frame.W, r_in_helmet_mm);
}
inline double AccelerometerModel(double sensitivity,
                                 const Eigen::Vector3d& axis,
                                 double offset_v,
                                 const Eigen::Vector3d& r_in_helmet_mm,
                                 const AccelerometerFrame& frame) {
  return PredictAccelerometerVoltage(sensitivity, axis, offset_v, r_in_helmet_mm,
                                     frame.a0_minus_g, frame.W);
}
inline double GyroscopeModel(double sensitivity,
                             const Eigen::Vector3d& axis,
                             double offset_v,
                             const Eigen::Vector3d& omega_rad_s) {
  return PredictGyroscopeVoltage(sensitivity, axis, offset_v, omega_rad_s);
}

}  // namespace shct
