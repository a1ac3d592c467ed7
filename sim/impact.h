#pragma once
// Impact trials: one contact pulse on the helmet of a free head, sampled at 20 kHz for
// 100 ms (ImpactOptions, sim/options.h), with its truth kinematics and parameters.
//
// The model (units mm, s, rad; {H} the helmet frame, {0} the lab, SPEC §2):
//   Pulse shape (haversine, unit peak, onset t₀, duration T, τ = t − t₀):
//     P(τ) = (1 − cos(2π τ/T))/2 on [0, T], 0 elsewhere   (C¹: ω̇ and a continuous)
//     V(τ) = ∫P = (τ − (T/2π) sin(2π τ/T))/2 on [0, T], T/2 after, 0 before
//     D(τ) = ∫V = (τ²/2 + (T/2π)² (cos(2π τ/T) − 1))/2 on [0, T],
//                 T²/4 + (T/2)(τ − T) after, 0 before.
//   Contact: a point c on a sphere of radius R (shell_radius_mm) about the head's CG
//   c_g (head_cg_mm, {H}); ρ = c − c_g, |ρ| = R. The force pushes inward along
//   f̂ = −cos β ρ̂ + sin β t̂ (t̂ ⟂ ρ̂ drawn uniformly), so its line of action passes at
//   the moment arm e = R sin β from the CG. A rigid head of mass m and (isotropic)
//   inertia I = m k² (k = radius_of_gyration_mm) then has a = F/m and
//   α = (ρ × F)/I: |α|/|a| = e/k², so e = k² α_peak / a_peak, and the rotation axis is
//   û = ρ̂ × t̂ — perpendicular to the lever arm and to the force.
//   Pose (analytic in t, differentiated numerically by sim/differentiation.h like every
//   other trial; models/rig_kinematics is never used):
//     R(t) = R₀ · Rot(û, θ(t)),          θ(t) = α_peak D(t − t₀)      (û in {H})
//     p_cg(t) = p_cg,0 + A_peak D(t − t₀) · R₀ f̂                       ({0})
//     o(t) = p_cg(t) − R(t) c_g          (the {H} origin; the head turns about its CG)
//   so in {H}: ω = α_peak V û, ω̇ = α_peak P û, the CG's acceleration A_peak P R(t)ᵀR₀ f̂,
//   and a₀ = a_cg + ω̇ × (−c_g) + ω × (ω × (−c_g)) (ImpactKinematics, the closed form).
//   A_peak = peak_g · g_n (kStandardGravityMmS2), α_peak in rad/s².
//
// What is physical: a rigid head struck once through a helmet; the linear and angular
// accelerations share the contact force's time history; α ⟂ lever arm and force; the
// moment arm from the measured ratio with a 50th-percentile head's inertia; after the
// pulse the head keeps its velocity and spin (ω constant in {H}); gravity acts on the
// accelerometers throughout (a₀ − g, SPEC §3).
// What is simplified: no neck (no restoring force or moment); the head's weight is
// carried by an unmodelled support for the whole trial (the CG does not fall: its
// acceleration is the pulse alone); isotropic inertia (α ∥ ρ × F); during the pulse the
// force keeps its lab direction R₀ f̂ while α keeps its head-fixed axis û (the head
// turns ≤ α_peak T²/4 ≈ 0.45 rad during the longest, strongest pulse: a real force
// would follow the shell's normal); the helmet is rigid on the head (no shell
// deformation, no padding compliance, no sensor resonance); the head is still before
// the contact.
//
// Ranges (DrawImpactWithinRange): the default campaign's helmet (20 mV/g, 76 mV/(rad/s)
// about 2.5 V) clips at about ±120 g at the accelerometers (including ω̇ × r and
// ω × (ω × r)) and ±33 rad/s at the gyros, below the strongest pulses (8
// krad/s² over 15 ms reaches 60 rad/s). The rule: a draw (within the options' ranges)
// whose noise-free voltages, computed in closed form at every frame with the SPEC §3
// model of the session's true helmet, leave [adc_min + margin, adc_max − margin] on any
// channel (margin = 5 σ of that channel's noise + 2 ADC steps) is rejected and redrawn;
// after max_redraws rejections the last draw's peaks are scaled down together by the
// largest factor (bisection to 1e-4) that fits. Both are recorded (ImpactSpec::redraws,
// scale; impacts_truth.json). CampaignOptions::ImpactHelmet() reaches the full ranges.
//
// Example usage (in memory, no files):
//   std::mt19937_64 rng(42);
//   const ImpactOptions options;
//   const ImpactSpec spec = DrawImpact(rng, options);
//   TrialPlan plan = ImpactTrialPlan(helmet, spec, options);
//   SimulatedTrial trial = SimulateTrial(plan, setup, noise, 7);   // 2000 frames

#include <Eigen/Core>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/kinematics.h"
#include "core/status.h"
#include "models/geometry.h"
#include "sim/helmet_truth.h"
#include "sim/options.h"
#include "sim/trial_simulation.h"

namespace shct::sim {

// Unit haversine pulse P(τ) and its integrals V, D (above), τ = t − t₀, T > 0.
double HaversinePulse(double tau_s, double duration_s);
double HaversineVelocity(double tau_s, double duration_s);
double HaversineDisplacement(double tau_s, double duration_s);

// One impact, all that determines its trial.
struct ImpactSpec {
  double peak_g = 0.0;            // A_peak / g_n: peak |a| of the head's CG
  double peak_wdot_rad_s2 = 0.0;  // α_peak: peak |ω̇|
  double duration_s = 0.0;        // T
  double start_s = 0.0;           // t₀ (ImpactOptions::pre_s)
  Eigen::Vector3d head_cg_mm = Eigen::Vector3d::Zero();        // c_g, {H}
  Eigen::Vector3d contact_mm = Eigen::Vector3d::Zero();        // c, {H}, on the shell
  Eigen::Vector3d force_direction = Eigen::Vector3d::UnitX();  // f̂, {H} at t₀, unit
  Eigen::Vector3d rotation_axis = Eigen::Vector3d::UnitZ();    // û, {H}, unit
  double moment_arm_mm = 0.0;                                  // e = k² α_peak / A_peak
  RigidTransform world_from_helmet_0;  // (R₀, o₀): the pose up to t₀
  // The range rule (DrawImpactWithinRange; DrawImpact leaves 0 and 1): draws rejected
  // before this one, and the factor its drawn peaks were multiplied by (1 = as drawn;
  // < 1 after max_redraws rejections). drawn_* are the peaks before scaling.
  int redraws = 0;
  double scale = 1.0;
  double drawn_peak_g = 0.0;
  double drawn_peak_wdot_rad_s2 = 0.0;

  double PeakAccelerationMmS2() const { return peak_g * kStandardGravityMmS2; }
  // After the pulse: the CG's speed A_peak T/2 (mm/s) and the spin α_peak T/2 (rad/s).
  double FinalSpeedMmS() const;
  double FinalRateRadS() const;
};

// Draws one impact: peak_g, peak ω̇ and T uniform in the options' ranges; contact
// direction ρ̂ uniform over the sphere's band of elevations; t̂ uniform ⟂ ρ̂; R₀ yaw
// uniform, pitch and roll uniform in ±tilt_max_deg. Uniforms from the engine's raw
// 64-bit output (53 bits each), not std::uniform_real_distribution, so that a seed
// gives the same impact with every standard library.
ImpactSpec DrawImpact(std::mt19937_64& rng, const ImpactOptions& options);

// The same spec with both peaks multiplied by `scale` (the geometry, and so e, kept).
ImpactSpec ScaledImpact(const ImpactSpec& spec, double scale);

// The true pose world_from_helmet(t) (above).
PoseFunction ImpactPose(const ImpactSpec& spec);

// The closed-form truth at t: ω̇, a₀ − g (g = (0, 0, −gravity_mm_s2) in {0}) and ω in
// {H}: the witness the numerically differentiated truth is checked against.
KinematicsSample ImpactKinematics(const ImpactSpec& spec, double t, double gravity_mm_s2);

// The trial: rate_hz, llround(duration_s·rate_hz) frames (t_k = k/rate_hz), sensors
// (acc_* and, when the helmet has gyros, gyro_*), no encoders or markers, the
// differentiation step options.diff_step_s.
TrialPlan ImpactTrialPlan(const HelmetTruth& helmet,
                          const ImpactSpec& spec,
                          const ImpactOptions& options);

// The smallest distance (V) of any channel's noise-free voltage to the ADC rails over
// the trial's frames, minus that channel's margin (5 σ of its noise + 2 ADC steps):
// ≥ 0 when the impact fits. Closed form (ImpactKinematics + SPEC §3 with the true S,
// n, r, O of `setup`), no differentiation.
double ImpactRangeMarginV(const ImpactSpec& spec,
                          const ImpactOptions& options,
                          const SensorSetup& setup,
                          const NoiseOptions& noise);

// The range rule (top of this header): DrawImpact until ImpactRangeMarginV ≥ 0, at
// most max_redraws redraws, then the last draw scaled down to fit.
ImpactSpec DrawImpactWithinRange(std::mt19937_64& rng,
                                 const ImpactOptions& options,
                                 const SensorSetup& setup,
                                 const NoiseOptions& noise);

// One entry of impacts_truth.json.
struct ImpactTruthEntry {
  std::string file;        // "impact_1.csv" (relative to the campaign folder)
  std::string truth_file;  // "impact_1_truth.csv"
  ImpactSpec spec;
  // Truth metrics (HIC, BrIC, peaks, ...) computed from the truth kinematics by the
  // impact room; written as given under "metrics" ({} when empty).
  nlohmann::ordered_json metrics = nlohmann::ordered_json::object();
  // The channel faults of this trial (sim/faults.h FaultRecordJson records), written
  // under "faults" when not null (a campaign with faults gives every entry its list,
  // [] for a clean one); null: absent.
  nlohmann::ordered_json faults;
};

// The spec as JSON: peak_g, peak_wdot_krad_s2, duration_ms, start_s, head_cg_mm,
// contact_point_mm, force_direction, rotation_axis (all {H}), moment_arm_mm,
// final_speed_mm_s, final_rate_rad_s, world_from_helmet_0 {R, o_mm}, and the range
// rule: redraws, scale, scaled_to_fit (scale < 1), drawn_peak_g, drawn_peak_wdot_krad_s2.
nlohmann::ordered_json ImpactSpecJson(const ImpactSpec& spec);

// Writes impacts_truth.json atomically:
//   {"format": "shct impacts truth 1", "units": {...}, "pulse": "haversine ...",
//    "trials": [{"file", "truth", <ImpactSpecJson>, "metrics": {...}
//                [, "faults": [...]]}, ...]}
Status WriteImpactTruth(const std::string& path,
                        const std::vector<ImpactTruthEntry>& entries);

// Truth metrics from a trial's truth kinematics, for impacts_truth.json (the impact
// room provides it; sim/ does not depend on it). Empty: "metrics" stays {}.
using ImpactMetricsFunction =
    std::function<nlohmann::ordered_json(const KinematicsSeries& truth)>;

}  // namespace shct::sim
