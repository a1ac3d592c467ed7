#include "rig/rig_regression.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>

#include "models/cost_functions.h"
#include "session/session_trials.h"

namespace shct {

const RigTrialCache::Kept* RigTrialCache::Find(const std::string& file_path,
                                               const LowPassOptions& lowpass) const {
  const auto it = kept_.find(file_path);
  if (it == kept_.end() || it->second.lowpass.order != lowpass.order ||
      it->second.lowpass.cutoff_hz != lowpass.cutoff_hz)
    return nullptr;
  return &it->second;
}

namespace {

Status RequireChannels(const TrialEntry& entry,
                       const Trial& trial,
                       const std::vector<std::string>& channels) {
  for (const std::string& c : channels)
    if (!trial.Has(c))
      return InputError(entry.file_path, "missing channel column `" + c + "`");
  return Status::Ok();
}

}  // namespace

StatusOr<RigTrial> LoadRigTrial(const SessionManifest& session,
                                const TrialEntry& entry,
                                const std::vector<std::string>& channels,
                                const LowPassOptions& lowpass,
                                Warnings* warnings,
                                ProgressMeter* progress,
                                RigTrialCache* cache) {
  if (!entry.rig_description.has_value()) {
    return InputError(session.path, entry.manifest_line, 0,
                      std::string("trial ") + entry.file + " (" +
                          TrialKindName(entry.kind) + ") has no rig description");
  }
  if (const RigTrialCache::Kept* kept =
          cache ? cache->Find(entry.file_path, lowpass) : nullptr) {
    SHCT_RETURN_IF_ERROR(RequireChannels(entry, kept->trial.trial, channels));
    if (warnings)
      warnings->insert(warnings->end(), kept->warnings.begin(), kept->warnings.end());
    RigTrial out = kept->trial;
    out.entry = &entry;
    return out;
  }
  const bool keep = cache && cache->Keeps(entry.file_path);
  Warnings read_warnings;
  StatusOr<Trial> trial =
      LoadSessionTrial(session, entry, keep ? &read_warnings : warnings, progress);
  if (keep && warnings)
    warnings->insert(warnings->end(), read_warnings.begin(), read_warnings.end());
  if (!trial.ok()) return trial.status();
  SHCT_RETURN_IF_ERROR(RequireChannels(entry, *trial, channels));
  StatusOr<std::vector<RigState>> states =
      RigStatesFromTrial(*entry.rig_description, *trial, lowpass);
  if (!states.ok()) return states.status();
  RigTrial out;
  out.entry = &entry;
  out.trial = std::move(trial).value();
  out.states = std::move(states).value();
  if (keep) cache->Store(entry.file_path, {out, lowpass, std::move(read_warnings)});
  return out;
}

StatusOr<std::pair<size_t, size_t>> TrimmedRange(const Trial& trial,
                                                 double trim_s,
                                                 size_t min_frames) {
  const size_t n = trial.frames();
  const size_t trim = static_cast<size_t>(std::lround(trim_s * trial.sample_rate_hz));
  if (2 * trim + min_frames > n) {
    return InputError(trial.path,
                      "too short: " + std::to_string(n) + " frames, of which " +
                          std::to_string(trim) +
                          " are dropped at each end (filter edges), and at least " +
                          std::to_string(min_frames) + " must remain");
  }
  return std::make_pair(trim, n - trim);
}

Excitation CentredExcitation(const Eigen::MatrixXd& X) {
  const Eigen::Index m = X.rows(), k = X.cols();
  Excitation e;
  e.rms = Eigen::VectorXd::Zero(k);
  e.directions = Eigen::MatrixXd::Identity(k, k);
  if (m == 0 || k == 0) return e;
  const Eigen::RowVectorXd mean = X.colwise().mean();
  const Eigen::MatrixXd centred = X.rowwise() - mean;
  // QR first (m × k → k × k), then the SVD of R: same singular values and right
  // vectors as the SVD of the tall matrix, at O(m k²) cost.
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(centred);
  const Eigen::Index r = std::min(m, k);
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(k, k);
  R.topRows(r) = qr.matrixQR().topRows(r).triangularView<Eigen::Upper>();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeFullV);
  e.rms = svd.singularValues() / std::sqrt(static_cast<double>(m));
  e.directions = svd.matrixV();
  return e;
}

std::string DirectionText(const Eigen::VectorXd& v,
                          const std::vector<std::string>& names) {
  std::string s;
  Eigen::Index imax = 0;
  const double vmax = v.cwiseAbs().maxCoeff(&imax);
  const double sign = v[imax] < 0 ? -1.0 : 1.0;
  for (Eigen::Index j = 0; j < v.size(); ++j) {
    const double w = sign * v[j];
    if (std::abs(w) < 0.1 * vmax) continue;
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s%.2f·%s",
                  s.empty() ? (w < 0 ? "−" : "") : (w < 0 ? " − " : " + "), std::abs(w),
                  names[static_cast<size_t>(j)].c_str());
    s += buf;
  }
  return s;
}

std::string DirectionsBelow(const Excitation& ex,
                            double level,
                            const std::vector<std::string>& names,
                            const std::string& unit,
                            double scale) {
  std::string s;
  for (Eigen::Index j = 0; j < ex.rms.size(); ++j) {
    if (ex.rms[j] * scale >= level) continue;
    s += (s.empty() ? "" : "; ") + DirectionText(ex.directions.col(j), names);
    if (!unit.empty()) s += " (" + Number(ex.rms[j] * scale) + " " + unit + ")";
  }
  return s;
}

Status CheckRigRegressionOptions(const std::string& procedure,
                                 const LowPassOptions& lowpass,
                                 double edge_trim_s,
                                 size_t min_frames,
                                 double min_level,
                                 double warn_level,
                                 const std::string& min_name,
                                 const std::string& warn_name,
                                 const ChannelHealthOptions& health) {
  auto bad = [&](const std::string& what) {
    return Status::Error(procedure + " options: " + what);
  };
  const std::string shared = RigTrialOptionsProblem(lowpass, edge_trim_s, min_frames);
  if (!shared.empty()) return bad(shared);
  if (!std::isfinite(min_level) || !(min_level > 0))
    return bad(min_name + " must be > 0");
  if (!std::isfinite(warn_level) || warn_level < min_level)
    return bad(warn_name + " must be >= " + min_name);
  return health.Check();
}

const std::vector<std::string> kAxisOffsetNames = {"Sn_x", "Sn_y", "Sn_z", "O"};

std::string VectorText(const Eigen::Vector3d& v, int decimals) {
  // Components that round to zero print as 0.00, not −0.00.
  const double zero = 0.5 * std::pow(10.0, -decimals);
  Eigen::Vector3d w = v;
  for (int k = 0; k < 3; ++k)
    if (std::abs(w[k]) < zero) w[k] = 0.0;
  char buf[128];
  std::snprintf(buf, sizeof buf, "(%.*f, %.*f, %.*f)", decimals, w.x(), decimals, w.y(),
                decimals, w.z());
  return buf;
}

StatusOr<TrimmedRigTrials> LoadTrimmedRigTrials(
    const SessionManifest& session,
    const std::vector<const TrialEntry*>& entries,
    const std::vector<std::string>& channels,
    const std::vector<std::string>& checked,
    const LowPassOptions& lowpass,
    double edge_trim_s,
    size_t min_frames,
    const ChannelHealthOptions& health_options,
    ChannelHealthLog* health,
    Warnings* warnings,
    ProgressMeter* progress,
    const std::function<Status(const TrialEntry&, const Trial&)>& check,
    RigTrialCache* cache) {
  TrimmedRigTrials out;
  for (const TrialEntry* e : entries) {
    StatusOr<RigTrial> t =
        LoadRigTrial(session, *e, channels, lowpass, warnings, progress, cache);
    if (!t.ok()) return t.status();
    if (check) SHCT_RETURN_IF_ERROR(check(*e, t->trial));
    health->Add(
        CheckTrialChannels(t->trial, checked, e->file, /*moving=*/true, health_options));
    StatusOr<std::pair<size_t, size_t>> range = TrimmedRange(t->trial, edge_trim_s, 1);
    if (!range.ok()) return range.status();
    out.total += range->second - range->first;
    out.ranges.push_back(*range);
    out.trials.push_back(std::move(t).value());
  }
  if (out.total < min_frames)
    return Status::Error(TrialFiles(entries) + ": only " + std::to_string(out.total) +
                         " frames after trimming the filter edges; need " +
                         std::to_string(min_frames));
  return out;
}

std::string TrialFiles(const std::vector<const TrialEntry*>& entries) {
  std::string s;
  for (const TrialEntry* e : entries) s += (s.empty() ? "" : ", ") + e->file;
  return s;
}

StackedKinematics StackKinematics(const std::vector<RigTrial>& trials,
                                  const std::vector<std::pair<size_t, size_t>>& ranges) {
  StackedKinematics out;
  size_t total = 0;
  for (const auto& r : ranges) total += r.second - r.first;
  out.a0_minus_g.reserve(total);
  out.W.reserve(total);
  for (size_t k = 0; k < trials.size(); ++k) {
    for (size_t t = ranges[k].first; t < ranges[k].second; ++t) {
      const RigState& s = trials[k].states[t];
      out.a0_minus_g.push_back(s.a0_minus_g_in_helmet);
      out.W.push_back(AngularAccelerationMatrix(s.omega_in_helmet, s.omegadot_in_helmet));
    }
  }
  return out;
}

Eigen::VectorXd StackColumn(const std::vector<RigTrial>& trials,
                            const std::vector<std::pair<size_t, size_t>>& ranges,
                            const std::string& channel) {
  size_t total = 0;
  for (const auto& r : ranges) total += r.second - r.first;
  Eigen::VectorXd v(static_cast<Eigen::Index>(total));
  size_t row = 0;
  for (size_t k = 0; k < trials.size(); ++k) {
    const std::vector<double>& col = trials[k].trial.Column(channel);
    for (size_t t = ranges[k].first; t < ranges[k].second; ++t) v[row++] = col[t];
  }
  return v;
}

std::string RigTrialOptionsProblem(const LowPassOptions& lowpass,
                                   double edge_trim_s,
                                   size_t min_frames) {
  if (lowpass.order < 0 || !std::isfinite(lowpass.cutoff_hz) || lowpass.cutoff_hz < 0)
    return "lowpass order and cutoff_hz must be >= 0";
  if (!std::isfinite(edge_trim_s) || edge_trim_s < 0) return "edge_trim_s must be >= 0";
  if (min_frames < 4) return "min_frames must be >= 4 (four parameters per channel)";
  return "";
}

}  // namespace shct
