#include "multipos/multipos_calibration.h"

#include <cmath>
#include <cstdio>

#include "core/format.h"
#include "multipos/multipos_accelerometers.h"
#include "multipos/multipos_gyros.h"
#include "session/provenance.h"
#include "session/session_trials.h"

namespace shct {
namespace {

// The calibration's "covariance" (shct-covariance/1): per accelerometer its 5×5 block.
nlohmann::ordered_json CovarianceJson(const std::vector<std::string>& acc,
                                      const MultiposAccelerometerFit& fit) {
  nlohmann::ordered_json cov_json = {
      {"format", "shct-covariance/1"},
      {"ordering", "per channel: S, n_x, n_y, n_z, O (ambient; n's block has rank 2)"},
      {"cross_channel", "not written (the channels share the holds' gravity)"},
      {"channels", nlohmann::ordered_json::object()}};
  for (size_t i = 0; i < acc.size(); ++i) {
    nlohmann::ordered_json m = nlohmann::ordered_json::array();
    for (int r1 = 0; r1 < 5; ++r1) {
      nlohmann::ordered_json row = nlohmann::ordered_json::array();
      for (int c = 0; c < 5; ++c) row.push_back(fit.covariance[i](r1, c));
      m.push_back(row);
    }
    cov_json["channels"][acc[i]] = {{"parameters", {"S", "n_x", "n_y", "n_z", "O"}},
                                    {"matrix", m}};
  }
  return cov_json;
}

// The provenance's "gyros": the moves, the initialisation, the σ and the angles.
nlohmann::ordered_json GyroJson(const MultiposResult& result,
                                const MultiposGyroFit& fit) {
  nlohmann::ordered_json per_move = nlohmann::ordered_json::array();
  for (size_t m = 0; m < result.gyro_moves; ++m)
    per_move.push_back({{"from_hold", result.gyro_move_from_hold[m]},
                        {"to_hold", result.gyro_move_from_hold[m] + 1},
                        {"angle_deg", result.gyro_angle_deg[m]}});
  return {{"moves", result.gyro_moves},
          {"initialisation", fit.from_reference ? "reference calibration's gyros"
                                                : "minimal rotations between the holds"},
          {"residual_sigma_rad", fit.residual_sigma_rad},
          {"gyro_noise_sigma_rad", fit.noise_sigma_rad},
          {"residual_share_of_gravity_directions", fit.gravity_dirs_share},
          {"covariance",
           "linear propagation of the gyro residuals' noise and of the "
           "gravity directions' covariance from the accelerometer solve"},
          {"angle_rms_deg", result.gyro_angle_rms_deg},
          {"initial_angle_rms_deg", result.initial_gyro_angle_rms_deg},
          {"integrator",
           "exponential map per sample interval, midpoint rate, "
           "the samples' own timestamps"},
          // Per move, the holds by their 0-based index in "holds".
          {"move_angles_deg", per_move}};
}

// The calibration's provenance: the trial, the hold rule and holds, the noise and its
// inflation, |a| − g₀, the solver, the covariance's method and the gyros' (when
// calibrated).
nlohmann::ordered_json MultiposProvenance(const SessionManifest& session,
                                          const TrialEntry& entry,
                                          const MultiposOptions& options,
                                          const MultiposResult& result,
                                          const MultiposAccelerometerFit& fit,
                                          const MultiposGyroFit& gyros,
                                          const Warnings* warnings) {
  const std::vector<std::string>& acc = session.helmet_description.accelerometers;
  const size_t N = acc.size(), K = result.holds.size();
  Provenance prov(
      "multi-position (gravity in static holds; gyros from the moves "
      "between them)",
      &session);
  size_t hold_frames = 0;
  for (const MultiposHoldResidual& h : result.holds) hold_frames += h.hold.frames();
  prov.AddTrial(entry, hold_frames);
  for (size_t i = 0; i < N; ++i) {
    double ss = 0.0;
    for (size_t k = 0; k < K; ++k)
      ss += result.holds[k].residual[i] * result.holds[k].residual[i];
    prov.AddResidualRms(acc[i], std::sqrt(ss / K));
  }
  nlohmann::ordered_json& x = prov.extra();
  x["channel_unit"] = entry.channel_unit;
  x["gauge"] = result.gauge;
  x["hold_rule"] = {
      {"window_s", options.holds.window_s},
      {"threshold", options.holds.threshold},
      {"min_hold_s", options.holds.min_hold_s},
      {"noise_init_s", options.holds.noise_init_s},
      {"rule",
       "static where the mean over accelerometers of window variance / rest "
       "noise variance is below threshold"}};
  nlohmann::ordered_json hj = nlohmann::ordered_json::array();
  for (const MultiposHoldResidual& h : result.holds) {
    nlohmann::ordered_json r1 = nlohmann::ordered_json::array();
    for (double e : h.residual) r1.push_back(e);
    hj.push_back(
        {{"start_frame", h.hold.start},
         {"end_frame", h.hold.end},
         {"frames", h.hold.frames()},
         {"start_s", h.hold.start_s},
         {"end_s", h.hold.end_s},
         {"gravity_in_helmet", {h.gravity_dir.x(), h.gravity_dir.y(), h.gravity_dir.z()}},
         {"norm_error_mm_s2", h.norm_error_mm_s2},
         {"residuals", r1}});
  }
  x["holds"] = hj;
  nlohmann::ordered_json nj = nlohmann::ordered_json::object();
  for (size_t i = 0; i < N; ++i) nj[acc[i]] = result.accelerometer_noise[i];
  x["noise"] = nj;
  nlohmann::ordered_json infl = nlohmann::ordered_json::object();
  for (size_t i = 0; i < N; ++i) infl[acc[i]] = fit.inflation[i];
  x["noise_inflation"] = infl;
  x["gravity_norm_error_mm_s2"] = {{"rms", result.norm_rms_mm_s2},
                                   {"within_hold", result.norm_within_mm_s2},
                                   {"hold_mean", result.norm_hold_mm_s2},
                                   {"initial_rms", result.initial_norm_rms_mm_s2}};
  x["solver"] = {{"iterations", fit.iterations},
                 {"final_cost", fit.final_cost},
                 {"huber_sigmas", options.huber_sigmas}};
  x["covariance"] =
      fit.covariance_ok
          ? (fit.by_reference ? "ceres::Covariance DENSE_SVD, loss applied, "
                                "null space of the common rotation removed"
                              : "ceres::Covariance DENSE_SVD, loss applied, "
                                "channels' gauge")
          : "not computed";
  if (gyros.calibrated) x["gyros"] = GyroJson(result, gyros);
  if (warnings)
    for (const Warning& w : *warnings) prov.AddWarning(w.message);
  return prov.ToJson();
}

}  // namespace

Status MultiposOptions::Check() const {
  SHCT_RETURN_IF_ERROR(holds.Check());
  if (min_holds < 10)
    return Status::Error(
        "multipos: min_holds must be at least 10 (the linear initial "
        "guess fits 9 unknowns)");
  if (!(min_spread_fraction > 0.0 && min_spread_fraction < 1.0))
    return Status::Error("multipos: min_spread_fraction must be in (0, 1)");
  if (!(huber_sigmas > 0.0)) return Status::Error("multipos: huber_sigmas must be > 0");
  if (!(max_move_s > 0.0)) return Status::Error("multipos: max_move_s must be > 0");
  return Status::Ok();
}

// The stages (multipos/multipos_holds.h, multipos_accelerometers.h, multipos_gyros.h) in
// turn, then the calibration and its provenance.
StatusOr<MultiposResult> CalibrateMultipos(const SessionManifest& session,
                                           const MultiposOptions& options,
                                           const Calibration* reference,
                                           Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(options.Check());
  StatusOr<std::vector<const TrialEntry*>> entries =
      RequireTrials(session, TrialKind::kMultipos, "calibrate-static");
  if (!entries.ok()) return entries.status();
  const TrialEntry& entry = *entries->front();
  if (entries->size() > 1 && warnings)
    warnings->push_back({session.path + ": " + std::to_string(entries->size()) +
                         " multipos trials; only the first (" + entry.file +
                         ") is used"});
  StatusOr<Trial> trial_or = LoadSessionTrial(session, entry, warnings, options.progress);
  if (!trial_or.ok()) return trial_or.status();
  const Trial& trial = *trial_or;
  const HelmetDescription& helmet = session.helmet_description;
  const std::vector<std::string>& acc = helmet.accelerometers;
  const size_t N = acc.size();
  if (N < 3)
    return Status::Error(session.helmet_path + ": " + std::to_string(N) +
                         " accelerometer(s); the multi-position calibration needs at "
                         "least 3 (gravity has three components)");
  std::vector<std::string> gyros;
  for (const std::string& g : helmet.gyroscopes)
    if (trial.Has(g)) gyros.push_back(g);
  if (!gyros.empty() && gyros.size() < 3) {
    if (warnings)
      warnings->push_back({trial.path + ": only " + std::to_string(gyros.size()) +
                           " gyro column(s); ω needs 3: gyros not calibrated"});
    gyros.clear();
  }

  MultiposResult result;
  StatusOr<std::vector<Hold>> holds_or =
      DetectHolds(trial, acc, options.holds, &result.accelerometer_noise);
  if (!holds_or.ok()) return holds_or.status();
  const std::vector<Hold>& holds = *holds_or;
  const std::vector<double>& sigma = result.accelerometer_noise;
  if (holds.size() < options.min_holds)
    return Status::Error(
        trial.path + ": " + std::to_string(holds.size()) +
        " static holds found; at least " + std::to_string(options.min_holds) +
        " are needed (hold each attitude " +
        internal::FormatFixed(options.holds.min_hold_s, 1) + " s or more)");
  const double g0 = session.gravity_mm_s2;

  StatusOr<MultiposAccelerometerFit> fit = FitMultiposAccelerometers(
      trial, acc, holds, sigma, g0, options, reference, warnings);
  if (!fit.ok()) return fit.status();
  result.gauge = fit->gauge;
  Calibration& cal = result.calibration;
  cal.gravity_mm_s2 = g0;
  cal.accelerometers = fit->accelerometers;
  SummariseMultiposHolds(trial, acc, holds, sigma, g0, *fit, &result);

  MultiposGyroFit gyro_fit;
  if (!gyros.empty()) {
    StatusOr<MultiposGyroFit> g = FitMultiposGyros(trial, gyros, holds, *fit, options,
                                                   reference, &result, warnings);
    if (!g.ok()) return g.status();
    gyro_fit = *g;
  }

  cal.provenance =
      MultiposProvenance(session, entry, options, result, *fit, gyro_fit, warnings);
  if (fit->covariance_ok) cal.covariance = CovarianceJson(acc, *fit);
  return result;
}

std::string FormatMultiposSummary(const MultiposResult& r) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "holds found: %zu (start s, end s, frames):\n",
                r.holds.size());
  out += line;
  for (size_t k = 0; k < r.holds.size(); ++k) {
    const Hold& h = r.holds[k].hold;
    std::snprintf(line, sizeof line, "  %2zu  %8.2f  %8.2f  %6zu\n", k + 1, h.start_s,
                  h.end_s, h.frames());
    out += line;
  }
  out += "frame: " + r.gauge + "\n";
  std::snprintf(line, sizeof line,
                "|a| - g over the holds: %.2f mm/s^2 rms (within holds %.2f, hold means "
                "%.2f; linear initial guess %.2f)\n",
                r.norm_rms_mm_s2, r.norm_within_mm_s2, r.norm_hold_mm_s2,
                r.initial_norm_rms_mm_s2);
  out += line;
  if (r.gyro_moves > 0) {
    std::snprintf(line, sizeof line,
                  "gyros: %zu moves, gravity carried by the gyros vs measured: %.3f deg "
                  "rms (initial %.3f deg)\n",
                  r.gyro_moves, r.gyro_angle_rms_deg, r.initial_gyro_angle_rms_deg);
    out += line;
  }
  return out;
}

}  // namespace shct
