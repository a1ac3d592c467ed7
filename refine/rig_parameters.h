#pragma once
// Optional rig parameters of the joint refinement (`shct refine --refine_encoder_zeros
// --refine_mount_rotation --refine_mount_origin --refine_dp_slider`; issue #4; SPEC
// §4.2, §5.3). Off by default: the rig descriptions are then inputs (refine/refine.h).
//
// What a rig is. A rig is a rig file (the resolved path of the `rig:` of an mp,
// dp_static or dp_dynamic trial, made canonical): the rigs are the lab's, so trials of
// every session that name the same file share ONE parameter block; two files are two
// rigs (the two MP mountings mp_x.yaml / mp_y.yaml are two rigs: their mount differs,
// and their encoder may have been re-zeroed in between). dp_verify trials are not used.
//
// Parameters. Per rig a block δp of kMaxRigParameters (= 9) slots, in this order and
// unit, added to the nominal description read from the YAML (ApplyRigParameters):
//   0 zero_1_deg     zero_deg of joint 1 (deg; θ = rad(enc − zero), SPEC §4.2)
//   1 zero_2_deg     zero_deg of joint 2 (deg; rigs with two joints)
//   2–4 rot_{x,y,z}_deg   a small rotation φ of the mount (rotation vector, deg) about
//                    the axes of the last link (= {0} at zero angles):
//                    R_mount ← Exp(φ) R_mount (the helmet turns about its own origin)
//   5–7 origin_{x,y,z}_mm  o_mount ← o_mount + δo (mm, last link)
//   8 slider_mm      the DP slider (SPEC §1: it "puts the helmet origin off the second
//                    axis by a measured distance"; the YAML has no slider of its own, so
//                    it is that distance): o_mount ← o_mount + s d̂, d̂ the unit
//                    perpendicular from the last joint's axis line (pₙ, uₙ; fixed in the
//                    last link) to the NOMINAL o_mount. Rigs with two joints only; it is
//                    one component of origin, so the two flags exclude each other.
// Slots not selected (flag off, a joint the rig lacks) are held constant
// (ceres::SubsetManifold); so are selected slots found unobservable (below).
//
// Linearisation. The kinematic input of every kept frame of a rig trial, f = ((a₀ − g),
// W, ω) in {H}, is linearised about the current p₀: f(p₀ + δp) ≈ f(p₀) + J_f δp, J_f per
// frame by central differences through models/rig_kinematics (ApplyRigParameters then
// RigStatesFromTrial at p₀ ± h eⱼ: the chain kinematics are computed in one place only;
// h = 1e-2 deg for angles, 1e-2 mm for lengths: f is linear in the origin; for the
// angles truncation (~h²) and the rounding of the filtered θ̈ (~1/h) balance at ~1e-6 of
// J, far below the noise). The rig cost
// functions (models/cost_functions.h NewAccelerometerRigCost / NewGyroscopeRigCost) take
// δp as an extra parameter block. J is a per-frame array of RefineTrial, averaged with
// the frames by the binning (refine/refine.h BinRefineTrial; exact, f is linear in δp).
// The refinement then re-linearises in an outer loop:
//     pass: collect the trials at p₀ (kinematics and J), solve for the helmet's
//           parameters and δp (warm start: the previous pass's calibration),
//           p₀ ← p₀ + δp, δp ← 0,
// until every |δp| is below angle_tolerance_deg (angle slots) / length_tolerance_mm
// (length slots) or below relative_tolerance × its σ (a weak parameter, e.g. a mount
// origin of σ ≈ 5 mm, converges only linearly when the inner solve stops on its function
// tolerance; an update of 1 % of σ changes nothing that can be seen), at most max_passes
// passes (then a warning). Two passes are typical (a 0.3°
// zero error leaves a second-order error of ~1e-5 g in f, far below the noise). Every
// pass re-reads the rig trials; a pass whose update exceeds 100× the absolute tolerance
// skips the covariance (another pass follows anyway). At convergence the residual is
// exact to first order; the covariance is that of the last pass (of δp at fixed p₀, i.e.
// of p).
//
// Gauge (with every Sᵢ, nᵢ, rᵢ, O free; what makes a selected parameter unobservable):
//  • Mount rotations vs a common rotation of the helmet: rotating every nᵢ, rᵢ (and gyro
//    nⱼ) by Q and every refined mount by the same Q (in {H}) leaves every rig residual
//    unchanged. It is fixed by so_motion trials ({H} is defined by the marker model of
//    the cross) and, for the two components that tilt gravity, by the rest trials
//    (gravity_in_helmet is given); without SO the rotation about gravity_in_helmet is
//    unobservable when every rig's mount is refined.
//  • The last joint's zero vs the mount: Jₙ(θ − δ)·M = Jₙ(θ)·Jₙ(−δ)·M, i.e. a zero
//    change of the last joint (the only joint of an MP) is a rotation of the mount about
//    that joint's axis LINE: exactly degenerate with mount rotation + origin refined,
//    nearly so with rotation only (told apart by the origin shift δ uₙ × (o − pₙ) seen
//    through W). The first joint's zero of a DP is a rotation of gravity about u₁ in the
//    rig, observable on its own.
//  • Mount origins vs a common translation of the positions: moving the helmet origin by
//    Δ ({H}) turns a₀ into a₀ + W Δ, absorbed exactly by rᵢ → rᵢ − Δ. With every rig's
//    origin (or slider) refined, the common Δ is fixed only by so_motion trials (W = RᵀR̈
//    from the markers; weak).
// Caution (measured): the common rotation of all mounts, fixed only by so_motion (yaw)
// and rest (tilt), scattered by 0.03–0.06° against a reported σ of 0.01–0.017° on the
// true rigs of two short simulated campaigns (seeds 5, 6, also with 8× less marker
// noise), i.e. its σ is optimistic by ~3×; the zeros and the slider were within 2σ.
// These are found numerically, not assumed: before the first solve, the whitened normal
// matrix H (no loss) is reduced to the selected rig slots by the Schur complement over
// each channel's own parameters, S = Σ_c (H_rr − H_rc H_cc⁺ H_cr), and column-scaled by
// diag(H_rr)^(−½): its eigenvalues are the fraction of each combination's information
// that the helmet's parameters cannot absorb. While the smallest is below
// min_information_fraction, the slot weighing most in its eigenvector is held at its
// current value and reported (RefineResult::unobservable, "UNOBSERVABLE" in the report,
// provenance "unobservable"), with the combination: never hidden.
//
// Output (calibration JSON, extending the contract; nothing is added with the flags
// off): provenance "rig_parameters" {"selected", "passes", "converged", "rigs": [{"rig"
// (as written), "path", "parameters": {"<slot>": {"nominal", "refined", "correction",
// "std"}}, "mount_rotation" (refined matrix, with rotation), "held": [...]}]} ("std" null
// for a held slot; "nominal" of the rotation slots is 0: they are a correction), and the
// covariance JSON gains the rig blocks and the joint covariance (refine/refine.h).

#include <ceres/problem.h>

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "core/rig.h"
#include "core/session.h"
#include "core/status.h"
#include "core/trial.h"
#include "models/cost_functions.h"
#include "models/filters.h"

namespace shct {

struct RigParameterOptions {
  bool encoder_zeros = false;   // zero_deg of every joint (deg)
  bool mount_rotation = false;  // small rotation of every mount (deg, last link)
  bool mount_origin = false;    // origin of every mount (mm, last link)
  bool dp_slider = false;       // distance of the DP mount origin from the 2nd axis (mm)
  int max_passes = 4;           // outer re-linearisation passes (≥ 1)
  double angle_tolerance_deg = 1e-4;  // stop when every angle |δp| is below, deg
  double length_tolerance_mm = 1e-3;  // ... and every length |δp|, mm
  // ... or below this fraction of its σ (of the pass's covariance).
  double relative_tolerance = 0.01;
  // Selected slots whose unexplained information fraction (header) is below this are
  // held and reported. Exact gauges give ≲ 1e-14 (rounding of the Schur complement);
  // the weakest real combination of a short simulated campaign with every flag (the
  // common translation of the origins, fixed by so_motion only) gave 3e-5.
  double min_information_fraction = 1e-7;

  bool Any() const {
    return encoder_zeros || mount_rotation || mount_origin || dp_slider;
  }
  Status Check() const;
};

enum RigSlot : int {
  kRigZero1 = 0,
  kRigZero2 = 1,
  kRigRotX = 2,
  kRigRotY = 3,
  kRigRotZ = 4,
  kRigOriginX = 5,
  kRigOriginY = 6,
  kRigOriginZ = 7,
  kRigSlider = 8,
};
// "zero_1_deg", "zero_2_deg", "rot_x_deg", ..., "origin_x_mm", ..., "slider_mm".
const char* RigSlotName(int slot);
bool RigSlotIsAngle(int slot);  // zeros and rotation (deg); else mm

using RigVector = std::array<double, kMaxRigParameters>;

struct RigParameters {
  std::string path;        // canonical rig file: the rig's identity
  std::string name;        // as written in the manifest (first use)
  RigDescription nominal;  // as read
  Eigen::Vector3d slider_direction = Eigen::Vector3d::Zero();  // d̂ (header), last link
  double slider_mm = 0.0;  // |d|: the nominal slider offset of the origin from the axis
  std::array<bool, kMaxRigParameters> selected{};  // by the flags and the rig's joints
  std::array<bool, kMaxRigParameters> held{};      // found unobservable: held at p
  RigVector p{};      // current estimate, offset from nominal (p₀ of the header)
  RigVector delta{};  // the solver's block δp (reset before each pass)
  // Covariance of δp after the last pass (slot units; zero rows for constant slots).
  Eigen::Matrix<double, kMaxRigParameters, kMaxRigParameters> covariance =
      Eigen::Matrix<double, kMaxRigParameters, kMaxRigParameters>::Zero();
  bool has_covariance = false;

  bool Free(int slot) const { return selected[slot] && !held[slot]; }
  bool AnyFree() const;
};

// The nominal value of a slot in its unit, from rig.nominal: the zero_deg of a joint,
// an origin coordinate, the slider offset |d|; 0 for the mount rotation (a rotation
// relative to the nominal mount).
double RigSlotNominal(const RigParameters& rig, int slot);

// The description with the offsets p (slot units) applied to rig.nominal (header).
RigDescription ApplyRigParameters(const RigParameters& rig, const RigVector& p);

// The rigs of the trials of the selected kinds (mp, dp_static, dp_dynamic), in order of
// first use, with the slots the options select. Errors: a rig with more than two joints
// and --refine_encoder_zeros; --refine_dp_slider with no two-joint rig, or with a DP
// mount origin on the second axis (no slider direction).
StatusOr<std::vector<RigParameters>> CollectRigParameters(
    const std::vector<SessionManifest>& sessions,
    bool use_mp,
    bool use_dp_static,
    bool use_dp_dynamic,
    const RigParameterOptions& options);

// Index of the rig of a trial entry (by canonical rig path), or -1.
int FindRig(const std::vector<RigParameters>& rigs, const TrialEntry& entry);

// ∂f/∂δp for EVERY frame of `trial` at rig.p, f = ((a₀ − g), vec W, ω) in {H}, by
// central differences through RigStatesFromTrial (header); only the free slots have
// non-zero columns. Errors: those of RigStatesFromTrial.
struct RigTrialJacobians {
  std::vector<AccelerometerFrameJacobian> acc;
  std::vector<GyroFrameJacobian> omega;
};
StatusOr<RigTrialJacobians> RigKinematicJacobians(const RigParameters& rig,
                                                  const Trial& trial,
                                                  const LowPassOptions& lowpass);

// One channel's own parameter blocks and its residual blocks (for the observability
// check).
struct ChannelResidualBlocks {
  std::vector<double*> blocks;
  std::vector<ceres::ResidualBlockId> residuals;
};

// The observability check of the header, on `problem` whose rig blocks
// (rigs[k].delta) have no manifold yet: sets rigs[k].held and returns one message per
// held slot ("dp.yaml rot_z_deg: not observable by these trials (information left
// 3e-13; weakest 0.71·dp.yaml:rot_z_deg + ...); held at its current value, no std").
std::vector<std::string> HoldUnobservableRigParameters(
    ceres::Problem* problem,
    const std::vector<ChannelResidualBlocks>& channels,
    double min_information_fraction,
    int num_threads,
    std::vector<RigParameters>* rigs);

// Whether some free slot's δp exceeds 100× its absolute tolerance (0.01 deg, 0.1 mm by
// default): the pass cannot be the last one (short of a σ above 100× the relative
// tolerance's reach), so the refinement skips its covariance.
bool RigUpdateIsLarge(const std::vector<RigParameters>& rigs,
                      const RigParameterOptions& options);

// Sets the manifold of every rig block in `problem` (non-free slots constant; a block
// with no free slot constant). Blocks not in the problem are skipped.
void SetRigManifolds(ceres::Problem* problem, std::vector<RigParameters>* rigs);

}  // namespace shct
