#include "sim/campaign.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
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

// Stream ids of the campaign seed for the trials' noise (sim/random.h); far from the
// small ids the helmet uses, so a campaign seed equal to the helmet seed is harmless.
uint64_t TrialStream(int session, int index) {
  return (uint64_t{1} << 40) + (static_cast<uint64_t>(session) << 16) +
         static_cast<uint64_t>(index);
}
// Stream of the rig descriptions' errors, g₀ and the clock (sim/campaign.h).
constexpr uint64_t kRigDescriptionStream = (uint64_t{3} << 40);
// Stream of the draw of impact k (0-based): apart from the trials' noise streams.
uint64_t ImpactDrawStream(int k) {
  return (uint64_t{2} << 40) + static_cast<uint64_t>(k);
}

// Stream of the true tip length of session s's wand.
uint64_t WandTipStream(int session) {
  return (uint64_t{3} << 40) + static_cast<uint64_t>(session);
}

std::string ImpactFile(int k) { return "impact_" + std::to_string(k + 1) + ".csv"; }
std::string ImpactTruthFile(int k) {
  return "impact_" + std::to_string(k + 1) + "_truth.csv";
}

std::string Join(const std::string& dir, const std::string& file) {
  return (std::filesystem::path(dir) / file).string();
}

}  // namespace

StatusOr<Campaign> Campaign::Create(const CampaignOptions& options) {
  SHCT_RETURN_IF_ERROR(options.Check());
  Campaign c;
  c.options_ = options;
  const uint64_t helmet_seed =
      options.truth.seed != 0 ? options.truth.seed : options.seed;
  // exact_descriptions: the elements sit at their site centres while the helmet file
  // still states element_offset_mm as their tolerance (HelmetFile); the offsets are
  // drawn all the same (times 0), so the random streams are unchanged.
  TruthOptions helmet_options = options.truth;
  if (options.exact_descriptions) helmet_options.element_offset_mm = 0.0;
  c.helmet_ = MakeHelmetTruth(helmet_options, helmet_seed);
  // The rig files (nominal and σ) and the rigs simulated (sim/campaign.h "Rig
  // descriptions"), g₀ and the clock, from their own stream.
  c.mp_x_file_ = StatedRig(MakeMpRig(options.truth, MpMounting::kX), options.noise);
  c.mp_y_file_ = StatedRig(MakeMpRig(options.truth, MpMounting::kY), options.noise);
  c.dp_file_ = StatedRig(MakeDpRig(options.truth), options.noise);
  {
    Rng rng(StreamSeed(options.seed, kRigDescriptionStream));
    c.mp_x_ = DrawTrueRig(c.mp_x_file_, &rng);
    c.mp_y_ = DrawTrueRig(c.mp_y_file_, &rng);
    c.dp_ = DrawTrueRig(c.dp_file_, &rng);
    c.gravity_mm_s2_ =
        options.truth.gravity_mm_s2 + options.noise.gravity_std_mm_s2 * rng.Gaussian();
    c.clock_error_ = 1e-6 * options.noise.sample_rate_std_ppm * rng.Gaussian();
    if (options.exact_descriptions) {  // drawn above all the same: streams unchanged
      c.mp_x_ = c.mp_x_file_;
      c.mp_y_ = c.mp_y_file_;
      c.dp_ = c.dp_file_;
      c.gravity_mm_s2_ = options.truth.gravity_mm_s2;
      c.clock_error_ = 0.0;
    }
    for (RigDescription* r : {&c.mp_x_, &c.mp_y_, &c.dp_})
      r->gravity_mm_s2 = c.gravity_mm_s2_;
  }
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
  for (int s = 0; s < options.sessions; ++s) {
    c.session_names_.push_back("session_" + std::to_string(s + 1));
    Rng rng(StreamSeed(options.seed, WandTipStream(s)));
    const double tip_error = options.truth.tip_std_mm * rng.Gaussian();
    c.true_tip_mm_.push_back(options.truth.tip_mm +
                             (options.exact_descriptions ? 0.0 : tip_error));
  }
  if (options.impact_trials > 0) {
    SensorSetup setup;
    setup.helmet = &c.helmet_;
    setup.offsets = c.offsets_.front();
    setup.gravity_mm_s2 = c.gravity_mm_s2_;
    for (int k = 0; k < options.impact_trials; ++k) {
      std::mt19937_64 rng(StreamSeed(options.seed, ImpactDrawStream(k)));
      c.impacts_.push_back(
          DrawImpactWithinRange(rng, options.impact, setup, options.noise));
    }
  }
  SHCT_RETURN_IF_ERROR(c.CheckFaults());
  return c;
}

std::vector<ImpactTruthEntry> Campaign::ImpactTruth() const {
  std::vector<ImpactTruthEntry> out;
  for (size_t k = 0; k < impacts_.size(); ++k)
    out.push_back({ImpactFile(static_cast<int>(k)), ImpactTruthFile(static_cast<int>(k)),
                   impacts_[k], nlohmann::ordered_json::object(), nullptr});
  if (!options_.faults.empty()) {
    // Each impact's own records (impacts are in session 1, at the campaign folder).
    std::map<std::string, size_t> entry_of;
    for (size_t k = 0; k < out.size(); ++k) {
      out[k].faults = nlohmann::ordered_json::array();
      entry_of[out[k].file] = k;
    }
    for (const nlohmann::ordered_json& r : FaultRecords())
      if (const auto it = entry_of.find(r["trial"].get<std::string>());
          it != entry_of.end())
        out[it->second].faults.push_back(r);
  }
  return out;
}

std::string Campaign::SessionFolder(int session) const {
  return session == 0 ? "" : "session_" + std::to_string(session + 1) + "/";
}

PlannedTrial Campaign::FindTrial(int session, const std::string& file) const {
  for (PlannedTrial& p : Plan(session))
    if (p.entry.file == file) return std::move(p);
  LOG(FATAL) << "the simulated campaign has no trial " << file;
  return {};
}

HelmetDescription Campaign::HelmetFile() const {
  HelmetDescription d = helmet_.Description();
  // What the helmet's elements were drawn with (MakeHelmetTruth: N(0, σ²) per
  // coordinate about the site centre the wand touches).
  d.element_location_tolerance_mm =
      Eigen::Vector3d::Constant(options_.truth.element_offset_mm);
  d.element_location_tolerance_is_default = false;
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
  m.gravity_mm_s2 = options_.truth.gravity_mm_s2;  // as stated (the true one: truth.json)
  m.sample_rate_std_ppm = options_.noise.sample_rate_std_ppm;
  for (const PlannedTrial& p : Plan(session)) m.trials.push_back(p.entry);
  return m;
}

SimulatedTrial Campaign::Simulate(const PlannedTrial& planned,
                                  const std::optional<NoiseOptions>& noise) const {
  SensorSetup setup;
  setup.helmet = &helmet_;
  setup.offsets = offsets_.at(planned.session);
  setup.gravity_mm_s2 = gravity_mm_s2_;
  setup.diff_step_s = options_.truth.diff_step_s;
  // One DAQ clock for every trial; the impacts keep their stated rate (their pulse is
  // closed-form in the stated time, sim/impact.h).
  if (planned.entry.kind != TrialKind::kImpact)
    setup.clock_rate_scale = 1.0 + clock_error_;
  const NoiseOptions& trial_noise = noise ? *noise : options_.noise;
  const uint64_t seed =
      StreamSeed(options_.seed, TrialStream(planned.session, planned.index));
  std::vector<ChannelFault> faults = FaultsOf(planned);
  SimulatedTrial out;
  if (faults.empty()) {
    out = SimulateTrial(planned.plan, setup, trial_noise, seed);
  } else {
    TrialPlan plan = planned.plan;
    plan.faults = std::move(faults);
    out = SimulateTrial(plan, setup, trial_noise, seed);
  }
  InterpolateMarkersBetweenCameraFrames(planned.analog_per_frame, &out.trial);
  out.trial.path = SessionFolder(planned.session) + planned.entry.file;
  return out;
}

Calibration Campaign::TrueCalibration() const {
  Calibration c = TruthCalibration(helmet_, offsets_, session_names_, gravity_mm_s2_);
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
  // The wand's tip length: as the sessions state it, and as each session's truly is.
  provenance["wand_tip_mm"] = {{"stated", options_.truth.tip_mm},
                               {"std", options_.truth.tip_std_mm},
                               {"true", true_tip_mm_}};
  // The true rigs, g₀ and clock error (sim/campaign.h "Rig descriptions").
  auto vec = [](const Eigen::Vector3d& v) {
    return nlohmann::ordered_json::array({v.x(), v.y(), v.z()});
  };
  nlohmann::ordered_json rigs = nlohmann::ordered_json::object();
  for (const auto& [file, rig] :
       {std::pair<const char*, const RigDescription*>{"mp_x.yaml", &mp_x_},
        {"mp_y.yaml", &mp_y_},
        {"dp.yaml", &dp_}}) {
    nlohmann::ordered_json joints = nlohmann::ordered_json::array();
    for (const RevoluteJoint& j : rig->joints)
      joints.push_back({{"axis", vec(j.axis)},
                        {"point_mm", vec(j.point_mm)},
                        {"encoder", j.encoder},
                        {"zero_deg", j.zero_deg}});
    nlohmann::ordered_json R = nlohmann::ordered_json::array();
    for (int r = 0; r < 3; ++r) R.push_back(vec(rig->mount.rotation.row(r).transpose()));
    rigs[file] = {{"gravity_mm_s2", rig->gravity_mm_s2},
                  {"joints", joints},
                  {"mount", {{"rotation", R}, {"origin_mm", vec(rig->mount.origin_mm)}}}};
  }
  provenance["rigs"] = rigs;
  provenance["gravity_mm_s2"] = gravity_mm_s2_;
  provenance["sample_rate_error_ppm"] = 1e6 * clock_error_;
  provenance["options"] = options_.ToJson();
  if (!options_.faults.empty()) provenance["faults"] = FaultRecords();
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
    if (ec) return Status::FileError(dir + ": cannot create folder: " + ec.message());
    return Status::Ok();
  };
  auto wrote = [&sum](const std::string& path) { sum.files_written.push_back(path); };

  SHCT_RETURN_IF_ERROR(make_dir(out_dir));
  {
    const std::string path = Join(out_dir, "helmet.yaml");
    SHCT_RETURN_IF_ERROR(WriteHelmetYaml(path, campaign.HelmetFile()));
    wrote(path);
  }
  for (const auto& [file, rig] : {std::pair<std::string, const RigDescription*>{
                                      "mp_x.yaml", &campaign.mp_x_rig_file()},
                                  {"mp_y.yaml", &campaign.mp_y_rig_file()},
                                  {"dp.yaml", &campaign.dp_rig_file()}}) {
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
      if (Cancelled(progress)) return Status::Error(kCancelledMessage);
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
  if (ec) return Status::FileError(out_dir + ": cannot create folder: " + ec.message());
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
