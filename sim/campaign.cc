#include "sim/campaign.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <system_error>
#include <utility>

#include "core/units.h"
#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "records/calibration_json.h"
#include "records/helmet_yaml.h"
#include "records/rig_yaml.h"
#include "records/session_yaml.h"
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

// Stream ids of the campaign seed for the trials' noise (sim/random.h); far from the
// small ids the helmet uses, so a campaign seed equal to the helmet seed is harmless.
uint64_t TrialStream(int session, int index) {
  return (uint64_t{1} << 40) + (static_cast<uint64_t>(session) << 16) +
         static_cast<uint64_t>(index);
}
// Stream of the multipos attitudes of a session (the truth of its motion).
uint64_t MultiposMotionStream(int session) {
  return (uint64_t{1} << 41) + static_cast<uint64_t>(session);
}
// The pose on the table before the multipos holds: upright, as the rest trial.
const Eigen::Vector3d kMultiposTable(100, 50, 900);
constexpr double kMultiposTableYawDeg = 20.0;
// Stream of the draw of impact k (0-based): apart from the trials' noise streams.
uint64_t ImpactDrawStream(int k) {
  return (uint64_t{2} << 40) + static_cast<uint64_t>(k);
}

std::string ImpactFile(int k) { return "impact_" + std::to_string(k + 1) + ".csv"; }
std::string ImpactTruthFile(int k) {
  return "impact_" + std::to_string(k + 1) + "_truth.csv";
}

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

std::string Join(const std::string& dir, const std::string& file) {
  return (std::filesystem::path(dir) / file).string();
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
  if (mounting == MpMounting::kY) {
    // Rz(90°) written exactly: {H} x along +y of the link, {H} y along −x.
    rig.mount.rotation << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  }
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

StatusOr<Campaign> Campaign::Create(const CampaignOptions& options) {
  SHCT_RETURN_IF_ERROR(options.Check());
  Campaign c;
  c.options_ = options;
  const uint64_t helmet_seed =
      options.truth.seed != 0 ? options.truth.seed : options.seed;
  c.helmet_ = MakeHelmetTruth(options.truth, helmet_seed);
  c.mp_x_ = MakeMpRig(options.truth, MpMounting::kX);
  c.mp_y_ = MakeMpRig(options.truth, MpMounting::kY);
  c.dp_ = MakeDpRig(options.truth);
  if (const auto& change = options.sensitivity_change; !change.channel.empty()) {
    double* sensitivity = nullptr;
    for (AccelerometerTruth& a : c.helmet_.accelerometers)
      if (a.channel == change.channel) sensitivity = &a.sensitivity;
    for (GyroscopeTruth& g : c.helmet_.gyroscopes)
      if (g.channel == change.channel) sensitivity = &g.sensitivity;
    if (sensitivity == nullptr)
      return Status::Error(
          "simulator options: sensitivity_change: the helmet has no "
          "channel " +
          change.channel + " (acc_1 … acc_" +
          std::to_string(c.helmet_.accelerometers.size()) + ", gyro_1 … gyro_" +
          std::to_string(c.helmet_.gyroscopes.size()) + ")");
    *sensitivity *= 1.0 + change.fraction;
  }
  c.offsets_ = MakeSessionOffsets(c.helmet_, options.sessions, options.offset_drift_v,
                                  options.seed);
  for (int s = 0; s < options.sessions; ++s)
    c.session_names_.push_back("session_" + std::to_string(s + 1));
  if (options.impact_trials > 0) {
    SensorSetup setup;
    setup.helmet = &c.helmet_;
    setup.offsets = c.offsets_.front();
    setup.gravity_mm_s2 = options.truth.gravity_mm_s2;
    for (int k = 0; k < options.impact_trials; ++k) {
      std::mt19937_64 rng(StreamSeed(options.seed, ImpactDrawStream(k)));
      c.impacts_.push_back(
          DrawImpactWithinRange(rng, options.impact, setup, options.noise));
    }
  }
  return c;
}

std::vector<ImpactTruthEntry> Campaign::ImpactTruth() const {
  std::vector<ImpactTruthEntry> out;
  for (size_t k = 0; k < impacts_.size(); ++k)
    out.push_back({ImpactFile(static_cast<int>(k)), ImpactTruthFile(static_cast<int>(k)),
                   impacts_[k], nlohmann::ordered_json::object()});
  return out;
}

std::string Campaign::SessionFolder(int session) const {
  return session == 0 ? "" : "session_" + std::to_string(session + 1) + "/";
}

std::vector<PlannedTrial> Campaign::Plan(int session) const {
  CHECK(session >= 0 && session < options_.sessions);
  const TruthOptions& tr = options_.truth;
  const double scale = options_.duration_scale;
  auto scaled = [scale](double d, double floor_s) {
    return std::max(floor_s, d * scale);
  };
  const std::string up = session == 0 ? "" : "../";
  const HelmetTruth& h = helmet_;
  // SO trials' files (sim/motion_capture.h): C3D or CSV.
  const std::string so_ext = options_.so_format == SoTrialFormat::kC3d ? ".c3d" : ".csv";
  const bool mocap = options_.so_format != SoTrialFormat::kCsv;
  const size_t mocap_k =
      mocap ? static_cast<size_t>(std::llround(tr.so_analog_rate_hz / tr.so_rate_hz)) : 1;

  std::vector<PlannedTrial> out;
  auto add = [&](TrialKind kind, const std::string& file,
                 TrialPlan plan) -> PlannedTrial& {
    PlannedTrial p;
    p.session = session;
    p.index = static_cast<int>(out.size());
    p.entry.kind = kind;
    p.entry.file = file;
    p.plan = std::move(plan);
    out.push_back(std::move(p));
    return out.back();
  };
  auto add_helmet_markers = [&h](TrialPlan* plan) {
    for (const MarkerSpec& m : h.markers)
      plan->markers.push_back(
          HelmetMarker(m.name, m.position_mm, plan->world_from_helmet));
  };

  // so_reference: the helmet still on the cross, markers only.
  {
    TrialPlan plan;
    plan.rate_hz = tr.so_rate_hz;
    plan.frames = FramesFor(scaled(tr.so_reference_s, kMinShortTrialS), tr.so_rate_hz);
    plan.sensors = false;
    plan.world_from_helmet =
        StillPose(Pose(Rz(35.0) * Rx(5.0), Eigen::Vector3d(420, -310, 1050)));
    plan.markers.push_back(HelmetMarker("CROSS_O", kCrossO, plan.world_from_helmet));
    plan.markers.push_back(HelmetMarker("CROSS_X", kCrossX, plan.world_from_helmet));
    plan.markers.push_back(HelmetMarker("CROSS_Y", kCrossY, plan.world_from_helmet));
    add_helmet_markers(&plan);
    add(TrialKind::kSoReference, "so_reference" + so_ext, std::move(plan));
  }
  // so_wand, one per site: the wand pivots about its tip at the site centre.
  for (size_t i = 0; i < h.sites.size(); ++i) {
    TrialPlan plan;
    plan.rate_hz = tr.so_rate_hz;
    plan.frames = FramesFor(scaled(tr.so_wand_s, kMinShortTrialS), tr.so_rate_hz);
    plan.sensors = false;
    plan.world_from_helmet =
        HeldPose(Pose(Rz(-20.0 + 13.0 * i) * Ry(8.0), Eigen::Vector3d(380, -250, 1000)),
                 kWandSwayMm, kWandSwayDeg);
    const PoseFunction pose = plan.world_from_helmet;
    const Eigen::Vector3d centre = h.site_centres_mm[i];
    const double tip = tr.tip_mm, length = tr.wand_length_mm;
    const double cone = tr.wand_cone_deg * kDegToRad, f = tr.wand_precession_hz;
    plan.markers.push_back(
        {"WAND_1", [=](double t) {
           return WandAt(pose(t), centre, t, tip, length, cone, f).wand_1;
         }});
    plan.markers.push_back(
        {"WAND_2", [=](double t) {
           return WandAt(pose(t), centre, t, tip, length, cone, f).wand_2;
         }});
    add_helmet_markers(&plan);
    PlannedTrial& p =
        add(TrialKind::kSoWand, "wand_" + h.sites[i].name + so_ext, std::move(plan));
    p.entry.site = h.sites[i].name;
    p.entry.tip_mm = tr.tip_mm;
  }
  // so_motion: quasi-static tumbling, markers + sensors.
  {
    const double duration = scaled(tr.so_motion_s, kMinSoMotionS);
    TrialPlan plan;
    plan.rate_hz = tr.so_rate_hz * static_cast<double>(mocap_k);  // DAQ rate if mocap
    plan.frames = mocap_k * FramesFor(duration, tr.so_rate_hz);
    plan.sensors = true;
    plan.gyros = !options_.AccelerometerOnly(session);
    plan.world_from_helmet =
        SoMotionPose(Pose(Rz(10.0), Eigen::Vector3d(50, 30, 1200)), duration,
                     tr.so_motion_yaw_rate_deg_s * kDegToRad, tr.so_motion_sway_mm);
    add_helmet_markers(&plan);
    add(TrialKind::kSoMotion, "so_motion" + so_ext, std::move(plan)).analog_per_frame =
        mocap_k;
  }
  // mp_x, mp_y.
  {
    const double duration = scaled(tr.mp_s, kMinMpS);
    for (MpMounting mounting : {MpMounting::kX, MpMounting::kY}) {
      const RigDescription& rig = mounting == MpMounting::kX ? mp_x_ : mp_y_;
      const std::string name = mounting == MpMounting::kX ? "mp_x" : "mp_y";
      AngleFunction angle;
      if (options_.mp_free_swing) {
        angle = FreeSwingAngle(tr.mp_free_swing_amplitude_deg * kDegToRad,
                               tr.mp_length_mm, tr.gravity_mm_s2);
      } else {
        MultiSine driven{0.0, {{tr.mp_amplitude_deg, tr.mp_frequency_hz, 0.0}}, 1.0};
        angle = MultiSineAngle(WithFadeAtMost(driven, duration), duration);
      }
      TrialPlan plan = RigTrialPlan(rig, {angle}, tr.rig_rate_hz, duration);
      plan.gyros = !options_.AccelerometerOnly(session);
      PlannedTrial& p = add(TrialKind::kMp, name + ".csv", std::move(plan));
      p.entry.rig = up + name + ".yaml";
      p.entry.rig_description = rig;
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
    PlannedTrial& p = add(TrialKind::kDpStatic, "dp_static.csv",
                          RigTrialPlan(dp_,
                                       {HoldAndMoveAngle(a1, hold, tr.dp_static_move_s),
                                        HoldAndMoveAngle(a2, hold, tr.dp_static_move_s)},
                                       tr.rig_rate_hz, duration));
    p.entry.rig = up + "dp.yaml";
    p.entry.rig_description = dp_;
  }
  // dp_dynamic.
  {
    PlannedTrial& p = add(TrialKind::kDpDynamic, "dp_dynamic.csv",
                          DpMotionPlan(dp_, tr.dp_dynamic, tr.rig_rate_hz,
                                       scaled(tr.dp_dynamic_s, kMinDpDynamicS)));
    p.entry.rig = up + "dp.yaml";
    p.entry.rig_description = dp_;
  }
  // rest: upright (z of {H} up), still, sensors only.
  {
    PlannedTrial& p = add(TrialKind::kRest, "rest.csv",
                          StillPlan(Pose(Rz(20.0), Eigen::Vector3d(100, 50, 900)),
                                    tr.rig_rate_hz, scaled(tr.rest_s, kMinShortTrialS)));
    p.entry.gravity_in_helmet = Eigen::Vector3d(0, 0, -1);
  }
  // dp_verify.
  {
    PlannedTrial& p = add(TrialKind::kDpVerify, "dp_verify.csv",
                          DpMotionPlan(dp_, tr.dp_verify, tr.rig_rate_hz,
                                       scaled(tr.dp_verify_s, kMinDpVerifyS)));
    p.entry.rig = up + "dp.yaml";
    p.entry.rig_description = dp_;
  }
  // multipos (after the calibration trials, so that each of them keeps its index and
  // noise stream; only session 1's impacts come after it).
  if (options_.multipos_trial) {
    PlannedTrial& p = add(TrialKind::kMultipos, "multipos.csv",
                          MultiposPlan(Multipos(session), tr.multipos_rate_hz));
    p.entry.channel_unit = "V";
  }
  // impact_1 … impact_N, session 1 only (after every other trial: the others keep
  // their manifest index, hence their noise streams).
  if (session == 0)
    for (size_t k = 0; k < impacts_.size(); ++k)
      add(TrialKind::kImpact, ImpactFile(static_cast<int>(k)),
          ImpactTrialPlan(h, impacts_[k], options_.impact));
  return out;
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

PlannedTrial Campaign::FindTrial(int session, const std::string& file) const {
  for (PlannedTrial& p : Plan(session))
    if (p.entry.file == file) return std::move(p);
  LOG(FATAL) << "the simulated campaign has no trial " << file;
  return {};
}

HelmetDescription Campaign::HelmetFile() const {
  HelmetDescription d = helmet_.Description();
  if (options_.so_format != SoTrialFormat::kCsv) {
    d.channel_labels = MotionCaptureChannelLabels(helmet_);
    d.marker_labels = MotionCaptureMarkerLabels(helmet_);
  }
  return d;
}

SessionManifest Campaign::Manifest(int session) const {
  SessionManifest m;
  m.session = session_names_.at(session);
  m.helmet = session == 0 ? "helmet.yaml" : "../helmet.yaml";
  m.helmet_description = HelmetFile();
  m.gravity_mm_s2 = options_.truth.gravity_mm_s2;
  for (const PlannedTrial& p : Plan(session)) m.trials.push_back(p.entry);
  return m;
}

SimulatedTrial Campaign::Simulate(const PlannedTrial& planned,
                                  const std::optional<NoiseOptions>& noise) const {
  SensorSetup setup;
  setup.helmet = &helmet_;
  setup.offsets = offsets_.at(planned.session);
  setup.gravity_mm_s2 = options_.truth.gravity_mm_s2;
  setup.diff_step_s = options_.truth.diff_step_s;
  SimulatedTrial out = SimulateTrial(
      planned.plan, setup, noise ? *noise : options_.noise,
      StreamSeed(options_.seed, TrialStream(planned.session, planned.index)));
  InterpolateMarkersBetweenCameraFrames(planned.analog_per_frame, &out.trial);
  out.trial.path = SessionFolder(planned.session) + planned.entry.file;
  return out;
}

Calibration Campaign::TrueCalibration() const {
  Calibration c =
      TruthCalibration(helmet_, offsets_, session_names_, options_.truth.gravity_mm_s2);
  nlohmann::ordered_json provenance;
  provenance["method"] = "simulator truth";
  provenance["seed"] = options_.seed;
  provenance["helmet_seed"] =
      options_.truth.seed != 0 ? options_.truth.seed : options_.seed;
  for (auto it = c.provenance.begin(); it != c.provenance.end(); ++it)
    if (it.key() != "method") provenance[it.key()] = it.value();
  // The trials written with sensors but without gyro columns (accelerometer_only_
  // sessions), as paths relative to the campaign folder; empty when there are none.
  nlohmann::ordered_json no_gyros = nlohmann::ordered_json::array();
  for (int s = 0; s < options_.sessions; ++s)
    for (const PlannedTrial& p : Plan(s))
      if (p.plan.sensors && !p.plan.gyros)
        no_gyros.push_back(SessionFolder(s) + p.entry.file);
  provenance["trials_without_gyro_columns"] = no_gyros;
  provenance["options"] = options_.ToJson();
  c.provenance = std::move(provenance);
  return c;
}

Calibration TrueCalibration(const CampaignOptions& options) {
  StatusOr<Campaign> campaign = Campaign::Create(options);
  CHECK(campaign.ok()) << campaign.status().message();
  return campaign->TrueCalibration();
}

Status SimulateCampaign(const CampaignOptions& options,
                        const std::string& out_dir,
                        CampaignSummary* summary,
                        ProgressMeter* progress,
                        const ImpactMetricsFunction& impact_metrics) {
  StatusOr<Campaign> created = Campaign::Create(options);
  if (!created.ok()) return created.status();
  const Campaign& campaign = *created;
  CampaignSummary local;
  CampaignSummary& sum = summary != nullptr ? *summary : local;
  sum = CampaignSummary();

  auto make_dir = [](const std::string& dir) -> Status {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return Status::Error(dir + ": cannot create folder: " + ec.message());
    return Status::Ok();
  };
  auto wrote = [&sum](const std::string& path) { sum.files_written.push_back(path); };

  SHCT_RETURN_IF_ERROR(make_dir(out_dir));
  {
    const std::string path = Join(out_dir, "helmet.yaml");
    SHCT_RETURN_IF_ERROR(WriteHelmetYaml(path, campaign.HelmetFile()));
    wrote(path);
  }
  for (const auto& [file, rig] :
       {std::pair<std::string, const RigDescription*>{"mp_x.yaml", &campaign.mp_x_rig()},
        {"mp_y.yaml", &campaign.mp_y_rig()},
        {"dp.yaml", &campaign.dp_rig()}}) {
    const std::string path = Join(out_dir, file);
    SHCT_RETURN_IF_ERROR(WriteRigYaml(path, *rig));
    wrote(path);
  }

  size_t trials_written = 0;
  std::vector<ImpactTruthEntry> impact_truth = campaign.ImpactTruth();
  size_t impacts_written = 0;
  for (const ImpactSpec& spec : campaign.impacts()) {
    ++sum.impacts;
    sum.impacts_redrawn += spec.redraws > 0;
    sum.impacts_scaled += spec.scale < 1.0;
  }
  if (progress != nullptr) {
    size_t total = 0;
    for (int s = 0; s < options.sessions; ++s) total += campaign.Plan(s).size();
    progress->Start("simulate", total, "trials");
  }
  for (int s = 0; s < options.sessions; ++s) {
    const std::string dir = Join(out_dir, campaign.SessionFolder(s));
    SHCT_RETURN_IF_ERROR(make_dir(dir));
    for (const PlannedTrial& planned : campaign.Plan(s)) {
      const SimulatedTrial sim = campaign.Simulate(planned);
      const std::string path = Join(dir, planned.entry.file);
      std::vector<std::string> comments = {
          "simulated by SHCT (sim/campaign.h): " + campaign.session_names()[s] +
              ", kind " + TrialKindName(planned.entry.kind) + ", seed " +
              std::to_string(options.seed),
          "units: t s, acc_*/gyro_* V, enc_* deg, markers mm in {0}; empty field = gap"};
      if (planned.plan.sensors && !planned.plan.gyros)
        comments.push_back(
            "accelerometers only: no gyro columns (this session's mp and so_motion "
            "trials, as labs record them)");
      if (planned.entry.kind == TrialKind::kImpact)
        comments.push_back(
            "impact: one contact pulse on a free head (sim/impact.h); truth "
            "in " +
            impact_truth.at(impacts_written).truth_file + " and impacts_truth.json");
      const TrialKind kind = planned.entry.kind;
      const bool so = kind == TrialKind::kSoReference || kind == TrialKind::kSoWand ||
                      kind == TrialKind::kSoMotion;
      if (so && options.so_format == SoTrialFormat::kC3d) {
        const HelmetDescription h = campaign.HelmetFile();
        SHCT_RETURN_IF_ERROR(
            WriteTrialC3d(path, Relabelled(sim.trial, h.channel_labels, h.marker_labels),
                          MotionCaptureWriteOptions(kind, planned.analog_per_frame)));
      } else {
        SHCT_RETURN_IF_ERROR(WriteTrialCsv(path, sim.trial, comments));
      }
      wrote(path);
      TrialSummary ts;
      ts.file = path;
      ts.kind = TrialKindName(planned.entry.kind);
      ts.frames = sim.trial.frames();
      ts.rate_hz = sim.trial.sample_rate_hz;
      ts.columns = sim.trial.names.size();
      sum.values += ts.frames * ts.columns;
      sum.trials.push_back(ts);
      if (planned.entry.kind == TrialKind::kDpVerify) {
        const std::string truth_path = Join(dir, "dp_verify_truth.csv");
        SHCT_RETURN_IF_ERROR(WriteKinematicsCsv(truth_path, sim.truth_kinematics));
        wrote(truth_path);
      }
      if (planned.entry.kind == TrialKind::kImpact) {
        ImpactTruthEntry& entry = impact_truth.at(impacts_written++);
        const std::string truth_path = Join(dir, entry.truth_file);
        SHCT_RETURN_IF_ERROR(WriteKinematicsCsv(truth_path, sim.truth_kinematics));
        wrote(truth_path);
        if (impact_metrics) entry.metrics = impact_metrics(sim.truth_kinematics);
      }
      if (progress != nullptr) progress->Update(++trials_written);
    }
    if (s == 0 && !impact_truth.empty()) {
      const std::string path = Join(dir, "impacts_truth.json");
      SHCT_RETURN_IF_ERROR(WriteImpactTruth(path, impact_truth));
      wrote(path);
    }
    // The manifest last: a folder with a session.yaml is complete.
    const std::string path = Join(dir, "session.yaml");
    SHCT_RETURN_IF_ERROR(WriteSessionYaml(path, campaign.Manifest(s)));
    wrote(path);
  }
  const std::string truth_path = Join(out_dir, "truth.json");
  SHCT_RETURN_IF_ERROR(WriteCalibrationJson(truth_path, campaign.TrueCalibration()));
  wrote(truth_path);
  if (progress != nullptr) progress->Finish();
  return Status::Ok();
}

Status SimulateMultiposSession(const CampaignOptions& options,
                               const std::string& out_dir) {
  CampaignOptions o = options;
  o.multipos_trial = true;
  StatusOr<Campaign> created = Campaign::Create(o);
  if (!created.ok()) return created.status();
  const Campaign& campaign = *created;
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return Status::Error(out_dir + ": cannot create folder: " + ec.message());
  SHCT_RETURN_IF_ERROR(
      WriteHelmetYaml(Join(out_dir, "helmet.yaml"), campaign.HelmetFile()));
  const PlannedTrial planned = campaign.FindTrial(0, "multipos.csv");
  const SimulatedTrial sim = campaign.Simulate(planned);
  SHCT_RETURN_IF_ERROR(WriteTrialCsv(
      Join(out_dir, planned.entry.file), sim.trial,
      {"simulated by SHCT (sim/campaign.h): " + campaign.session_names()[0] +
           ", kind multipos, seed " + std::to_string(o.seed),
       "units: t s, acc_*/gyro_* V"}));
  SessionManifest m = campaign.Manifest(0);
  m.trials = {planned.entry};
  SHCT_RETURN_IF_ERROR(WriteSessionYaml(Join(out_dir, "session.yaml"), m));
  return WriteCalibrationJson(Join(out_dir, "truth.json"), campaign.TrueCalibration());
}

}  // namespace shct::sim
