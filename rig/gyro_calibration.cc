#include "rig/gyro_calibration.h"

#include <cmath>

#include "core/units.h"
#include "estimators/channel_fit.h"
#include "estimators/linear_least_squares.h"
#include "health/channel_health.h"
#include "models/rig_kinematics.h"
#include "models/sensor_model.h"
#include "rig/rig_regression.h"
#include "session/provenance.h"
#include "session/session_trials.h"

namespace shct {

Status GyroOptions::Check() const {
  if (rate_lowpass.order < 0 || !std::isfinite(rate_lowpass.cutoff_hz) ||
      rate_lowpass.cutoff_hz < 0)
    return Status::Error("gyro options: rate_lowpass order and cutoff_hz must be >= 0");
  if (!(stated_noise_v >= 0.0) || !std::isfinite(stated_noise_v))
    return Status::Error("gyro options: stated_noise_v must be >= 0 V");
  return CheckRigRegressionOptions("gyro", lowpass, edge_trim_s, min_frames,
                                   min_rate_excitation_deg_s, warn_rate_excitation_deg_s,
                                   "min_rate_excitation_deg_s",
                                   "warn_rate_excitation_deg_s", health);
}

StatusOr<GyroResult> CalibrateGyro(const SessionManifest& session,
                                   const GyroOptions& options,
                                   Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(options.Check());
  StatusOr<std::vector<const TrialEntry*>> entries =
      RequireTrials(session, TrialKind::kDpDynamic, "calibrate-gyro");
  if (!entries.ok()) return entries.status();
  const std::vector<std::string>& gyros = session.helmet_description.gyroscopes;
  if (gyros.empty())
    return InputError(session.helmet_path, "the helmet has no gyroscopes");
  const std::string files = TrialFiles(*entries);

  GyroResult result;
  Calibration& cal = result.calibration;
  Provenance provenance(
      "DP gyro (regression of the gyro outputs on the encoder-derived "
      "angular velocity)",
      &session);
  // Broken gyros (health/channel_health.h): dead or railed in a trial, implausible S or
  // residual; marked in the output, the others calibrated as usual.
  ChannelHealthLog health("calibrate-gyro");
  // The dp_dynamic kind does not require gyro columns (health/inspect.h: calibrate-dp
  // and refine use such a trial without them); this regression does.
  auto has_gyros = [&](const TrialEntry& e, const Trial& trial) {
    std::string missing;
    for (const std::string& g : gyros)
      if (!trial.Has(g)) missing += (missing.empty() ? "" : ", ") + g;
    if (missing.empty()) return Status::Ok();
    return InputError(e.file_path,
                      "no gyro column " + missing +
                          " (this dp_dynamic trial holds no output of those gyros; "
                          "calibrate-gyro regresses every gyro on the encoder rate of "
                          "the session's dp_dynamic trials)");
  };
  StatusOr<TrimmedRigTrials> loaded = LoadTrimmedRigTrials(
      session, *entries, {}, gyros, options.lowpass, options.edge_trim_s,
      static_cast<size_t>(options.min_frames), options.health, &health, warnings,
      options.progress, has_gyros, options.trial_cache);
  if (!loaded.ok()) return loaded.status();
  const std::vector<RigTrial>& trials = loaded->trials;
  const std::vector<std::pair<size_t, size_t>>& ranges = loaded->ranges;
  const size_t total = loaded->total;
  for (size_t k = 0; k < trials.size(); ++k) {
    const size_t used = ranges[k].second - ranges[k].first;
    result.frames_used_per_trial.push_back(used);
    provenance.AddTrial(*trials[k].entry, used);
    cal.gravity_mm_s2 = trials[k].entry->rig_description->gravity_mm_s2;
  }

  // V = [ωᵀ 1] [S n; O] (models/sensor_model.h L1), ω from the flat encoder rate.
  const bool flat = options.flat_rate;
  Eigen::MatrixXd A(total, 4);
  size_t row = 0;
  for (size_t k = 0; k < trials.size(); ++k) {
    std::vector<Eigen::Vector3d> omega;
    if (flat) {
      StatusOr<std::vector<Eigen::Vector3d>> w = RigRatesFromTrial(
          *trials[k].entry->rig_description, trials[k].trial, options.rate_lowpass);
      if (!w.ok()) return w.status();
      omega = std::move(w).value();
    }
    for (size_t t = ranges[k].first; t < ranges[k].second; ++t, ++row)
      A.row(row) =
          AxisOffsetDesignRow(flat ? omega[t] : trials[k].states[t].omega_in_helmet);
  }

  const Excitation ex = CentredExcitation(A.leftCols<3>());
  for (int j = 0; j < 3; ++j)
    result.rate_excitation_deg_s.push_back(ex.rms[j] * kRadToDeg);
  const double weakest_deg_s = ex.min() * kRadToDeg;
  if (weakest_deg_s < options.min_rate_excitation_deg_s) {
    const std::string lost = DirectionsBelow(ex, options.min_rate_excitation_deg_s,
                                             kAxisOffsetNames, "", kRadToDeg);
    return Status::Error(files +
                         ": the angular velocity does not excite every direction of {H}"
                         " (rms variation " +
                         Number(weakest_deg_s) + " deg/s < " +
                         Number(options.min_rate_excitation_deg_s) + " along " +
                         VectorText(ex.directions.col(2)) + "): " + lost +
                         " not excited; move both DP axes");
  }
  if (weakest_deg_s < options.warn_rate_excitation_deg_s) {
    const std::string weak = DirectionsBelow(ex, options.warn_rate_excitation_deg_s,
                                             kAxisOffsetNames, "deg/s", kRadToDeg);
    const std::string w = files +
                          ": ill-conditioned: the angular velocity varies by less than " +
                          Number(options.warn_rate_excitation_deg_s) +
                          " deg/s rms along some direction; poorly determined: " + weak;
    provenance.AddWarning(w);
    if (warnings) warnings->push_back({w});
  }

  LinearLeastSquaresOptions lso;
  lso.stated_sigma = options.stated_noise_v;
  StatusOr<LinearLeastSquares> ls = LinearLeastSquares::Factor(A, kAxisOffsetNames, lso);
  if (!ls.ok()) return Status::Error(files + ": " + ls.status().message());
  std::vector<ChannelFitSummary> fits;
  for (const std::string& g : gyros) {
    const LinearFit fit = ls->Solve(StackColumn(trials, ranges, g));
    const AxisFit axis =
        AxisFitFromRegression(fit.x.head<4>(), fit.covariance.topLeftCorner<4, 4>());
    GyroscopeCalibration c;
    c.channel = g;
    c.sensitivity = axis.sensitivity;
    c.axis = axis.axis;
    c.offset = axis.offset;
    c.std = GyroscopeStd{axis.sensitivity_std, axis.axis_std_deg, axis.offset_std};
    cal.gyroscopes.push_back(c);
    provenance.AddResidualRms(g, fit.residual_rms);
    fits.push_back({g, axis.sensitivity, fit.residual_rms});
  }
  health.Add(CheckFitPlausibility(fits, "gyro fit", "V/(rad/s)", health.Marked(),
                                  options.health));
  health.Apply(&cal, &provenance, warnings);
  provenance.extra()["rate_excitation_deg_s"] = result.rate_excitation_deg_s;
  provenance.extra()["filter"] = {{"order", options.lowpass.order},
                                  {"cutoff_hz", options.lowpass.cutoff_hz},
                                  {"edge_trim_s", options.edge_trim_s}};
  if (flat)
    provenance.extra()["rate_filter"] = {{"order", options.rate_lowpass.order},
                                         {"cutoff_hz", options.rate_lowpass.cutoff_hz},
                                         {"difference", "5-point"}};
  // The rig description's components of the budget (rig/rig_regression.h AddRigBudget):
  // the same regression on ω_H from a moved description or time base, or re-quantised
  // encoders.
  std::vector<Eigen::VectorXd> volts;
  for (const std::string& g : gyros) volts.push_back(StackColumn(trials, ranges, g));
  const RigRefit refit =
      [&](const RigRefitInput& in) -> StatusOr<std::vector<RigChannelEstimate>> {
    Eigen::MatrixXd X(total, 4);
    size_t r = 0;
    for (size_t k = 0; k < trials.size(); ++k) {
      std::vector<Eigen::Vector3d> w;
      if (flat) {
        StatusOr<std::vector<Eigen::Vector3d>> rates =
            RigRatesFromTrial(in.rigs[k], in.encoders[k], options.rate_lowpass);
        if (!rates.ok()) return rates.status();
        w = std::move(rates).value();
      } else {
        StatusOr<std::vector<RigState>> states =
            RigStatesFromTrial(in.rigs[k], in.encoders[k], options.lowpass);
        if (!states.ok()) return states.status();
        for (const RigState& st : *states) w.push_back(st.omega_in_helmet);
      }
      for (size_t t = ranges[k].first; t < ranges[k].second; ++t)
        X.row(r++) = AxisOffsetDesignRow(w[t]);
    }
    StatusOr<LinearLeastSquares> f = LinearLeastSquares::Factor(X, kAxisOffsetNames);
    if (!f.ok()) return f.status();
    std::vector<RigChannelEstimate> out;
    for (size_t j = 0; j < gyros.size(); ++j) {
      const LinearFit fit = f->Solve(volts[j]);
      const AxisFit a =
          AxisFitFromRegression(fit.x.head<4>(), fit.covariance.topLeftCorner<4, 4>());
      out.push_back({gyros[j], a.sensitivity, a.axis, a.offset});
    }
    return out;
  };
  std::vector<const RigTrial*> used;
  for (const RigTrial& t : trials) used.push_back(&t);
  SHCT_RETURN_IF_ERROR(AddRigBudget(session, used, refit, BudgetWithProgress(options),
                                    &cal, &provenance, warnings,
                                    /*rates_only=*/true));
  cal.provenance = provenance.ToJson();
  return result;
}

}  // namespace shct
