#include "report/report.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "core/uncertainty_budget.h"
#include "core/version.h"
#include "estimators/channel_fit.h"
#include "health/channel_health.h"
#include "health/channel_selection.h"
#include "models/geometry.h"
#include "models/sensor_model.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "report/decimate.h"
#include "report/multipos_section.h"
#include "report/plan_section.h"
#include "report/report_json.h"
#include "report/verification_section.h"

namespace shct {
namespace {

using Json = nlohmann::ordered_json;

using report_json::RoundedArray;
using report_json::TimeArray;
using report_json::Vec3;

// The nearest of ±x, ±y, ±z of {H} to a unit axis.
Eigen::Vector3d NearestFrameAxis(const Eigen::Vector3d& n) {
  Eigen::Index k = 0;
  n.cwiseAbs().maxCoeff(&k);
  Eigen::Vector3d e = Eigen::Vector3d::Zero();
  e[k] = n[k] < 0 ? -1.0 : 1.0;
  return e;
}

std::string BaseName(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

Json HistogramJson(const std::vector<double>& v, size_t bins, double scale) {
  std::vector<double> scaled(v.size());
  for (size_t k = 0; k < v.size(); ++k) scaled[k] = v[k] * scale;
  const Histogram h = MakeHistogram(scaled, bins);
  Json counts = Json::array();
  for (size_t c : h.counts) counts.push_back(c);
  return Json{{"lo", h.lo}, {"hi", h.hi}, {"counts", counts}};
}

}  // namespace

Status ReportOptions::Check() const {
  if (max_buckets < 10)
    return Status::Error("report: max_buckets must be ≥ 10, got " +
                         std::to_string(max_buckets));
  if (histogram_bins < 1) return Status::Error("report: histogram_bins must be ≥ 1");
  if (!(warn_residual_sigma > 0.0))
    return Status::Error("report: warn_residual_sigma must be > 0");
  if (!(max_time_jitter >= 0.0))
    return Status::Error(
        "report: max_time_jitter must be ≥ 0 (a fraction of the sampling interval)");
  SHCT_RETURN_IF_ERROR(rest_check.Check());
  return verify.Check();
}

Status CheckSameHelmet(const SessionManifest& session,
                       const Calibration& calibration,
                       const std::string& calibration_path) {
  const HelmetDescription& h = session.helmet_description;
  const std::string what = " (the session and the calibration are for different helmets)";
  for (const std::string& c : h.accelerometers)
    if (!calibration.FindAccelerometer(c))
      return InputError(session.path, "its helmet " + session.helmet +
                                          " has accelerometer " + c + ", which " +
                                          calibration_path + " lacks" + what);
  for (const std::string& c : h.gyroscopes)
    if (!calibration.FindGyroscope(c))
      return InputError(session.path, "its helmet " + session.helmet + " has gyroscope " +
                                          c + ", which " + calibration_path + " lacks" +
                                          what);
  for (const AccelerometerCalibration& a : calibration.accelerometers)
    if (std::find(h.accelerometers.begin(), h.accelerometers.end(), a.channel) ==
        h.accelerometers.end())
      return InputError(calibration_path, "has accelerometer " + a.channel +
                                              ", which the helmet " + session.helmet +
                                              " of " + session.path + " lacks" + what);
  for (const GyroscopeCalibration& g : calibration.gyroscopes)
    if (std::find(h.gyroscopes.begin(), h.gyroscopes.end(), g.channel) ==
        h.gyroscopes.end())
      return InputError(calibration_path, "has gyroscope " + g.channel +
                                              ", which the helmet " + session.helmet +
                                              " of " + session.path + " lacks" + what);
  return Status::Ok();
}

namespace {

// ReportInputs::exclude_channels applied (header); `excluded` receives the channels
// left out. Error: a name that is neither the calibration's nor a helmet's.
Status ExcludeReportChannels(const ReportInputs& in,
                             Calibration* cal,
                             std::vector<SessionManifest>* sessions,
                             std::vector<std::string>* excluded) {
  const auto has = [](const std::vector<std::string>& v, const std::string& x) {
    return std::find(v.begin(), v.end(), x) != v.end();
  };
  std::vector<std::string> from_cal;
  for (const std::string& ch : in.exclude_channels) {
    bool in_helmet = false;
    for (const SessionManifest& s : *sessions)
      in_helmet = in_helmet || has(s.helmet_description.accelerometers, ch) ||
                  has(s.helmet_description.gyroscopes, ch);
    const bool in_cal = cal->FindAccelerometer(ch) || cal->FindGyroscope(ch) ||
                        has(ExcludedChannels(*cal), ch);
    if (in_cal) {
      from_cal.push_back(ch);
    } else if (!in_helmet) {
      return ExcludeChannels({ch}, cal, in.calibration_path);  // the error naming it
    }
  }
  SHCT_RETURN_IF_ERROR(ExcludeChannels(from_cal, cal, in.calibration_path));
  std::vector<std::string> all = ExcludedChannels(*cal);
  for (const std::string& ch : in.exclude_channels)
    if (!has(all, ch)) all.push_back(ch);
  for (SessionManifest& s : *sessions) {
    std::vector<std::string> here;
    for (const std::string& ch : all)
      if (has(s.helmet_description.accelerometers, ch) ||
          has(s.helmet_description.gyroscopes, ch))
        here.push_back(ch);
    SHCT_RETURN_IF_ERROR(ExcludeChannels(here, &s));
  }
  *excluded = std::move(all);
  return Status::Ok();
}

// The report's inputs read and checked (BuildReportData's errors, in its order): the
// calibration without the excluded channels, the sessions (of the same helmet), the
// nominal axes if given.
struct ReportSources {
  Calibration cal;
  std::vector<SessionManifest> sessions;
  std::vector<std::string> excluded;
  std::optional<Calibration> nominal;
  Warnings collect_warnings;
};

StatusOr<ReportSources> ReadReportSources(const ReportInputs& in,
                                          const ReportOptions& options) {
  SHCT_RETURN_IF_ERROR(options.Check());
  if (in.session_paths.empty()) return Status::Error("report: no session given");
  if (in.measured_path.empty() != in.reference_path.empty())
    return Status::Error(
        "report: the verification needs both the measured and the reference kinematics");
  ReportSources src;
  StatusOr<Calibration> cal = ReadCalibrationJson(in.calibration_path);
  if (!cal.ok()) return cal.status();
  src.cal = std::move(*cal);
  for (const std::string& p : in.session_paths) {
    StatusOr<SessionManifest> s = ReadSessionYaml(p);
    if (!s.ok()) return s.status();
    s->max_time_jitter = options.max_time_jitter;
    src.sessions.push_back(std::move(*s));
  }
  SHCT_RETURN_IF_ERROR(ExcludeReportChannels(in, &src.cal, &src.sessions, &src.excluded));
  if (IsMultiposCalibration(src.cal))
    for (SessionManifest& s : src.sessions) {
      StatusOr<std::string> left =
          LeaveOutUncalibratedGyros(src.cal, in.calibration_path, &s);
      if (!left.ok()) return left.status();
      if (!left->empty()) src.collect_warnings.push_back({*left});
    }
  for (const SessionManifest& s : src.sessions)
    SHCT_RETURN_IF_ERROR(CheckSameHelmet(s, src.cal, in.calibration_path));

  if (!in.nominal_path.empty()) {
    StatusOr<Calibration> n = ReadCalibrationJson(in.nominal_path);
    if (!n.ok()) return n.status();
    for (const AccelerometerCalibration& a : src.cal.accelerometers)
      if (!n->FindAccelerometer(a.channel))
        return InputError(in.nominal_path,
                          "no accelerometer " + a.channel +
                              " (the nominal axes must cover every channel)");
    for (const GyroscopeCalibration& g : src.cal.gyroscopes)
      if (!n->FindGyroscope(g.channel))
        return InputError(
            in.nominal_path,
            "no gyroscope " + g.channel + " (the nominal axes must cover every channel)");
    src.nominal = std::move(*n);
  }
  return src;
}

// The frames of the trials and the channels' noise: every rig trial's frame as
// recorded, or, for a multi-position calibration, its section (`multipos`) and its
// noise in the channels' unit.
StatusOr<RefineData> CollectReportTrials(const ReportInputs& in,
                                         const ReportOptions& options,
                                         ReportSources* src,
                                         std::optional<MultiposSection>* multipos) {
  // Every file frame as recorded: no binning (a spike stays one sample) and the raw
  // gyro voltages (not passed through the encoder rate's transfer function), so the
  // residuals are those of the voltages in the files and σ is the per-sample noise.
  RefineOptions collect;
  collect.bin_frames = 1;
  collect.match_gyro_transfer = false;
  collect.progress = options.progress;
  collect.rest_check = options.rest_check;
  // Each rest in its stated attitude against the calibration reported
  // (health/rest_attitude.h).
  collect.rest_attitude_reference = &src->cal;
  // A multi-position calibration (report/multipos_section.h) has no rig trials: its
  // section replaces the residuals per trial, and its channels' noise is in their unit.
  const std::vector<SessionManifest>& sessions = src->sessions;
  if (IsMultiposCalibration(src->cal)) {
    if (sessions.size() != 1)
      return InputError(
          in.calibration_path,
          "a multi-position calibration is reported with its one session (" +
              std::to_string(sessions.size()) + " given)");
    StatusOr<MultiposSection> m = BuildMultiposSection(
        sessions.front(), src->cal, in.calibration_path, options, &src->collect_warnings);
    if (!m.ok()) return m.status();
    *multipos = std::move(*m);
  }
  StatusOr<RefineData> data =
      *multipos ? StatusOr<RefineData>(RefineData())
                : CollectRefineData(sessions, collect, &src->collect_warnings);
  if (!data.ok()) return data.status();
  if (*multipos) {
    const HelmetDescription& h = sessions.front().helmet_description;
    data->sessions = {sessions.front().session};
    data->accelerometers = h.accelerometers;
    data->gyroscopes = h.gyroscopes;
    data->gravity_mm_s2 = src->cal.gravity_mm_s2;
    data->acc_sigma_v = (*multipos)->acc_noise;
    data->gyro_sigma_v = (*multipos)->gyro_noise;
  }
  return data;
}

// Offsets per session: its session_offsets in the calibration, else the top level;
// returns the sessions' rows of the summary.
Json SessionOffsetsJson(const Calibration& cal,
                        const std::vector<SessionManifest>& sessions,
                        const RefineData& data,
                        std::vector<std::vector<double>>* acc_offset,
                        std::vector<std::vector<double>>* gyro_offset) {
  acc_offset->assign(sessions.size(), {});
  gyro_offset->assign(sessions.size(), {});
  Json sessions_json = Json::array();
  for (size_t k = 0; k < sessions.size(); ++k) {
    const std::string& name = sessions[k].session;
    const bool so =
        std::any_of(cal.session_offsets.begin(), cal.session_offsets.end(),
                    [&](const SessionOffsets& x) { return x.session == name; });
    bool all = so;
    for (const std::string& ch : data.accelerometers) {
      const std::optional<double> o = cal.SessionOffset(name, ch);
      all = all && o.has_value();
      (*acc_offset)[k].push_back(o ? *o : cal.FindAccelerometer(ch)->offset);
    }
    for (const std::string& ch : data.gyroscopes) {
      const std::optional<double> o = cal.SessionOffset(name, ch);
      all = all && o.has_value();
      (*gyro_offset)[k].push_back(o ? *o : cal.FindGyroscope(ch)->offset);
    }
    sessions_json.push_back(
        {{"name", sessions[k].session},
         {"file", sessions[k].path},
         {"offsets", so ? (all ? "the calibration's session_offsets of this session"
                               : "the calibration's session_offsets of this session "
                                 "(top-level offsets for the channels it lacks)")
                        : "the calibration's top-level offsets (no session_offsets "
                          "for this session)"}});
  }
  return sessions_json;
}

// The warnings the report opens with: the calibration's own, the collection's, the
// broken channels (health/channel_health.h: the calibration's marks, then what the
// trials show now), the channels left out.
Json OpeningWarnings(const Calibration& cal,
                     const Warnings& collect_warnings,
                     const RefineData& data,
                     const std::vector<std::string>& excluded) {
  Json report_warnings = Json::array();
  if (cal.provenance.is_object()) {
    for (const char* key : {"warnings", "unobservable"}) {
      auto it = cal.provenance.find(key);
      if (it != cal.provenance.end() && it->is_array())
        for (const Json& w : *it)
          if (w.is_string())
            report_warnings.push_back(std::string("calibration: ") +
                                      w.get<std::string>());
    }
  }
  for (const Warning& w : collect_warnings) report_warnings.push_back(w.message);
  for (const std::string& line : MarkedChannelLines(cal))
    report_warnings.push_back(line + "; its values are not a calibration");
  for (const ChannelFinding& f : data.channel_health)
    report_warnings.push_back(f.trial + ": " + FindingText(f));
  if (!excluded.empty())
    report_warnings.push_back("channels left out (excluded): " + JoinChannels(excluded));
  return report_warnings;
}

// Sums of squares of the residuals, V² and in σ², and their counts.
struct ResidualTotals {
  double acc_ss = 0, acc_ss_sigma = 0, gyro_ss = 0, gyro_ss_sigma = 0;
  size_t acc_n = 0, gyro_n = 0;
};

// Residuals per trial and channel (model − V with the session's offsets): each
// trial's plot data into `trials_json`, its row into `trials_summary`, a warning per
// channel above warn_residual_sigma; `points` counts the values plotted.
void TrialResiduals(const Calibration& cal,
                    const RefineData& data,
                    const std::vector<std::vector<double>>& acc_offset,
                    const std::vector<std::vector<double>>& gyro_offset,
                    const ReportOptions& options,
                    Json* trials_json,
                    Json* trials_summary,
                    Json* report_warnings,
                    ResidualTotals* totals,
                    size_t* points) {
  const size_t na = data.accelerometers.size(), ng = data.gyroscopes.size();
  for (size_t ti = 0; ti < data.trials.size(); ++ti) {
    const RefineTrial& t = data.trials[ti];
    const size_t nf = t.frames.size();
    std::vector<std::vector<double>> res;
    std::vector<std::string> names;
    std::vector<double> sigmas;
    for (size_t i = 0; i < na; ++i) {
      const AccelerometerCalibration& a = *cal.FindAccelerometer(data.accelerometers[i]);
      std::vector<double> r(nf);
      for (size_t f = 0; f < nf; ++f)
        r[f] = AccelerometerModel(a.sensitivity, a.axis, acc_offset[t.session][i],
                                  a.position_mm, t.frames[f]) -
               t.acc_v[i][f];
      res.push_back(std::move(r));
      names.push_back(a.channel);
      sigmas.push_back(data.acc_sigma_v[i]);
    }
    // Gyro residuals only where the trial has that gyro's column (refine/refine.h
    // "Trials": mp and so_motion trials may hold the accelerometers only).
    const bool gyros = !t.omega_rad_s.empty() && ng > 0;
    if (gyros) {
      for (size_t j = 0; j < ng; ++j) {
        if (t.gyro_v[j].empty()) continue;
        const GyroscopeCalibration& g = *cal.FindGyroscope(data.gyroscopes[j]);
        std::vector<double> r(nf);
        for (size_t f = 0; f < nf; ++f)
          r[f] = GyroscopeModel(g.sensitivity, g.axis, gyro_offset[t.session][j],
                                t.omega_rad_s[f]) -
                 t.gyro_v[j][f];
        res.push_back(std::move(r));
        names.push_back(g.channel);
        sigmas.push_back(data.gyro_sigma_v[j]);
      }
    }
    std::vector<const std::vector<double>*> ptrs;
    for (const auto& r : res) ptrs.push_back(&r);
    const Envelope env = MinMaxEnvelope(t.t_s, ptrs, options.max_buckets);
    Json channels = Json::array();
    for (size_t c = 0; c < res.size(); ++c) {
      double ss = 0.0;
      for (double x : res[c]) ss += x * x;
      const double rms = nf ? std::sqrt(ss / nf) : 0.0;
      const double rms_sigma = rms / sigmas[c];
      const bool is_acc = c < na;
      (is_acc ? totals->acc_ss : totals->gyro_ss) += ss;
      (is_acc ? totals->acc_ss_sigma : totals->gyro_ss_sigma) +=
          ss / (sigmas[c] * sigmas[c]);
      (is_acc ? totals->acc_n : totals->gyro_n) += nf;
      if (rms_sigma > options.warn_residual_sigma) {
        char buf[160];
        std::snprintf(buf, sizeof buf, ": residual rms %.3g mV = %.1f σ (> %.3g σ)",
                      rms * 1e3, rms_sigma, options.warn_residual_sigma);
        report_warnings->push_back(t.file + " " + names[c] + buf);
      }
      channels.push_back(
          {{"name", names[c]},
           {"rms_mv", rms * 1e3},
           {"rms_sigma", rms_sigma},
           {"sigma_mv", sigmas[c] * 1e3},
           {"residual_mv", RoundedArray(env.y[c], 1e3)},
           {"histogram", HistogramJson(res[c], options.histogram_bins, 1e3)}});
      *points += env.y[c].size() + options.histogram_bins;
    }
    *points += env.x.size();
    const std::string id = "trial-" + std::to_string(ti + 1);
    trials_summary->push_back({{"id", id},
                               {"session", data.sessions[t.session]},
                               {"kind", TrialKindName(t.kind)},
                               {"file", t.file},
                               {"frames", nf}});
    trials_json->push_back({{"id", id},
                            {"session", data.sessions[t.session]},
                            {"kind", TrialKindName(t.kind)},
                            {"file", t.file},
                            {"frames", nf},
                            {"decimated", env.decimated},
                            {"t", TimeArray(env.x)},
                            {"channels", channels}});
  }
}

// The channels' rows: S, axis and its angle to the nominal axis (the nominal
// calibration's, else the nearest axis of {H}), offset, position, std, noise σ, and the
// uncertainty budget of each std (core/uncertainty_budget.h; null when the calibration
// has none): {"sensitivity": {"statistical": σ, ...}, ...}, σ in the std's unit.
Json BudgetOf(const std::vector<ChannelBudget>& budgets, const std::string& channel) {
  const ChannelBudget* b = FindBudget(budgets, channel);
  if (b == nullptr) return nullptr;
  return BudgetJson({*b})[channel];
}

Json ChannelsJson(const Calibration& cal,
                  const RefineData& data,
                  const std::optional<Calibration>& nominal,
                  const HelmetDescription& helmet) {
  Json acc_json = Json::array(), gyro_json = Json::array();
  const std::vector<ChannelBudget> budgets = ProvenanceBudgets(cal.provenance);
  for (size_t i = 0; i < data.accelerometers.size(); ++i) {
    const AccelerometerCalibration& a = *cal.FindAccelerometer(data.accelerometers[i]);
    const Eigen::Vector3d nominal_axis =
        nominal ? nominal->FindAccelerometer(a.channel)->axis.normalized()
                : NearestFrameAxis(a.axis);
    const int site = helmet.SiteOfChannel(a.channel);
    Json sd = nullptr;
    if (a.std)
      sd = {{"sensitivity", a.std->sensitivity},
            {"axis_deg", a.std->axis_deg},
            {"offset", a.std->offset},
            {"position_mm",
             a.std->position_mm ? Vec3(*a.std->position_mm) : Json(nullptr)}};
    acc_json.push_back(
        {{"channel", a.channel},
         {"site", site >= 0 ? Json(helmet.sites[site].name) : Json(nullptr)},
         {"sensitivity", a.sensitivity},
         {"axis", Vec3(a.axis)},
         {"nominal", Vec3(nominal_axis)},
         {"angle_deg", AngleBetweenDeg(a.axis, nominal_axis)},
         {"offset", a.offset},
         {"position_mm", Vec3(a.position_mm)},
         {"std", sd},
         {"budget", BudgetOf(budgets, a.channel)},
         {"noise_sigma_v", data.acc_sigma_v[i]}});
  }
  for (size_t j = 0; j < data.gyroscopes.size(); ++j) {
    const GyroscopeCalibration& g = *cal.FindGyroscope(data.gyroscopes[j]);
    const Eigen::Vector3d nominal_axis =
        nominal ? nominal->FindGyroscope(g.channel)->axis.normalized()
                : NearestFrameAxis(g.axis);
    Json sd = nullptr;
    if (g.std)
      sd = {{"sensitivity", g.std->sensitivity},
            {"axis_deg", g.std->axis_deg},
            {"offset", g.std->offset}};
    gyro_json.push_back({{"channel", g.channel},
                         {"sensitivity", g.sensitivity},
                         {"axis", Vec3(g.axis)},
                         {"nominal", Vec3(nominal_axis)},
                         {"angle_deg", AngleBetweenDeg(g.axis, nominal_axis)},
                         {"offset", g.offset},
                         {"std", sd},
                         {"budget", BudgetOf(budgets, g.channel)},
                         {"noise_sigma_v", data.gyro_sigma_v[j]}});
  }
  return {{"accelerometers", acc_json}, {"gyroscopes", gyro_json}};
}

}  // namespace

StatusOr<Json> BuildReportData(const ReportInputs& in,
                               const ReportOptions& options,
                               Warnings* warnings) {
  StatusOr<ReportSources> src = ReadReportSources(in, options);
  if (!src.ok()) return src.status();
  const Calibration* cal = &src->cal;
  const std::vector<SessionManifest>& sessions = src->sessions;
  std::optional<MultiposSection> multipos;
  StatusOr<RefineData> data = CollectReportTrials(in, options, &*src, &multipos);
  if (!data.ok()) return data.status();
  const HelmetDescription& helmet = sessions.front().helmet_description;
  const size_t na = data->accelerometers.size(), ng = data->gyroscopes.size();

  std::vector<std::vector<double>> acc_offset, gyro_offset;
  const Json sessions_json =
      SessionOffsetsJson(*cal, sessions, *data, &acc_offset, &gyro_offset);
  Json report_warnings =
      OpeningWarnings(*cal, src->collect_warnings, *data, src->excluded);

  size_t points = 0;
  Json trials_json = Json::array(), trials_summary = Json::array();
  ResidualTotals totals;
  TrialResiduals(*cal, *data, acc_offset, gyro_offset, options, &trials_json,
                 &trials_summary, &report_warnings, &totals, &points);
  const Json channels_json = ChannelsJson(*cal, *data, src->nominal, helmet);

  // Verification.
  Json verification_summary = nullptr, verification = nullptr;
  if (!in.measured_path.empty()) {
    StatusOr<Json> v = VerificationSection(in, options, &verification_summary, &points);
    if (!v.ok()) return v.status();
    verification = std::move(*v);
    // An inconsistent helmet trial is a warning too (its verdict: the section).
    const Json& c = verification["consistency"];
    if (c["state"] == "inconsistent")
      report_warnings.push_back(in.measured_path + ": consistency " +
                                c["verdict"].get<std::string>());
  }

  std::string method = "unknown (the calibration has no provenance)";
  std::string tool_version;
  if (cal->provenance.is_object()) {
    method = cal->provenance.value("method", method);
    tool_version = cal->provenance.value("tool_version", "");
  }
  const size_t acc_n = totals.acc_n, gyro_n = totals.gyro_n;
  Json residual_rms = {
      {"accelerometers_mv",
       acc_n ? Json(std::sqrt(totals.acc_ss / acc_n) * 1e3) : Json(nullptr)},
      {"accelerometers_sigma",
       acc_n ? Json(std::sqrt(totals.acc_ss_sigma / acc_n)) : Json(nullptr)},
      {"accelerometer_values", acc_n},
      {"gyroscopes_mv",
       gyro_n ? Json(std::sqrt(totals.gyro_ss / gyro_n) * 1e3) : Json(nullptr)},
      {"gyroscopes_sigma",
       gyro_n ? Json(std::sqrt(totals.gyro_ss_sigma / gyro_n)) : Json(nullptr)},
      {"gyroscope_values", gyro_n}};
  for (const Json& w : report_warnings)
    if (warnings) warnings->push_back({w.get<std::string>()});

  Json summary = {
      {"helmet",
       {{"file", sessions.front().helmet_path},
        {"accelerometers", na},
        {"gyroscopes", ng},
        {"sites", helmet.sites.size()}}},
      {"calibration",
       {{"file", in.calibration_path},
        {"method", method},
        {"tool_version", tool_version},
        {"gravity_mm_s2", cal->gravity_mm_s2},
        {"has_std", std::any_of(cal->accelerometers.begin(), cal->accelerometers.end(),
                                [](const auto& a) { return a.std.has_value(); })}}},
      {"sessions", sessions_json},
      {"trials", trials_summary},
      {"residual_rms", residual_rms},
      {"verification", verification_summary},
      {"warnings", report_warnings}};
  const std::optional<Calibration>& nominal = src->nominal;
  Json result{
      {"format", "shct-report/1"},
      {"tool_version", SHCT_VERSION},
      {"title", "SHCT calibration report: " + BaseName(in.calibration_path)},
      {"max_buckets", options.max_buckets},
      {"nominal", nominal ? "the axes of " + in.nominal_path
                          : std::string("the nearest axis ±x, ±y, ±z of {H}; the "
                                        "helmet description has no nominal axes")},
      {"points", points},
      {"summary", summary},
      {"channels", channels_json},
      {"trials", trials_json},
      {"verification", verification}};
  // Predicted σ (the plan) against the obtained.
  if (!in.plan_path.empty()) {
    StatusOr<Json> plan = PlanSection(in.plan_path, *cal);
    if (!plan.ok()) return plan.status();
    result["plan"] = std::move(*plan);
  }
  if (!multipos) return result;
  // Its trial in the summary, the channels' unit, the section.
  result["summary"]["trials"] = Json::array({multipos->trial});
  result["points"] = points + multipos->points;
  result["channels"]["unit"] = multipos->unit;
  result["multipos"] = std::move(multipos->section);
  result["multipos"]["plots"] = multipos->plots;
  return result;
}

}  // namespace shct
