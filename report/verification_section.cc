// The verification section of `shct report`; see report/verification_section.h.
#include "report/verification_section.h"

#include <array>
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

}  // namespace

StatusOr<Json> VerificationSection(const ReportInputs& in,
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

}  // namespace shct
