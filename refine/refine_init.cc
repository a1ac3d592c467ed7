// Start values of the refinement (refine/refine_init.h).
#include "refine/refine_init.h"

#include "estimators/robust_statistics.h"
#include "models/sensor_model.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "rig/rig_regression.h"

namespace shct {
namespace {

// Offset of a channel from the rest trials of one session: median(V) − S nᵀ f_rest
// ((M1) and (M4) solved for O; at rest W = 0 and a gyro's ω = 0).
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
        o.push_back(t.acc_v[c][f] - SingleAxisVoltage(S, n, 0.0, t.frames[f].a0_minus_g));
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
          o.push_back(t.gyro_v[c][f] -
                      GyroscopeModel(S, n, 0.0, t.omega_rad_s[f]));  // (M4) at O = 0
      } else {
        o.push_back(t.acc_v[c][f] -
                    AccelerometerModel(S, n, 0.0, r, t.frames[f]));  // (M1) at O = 0
      }
    }
  }
  return o.empty() ? 0.0 : Median(o);
}

// Gyros that no trial turns (refine/refine.h "Trials"): only mp and dp_dynamic frames
// carry information on S and n (rest has ω = 0, the dp_static holds |ω| ≤ 0.5 deg/s); a
// gyro whose column is in none of them gets at most its offsets. Sets start->unturned
// and start->looked_at; returns their names, comma-separated.
std::string FindUnturnedGyros(const RefineData& data, RefineStart* start) {
  std::string turning_trials;  // "session_1: mp_x.csv, dp_dynamic.csv; session_2: ..."
  for (size_t k = 0; k < data.sessions.size(); ++k) {
    std::string files;
    for (const RefineTrial& t : data.trials)
      if (t.session == static_cast<int>(k) &&
          (t.kind == TrialKind::kMp || t.kind == TrialKind::kDpDynamic))
        files += (files.empty() ? "" : ", ") + t.file;
    if (!files.empty())
      turning_trials +=
          (turning_trials.empty() ? "" : "; ") + data.sessions[k] + ": " + files;
  }
  start->looked_at =
      turning_trials.empty()
          ? "no mp or dp_dynamic trial is used, the only kinds that turn the helmet"
          : "looked at the mp and dp_dynamic trials, the only kinds that turn the "
            "helmet — " +
                turning_trials;
  std::string unturned_names;
  for (size_t j = 0; j < data.gyroscopes.size(); ++j) {
    bool turned = false;
    for (const RefineTrial& t : data.trials)
      turned = turned || ((t.kind == TrialKind::kMp || t.kind == TrialKind::kDpDynamic) &&
                          !t.gyro_v[j].empty());
    if (turned) continue;
    start->unturned.push_back(j);
    unturned_names += (unturned_names.empty() ? "" : ", ") + data.gyroscopes[j];
  }
  return unturned_names;
}

// The linear gyro calibration (start values without a given calibration of the gyros)
// regresses every gyro on the dp_dynamic trials of one session: the first session for
// which it succeeds (usually the first; a later one when the earlier sessions'
// dp_dynamic trials hold no gyro columns). It reads the dp_dynamic trials whether or not
// use_dp_dynamic fits them: they are only its start.
StatusOr<Calibration> LinearGyroStart(const std::vector<SessionManifest>& sessions,
                                      const RefineData& data,
                                      const RefineOptions& options,
                                      const std::string& unturned_names,
                                      RefineStart* start,
                                      Warnings* warnings,
                                      RigTrialCache* start_trials) {
  GyroOptions go;
  go.lowpass = options.lowpass;
  go.edge_trim_s = options.edge_trim_s;
  go.trial_cache = start_trials;
  // The rig description's part of refine's gyro budget (refine/refine.h "Uncertainty
  // budget"): of the linear calibration's rig components refine keeps the time base's
  // mode and the quantisation (its other modes are its own, refine/refine_modes.h; the
  // other re-fits run but are not used). Not wanted without a covariance.
  go.budget.enabled = options.compute_covariance;
  go.budget.skip_encoder_zeros = options.rig.encoder_zeros;
  go.budget.skip_mount_rotation = options.rig.mount_rotation;
  go.budget.skip_mount_origin = options.rig.mount_origin;
  std::optional<Status> first_error;
  for (size_t k = 0; k < sessions.size(); ++k) {
    StatusOr<GyroResult> gr = CalibrateGyro(sessions[k], go, warnings);
    if (gr.ok()) {
      start->gyro_init_session = data.sessions[k];
      // Only the rig components of S and axis: refine's offsets are fixed by the rest
      // trials (ω = 0, no rig term), and its statistical σ is its own covariance's.
      for (const ChannelBudget& b : ProvenanceBudgets(gr->calibration.provenance)) {
        ChannelBudget rig;
        rig.channel = b.channel;
        for (const char* q : {budget::kSensitivity, budget::kAxisDeg}) {
          const QuantityBudget* x = b.Find(q);
          if (!x) continue;
          for (const auto& [name, sigma] : x->components)
            if (name != budget::kStatistical) rig[q].Add(name, sigma);
        }
        start->gyro_rig_budgets.push_back(std::move(rig));
      }
      start->gyro_rig_modes = gr->calibration.modes;
      return gr->calibration;
    }
    if (!first_error) first_error = gr.status();
  }
  // A gyro no trial turns and no value to hold it at: refused, rather than given a
  // number no trial supports.
  if (!start->unturned.empty())
    return Status::Error(
        "refine: " + unturned_names +
        ": no trial that turns the helmet has their column (" + start->looked_at +
        "; rest and dp_static only give offsets): their sensitivity and axis cannot "
        "be calibrated; give mp or dp_dynamic trials with these columns, or --init "
        "with a calibration of the gyros (they are then held at it and reported "
        "unobservable)");
  return Status::Error("refine: initial values (linear gyro calibration): " +
                       first_error->message());
}

}  // namespace

StatusOr<RefineStart> StartValues(const std::vector<SessionManifest>& sessions,
                                  const RefineData& data,
                                  const std::optional<Calibration>& init,
                                  const RefineOptions& options,
                                  Warnings* warnings,
                                  RigTrialCache* start_trials) {
  const size_t na = data.accelerometers.size(), ng = data.gyroscopes.size();
  const size_t ns = data.sessions.size();
  RefineStart start;
  start.acc.resize(na);
  start.gyr.resize(ng);
  std::optional<Calibration> dp_init, gyro_init;
  if (!init && na > 0) {
    DpOptions dp_options = options.dp;
    dp_options.trial_cache = start_trials;
    // Start values only: no budget (refine's modes are its own, refine/refine_modes.h).
    dp_options.budget.enabled = false;
    StatusOr<DpResult> dp = CalibrateDp(sessions.front(), dp_options, warnings);
    if (!dp.ok())
      return Status::Error("refine: initial values (linear DP calibration): " +
                           dp.status().message());
    dp_init = dp->calibration;
  }
  start.init_has_gyros = init && !init->gyroscopes.empty();
  const std::string unturned_names = FindUnturnedGyros(data, &start);
  if (!start.init_has_gyros && ng > 0) {
    StatusOr<Calibration> g = LinearGyroStart(sessions, data, options, unturned_names,
                                              &start, warnings, start_trials);
    if (!g.ok()) return g.status();
    gyro_init = std::move(g).value();
  }
  if (start_trials) start_trials->Clear();
  // The offset of channel c in session k: init's, else from the rest trials.
  auto offset = [&](int k, const std::string& channel, bool gyro, size_t c, double S,
                    const Eigen::Vector3d& n, const Eigen::Vector3d& r) {
    std::optional<double> o =
        init ? init->SessionOffset(data.sessions[k], channel) : std::nullopt;
    return o                  ? *o
           : options.use_rest ? RestOffset(data, k, gyro, c, S, n)
                              : FallbackOffset(data, k, gyro, c, S, n, r);
  };
  const Calibration& acc_source = init ? *init : *dp_init;
  for (size_t i = 0; i < na; ++i) {
    const AccelerometerCalibration* a =
        acc_source.FindAccelerometer(data.accelerometers[i]);
    if (!a)
      return Status::Error("refine: the initial calibration has no accelerometer " +
                           data.accelerometers[i]);
    if (!(a->sensitivity > 0.0) || !a->position_mm.allFinite())
      return Status::Error("refine: the initial calibration of " + a->channel +
                           " has no usable sensitivity or position");
    RefineAccParams& p = start.acc[i];
    p.s = a->sensitivity / kRefineAccUnit;
    p.n = a->axis.normalized();
    p.r = a->position_mm;
    p.offset.resize(ns);
    for (size_t k = 0; k < ns; ++k)
      p.offset[k] =
          offset(static_cast<int>(k), a->channel, false, i, a->sensitivity, p.n, p.r);
  }
  const Calibration* gyro_source = start.init_has_gyros ? &*init
                                   : gyro_init          ? &*gyro_init
                                                        : nullptr;
  for (size_t j = 0; j < ng; ++j) {
    const GyroscopeCalibration* g = gyro_source->FindGyroscope(data.gyroscopes[j]);
    if (!g)
      return Status::Error("refine: the initial calibration has no gyroscope " +
                           data.gyroscopes[j]);
    RefineGyroParams& p = start.gyr[j];
    p.s = g->sensitivity / kRefineGyroUnit;
    p.n = g->axis.normalized();
    p.offset.resize(ns);
    for (size_t k = 0; k < ns; ++k)
      p.offset[k] = offset(static_cast<int>(k), g->channel, true, j, g->sensitivity, p.n,
                           Eigen::Vector3d::Zero());
  }
  return start;
}

void MarkStartTrials(const std::vector<SessionManifest>& sessions,
                     const std::optional<Calibration>& init,
                     RigTrialCache* start_trials) {
  if (sessions.empty() || (init && !init->gyroscopes.empty())) return;
  for (const TrialEntry& e : sessions.front().trials)
    if ((!init && e.kind == TrialKind::kDpStatic) || e.kind == TrialKind::kDpDynamic)
      start_trials->Keep(e.file_path);
}

Calibration RefineCalibration(const RefineData& data,
                              const std::vector<RefineAccParams>& acc,
                              const std::vector<RefineGyroParams>& gyr) {
  const size_t ns = data.sessions.size();
  Calibration c;
  c.gravity_mm_s2 = data.gravity_mm_s2;
  for (size_t i = 0; i < acc.size(); ++i) {
    AccelerometerCalibration a;
    a.channel = data.accelerometers[i];
    a.sensitivity = acc[i].s * kRefineAccUnit;
    a.axis = acc[i].n.normalized();
    a.position_mm = acc[i].r;
    a.offset = acc[i].offset[ns - 1];
    c.accelerometers.push_back(a);
  }
  for (size_t j = 0; j < gyr.size(); ++j) {
    GyroscopeCalibration g;
    g.channel = data.gyroscopes[j];
    g.sensitivity = gyr[j].s * kRefineGyroUnit;
    g.axis = gyr[j].n.normalized();
    g.offset = gyr[j].offset[ns - 1];
    c.gyroscopes.push_back(g);
  }
  if (ns > 1) {
    for (size_t k = 0; k < ns; ++k) {
      SessionOffsets so;
      so.session = data.sessions[k];
      for (size_t i = 0; i < acc.size(); ++i)
        so.channels.push_back({data.accelerometers[i], {acc[i].offset[k], std::nullopt}});
      for (size_t j = 0; j < gyr.size(); ++j)
        so.channels.push_back({data.gyroscopes[j], {gyr[j].offset[k], std::nullopt}});
      c.session_offsets.push_back(so);
    }
  }
  return c;
}

}  // namespace shct
