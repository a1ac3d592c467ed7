#include "rig/rig_regression.h"

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "core/uncertainty_budget.h"
#include "core/units.h"
#include "models/cost_functions.h"
#include "models/geometry.h"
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
  if (cache && cache->KeepsRead()) {
    const Trial* read = cache->FindRead(entry.file_path);
    if (read == nullptr) {
      StatusOr<Trial> t = LoadSessionTrial(session, entry, warnings, progress);
      if (!t.ok()) return t.status();
      cache->StoreRead(entry.file_path, std::move(t).value());
      read = cache->FindRead(entry.file_path);
    }
    SHCT_RETURN_IF_ERROR(RequireChannels(entry, *read, channels));
    StatusOr<std::vector<RigState>> states =
        RigStatesFromTrial(*entry.rig_description, *read, lowpass);
    if (!states.ok()) return states.status();
    RigTrial out;
    out.entry = &entry;
    out.trial = *read;
    out.states = std::move(states).value();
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

// ---- The rig description's part of the uncertainty budget (header) ------------------

namespace shct {
namespace {

// One deterministic parameter of the description: its component, a label for the
// provenance, its σ, and how to move it by a signed step (in its own unit).
struct RigParameter {
  const char* component;
  std::string label;
  double sigma;
  std::function<void(RigRefitInput*, double)> move;
  bool moves_rates = true;  // false: ω_H does not depend on it (points, origin, g₀)
  // Which RigBudgetOptions::skip_* leaves it out (kOther: none).
  enum Kind { kOther, kZero, kMountRotation, kMountOrigin, kPoint } kind = kOther;
};

// The trials that share one rig file (one set of parameters).
struct RigGroup {
  std::string name;            // the rig file as the manifest names it
  std::vector<size_t> trials;  // indices into the procedure's trials
};

// The rig file of a trial: resolved, else as the manifest names it (an in-memory
// manifest), else the description's own path, else the trial (a rig of its own).
std::string RigKey(const RigTrial& t) { return RigFileKey(*t.entry); }

Trial EncoderColumns(const Trial& trial, const RigDescription& rig) {
  Trial e;
  e.path = trial.path;
  e.sample_rate_hz = trial.sample_rate_hz;
  e.timing = trial.timing;
  for (const RevoluteJoint& j : rig.joints)
    if (trial.Has(j.encoder)) e.SetColumn(j.encoder, trial.Column(j.encoder));
  return e;
}

// Two unit vectors ⟂ u (and to each other).
std::pair<Eigen::Vector3d, Eigen::Vector3d> Tangents(const Eigen::Vector3d& u) {
  const Eigen::Vector3d n = u.normalized();
  const Eigen::Vector3d seed =
      std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = (seed - seed.dot(n) * n).normalized();
  return {e1, n.cross(e1)};
}

std::vector<RigParameter> RigParameters(const std::vector<RigGroup>& groups,
                                        const RigRefitInput& nominal,
                                        double sample_rate_std_ppm,
                                        const std::string& time_base_label) {
  std::vector<RigParameter> out;
  double gravity_std = 0.0;
  for (const RigGroup& g : groups) {
    const RigDescription& rig = nominal.rigs[g.trials.front()];
    gravity_std = std::max(gravity_std, rig.gravity_std_mm_s2);
    const std::vector<size_t> members = g.trials;
    for (size_t j = 0; j < rig.joints.size(); ++j) {
      const RevoluteJoint& joint = rig.joints[j];
      const std::string jl = g.name + " joint " + std::to_string(j + 1);
      if (joint.axis_std_deg > 0) {
        const auto [e1, e2] = Tangents(joint.axis);
        for (int k = 0; k < 2; ++k) {
          const Eigen::Vector3d e = k == 0 ? e1 : e2;
          out.push_back({budget::kRigGeometry, jl + " axis tilt " + std::to_string(k + 1),
                         joint.axis_std_deg,
                         [members, j, e](RigRefitInput* in, double d) {
                           for (size_t t : members) {
                             Eigen::Vector3d& u = in->rigs[t].joints[j].axis;
                             u = RotationAboutAxis(e, d * kDegToRad) * u;
                           }
                         }});
        }
      }
      if (joint.point_std_mm > 0) {
        for (int c = 0; c < 3; ++c)
          out.push_back({budget::kRigGeometry, jl + " point " + "xyz"[c],
                         joint.point_std_mm,
                         [members, j, c](RigRefitInput* in, double d) {
                           for (size_t t : members)
                             in->rigs[t].joints[j].point_mm[c] += d;
                         },
                         /*moves_rates=*/false});
        for (int c = 0; c < 3; ++c) out[out.size() - 1 - c].kind = RigParameter::kPoint;
      }
      if (joint.zero_std_deg > 0) {
        out.push_back({budget::kEncoderZero, jl + " zero", joint.zero_std_deg,
                       [members, j](RigRefitInput* in, double d) {
                         for (size_t t : members) in->rigs[t].joints[j].zero_deg += d;
                       }});
        out.back().kind = RigParameter::kZero;
      }
    }
    if (rig.mount.rotation_std_deg > 0) {
      for (int c = 0; c < 3; ++c) {
        out.push_back(
            {budget::kRigGeometry, g.name + " mount rotation " + std::string(1, "xyz"[c]),
             rig.mount.rotation_std_deg, [members, c](RigRefitInput* in, double d) {
               for (size_t t : members) {
                 Eigen::Matrix3d& R = in->rigs[t].mount.rotation;
                 R = RotationAboutAxis(Eigen::Vector3d::Unit(c), d * kDegToRad) * R;
               }
             }});
        out.back().kind = RigParameter::kMountRotation;
      }
    }
    if (rig.mount.origin_std_mm > 0) {
      for (int c = 0; c < 3; ++c) {
        out.push_back({budget::kRigGeometry,
                       g.name + " mount origin " + std::string(1, "xyz"[c]),
                       rig.mount.origin_std_mm,
                       [members, c](RigRefitInput* in, double d) {
                         for (size_t t : members) in->rigs[t].mount.origin_mm[c] += d;
                       },
                       /*moves_rates=*/false});
        out.back().kind = RigParameter::kMountOrigin;
      }
    }
  }
  if (gravity_std > 0) {
    out.push_back({budget::kGravity, "g0", gravity_std,
                   [](RigRefitInput* in, double d) {
                     for (RigDescription& r : in->rigs) r.gravity_mm_s2 += d;
                   },
                   /*moves_rates=*/false});
  }
  if (sample_rate_std_ppm > 0) {
    out.push_back({budget::kTimeBase, time_base_label, sample_rate_std_ppm,
                   [](RigRefitInput* in, double d) {
                     for (Trial& e : in->encoders) e.sample_rate_hz *= 1.0 + d * 1e-6;
                   }});
  }
  return out;
}

// Per channel (by name) and quantity, the sum of squared effects of one component.
struct Effects {
  std::map<std::string, std::map<std::string, std::map<std::string, double>>> v2;
  void Add(const std::string& ch,
           const std::string& q,
           const std::string& comp,
           double effect) {
    v2[ch][q][comp] += effect * effect;
  }
};

const RigChannelEstimate* FindEstimate(const std::vector<RigChannelEstimate>& e,
                                       const std::string& channel) {
  for (const RigChannelEstimate& x : e)
    if (x.channel == channel) return &x;
  return nullptr;
}

// The differences a − b of every channel both estimate, times `scale` (½ for a central
// pair; 1/√M for a draw against its base, so that the squares sum to the mean square),
// into `effects` under `component`.
void AddDifferences(const std::vector<RigChannelEstimate>& a,
                    const std::vector<RigChannelEstimate>& b,
                    const std::string& component,
                    double scale,
                    Effects* effects) {
  for (const RigChannelEstimate& x : a) {
    const RigChannelEstimate* y = FindEstimate(b, x.channel);
    if (y == nullptr) continue;
    effects->Add(x.channel, budget::kSensitivity, component,
                 scale * (x.sensitivity - y->sensitivity));
    effects->Add(x.channel, budget::kAxisDeg, component,
                 scale * AngleBetweenDeg(x.axis, y->axis));
    effects->Add(x.channel, budget::kOffset, component, scale * (x.offset - y->offset));
    if (x.has_position && y->has_position)
      for (int c = 0; c < 3; ++c)
        effects->Add(x.channel, budget::kPositionMm[c], component,
                     scale * (x.position_mm[c] - y->position_mm[c]));
  }
}

// The cross-channel mode of parameter `p` (core/calibration.h CalibrationMode): every
// channel of `cal` with a std that both re-fits estimate, (E₊ − E₋)/2 of S, n, O and
// (fitted) r, unless all of them are exactly 0. A mode of the same name already in
// `cal` gets the channels it lacks; one that lists no channel is not written.
void AddMode(const std::vector<RigChannelEstimate>& plus,
             const std::vector<RigChannelEstimate>& minus,
             const RigParameter& p,
             Calibration* cal) {
  auto it = std::find_if(cal->modes.begin(), cal->modes.end(),
                         [&](const CalibrationMode& m) { return m.name == p.label; });
  if (it == cal->modes.end()) {
    cal->modes.push_back({p.label, p.component, {}});
    it = cal->modes.end() - 1;
  }
  for (const RigChannelEstimate& x : plus) {
    const RigChannelEstimate* y = FindEstimate(minus, x.channel);
    if (y == nullptr || it->Find(x.channel) != nullptr) continue;
    const AccelerometerCalibration* a = cal->FindAccelerometer(x.channel);
    const GyroscopeCalibration* g = cal->FindGyroscope(x.channel);
    if (!((a && a->std) || (g && g->std))) continue;
    ChannelModeDelta d;
    d.sensitivity = 0.5 * (x.sensitivity - y->sensitivity);
    d.axis = 0.5 * (x.axis.normalized() - y->axis.normalized());
    d.offset = 0.5 * (x.offset - y->offset);
    if (x.has_position && y->has_position)
      d.position_mm = 0.5 * (x.position_mm - y->position_mm);
    // A channel the parameter does not move at all (e.g. the time base on DP's static
    // S and axis, and no position) is not listed; a mode that moves none is not written.
    if (d.sensitivity == 0.0 && d.offset == 0.0 && d.axis.isZero(0.0) &&
        d.position_mm.isZero(0.0))
      continue;
    it->channels.emplace_back(x.channel, d);
  }
  if (it->channels.empty()) cal->modes.erase(it);
}

// The calibration's std as the statistical component of a new budget.
std::vector<ChannelBudget> StatisticalBudgets(const Calibration& cal,
                                              const std::vector<RigChannelEstimate>& e) {
  std::vector<ChannelBudget> out;
  for (const AccelerometerCalibration& a : cal.accelerometers) {
    if (!a.std) continue;
    const RigChannelEstimate* x = FindEstimate(e, a.channel);
    out.push_back(StatisticalBudget(a, /*with_position=*/x && x->has_position));
  }
  for (const GyroscopeCalibration& g : cal.gyroscopes)
    if (g.std) out.push_back(StatisticalBudget(g));
  return out;
}

// The std of `cal` set to the totals of `budgets` (the quantities a budget holds).
void StdFromBudgets(const std::vector<ChannelBudget>& budgets, Calibration* cal) {
  auto total = [](const ChannelBudget& b, const char* q, double* out) {
    if (const QuantityBudget* x = b.Find(q)) *out = x->Sigma();
  };
  for (const ChannelBudget& b : budgets) {
    for (AccelerometerCalibration& a : cal->accelerometers) {
      if (a.channel != b.channel || !a.std) continue;
      total(b, budget::kSensitivity, &a.std->sensitivity);
      total(b, budget::kAxisDeg, &a.std->axis_deg);
      total(b, budget::kOffset, &a.std->offset);
      if (a.std->position_mm)
        for (int c = 0; c < 3; ++c)
          total(b, budget::kPositionMm[c], &(*a.std->position_mm)[c]);
    }
    for (GyroscopeCalibration& g : cal->gyroscopes) {
      if (g.channel != b.channel || !g.std) continue;
      total(b, budget::kSensitivity, &g.std->sensitivity);
      total(b, budget::kAxisDeg, &g.std->axis_deg);
      total(b, budget::kOffset, &g.std->offset);
    }
  }
}

}  // namespace

Status RigBudgetOptions::Check() const {
  if (resolution_draws < 0)
    return Status::Error("rig budget: resolution_draws must be >= 0");
  if (smoothing.order < 0 || !std::isfinite(smoothing.cutoff_hz) ||
      smoothing.cutoff_hz < 0)
    return Status::Error("rig budget: smoothing order and cutoff_hz must be >= 0");
  return Status::Ok();
}

double EncoderResolutionFromColumn(const std::vector<double>& deg) {
  std::vector<double> steps;
  for (size_t i = 1; i < deg.size(); ++i) {
    const double d = std::abs(deg[i] - deg[i - 1]);
    if (std::isfinite(d) && d > 1e-9) steps.push_back(d);
  }
  if (steps.empty()) return 0.0;
  const double smallest = *std::min_element(steps.begin(), steps.end());
  for (int divisor = 1; divisor <= 4; ++divisor) {
    const double q = smallest / divisor;
    size_t on_grid = 0;
    for (double d : steps) {
      const double k = d / q;
      if (std::abs(k - std::round(k)) <= 1e-3) ++on_grid;
    }
    if (on_grid >= 0.99 * static_cast<double>(steps.size())) return q;
  }
  return 0.0;
}

Status AddRigBudget(const SessionManifest& session,
                    const std::vector<const RigTrial*>& trials,
                    const RigRefit& refit,
                    const RigBudgetOptions& options,
                    Calibration* cal,
                    Provenance* provenance,
                    Warnings* warnings,
                    bool rates_only) {
  if (!options.enabled || trials.empty()) return Status::Ok();
  SHCT_RETURN_IF_ERROR(options.Check());
  // The nominal inputs and the rigs (files) they share.
  RigRefitInput nominal;
  std::vector<RigGroup> groups;
  for (size_t k = 0; k < trials.size(); ++k) {
    const RigTrial& t = *trials[k];
    nominal.rigs.push_back(*t.entry->rig_description);
    nominal.encoders.push_back(EncoderColumns(t.trial, nominal.rigs.back()));
    const std::string key = RigKey(t);
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const RigGroup& g) { return g.name == key; });
    if (it == groups.end()) {
      groups.push_back({key, {}});
      it = groups.end() - 1;
    }
    it->trials.push_back(k);
  }
  // Names in the provenance: the rig file as the manifest writes it.
  std::map<std::string, std::string> shown;
  for (const RigTrial* t : trials)
    shown[RigKey(*t)] = t->entry->rig.empty() ? RigKey(*t) : t->entry->rig;

  // Every re-fit counted on the meter, none after a cancel (options.progress).
  ProgressMeter* const meter = options.progress;
  size_t refits_done = 0;
  if (meter != nullptr) meter->Start("uncertainty budget", 0, "re-fits");
  const RigRefit counted_refit =
      [&](const RigRefitInput& in) -> StatusOr<std::vector<RigChannelEstimate>> {
    if (Cancelled(meter)) return Status::Error(kCancelledMessage);
    StatusOr<std::vector<RigChannelEstimate>> r = refit(in);
    if (meter != nullptr) meter->Update(++refits_done);
    return r;
  };
  StatusOr<std::vector<RigChannelEstimate>> base = counted_refit(nominal);
  if (!base.ok()) return base.status();

  Effects effects;
  Warnings budget_warnings;
  auto failed = [&](const std::string& what, const Status& st) {
    budget_warnings.push_back({"uncertainty budget: " + what +
                               " left out (the re-fit failed: " + st.message() + ")"});
  };
  std::vector<RigParameter> parameters = RigParameters(
      groups, nominal, session.sample_rate_std_ppm,
      "sample rate (ppm) of " + (session.path.empty() ? session.session : session.path));
  for (RigParameter& p : parameters) {
    if (rates_only && !p.moves_rates) continue;
    if ((p.kind == RigParameter::kZero && options.skip_encoder_zeros) ||
        (p.kind == RigParameter::kMountRotation && options.skip_mount_rotation) ||
        (p.kind == RigParameter::kMountOrigin && options.skip_mount_origin))
      continue;  // the caller estimates it (RigBudgetOptions)
    if (options.lengths_only && p.kind != RigParameter::kPoint &&
        p.kind != RigParameter::kMountOrigin)
      continue;
    if (Cancelled(meter)) return Status::Error(kCancelledMessage);
    RigRefitInput plus = nominal, minus = nominal;
    p.move(&plus, p.sigma);
    p.move(&minus, -p.sigma);
    StatusOr<std::vector<RigChannelEstimate>> ep = counted_refit(plus);
    StatusOr<std::vector<RigChannelEstimate>> em = counted_refit(minus);
    if (!ep.ok() || !em.ok()) {
      failed(p.label, ep.ok() ? em.status() : ep.status());
      continue;
    }
    AddDifferences(*ep, *em, p.component, 0.5, &effects);
    AddMode(*ep, *em, p, cal);
  }

  // Encoder quantisation: per trial and joint its step q (stated, else from the
  // columns of that rig's encoder), then the dither draws.
  nlohmann::ordered_json rigs_json = nlohmann::ordered_json::object();
  std::vector<std::vector<double>> q(trials.size());
  bool any_q = false;
  for (const RigGroup& g : groups) {
    const RigDescription& rig = nominal.rigs[g.trials.front()];
    nlohmann::ordered_json joints = nlohmann::ordered_json::array();
    for (size_t j = 0; j < rig.joints.size(); ++j) {
      const RevoluteJoint& joint = rig.joints[j];
      double step = 0.0;
      std::string from = "rig file";
      if (joint.resolution_deg) {
        step = *joint.resolution_deg;
      } else {
        from = "trial";
        double smallest = INFINITY;
        for (size_t t : g.trials) {
          const Trial& e = nominal.encoders[t];
          if (!e.Has(joint.encoder)) continue;
          const double found = EncoderResolutionFromColumn(e.Column(joint.encoder));
          if (found > 0) smallest = std::min(smallest, found);
        }
        if (std::isfinite(smallest))
          step = smallest;
        else
          from = "trial (no quantisation step seen)";
      }
      for (size_t t : g.trials) {
        q[t].resize(rig.joints.size(), 0.0);
        q[t][j] = step;
      }
      any_q = any_q || step > 0;
      joints.push_back({{"encoder", joint.encoder},
                        {"axis_std_deg", joint.axis_std_deg},
                        {"point_std_mm", joint.point_std_mm},
                        {"zero_std_deg", joint.zero_std_deg},
                        {"resolution_deg", step},
                        {"resolution_from", from}});
    }
    rigs_json[shown[g.name]] = {{"joints", joints},
                                {"mount_rotation_std_deg", rig.mount.rotation_std_deg},
                                {"mount_origin_std_mm", rig.mount.origin_std_mm},
                                {"gravity_std_mm_s2", rig.gravity_std_mm_s2}};
  }
  int draws_done = 0;
  if (any_q && options.resolution_draws > 0) {
    RigRefitInput smooth = nominal;
    for (size_t t = 0; t < trials.size(); ++t) {
      Trial& e = smooth.encoders[t];
      const bool filter =
          options.smoothing.Enabled() && options.smoothing.Check(e.sample_rate_hz).ok();
      for (size_t j = 0; j < smooth.rigs[t].joints.size(); ++j) {
        const std::string& c = smooth.rigs[t].joints[j].encoder;
        if (!e.Has(c) || q[t][j] <= 0 || !filter) continue;
        e.MutableColumn(c) =
            LowPassZeroPhase(e.Column(c), e.sample_rate_hz, options.smoothing);
      }
    }
    StatusOr<std::vector<RigChannelEstimate>> es = counted_refit(smooth);
    if (!es.ok()) {
      failed("encoder_resolution", es.status());
    } else {
      std::mt19937_64 rng(options.seed);
      std::uniform_real_distribution<double> unit(-0.5, 0.5);
      const double scale = 1.0 / std::sqrt(static_cast<double>(options.resolution_draws));
      for (int m = 0; m < options.resolution_draws; ++m) {
        RigRefitInput draw = smooth;
        for (size_t t = 0; t < trials.size(); ++t) {
          Trial& e = draw.encoders[t];
          for (size_t j = 0; j < draw.rigs[t].joints.size(); ++j) {
            const std::string& c = draw.rigs[t].joints[j].encoder;
            const double step = q[t][j];
            if (!e.Has(c) || step <= 0) continue;
            const double u = step * unit(rng);
            for (double& v : e.MutableColumn(c))
              v = step * std::round((v + u) / step) - u;
          }
        }
        StatusOr<std::vector<RigChannelEstimate>> ed = counted_refit(draw);
        if (!ed.ok()) {
          failed("encoder_resolution", ed.status());
          break;
        }
        AddDifferences(*ed, *es, budget::kEncoderResolution, scale, &effects);
        ++draws_done;
      }
      if (draws_done < options.resolution_draws) effects.v2.clear();  // all or nothing
    }
  }

  if (Cancelled(meter)) return Status::Error(kCancelledMessage);
  if (meter != nullptr) meter->Finish();

  // The budget: the one already there, or the statistical std; then the components.
  nlohmann::ordered_json& extra = provenance->extra();
  std::vector<ChannelBudget> budgets = extra.contains("uncertainty_budget")
                                           ? BudgetFromJson(extra["uncertainty_budget"])
                                           : StatisticalBudgets(*cal, *base);
  const char* components[] = {budget::kRigGeometry, budget::kEncoderZero,
                              budget::kEncoderResolution, budget::kGravity,
                              budget::kTimeBase};
  for (ChannelBudget& b : budgets) {
    auto ch = effects.v2.find(b.channel);
    if (ch == effects.v2.end()) continue;
    for (auto& [quantity, q_budget] : b.quantities) {
      auto qe = ch->second.find(quantity);
      if (qe == ch->second.end()) continue;
      for (const char* comp : components) {
        auto ce = qe->second.find(comp);
        if (ce != qe->second.end()) q_budget.Add(comp, std::sqrt(ce->second));
      }
    }
  }
  StdFromBudgets(budgets, cal);
  extra["uncertainty_budget"] = BudgetJson(budgets);
  extra["rig_uncertainty"] = {{"rigs", rigs_json},
                              {"sample_rate_std_ppm", session.sample_rate_std_ppm},
                              {"differences", "central, ±1σ per parameter"},
                              {"resolution_draws", draws_done},
                              {"resolution_seed", options.seed}};
  for (const Warning& w : budget_warnings) {
    provenance->AddWarning(w.message);
    if (warnings) warnings->push_back(w);
  }
  return Status::Ok();
}

std::string RigFileKey(const TrialEntry& e) {
  // Lexically normal: two sessions naming one file as "dp.yaml" and
  // "session_2/../dp.yaml" share its parameters (one mode each, not two).
  if (!e.rig_path.empty())
    return std::filesystem::path(e.rig_path).lexically_normal().string();
  if (!e.rig.empty()) return e.rig;
  if (e.rig_description && !e.rig_description->path.empty())
    return e.rig_description->path;
  return e.file;
}

std::vector<RigDescriptionParameter> RigDescriptionParameters(const std::string& key,
                                                              const RigDescription& rig) {
  RigRefitInput nominal;
  nominal.rigs.push_back(rig);
  std::vector<RigDescriptionParameter> out;
  for (RigParameter& p : RigParameters({{key, {0}}}, nominal, 0.0, "")) {
    if (p.component == budget::kGravity) continue;  // one for every rig: the caller's
    RigDescriptionParameter d;
    d.component = p.component;
    d.label = p.label;
    d.sigma = p.sigma;
    d.zero = p.kind == RigParameter::kZero;
    d.mount_rotation = p.kind == RigParameter::kMountRotation;
    d.mount_origin = p.kind == RigParameter::kMountOrigin;
    const auto move = p.move;
    d.move = [move](RigDescription* r, double step) {
      RigRefitInput in;
      in.rigs.push_back(*r);
      move(&in, step);
      *r = in.rigs.front();
    };
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace shct
