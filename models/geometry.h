#pragma once
// Rigid-body geometry (SPEC §2, §4 "SO positions").
//
// Conventions (SPEC §2): mm, rad; right-handed frames; transforms are named
// target_from_source and act on position vectors as x_target = R x_source + t. The
// pose of the helmet is world_from_helmet: x₀ = R₀ₕ xₕ + o₀ₕ (the seed's ¹R₀ is R₀ₕᵀ).
//
//   Skew (SPEC §2; the seed's eq. 10 has a sign typo in row 2, this is the correct one):
//       F(m) = [  0   −m_z   m_y ]
//              [ m_z    0   −m_x ]        F(m) r = m × r
//              [−m_y   m_x    0  ]
//   Axial (SPEC §2): axial(W) = ½ (W₃₂ − W₂₃, W₁₃ − W₃₁, W₂₁ − W₁₂), so that
//       axial(F(m)) = m and axial(S) = 0 for symmetric S.
//   Rotation about a unit axis u by θ, right-handed (Rodrigues):
//       Rot(u, θ) = I + sin θ F(u) + (1 − cos θ) F(u)².
//   Rigid fit (SPEC §4 "optimal least-squares rigid fit, SVD"; Kabsch/Umeyama without
//   scale): with centred model points mᵢ and observed points oᵢ, H = Σ mᵢ oᵢᵀ = U Σ Vᵀ,
//       R = V diag(1, 1, sign det(V Uᵀ)) Uᵀ,   t = ō − R m̄,
//   which minimises Σ |R mᵢ + t − oᵢ|² over proper rotations (det R = +1; the diag(…)
//   factor rejects the reflection that plain V Uᵀ may give for noisy or planar data).
//   Wand tip (SPEC §4 "SO positions"): tip = W₂ + d (W₂ − W₁)/|W₂ − W₁|.
//   Reference cross (SPEC §4 "SO positions"): x̂ = (X−O)/|X−O|,
//       ẑ = x̂ × (Y−O)/|x̂ × (Y−O)|, ŷ = ẑ × x̂;  world_from_helmet = ([x̂ ŷ ẑ], O).

#include <Eigen/Core>
#include <optional>

namespace shct {

// F(m): the skew-symmetric matrix with F(m) r = m × r (SPEC §2).
Eigen::Matrix3d Skew(const Eigen::Vector3d& m);

// axial(W) = ½ (W₃₂ − W₂₃, W₁₃ − W₃₁, W₂₁ − W₁₂) (SPEC §2); the inverse of Skew on the
// skew-symmetric part of W.
Eigen::Vector3d Axial(const Eigen::Matrix3d& W);

// Right-handed rotation by angle_rad about unit_axis (Rodrigues). unit_axis must have
// unit norm (it is not renormalised).
Eigen::Matrix3d RotationAboutAxis(const Eigen::Vector3d& unit_axis, double angle_rad);

// The angle between two vectors, degrees in [0, 180]: atan2(|a × b|, a · b), accurate
// for small angles (where acos of the dot product loses half the digits).
double AngleBetweenDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// A rigid transform target_from_source: x_target = R x_source + t (t in mm).
// R is assumed to be a proper rotation (orthonormal, det +1); nothing here re-projects
// it.
struct RigidTransform {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  // x_target = R x_source + t.
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const;
  // Composition: (a_from_b * b_from_c) = a_from_c, i.e. (R₁R₂, R₁t₂ + t₁).
  RigidTransform operator*(const RigidTransform& other) const;
  // source_from_target: (Rᵀ, −Rᵀ t), the inverse of the homogeneous transform.
  RigidTransform Inverse() const;
  // [R t; 0 0 0 1].
  Eigen::Matrix4d Homogeneous() const;
};

// The change of frame of a position vector (mm): x_target = target_from_source · x_source
// = R x_source + t. For a free vector (velocity, acceleration, axis) use R alone.
Eigen::Vector3d ChangeFrame(const RigidTransform& target_from_source,
                            const Eigen::Vector3d& x_source);

// Smallest ratio σ₂/σ₁ of the singular values of the centred visible points accepted by
// FitRigidTransform. Below it the points lie on a line to within 1 ppm of their extent,
// and the rotation about that line would be set by rounding and noise alone.
constexpr double kMinRigidFitSingularValueRatio = 1e-6;

// Optimal least-squares rigid fit (formula above): the T = observed_from_model minimising
// Σ |T·model_i − observed_i|² over the markers i visible in both `model` and `observed`
// (a column with any NaN component, in either matrix, is a gap and is skipped).
// Returns std::nullopt when the matrices have different column counts, fewer than 3
// markers are visible, or the visible markers are coincident or collinear: σ₁ of the
// centred points (model or observed) is at rounding level (≤ 1e-12 · max(1 mm, largest
// |coordinate|)), or σ₂ < kMinRigidFitSingularValueRatio·σ₁.
// rms_mm (if non-null) receives sqrt(Σ|T·model_i − observed_i|² / n_visible).
std::optional<RigidTransform> FitRigidTransform(const Eigen::Matrix3Xd& model,
                                                const Eigen::Matrix3Xd& observed,
                                                double* rms_mm = nullptr);

// Foot of the perpendicular from p to the line through a and b:
// a + ((p−a)·(b−a) / |b−a|²)(b−a). Returns a when a == b.
Eigen::Vector3d ProjectPointOnLine(const Eigen::Vector3d& p,
                                   const Eigen::Vector3d& a,
                                   const Eigen::Vector3d& b);

// Wand tip (SPEC §4): tip = W₂ + tip_mm (W₂ − W₁)/|W₂ − W₁|, wand_1 the far marker,
// wand_2 the marker near the tip, tip_mm the distance from wand_2 to the tip. The result
// is NaN (a gap) when a marker is a gap or the two markers coincide.
Eigen::Vector3d WandTip(const Eigen::Vector3d& wand_1,
                        const Eigen::Vector3d& wand_2,
                        double tip_mm);

// Smallest |x̂ × (Y−O)| / |Y−O| (sine of the angle at O between the cross arms) accepted
// by FrameFromCross.
constexpr double kMinCrossSine = 1e-6;

// Helmet frame from the reference cross (SPEC §4): world_from_helmet with R = [x̂ ŷ ẑ]
// (columns) and t = O, from the markers CROSS_O (o), CROSS_X (x, on +x) and CROSS_Y (y,
// in the xy plane on the +y side), all in {0}. std::nullopt if a marker is a gap (NaN),
// X or Y coincides with O, or the three are collinear (sine of the angle between X−O
// and Y−O below kMinCrossSine).
std::optional<RigidTransform> FrameFromCross(const Eigen::Vector3d& o,
                                             const Eigen::Vector3d& x,
                                             const Eigen::Vector3d& y);

}  // namespace shct
