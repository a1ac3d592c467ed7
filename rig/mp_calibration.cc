#include "rig/mp_calibration.h"

#include <algorithm>
#include <cmath>

#include "core/uncertainty_budget.h"
#include "estimators/channel_fit.h"
#include "estimators/linear_least_squares.h"
#include "health/channel_health.h"
#include "models/geometry.h"
#include "models/sensor_model.h"
#include "rig/rig_regression.h"
#include "session/provenance.h"
#include "session/session_trials.h"

namespace shct {

Status MpOptions::Check() const {
  if (!(stated_noise_v >= 0.0) || !std::isfinite(stated_noise_v))
    return Status::Error("MP options: stated_noise_v must be >= 0 V");
  return CheckRigRegressionOptions(
      "MP", lowpass, edge_trim_s, min_frames, min_excitation_mm_s2, warn_excitation_mm_s2,
      "min_excitation_mm_s2", "warn_excitation_mm_s2", health);
}

namespace {

// The rig description's components of the budget (rig/rig_regression.h AddRigBudget):
// step 4's regression at the same positions on the kinematics of a moved description
// or time base, or of re-quantised encoders.
Status AddMpRigBudget(const SessionManifest& session,
                      const std::vector<RigTrial>& trials,
                      const std::vector<std::pair<size_t, size_t>>& ranges,
                      const std::vector<std::string>& channels,
                      const std::vector<Eigen::Vector3d>& r,
                      const MpOptions& options,
                      Calibration* cal,
                      Provenance* provenance,
                      Warnings* warnings) {
  if (!options.budget.enabled) return Status::Ok();
  std::vector<Eigen::VectorXd> volts;
  for (const std::string& c : channels) volts.push_back(StackColumn(trials, ranges, c));
  const RigRefit refit =
      [&](const RigRefitInput& in) -> StatusOr<std::vector<RigChannelEstimate>> {
    std::vector<Eigen::Vector3d> a0g;
    std::vector<Eigen::Matrix3d> W;
    for (size_t k = 0; k < trials.size(); ++k) {
      StatusOr<std::vector<RigState>> states =
          RigStatesFromTrial(in.rigs[k], in.encoders[k], options.lowpass);
      if (!states.ok()) return states.status();
      for (size_t t = ranges[k].first; t < ranges[k].second; ++t) {
        const RigState& st = (*states)[t];
        a0g.push_back(st.a0_minus_g_in_helmet);
        W.push_back(AngularAccelerationMatrix(st.omega_in_helmet, st.omegadot_in_helmet));
      }
    }
    std::vector<RigChannelEstimate> out;
    Eigen::MatrixXd A(a0g.size(), 4);
    for (size_t i = 0; i < channels.size(); ++i) {
      for (size_t t = 0; t < a0g.size(); ++t)
        A.row(t) = AxisOffsetDesignRow(SpecificForceAtSensor(a0g[t], W[t], r[i]));
      StatusOr<LinearLeastSquares> ls = LinearLeastSquares::Factor(A, kAxisOffsetNames);
      if (!ls.ok()) return ls.status();
      const LinearFit fit = ls->Solve(volts[i]);
      const AxisFit a =
          AxisFitFromRegression(fit.x.head<4>(), fit.covariance.topLeftCorner<4, 4>());
      out.push_back({channels[i], a.sensitivity, a.axis, a.offset});
    }
    return out;
  };
  std::vector<const RigTrial*> used;
  for (const RigTrial& t : trials) used.push_back(&t);
  return AddRigBudget(session, used, refit, BudgetWithProgress(options), cal, provenance,
                      warnings);
}

}  // namespace

StatusOr<MpResult> CalibrateMp(const SessionManifest& session,
                               const Calibration& positions,
                               const MpOptions& options,
                               Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(options.Check());
  StatusOr<std::vector<const TrialEntry*>> entries =
      RequireTrials(session, TrialKind::kMp, "calibrate-mp");
  if (!entries.ok()) return entries.status();
  const std::vector<std::string>& channels = session.helmet_description.accelerometers;
  if (channels.empty())
    return InputError(session.helmet_path, "the helmet has no accelerometers");
  const std::string files = TrialFiles(*entries);

  // Positions r_i of every channel, from the previous calibration, and their
  // covariance C_r: diagonal, std.position_mm² (the positions' file gives no
  // correlations; see the header, step 5).
  std::vector<Eigen::Vector3d> r(channels.size());
  std::vector<Eigen::Matrix3d> position_covariance(channels.size(),
                                                   Eigen::Matrix3d::Zero());
  std::vector<bool> has_position_std(channels.size(), false);
  std::vector<std::string> without_std;
  for (size_t i = 0; i < channels.size(); ++i) {
    const AccelerometerCalibration* a = positions.FindAccelerometer(channels[i]);
    if (a == nullptr || !a->position_mm.allFinite()) {
      return Status::Error("positions calibration: no position for accelerometer `" +
                           channels[i] + "` (needed by calibrate-mp for " + files + ")");
    }
    r[i] = a->position_mm;
    if (a->std && a->std->position_mm && a->std->position_mm->allFinite()) {
      position_covariance[i] = a->std->position_mm->cwiseAbs2().asDiagonal();
      has_position_std[i] = true;
    } else {
      without_std.push_back(channels[i]);
    }
  }
  const std::vector<ChannelBudget> given_budgets =
      positions.provenance.is_object() &&
              positions.provenance.contains("uncertainty_budget")
          ? BudgetFromJson(positions.provenance["uncertainty_budget"])
          : std::vector<ChannelBudget>();
  for (const std::string& line : MarkedChannelLines(positions)) {
    if (warnings) warnings->push_back({line + "; its position is used as given"});
  }

  // Rig states and voltages of the kept frames of every trial.
  // Broken channels (health/channel_health.h): dead or railed in a trial, implausible S
  // or residual; marked in the output, the others calibrated as usual.
  ChannelHealthLog health("calibrate-mp");
  StatusOr<TrimmedRigTrials> loaded =
      LoadTrimmedRigTrials(session, *entries, channels, channels, options.lowpass,
                           options.edge_trim_s, static_cast<size_t>(options.min_frames),
                           options.health, &health, warnings, options.progress);
  if (!loaded.ok()) return loaded.status();
  std::vector<RigTrial>& trials = loaded->trials;
  const std::vector<std::pair<size_t, size_t>>& ranges = loaded->ranges;
  const size_t total = loaded->total;

  // Per frame: (a₀ − g)_H and W (SPEC §3), shared by every channel.
  StackedKinematics stacked = StackKinematics(trials, ranges);
  const std::vector<Eigen::Vector3d>& a0g = stacked.a0_minus_g;
  const std::vector<Eigen::Matrix3d>& W = stacked.W;

  MpResult result;
  Calibration& cal = result.calibration;
  cal.gravity_mm_s2 = trials.front().entry->rig_description->gravity_mm_s2;
  Provenance provenance("MP (single pendulum, positions from a previous calibration)",
                        &session);
  for (size_t k = 0; k < trials.size(); ++k) {
    const size_t used = ranges[k].second - ranges[k].first;
    result.frames_used_per_trial.push_back(used);
    provenance.AddTrial(*trials[k].entry, used);
  }

  std::vector<std::string> weak_channels;
  std::string worst_text;
  double worst = INFINITY;
  nlohmann::ordered_json excitation_json = nlohmann::ordered_json::object();
  Eigen::MatrixXd A(total, 4);
  std::vector<ChannelFitSummary> fits;
  std::vector<ChannelBudget> budgets;
  for (size_t i = 0; i < channels.size(); ++i) {
    // V = [fᵀ 1] [S n; O] with f the specific force at r_i (models/sensor_model.h L1).
    for (size_t t = 0; t < total; ++t)
      A.row(t) = AxisOffsetDesignRow(SpecificForceAtSensor(a0g[t], W[t], r[i]));
    const Excitation ex = CentredExcitation(A.leftCols<3>());
    result.min_excitation_mm_s2.push_back(ex.min());
    excitation_json[channels[i]] = ex.min();
    const Eigen::Vector3d weak = ex.directions.col(2);
    if (ex.min() < options.min_excitation_mm_s2) {
      return Status::Error(
          files + ": the specific force of " + channels[i] + " along {H} " +
          VectorText(weak) + " is not excited (rms variation " + Number(ex.min()) +
          " mm/s² < " + Number(options.min_excitation_mm_s2) + "), so " +
          DirectionsBelow(ex, options.min_excitation_mm_s2, kAxisOffsetNames) +
          " cannot be estimated: " +
          (trials.size() == 1
               ? "a single MP mounting swings about one axis only; add the second "
                 "mounting (helmet remounted rotated 90°)"
               : "the MP mountings swing about the same axis in {H}"));
    }
    if (ex.min() < options.warn_excitation_mm_s2) {
      weak_channels.push_back(channels[i]);
      if (ex.min() < worst) {
        worst = ex.min();
        // Every direction below the warning level, e.g. "Sn_x (12 mm/s²); ...".
        worst_text =
            DirectionsBelow(ex, options.warn_excitation_mm_s2, kAxisOffsetNames, "mm/s²");
      }
    }
    LinearLeastSquaresOptions lso;
    lso.stated_sigma = options.stated_noise_v;
    StatusOr<LinearLeastSquares> ls =
        LinearLeastSquares::Factor(A, kAxisOffsetNames, lso);
    if (!ls.ok())
      return Status::Error(files + ": " + channels[i] + ": " + ls.status().message());
    const LinearFit fit = ls->Solve(StackColumn(trials, ranges, channels[i]));
    // The positions' error, common to every frame (header, step 5): residuals
    // e_t = θ·x_t − V_t, x_t = [(a₀ − g)_H + W_t r; 1], so ∂e_t/∂r = (S n)ᵀ W_t and
    // dθ = −X⁺ E dr (estimators/linear_least_squares.h InputJacobian, DP's code too).
    const Eigen::Vector3d p = fit.x.head<3>();
    Eigen::MatrixXd E(total, 3);
    for (size_t t = 0; t < total; ++t) E.row(t) = (W[t].transpose() * p).transpose();
    const Eigen::Matrix4d position_cov =
        PropagatedCovariance(InputJacobian(*ls, E), position_covariance[i]);
    const Eigen::Matrix4d stat_cov = fit.covariance.topLeftCorner<4, 4>();
    const AxisFit axis = AxisFitFromRegression(fit.x.head<4>(), stat_cov + position_cov);
    // The budget: each component through the same (linear in Σ) map to S, n, O, so
    // the components add in quadrature to the total exactly.
    const AxisFit stat = AxisFitFromRegression(fit.x.head<4>(), stat_cov);
    const AxisFit from_positions = AxisFitFromRegression(fit.x.head<4>(), position_cov);
    ChannelBudget& budget = budgets.emplace_back();
    budget.channel = channels[i];
    AddAxisFitToBudget(stat, budget::kStatistical, &budget);
    if (has_position_std[i])
      AddAxisFitToBudget(from_positions, budget::kSoPositions, &budget);
    // The position itself is the given one: its budget as the positions' provenance
    // gives it, when it does.
    for (const ChannelBudget& given : given_budgets) {
      if (given.channel != channels[i]) continue;
      for (const char* q : budget::kPositionMm)
        if (const QuantityBudget* b = given.Find(q)) budget[q] = *b;
    }
    AccelerometerCalibration a;
    a.channel = channels[i];
    a.sensitivity = axis.sensitivity;
    a.axis = axis.axis;
    a.offset = axis.offset;
    a.position_mm = r[i];
    AccelerometerStd s = StdFromAxisFit(axis);
    const AccelerometerCalibration* from = positions.FindAccelerometer(channels[i]);
    if (from->std.has_value()) s.position_mm = from->std->position_mm;
    a.std = s;
    cal.accelerometers.push_back(a);
    provenance.AddResidualRms(channels[i], fit.residual_rms);
    fits.push_back({channels[i], axis.sensitivity, fit.residual_rms});
  }
  health.Add(
      CheckFitPlausibility(fits, "MP fit", "V/(mm/s²)", health.Marked(), options.health));
  health.Apply(&cal, &provenance, warnings);

  if (!weak_channels.empty()) {
    std::string list;
    for (const std::string& c : weak_channels) list += (list.empty() ? "" : ", ") + c;
    const std::string w =
        files + ": ill-conditioned: the specific force varies by less than " +
        Number(options.warn_excitation_mm_s2) +
        " mm/s² rms along some direction of {H} for " +
        std::to_string(weak_channels.size()) + " channel(s) (" + list +
        "); poorly determined parameters (worst channel): " + worst_text +
        ". Sensitivities and axes along these directions have large errors (see std); "
        "drive the pendulum off its natural frequency instead of letting it swing freely";
    provenance.AddWarning(w);
    if (warnings) warnings->push_back({w});
  }
  if (!without_std.empty()) {
    std::string list;
    for (const std::string& c : without_std) list += (list.empty() ? "" : ", ") + c;
    if (without_std.size() == channels.size()) list = "any channel";
    const std::string w =
        "positions calibration: no std.position_mm for " + list +
        ": their position error is not propagated into S, n, O (the std is the "
        "regression's alone)";
    provenance.AddWarning(w);
    if (warnings) warnings->push_back({w});
  }
  provenance.extra()["uncertainty_budget"] = BudgetJson(budgets);
  provenance.extra()["min_excitation_mm_s2"] = excitation_json;
  provenance.extra()["filter"] = {{"order", options.lowpass.order},
                                  {"cutoff_hz", options.lowpass.cutoff_hz},
                                  {"edge_trim_s", options.edge_trim_s}};
  SHCT_RETURN_IF_ERROR(AddMpRigBudget(session, trials, ranges, channels, r, options, &cal,
                                      &provenance, warnings));
  cal.provenance = provenance.ToJson();
  return result;
}

}  // namespace shct
