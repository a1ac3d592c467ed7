#include "report/report.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>

#include "calib/channel_fit.h"
#include "calib/channel_health.h"
#include "calib/channel_selection.h"
#include "calib/refine.h"
#include "core/version.h"
#include "io/atomic_file.h"
#include "io/calibration_json.h"
#include "io/kinematics_csv.h"
#include "io/session_yaml.h"
#include "models/filters.h"
#include "models/geometry.h"
#include "models/sensor_model.h"
#include "report/assets.h"
#include "report/decimate.h"
#include "report/multipos_section.h"
#include "report/report_json.h"

namespace shct {
namespace {

using Json = nlohmann::ordered_json;

using report_json::RoundedArray;
using report_json::TimeArray;
using report_json::Vec3;

// Null (shown as "–") when there is nothing to divide by.
Json Ratio(double num, double den, double scale = 1.0) {
  return den > 0 ? Json(scale * num / den) : Json(nullptr);
}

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

struct QuantityInfo {
  const char* key;
  const char* label;
  const char* unit;
};
constexpr QuantityInfo kQuantities[3] = {{"wdot", "angular acceleration ω̇", "rad/s²"},
                                         {"a", "linear acceleration a₀ − g", "mm/s²"},
                                         {"w", "angular velocity ω", "rad/s"}};

StatusOr<Json> VerificationData(const ReportInputs& in,
                                const ReportOptions& options,
                                Json* summary,
                                size_t* points) {
  StatusOr<KinematicsSeries> measured =
      ReadKinematicsCsv(in.measured_path, options.max_time_jitter);
  if (!measured.ok()) return measured.status();
  StatusOr<KinematicsSeries> reference =
      ReadKinematicsCsv(in.reference_path, options.max_time_jitter);
  if (!reference.ok()) return reference.status();
  // The frames Verify compares, exactly as it compares them: the table and the plots.
  StatusOr<VerificationSeries> paired =
      PairAndFilter(*measured, *reference, options.verify);
  if (!paired.ok())
    return Status::Error(in.measured_path + " vs " + in.reference_path + ": " +
                         paired.status().message());
  VerificationResult ref_rms;
  const VerificationResult rmse_value = VerificationRmse(*paired, &ref_rms);
  const VerificationResult* rmse = &rmse_value;
  // The RMSE table.
  Json rows = Json::array();
  const double norms[3] = {rmse->wdot_norm, rmse->a_norm, rmse->w_norm};
  const double ref_norms[3] = {ref_rms.wdot_norm, ref_rms.a_norm, ref_rms.w_norm};
  const Eigen::Vector3d xyz[3] = {rmse->wdot_xyz, rmse->a_xyz, rmse->w_xyz};
  for (int q = 0; q < 3; ++q)
    rows.push_back({{"quantity", kQuantities[q].label},
                    {"unit", kQuantities[q].unit},
                    {"norm", norms[q]},
                    {"xyz", Vec3(xyz[q])},
                    {"reference_rms", ref_norms[q]},
                    {"percent", Ratio(norms[q], ref_norms[q], 100.0)}});
  const bool filtered = options.verify.filter_order != 0 && options.verify.cutoff_hz != 0;
  *summary = {
      {"measured", in.measured_path},
      {"reference", in.reference_path},
      {"frames", rmse->frames},
      {"filter", filtered
                     ? "both series low-passed (zero-phase Butterworth, order " +
                           std::to_string(options.verify.filter_order) + " per pass, " +
                           Json(options.verify.cutoff_hz).dump() + " Hz)"
                     : std::string("no low-pass")},
      {"trim_s", options.verify.trim_s},
      {"rows", rows}};

  // Time series over the paired frames.
  const std::vector<double>& t = paired->t;
  const std::array<std::vector<double>, 9>& c = paired->raw_measured;
  const std::array<std::vector<double>, 9>& e = paired->raw_reference;
  Json quantities = Json::array();
  for (int q = 0; q < 3; ++q) {
    std::vector<const std::vector<double>*> s;
    for (int k = 0; k < 3; ++k) s.push_back(&c[3 * q + k]);
    for (int k = 0; k < 3; ++k) s.push_back(&e[3 * q + k]);
    const Envelope env = MinMaxEnvelope(t, s, options.max_buckets);
    Json helmet = Json::array(), ref = Json::array();
    for (int k = 0; k < 3; ++k) helmet.push_back(RoundedArray(env.y[k]));
    for (int k = 0; k < 3; ++k) ref.push_back(RoundedArray(env.y[3 + k]));
    *points += env.x.size() * 7;
    quantities.push_back({{"key", kQuantities[q].key},
                          {"label", kQuantities[q].label},
                          {"unit", kQuantities[q].unit},
                          {"t", TimeArray(env.x)},
                          {"decimated", env.decimated},
                          {"helmet", helmet},
                          {"reference", ref}});
  }
  // The error as the RMSE sees it: both filtered alike, the trimmed span.
  const size_t n = t.size(), trim = paired->trim;
  Json errors = Json::array();
  if (n > 2 * trim + 1) {
    std::vector<double> te(t.begin() + trim, t.end() - trim);
    for (int q = 0; q < 3; ++q) {
      std::array<std::vector<double>, 3> d;
      std::vector<const std::vector<double>*> s;
      for (int k = 0; k < 3; ++k) {
        const std::vector<double>& cf = paired->measured[3 * q + k];
        const std::vector<double>& ef = paired->reference[3 * q + k];
        d[k].resize(te.size());
        for (size_t f = 0; f < te.size(); ++f) d[k][f] = cf[trim + f] - ef[trim + f];
        s.push_back(&d[k]);
      }
      const Envelope env = MinMaxEnvelope(te, s, options.max_buckets);
      Json series = Json::array();
      for (int k = 0; k < 3; ++k) series.push_back(RoundedArray(env.y[k]));
      *points += env.x.size() * 4;
      errors.push_back({{"key", kQuantities[q].key},
                        {"label", kQuantities[q].label},
                        {"unit", kQuantities[q].unit},
                        {"t", TimeArray(env.x)},
                        {"decimated", env.decimated},
                        {"series", series}});
    }
  }
  return Json{{"quantities", quantities}, {"errors", errors}};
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

}  // namespace

StatusOr<Json> BuildReportData(const ReportInputs& in,
                               const ReportOptions& options,
                               Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(options.Check());
  if (in.session_paths.empty()) return Status::Error("report: no session given");
  if (in.measured_path.empty() != in.reference_path.empty())
    return Status::Error(
        "report: the verification needs both the measured and the reference kinematics");
  StatusOr<Calibration> cal = ReadCalibrationJson(in.calibration_path);
  if (!cal.ok()) return cal.status();
  std::vector<SessionManifest> sessions;
  for (const std::string& p : in.session_paths) {
    StatusOr<SessionManifest> s = ReadSessionYaml(p);
    if (!s.ok()) return s.status();
    s->max_time_jitter = options.max_time_jitter;
    sessions.push_back(std::move(*s));
  }
  std::vector<std::string> excluded;
  SHCT_RETURN_IF_ERROR(ExcludeReportChannels(in, &*cal, &sessions, &excluded));
  Warnings collect_warnings;
  if (IsMultiposCalibration(*cal))
    for (SessionManifest& s : sessions) {
      StatusOr<std::string> left =
          LeaveOutUncalibratedGyros(*cal, in.calibration_path, &s);
      if (!left.ok()) return left.status();
      if (!left->empty()) collect_warnings.push_back({*left});
    }
  for (const SessionManifest& s : sessions)
    SHCT_RETURN_IF_ERROR(CheckSameHelmet(s, *cal, in.calibration_path));

  std::optional<Calibration> nominal;
  if (!in.nominal_path.empty()) {
    StatusOr<Calibration> n = ReadCalibrationJson(in.nominal_path);
    if (!n.ok()) return n.status();
    for (const AccelerometerCalibration& a : cal->accelerometers)
      if (!n->FindAccelerometer(a.channel))
        return InputError(in.nominal_path,
                          "no accelerometer " + a.channel +
                              " (the nominal axes must cover every channel)");
    for (const GyroscopeCalibration& g : cal->gyroscopes)
      if (!n->FindGyroscope(g.channel))
        return InputError(
            in.nominal_path,
            "no gyroscope " + g.channel + " (the nominal axes must cover every channel)");
    nominal = std::move(*n);
  }

  // Every file frame as recorded: no binning (a spike stays one sample) and the raw
  // gyro voltages (not passed through the encoder rate's transfer function), so the
  // residuals are those of the voltages in the files and σ is the per-sample noise.
  RefineOptions collect;
  collect.bin_frames = 1;
  collect.match_gyro_transfer = false;
  collect.progress = options.progress;
  collect.rest_check = options.rest_check;
  // A multi-position calibration (report/multipos_section.h) has no rig trials: its
  // section replaces the residuals per trial, and its channels' noise is in their unit.
  std::optional<MultiposSection> multipos;
  if (IsMultiposCalibration(*cal)) {
    if (sessions.size() != 1)
      return InputError(
          in.calibration_path,
          "a multi-position calibration is reported with its one session (" +
              std::to_string(sessions.size()) + " given)");
    StatusOr<MultiposSection> m = BuildMultiposSection(
        sessions.front(), *cal, in.calibration_path, options, &collect_warnings);
    if (!m.ok()) return m.status();
    multipos = std::move(*m);
  }
  StatusOr<RefineData> data =
      multipos ? StatusOr<RefineData>(RefineData())
               : CollectRefineData(sessions, collect, &collect_warnings);
  if (!data.ok()) return data.status();
  if (multipos) {
    const HelmetDescription& h = sessions.front().helmet_description;
    data->sessions = {sessions.front().session};
    data->accelerometers = h.accelerometers;
    data->gyroscopes = h.gyroscopes;
    data->gravity_mm_s2 = cal->gravity_mm_s2;
    data->acc_sigma_v = multipos->acc_noise;
    data->gyro_sigma_v = multipos->gyro_noise;
  }
  const HelmetDescription& helmet = sessions.front().helmet_description;
  const size_t na = data->accelerometers.size(), ng = data->gyroscopes.size();

  // Offsets per session: its session_offsets in the calibration, else the top level.
  std::vector<std::vector<double>> acc_offset(sessions.size()),
      gyro_offset(sessions.size());
  Json sessions_json = Json::array();
  for (size_t k = 0; k < sessions.size(); ++k) {
    const std::string& name = sessions[k].session;
    const bool so =
        std::any_of(cal->session_offsets.begin(), cal->session_offsets.end(),
                    [&](const SessionOffsets& x) { return x.session == name; });
    bool all = so;
    for (size_t i = 0; i < na; ++i) {
      const std::string& ch = data->accelerometers[i];
      const std::optional<double> o = cal->SessionOffset(name, ch);
      all = all && o.has_value();
      acc_offset[k].push_back(o ? *o : cal->FindAccelerometer(ch)->offset);
    }
    for (size_t j = 0; j < ng; ++j) {
      const std::string& ch = data->gyroscopes[j];
      const std::optional<double> o = cal->SessionOffset(name, ch);
      all = all && o.has_value();
      gyro_offset[k].push_back(o ? *o : cal->FindGyroscope(ch)->offset);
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

  Json report_warnings = Json::array();
  if (cal->provenance.is_object()) {
    for (const char* key : {"warnings", "unobservable"}) {
      auto it = cal->provenance.find(key);
      if (it != cal->provenance.end() && it->is_array())
        for (const Json& w : *it)
          if (w.is_string())
            report_warnings.push_back(std::string("calibration: ") +
                                      w.get<std::string>());
    }
  }
  for (const Warning& w : collect_warnings) report_warnings.push_back(w.message);
  // Broken channels (calib/channel_health.h): the calibration's marks, then what the
  // trials show now.
  for (const std::string& line : MarkedChannelLines(*cal))
    report_warnings.push_back(line + "; its values are not a calibration");
  for (const ChannelFinding& f : data->channel_health)
    report_warnings.push_back(f.trial + ": " + FindingText(f));
  if (!excluded.empty())
    report_warnings.push_back("channels left out (excluded): " + JoinChannels(excluded));

  // Residuals per trial and channel.
  size_t points = 0;
  Json trials_json = Json::array(), trials_summary = Json::array();
  double acc_ss = 0, acc_ss_sigma = 0, gyro_ss = 0, gyro_ss_sigma = 0;
  size_t acc_n = 0, gyro_n = 0;
  for (size_t ti = 0; ti < data->trials.size(); ++ti) {
    const RefineTrial& t = data->trials[ti];
    const size_t nf = t.frames.size();
    std::vector<std::vector<double>> res;
    std::vector<std::string> names;
    std::vector<double> sigmas;
    for (size_t i = 0; i < na; ++i) {
      const AccelerometerCalibration& a =
          *cal->FindAccelerometer(data->accelerometers[i]);
      std::vector<double> r(nf);
      for (size_t f = 0; f < nf; ++f)
        r[f] = AccelerometerModel(a.sensitivity, a.axis, acc_offset[t.session][i],
                                  a.position_mm, t.frames[f]) -
               t.acc_v[i][f];
      res.push_back(std::move(r));
      names.push_back(a.channel);
      sigmas.push_back(data->acc_sigma_v[i]);
    }
    // Gyro residuals only where the trial has that gyro's column (calib/refine.h
    // "Trials": mp and so_motion trials may hold the accelerometers only).
    const bool gyros = !t.omega_rad_s.empty() && ng > 0;
    if (gyros) {
      for (size_t j = 0; j < ng; ++j) {
        if (t.gyro_v[j].empty()) continue;
        const GyroscopeCalibration& g = *cal->FindGyroscope(data->gyroscopes[j]);
        std::vector<double> r(nf);
        for (size_t f = 0; f < nf; ++f)
          r[f] = GyroscopeModel(g.sensitivity, g.axis, gyro_offset[t.session][j],
                                t.omega_rad_s[f]) -
                 t.gyro_v[j][f];
        res.push_back(std::move(r));
        names.push_back(g.channel);
        sigmas.push_back(data->gyro_sigma_v[j]);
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
      (is_acc ? acc_ss : gyro_ss) += ss;
      (is_acc ? acc_ss_sigma : gyro_ss_sigma) += ss / (sigmas[c] * sigmas[c]);
      (is_acc ? acc_n : gyro_n) += nf;
      if (rms_sigma > options.warn_residual_sigma) {
        char buf[160];
        std::snprintf(buf, sizeof buf, ": residual rms %.3g mV = %.1f σ (> %.3g σ)",
                      rms * 1e3, rms_sigma, options.warn_residual_sigma);
        report_warnings.push_back(t.file + " " + names[c] + buf);
      }
      channels.push_back(
          {{"name", names[c]},
           {"rms_mv", rms * 1e3},
           {"rms_sigma", rms_sigma},
           {"sigma_mv", sigmas[c] * 1e3},
           {"residual_mv", RoundedArray(env.y[c], 1e3)},
           {"histogram", HistogramJson(res[c], options.histogram_bins, 1e3)}});
      points += env.y[c].size() + options.histogram_bins;
    }
    points += env.x.size();
    const std::string id = "trial-" + std::to_string(ti + 1);
    trials_summary.push_back({{"id", id},
                              {"session", data->sessions[t.session]},
                              {"kind", TrialKindName(t.kind)},
                              {"file", t.file},
                              {"frames", nf}});
    trials_json.push_back({{"id", id},
                           {"session", data->sessions[t.session]},
                           {"kind", TrialKindName(t.kind)},
                           {"file", t.file},
                           {"frames", nf},
                           {"decimated", env.decimated},
                           {"t", TimeArray(env.x)},
                           {"channels", channels}});
  }

  // Channels.
  Json acc_json = Json::array(), gyro_json = Json::array();
  for (size_t i = 0; i < na; ++i) {
    const AccelerometerCalibration& a = *cal->FindAccelerometer(data->accelerometers[i]);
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
         {"noise_sigma_v", data->acc_sigma_v[i]}});
  }
  for (size_t j = 0; j < ng; ++j) {
    const GyroscopeCalibration& g = *cal->FindGyroscope(data->gyroscopes[j]);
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
                         {"noise_sigma_v", data->gyro_sigma_v[j]}});
  }

  // Verification.
  Json verification_summary = nullptr, verification = nullptr;
  if (!in.measured_path.empty()) {
    StatusOr<Json> v = VerificationData(in, options, &verification_summary, &points);
    if (!v.ok()) return v.status();
    verification = std::move(*v);
  }

  std::string method = "unknown (the calibration has no provenance)";
  std::string tool_version;
  if (cal->provenance.is_object()) {
    method = cal->provenance.value("method", method);
    tool_version = cal->provenance.value("tool_version", "");
  }
  Json residual_rms = {
      {"accelerometers_mv",
       acc_n ? Json(std::sqrt(acc_ss / acc_n) * 1e3) : Json(nullptr)},
      {"accelerometers_sigma",
       acc_n ? Json(std::sqrt(acc_ss_sigma / acc_n)) : Json(nullptr)},
      {"accelerometer_values", acc_n},
      {"gyroscopes_mv", gyro_n ? Json(std::sqrt(gyro_ss / gyro_n) * 1e3) : Json(nullptr)},
      {"gyroscopes_sigma",
       gyro_n ? Json(std::sqrt(gyro_ss_sigma / gyro_n)) : Json(nullptr)},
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
      {"channels", {{"accelerometers", acc_json}, {"gyroscopes", gyro_json}}},
      {"trials", trials_json},
      {"verification", verification}};
  if (!multipos) return result;
  // Its trial in the summary, the channels' unit, the section.
  result["summary"]["trials"] = Json::array({multipos->trial});
  result["points"] = points + multipos->points;
  result["channels"]["unit"] = multipos->unit;
  result["multipos"] = std::move(multipos->section);
  result["multipos"]["plots"] = multipos->plots;
  return result;
}

std::string JsonForScript(const Json& data) {
  const std::string text = data.dump(-1, ' ', false, Json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size() + text.size() / 64);
  for (char c : text) {
    switch (c) {
      case '<':
        out += "\\u003c";
        break;
      case '>':
        out += "\\u003e";
        break;
      case '&':
        out += "\\u0026";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string EscapeHtml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string RenderReportHtml(const Json& data, const std::string& title) {
  std::string html;
  html +=
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; "
      "script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<meta name=\"generator\" content=\"shct " SHCT_VERSION "\">\n<title>";
  html += EscapeHtml(title);
  html += "</title>\n<style>\n";
  html += report_assets::UplotCss();
  html += "\n</style>\n<style>\n";
  html += report_assets::ReportCss();
  html += "\n</style>\n</head>\n<body>\n<main id=\"report\">\n<h1 id=\"title\">";
  html += EscapeHtml(title);
  html +=
      "</h1>\n<noscript><p>This report draws its tables and plots with JavaScript; "
      "enable it to see them.</p></noscript>\n</main>\n"
      "<script type=\"application/json\" id=\"report-data\">";
  html += JsonForScript(data);
  html += "</script>\n<script>\n";
  html += report_assets::UplotJs();
  html += "\n</script>\n<script>\n";
  html += report_assets::ReportJs();
  html += "\n</script>\n</body>\n</html>\n";
  return html;
}

Status WriteReport(const ReportInputs& inputs,
                   const ReportOptions& options,
                   const std::string& out_path,
                   ReportStats* stats,
                   Warnings* warnings) {
  const auto start = std::chrono::steady_clock::now();
  StatusOr<Json> data = BuildReportData(inputs, options, warnings);
  if (!data.ok()) return data.status();
  const std::string html = RenderReportHtml(*data, (*data)["title"].get<std::string>());
  SHCT_RETURN_IF_ERROR(WriteFileAtomically(out_path, html));
  if (stats) {
    stats->html_bytes = html.size();
    stats->points = (*data)["points"].get<size_t>();
    stats->trials = (*data)["trials"].size();
    const size_t q = (*data)["verification"].is_null()
                         ? 0
                         : (*data)["verification"]["quantities"].size() +
                               (*data)["verification"]["errors"].size();
    // Per trial: residuals and histogram; channels: S, angle, offset per group
    // present, and the three position views of the accelerometers.
    const Json* mp = data->contains("multipos") ? &(*data)["multipos"] : nullptr;
    stats->plots = 2 * stats->trials + q +
                   ((*data)["channels"]["accelerometers"].empty() ? 0 : 3) +
                   // The positions (not estimated by the multi-position method).
                   ((*data)["channels"]["accelerometers"].empty() || mp ? 0 : 3) +
                   ((*data)["channels"]["gyroscopes"].empty() ? 0 : 3) +
                   (mp ? (*mp)["plots"].get<size_t>() : 0);
    if (mp) stats->trials = 1;
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return Status::Ok();
}

}  // namespace shct
