#include "calib/refine.h"

#include <ceres/ceres.h>
#include <glog/logging.h>
#include <sys/stat.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>

#include "calib/channel_fit.h"
#include "calib/gyro_calibration.h"
#include "calib/provenance.h"
#include "calib/rig_regression.h"
#include "calib/session_trials.h"
#include "core/units.h"
#include "estimators/normal_matrix.h"
#include "models/geometry.h"

namespace shct {
namespace {

// Solver progress (RefineOptions::progress): iterations done, cost and |gradient|.
class ProgressCallback : public ceres::IterationCallback {
 public:
  explicit ProgressCallback(ProgressMeter* meter) : meter_(meter) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& it) override {
    char note[96];
    std::snprintf(note, sizeof note, "cost %.6e  |gradient| %.3e", it.cost,
                  it.gradient_max_norm);
    meter_->SetNote(note);
    meter_->Update(static_cast<size_t>(std::max(0, it.iteration)));
    return ceres::SOLVER_CONTINUE;
  }

 private:
  ProgressMeter* meter_;
};


// Sensitivity blocks: accelerometers in µV/(mm/s²) (conditioning, cost_functions.h),
// gyros in V/(rad/s).
constexpr double kAccUnit = 1e-6;
constexpr double kGyroUnit = 1.0;

Status Bad(const std::string& what) { return Status::Error("refine options: " + what); }

double Median(std::vector<double> v) {
  CHECK(!v.empty());
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + mid));
  return m;
}

// Linear interpolation of invalid samples between valid neighbours (held at the ends).
void BridgeGaps(const std::vector<bool>& valid, std::vector<double>* x) {
  const size_t n = x->size();
  size_t last = n;
  for (size_t k = 0; k < n; ++k) {
    if (!valid[k]) continue;
    if (last == n) {
      for (size_t j = 0; j < k; ++j) (*x)[j] = (*x)[k];
    } else {
      for (size_t j = last + 1; j < k; ++j) {
        const double a = static_cast<double>(j - last) / static_cast<double>(k - last);
        (*x)[j] = (1.0 - a) * (*x)[last] + a * (*x)[k];
      }
    }
    last = k;
  }
  if (last == n) return;
  for (size_t j = last + 1; j < n; ++j) (*x)[j] = (*x)[last];
}

void Warn(Warnings* warnings, Provenance* p, const std::string& w) {
  if (p) p->AddWarning(w);
  if (warnings) warnings->push_back({w});
}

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

// The same recording given twice (header "Trials"): one file under two entries of the
// sessions given, of the kinds whose frames are used. Files are the same when stat()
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
                     RefineTrial* out) {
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
    if (gyros) out->omega_rad_s.push_back(s.omega_in_helmet);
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

// so_motion kinematics (header): pose per frame from the marker model, then
// (a₀ − g) = Rᵀ(ö − g), W = Rᵀ R̈.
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
  const size_t n = trial->frames();
  const double rate = trial->sample_rate_hz;
  out->sample_rate_hz = rate;
  const LowPassOptions& diff = options.so.differentiation;
  const Status filter_ok = diff.Check(rate);
  if (!filter_ok.ok())
    return InputError(e.file_path, "differentiation filter: " + filter_ok.message());
  std::vector<RigidTransform> pose(n);
  std::vector<bool> valid(n, false);
  size_t n_valid = 0;
  for (size_t f = 0; f < n; ++f) {
    Eigen::Matrix3Xd obs(3, markers.size());
    for (size_t k = 0; k < markers.size(); ++k) obs.col(k) = trial->Marker(markers[k], f);
    double rms = 0.0;
    std::optional<RigidTransform> T = FitRigidTransform(model, obs, &rms);
    if (T && rms <= options.so.max_fit_rms_mm) {
      pose[f] = *T;
      valid[f] = true;
      ++n_valid;
    }
  }
  if (n_valid < static_cast<size_t>(options.so.min_frames))
    return InputError(e.file_path, "only " + std::to_string(n_valid) +
                                       " frames have a good helmet pose");
  // Twelve pose signals (o, R row-major), bridged and differentiated twice.
  std::vector<std::vector<double>> dd(12);
  for (int c = 0; c < 12; ++c) {
    std::vector<double> x(n, 0.0);
    for (size_t f = 0; f < n; ++f)
      if (valid[f]) x[f] = c < 3 ? pose[f].t[c] : pose[f].R((c - 3) / 3, (c - 3) % 3);
    BridgeGaps(valid, &x);
    dd[c] = SecondDerivative(x, rate, diff);
  }
  const size_t edge =
      diff.Enabled() ? static_cast<size_t>(std::ceil(rate / diff.cutoff_hz)) : 0;
  const Eigen::Vector3d g(0, 0, -session.gravity_mm_s2);
  size_t bumps = 0;
  for (size_t f = edge; f + edge < n; ++f) {
    if (!valid[f]) continue;
    const Eigen::Vector3d odd(dd[0][f], dd[1][f], dd[2][f]);
    Eigen::Matrix3d Rdd;
    for (int c = 0; c < 9; ++c) Rdd(c / 3, c % 3) = dd[3 + c][f];
    if (odd.norm() + Rdd.norm() * options.so_inertial_radius_mm >
        options.so.max_inertial_acceleration_mm_s2) {
      ++bumps;
      continue;
    }
    const Eigen::Matrix3d Rt = pose[f].R.transpose();
    AccelerometerFrame fr;
    fr.a0_minus_g = Rt * (odd - g);
    fr.W = Rt * Rdd;
    out->frames.push_back(fr);
    out->t_s.push_back(trial->Column("t")[f]);
    out->source_frame.push_back(f);
    for (size_t i = 0; i < data->accelerometers.size(); ++i)
      out->acc_v[i].push_back(trial->Column(data->accelerometers[i])[f]);
  }
  if (bumps > n / 20)
    Warn(warnings, nullptr,
         e.file_path + ": " + std::to_string(bumps) +
             " frames dropped as bumps (inertial acceleration too large)");
  if (out->frames.size() < static_cast<size_t>(options.so.min_frames))
    return InputError(e.file_path,
                      "only " + std::to_string(out->frames.size()) + " usable frames");
  return Status::Ok();
}

}  // namespace

const char* RobustLossName(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
    case RobustLoss::kNone:
      return "none";
  }
  return "?";
}

bool ParseRobustLoss(const std::string& name, RobustLoss* loss) {
  for (RobustLoss l : {RobustLoss::kHuber, RobustLoss::kCauchy, RobustLoss::kNone}) {
    if (name == RobustLossName(l)) {
      *loss = l;
      return true;
    }
  }
  return false;
}

int AutoBinFrames(double sample_rate_hz, const LowPassOptions& filter) {
  if (!filter.Enabled() || !(sample_rate_hz > 0.0)) return 1;
  return std::max(1, static_cast<int>(std::floor(sample_rate_hz / (20.0 * filter.cutoff_hz))));
}

std::vector<std::pair<size_t, size_t>> BinRanges(const std::vector<size_t>& source_frame,
                                                 int m) {
  CHECK_GE(m, 1);
  std::vector<std::pair<size_t, size_t>> bins;
  const size_t n = source_frame.size(), mm = static_cast<size_t>(m);
  for (size_t run = 0; run < n;) {
    size_t end = run + 1;
    while (end < n && source_frame[end] == source_frame[end - 1] + 1) ++end;
    for (size_t b = run; b + mm <= end; b += mm) bins.push_back({b, b + mm});
    run = end;
  }
  return bins;
}

namespace {

// Mean of x over each bin (the generic step of BinRefineTrial).
template <typename T>
std::vector<T> BinMean(const std::vector<T>& x,
                       const std::vector<std::pair<size_t, size_t>>& bins) {
  std::vector<T> out;
  out.reserve(bins.size());
  for (const auto& [first, last] : bins) {
    T sum = x[first];
    for (size_t f = first + 1; f < last; ++f) sum = sum + x[f];
    out.push_back(sum * (1.0 / static_cast<double>(last - first)));
  }
  return out;
}

// Bin means of a struct's two members a0_minus_g and W (AccelerometerFrame and its
// rig-parameter Jacobian AccelerometerFrameJacobian).
template <typename Frame>
std::vector<Frame> BinMeanOfMembers(const std::vector<Frame>& x,
                                    const std::vector<std::pair<size_t, size_t>>& bins) {
  std::vector<decltype(Frame::a0_minus_g)> a(x.size());
  std::vector<decltype(Frame::W)> w(x.size());
  for (size_t f = 0; f < x.size(); ++f) {
    a[f] = x[f].a0_minus_g;
    w[f] = x[f].W;
  }
  a = BinMean(a, bins);
  w = BinMean(w, bins);
  std::vector<Frame> out(bins.size());
  for (size_t k = 0; k < bins.size(); ++k) {
    out[k].a0_minus_g = a[k];
    out[k].W = w[k];
  }
  return out;
}

}  // namespace

RefineTrial BinRefineTrial(const RefineTrial& t, int m) {
  CHECK_GE(m, 1);
  RefineTrial b = t;
  if (m == 1) return b;
  const std::vector<std::pair<size_t, size_t>> bins = BinRanges(t.source_frame, m);
  CHECK(t.frames.size() == t.source_frame.size());
  b.bin_frames = t.bin_frames * m;
  // Every per-frame array of RefineTrial, averaged (the models are linear in each).
  b.frames = BinMeanOfMembers(t.frames, bins);
  if (!t.omega_rad_s.empty()) b.omega_rad_s = BinMean(t.omega_rad_s, bins);
  if (!t.t_s.empty()) b.t_s = BinMean(t.t_s, bins);
  for (size_t i = 0; i < t.acc_v.size(); ++i)
    if (!t.acc_v[i].empty()) b.acc_v[i] = BinMean(t.acc_v[i], bins);
  for (size_t j = 0; j < t.gyro_v.size(); ++j)
    if (!t.gyro_v[j].empty()) b.gyro_v[j] = BinMean(t.gyro_v[j], bins);
  // The rig-parameter Jacobians (parallel to frames / omega_rad_s): exact too, the
  // mean of f(p₀) + J δp is mean f(p₀) + (mean J) δp.
  if (!t.frame_jacobians.empty()) {
    CHECK(t.frame_jacobians.size() == t.frames.size());
    b.frame_jacobians = BinMeanOfMembers(t.frame_jacobians, bins);
  }
  if (!t.omega_jacobians.empty()) b.omega_jacobians = BinMean(t.omega_jacobians, bins);
  b.source_frame.resize(bins.size());
  for (size_t k = 0; k < bins.size(); ++k) b.source_frame[k] = t.source_frame[bins[k].first];
  return b;
}

std::vector<double> MatchEncoderRateTransfer(const std::vector<double>& rate_signal,
                                             double sample_rate_hz,
                                             const LowPassOptions& lowpass) {
  const std::vector<double> y = LowPassZeroPhase(rate_signal, sample_rate_hz, lowpass);
  std::vector<double> out = y;
  for (size_t k = 1; k + 1 < y.size(); ++k)
    out[k] = (y[k - 1] + 4.0 * y[k] + y[k + 1]) / 6.0;
  return out;
}

Status RefineOptions::Check() const {
  if (!(loss_scale_sigma > 0.0) || !std::isfinite(loss_scale_sigma))
    return Bad("loss_scale_sigma must be > 0 (units of σ)");
  if (!use_rest && !use_dp_static && !use_dp_dynamic && !use_mp && !use_so_motion)
    return Bad("no trial kind selected");
  if (lowpass.order < 0 || !(lowpass.cutoff_hz >= 0.0))
    return Bad("lowpass order and cutoff_hz must be >= 0");
  if (!(edge_trim_s >= 0.0)) return Bad("edge_trim_s must be >= 0 s");
  SHCT_RETURN_IF_ERROR(dp.Check());
  SHCT_RETURN_IF_ERROR(so.Check());
  SHCT_RETURN_IF_ERROR(rig.Check());
  SHCT_RETURN_IF_ERROR(health.Check());
  if (!(so_inertial_radius_mm >= 0.0)) return Bad("so_inertial_radius_mm must be >= 0");
  SHCT_RETURN_IF_ERROR(rest_check.Check());
  if (!(min_sigma_v > 0.0)) return Bad("min_sigma_v must be > 0 V");
  if (max_iterations < 1) return Bad("max_iterations must be >= 1");
  if (num_threads < 1) return Bad("num_threads must be >= 1");
  if (bin_frames < 0) return Bad("bin_frames must be >= 0 (0 = automatic)");
  if (!(function_tolerance > 0.0) || !(parameter_tolerance > 0.0))
    return Bad("function_tolerance and parameter_tolerance must be > 0");
  if (!(min_reciprocal_condition > 0.0 && min_reciprocal_condition < 1.0))
    return Bad("min_reciprocal_condition must be in (0, 1)");
  return Status::Ok();
}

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
  if (sessions.empty()) return Status::Error("refine: no session given");
  RefineData data;
  data.accelerometers = sessions.front().helmet_description.accelerometers;
  data.gyroscopes = sessions.front().helmet_description.gyroscopes;
  data.gravity_mm_s2 = sessions.front().gravity_mm_s2;
  if (data.accelerometers.empty() && data.gyroscopes.empty())
    return InputError(sessions.front().helmet_path, "the helmet has no channel");
  std::map<std::string, int> names;
  for (const SessionManifest& s : sessions) {
    if (s.helmet_description.accelerometers != data.accelerometers ||
        s.helmet_description.gyroscopes != data.gyroscopes)
      return InputError(s.path, "its helmet's channels differ from those of " +
                                    sessions.front().path +
                                    " (one helmet per refinement)");
    if (++names[s.session] > 1)
      return InputError(s.path, "session \"" + s.session + "\" given twice");
    data.sessions.push_back(s.session);
  }
  SHCT_RETURN_IF_ERROR(RefuseRepeatedTrials(sessions, options));
  std::vector<std::string> channels = data.accelerometers;
  channels.insert(channels.end(), data.gyroscopes.begin(), data.gyroscopes.end());
  const bool gyros = !data.gyroscopes.empty();
  // Rest deviations about each trial's median, per channel and rest trial (whitening
  // σ), and the rest trials' sample rates.
  std::vector<std::vector<std::vector<double>>> rest_dev(channels.size());
  std::vector<double> rest_rate;
  // Progress: the trials this loop reads (rest, the rig trials used, so_motion).
  size_t trials_read = 0;
  const auto trial_read = [&]() {
    if (options.progress != nullptr) options.progress->Update(++trials_read);
  };
  if (options.progress != nullptr) {
    size_t total = 0;
    for (const SessionManifest& s : sessions) {
      for (const TrialEntry& e : s.trials) {
        total += e.kind == TrialKind::kRest ||
                 (e.kind == TrialKind::kDpDynamic && options.use_dp_dynamic) ||
                 (e.kind == TrialKind::kMp && options.use_mp) ||
                 (e.kind == TrialKind::kDpStatic && options.use_dp_static) ||
                 (e.kind == TrialKind::kSoMotion && options.use_so_motion &&
                  !data.accelerometers.empty());
      }
    }
    options.progress->Start("reading trials", total, "trials");
  }

  for (size_t si = 0; si < sessions.size(); ++si) {
    const SessionManifest& session = sessions[si];
    const int sk = static_cast<int>(si);
    const std::vector<const TrialEntry*> rests = session.TrialsOfKind(TrialKind::kRest);
    if (rests.empty())
      return InputError(session.path,
                        "no 'rest' trial (refine estimates each channel's noise σ from "
                        "it and needs it for the offsets)");
    for (const TrialEntry* e : rests) {
      StatusOr<Trial> trial = LoadSessionTrial(session, *e, warnings);
      if (!trial.ok()) return trial.status();
      SHCT_RETURN_IF_ERROR(CheckRestTrial(*trial, channels, options.rest_check));
      for (size_t c = 0; c < channels.size(); ++c) {
        if (!trial->Has(channels[c]))
          return InputError(e->file_path, "missing channel column `" + channels[c] + "`");
        const std::vector<double>& v = trial->Column(channels[c]);
        const double m = Median(v);
        rest_dev[c].emplace_back();
        for (double x : v) rest_dev[c].back().push_back(x - m);
      }
      rest_rate.push_back(trial->sample_rate_hz);
      for (ChannelFinding& f : CheckTrialChannels(*trial, channels, e->file,
                                                  /*moving=*/false, options.health))
        data.channel_health.push_back(std::move(f));
      trial_read();
      if (!options.use_rest) continue;
      RefineTrial t = NewTrial(sk, *e, data);
      t.sample_rate_hz = trial->sample_rate_hz;
      t.source_frame.resize(trial->frames());
      for (size_t f = 0; f < trial->frames(); ++f) t.source_frame[f] = f;
      AccelerometerFrame fr;
      fr.a0_minus_g = -session.gravity_mm_s2 * e->gravity_in_helmet.normalized();
      t.frames.assign(trial->frames(), fr);
      t.t_s = trial->Column("t");
      if (gyros) t.omega_rad_s.assign(trial->frames(), Eigen::Vector3d::Zero());
      for (size_t i = 0; i < data.accelerometers.size(); ++i)
        t.acc_v[i] = trial->Column(data.accelerometers[i]);
      if (gyros)
        for (size_t j = 0; j < data.gyroscopes.size(); ++j)
          t.gyro_v[j] = trial->Column(data.gyroscopes[j]);
      data.trials.push_back(std::move(t));
    }
    // Rig trials.
    for (const TrialEntry& e : session.trials) {
      const bool dyn = (e.kind == TrialKind::kDpDynamic && options.use_dp_dynamic) ||
                       (e.kind == TrialKind::kMp && options.use_mp);
      const bool stat = e.kind == TrialKind::kDpStatic && options.use_dp_static;
      if (!dyn && !stat) continue;
      // Rig parameters (header): the kinematics at the rig's current p and their
      // Jacobians.
      const int rig = rigs ? FindRig(*rigs, e) : -1;
      const bool linearised = rig >= 0 && (*rigs)[rig].AnyFree();
      TrialEntry at_p;
      if (linearised) {
        at_p = e;
        at_p.rig_description = ApplyRigParameters((*rigs)[rig], (*rigs)[rig].p);
      }
      // Accelerometers required; gyros used where the trial has their columns (header
      // "Trials": mp and dp trials may hold the accelerometers only).
      StatusOr<RigTrial> rt = LoadRigTrial(
          session, linearised ? at_p : e, data.accelerometers, options.lowpass, warnings);
      if (!rt.ok()) return rt.status();
      for (ChannelFinding& f : CheckTrialChannels(rt->trial, channels, e.file,
                                                  /*moving=*/true, options.health))
        data.channel_health.push_back(std::move(f));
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
      // Gyro voltages with the encoder rate's transfer function (header).
      std::vector<std::vector<double>> gyro_columns;
      bool any_gyro = false;
      for (const std::string& g : data.gyroscopes) {
        if (!rt->trial.Has(g)) {
          gyro_columns.emplace_back();
          continue;
        }
        any_gyro = true;
        gyro_columns.push_back(options.match_gyro_transfer
                                   ? MatchEncoderRateTransfer(rt->trial.Column(g),
                                                              t.sample_rate_hz,
                                                              options.lowpass)
                                   : rt->trial.Column(g));
      }
      t.gyro_filtered = any_gyro && options.match_gyro_transfer;
      if (dyn) {
        StatusOr<std::pair<size_t, size_t>> range =
            TrimmedRange(rt->trial, options.edge_trim_s, 1);
        if (!range.ok()) return range.status();
        AppendRigFrames(*rt, range->first, range->second, data, gyro_columns, jp, &t);
      } else {
        const std::vector<RestHold> holds =
            DetectRestHolds(rt->states, rt->trial.sample_rate_hz, options.dp);
        for (const RestHold& h : holds)
          AppendRigFrames(*rt, h.first, h.last, data, gyro_columns, jp, &t);
        if (t.frames.empty())
          return InputError(e.file_path, "no attitude held at rest (DP rest detection)");
      }
      data.trials.push_back(std::move(t));
      trial_read();
    }
    // SO motion.
    const std::vector<const TrialEntry*> so = session.TrialsOfKind(TrialKind::kSoMotion);
    if (options.use_so_motion && !so.empty() && !data.accelerometers.empty()) {
      Warnings so_warnings;  // the SO procedure's own are not the refinement's
      StatusOr<SoResult> so_result = CalibrateSo(session, options.so, &so_warnings);
      if (!so_result.ok())
        return Status::Error(
            "refine: so_motion needs the SO marker model (so_reference): " +
            so_result.status().message());
      const auto& mk = so_result->markers_in_helmet_mm;
      Eigen::Matrix3Xd model(3, mk.size());
      for (size_t k = 0; k < mk.size(); ++k) model.col(k) = mk[k].second;
      for (const TrialEntry* e : so) {
        RefineTrial t = NewTrial(sk, *e, data);
        SHCT_RETURN_IF_ERROR(
            AppendSoMotion(session, *e, model, options, &data, warnings, &t));
        data.trials.push_back(std::move(t));
        trial_read();
      }
    }
  }
  if (options.progress != nullptr) options.progress->Finish();
  // σ₀ = 1.4826 · MAD (the std of Gaussian noise, blind to spikes), then the plain std
  // of the deviations within 5 σ₀ (MAD alone is coarse on ADC-quantised data: it takes
  // the values of the quantisation steps; a 5σ cut removes 6e-7 of a Gaussian). Of the
  // rest deviations binned by m like the data (header "Binning").
  auto robust_sigma = [&](size_t c, int m) {
    std::vector<double> dev;
    for (const std::vector<double>& d : rest_dev[c]) {
      std::vector<size_t> idx(d.size());
      for (size_t k = 0; k < d.size(); ++k) idx[k] = k;
      for (const auto& [first, last] : BinRanges(idx, m)) {
        double sum = 0.0;
        for (size_t k = first; k < last; ++k) sum += d[k];
        dev.push_back(sum / static_cast<double>(last - first));
      }
    }
    if (dev.empty()) return options.min_sigma_v;
    std::vector<double> a(dev.size());
    for (size_t k = 0; k < a.size(); ++k) a[k] = std::abs(dev[k]);
    const double sigma0 = 1.4826 * Median(a);
    double sum = 0.0, sum2 = 0.0;
    size_t kept = 0;
    for (double d : dev) {
      if (std::abs(d) > 5.0 * sigma0) continue;
      sum += d;
      sum2 += d * d;
      ++kept;
    }
    const double mean = kept ? sum / kept : 0.0;
    const double var = kept > 1 ? (sum2 - kept * mean * mean) / (kept - 1) : 0.0;
    return std::max(options.min_sigma_v, std::sqrt(std::max(0.0, var)));
  };
  // σ of a bin of m: the channel's per-sample σ₁ times sqrt(κ/m), κ = m σ_m²/σ₁² the
  // variance ratio of bin means to white noise, pooled (mean) over the channels of one
  // sensor type (header "Whitening").
  std::map<int, std::vector<double>> sigma_by_bin;  // m → σ per channel
  auto sigma_for = [&](int m) -> const std::vector<double>& {
    auto it = sigma_by_bin.find(m);
    if (it != sigma_by_bin.end()) return it->second;
    std::vector<double> sig(channels.size());
    for (size_t c = 0; c < channels.size(); ++c) sig[c] = robust_sigma(c, 1);
    if (m > 1) {
      const size_t na_ = data.accelerometers.size();
      for (auto [first, last] : {std::make_pair<size_t, size_t>(0, size_t{na_}),
                                 std::make_pair(size_t{na_}, channels.size())}) {
        if (first == last) continue;
        double kappa = 0.0;
        for (size_t c = first; c < last; ++c) {
          const double sm = robust_sigma(c, m);
          kappa += m * sm * sm / (sig[c] * sig[c]) / static_cast<double>(last - first);
        }
        for (size_t c = first; c < last; ++c)
          sig[c] = std::max(options.min_sigma_v, sig[c] * std::sqrt(kappa / m));
      }
    }
    return sigma_by_bin[m] = sig;
  };
  const std::vector<double>& sigma1 = sigma_for(1);
  data.acc_sigma_v.assign(sigma1.begin(), sigma1.begin() + data.accelerometers.size());
  data.gyro_sigma_v.assign(sigma1.begin() + data.accelerometers.size(), sigma1.end());
  // Bin every trial, and set the σ of its entries.
  const size_t na = data.accelerometers.size();
  for (RefineTrial& t : data.trials) {
    const LowPassOptions& filter =
        t.kind == TrialKind::kSoMotion ? options.so.differentiation : options.lowpass;
    const int m =
        options.bin_frames > 0 ? options.bin_frames : AutoBinFrames(t.sample_rate_hz, filter);
    size_t rest_bins = 0;
    for (const std::vector<double>& d : rest_dev.front()) rest_bins += d.size() / m;
    if (rest_bins < 10)
      return Status::Error("refine: bins of " + std::to_string(m) +
                           " frames leave fewer than 10 bins in the rest trials to "
                           "estimate the noise σ from (bin_frames too large)");
    if (m > 1) t = BinRefineTrial(t, m);
    if (t.frames.empty())
      return InputError(t.entry->file_path, "no frame left after binning by " +
                                                std::to_string(m) + " frames");
    const std::vector<double>& sig = sigma_for(m);
    t.acc_sigma_v.assign(sig.begin(), sig.begin() + na);
    t.gyro_sigma_v.assign(sig.begin() + na, sig.end());
    t.gyro_noise_sigma_v = t.gyro_sigma_v;
    if (t.gyro_filtered && !t.omega_rad_s.empty()) {
      // The filtered noise of an entry: σ₁ · sqrt(Σₖ gₖ²), g the bin mean of the
      // impulse response of MatchEncoderRateTransfer (white per-sample noise σ₁).
      size_t half = 4 * static_cast<size_t>(m) + 4;
      if (options.lowpass.Enabled())
        half += 4 * static_cast<size_t>(ButterworthLowPass(options.lowpass.order,
                                                           options.lowpass.cutoff_hz,
                                                           t.sample_rate_hz)
                                            .PadLength());
      std::vector<double> impulse(2 * half + 1, 0.0);
      impulse[half] = 1.0;
      const std::vector<double> h =
          MatchEncoderRateTransfer(impulse, t.sample_rate_hz, options.lowpass);
      double g2 = 0.0;
      for (size_t k = 0; k + m <= h.size(); ++k) {
        double g = 0.0;
        for (int j = 0; j < m; ++j) g += h[k + j];
        g2 += (g / m) * (g / m);
      }
      for (size_t j = 0; j < t.gyro_noise_sigma_v.size(); ++j)
        t.gyro_noise_sigma_v[j] =
            std::max(options.min_sigma_v, data.gyro_sigma_v[j] * std::sqrt(g2));
    }
  }
  return data;
}

namespace {

struct AccParams {
  double s = 0.0;  // S / kAccUnit
  Eigen::Vector3d n = Eigen::Vector3d::UnitX();
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  std::vector<double> offset;  // per session
};
struct GyroParams {
  double s = 0.0;
  Eigen::Vector3d n = Eigen::Vector3d::UnitX();
  std::vector<double> offset;
};

// Offset of a channel from the rest trials of one session: median(V) − S nᵀ f_rest.
double RestOffset(const RefineData& data,
                  int session,
                  bool gyro,
                  size_t c,
                  double S,
                  const Eigen::Vector3d& n) {
  std::vector<double> o;
  for (const RefineTrial& t : data.trials) {
    if (t.session != session || t.kind != TrialKind::kRest) continue;
    if (gyro) {
      for (double v : t.gyro_v[c]) o.push_back(v);
    } else {
      for (size_t f = 0; f < t.frames.size(); ++f)
        o.push_back(t.acc_v[c][f] - S * n.dot(t.frames[f].a0_minus_g));
    }
  }
  return o.empty() ? 0.0 : Median(o);
}

// Rest trials are not in `data` when use_rest is false; then the offset starts from
// the first trial of the session (a rough start is enough: O enters linearly).
double FallbackOffset(const RefineData& data,
                      int session,
                      bool gyro,
                      size_t c,
                      double S,
                      const Eigen::Vector3d& n,
                      const Eigen::Vector3d& r) {
  std::vector<double> o;
  for (const RefineTrial& t : data.trials) {
    if (t.session != session) continue;
    for (size_t f = 0; f < t.frames.size(); ++f) {
      if (gyro) {
        if (!t.omega_rad_s.empty() && !t.gyro_v[c].empty())
          o.push_back(t.gyro_v[c][f] - S * n.dot(t.omega_rad_s[f]));
      } else {
        o.push_back(t.acc_v[c][f] - S * n.dot(SpecificForceAt(t.frames[f], r)));
      }
    }
  }
  return o.empty() ? 0.0 : Median(o);
}

// Provenance "timing_s": the phases of RefineResult::Timing, s.
nlohmann::ordered_json TimingJson(const RefineResult::Timing& t) {
  return {{"collect", t.collect}, {"init", t.init},
          {"build", t.build},     {"solve", t.solve},
          {"covariance", t.covariance}, {"total", t.total}};
}

std::string Num(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

}  // namespace

// One solve of the refinement (the whole of it without rig parameters). With `rigs`:
// one pass of the outer loop of calib/rig_parameters.h (rigs[k].delta is the solver's
// δp, reset here; the observability check runs on the first pass).
static StatusOr<RefineResult> RefinePass(const std::vector<SessionManifest>& sessions,
                                  const std::optional<Calibration>& init,
                                  const RefineOptions& options,
                                  std::vector<RigParameters>* rigs,
                                  bool first_pass,
                                  bool last_pass,
                                  Warnings* warnings) {
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  const Clock::time_point t_start = Clock::now();
  RefineResult::Timing timing;
  StatusOr<RefineData> collected = CollectRefineData(sessions, options, rigs, warnings);
  if (!collected.ok()) return collected.status();
  timing.collect = since(t_start);
  Clock::time_point t_phase = Clock::now();
  const RefineData& data = *collected;
  const size_t na = data.accelerometers.size(), ng = data.gyroscopes.size();
  const size_t ns = data.sessions.size();
  Provenance provenance("refine (joint nonlinear least squares, Ceres; SO, MP, DP, rest)",
                        ns == 1 ? &sessions.front() : nullptr);
  // Broken channels (header of RefineOptions::health): the trials' findings now, the
  // solution's below; a calibration given as init that holds marks is said once.
  ChannelHealthLog health("refine");
  health.Add(data.channel_health);
  if (init && first_pass)
    for (const std::string& line : MarkedChannelLines(*init))
      Warn(warnings, &provenance,
           "refine --init: " + line + "; used as initial values only");
  // Channels left out (calib/channel_selection.h): every session's helmet lost the same.
  if (ns > 1 && !sessions.front().helmet_description.excluded_channels.empty())
    provenance.extra()["excluded_channels"] =
        sessions.front().helmet_description.excluded_channels;

  // ---- Initial values.
  std::vector<AccParams> acc(na);
  std::vector<GyroParams> gyr(ng);
  std::optional<Calibration> dp_init, gyro_init;
  if (!init && na > 0) {
    StatusOr<DpResult> dp = CalibrateDp(sessions.front(), options.dp, warnings);
    if (!dp.ok())
      return Status::Error("refine: initial values (linear DP calibration): " +
                           dp.status().message());
    dp_init = dp->calibration;
  }
  const bool init_has_gyros = init && !init->gyroscopes.empty();
  // Gyros that no trial turns (header "Trials"): only mp and dp_dynamic frames carry
  // information on S and n (rest has ω = 0, the dp_static holds |ω| ≤ 0.5 deg/s); a
  // gyro whose column is in none of them gets at most its offsets.
  std::string turning_trials;  // "session_1: mp_x.csv, dp_dynamic.csv; session_2: ..."
  for (size_t k = 0; k < ns; ++k) {
    std::string files;
    for (const RefineTrial& t : data.trials)
      if (t.session == static_cast<int>(k) &&
          (t.kind == TrialKind::kMp || t.kind == TrialKind::kDpDynamic))
        files += (files.empty() ? "" : ", ") + t.file;
    if (!files.empty())
      turning_trials +=
          (turning_trials.empty() ? "" : "; ") + data.sessions[k] + ": " + files;
  }
  // Where the gyros' S and n were looked for, for the messages.
  const std::string looked_at =
      turning_trials.empty()
          ? "no mp or dp_dynamic trial is used, the only kinds that turn the helmet"
          : "looked at the mp and dp_dynamic trials, the only kinds that turn the "
            "helmet — " +
                turning_trials;
  std::vector<size_t> unturned;
  std::string unturned_names;
  for (size_t j = 0; j < ng; ++j) {
    bool turned = false;
    for (const RefineTrial& t : data.trials)
      turned = turned || ((t.kind == TrialKind::kMp || t.kind == TrialKind::kDpDynamic) &&
                          !t.gyro_v[j].empty());
    if (turned) continue;
    unturned.push_back(j);
    unturned_names += (unturned_names.empty() ? "" : ", ") + data.gyroscopes[j];
  }
  // The linear gyro calibration (start values without a given calibration of the
  // gyros) regresses every gyro on the dp_dynamic trials of one session: the first
  // session for which it succeeds (usually the first; a later one when the earlier
  // sessions' dp_dynamic trials hold no gyro columns). It reads the dp_dynamic trials
  // whether or not use_dp_dynamic fits them: they are only its start.
  std::string gyro_init_session;
  if (!init_has_gyros && ng > 0) {
    GyroOptions go;
    go.lowpass = options.lowpass;
    go.edge_trim_s = options.edge_trim_s;
    std::optional<Status> first_error;
    for (size_t k = 0; k < ns && !gyro_init; ++k) {
      StatusOr<GyroResult> gr = CalibrateGyro(sessions[k], go, warnings);
      if (gr.ok()) {
        gyro_init = gr->calibration;
        gyro_init_session = data.sessions[k];
      } else if (!first_error) {
        first_error = gr.status();
      }
    }
    // A gyro no trial turns and no value to hold it at: refused, rather than given a
    // number no trial supports.
    if (!gyro_init && !unturned.empty())
      return Status::Error(
          "refine: " + unturned_names +
          ": no trial that turns the helmet has their column (" + looked_at +
          "; rest and dp_static only give offsets): their sensitivity and axis cannot "
          "be calibrated; give mp or dp_dynamic trials with these columns, or --init "
          "with a calibration of the gyros (they are then held at it and reported "
          "unobservable)");
    if (!gyro_init)
      return Status::Error("refine: initial values (linear gyro calibration): " +
                           first_error->message());
  }
  const Calibration& acc_source = init ? *init : *dp_init;
  auto session_offset = [&](const Calibration& c, int k, const std::string& ch) {
    return c.SessionOffset(data.sessions[k], ch);
  };
  for (size_t i = 0; i < na; ++i) {
    const AccelerometerCalibration* a =
        acc_source.FindAccelerometer(data.accelerometers[i]);
    if (!a)
      return Status::Error("refine: the initial calibration has no accelerometer " +
                           data.accelerometers[i]);
    if (!(a->sensitivity > 0.0) || !a->position_mm.allFinite())
      return Status::Error("refine: the initial calibration of " + a->channel +
                           " has no usable sensitivity or position");
    acc[i].s = a->sensitivity / kAccUnit;
    acc[i].n = a->axis.normalized();
    acc[i].r = a->position_mm;
    acc[i].offset.resize(ns);
    for (size_t k = 0; k < ns; ++k) {
      std::optional<double> o =
          init ? session_offset(*init, static_cast<int>(k), a->channel) : std::nullopt;
      acc[i].offset[k] =
          o ? *o
          : options.use_rest
              ? RestOffset(data, static_cast<int>(k), false, i, a->sensitivity, acc[i].n)
              : FallbackOffset(data, static_cast<int>(k), false, i, a->sensitivity,
                               acc[i].n, acc[i].r);
    }
  }
  const Calibration* gyro_source = init_has_gyros ? &*init
                                   : gyro_init    ? &*gyro_init
                                                  : nullptr;
  for (size_t j = 0; j < ng; ++j) {
    const GyroscopeCalibration* g = gyro_source->FindGyroscope(data.gyroscopes[j]);
    if (!g)
      return Status::Error("refine: the initial calibration has no gyroscope " +
                           data.gyroscopes[j]);
    gyr[j].s = g->sensitivity / kGyroUnit;
    gyr[j].n = g->axis.normalized();
    gyr[j].offset.resize(ns);
    for (size_t k = 0; k < ns; ++k) {
      std::optional<double> o =
          init ? session_offset(*init, static_cast<int>(k), g->channel) : std::nullopt;
      gyr[j].offset[k] =
          o ? *o
          : options.use_rest
              ? RestOffset(data, static_cast<int>(k), true, j, g->sensitivity, gyr[j].n)
              : FallbackOffset(data, static_cast<int>(k), true, j, g->sensitivity,
                               gyr[j].n, Eigen::Vector3d::Zero());
    }
  }

  auto to_calibration = [&](bool last_session_top) {
    Calibration c;
    c.gravity_mm_s2 = data.gravity_mm_s2;
    for (size_t i = 0; i < na; ++i) {
      AccelerometerCalibration a;
      a.channel = data.accelerometers[i];
      a.sensitivity = acc[i].s * kAccUnit;
      a.axis = acc[i].n.normalized();
      a.position_mm = acc[i].r;
      a.offset = acc[i].offset[last_session_top ? ns - 1 : 0];
      c.accelerometers.push_back(a);
    }
    for (size_t j = 0; j < ng; ++j) {
      GyroscopeCalibration g;
      g.channel = data.gyroscopes[j];
      g.sensitivity = gyr[j].s * kGyroUnit;
      g.axis = gyr[j].n.normalized();
      g.offset = gyr[j].offset[ns - 1];
      c.gyroscopes.push_back(g);
    }
    if (ns > 1) {
      for (size_t k = 0; k < ns; ++k) {
        SessionOffsets so;
        so.session = data.sessions[k];
        for (size_t i = 0; i < na; ++i)
          so.channels.push_back(
              {data.accelerometers[i], {acc[i].offset[k], std::nullopt}});
        for (size_t j = 0; j < ng; ++j)
          so.channels.push_back({data.gyroscopes[j], {gyr[j].offset[k], std::nullopt}});
        c.session_offsets.push_back(so);
      }
    }
    return c;
  };
  RefineResult result;
  timing.init = since(t_phase);
  t_phase = Clock::now();
  result.initial = to_calibration(true);
  result.acc_sigma_v = data.acc_sigma_v;
  result.gyro_sigma_v = data.gyro_sigma_v;

  // ---- The problem (header "Structure and solver").
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  // Residual blocks are only added: skip the per-block bookkeeping that fast removal
  // needs.
  po.enable_fast_removal = false;
  ceres::Problem problem(po);
  std::unique_ptr<ceres::LossFunction> loss;
  switch (options.loss) {
    case RobustLoss::kHuber:
      loss = std::make_unique<ceres::HuberLoss>(options.loss_scale_sigma);
      break;
    case RobustLoss::kCauchy:
      loss = std::make_unique<ceres::CauchyLoss>(options.loss_scale_sigma);
      break;
    case RobustLoss::kNone:
      break;
  }
  std::vector<std::vector<ceres::ResidualBlockId>> acc_blocks(na), gyro_blocks(ng);
  if (rigs)
    for (RigParameters& r : *rigs) r.delta.fill(0.0);
  for (const RefineTrial& t : data.trials) {
    const int k = t.session;
    // Rig frames with rig parameters (header "Rig parameters"): the linearised costs.
    double* dp = t.rig >= 0 ? (*rigs)[t.rig].delta.data() : nullptr;
    for (size_t i = 0; i < na; ++i)
      for (size_t f = 0; f < t.frames.size(); ++f)
        acc_blocks[i].push_back(
            dp ? problem.AddResidualBlock(
                     NewAccelerometerRigCost(&t.frames[f], &t.frame_jacobians[f],
                                             t.acc_v[i][f], t.acc_sigma_v[i], kAccUnit),
                     loss.get(), &acc[i].s, acc[i].n.data(), &acc[i].offset[k],
                     acc[i].r.data(), dp)
               : problem.AddResidualBlock(
                     NewAccelerometerCost(&t.frames[f], t.acc_v[i][f],
                                          t.acc_sigma_v[i], kAccUnit),
                     loss.get(), &acc[i].s, acc[i].n.data(), &acc[i].offset[k],
                     acc[i].r.data()));
    if (t.omega_rad_s.empty()) continue;
    for (size_t j = 0; j < ng; ++j)
      for (size_t f = 0; f < t.omega_rad_s.size() && !t.gyro_v[j].empty(); ++f)
        gyro_blocks[j].push_back(
            dp ? problem.AddResidualBlock(
                     NewGyroscopeRigCost(&t.omega_rad_s[f], &t.omega_jacobians[f],
                                         t.gyro_v[j][f], t.gyro_sigma_v[j], kGyroUnit),
                     loss.get(), &gyr[j].s, gyr[j].n.data(), &gyr[j].offset[k], dp)
               : problem.AddResidualBlock(
                     NewGyroscopeCost(&t.omega_rad_s[f], t.gyro_v[j][f],
                                      t.gyro_sigma_v[j], kGyroUnit),
                     loss.get(), &gyr[j].s, gyr[j].n.data(), &gyr[j].offset[k]));
  }
  for (size_t i = 0; i < na; ++i) {
    if (acc_blocks[i].empty())
      return Status::Error("refine: no frame for " + data.accelerometers[i]);
    problem.SetManifold(acc[i].n.data(), NewAxisManifold());
  }
  for (size_t j = 0; j < ng; ++j) {
    if (gyro_blocks[j].empty())
      return Status::Error("refine: no rig or rest frame for " + data.gyroscopes[j]);
    problem.SetManifold(gyr[j].n.data(), NewAxisManifold());
  }
  // A gyro no trial turns keeps its start S and n (its offsets are still
  // solved from the rest trials); reported unobservable below.
  for (size_t j : unturned) {
    problem.SetParameterBlockConstant(&gyr[j].s);
    problem.SetParameterBlockConstant(gyr[j].n.data());
  }
  // Session offsets without a single residual (e.g. a session with only SO trials for a
  // gyro) would make the problem singular.
  for (size_t k = 0; k < ns; ++k) {
    for (size_t i = 0; i < na; ++i)
      if (!problem.HasParameterBlock(&acc[i].offset[k]))
        return Status::Error("refine: session " + data.sessions[k] +
                             " has no frame for " + data.accelerometers[i]);
    for (size_t j = 0; j < ng; ++j)
      if (!problem.HasParameterBlock(&gyr[j].offset[k]))
        return Status::Error("refine: session " + data.sessions[k] +
                             " has no rig or rest frame for " + data.gyroscopes[j]);
  }

  // Rig parameters: unobservable slots held (first pass), the rest free.
  if (rigs) {
    if (first_pass) {
      std::vector<ChannelResidualBlocks> channels;
      for (size_t i = 0; i < na; ++i) {
        ChannelResidualBlocks c{{&acc[i].s, acc[i].n.data(), acc[i].r.data()},
                                acc_blocks[i]};
        for (size_t k = 0; k < ns; ++k) c.blocks.push_back(&acc[i].offset[k]);
        channels.push_back(std::move(c));
      }
      for (size_t j = 0; j < ng; ++j) {
        ChannelResidualBlocks c{{&gyr[j].s, gyr[j].n.data()}, gyro_blocks[j]};
        for (size_t k = 0; k < ns; ++k) c.blocks.push_back(&gyr[j].offset[k]);
        channels.push_back(std::move(c));
      }
      for (const std::string& m : HoldUnobservableRigParameters(
               &problem, channels, options.rig.min_information_fraction,
               options.num_threads, rigs)) {
        result.unobservable.push_back(m);
        Warn(warnings, &provenance, "refine: " + m);
      }
    }  // later passes: the slots held on the first (Refine reports them)
    SetRigManifolds(&problem, rigs);
  }

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.num_threads = options.num_threads;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.logging_type = ceres::SILENT;
  ProgressCallback progress(options.progress);
  if (options.progress != nullptr) {
    so.callbacks.push_back(&progress);
    so.update_state_every_iteration = false;
    options.progress->Start("refine: solver", options.max_iterations, "iterations",
                            /*total_is_maximum=*/true);
  }
  ceres::Solver::Summary summary;
  timing.build = since(t_phase);
  t_phase = Clock::now();
  ceres::Solve(so, &problem, &summary);
  if (options.progress != nullptr) options.progress->Finish();
  result.solve_seconds = since(t_phase);
  timing.solve = result.solve_seconds;
  result.solver_report = summary.BriefReport();
  result.iterations = static_cast<int>(summary.iterations.size()) - 1;
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.residual_count = static_cast<size_t>(summary.num_residuals);
  if (!summary.IsSolutionUsable())
    return Status::Error("refine: the solver found no usable solution: " +
                         summary.BriefReport());
  for (AccParams& a : acc) a.n.normalize();  // on the sphere already; rounding only
  for (GyroParams& g : gyr) g.n.normalize();
  // (S, n) and (−S, −n) are the same model (header "Gauge"). A well-excited channel
  // stays at S > 0 from its start; one the trials barely excite can wander across
  // S = 0 (a gyro seeing only the residual rates of the DP holds). Report it with
  // S > 0, as the data contract requires (SPEC §5.4), before the covariance is taken.
  auto flip = [&](const std::string& channel, double* S, Eigen::Vector3d* n) {
    if (!(*S < 0.0)) return;
    *S = -*S;
    *n = -*n;
    Warn(warnings, &provenance,
         "refine: " + channel +
             ": the solve crossed S = 0 (barely excited by these trials); reported as "
             "(−S, −n), the same model");
  };
  for (size_t i = 0; i < na; ++i) flip(data.accelerometers[i], &acc[i].s, &acc[i].n);
  for (size_t j = 0; j < ng; ++j) flip(data.gyroscopes[j], &gyr[j].s, &gyr[j].n);

  // ---- Residual statistics per trial and channel.
  const double a_scale = loss ? options.loss_scale_sigma : HUGE_VAL;
  std::vector<double> acc_ss(na, 0.0), gyro_ss(ng, 0.0);
  std::vector<size_t> acc_cnt(na, 0), gyro_cnt(ng, 0);
  for (const RefineTrial& t : data.trials) {
    const int k = t.session;
    for (size_t i = 0; i < na; ++i) {
      ResidualStats st{t.file, k, data.accelerometers[i], t.frames.size(), 0, 0, 0};
      double ss = 0.0;
      for (size_t f = 0; f < t.frames.size(); ++f) {
        const double e = AccelerometerModel(acc[i].s * kAccUnit, acc[i].n,
                                            acc[i].offset[k], acc[i].r, t.frames[f]) -
                         t.acc_v[i][f];
        ss += e * e;
        if (std::abs(e) > a_scale * t.acc_sigma_v[i]) ++st.downweighted;
      }
      acc_ss[i] += ss;
      acc_cnt[i] += t.frames.size();
      st.rms_v = std::sqrt(ss / std::max<size_t>(1, t.frames.size()));
      st.rms_sigma = st.rms_v / t.acc_sigma_v[i];
      result.residuals.push_back(st);
    }
    for (size_t j = 0; j < ng && !t.omega_rad_s.empty(); ++j) {
      if (t.gyro_v[j].empty()) continue;  // no column of this gyro in the trial
      ResidualStats st{t.file, k, data.gyroscopes[j], t.omega_rad_s.size(), 0, 0, 0};
      double ss = 0.0;
      for (size_t f = 0; f < t.omega_rad_s.size(); ++f) {
        const double e = GyroscopeModel(gyr[j].s * kGyroUnit, gyr[j].n, gyr[j].offset[k],
                                        t.omega_rad_s[f]) -
                         t.gyro_v[j][f];
        ss += e * e;
        if (std::abs(e) > a_scale * t.gyro_sigma_v[j]) ++st.downweighted;
      }
      gyro_ss[j] += ss;
      gyro_cnt[j] += t.omega_rad_s.size();
      st.rms_v = std::sqrt(ss / std::max<size_t>(1, t.omega_rad_s.size()));
      st.rms_sigma = st.rms_v / t.gyro_noise_sigma_v[j];
      result.residuals.push_back(st);
    }
  }

  Calibration cal = to_calibration(true);
  {
    // Implausible channels of the solution (calib/channel_health.h), per sensor type.
    std::vector<ChannelFitSummary> af, gf;
    for (size_t i = 0; i < na; ++i)
      af.push_back({data.accelerometers[i], acc[i].s * kAccUnit,
                    std::sqrt(acc_ss[i] / std::max<size_t>(1, acc_cnt[i]))});
    for (size_t j = 0; j < ng; ++j)
      gf.push_back({data.gyroscopes[j], gyr[j].s * kGyroUnit,
                    gyro_cnt[j] ? std::sqrt(gyro_ss[j] / gyro_cnt[j])
                                : std::numeric_limits<double>::quiet_NaN()});
    health.Add(CheckFitPlausibility(af, "refined solution", "V/(mm/s²)", health.Marked(),
                                    options.health));
    health.Add(CheckFitPlausibility(gf, "refined solution", "V/(rad/s)", health.Marked(),
                                    options.health));
  }

  // ---- Covariance (header).
  // Per channel: its blocks in the order of the header, and their ambient sizes.
  struct ChannelBlocks {
    std::string channel;
    bool gyro = false;
    size_t index = 0;
    std::vector<double*> blocks;
    std::vector<int> sizes;
    std::vector<std::string> names;
    bool constant = false;
  };
  std::vector<ChannelBlocks> channel_blocks;
  for (size_t i = 0; i < na; ++i) {
    ChannelBlocks cb{data.accelerometers[i],
                     false,
                     i,
                     {&acc[i].s, acc[i].n.data(), acc[i].r.data()},
                     {1, 3, 3},
                     {"S", "n_x", "n_y", "n_z", "r_x", "r_y", "r_z"},
                     false};
    for (size_t k = 0; k < ns; ++k) {
      cb.blocks.push_back(&acc[i].offset[k]);
      cb.sizes.push_back(1);
      cb.names.push_back("O." + data.sessions[k]);
    }
    channel_blocks.push_back(cb);
  }
  for (size_t j = 0; j < ng; ++j) {
    ChannelBlocks cb{
        data.gyroscopes[j],         true, j, {&gyr[j].s, gyr[j].n.data()}, {1, 3},
        {"S", "n_x", "n_y", "n_z"}, false};
    for (size_t k = 0; k < ns; ++k) {
      cb.blocks.push_back(&gyr[j].offset[k]);
      cb.sizes.push_back(1);
      cb.names.push_back("O." + data.sessions[k]);
    }
    channel_blocks.push_back(cb);
  }
  // Rig blocks with a free slot (header "Rig parameters"): channels are correlated
  // through them, so then every pair of blocks is computed (the "joint" covariance).
  std::vector<int> rig_cov;
  if (rigs)
    for (size_t k = 0; k < rigs->size(); ++k)
      if (problem.HasParameterBlock((*rigs)[k].delta.data()) && (*rigs)[k].AnyFree())
        rig_cov.push_back(static_cast<int>(k));
  std::unique_ptr<ceres::Covariance> covariance;
  auto compute_covariance = [&]() {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::SPARSE_QR;
    co.num_threads = options.num_threads;
    co.apply_loss_function = true;
    covariance = std::make_unique<ceres::Covariance>(co);
    std::vector<std::pair<const double*, const double*>> pairs;
    if (!rig_cov.empty()) {
      std::vector<const double*> all;
      for (const ChannelBlocks& cb : channel_blocks)
        if (!cb.constant) all.insert(all.end(), cb.blocks.begin(), cb.blocks.end());
      for (int k : rig_cov) all.push_back((*rigs)[k].delta.data());
      for (size_t a = 0; a < all.size(); ++a)
        for (size_t b = a; b < all.size(); ++b) pairs.push_back({all[a], all[b]});
    }
    for (const ChannelBlocks& cb : channel_blocks) {
      if (cb.constant || !rig_cov.empty()) continue;
      for (size_t a = 0; a < cb.blocks.size(); ++a)
        for (size_t b = a; b < cb.blocks.size(); ++b)
          pairs.push_back({cb.blocks[a], cb.blocks[b]});
    }
    return !pairs.empty() && covariance->Compute(pairs, &problem);
  };
  // Whitened normal matrix JᵀJ of one channel in its tangent coordinates (loss applied,
  // as ceres::Covariance uses it); false if the evaluation fails.
  auto normal_matrix = [&](const ChannelBlocks& cb, Eigen::MatrixXd* JtJ) {
    return NormalMatrix(&problem, cb.blocks,
                        cb.gyro ? gyro_blocks[cb.index] : acc_blocks[cb.index],
                        /*apply_loss=*/true, options.num_threads, JtJ);
  };
  // Tangent names: S, n_t1, n_t2, (r_x, r_y, r_z), O.*
  auto tangent_names = [&](const ChannelBlocks& cb) {
    std::vector<std::string> tnames = {"S", "n_t1", "n_t2"};
    if (!cb.gyro) tnames.insert(tnames.end(), {"r_x", "r_y", "r_z"});
    for (size_t k = 0; k < ns; ++k) tnames.push_back("O." + data.sessions[k]);
    return tnames;
  };
  // The weak directions of a normal matrix, for the message: the weakest, and every
  // other below min_reciprocal_condition or 10⁻⁶ of the largest eigenvalue (10⁻³ in
  // singular value: known 1000× worse than a well-posed parameter is as good as not
  // known), so that a channel with several (r_x, r_y, r_z) has them all named.
  auto weak_directions = [&](const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>& eig,
                             const std::vector<std::string>& tnames) {
    const double lmax = eig.eigenvalues().maxCoeff();
    const double below = std::max(options.min_reciprocal_condition, 1e-6) * lmax;
    std::string weak;
    for (Eigen::Index k = 0; k < eig.eigenvalues().size(); ++k) {
      if (k > 0 && !(eig.eigenvalues()[k] < below)) break;
      weak +=
          (weak.empty() ? "" : "; ") + DirectionText(eig.eigenvectors().col(k), tnames);
    }
    return weak;
  };
  auto hold = [&](ChannelBlocks* cb, const std::string& why) {
    const std::string msg = cb->channel + ": not observable by these trials (" + why +
                            "); held constant for the covariance, no std reported";
    result.unobservable.push_back(msg);
    Warn(warnings, &provenance, "refine: " + msg);
    cb->constant = true;
    for (double* b : cb->blocks) problem.SetParameterBlockConstant(b);
  };
  for (size_t j : unturned)
    hold(&channel_blocks[na + j],
         "no trial that turns the helmet has its column: " + looked_at +
             "; weakest 1.00·S; 1.00·n_t1; 1.00·n_t2, S and n kept at the " +
             (init_has_gyros ? std::string("given calibration's")
                             : "linear gyro calibration's (" + gyro_init_session + ")"));
  t_phase = Clock::now();
  // A pass whose rig update is far from converged is followed by another: its
  // covariance would be thrown away (calib/rig_parameters.h).
  if (options.compute_covariance &&
      !(rigs && !last_pass && RigUpdateIsLarge(*rigs, options.rig))) {
    if (options.progress != nullptr) options.progress->Start("refine: covariance", 0, "");
    result.covariance_computed = compute_covariance();
    if (!result.covariance_computed) {
      // Rank check per channel: column-scaled whitened normal matrix in tangent space.
      // A channel may have several weak directions (a gyro that never turns: S, n_t1
      // and n_t2); all are named.
      for (ChannelBlocks& cb : channel_blocks) {
        if (cb.constant) continue;  // held already (a gyro no trial turns)
        Eigen::MatrixXd JtJ;
        if (!normal_matrix(cb, &JtJ)) continue;
        const Eigen::VectorXd d =
            JtJ.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
        const Eigen::MatrixXd scaled = d.asDiagonal() * JtJ * d.asDiagonal();
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
        const double lmax = eig.eigenvalues().maxCoeff();
        const double rcond = lmax > 0 ? eig.eigenvalues()[0] / lmax : 0.0;
        if (rcond >= options.min_reciprocal_condition) continue;
        hold(&cb, "rcond " + Num(rcond) + "; weakest " +
                      weak_directions(eig, tangent_names(cb)));
      }
      if (!result.unobservable.empty()) result.covariance_computed = compute_covariance();
      if (!result.covariance_computed) {
        // ceres::Covariance (SuiteSparseQR) drops a column whose remaining norm is
        // below 20 (m + n) ε times the LARGEST column norm of the whole Jacobian: a
        // test that is not column-scaled, so a channel whose Jacobian is small next to
        // other channels' (a gyro's S and n when ω ≈ 0) fails it while passing the
        // scaled check above, and makes the joint computation fail for every channel.
        // Find those channels one at a time (each alone free, the others constant;
        // channels share no parameter, so this is the same test on that channel's
        // columns), hold them, and recompute for the rest.
        std::vector<double*> made_constant;
        for (ChannelBlocks& cb : channel_blocks)
          for (double* b : cb.blocks)
            if (!problem.IsParameterBlockConstant(b)) {
              problem.SetParameterBlockConstant(b);
              made_constant.push_back(b);
            }
        std::vector<ChannelBlocks*> failed;
        for (ChannelBlocks& cb : channel_blocks) {
          if (cb.constant) continue;
          for (double* b : cb.blocks) problem.SetParameterBlockVariable(b);
          ceres::Covariance::Options co;
          co.algorithm_type = ceres::SPARSE_QR;
          co.num_threads = options.num_threads;
          co.apply_loss_function = true;
          ceres::Covariance alone(co);
          std::vector<std::pair<const double*, const double*>> pairs;
          for (size_t a = 0; a < cb.blocks.size(); ++a)
            for (size_t b = a; b < cb.blocks.size(); ++b)
              pairs.push_back({cb.blocks[a], cb.blocks[b]});
          if (!alone.Compute(pairs, &problem)) failed.push_back(&cb);
          for (double* b : cb.blocks) problem.SetParameterBlockConstant(b);
        }
        for (double* b : made_constant) problem.SetParameterBlockVariable(b);
        for (ChannelBlocks* cb : failed) {
          // Name its weak directions in the solve's own units (what the QR sees).
          std::string why = "ceres::Covariance rank-deficient on this channel's columns";
          Eigen::MatrixXd JtJ;
          if (normal_matrix(*cb, &JtJ)) {
            Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(JtJ);
            const double lmax = eig.eigenvalues().maxCoeff();
            why += "; unscaled rcond " +
                   Num(lmax > 0 ? eig.eigenvalues()[0] / lmax : 0.0) + "; weakest " +
                   weak_directions(eig, tangent_names(*cb));
          }
          hold(cb, why);
        }
        if (!failed.empty()) result.covariance_computed = compute_covariance();
      }
      if (!result.covariance_computed)
        Warn(warnings, &provenance,
             "refine: ceres::Covariance failed; no std or covariance reported");
    }
    if (options.progress != nullptr) options.progress->Finish();
  }
  timing.covariance = since(t_phase);
  if (result.covariance_computed) {
    nlohmann::ordered_json cov_json;
    cov_json["format"] = "shct-covariance/1";
    cov_json["ordering"] =
        "per channel: accelerometers [S (V/(mm/s^2)), n_x, n_y, n_z, r_x, r_y, r_z "
        "(mm), O.<session> (V) ...], gyroscopes [S (V/(rad/s)), n_x, n_y, n_z, "
        "O.<session> (V) ...]; n in ambient coordinates (tangent covariance lifted by "
        "the sphere's Plus Jacobian, rank 2)";
    cov_json["cross_channel"] =
        rig_cov.empty()
            ? "zero (channels share no parameter)"
            : "non-zero: channels are correlated through the shared rig parameters; the "
              "full covariance of every free parameter is \"joint\" (ordering in "
              "joint.parameters), the per-channel blocks are its marginals";
    cov_json["sessions"] = data.sessions;
    nlohmann::ordered_json per_channel = nlohmann::ordered_json::object();
    for (const ChannelBlocks& cb : channel_blocks) {
      if (cb.constant) continue;
      int dim = 0;
      for (int s : cb.sizes) dim += s;
      std::vector<const double*> cblocks(cb.blocks.begin(), cb.blocks.end());
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(dim, dim);
      if (!covariance->GetCovarianceMatrix(cblocks, C.data())) continue;
      const double unit = cb.gyro ? kGyroUnit : kAccUnit;
      C.row(0) *= unit;
      C.col(0) *= unit;
      // std.axis_deg (SPEC §5.4) is the rms angle. Ceres' SphereManifold<3> tangent
      // coordinate δ turns the axis by |δ|/2 (x ⊞ δ = [sin(|δ|/2) δ/|δ|, cos(|δ|/2)]
      // reflected onto x), so its tangent covariance is 4× that of the angle; the
      // ambient block of the unit axis is the angle's own (a small turn by α moves n by
      // α), and its trace equals that of the 2×2 covariance in an orthonormal tangent
      // basis of angles.
      const double axis_deg =
          std::sqrt(std::max(0.0, C.block<3, 3>(1, 1).trace())) * kRadToDeg;
      const int o0 = cb.gyro ? 4 : 7;
      nlohmann::ordered_json m = nlohmann::ordered_json::array();
      for (int a = 0; a < dim; ++a) {
        nlohmann::ordered_json row = nlohmann::ordered_json::array();
        for (int b = 0; b < dim; ++b) row.push_back(C(a, b));
        m.push_back(row);
      }
      per_channel[cb.channel] = {{"parameters", cb.names}, {"matrix", m}};
      auto sd = [&](int k) { return std::sqrt(std::max(0.0, C(k, k))); };
      if (!cb.gyro) {
        AccelerometerStd s;
        s.sensitivity = sd(0);
        s.axis_deg = axis_deg;
        s.position_mm = Eigen::Vector3d(sd(4), sd(5), sd(6));
        s.offset = sd(o0 + static_cast<int>(ns) - 1);
        cal.accelerometers[cb.index].std = s;
      } else {
        GyroscopeStd s;
        s.sensitivity = sd(0);
        s.axis_deg = axis_deg;
        s.offset = sd(o0 + static_cast<int>(ns) - 1);
        cal.gyroscopes[cb.index].std = s;
      }
      if (ns > 1) {
        const size_t ch = cb.gyro ? na + cb.index : cb.index;
        for (size_t k = 0; k < ns; ++k)
          cal.session_offsets[k].channels[ch].second.std = sd(o0 + static_cast<int>(k));
      }
    }
    cov_json["channels"] = per_channel;
    if (!rig_cov.empty()) {
      // The joint covariance (header "Rig parameters"): channels, then rigs.
      std::vector<const double*> jb;
      std::vector<std::string> jnames;
      std::vector<bool> keep;
      std::vector<int> s_index;  // coordinate of each channel's S
      std::vector<double> s_unit;
      for (const ChannelBlocks& cb : channel_blocks) {
        if (cb.constant) continue;
        s_index.push_back(static_cast<int>(jnames.size()));
        s_unit.push_back(cb.gyro ? kGyroUnit : kAccUnit);
        jb.insert(jb.end(), cb.blocks.begin(), cb.blocks.end());
        for (const std::string& n : cb.names) {
          jnames.push_back(cb.channel + "." + n);
          keep.push_back(true);
        }
      }
      const int rig0 = static_cast<int>(jnames.size());
      for (int k : rig_cov) {
        jb.push_back((*rigs)[k].delta.data());
        for (int q = 0; q < kMaxRigParameters; ++q) {
          jnames.push_back((*rigs)[k].name + "." + RigSlotName(q));
          keep.push_back((*rigs)[k].Free(q));
        }
      }
      const int dim = static_cast<int>(jnames.size());
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(dim, dim);
      if (covariance->GetCovarianceMatrix(jb, C.data())) {
        for (size_t c = 0; c < s_index.size(); ++c) {
          C.row(s_index[c]) *= s_unit[c];
          C.col(s_index[c]) *= s_unit[c];
        }
        auto matrix_json = [&](const std::vector<int>& idx) {
          nlohmann::ordered_json m = nlohmann::ordered_json::array();
          for (int a : idx) {
            nlohmann::ordered_json row = nlohmann::ordered_json::array();
            for (int b : idx) row.push_back(C(a, b));
            m.push_back(row);
          }
          return m;
        };
        std::vector<int> idx;
        std::vector<std::string> names;
        for (int a = 0; a < dim; ++a)
          if (keep[a]) {
            idx.push_back(a);
            names.push_back(jnames[a]);
          }
        nlohmann::ordered_json rig_json = nlohmann::ordered_json::object();
        for (size_t q = 0; q < rig_cov.size(); ++q) {
          RigParameters& r = (*rigs)[rig_cov[q]];
          const int o = rig0 + static_cast<int>(q) * kMaxRigParameters;
          r.covariance = C.block<kMaxRigParameters, kMaxRigParameters>(o, o);
          r.has_covariance = true;
          std::vector<int> ridx;
          std::vector<std::string> rnames;
          for (int a = 0; a < kMaxRigParameters; ++a)
            if (r.Free(a)) {
              ridx.push_back(o + a);
              rnames.push_back(RigSlotName(a));
            }
          rig_json[r.name] = {{"parameters", rnames}, {"matrix", matrix_json(ridx)}};
        }
        cov_json["rig_parameters"] = rig_json;
        cov_json["joint"] = {{"parameters", names}, {"matrix", matrix_json(idx)}};
      }
    }
    cal.covariance = cov_json;
  }

  // ---- Provenance.
  // File frames used (bins × frames per bin).
  for (const RefineTrial& t : data.trials)
    provenance.AddTrial(*t.entry, t.frames.size() * static_cast<size_t>(t.bin_frames));
  for (size_t i = 0; i < na; ++i)
    provenance.AddResidualRms(data.accelerometers[i],
                              std::sqrt(acc_ss[i] / std::max<size_t>(1, acc_cnt[i])));
  for (size_t j = 0; j < ng; ++j)
    provenance.AddResidualRms(data.gyroscopes[j],
                              std::sqrt(gyro_ss[j] / std::max<size_t>(1, gyro_cnt[j])));
  nlohmann::ordered_json& x = provenance.extra();
  x["sessions"] = data.sessions;
  nlohmann::ordered_json sigma = nlohmann::ordered_json::object();
  for (size_t i = 0; i < na; ++i) sigma[data.accelerometers[i]] = data.acc_sigma_v[i];
  for (size_t j = 0; j < ng; ++j) sigma[data.gyroscopes[j]] = data.gyro_sigma_v[j];
  x["noise_sigma_v"] = sigma;
  x["noise_sigma_method"] =
      "per file frame: std within 5 sigma0 of the rest trials' voltages about each "
      "trial's median, sigma0 = 1.4826 * median absolute deviation; residuals are "
      "whitened by the same statistic of the rest voltages binned like the data";
  x["loss"] = {{"type", RobustLossName(options.loss)},
               {"scale_sigma", options.loss_scale_sigma}};
  nlohmann::ordered_json per_trial = nlohmann::ordered_json::array();
  for (const ResidualStats& st : result.residuals)
    per_trial.push_back({{"file", st.file},
                         {"session", data.sessions[st.session]},
                         {"channel", st.channel},
                         {"residuals", st.residuals},
                         {"rms_v", st.rms_v},
                         {"rms_sigma", st.rms_sigma},
                         {"downweighted", st.downweighted}});
  x["residuals_per_trial"] = per_trial;
  x["solver"] = {{"linear_solver", "SPARSE_NORMAL_CHOLESKY"},
                 {"num_threads", options.num_threads},
                 {"iterations", result.iterations},
                 {"initial_cost", result.initial_cost},
                 {"final_cost", result.final_cost},
                 {"residuals", result.residual_count},
                 {"termination", summary.message},
                 {"seconds", result.solve_seconds}};
  x["initialisation"] =
      init ? (init_has_gyros || ng == 0
                  ? std::string("given calibration")
                  : "given calibration; gyros: linear gyro calibration (" +
                        gyro_init_session + ")")
           : "linear DP (first session) + gyro (" +
                 (ng > 0 ? gyro_init_session : std::string("no gyros")) +
                 "), offsets from the rest trials";
  x["covariance"] = result.covariance_computed
                        ? "ceres::Covariance SPARSE_QR, loss applied"
                        : "not computed";
  x["unobservable"] = result.unobservable;
  x["filter"] = {{"order", options.lowpass.order},
                 {"cutoff_hz", options.lowpass.cutoff_hz},
                 {"edge_trim_s", options.edge_trim_s}};
  x["gyro_rig_voltages"] =
      options.match_gyro_transfer
          ? "passed through the encoder rate's transfer function (the encoder "
            "low-pass, then Simpson [1,4,1]/6)"
          : "unfiltered";
  nlohmann::ordered_json bins = nlohmann::ordered_json::object();
  std::map<std::string, int> kind_bins;
  std::vector<std::string> kind_order;
  for (const RefineTrial& t : data.trials) {
    bins[t.file] = t.bin_frames;
    const std::string kind = TrialKindName(t.kind);
    if (!kind_bins.count(kind)) kind_order.push_back(kind);
    kind_bins[kind] = t.bin_frames;
  }
  for (const std::string& k : kind_order) {
    if (!result.binning.empty()) result.binning += ", ";
    result.binning += k + " " + std::to_string(kind_bins[k]);
  }
  x["binning"] = {{"bin_frames_option", options.bin_frames},
                  {"rule",
                   options.bin_frames > 0
                       ? "fixed by the option"
                       : "automatic: largest m with rate / m >= 20 * cut-off of the "
                         "trial's kinematics filter (1 if unfiltered)"},
                  {"frames_per_residual", bins}};
  timing.total = since(t_start);
  result.timing = timing;
  x["timing_s"] = TimingJson(timing);
  health.Apply(&cal, &provenance, warnings);
  cal.provenance = provenance.ToJson();
  result.calibration = std::move(cal);
  return result;
}

StatusOr<RefineResult> Refine(const std::vector<SessionManifest>& sessions,
                              const std::optional<Calibration>& init,
                              const RefineOptions& options,
                              Warnings* warnings) {
  if (!options.rig.Any()) return RefinePass(sessions, init, options, nullptr, true, true, warnings);
  // The outer loop of calib/rig_parameters.h.
  SHCT_RETURN_IF_ERROR(options.Check());
  StatusOr<std::vector<RigParameters>> collected =
      CollectRigParameters(sessions, options.use_mp, options.use_dp_static,
                           options.use_dp_dynamic, options.rig);
  if (!collected.ok()) return collected.status();
  std::vector<RigParameters> rigs = std::move(collected).value();
  std::optional<Calibration> start = init;
  std::vector<std::string> warning_texts, rig_messages;
  std::optional<RefineResult> result;
  std::optional<Calibration> first_initial;
  nlohmann::ordered_json first_initialisation, first_warnings;
  bool converged = false;
  int passes = 0;
  RefineResult::Timing timing;
  while (passes < options.rig.max_passes && !converged) {
    Warnings w;
    StatusOr<RefineResult> r = RefinePass(sessions, start, options, &rigs, passes == 0,
                                          passes + 1 == options.rig.max_passes, &w);
    if (!r.ok()) return r.status();
    for (const Warning& x : w)  // each pass re-reads the trials: keep one of each
      if (std::find(warning_texts.begin(), warning_texts.end(), x.message) ==
          warning_texts.end())
        warning_texts.push_back(x.message);
    if (passes == 0) {
      rig_messages = r->unobservable;
      first_initial = r->initial;
      first_initialisation = r->calibration.provenance["initialisation"];
      first_warnings = r->calibration.provenance["warnings"];
    }
    converged = true;
    for (RigParameters& rig : rigs) {
      for (int k = 0; k < kMaxRigParameters; ++k) {
        const double tol = RigSlotIsAngle(k) ? options.rig.angle_tolerance_deg
                                             : options.rig.length_tolerance_mm;
        const double sd = rig.Free(k) && rig.has_covariance
                              ? std::sqrt(std::max(0.0, rig.covariance(k, k)))
                              : 0.0;
        if (std::abs(rig.delta[k]) >= std::max(tol, options.rig.relative_tolerance * sd))
          converged = false;
        rig.p[k] += rig.delta[k];
        rig.delta[k] = 0.0;
      }
    }
    ++passes;
    start = r->calibration;
    timing.collect += r->timing.collect;
    timing.init += r->timing.init;
    timing.build += r->timing.build;
    timing.solve += r->timing.solve;
    timing.covariance += r->timing.covariance;
    timing.total += r->timing.total;
    result = std::move(r).value();
  }
  RefineResult& out = *result;
  // Every pass's time (the calibration's other figures are the last pass's).
  out.timing = timing;
  out.calibration.provenance["timing_s"] = TimingJson(timing);
  out.initial = *first_initial;
  if (passes > 1) {  // the rig slots held on the first pass, then this pass's own
    std::vector<std::string> u = rig_messages;
    for (const std::string& m : out.unobservable)
      if (std::find(u.begin(), u.end(), m) == u.end()) u.push_back(m);
    out.unobservable = u;
  }
  nlohmann::ordered_json& prov = out.calibration.provenance;
  if (!converged) {
    const std::string w = "refine: rig parameters not converged after " +
                          std::to_string(passes) +
                          " passes (the last update exceeds the tolerance)";
    warning_texts.push_back(w);
    prov["warnings"].push_back(w);
  }
  if (passes > 1)  // the first pass's (initialisation, held slots) and the last's
    for (const auto& w : first_warnings)
      if (std::find(prov["warnings"].begin(), prov["warnings"].end(), w) ==
          prov["warnings"].end())
        prov["warnings"].push_back(w);
  prov["unobservable"] = out.unobservable;
  prov["initialisation"] = first_initialisation;
  nlohmann::ordered_json sel = nlohmann::ordered_json::array();
  if (options.rig.encoder_zeros) sel.push_back("encoder_zeros");
  if (options.rig.mount_rotation) sel.push_back("mount_rotation");
  if (options.rig.mount_origin) sel.push_back("mount_origin");
  if (options.rig.dp_slider) sel.push_back("dp_slider");
  nlohmann::ordered_json rj = nlohmann::ordered_json::array();
  for (const RigParameters& rig : rigs) {
    const RigDescription refined = ApplyRigParameters(rig, rig.p);
    nlohmann::ordered_json params = nlohmann::ordered_json::object();
    nlohmann::ordered_json held = nlohmann::ordered_json::array();
    for (int k = 0; k < kMaxRigParameters; ++k) {
      if (!rig.selected[k]) continue;
      const double nominal = RigSlotNominal(rig, k);
      nlohmann::ordered_json e = {{"nominal", nominal},
                                  {"refined", nominal + rig.p[k]},
                                  {"correction", rig.p[k]}};
      if (rig.Free(k) && rig.has_covariance)
        e["std"] = std::sqrt(std::max(0.0, rig.covariance(k, k)));
      else
        e["std"] = nullptr;
      if (rig.held[k]) held.push_back(RigSlotName(k));
      params[RigSlotName(k)] = e;
    }
    nlohmann::ordered_json one = {{"rig", rig.name}, {"path", rig.path}, {"parameters", params}};
    if (options.rig.mount_rotation) {
      nlohmann::ordered_json m = nlohmann::ordered_json::array();
      for (int a = 0; a < 3; ++a)
        m.push_back({refined.mount.rotation(a, 0), refined.mount.rotation(a, 1),
                     refined.mount.rotation(a, 2)});
      one["mount_rotation"] = m;
    }
    one["held"] = held;
    rj.push_back(one);
  }
  prov["rig_parameters"] = {{"selected", sel},
                            {"passes", passes},
                            {"converged", converged},
                            {"rigs", rj}};
  out.rigs = rigs;
  out.rig_passes = passes;
  out.rig_converged = converged;
  if (warnings)
    for (const std::string& m : warning_texts) warnings->push_back({m});
  return std::move(out);
}

std::string FormatRefineReport(const RefineResult& r) {
  std::ostringstream s;
  s << "refine: " << r.solver_report << "\n";
  s << "  " << r.residual_count << " residuals, " << r.iterations << " iterations, "
    << Num(r.solve_seconds) << " s; cost " << Num(r.initial_cost) << " -> "
    << Num(r.final_cost) << "\n";
  const RefineResult::Timing& tm = r.timing;
  s << "  time (s): collect " << Num(tm.collect) << ", init " << Num(tm.init)
    << ", build " << Num(tm.build) << ", solve " << Num(tm.solve) << ", covariance "
    << Num(tm.covariance) << ", total " << Num(tm.total) << "\n";
  s << "  file frames per residual: " << r.binning << "\n";
  s << "  noise σ per sample from the rest trials (mV):";
  const Calibration& c = r.calibration;
  for (size_t i = 0; i < r.acc_sigma_v.size(); ++i)
    s << " " << c.accelerometers[i].channel << " " << Num(1e3 * r.acc_sigma_v[i]);
  for (size_t j = 0; j < r.gyro_sigma_v.size(); ++j)
    s << " " << c.gyroscopes[j].channel << " " << Num(1e3 * r.gyro_sigma_v[j]);
  s << "\n  residuals per trial (rms over channels, σ units; down-weighted):\n";
  std::map<std::pair<int, std::string>, std::tuple<double, size_t, size_t>> per_trial;
  std::vector<std::pair<int, std::string>> order;
  for (const ResidualStats& st : r.residuals) {
    auto key = std::make_pair(st.session, st.file);
    if (!per_trial.count(key)) order.push_back(key);
    auto& [ss, n, dw] = per_trial[key];
    ss += st.rms_sigma * st.rms_sigma;
    ++n;
    dw += st.downweighted;
  }
  for (const auto& key : order) {
    const auto& [ss, n, dw] = per_trial[key];
    char line[256];
    std::snprintf(line, sizeof line, "    session %d %-20s %.3f σ  %zu down-weighted\n",
                  key.first + 1, key.second.c_str(), std::sqrt(ss / n), dw);
    s << line;
  }
  if (!r.rigs.empty()) {
    s << "  rig parameters (" << r.rig_passes << " passes"
      << (r.rig_converged ? "" : ", NOT converged") << "): correction ± σ\n";
    for (const RigParameters& rig : r.rigs) {
      s << "    " << rig.name << ":";
      for (int k = 0; k < kMaxRigParameters; ++k) {
        if (!rig.selected[k]) continue;
        s << " " << RigSlotName(k) << " " << Num(rig.p[k]);
        if (rig.Free(k) && rig.has_covariance)
          s << " ± " << Num(std::sqrt(std::max(0.0, rig.covariance(k, k))));
        else if (rig.held[k])
          s << " (held)";
      }
      s << "\n";
    }
  }
  for (const std::string& u : r.unobservable) s << "  UNOBSERVABLE " << u << "\n";
  if (!r.covariance_computed) s << "  no covariance\n";
  return s.str();
}

}  // namespace shct
