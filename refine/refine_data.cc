// Collecting the refinement's trials (refine/refine_data.h).
#include "refine/refine_data.h"

#include <glog/logging.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

#include "estimators/robust_statistics.h"
#include "health/rest_attitude.h"
#include "health/rest_check.h"
#include "models/geometry.h"
#include "models/rig_kinematics.h"
#include "refine/refine_noise.h"
#include "rig/dp_calibration.h"
#include "rig/rig_regression.h"
#include "session/session_trials.h"
#include "so/so_calibration.h"
#include "so/so_poses.h"

namespace shct {
namespace {

// Whether the frames of a trial of this kind enter the problem (or, rest, the noise σ).
bool KindUsed(TrialKind kind, const RefineOptions& o) {
  switch (kind) {
    case TrialKind::kRest:
      return true;  // σ and offsets, even without use_rest
    case TrialKind::kDpStatic:
      return o.use_dp_static;
    case TrialKind::kDpDynamic:
      return o.use_dp_dynamic;
    case TrialKind::kMp:
      return o.use_mp;
    case TrialKind::kSoMotion:
      return o.use_so_motion;
    default:
      return false;
  }
}

// The same recording given twice (refine.h "Trials"): one file under two entries of
// the sessions given, of the kinds whose frames are used. Files are the same when stat()
// gives the same (st_dev, st_ino) — hard links, symbolic links, "./x" and "../s/x" —
// else (a file that cannot be stat'ed: its read reports it) when their normalised
// absolute paths are equal.
Status RefuseRepeatedTrials(const std::vector<SessionManifest>& sessions,
                            const RefineOptions& options) {
  struct Seen {
    const SessionManifest* session;
    const TrialEntry* entry;
  };
  std::map<std::pair<dev_t, ino_t>, Seen> by_inode;
  std::map<std::string, Seen> by_path;
  auto describe = [](const Seen& x) {
    return std::string("trial ") + x.entry->file + " (" + TrialKindName(x.entry->kind) +
           ", session \"" + x.session->session + "\" of " +
           FormatLocation(x.session->path, x.entry->manifest_line) + ")";
  };
  for (const SessionManifest& s : sessions) {
    for (const TrialEntry& e : s.trials) {
      if (!KindUsed(e.kind, options)) continue;
      const Seen here{&s, &e};
      std::optional<Seen> before;
      struct stat st {};
      if (::stat(e.file_path.c_str(), &st) == 0) {
        auto [it, inserted] = by_inode.insert({{st.st_dev, st.st_ino}, here});
        if (!inserted) before = it->second;
      } else {
        std::error_code ec;
        std::filesystem::path p = std::filesystem::absolute(e.file_path, ec);
        const std::string key =
            (ec ? std::filesystem::path(e.file_path) : p).lexically_normal().string();
        auto [it, inserted] = by_path.insert({key, here});
        if (!inserted) before = it->second;
      }
      if (before)
        return InputError(
            s.path, e.manifest_line, 0,
            describe(here) + " is the same file as " + describe(*before) +
                ": its frames would be counted twice (every σ too small by √2); give "
                "each recording once");
    }
  }
  return Status::Ok();
}

// Appends the frames [first, last) of a rig trial; gyro voltages from `gyro_columns`
// (per gyro: the file's, or passed through MatchEncoderRateTransfer; empty for a gyro
// the trial has no column of, which then gets no rows).
void AppendRigFrames(const RigTrial& t,
                     size_t first,
                     size_t last,
                     const RefineData& data,
                     const std::vector<std::vector<double>>& gyro_columns,
                     const RigTrialJacobians* jacobians,
                     RefineTrial* out,
                     const std::vector<Eigen::Vector3d>* gyro_omega = nullptr) {
  bool gyros = false;
  for (const std::vector<double>& c : gyro_columns) gyros = gyros || !c.empty();
  for (size_t f = first; f < last; ++f) {
    if (jacobians) {
      out->frame_jacobians.push_back(jacobians->acc[f]);
      if (gyros) out->omega_jacobians.push_back(jacobians->omega[f]);
    }
    const RigState& s = t.states[f];
    AccelerometerFrame fr;
    fr.a0_minus_g = s.a0_minus_g_in_helmet;
    fr.W = AngularAccelerationMatrix(s.omega_in_helmet, s.omegadot_in_helmet);
    out->frames.push_back(fr);
    out->t_s.push_back(t.trial.Column("t")[f]);
    out->source_frame.push_back(f);
    if (gyros)
      out->omega_rad_s.push_back(gyro_omega ? (*gyro_omega)[f] : s.omega_in_helmet);
    for (size_t i = 0; i < data.accelerometers.size(); ++i)
      out->acc_v[i].push_back(t.trial.Column(data.accelerometers[i])[f]);
    for (size_t j = 0; j < gyro_columns.size(); ++j)
      if (!gyro_columns[j].empty()) out->gyro_v[j].push_back(gyro_columns[j][f]);
  }
}

RefineTrial NewTrial(int session, const TrialEntry& e, const RefineData& data) {
  RefineTrial t;
  t.session = session;
  t.entry = &e;
  t.file = e.file;
  t.kind = e.kind;
  t.acc_v.assign(data.accelerometers.size(), {});
  t.gyro_v.assign(data.gyroscopes.size(), {});
  return t;
}

// so_motion kinematics (refine.h "Kinematic input"): pose per frame from the marker
// model, then (a₀ − g) = Rᵀ(ö − g), W = Rᵀ R̈.
Status AppendSoMotion(const SessionManifest& session,
                      const TrialEntry& e,
                      const Eigen::Matrix3Xd& model,
                      const RefineOptions& options,
                      RefineData* data,
                      Warnings* warnings,
                      RefineTrial* out) {
  StatusOr<Trial> trial = LoadSessionTrial(session, e, warnings);
  if (!trial.ok()) return trial.status();
  for (ChannelFinding& f : CheckTrialChannels(*trial, data->accelerometers, e.file,
                                              /*moving=*/true, options.health))
    data->channel_health.push_back(std::move(f));
  const std::vector<std::string>& markers = session.helmet_description.markers;
  for (const std::string& m : markers)
    if (!trial->HasMarker(m)) return InputError(e.file_path, "no helmet marker " + m);
  for (const std::string& c : data->accelerometers)
    if (!trial->Has(c))
      return InputError(e.file_path, "missing channel column `" + c + "`");
  out->sample_rate_hz = trial->sample_rate_hz;
  // The SO-motion frame pipeline, calibrate-so's (so/so_poses.h MotionFrames): the
  // same frames from the same data. Refine's model reads ö and R̈ whatever
  // so.inertial_compensation says.
  so::MotionFrameRules rules = options.so.MotionFrames();
  rules.inertial_compensation = true;
  so::FrameCounts counts;
  StatusOr<std::vector<so::MotionFrame>> frames =
      so::MotionFrames(*trial, e.file_path, markers, model, rules, &counts);
  if (!frames.ok()) return frames.status();
  const Eigen::Vector3d g(0, 0, -session.gravity_mm_s2);
  const std::vector<double>& t = trial->Column("t");
  for (const so::MotionFrame& m : *frames) {
    const Eigen::Matrix3d Rt = m.world_from_helmet.R.transpose();
    AccelerometerFrame fr;
    fr.a0_minus_g = Rt * (m.acceleration.origin_mm_s2 - g);
    fr.W = Rt * m.acceleration.rotation_s2;
    out->frames.push_back(fr);
    out->up_in_helmet.push_back(Rt.col(2));
    out->t_s.push_back(t[m.frame]);
    out->source_frame.push_back(m.frame);
    for (size_t i = 0; i < data->accelerometers.size(); ++i)
      out->acc_v[i].push_back(trial->Column(data->accelerometers[i])[m.frame]);
  }
  if (warnings && so::DropsWorthAWarning(counts))
    warnings->push_back({e.file_path + ": " + so::DroppedSummary(counts)});
  return Status::Ok();
}

// The data's sessions, channels and gravity (header): the same helmet in every session,
// no session name twice, no recording twice.
Status StartData(const std::vector<SessionManifest>& sessions,
                 const RefineOptions& options,
                 RefineData* data) {
  if (sessions.empty()) return Status::Error("refine: no session given");
  data->accelerometers = sessions.front().helmet_description.accelerometers;
  data->gyroscopes = sessions.front().helmet_description.gyroscopes;
  data->gravity_mm_s2 = sessions.front().gravity_mm_s2;
  if (data->accelerometers.empty() && data->gyroscopes.empty())
    return InputError(sessions.front().helmet_path, "the helmet has no channel");
  std::map<std::string, int> names;
  for (const SessionManifest& s : sessions) {
    if (s.helmet_description.accelerometers != data->accelerometers ||
        s.helmet_description.gyroscopes != data->gyroscopes)
      return InputError(s.path, "its helmet's channels differ from those of " +
                                    sessions.front().path +
                                    " (one helmet per refinement)");
    if (++names[s.session] > 1)
      return InputError(s.path, "session \"" + s.session + "\" given twice");
    data->sessions.push_back(s.session);
  }
  return RefuseRepeatedTrials(sessions, options);
}

// Progress (RefineOptions::progress): the trials CollectRefineData reads.
class ReadProgress {
 public:
  ReadProgress(const std::vector<SessionManifest>& sessions,
               const RefineOptions& options,
               bool accelerometers)
      : meter_(options.progress) {
    if (meter_ == nullptr) return;
    size_t total = 0;
    for (const SessionManifest& s : sessions) {
      for (const TrialEntry& e : s.trials) {
        total +=
            e.kind == TrialKind::kRest ||
            (e.kind == TrialKind::kDpDynamic && options.use_dp_dynamic) ||
            (e.kind == TrialKind::kMp && options.use_mp) ||
            (e.kind == TrialKind::kDpStatic && options.use_dp_static) ||
            (e.kind == TrialKind::kSoMotion && options.use_so_motion && accelerometers);
      }
    }
    meter_->Start("reading trials", total, "trials");
  }
  // One more trial read; a cancelled meter (core/progress.h) stops the reading.
  Status Read() {
    if (meter_ != nullptr) meter_->Update(++read_);
    if (Cancelled(meter_)) return Status::Error(kCancelledMessage);
    return Status::Ok();
  }
  void Finish() {
    if (meter_ != nullptr) meter_->Finish();
  }

 private:
  ProgressMeter* meter_;
  size_t read_ = 0;
};

// The rest's attitude against RefineOptions::rest_attitude_reference (when set): its
// accelerometers among the helmet's used ones (exclusions apply), at least 3.
Status CheckRestAttitudeAgainst(const RefineOptions& options,
                                const RefineData& data,
                                const Trial& rest,
                                const Eigen::Vector3d& gravity_in_helmet,
                                const std::vector<RestChannelStats>& stats,
                                Warnings* warnings) {
  if (options.rest_attitude_reference == nullptr) return Status::Ok();
  Calibration reference = *options.rest_attitude_reference;
  reference.accelerometers.clear();
  for (const AccelerometerCalibration& a :
       options.rest_attitude_reference->accelerometers)
    if (std::find(data.accelerometers.begin(), data.accelerometers.end(), a.channel) !=
        data.accelerometers.end())
      reference.accelerometers.push_back(a);
  if (reference.accelerometers.size() < 3) return Status::Ok();
  return CheckRestAttitude(reference, rest, stats, gravity_in_helmet,
                           options.rest_check.attitude, nullptr, warnings);
}

// The rest trials of one session: their voltages per channel (rest_v, for the whitening
// σ) and, with use_rest, their frames (known attitude).
Status CollectRestTrials(const SessionManifest& session,
                         int sk,
                         const RefineOptions& options,
                         const std::vector<std::string>& channels,
                         RefineData* data,
                         std::vector<std::vector<Eigen::VectorXd>>* rest_v,
                         ReadProgress* progress,
                         Warnings* warnings) {
  const std::vector<const TrialEntry*> rests = session.TrialsOfKind(TrialKind::kRest);
  if (rests.empty())
    return InputError(session.path,
                      "no 'rest' trial (refine estimates each channel's noise σ from "
                      "it and needs it for the offsets)");
  const bool gyros = !data->gyroscopes.empty();
  for (const TrialEntry* e : rests) {
    StatusOr<Trial> trial = LoadSessionTrial(session, *e, warnings);
    if (!trial.ok()) return trial.status();
    std::vector<RestChannelStats> stats;
    SHCT_RETURN_IF_ERROR(CheckRestTrial(*trial, channels, options.rest_check, &stats));
    SHCT_RETURN_IF_ERROR(CheckRestAttitudeAgainst(options, *data, *trial,
                                                  e->gravity_in_helmet, stats, warnings));
    for (size_t c = 0; c < channels.size(); ++c) {
      if (!trial->Has(channels[c]))
        return InputError(e->file_path, "missing channel column `" + channels[c] + "`");
      const std::vector<double>& v = trial->Column(channels[c]);
      (*rest_v)[c].push_back(Eigen::Map<const Eigen::VectorXd>(
          v.data(), static_cast<Eigen::Index>(v.size())));
    }
    for (ChannelFinding& f : CheckTrialChannels(*trial, channels, e->file,
                                                /*moving=*/false, options.health))
      data->channel_health.push_back(std::move(f));
    SHCT_RETURN_IF_ERROR(progress->Read());
    if (!options.use_rest) continue;
    RefineTrial t = NewTrial(sk, *e, *data);
    t.sample_rate_hz = trial->sample_rate_hz;
    t.source_frame.resize(trial->frames());
    for (size_t f = 0; f < trial->frames(); ++f) t.source_frame[f] = f;
    AccelerometerFrame fr;
    fr.a0_minus_g = -session.gravity_mm_s2 * e->gravity_in_helmet.normalized();
    t.frames.assign(trial->frames(), fr);
    t.up_in_helmet.assign(trial->frames(), -e->gravity_in_helmet.normalized());
    t.t_s = trial->Column("t");
    if (gyros) t.omega_rad_s.assign(trial->frames(), Eigen::Vector3d::Zero());
    for (size_t i = 0; i < data->accelerometers.size(); ++i)
      t.acc_v[i] = trial->Column(data->accelerometers[i]);
    if (gyros)
      for (size_t j = 0; j < data->gyroscopes.size(); ++j)
        t.gyro_v[j] = trial->Column(data->gyroscopes[j]);
    data->trials.push_back(std::move(t));
  }
  return Status::Ok();
}

// Whether e is a rig trial the options use (mp, dp_static, dp_dynamic).
bool UsedRigTrial(const TrialEntry& e, const RefineOptions& options) {
  return (e.kind == TrialKind::kDpDynamic && options.use_dp_dynamic) ||
         (e.kind == TrialKind::kMp && options.use_mp) ||
         (e.kind == TrialKind::kDpStatic && options.use_dp_static);
}

// One rig trial (unbinned): encoder kinematics at the rig's current parameters (with
// the Jacobians of its free slots when linearised), the frames of the holds (dp_static)
// or the trimmed range (mp, dp_dynamic), the gyro voltages with the encoder rate's
// transfer function. Channel findings go to `findings` when not null.
StatusOr<RefineTrial> CollectRigTrial(const SessionManifest& session,
                                      int sk,
                                      const TrialEntry& e,
                                      const RefineOptions& options,
                                      const std::vector<RigParameters>* rigs,
                                      const RefineData& data,
                                      std::vector<ChannelFinding>* findings,
                                      Warnings* warnings,
                                      RigTrialCache* cache = nullptr) {
  const bool dyn = e.kind != TrialKind::kDpStatic;
  // Rig parameters (refine/refine.h): the kinematics at the rig's current p and their
  // Jacobians.
  const int rig = rigs ? FindRig(*rigs, e) : -1;
  const bool linearised = rig >= 0 && (*rigs)[rig].AnyFree();
  TrialEntry at_p;
  if (linearised) {
    at_p = e;
    at_p.rig_description = ApplyRigParameters((*rigs)[rig], (*rigs)[rig].p);
  }
  // Accelerometers required; gyros used where the trial has their columns
  // (refine/refine.h "Trials": mp and dp trials may hold the accelerometers only).
  // (The cache holds trials at the manifest's rig description only.)
  StatusOr<RigTrial> rt =
      LoadRigTrial(session, linearised ? at_p : e, data.accelerometers, options.lowpass,
                   warnings, /*progress=*/nullptr, linearised ? nullptr : cache);
  if (!rt.ok()) return rt.status();
  if (findings) {
    std::vector<std::string> channels = data.accelerometers;
    channels.insert(channels.end(), data.gyroscopes.begin(), data.gyroscopes.end());
    for (ChannelFinding& f : CheckTrialChannels(rt->trial, channels, e.file,
                                                /*moving=*/true, options.health))
      findings->push_back(std::move(f));
  }
  std::optional<RigTrialJacobians> jac;
  if (linearised) {
    StatusOr<RigTrialJacobians> j =
        RigKinematicJacobians((*rigs)[rig], rt->trial, options.lowpass);
    if (!j.ok()) return j.status();
    jac = std::move(j).value();
  }
  RefineTrial t = NewTrial(sk, e, data);
  if (linearised) t.rig = rig;
  const RigTrialJacobians* jp = jac ? &*jac : nullptr;
  t.sample_rate_hz = rt->trial.sample_rate_hz;
  // Gyro rows: raw voltages against the flat encoder rate (flat_gyro_rate), or the
  // voltages with the encoder rate's transfer function (refine/refine.h).
  const bool flat = options.flat_gyro_rate;
  const bool match = options.match_gyro_transfer && !flat;
  std::vector<std::vector<double>> gyro_columns;
  bool any_gyro = false;
  for (const std::string& g : data.gyroscopes) {
    if (!rt->trial.Has(g)) {
      gyro_columns.emplace_back();
      continue;
    }
    any_gyro = true;
    gyro_columns.push_back(match ? MatchEncoderRateTransfer(rt->trial.Column(g),
                                                            t.sample_rate_hz,
                                                            options.lowpass)
                                 : rt->trial.Column(g));
  }
  t.gyro_filtered = any_gyro && match;
  std::vector<Eigen::Vector3d> flat_omega;
  if (any_gyro && flat) {
    StatusOr<std::vector<Eigen::Vector3d>> w = RigRatesFromTrial(
        *(linearised ? at_p : e).rig_description, rt->trial, options.rate_lowpass);
    if (!w.ok()) return w.status();
    flat_omega = std::move(w).value();
  }
  const std::vector<Eigen::Vector3d>* gw = flat_omega.empty() ? nullptr : &flat_omega;
  if (dyn) {
    StatusOr<std::pair<size_t, size_t>> range =
        TrimmedRange(rt->trial, options.edge_trim_s, 1);
    if (!range.ok()) return range.status();
    AppendRigFrames(*rt, range->first, range->second, data, gyro_columns, jp, &t, gw);
  } else {
    const std::vector<RestHold> holds =
        DetectRestHolds(rt->states, rt->trial.sample_rate_hz, options.dp);
    for (const RestHold& h : holds)
      AppendRigFrames(*rt, h.first, h.last, data, gyro_columns, jp, &t, gw);
    if (t.frames.empty())
      return InputError(e.file_path, "no attitude held at rest (DP rest detection)");
  }
  return t;
}

// The so_motion trials of one session (accelerometers only), with the marker model of
// its so_reference trials (so/so_calibration.h HelmetMarkerModel).
Status CollectSoMotionTrials(const SessionManifest& session,
                             int sk,
                             const RefineOptions& options,
                             RefineData* data,
                             ReadProgress* progress,
                             Warnings* warnings) {
  const std::vector<const TrialEntry*> so = session.TrialsOfKind(TrialKind::kSoMotion);
  if (!options.use_so_motion || so.empty() || data->accelerometers.empty())
    return Status::Ok();
  Warnings so_warnings;  // the SO reference's reading warnings are not the refinement's
  StatusOr<Eigen::Matrix3Xd> model = HelmetMarkerModel(session, options.so, &so_warnings);
  if (!model.ok())
    return Status::Error("refine: so_motion needs the SO marker model (so_reference): " +
                         model.status().message());
  for (const TrialEntry* e : so) {
    RefineTrial t = NewTrial(sk, *e, *data);
    SHCT_RETURN_IF_ERROR(
        AppendSoMotion(session, *e, *model, options, data, warnings, &t));
    data->trials.push_back(std::move(t));
    SHCT_RETURN_IF_ERROR(progress->Read());
  }
  return Status::Ok();
}

}  // namespace

StatusOr<RefineData> CollectRefineData(const std::vector<SessionManifest>& sessions,
                                       const RefineOptions& options,
                                       Warnings* warnings) {
  return CollectRefineData(sessions, options, nullptr, warnings);
}

StatusOr<RefineData> CollectRefineData(const std::vector<SessionManifest>& sessions,
                                       const RefineOptions& options,
                                       const std::vector<RigParameters>* rigs,
                                       Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(options.Check());
  return internal::CollectRefineDataChecked(sessions, options, rigs, warnings);
}

namespace internal {

StatusOr<RefineData> CollectRefineDataChecked(
    const std::vector<SessionManifest>& sessions,
    const RefineOptions& options,
    const std::vector<RigParameters>* rigs,
    Warnings* warnings,
    RigTrialCache* start_trials) {
  RefineData data;
  SHCT_RETURN_IF_ERROR(StartData(sessions, options, &data));
  std::vector<std::string> channels = data.accelerometers;
  channels.insert(channels.end(), data.gyroscopes.begin(), data.gyroscopes.end());
  // Rest voltages per channel and rest trial (whitening σ).
  std::vector<std::vector<Eigen::VectorXd>> rest_v(channels.size());
  ReadProgress progress(sessions, options, !data.accelerometers.empty());
  for (size_t si = 0; si < sessions.size(); ++si) {
    const SessionManifest& session = sessions[si];
    const int sk = static_cast<int>(si);
    SHCT_RETURN_IF_ERROR(CollectRestTrials(session, sk, options, channels, &data, &rest_v,
                                           &progress, warnings));
    for (const TrialEntry& e : session.trials) {
      if (!UsedRigTrial(e, options)) continue;
      StatusOr<RefineTrial> t =
          CollectRigTrial(session, sk, e, options, rigs, data, &data.channel_health,
                          warnings, start_trials);
      if (!t.ok()) return t.status();
      data.trials.push_back(std::move(t).value());
      SHCT_RETURN_IF_ERROR(progress.Read());
    }
    SHCT_RETURN_IF_ERROR(
        CollectSoMotionTrials(session, sk, options, &data, &progress, warnings));
  }
  progress.Finish();
  RefineNoise noise(std::move(rest_v), data.accelerometers.size(), options.min_sigma_v);
  const std::vector<double>& sigma1 = noise.BinSigma(1);
  data.acc_sigma_v.assign(sigma1.begin(), sigma1.begin() + data.accelerometers.size());
  data.gyro_sigma_v.assign(sigma1.begin() + data.accelerometers.size(), sigma1.end());
  // Bin every trial, and set the σ of its entries.
  for (RefineTrial& t : data.trials)
    SHCT_RETURN_IF_ERROR(BinAndWhiten(options, data.gyro_sigma_v, &noise, &t));
  return data;
}

}  // namespace internal

Status RelineariseRigTrials(const std::vector<SessionManifest>& sessions,
                            const RefineOptions& options,
                            const std::vector<RigParameters>& rigs,
                            RefineData* data) {
  for (RefineTrial& old : data->trials) {
    if (old.rig < 0) continue;
    // The reading warnings were given when the data was collected.
    Warnings again;
    StatusOr<RefineTrial> t = CollectRigTrial(sessions[old.session], old.session,
                                              *old.entry, options, &rigs, *data,
                                              /*findings=*/nullptr, &again);
    if (!t.ok()) return t.status();
    CHECK_EQ(t->rig, old.rig);
    // Same file, rate and bin size: the same bins and σ.
    if (old.bin_frames > 1) *t = BinRefineTrial(*t, old.bin_frames);
    CHECK_EQ(t->frames.size(), old.frames.size());
    t->acc_sigma_v = old.acc_sigma_v;
    t->gyro_sigma_v = old.gyro_sigma_v;
    t->gyro_noise_sigma_v = old.gyro_noise_sigma_v;
    old = std::move(t).value();
  }
  return Status::Ok();
}

StatusOr<RefineTrial> RecollectRigTrial(const std::vector<SessionManifest>& sessions,
                                        const RefineOptions& options,
                                        const RefineData& data,
                                        const RefineTrial& old,
                                        const RigDescription& moved,
                                        RigTrialCache* cache) {
  TrialEntry e = *old.entry;
  e.rig_description = moved;
  Warnings again;  // the reading warnings were given when the data was collected
  StatusOr<RefineTrial> t =
      CollectRigTrial(sessions[old.session], old.session, e, options,
                      /*rigs=*/nullptr, data, /*findings=*/nullptr, &again, cache);
  if (!t.ok()) return t.status();
  if (old.bin_frames > 1) *t = BinRefineTrial(*t, old.bin_frames);
  if (t->frames.size() != old.frames.size() ||
      t->omega_rad_s.size() != old.omega_rad_s.size())
    return Status::Error(old.file + ": the moved rig description keeps other frames");
  t->entry = old.entry;
  t->acc_sigma_v = old.acc_sigma_v;
  t->gyro_sigma_v = old.gyro_sigma_v;
  t->gyro_noise_sigma_v = old.gyro_noise_sigma_v;
  t->rig = old.rig;  // the refined rig parameters' term, at the data's own p
  t->frame_jacobians = old.frame_jacobians;
  t->omega_jacobians = old.omega_jacobians;
  return t;
}

}  // namespace shct
