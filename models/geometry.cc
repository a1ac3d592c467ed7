#include "models/geometry.h"

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <vector>

#include "core/units.h"

namespace shct {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Relative level (of the largest coordinate) under which a spread of points is rounding.
constexpr double kRoundingSpread = 1e-12;

// True when the centred points (columns) span at least a plane: σ₁ above rounding and
// σ₂ ≥ kMinRigidFitSingularValueRatio σ₁.
// The σ of the 3×n points are those of the 3×3 R of the QR of their transpose (n ≥ 3
// here; equal to ~1e-15 σ₁): the 3×3 SVD is the one FitRigidTransform needs anyway,
// where a JacobiSVD<Matrix3Xd> (dynamic, both QR preconditioners) took this file from
// 14 to 32 s of CPU to compile.
bool SpansPlane(const Eigen::Matrix3Xd& centred, double largest_coordinate) {
  const Eigen::HouseholderQR<Eigen::MatrixX3d> qr(centred.transpose());
  const Eigen::Matrix3d r = qr.matrixQR().topRows<3>().triangularView<Eigen::Upper>();
  const Eigen::Vector3d sigma = Eigen::JacobiSVD<Eigen::Matrix3d>(r).singularValues();
  if (!(sigma(0) > kRoundingSpread * std::max(1.0, largest_coordinate))) return false;
  return sigma(1) >= kMinRigidFitSingularValueRatio * sigma(0);
}

}  // namespace

Eigen::Matrix3d Skew(const Eigen::Vector3d& m) {
  Eigen::Matrix3d f;
  f << 0.0, -m.z(), m.y(),  //
      m.z(), 0.0, -m.x(),   //
      -m.y(), m.x(), 0.0;
  return f;
}

Eigen::Vector3d Axial(const Eigen::Matrix3d& W) {
  return 0.5 * Eigen::Vector3d(W(2, 1) - W(1, 2), W(0, 2) - W(2, 0), W(1, 0) - W(0, 1));
}

Eigen::Matrix3d RotationAboutAxis(const Eigen::Vector3d& unit_axis, double angle_rad) {
  const Eigen::Matrix3d f = Skew(unit_axis);
  return Eigen::Matrix3d::Identity() + std::sin(angle_rad) * f +
         (1.0 - std::cos(angle_rad)) * (f * f);
}

double AngleBetweenDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

Eigen::Vector3d RigidTransform::operator*(const Eigen::Vector3d& x) const {
  return R * x + t;
}

RigidTransform RigidTransform::operator*(const RigidTransform& other) const {
  RigidTransform out;
  out.R = R * other.R;
  out.t = R * other.t + t;
  return out;
}

RigidTransform RigidTransform::Inverse() const {
  RigidTransform out;
  out.R = R.transpose();
  out.t = -(out.R * t);
  return out;
}

Eigen::Matrix4d RigidTransform::Homogeneous() const {
  Eigen::Matrix4d h = Eigen::Matrix4d::Identity();
  h.topLeftCorner<3, 3>() = R;
  h.topRightCorner<3, 1>() = t;
  return h;
}

Eigen::Vector3d ChangeFrame(const RigidTransform& target_from_source,
                            const Eigen::Vector3d& x_source) {
  return target_from_source.R * x_source + target_from_source.t;
}

std::optional<RigidTransform> FitRigidTransform(const Eigen::Matrix3Xd& model,
                                                const Eigen::Matrix3Xd& observed,
                                                double* rms_mm) {
  if (model.cols() != observed.cols()) return std::nullopt;
  std::vector<Eigen::Index> visible;
  for (Eigen::Index i = 0; i < model.cols(); ++i) {
    if (!model.col(i).hasNaN() && !observed.col(i).hasNaN()) visible.push_back(i);
  }
  const Eigen::Index n = static_cast<Eigen::Index>(visible.size());
  if (n < 3) return std::nullopt;

  Eigen::Matrix3Xd m(3, n), o(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    m.col(k) = model.col(visible[k]);
    o.col(k) = observed.col(visible[k]);
  }
  if (!m.allFinite() || !o.allFinite()) return std::nullopt;  // ±inf is not a position
  const Eigen::Vector3d m_mean = m.rowwise().mean();
  const Eigen::Vector3d o_mean = o.rowwise().mean();
  const Eigen::Matrix3Xd mc = m.colwise() - m_mean;
  const Eigen::Matrix3Xd oc = o.colwise() - o_mean;
  if (!SpansPlane(mc, m.cwiseAbs().maxCoeff()) ||
      !SpansPlane(oc, o.cwiseAbs().maxCoeff())) {
    return std::nullopt;
  }

  // H = Σ mᵢ oᵢᵀ = U Σ Vᵀ; R = V diag(1, 1, d) Uᵀ with d = sign det(V Uᵀ).
  const Eigen::Matrix3d h = mc * oc.transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& u = svd.matrixU();
  const Eigen::Matrix3d& v = svd.matrixV();
  Eigen::Vector3d d(1.0, 1.0, (v * u.transpose()).determinant() < 0.0 ? -1.0 : 1.0);

  RigidTransform out;
  out.R = v * d.asDiagonal() * u.transpose();
  out.t = o_mean - out.R * m_mean;
  if (rms_mm != nullptr) {
    const Eigen::Matrix3Xd residual = ((out.R * m).colwise() + out.t) - o;
    *rms_mm = std::sqrt(residual.squaredNorm() / static_cast<double>(n));
  }
  return out;
}

Eigen::Vector3d ProjectPointOnLine(const Eigen::Vector3d& p,
                                   const Eigen::Vector3d& a,
                                   const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double ab2 = ab.squaredNorm();
  if (ab2 == 0.0) return a;
  return a + ((p - a).dot(ab) / ab2) * ab;
}

Eigen::Vector3d WandTip(const Eigen::Vector3d& wand_1,
                        const Eigen::Vector3d& wand_2,
                        double tip_mm) {
  const Eigen::Vector3d dir = wand_2 - wand_1;
  const double len = dir.norm();
  if (!(len > 0.0) || !std::isfinite(len)) return Eigen::Vector3d::Constant(kNaN);
  return wand_2 + (tip_mm / len) * dir;
}

std::optional<RigidTransform> FrameFromCross(const Eigen::Vector3d& o,
                                             const Eigen::Vector3d& x,
                                             const Eigen::Vector3d& y) {
  if (!o.allFinite() || !x.allFinite() || !y.allFinite()) return std::nullopt;
  const Eigen::Vector3d ox = x - o;
  const Eigen::Vector3d oy = y - o;
  const double ox_norm = ox.norm();
  const double oy_norm = oy.norm();
  if (!(ox_norm > 0.0) || !(oy_norm > 0.0)) return std::nullopt;
  const Eigen::Vector3d x_hat = ox / ox_norm;
  const Eigen::Vector3d z_raw = x_hat.cross(oy);
  const double z_norm = z_raw.norm();
  if (!(z_norm >= kMinCrossSine * oy_norm)) return std::nullopt;
  const Eigen::Vector3d z_hat = z_raw / z_norm;
  const Eigen::Vector3d y_hat = z_hat.cross(x_hat);

  RigidTransform world_from_helmet;
  world_from_helmet.R.col(0) = x_hat;
  world_from_helmet.R.col(1) = y_hat;
  world_from_helmet.R.col(2) = z_hat;
  world_from_helmet.t = o;
  return world_from_helmet;
}

}  // namespace shct
