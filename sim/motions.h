#pragma once
// True motions as functions of continuous time: joint angles θ(t) (rad) and helmet
// poses world_from_helmet(t) = (R₀ₕ(t), o₀ₕ(t)) (SPEC §2: x₀ = R₀ₕ xₕ + o₀ₕ, mm).
//
// Everything here is analytic in t (no sampling, no integration), so the simulator can
// evaluate the pose at t ± k·h and differentiate it numerically (sim/differentiation.h)
// — the simulator never uses the closed-form rig kinematics of models/ (it is the
// independent witness of that code). Rig poses are composed here, joint by joint, with
// Eigen::AngleAxisd, straight from the definition of SPEC §4.2: joint k maps
// x ↦ p_k + Rot(u_k, θ_k)(x − p_k) in the frame of the previous link, and the helmet
// sits in the last link at (R_mount, o_mount).

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "core/rig.h"
#include "models/geometry.h"
#include "sim/options.h"

namespace shct::sim {

using AngleFunction = std::function<double(double t_s)>;         // θ(t), rad
using PoseFunction = std::function<RigidTransform(double t_s)>;  // world_from_helmet

// C³ septic smoothstep: 0 for s ≤ 0, 1 for s ≥ 1, 35s⁴ − 84s⁵ + 70s⁶ − 20s⁷ between;
// its first three derivatives vanish at both ends.
double SmoothStep(double s);

// θ(t) = rad(offset + fade(t)·Σ A sin(2π f t + φ)), fade = SmoothStep(t/fade_s) ·
// SmoothStep((duration − t)/fade_s) (1 when fade_s = 0).
AngleFunction MultiSineAngle(const MultiSine& spec, double duration_s);
// θ(t) = θ₀ + Ω t.
AngleFunction ConstantRateAngle(double theta0_rad, double rate_rad_s);
// Holds angles[0] for hold_s, moves to angles[1] in move_s (SmoothStep), holds, ...;
// total duration n·hold_s + (n − 1)·move_s. Held intervals are exactly still.
AngleFunction HoldAndMoveAngle(const std::vector<double>& angles_rad,
                               double hold_s,
                               double move_s);
// Duration of HoldAndMoveAngle.
double HoldAndMoveDuration(size_t attitudes, double hold_s, double move_s);
// Hold interval k of HoldAndMoveAngle: [k (hold + move), k (hold + move) + hold], s.
std::pair<double, double> HoldInterval(size_t k, double hold_s, double move_s);

// The exact nonlinear simple pendulum of length L released from rest at θ = A at t = 0:
// sin(θ/2) = k·sn(ω₀ t + K(k), k), k = sin(A/2), ω₀ = sqrt(g₀/L) (Jacobi elliptic sn
// by the arithmetic–geometric mean, Abramowitz & Stegun 16.4; K the complete elliptic
// integral of the first kind). It solves θ̈ = −(g₀/L) sin θ exactly: the specific force
// at the bob (the {H} origin) has no tangential component. Its frequency is
// sqrt(g₀/L)/2π in the small-amplitude limit (π/(2K) times that in general).
AngleFunction FreeSwingAngle(double amplitude_rad,
                             double length_mm,
                             double gravity_mm_s2);

// Jacobi elliptic sn(u | m = k²) (A&S 16.4, AGM to machine precision).
double JacobiSn(double u, double k);

// world_from_helmet of `rig` at joint angles θ (rad, one per joint; NOT encoder
// readings — the encoders read deg(θ) + zero_deg).
RigidTransform RigPose(const RigDescription& rig, const std::vector<double>& theta_rad);

// A rig driven by one angle function per joint.
PoseFunction RigMotion(const RigDescription& rig, std::vector<AngleFunction> angles);

// Still pose.
PoseFunction StillPose(const RigidTransform& world_from_helmet);

// so_motion: quasi-static tumbling that sweeps the direction of gravity in {H} over the
// whole sphere: R₀ₕ(t) = R_base · Ry(β(t)) · Rz(ψ(t)) with β(t) = (π/2)(1 − cos(2π t/T))
// (polar angle 0 → π → 0 once over the trial), ψ(t) = ψ̇ t (spin about {H} z), so
// g in {H} = Rz(−ψ) Ry(−β) (0, 0, −g₀) spirals from pole to pole and back; the origin
// sways by sway_mm at 0.37 Hz and 0.23 Hz (a hand, not a machine). Rates are small
// (inertial accelerations of tens of mm/s² at the default 30 s, ≪ g₀).
PoseFunction SoMotionPose(const RigidTransform& base,
                          double duration_s,
                          double yaw_rate_rad_s,
                          double sway_mm);

// The wand of an so_wand trial pivoting about its tip at a point of the helmet
// (tip_in_helmet_mm, {H}): the wand direction u (from WAND_1 towards the tip) stays on
// a cone of half-angle cone_rad about the inward normal −tip/|tip|, precessing at
// precession_hz; WAND_2 = tip − tip_mm·u, WAND_1 = WAND_2 − wand_length_mm·u, in {0}.
struct WandMarkers {
  Eigen::Vector3d wand_1, wand_2;  // {0}, mm
};
WandMarkers WandAt(const RigidTransform& world_from_helmet,
                   const Eigen::Vector3d& tip_in_helmet_mm,
                   double t_s,
                   double tip_mm,
                   double wand_length_mm,
                   double cone_rad,
                   double precession_hz);

// A helmet held "still" by hand: base pose plus a slow sway of amplitude sway_mm and
// sway_deg (about a fixed tilted axis), at 0.3 Hz.
PoseFunction HeldPose(const RigidTransform& base, double sway_mm, double sway_deg);

}  // namespace shct::sim
