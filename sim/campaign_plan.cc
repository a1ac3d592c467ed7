// The trials of a simulated campaign (sim/campaign.h Campaign::Plan): the rigs, each
// session's trials in manifest order with their motion, rate and duration, and the
// multipos attitudes.
#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <utility>

#include "core/units.h"
#include "sim/campaign.h"
#include "sim/motion_capture.h"
#include "sim/random.h"

namespace shct::sim {
namespace {

// Floors of the scaled durations, s (campaign.h).
constexpr double kMinShortTrialS = 1.0;  // so_reference, so_wand, rest
constexpr double kMinMpS = 3.0;
constexpr double kMinDpDynamicS = 4.0;
constexpr double kMinDpVerifyS = 3.0;
constexpr double kMinSoMotionS = 12.0;
constexpr double kMinDpHoldS = 0.3;
constexpr double kMinMultiposRestS = 5.0;
constexpr double kMinMultiposHoldS = 2.5;

// Reference cross markers in {H}, mm (SPEC §4: CROSS_O at the origin, CROSS_X on +x,
// CROSS_Y in the xy plane on the +y side — deliberately not on the y axis).
const Eigen::Vector3d kCrossO(0, 0, 0);
const Eigen::Vector3d kCrossX(150, 0, 0);
const Eigen::Vector3d kCrossY(20, 160, 0);

// Hand sway of the helmet during wand trials.
constexpr double kWandSwayMm = 1.0;
constexpr double kWandSwayDeg = 0.5;

// Stream of the multipos attitudes of a session (the truth of its motion).
uint64_t MultiposMotionStream(int session) {
  return (uint64_t{1} << 41) + static_cast<uint64_t>(session);
}
// The pose on the table before the multipos holds: upright, as the rest trial.
const Eigen::Vector3d kMultiposTable(100, 50, 900);
constexpr double kMultiposTableYawDeg = 20.0;
std::string ImpactFile(int k) { return "impact_" + std::to_string(k + 1) + ".csv"; }

Eigen::Matrix3d Rz(double deg) {
  return Eigen::AngleAxisd(deg * kDegToRad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}
Eigen::Matrix3d Rx(double deg) {
  return Eigen::AngleAxisd(deg * kDegToRad, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d Ry(double deg) {
  return Eigen::AngleAxisd(deg * kDegToRad, Eigen::Vector3d::UnitY()).toRotationMatrix();
}

RigidTransform Pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  RigidTransform p;
  p.R = R;
  p.t = t;
  return p;
}

size_t FramesFor(double duration_s, double rate_hz) {
  return std::max<size_t>(2, static_cast<size_t>(std::llround(duration_s * rate_hz)) + 1);
}

MultiSine WithFadeAtMost(MultiSine m, double duration_s) {
  m.fade_s = std::min(m.fade_s, 0.25 * duration_s);
  return m;
}

double Scaled(double scale, double d, double floor_s) {
  return std::max(floor_s, d * scale);
}

// The trials of one session in manifest order: each one's index is its place (and
// picks its noise stream, TrialStream).
class TrialList {
 public:
  explicit TrialList(int session) : session_(session) {}
  PlannedTrial& Add(TrialKind kind, const std::string& file, TrialPlan plan) {
    PlannedTrial p;
    p.session = session_;
    p.index = static_cast<int>(out_.size());
    p.entry.kind = kind;
    p.entry.file = file;
    p.plan = std::move(plan);
    out_.push_back(std::move(p));
    return out_.back();
  }
  std::vector<PlannedTrial> Take() { return std::move(out_); }

 private:
  int session_;
  std::vector<PlannedTrial> out_;
};

void AddHelmetMarkers(const HelmetTruth& h, TrialPlan* plan) {
  for (const MarkerSpec& m : h.markers)
    plan->markers.push_back(HelmetMarker(m.name, m.position_mm, plan->world_from_helmet));
}

// The SO trials (so_reference, one so_wand per site, so_motion), in C3D or CSV
// (sim/motion_capture.h); `gyros`: so_motion holds the gyro columns; `true_tip_mm`:
// the session's wand (Campaign::true_tip_mm).
void AddSoTrials(const HelmetTruth& h,
                 const TruthOptions& tr,
                 double true_tip_mm,
                 double scale,
                 SoTrialFormat format,
                 bool gyros,
                 TrialList* list) {
  const std::string so_ext = format == SoTrialFormat::kC3d ? ".c3d" : ".csv";
  const bool mocap = format != SoTrialFormat::kCsv;
  const size_t mocap_k =
      mocap ? static_cast<size_t>(std::llround(tr.so_analog_rate_hz / tr.so_rate_hz)) : 1;
  // so_reference: the helmet still on the cross, markers only.
  {
    TrialPlan plan;
    plan.rate_hz = tr.so_rate_hz;
    plan.frames =
        FramesFor(Scaled(scale, tr.so_reference_s, kMinShortTrialS), tr.so_rate_hz);
    plan.sensors = false;
    plan.world_from_helmet =
        StillPose(Pose(Rz(35.0) * Rx(5.0), Eigen::Vector3d(420, -310, 1050)));
    plan.markers.push_back(HelmetMarker("CROSS_O", kCrossO, plan.world_from_helmet));
    plan.markers.push_back(HelmetMarker("CROSS_X", kCrossX, plan.world_from_helmet));
    plan.markers.push_back(HelmetMarker("CROSS_Y", kCrossY, plan.world_from_helmet));
    AddHelmetMarkers(h, &plan);
    list->Add(TrialKind::kSoReference, "so_reference" + so_ext, std::move(plan));
  }
  // so_wand, one per site: the wand pivots about its tip at the site centre.
  for (size_t i = 0; i < h.sites.size(); ++i) {
    TrialPlan plan;
    plan.rate_hz = tr.so_rate_hz;
    plan.frames = FramesFor(Scaled(scale, tr.so_wand_s, kMinShortTrialS), tr.so_rate_hz);
    plan.sensors = false;
    plan.world_from_helmet =
        HeldPose(Pose(Rz(-20.0 + 13.0 * i) * Ry(8.0), Eigen::Vector3d(380, -250, 1000)),
                 kWandSwayMm, kWandSwayDeg);
    const PoseFunction pose = plan.world_from_helmet;
    const Eigen::Vector3d centre = h.site_centres_mm[i];
    // The markers follow the wand's true tip length; the entry states the nominal one.
    const double tip = true_tip_mm, length = tr.wand_length_mm;
    const double cone = tr.wand_cone_deg * kDegToRad, f = tr.wand_precession_hz;
    plan.markers.push_back(
        {"WAND_1", [=](double t) {
           return WandAt(pose(t), centre, t, tip, length, cone, f).wand_1;
         }});
    plan.markers.push_back(
        {"WAND_2", [=](double t) {
           return WandAt(pose(t), centre, t, tip, length, cone, f).wand_2;
         }});
    AddHelmetMarkers(h, &plan);
    PlannedTrial& p = list->Add(TrialKind::kSoWand, "wand_" + h.sites[i].name + so_ext,
                                std::move(plan));
    p.entry.site = h.sites[i].name;
    p.entry.tip_mm = tr.tip_mm;
    p.entry.tip_std_mm = tr.tip_std_mm;
  }
  // so_motion: quasi-static tumbling, markers + sensors.
  {
    const double duration = Scaled(scale, tr.so_motion_s, kMinSoMotionS);
    TrialPlan plan;
    plan.rate_hz = tr.so_rate_hz * static_cast<double>(mocap_k);  // DAQ rate if mocap
    plan.frames = mocap_k * FramesFor(duration, tr.so_rate_hz);
    plan.sensors = true;
    plan.gyros = gyros;
    plan.world_from_helmet =
        SoMotionPose(Pose(Rz(10.0), Eigen::Vector3d(50, 30, 1200)), duration,
                     tr.so_motion_yaw_rate_deg_s * kDegToRad, tr.so_motion_sway_mm);
    AddHelmetMarkers(h, &plan);
    list->Add(TrialKind::kSoMotion, "so_motion" + so_ext, std::move(plan))
        .analog_per_frame = mocap_k;
  }
}

}  // namespace

RigDescription MakeMpRig(const TruthOptions& truth, MpMounting mounting) {
  RigDescription rig;
  rig.gravity_mm_s2 = truth.gravity_mm_s2;
  RevoluteJoint j;
  j.axis = Eigen::Vector3d::UnitX();
  j.point_mm = Eigen::Vector3d(0, 0, truth.rig_axis_height_mm);
  j.encoder = "enc_1";
  j.zero_deg = truth.mp_zero_deg;
  rig.joints = {j};
  rig.mount.origin_mm =
      Eigen::Vector3d(0, 0, truth.rig_axis_height_mm - truth.mp_length_mm);
  // The default mp_y: Rz(90°) exactly, {H} x along +y of the link, {H} y along −x.
  rig.mount.rotation =
      MpMountRotation(mounting == MpMounting::kX ? truth.mp_x_mount : truth.mp_y_mount);
  return rig;
}

RigDescription MakeDpRig(const TruthOptions& truth) {
  RigDescription rig;
  rig.gravity_mm_s2 = truth.gravity_mm_s2;
  RevoluteJoint j1, j2;
  j1.axis = Eigen::Vector3d::UnitX();
  j1.point_mm = Eigen::Vector3d(0, 0, truth.rig_axis_height_mm);
  j1.encoder = "enc_1";
  j1.zero_deg = truth.dp_zero1_deg;
  j2.axis = Eigen::Vector3d::UnitZ();  // ⟂ to joint 1
  j2.point_mm = Eigen::Vector3d(0, 0, truth.rig_axis_height_mm - truth.dp_arm_mm);
  j2.encoder = "enc_2";
  j2.zero_deg = truth.dp_zero2_deg;
  rig.joints = {j1, j2};
  rig.mount.origin_mm =
      Eigen::Vector3d(truth.dp_slider_mm, 0,
                      truth.rig_axis_height_mm - truth.dp_arm_mm - truth.dp_drop_mm);
  return rig;
}

RigDescription StatedRig(const RigDescription& nominal, const NoiseOptions& noise) {
  RigDescription rig = nominal;
  rig.gravity_std_mm_s2 = noise.gravity_std_mm_s2;
  for (RevoluteJoint& j : rig.joints) {
    j.axis_std_deg = noise.rig_axis_std_deg;
    j.point_std_mm = noise.rig_point_std_mm;
    j.zero_std_deg = noise.rig_zero_std_deg;
    if (noise.state_encoder_resolution && noise.encoder_resolution_deg > 0)
      j.resolution_deg = noise.encoder_resolution_deg;
  }
  rig.mount.rotation_std_deg = noise.rig_mount_rotation_std_deg;
  rig.mount.origin_std_mm = noise.rig_mount_origin_std_mm;
  return rig;
}

RigDescription DrawTrueRig(const RigDescription& stated, Rng* rng) {
  RigDescription rig = stated;
  for (RevoluteJoint& j : rig.joints) {
    // Two directions ⟂ the axis (the same construction as the budget's, though any
    // orthonormal pair gives the same distribution).
    const Eigen::Vector3d u = j.axis.normalized();
    const Eigen::Vector3d seed =
        std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d e1 = (seed - seed.dot(u) * u).normalized(), e2 = u.cross(e1);
    const double a1 = j.axis_std_deg * rng->Gaussian(),
                 a2 = j.axis_std_deg * rng->Gaussian();
    j.axis = (Eigen::AngleAxisd(a1 * kDegToRad, e1) *
              Eigen::AngleAxisd(a2 * kDegToRad, e2) * u)
                 .normalized();
    for (int c = 0; c < 3; ++c) j.point_mm[c] += j.point_std_mm * rng->Gaussian();
    j.zero_deg += j.zero_std_deg * rng->Gaussian();
  }
  Eigen::Vector3d phi;
  for (int c = 0; c < 3; ++c)
    phi[c] = rig.mount.rotation_std_deg * rng->Gaussian() * kDegToRad;
  if (phi.norm() > 0)
    rig.mount.rotation =
        Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix() *
        rig.mount.rotation;
  for (int c = 0; c < 3; ++c)
    rig.mount.origin_mm[c] += rig.mount.origin_std_mm * rng->Gaussian();
  return rig;
}

TrialPlan RigTrialPlan(const RigDescription& rig,
                       std::vector<AngleFunction> angles,
                       double rate_hz,
                       double duration_s) {
  CHECK_EQ(angles.size(), rig.joints.size());
  TrialPlan plan;
  plan.rate_hz = rate_hz;
  plan.frames = FramesFor(duration_s, rate_hz);
  plan.sensors = true;
  for (size_t k = 0; k < rig.joints.size(); ++k)
    plan.encoders.push_back({rig.joints[k].encoder, angles[k], rig.joints[k].zero_deg});
  plan.world_from_helmet = RigMotion(rig, std::move(angles));
  return plan;
}

TrialPlan DpMotionPlan(const RigDescription& rig,
                       const std::pair<MultiSine, MultiSine>& motion,
                       double rate_hz,
                       double duration_s) {
  return RigTrialPlan(
      rig,
      {MultiSineAngle(WithFadeAtMost(motion.first, duration_s), duration_s),
       MultiSineAngle(WithFadeAtMost(motion.second, duration_s), duration_s)},
      rate_hz, duration_s);
}

TrialPlan StillPlan(const RigidTransform& pose, double rate_hz, double duration_s) {
  TrialPlan plan;
  plan.rate_hz = rate_hz;
  plan.frames = FramesFor(duration_s, rate_hz);
  plan.world_from_helmet = StillPose(pose);
  plan.sensors = true;
  return plan;
}

std::vector<PlannedTrial> Campaign::Plan(int session) const {
  CHECK(session >= 0 && session < options_.sessions);
  const TruthOptions& tr = options_.SessionTruth(session);  // the session's trials
  const double scale = options_.duration_scale;
  const std::string up = session == 0 ? "" : "../";
  const HelmetTruth& h = helmet_;
  TrialList list(session);
  AddSoTrials(h, tr, true_tip_mm_.at(session), scale, options_.so_format,
              !options_.AccelerometerOnly(session), &list);
  // mp_x, mp_y.
  {
    const double duration = Scaled(scale, tr.mp_s, kMinMpS);
    for (MpMounting mounting : {MpMounting::kX, MpMounting::kY}) {
      const RigDescription& rig = mounting == MpMounting::kX ? mp_x_ : mp_y_;  // true
      const RigDescription& file = mounting == MpMounting::kX ? mp_x_file_ : mp_y_file_;
      const std::string name = mounting == MpMounting::kX ? "mp_x" : "mp_y";
      AngleFunction angle;
      if (options_.mp_free_swing) {
        angle = FreeSwingAngle(tr.mp_free_swing_amplitude_deg * kDegToRad,
                               tr.mp_length_mm, gravity_mm_s2_);
      } else {
        MultiSine driven{0.0, {{tr.mp_amplitude_deg, tr.mp_frequency_hz, 0.0}}, 1.0};
        angle = MultiSineAngle(WithFadeAtMost(driven, duration), duration);
      }
      TrialPlan plan = RigTrialPlan(rig, {angle}, tr.rig_rate_hz, duration);
      plan.gyros = !options_.AccelerometerOnly(session);
      PlannedTrial& p = list.Add(TrialKind::kMp, name + ".csv", std::move(plan));
      p.entry.rig = up + name + ".yaml";
      p.entry.rig_description = file;
    }
  }
  // dp_static: attitudes held, smooth moves.
  {
    const double hold = std::max(kMinDpHoldS, tr.dp_static_hold_s * scale);
    std::vector<double> a1, a2;
    for (const DpAttitude& a : tr.dp_static_attitudes) {
      a1.push_back(a.theta1_deg * kDegToRad);
      a2.push_back(a.theta2_deg * kDegToRad);
    }
    const double duration = HoldAndMoveDuration(a1.size(), hold, tr.dp_static_move_s);
    PlannedTrial& p =
        list.Add(TrialKind::kDpStatic, "dp_static.csv",
                 RigTrialPlan(dp_,
                              {HoldAndMoveAngle(a1, hold, tr.dp_static_move_s),
                               HoldAndMoveAngle(a2, hold, tr.dp_static_move_s)},
                              tr.rig_rate_hz, duration));
    p.entry.rig = up + "dp.yaml";
    p.entry.rig_description = dp_file_;
  }
  // dp_dynamic.
  {
    PlannedTrial& p =
        list.Add(TrialKind::kDpDynamic, "dp_dynamic.csv",
                 DpMotionPlan(dp_, tr.dp_dynamic, tr.rig_rate_hz,
                              Scaled(scale, tr.dp_dynamic_s, kMinDpDynamicS)));
    p.entry.rig = up + "dp.yaml";
    p.entry.rig_description = dp_file_;
  }
  // rest: upright (z of {H} up), still, sensors only; with rest_tilt_deg the true
  // attitude is turned about rest_tilt_axis of {H} while the entry still states upright
  // (R₀ₕ = Rz(20°) · Rot(axis, tilt): g in {H} = Rot(axis, tilt)ᵀ (0, 0, −1)).
  {
    const Eigen::Matrix3d tilt =
        Eigen::AngleAxisd(tr.rest_tilt_deg * kDegToRad, tr.rest_tilt_axis.normalized())
            .toRotationMatrix();
    PlannedTrial& p =
        list.Add(TrialKind::kRest, "rest.csv",
                 StillPlan(Pose(Rz(20.0) * tilt, Eigen::Vector3d(100, 50, 900)),
                           tr.rig_rate_hz, Scaled(scale, tr.rest_s, kMinShortTrialS)));
    p.entry.gravity_in_helmet = Eigen::Vector3d(0, 0, -1);
  }
  // dp_verify.
  {
    PlannedTrial& p =
        list.Add(TrialKind::kDpVerify, "dp_verify.csv",
                 DpMotionPlan(dp_, tr.dp_verify, tr.rig_rate_hz,
                              Scaled(scale, tr.dp_verify_s, kMinDpVerifyS)));
    p.entry.rig = up + "dp.yaml";
    p.entry.rig_description = dp_file_;
  }
  // multipos (after the calibration trials, so that each of them keeps its index and
  // noise stream; only session 1's impacts come after it).
  if (options_.multipos_trial) {
    PlannedTrial& p = list.Add(TrialKind::kMultipos, "multipos.csv",
                               MultiposPlan(Multipos(session), tr.multipos_rate_hz));
    p.entry.channel_unit = "V";
  }
  // impact_1 … impact_N, session 1 only (after every other trial: the others keep
  // their manifest index, hence their noise streams).
  if (session == 0)
    for (size_t k = 0; k < impacts_.size(); ++k)
      list.Add(TrialKind::kImpact, ImpactFile(static_cast<int>(k)),
               ImpactTrialPlan(h, impacts_[k], options_.impact));
  return list.Take();
}

MultiposMotion Campaign::Multipos(int session) const {
  CHECK(session >= 0 && session < options_.sessions);
  const TruthOptions& tr = options_.truth;
  const double scale = options_.duration_scale;
  return MakeMultiposMotion(tr, std::max(kMinMultiposRestS, tr.multipos_rest_s * scale),
                            std::max(kMinMultiposHoldS, tr.multipos_hold_s * scale),
                            Pose(Rz(kMultiposTableYawDeg), kMultiposTable),
                            StreamSeed(options_.seed, MultiposMotionStream(session)));
}

}  // namespace shct::sim
