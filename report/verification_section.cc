// The verification section of `shct report`; see report/verification_section.h.
#include "report/verification_section.h"

#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"
#include "report/decimate.h"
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

struct QuantityInfo {
  const char* key;
  const char* label;
  const char* unit;
};
constexpr QuantityInfo kQuantities[3] = {{"wdot", "angular acceleration ω̇", "rad/s²"},
                                         {"a", "linear acceleration a₀ − g", "mm/s²"},
                                         {"w", "angular velocity ω", "rad/s"}};

std::string Fixed(double x, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, x);
  return b;
}

std::string Join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

// The helmet's consistency verdict (header "Consistency"), from its file's first
// comment line (io/kinematics_csv.h ReadKinematicsConsistency) and its
// consistency_chi2 column (χ²/dof, decimated as the other series).
Json ConsistencyJson(const KinematicsConsistency& c,
                     const KinematicsSeries& measured,
                     const std::vector<double>& chi2,
                     const ReportOptions& options,
                     size_t* points) {
  using State = KinematicsConsistency::State;
  std::string verdict, policy;
  switch (c.state) {
    case State::kAbsent:
      verdict = "not checked (written before the consistency check)";
      break;
    case State::kNotChecked:
      verdict = c.text.empty() ? "not checked" : c.text;
      break;
    case State::kConsistent:
      verdict = "consistent";
      if (c.dof > 0)
        verdict += " (mean χ²/dof " + Fixed(c.mean_chi2 / c.dof, 3) + ", " +
                   std::to_string(c.dof) + " dof, " + c.method + ")";
      policy = "none needed";
      break;
    case State::kInconsistent: {
      verdict = "inconsistent: ";
      if (c.kind.empty()) {
        verdict += c.finding.empty() ? "not isolated" : c.finding;
      } else {
        verdict += Join(c.channels, ", ") + " " + c.kind;
      }
      if (c.t_end > c.t_start)
        verdict += " over t " + Fixed(c.t_start, 3) + "–" + Fixed(c.t_end, 3) + " s";
      if (!c.excluded.empty()) {
        policy = "exclude: re-estimated without " + Join(c.excluded, ", ") +
                 " (as --exclude_channels=" + Join(c.excluded, ",") + ")";
        if (!c.after_exclusion.empty()) policy += "; without them: " + c.after_exclusion;
      } else if (!c.channels.empty()) {
        policy = "warn: estimated with every channel, the verdict recorded in the file";
      } else {
        policy =
            "nothing isolated: estimated with every channel (warn, or exclude with "
            "nothing to exclude)";
      }
      break;
    }
  }
  Json chi2_json = nullptr;
  if (!chi2.empty() && chi2.size() == measured.size()) {
    std::vector<double> t(measured.size()), y(chi2.size());
    const double dof = c.dof > 0 ? c.dof : 1.0;
    for (size_t f = 0; f < measured.size(); ++f) {
      t[f] = measured[f].t;
      y[f] = chi2[f] / dof;
    }
    const Envelope env = MinMaxEnvelope(t, {&y}, options.max_buckets);
    *points += env.x.size() * 2;
    chi2_json = {{"per_dof", c.dof > 0},
                 {"t", TimeArray(env.x)},
                 {"decimated", env.decimated},
                 {"series", Json::array({RoundedArray(env.y[0])})}};
  }
  return {{"state", KinematicsConsistencyStateName(c.state)},
          {"verdict", verdict},
          {"line", c.text},
          {"channels", c.channels},
          {"kind", c.kind},
          {"t_start", c.t_start},
          {"t_end", c.t_end},
          {"finding", c.finding},
          {"policy", policy},
          {"rest_finding", c.rest_finding},
          {"dof", c.dof},
          {"method", c.method},
          {"mean_chi2", c.mean_chi2},
          {"chi2", chi2_json}};
}

}  // namespace

StatusOr<Json> VerificationSection(const ReportInputs& in,
                                   const ReportOptions& options,
                                   Json* summary,
                                   size_t* points) {
  std::vector<double> chi2;
  StatusOr<KinematicsSeries> measured = ReadKinematicsCsv(
      in.measured_path, options.max_time_jitter, nullptr, nullptr, nullptr, &chi2);
  if (!measured.ok()) return measured.status();
  StatusOr<KinematicsConsistency> consistency =
      ReadKinematicsConsistency(in.measured_path);
  if (!consistency.ok()) return consistency.status();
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
  const Json consistency_json =
      ConsistencyJson(*consistency, *measured, chi2, options, points);
  (*summary)["consistency"] = {{"state", consistency_json["state"]},
                               {"verdict", consistency_json["verdict"]}};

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
  return Json{
      {"quantities", quantities}, {"errors", errors}, {"consistency", consistency_json}};
}

}  // namespace shct
