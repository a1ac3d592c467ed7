#include "rig/dp_calibration.h"

#include <algorithm>
#include <cmath>

#include "core/units.h"
#include "estimators/channel_fit.h"
#include "estimators/linear_least_squares.h"
#include "health/channel_health.h"
#include "models/geometry.h"
#include "models/sensor_model.h"
#include "rig/rig_regression.h"
#include "session/provenance.h"
#include "session/session_trials.h"

namespace shct {
namespace {

Status Bad(const std::string& what) { return Status::Error("DP options: " + what); }

bool NonNegative(double v) { return std::isfinite(v) && v >= 0.0; }
bool Positive(double v) { return std::isfinite(v) && v > 0.0; }

const std::vector<std::string> kPositionNames = {"r_x", "r_y", "r_z", "O"};

struct StaticFit {
  std::vector<AxisFit> axes;                  // helmet channel order
  std::vector<Eigen::Matrix3d> p_covariance;  // of p = S n, (V/(mm/s²))²
  std::vector<double> residual_rms;
};

}  // namespace

Status DpOptions::Check() const {
  const std::string shared = RigTrialOptionsProblem(lowpass, edge_trim_s, min_frames);
  if (!shared.empty()) return Bad(shared);
  if (!Positive(rest_rate_deg_s)) return Bad("rest_rate_deg_s must be > 0");
  if (!Positive(rest_accel_deg_s2)) return Bad("rest_accel_deg_s2 must be > 0");
  if (!Positive(min_hold_s)) return Bad("min_hold_s must be > 0");
  if (!NonNegative(hold_margin_s) || 2 * hold_margin_s >= min_hold_s)
    return Bad(
        "hold_margin_s must be >= 0 and leave frames of the shortest hold "
        "(2·hold_margin_s < min_hold_s)");
  if (!NonNegative(same_attitude_deg)) return Bad("same_attitude_deg must be >= 0");
  if (min_attitudes < 4)
    return Bad("min_attitudes must be >= 4 (four parameters per channel)");
  if (!Positive(min_gravity_spread)) return Bad("min_gravity_spread must be > 0");
  if (!Positive(min_position_excitation_s2))
    return Bad("min_position_excitation_s2 must be > 0");
  if (!Positive(warn_position_std_mm)) return Bad("warn_position_std_mm must be > 0");
  if (!NonNegative(stated_noise_v)) return Bad("stated_noise_v must be >= 0 V");
  return health.Check();
}

std::vector<RestHold> DetectRestHolds(const std::vector<RigState>& states,
                                      double sample_rate_hz,
                                      const DpOptions& options) {
  const double max_rate = options.rest_rate_deg_s * kDegToRad;
  const double max_accel = options.rest_accel_deg_s2 * kDegToRad;
  const size_t min_run =
      static_cast<size_t>(std::ceil(options.min_hold_s * sample_rate_hz));
  const size_t margin =
      static_cast<size_t>(std::lround(options.hold_margin_s * sample_rate_hz));
  std::vector<RestHold> holds;
  const size_t n = states.size();
  size_t t = 0;
  while (t < n) {
    auto at_rest = [&](size_t k) {
      return states[k].omega_in_helmet.norm() <= max_rate &&
             states[k].omegadot_in_helmet.norm() <= max_accel;
    };
    if (!at_rest(t)) {
      ++t;
      continue;
    }
    size_t end = t;
    while (end < n && at_rest(end)) ++end;
    if (end - t >= min_run && end - t > 2 * margin)
      holds.push_back({t + margin, end - margin});
    t = end;
  }
  return holds;
}

namespace {

// Step 1's data: −g in {H} and the voltages of every frame held at rest.
struct StaticHolds {
  std::vector<Eigen::Vector3d> minus_g;    // −g_H per kept frame, mm/s²
  std::vector<std::vector<double>> volts;  // [channel][frame], helmet order
  nlohmann::ordered_json attitudes = nlohmann::ordered_json::array();  // provenance
  // The trials read and, per kept frame, (trial, frame): the uncertainty budget's
  // re-fits recompute −g_H at the same frames (rig/rig_regression.h AddRigBudget).
  std::vector<RigTrial> trials;
  std::vector<std::pair<size_t, size_t>> frames;
};

// Step 1: the rest holds of every dp_static trial (DetectRestHolds), read with the
// encoder angles unfiltered. Per hold, its frames and mean gravity direction go into
// `result`, the trial and its frames used into `provenance`, the channels' health into
// `health`.
Status CollectStaticHolds(const SessionManifest& session,
                          const std::vector<const TrialEntry*>& entries,
                          const DpOptions& options,
                          ChannelHealthLog* health,
                          Provenance* provenance,
                          DpResult* result,
                          StaticHolds* data,
                          Warnings* warnings) {
  const std::vector<std::string>& channels = session.helmet_description.accelerometers;
  const size_t nc = channels.size();
  data->volts.resize(nc);
  for (const TrialEntry* e : entries) {
    StatusOr<RigTrial> t = LoadRigTrial(session, *e, channels, options.lowpass, warnings,
                                        options.progress, options.trial_cache);
    if (!t.ok()) return t.status();
    health->Add(
        CheckTrialChannels(t->trial, channels, e->file, /*moving=*/true, options.health));
    const RigDescription& rig = *e->rig_description;
    result->calibration.gravity_mm_s2 = rig.gravity_mm_s2;
    const std::vector<RestHold> holds =
        DetectRestHolds(t->states, t->trial.sample_rate_hz, options);
    size_t used = 0;
    for (const RestHold& h : holds) {
      Eigen::Vector3d mean_dir = Eigen::Vector3d::Zero();
      for (size_t f = h.first; f < h.last; ++f) {
        // R₀ₕ from the raw encoder angles (RigStatesFromTrial does not filter θ).
        const Eigen::Matrix3d& R = t->states[f].world_from_helmet.R;
        const Eigen::Vector3d mg =
            R.transpose() * Eigen::Vector3d(0, 0, rig.gravity_mm_s2);
        data->minus_g.push_back(mg);
        data->frames.emplace_back(data->trials.size(), f);
        mean_dir -= mg.normalized();
        for (size_t i = 0; i < nc; ++i)
          data->volts[i].push_back(t->trial.Column(channels[i])[f]);
      }
      mean_dir.normalize();
      result->frames_kept_per_attitude.push_back(h.frames());
      result->gravity_direction_per_attitude.push_back(mean_dir);
      const double t0 = static_cast<double>(h.first) / t->trial.sample_rate_hz;
      data->attitudes.push_back(
          {{"trial", e->file},
           {"start_s", t0},
           {"frames_kept", h.frames()},
           {"gravity_in_helmet", {mean_dir.x(), mean_dir.y(), mean_dir.z()}}});
      used += h.frames();
    }
    provenance->AddTrial(*e, used);
    data->trials.push_back(std::move(t).value());
  }
  return Status::Ok();
}

// Step 2's refusals (header): too few distinct attitudes (greedy clustering of the
// hold directions) or frames at rest, or coplanar gravity directions. Sets
// result->distinct_attitudes and result->gravity_spread.
Status CheckStaticExcitation(const std::vector<Eigen::Vector3d>& minus_g,
                             const DpOptions& options,
                             const std::string& static_files,
                             DpResult* result) {
  std::vector<Eigen::Vector3d> distinct;
  for (const Eigen::Vector3d& d : result->gravity_direction_per_attitude) {
    bool seen = false;
    for (const Eigen::Vector3d& c : distinct)
      seen = seen || AngleBetweenDeg(c, d) <= options.same_attitude_deg;
    if (!seen) distinct.push_back(d);
  }
  result->distinct_attitudes = static_cast<int>(distinct.size());
  const std::string rest_rule = "(rest: |ω| ≤ " + Number(options.rest_rate_deg_s) +
                                " deg/s and |ω̇| ≤ " + Number(options.rest_accel_deg_s2) +
                                " deg/s² for ≥ " + Number(options.min_hold_s) + " s)";
  if (result->distinct_attitudes < options.min_attitudes) {
    return Status::Error(static_files + ": only " +
                         std::to_string(result->distinct_attitudes) +
                         " distinct attitude(s) held at rest " + rest_rule + "; need " +
                         std::to_string(options.min_attitudes));
  }
  if (minus_g.size() < options.min_frames) {
    return Status::Error(static_files + ": only " + std::to_string(minus_g.size()) +
                         " frames at rest " + rest_rule + "; need " +
                         std::to_string(options.min_frames));
  }
  std::vector<Eigen::Vector3d> u(minus_g.size());
  for (size_t f = 0; f < u.size(); ++f) u[f] = -minus_g[f].normalized();
  const auto [spread, weak] = DirectionSpread(u);
  result->gravity_spread = spread;
  if (spread < options.min_gravity_spread) {
    return Status::Error(
        static_files + ": the gravity directions of the " +
        std::to_string(result->distinct_attitudes) + " attitudes are coplanar (spread " +
        Number(spread) + " < " + Number(options.min_gravity_spread) + " along {H} " +
        VectorText(weak) + "): the axis component " +
        DirectionText(weak, kAxisOffsetNames) +
        " is not excited (confounded with the offset); hold attitudes that also "
        "rotate about the other axis");
  }
  return Status::Ok();
}

// Step 2: per channel [S n; O] from the held frames (−g_H `minus_g`, the voltages of
// `holds`), one factorisation for all.
Status FitStatic(const std::vector<Eigen::Vector3d>& minus_g,
                 const StaticHolds& holds,
                 const std::string& static_files,
                 double stated_noise_v,
                 StaticFit* st) {
  const size_t m = minus_g.size();
  Eigen::MatrixXd A(m, 4);
  // At rest a₀ = 0 and W = 0: V = [(−g)ᵀ 1] [S n; O] (models/sensor_model.h L1).
  for (size_t f = 0; f < m; ++f) A.row(f) = AxisOffsetDesignRow(minus_g[f]);
  LinearLeastSquaresOptions lso;
  lso.stated_sigma = stated_noise_v;  // DpOptions::stated_noise_v
  StatusOr<LinearLeastSquares> ls = LinearLeastSquares::Factor(A, kAxisOffsetNames, lso);
  if (!ls.ok()) return Status::Error(static_files + ": " + ls.status().message());
  for (const std::vector<double>& v : holds.volts) {
    const LinearFit fit = ls->Solve(
        Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(m)));
    st->axes.push_back(
        AxisFitFromRegression(fit.x.head<4>(), fit.covariance.topLeftCorner<4, 4>()));
    st->p_covariance.push_back(fit.covariance.topLeftCorner<3, 3>());
    st->residual_rms.push_back(fit.residual_rms);
  }
  return Status::Ok();
}

// One channel's step 3 (below).
struct PositionFit {
  AccelerometerCalibration calibration;
  double excitation_s2 = 0.0;  // smallest excitation of nᵀW, s⁻²
  bool fitted = false;         // false: a marked channel left at its static estimate
  double residual_rms = 0.0;   // V, when fitted
  // When fitted: the statistical covariance of (S, n_x, n_y, n_z, r_x, r_y, r_z), n
  // ambient (rank 2), with the cross terms of step 3's propagation (header 6).
  Eigen::Matrix<double, 7, 7> statistical = Eigen::Matrix<double, 7, 7>::Zero();
};

// Step 3 for one channel (seed eq. 15): r and O by (L2) at the static S n of `ax`, the
// static uncertainty of p = S n (`p_covariance`) propagated into their std (header).
// A broken channel (`marked`) keeps its static estimate, its position left at 0
// without std, when the design cannot locate it (the mark says why); another channel
// is refused then.
Status FitPosition(const std::string& channel,
                   const AxisFit& ax,
                   const Eigen::Matrix3d& p_covariance,
                   bool marked,
                   const TrimmedRigTrials& dynamic,
                   const StackedKinematics& stacked,
                   const DpOptions& options,
                   const std::string& dynamic_files,
                   PositionFit* fit_out) {
  const size_t total = dynamic.total;
  const std::vector<Eigen::Vector3d>& a0g = stacked.a0_minus_g;
  const std::vector<Eigen::Matrix3d>& W = stacked.W;
  PositionFit& out = *fit_out;
  AccelerometerCalibration& a = out.calibration;
  a.channel = channel;
  a.sensitivity = ax.sensitivity;
  a.axis = ax.axis;
  a.offset = ax.offset;
  a.std = StdFromAxisFit(ax);
  // V − S nᵀ(a₀ − g) = [S nᵀW 1] [r; O] (models/sensor_model.h L2); the excitation
  // is that of nᵀW (s⁻²: mm/s² of specific force along n per mm of position).
  Eigen::MatrixXd A(total, 4);
  for (size_t t = 0; t < total; ++t)
    A.row(t) = PositionOffsetDesignRow(ax.sensitivity, ax.axis, W[t]);
  const Eigen::MatrixXd C = A.leftCols<3>() / ax.sensitivity;
  const Excitation ex = CentredExcitation(C);
  out.excitation_s2 = ex.min();
  if (marked && !(ex.min() >= options.min_position_excitation_s2)) return Status::Ok();
  if (ex.min() < options.min_position_excitation_s2) {
    return Status::Error(
        dynamic_files + ": too gentle to locate the position of " + channel +
        ": a position error along {H} " + VectorText(ex.directions.col(2)) +
        " changes its specific force by only " + Number(ex.min()) +
        " mm/s² rms per mm (< " + Number(options.min_position_excitation_s2) + "), so " +
        DirectionsBelow(ex, options.min_position_excitation_s2, kPositionNames) +
        " is not excited (amplitudes too small, or a motion about one axis only); "
        "move both axes, with larger and faster swings");
  }
  LinearLeastSquaresOptions lso;
  lso.stated_sigma = options.stated_noise_v;
  StatusOr<LinearLeastSquares> ls = LinearLeastSquares::Factor(A, kPositionNames, lso);
  if (!ls.ok() && marked) return Status::Ok();
  if (!ls.ok())
    return Status::Error(dynamic_files + ": " + channel + ": " + ls.status().message());
  Eigen::VectorXd y = StackColumn(dynamic.trials, dynamic.ranges, channel);
  for (size_t row = 0; row < total; ++row)
    y[row] -= PredictAccelerometerVoltage(ax.sensitivity, ax.axis, 0.0,
                                          Eigen::Vector3d::Zero(), a0g[row],
                                          W[row]);  // (M1) at r = 0, O = 0
  const LinearFit fit = ls->Solve(y);
  // Propagate the static uncertainty of p (see the header): x = A(p)⁺ (V − F₀ p) with
  // F₀ the rows (a₀ − g)ᵀ and A(p) = [pᵀW, 1] gives, to first order,
  // dx = −A⁺ F dp, F the rows fᵢ(t)ᵀ = ((a₀ − g) + W rᵢ)ᵀ at the fitted rᵢ.
  // (estimators/linear_least_squares.h InputJacobian, the code MP's positions use too.)
  Eigen::MatrixXd F(total, 3);
  {
    const Eigen::Vector3d r = fit.x.head<3>();
    for (size_t t = 0; t < total; ++t)
      F.row(t) = SpecificForceAtSensor(a0g[t], W[t], r).transpose();
  }
  const Eigen::MatrixXd J = InputJacobian(*ls, F);  // 4×3: d[r; O] = J dp
  const Eigen::Matrix4d cov = fit.covariance + PropagatedCovariance(J, p_covariance);
  // (S, n, r) = M dp + (0, 0, the fit's own dr): dS = nᵀdp, dn = (I − n nᵀ) dp / S
  // (estimators/channel_fit.h), dr = J's r rows dp (header, step 6).
  {
    Eigen::Matrix<double, 7, 3> M;
    M.row(0) = ax.axis.transpose();
    M.middleRows<3>(1) =
        (Eigen::Matrix3d::Identity() - ax.axis * ax.axis.transpose()) / ax.sensitivity;
    M.bottomRows<3>() = J.topRows<3>();
    out.statistical = M * p_covariance * M.transpose();
    out.statistical.bottomRightCorner<3, 3>() += fit.covariance.topLeftCorner<3, 3>();
  }
  const Eigen::Vector4d std4 = cov.diagonal().cwiseMax(0.0).cwiseSqrt();
  a.position_mm = fit.x.head<3>();
  a.offset = fit.x[3];
  AccelerometerStd s = StdFromAxisFit(ax);
  s.offset = std4[3];
  s.position_mm = std4.head<3>();
  a.std = s;
  out.fitted = true;
  out.residual_rms = fit.residual_rms;
  return Status::Ok();
}

// covariance.channels (header, step 6): per fitted channel its statistical block, with
// the budget's other components that are not modes (encoder_resolution: independent
// between channels) added on the diagonal, so that block + Σₘ d dᵀ holds the std's
// variances (S and each position coordinate; the axis' trace, isotropically in its
// tangent plane).
void WriteDpCovariance(
    const std::vector<std::pair<std::string, Eigen::Matrix<double, 7, 7>>>& statistical,
    Calibration* cal) {
  if (statistical.empty()) return;
  nlohmann::ordered_json per_channel = nlohmann::ordered_json::object();
  for (const auto& [channel, block] : statistical) {
    const AccelerometerCalibration* a = cal->FindAccelerometer(channel);
    if (a == nullptr || !a->std || !a->std->position_mm) continue;
    Eigen::Matrix<double, 7, 1> common = Eigen::Matrix<double, 7, 1>::Zero();
    for (const CalibrationMode& m : cal->modes) {
      if (const ChannelModeDelta* d = m.Find(channel)) {
        common[0] += d->sensitivity * d->sensitivity;
        common[1] += d->axis.squaredNorm();
        for (int k = 0; k < 3; ++k)
          common[4 + k] += d->position_mm[k] * d->position_mm[k];
      }
    }
    Eigen::Matrix<double, 7, 7> c = block;
    const auto top_up = [](double total, double common, double have) {
      return std::max(0.0, total - common - have);
    };
    c(0, 0) += top_up(a->std->sensitivity * a->std->sensitivity, common[0], block(0, 0));
    const double axis_rad = a->std->axis_deg * kDegToRad;
    const double axis_extra =
        top_up(axis_rad * axis_rad, common[1], block.block<3, 3>(1, 1).trace());
    const Eigen::Vector3d n = a->axis.normalized();
    c.block<3, 3>(1, 1) +=
        0.5 * axis_extra * (Eigen::Matrix3d::Identity() - n * n.transpose());
    for (int k = 0; k < 3; ++k) {
      const double s = (*a->std->position_mm)[k];
      c(4 + k, 4 + k) += top_up(s * s, common[4 + k], block(4 + k, 4 + k));
    }
    nlohmann::ordered_json m = nlohmann::ordered_json::array();
    for (int r = 0; r < 7; ++r) {
      nlohmann::ordered_json row = nlohmann::ordered_json::array();
      for (int k = 0; k < 7; ++k) row.push_back(0.5 * (c(r, k) + c(k, r)));
      m.push_back(row);
    }
    per_channel[channel] = {
        {"parameters", {"S", "n_x", "n_y", "n_z", "r_x", "r_y", "r_z"}}, {"matrix", m}};
  }
  if (per_channel.empty()) return;
  if (!cal->covariance.is_object()) cal->covariance = nlohmann::ordered_json::object();
  cal->covariance["format"] = "shct-covariance/1";
  cal->covariance["ordering"] =
      "per channel: S (V/(mm/s^2)), n_x, n_y, n_z (ambient, rank 2), r_x, r_y, r_z (mm); "
      "the offset is not included";
  cal->covariance["cross_channel"] =
      "the part independent between channels (statistical, encoder resolution); the "
      "common part is covariance.modes";
  cal->covariance["channels"] = per_channel;
}

// DP's procedure-specific provenance entries (SPEC §5.4 "extend, never break").
void AddDpProvenance(const DpOptions& options,
                     const DpResult& result,
                     const nlohmann::ordered_json& attitudes,
                     const nlohmann::ordered_json& static_rms,
                     const nlohmann::ordered_json& excitation,
                     Provenance* provenance) {
  nlohmann::ordered_json& extra = provenance->extra();
  extra["static_residual_rms_v"] = static_rms;
  extra["attitudes"] = attitudes;
  extra["distinct_attitudes"] = result.distinct_attitudes;
  extra["frames_kept_per_attitude"] = result.frames_kept_per_attitude;
  extra["gravity_spread"] = result.gravity_spread;
  extra["rest_detection"] = {{"rate_deg_s", options.rest_rate_deg_s},
                             {"accel_deg_s2", options.rest_accel_deg_s2},
                             {"min_hold_s", options.min_hold_s},
                             {"hold_margin_s", options.hold_margin_s}};
  extra["position_excitation_s2"] = excitation;
  extra["filter"] = {{"order", options.lowpass.order},
                     {"cutoff_hz", options.lowpass.cutoff_hz},
                     {"edge_trim_s", options.edge_trim_s}};
}

// The rig description's components of the budget (rig/rig_regression.h AddRigBudget):
// steps 2 and 3 on the kinematics of a moved description or time base, or of
// re-quantised encoders, at the same held frames and trimmed ranges. The re-fit's
// inputs: the static trials, then the dynamic ones.
Status AddDpRigBudget(const SessionManifest& session,
                      const StaticHolds& holds,
                      const TrimmedRigTrials& dynamic,
                      const ChannelHealthLog& health,
                      const DpOptions& options,
                      const std::string& static_files,
                      const std::string& dynamic_files,
                      Calibration* cal,
                      Provenance* provenance,
                      Warnings* warnings) {
  if (!options.budget.enabled) return Status::Ok();
  const std::vector<std::string>& channels = session.helmet_description.accelerometers;
  const size_t ns = holds.trials.size();
  const RigRefit refit =
      [&](const RigRefitInput& in) -> StatusOr<std::vector<RigChannelEstimate>> {
    // Static: only the pose at the held frames, from the raw angles (as step 2).
    std::vector<Eigen::Vector3d> minus_g(holds.frames.size());
    for (size_t k = 0; k < ns; ++k) {
      const RigKinematics kinematics(in.rigs[k]);
      const std::vector<RevoluteJoint>& joints = in.rigs[k].joints;
      std::vector<double> theta(joints.size());
      for (size_t f = 0; f < holds.frames.size(); ++f) {
        const auto [trial, frame] = holds.frames[f];
        if (trial != k) continue;
        for (size_t j = 0; j < joints.size(); ++j)
          theta[j] =
              kinematics.JointAngle(j, in.encoders[k].Column(joints[j].encoder)[frame]);
        minus_g[f] = kinematics.Pose(theta.data()).R.transpose() *
                     Eigen::Vector3d(0, 0, in.rigs[k].gravity_mm_s2);
      }
    }
    std::vector<std::vector<RigState>> states(in.rigs.size());
    for (size_t k = ns; k < in.rigs.size(); ++k) {
      StatusOr<std::vector<RigState>> s =
          RigStatesFromTrial(in.rigs[k], in.encoders[k], options.lowpass);
      if (!s.ok()) return s.status();
      states[k] = std::move(s).value();
    }
    StaticFit st;
    SHCT_RETURN_IF_ERROR(
        FitStatic(minus_g, holds, static_files, options.stated_noise_v, &st));
    StackedKinematics stacked;
    for (size_t k = 0; k < dynamic.trials.size(); ++k) {
      for (size_t t = dynamic.ranges[k].first; t < dynamic.ranges[k].second; ++t) {
        const RigState& s = states[ns + k][t];
        stacked.a0_minus_g.push_back(s.a0_minus_g_in_helmet);
        stacked.W.push_back(
            AngularAccelerationMatrix(s.omega_in_helmet, s.omegadot_in_helmet));
      }
    }
    std::vector<RigChannelEstimate> out;
    for (size_t i = 0; i < channels.size(); ++i) {
      PositionFit fit;
      SHCT_RETURN_IF_ERROR(FitPosition(channels[i], st.axes[i], st.p_covariance[i],
                                       health.IsMarked(channels[i]), dynamic, stacked,
                                       options, dynamic_files, &fit));
      const AccelerometerCalibration& a = fit.calibration;
      out.push_back(
          {channels[i], a.sensitivity, a.axis, a.offset, fit.fitted, a.position_mm});
    }
    return out;
  };
  std::vector<const RigTrial*> used;
  for (const RigTrial& t : holds.trials) used.push_back(&t);
  for (const RigTrial& t : dynamic.trials) used.push_back(&t);
  return AddRigBudget(session, used, refit, BudgetWithProgress(options), cal, provenance,
                      warnings);
}

}  // namespace

StatusOr<DpResult> CalibrateDp(const SessionManifest& session,
                               const DpOptions& options,
                               Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(options.Check());
  StatusOr<std::vector<const TrialEntry*>> static_entries =
      RequireTrials(session, TrialKind::kDpStatic, "calibrate-dp");
  if (!static_entries.ok()) return static_entries.status();
  StatusOr<std::vector<const TrialEntry*>> dynamic_entries =
      RequireTrials(session, TrialKind::kDpDynamic, "calibrate-dp");
  if (!dynamic_entries.ok()) return dynamic_entries.status();
  const std::vector<std::string>& channels = session.helmet_description.accelerometers;
  if (channels.empty())
    return InputError(session.helmet_path, "the helmet has no accelerometers");
  const size_t nc = channels.size();
  const std::string static_files = TrialFiles(*static_entries);
  const std::string dynamic_files = TrialFiles(*dynamic_entries);

  DpResult result;
  Calibration& cal = result.calibration;
  Provenance provenance(
      "DP (static attitudes: sensitivity and axis; dynamic trial: "
      "positions and offset, seed eq. 15)",
      &session);
  // Broken channels (health/channel_health.h): found in the trials and in the fits,
  // marked in the output; the other channels are calibrated as usual, and a marked
  // channel's own refusals (excitation, rank) do not stop them.
  ChannelHealthLog health("calibrate-dp");

  // ---- Steps 1 and 2: static attitudes.
  StaticHolds holds;
  SHCT_RETURN_IF_ERROR(CollectStaticHolds(session, *static_entries, options, &health,
                                          &provenance, &result, &holds, warnings));
  SHCT_RETURN_IF_ERROR(
      CheckStaticExcitation(holds.minus_g, options, static_files, &result));
  StaticFit st;
  SHCT_RETURN_IF_ERROR(
      FitStatic(holds.minus_g, holds, static_files, options.stated_noise_v, &st));
  {
    std::vector<ChannelFitSummary> fits;
    for (size_t i = 0; i < nc; ++i)
      fits.push_back({channels[i], st.axes[i].sensitivity, st.residual_rms[i]});
    health.Add(CheckFitPlausibility(fits, "DP static fit", "V/(mm/s²)", health.Marked(),
                                    options.health));
  }

  // ---- Step 3: positions and offsets from the dynamic trials (seed eq. 15).
  StatusOr<TrimmedRigTrials> loaded =
      LoadTrimmedRigTrials(session, *dynamic_entries, channels, channels, options.lowpass,
                           options.edge_trim_s, static_cast<size_t>(options.min_frames),
                           options.health, &health, warnings, options.progress,
                           /*check=*/{}, options.trial_cache);
  if (!loaded.ok()) return loaded.status();
  for (size_t k = 0; k < loaded->trials.size(); ++k)
    provenance.AddTrial(*loaded->trials[k].entry,
                        loaded->ranges[k].second - loaded->ranges[k].first);
  const StackedKinematics stacked = StackKinematics(loaded->trials, loaded->ranges);
  nlohmann::ordered_json excitation_json = nlohmann::ordered_json::object();
  nlohmann::ordered_json static_rms_json = nlohmann::ordered_json::object();
  std::vector<std::string> imprecise;
  std::vector<ChannelFitSummary> dynamic_fits;
  std::vector<std::pair<std::string, Eigen::Matrix<double, 7, 7>>> statistical;
  for (size_t i = 0; i < nc; ++i) {
    const bool marked = health.IsMarked(channels[i]);
    PositionFit fit;
    SHCT_RETURN_IF_ERROR(FitPosition(channels[i], st.axes[i], st.p_covariance[i], marked,
                                     *loaded, stacked, options, dynamic_files, &fit));
    result.position_excitation_s2.push_back(fit.excitation_s2);
    excitation_json[channels[i]] = fit.excitation_s2;
    if (fit.fitted) {
      // A marked channel's imprecision is its breakage, not the trial's (its mark says).
      if (fit.calibration.std->position_mm->maxCoeff() > options.warn_position_std_mm &&
          !marked)
        imprecise.push_back(channels[i]);
      provenance.AddResidualRms(channels[i], fit.residual_rms);
      dynamic_fits.push_back({channels[i], st.axes[i].sensitivity, fit.residual_rms});
    }
    if (fit.fitted) statistical.emplace_back(channels[i], fit.statistical);
    cal.accelerometers.push_back(std::move(fit.calibration));
    static_rms_json[channels[i]] = st.residual_rms[i];
  }
  health.Add(CheckFitPlausibility(dynamic_fits, "DP dynamic fit (positions, eq. 15)",
                                  "V/(mm/s²)", health.Marked(), options.health));
  if (!imprecise.empty()) {
    std::string list;
    for (const std::string& c : imprecise) list += (list.empty() ? "" : ", ") + c;
    const std::string w = dynamic_files +
                          ": ill-conditioned positions: a coordinate std "
                          "exceeds " +
                          Number(options.warn_position_std_mm) + " mm for " + list +
                          " (r_x, r_y, r_z; see std.position_mm); "
                          "a longer or livelier dynamic trial would locate them better";
    provenance.AddWarning(w);
    if (warnings) warnings->push_back({w});
  }
  AddDpProvenance(options, result, holds.attitudes, static_rms_json, excitation_json,
                  &provenance);
  health.Apply(&cal, &provenance, warnings);
  SHCT_RETURN_IF_ERROR(AddDpRigBudget(session, holds, *loaded, health, options,
                                      static_files, dynamic_files, &cal, &provenance,
                                      warnings));
  WriteDpCovariance(statistical, &cal);
  cal.provenance = provenance.ToJson();
  return result;
}

std::string FormatDpHolds(const DpResult& r) {
  std::string out = "static attitudes: " + std::to_string(r.distinct_attitudes) +
                    " distinct, " + std::to_string(r.frames_kept_per_attitude.size()) +
                    " holds; frames kept per hold:";
  for (size_t n : r.frames_kept_per_attitude) out += " " + std::to_string(n);
  return out + "\n";
}

}  // namespace shct
