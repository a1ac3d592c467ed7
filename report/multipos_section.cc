#include "report/multipos_section.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "health/channel_selection.h"
#include "multipos/multipos_calibration.h"
#include "multipos/multipos_holds.h"
#include "report/decimate.h"
#include "report/report_json.h"
#include "session/session_trials.h"

namespace shct {
namespace {

using Json = nlohmann::ordered_json;
using report_json::RoundedArray;
using report_json::TimeArray;

// The worst residuals listed (header "worst"): enough to see a bad hold or channel.
constexpr size_t kWorstListed = 10;

// A finite number `key` of the provenance object `obj` (`where` names it), else an
// error naming the calibration file.
Status Number(const Json& obj,
              const char* key,
              const std::string& where,
              const std::string& path,
              double* out) {
  auto it = obj.find(key);
  if (it == obj.end() || !it->is_number() || !std::isfinite(it->get<double>()))
    return InputError(path,
                      "provenance " + where + ": expected a number \"" + key + "\"");
  *out = it->get<double>();
  return Status::Ok();
}

const Json* Find(const Json& obj, const char* key) {
  if (!obj.is_object()) return nullptr;
  auto it = obj.find(key);
  return it == obj.end() || it->is_null() ? nullptr : &*it;
}

struct ProvenanceHold {
  size_t start = 0, end = 0;
  double start_s = 0, end_s = 0, norm_error = 0;
  Json gravity;
  std::vector<double> residual;  // per provenance channel (its "noise" order)
};

}  // namespace

bool IsMultiposCalibration(const Calibration& calibration) {
  const Json* holds = Find(calibration.provenance, "holds");
  return holds != nullptr && holds->is_array();
}

StatusOr<std::string> LeaveOutUncalibratedGyros(const Calibration& calibration,
                                                const std::string& calibration_path,
                                                SessionManifest* session) {
  std::vector<std::string> missing;
  for (const std::string& g : session->helmet_description.gyroscopes)
    if (!calibration.FindGyroscope(g)) missing.push_back(g);
  if (missing.empty()) return std::string();
  SHCT_RETURN_IF_ERROR(ExcludeChannels(missing, session));
  std::string names;
  for (const std::string& g : missing) names += (names.empty() ? "" : ", ") + g;
  return names + ": not calibrated by " + calibration_path +
         " (a multi-position calibration has gyros only when its trial has three gyro "
         "columns and enough moves between the holds); left out of this report";
}

namespace {

// The provenance's channels: "noise" lists them in the order of every hold's
// "residuals" (multipos/multipos_calibration.cc), with their σ and inflation r_i.
struct ProvenanceChannels {
  std::vector<std::string> names;
  std::vector<double> noise, inflation;
};

StatusOr<ProvenanceChannels> ReadProvenanceChannels(const Json& prov,
                                                    const std::string& cp) {
  const Json* noise_json = Find(prov, "noise");
  if (!noise_json || !noise_json->is_object() || noise_json->empty())
    return InputError(cp,
                      "provenance: expected \"noise\" (per accelerometer σ) with "
                      "the holds of a multi-position calibration");
  ProvenanceChannels out;
  for (auto it = noise_json->begin(); it != noise_json->end(); ++it) {
    if (!it->is_number() || !(it->get<double>() > 0.0))
      return InputError(cp, "provenance noise." + it.key() + ": expected a number > 0");
    out.names.push_back(it.key());
    out.noise.push_back(it->get<double>());
  }
  const size_t P = out.names.size();
  out.inflation.assign(P, 1.0);
  if (const Json* infl = Find(prov, "noise_inflation"))
    for (size_t i = 0; i < P; ++i)
      if (const Json* r = Find(*infl, out.names[i].c_str()); r && r->is_number())
        out.inflation[i] = r->get<double>();
  return out;
}

// The provenance's holds, each with one residual per channel of "noise" (P).
StatusOr<std::vector<ProvenanceHold>> ReadProvenanceHolds(const Json& prov,
                                                          size_t P,
                                                          const std::string& cp) {
  std::vector<ProvenanceHold> holds;
  for (const Json& h : prov["holds"]) {
    const std::string where = "holds[" + std::to_string(holds.size()) + "]";
    if (!h.is_object())
      return InputError(cp, "provenance " + where + ": expected an object");
    ProvenanceHold x;
    double start = 0, end = 0;
    SHCT_RETURN_IF_ERROR(Number(h, "start_frame", where, cp, &start));
    SHCT_RETURN_IF_ERROR(Number(h, "end_frame", where, cp, &end));
    SHCT_RETURN_IF_ERROR(Number(h, "start_s", where, cp, &x.start_s));
    SHCT_RETURN_IF_ERROR(Number(h, "end_s", where, cp, &x.end_s));
    SHCT_RETURN_IF_ERROR(Number(h, "norm_error_mm_s2", where, cp, &x.norm_error));
    if (start < 0 || end <= start || start != std::floor(start) || end != std::floor(end))
      return InputError(
          cp, "provenance " + where + ": expected frames 0 ≤ start_frame < end_frame");
    x.start = static_cast<size_t>(start);
    x.end = static_cast<size_t>(end);
    const Json* r = Find(h, "residuals");
    if (!r || !r->is_array() || r->size() != P)
      return InputError(cp, "provenance " + where + ": expected " + std::to_string(P) +
                                " residuals (one per channel of \"noise\")");
    for (const Json& v : *r) {
      if (!v.is_number())
        return InputError(cp, "provenance " + where + ": residuals must be numbers");
      x.residual.push_back(v.get<double>());
    }
    if (const Json* g = Find(h, "gravity_in_helmet")) x.gravity = *g;
    holds.push_back(std::move(x));
  }
  if (holds.empty()) return InputError(cp, "provenance: no holds");
  return holds;
}

// The session's first multipos trial, as calibrate-static reads it, refused when it is
// not the trial the calibration was made on (another file, another unit, fewer frames
// than the holds reach). `entry` receives its entry, `unit` the channels' unit.
StatusOr<Trial> LoadCalibratedTrial(const SessionManifest& session,
                                    const Json& prov,
                                    const std::string& cp,
                                    size_t holds_end,
                                    ProgressMeter* progress,
                                    Warnings* warnings,
                                    const TrialEntry** entry_out,
                                    std::string* unit_out) {
  StatusOr<std::vector<const TrialEntry*>> entries =
      RequireTrials(session, TrialKind::kMultipos, "the report of " + cp);
  if (!entries.ok()) return entries.status();
  const TrialEntry& entry = *entries->front();
  if (const Json* trials = Find(prov, "trials");
      trials && trials->is_array() && !trials->empty() && trials->front().is_object()) {
    const std::string file = trials->front().value("file", "");
    if (!file.empty() && file != entry.file)
      return InputError(session.path, "its multipos trial " + entry.file +
                                          " is not the trial " + cp +
                                          " was calibrated on (" + file +
                                          "): the holds' frames refer to that trial");
  }
  const std::string unit = prov.value("channel_unit", entry.channel_unit);
  if (unit != entry.channel_unit)
    return InputError(session.path, "its multipos trial is in " + entry.channel_unit +
                                        ", the calibration " + cp + " in " + unit);
  StatusOr<Trial> trial = LoadSessionTrial(session, entry, warnings, progress);
  if (!trial.ok()) return trial.status();
  const size_t frames = trial->frames();
  if (holds_end > frames)
    return InputError(cp, "its holds reach frame " + std::to_string(holds_end) +
                              ", but " + entry.file + " has " + std::to_string(frames) +
                              " frames: not the trial it was calibrated on");
  *entry_out = &entry;
  *unit_out = unit;
  return trial;
}

// The detector's statistic m(t) over the channels it used (all of the provenance's),
// with the provenance's hold rule; null without a rule or a channel's column (a
// failure is a warning: the rest of the section stands).
Json HoldStatisticJson(const Json& prov,
                       const Trial& trial,
                       const ProvenanceChannels& pc,
                       const ReportOptions& options,
                       const std::string& cp,
                       Warnings* warnings,
                       MultiposSection* out) {
  Json statistic = nullptr;
  HoldOptions hold_options;
  bool have_rule = false;
  if (const Json* rule = Find(prov, "hold_rule")) {
    have_rule = true;
    for (auto [key, field] : {std::pair{"window_s", &hold_options.window_s},
                              std::pair{"threshold", &hold_options.threshold},
                              std::pair{"min_hold_s", &hold_options.min_hold_s},
                              std::pair{"noise_init_s", &hold_options.noise_init_s}}) {
      double v = 0;
      if (Number(*rule, key, "hold_rule", cp, &v).ok()) {
        *field = v;
      } else {
        have_rule = false;
      }
    }
  }
  bool all_columns = true;
  for (const std::string& ch : pc.names) all_columns = all_columns && trial.Has(ch);
  if (have_rule && all_columns) {
    StatusOr<std::vector<double>> m =
        HoldStatistic(trial, pc.names, pc.noise, hold_options);
    if (m.ok()) {
      const Envelope me = MinMaxEnvelope(trial.Column("t"), {&*m}, options.max_buckets);
      statistic = {{"t", TimeArray(me.x)},
                   {"decimated", me.decimated},
                   // m spans 1 to ~10⁶ (rest to a move): 3 digits of each value.
                   {"m", report_json::EachRoundedArray(me.y[0], 3)},
                   {"threshold", hold_options.threshold},
                   {"window_s", hold_options.window_s}};
      out->points += 2 * me.x.size();
      out->plots += 1;
    } else if (warnings) {
      warnings->push_back({"hold statistic not drawn: " + m.status().message()});
    }
  }
  return statistic;
}

// Residuals per hold (header "holds"), the worst ones and the channels' rows; `index`
// maps each shown channel to its provenance index.
struct HoldResiduals {
  Json holds = Json::array(), worst = Json::array(), channels = Json::array();
};

HoldResiduals HoldResidualsJson(const std::vector<ProvenanceHold>& holds,
                                const std::vector<size_t>& index,
                                const ProvenanceChannels& pc,
                                const HelmetDescription& helmet,
                                MultiposSection* out) {
  HoldResiduals r;
  const size_t N = index.size();
  struct Worst {
    size_t hold, channel;
    double residual, sigma, z, z_white;
  };
  std::vector<Worst> all;
  std::vector<double> ss(N, 0.0), ss_z(N, 0.0);
  for (size_t k = 0; k < holds.size(); ++k) {
    const ProvenanceHold& h = holds[k];
    Json res = Json::array(), sig = Json::array(), z = Json::array(),
         z_white = Json::array();
    for (size_t c = 0; c < N; ++c) {
      const size_t i = index[c];
      // The σ of the hold mean the fit weighs it by (multipos/multipos_calibration.h):
      // σ_i r_i / √N_k; without the inflation r_i, what white noise alone would give.
      const double white = pc.noise[i] / std::sqrt(static_cast<double>(h.end - h.start));
      const double s = white * pc.inflation[i];
      const double e = h.residual[i];
      res.push_back(e);
      sig.push_back(s);
      z.push_back(e / s);
      z_white.push_back(e / white);
      ss[c] += e * e;
      ss_z[c] += (e / s) * (e / s);
      all.push_back({k, c, e, s, e / s, e / white});
    }
    r.holds.push_back({{"index", k + 1},
                       {"start_frame", h.start},
                       {"end_frame", h.end},
                       {"frames", h.end - h.start},
                       {"start_s", h.start_s},
                       {"end_s", h.end_s},
                       {"mid_s", 0.5 * (h.start_s + h.end_s)},
                       {"norm_error_mm_s2", h.norm_error},
                       {"gravity_in_helmet", h.gravity},
                       {"residual", res},
                       {"sigma", sig},
                       {"z", z},
                       {"z_white", z_white}});
  }
  out->points += holds.size() * (2 * N + 1);  // residual, z, |a| − g
  out->plots += 3;  // residual (unit), residual (σ), |a| − g per hold
  std::sort(all.begin(), all.end(),
            [](const Worst& a, const Worst& b) { return std::abs(a.z) > std::abs(b.z); });
  for (size_t w = 0; w < std::min(kWorstListed, all.size()); ++w)
    r.worst.push_back({{"hold", all[w].hold + 1},
                       {"channel", helmet.accelerometers[all[w].channel]},
                       {"residual", all[w].residual},
                       {"sigma", all[w].sigma},
                       {"z", all[w].z},
                       {"z_white", all[w].z_white}});
  for (size_t c = 0; c < N; ++c)
    r.channels.push_back({{"channel", helmet.accelerometers[c]},
                          {"noise", pc.noise[index[c]]},
                          {"inflation", pc.inflation[index[c]]},
                          {"rms", std::sqrt(ss[c] / holds.size())},
                          {"rms_sigma", std::sqrt(ss_z[c] / holds.size())}});
  return r;
}

// Gyros: the provenance's summary and the angle per move (its mid-time between the two
// holds); `gyros` stays null without them.
Status GyroMovesJson(const Json& prov,
                     const std::vector<ProvenanceHold>& holds,
                     const std::string& cp,
                     Json* gyros,
                     Json* moves,
                     MultiposSection* out) {
  *gyros = nullptr;
  *moves = Json::array();
  if (const Json* g = Find(prov, "gyros"); g && g->is_object()) {
    *gyros = {{"moves", g->value("moves", 0)},
              {"angle_rms_deg", g->value("angle_rms_deg", std::nan(""))},
              {"initial_angle_rms_deg", g->value("initial_angle_rms_deg", std::nan(""))},
              {"initialisation", g->value("initialisation", "")}};
    if (const Json* per = Find(*g, "move_angles_deg"); per && per->is_array()) {
      for (const Json& m : *per) {
        if (!m.is_object()) continue;
        const size_t a = m.value("from_hold", holds.size()),
                     b = m.value("to_hold", holds.size());
        if (a >= holds.size() || b >= holds.size())
          return InputError(cp,
                            "provenance gyros.move_angles_deg: a hold index beyond "
                            "the holds");
        moves->push_back({{"from_hold", a + 1},
                          {"to_hold", b + 1},
                          {"mid_s", 0.5 * (holds[a].end_s + holds[b].start_s)},
                          {"angle_deg", m.value("angle_deg", std::nan(""))}});
      }
      if (!moves->empty()) out->plots += 1;
    }
  }
  return Status::Ok();
}

}  // namespace

StatusOr<MultiposSection> BuildMultiposSection(const SessionManifest& session,
                                               const Calibration& calibration,
                                               const std::string& calibration_path,
                                               const ReportOptions& options,
                                               Warnings* warnings) {
  const Json& prov = calibration.provenance;
  const std::string& cp = calibration_path;
  StatusOr<ProvenanceChannels> pc = ReadProvenanceChannels(prov, cp);
  if (!pc.ok()) return pc.status();
  StatusOr<std::vector<ProvenanceHold>> holds_or =
      ReadProvenanceHolds(prov, pc->names.size(), cp);
  if (!holds_or.ok()) return holds_or.status();
  const std::vector<ProvenanceHold>& holds = *holds_or;
  const TrialEntry* entry = nullptr;
  std::string unit;
  StatusOr<Trial> trial_or = LoadCalibratedTrial(
      session, prov, cp, holds.back().end, options.progress, warnings, &entry, &unit);
  if (!trial_or.ok()) return trial_or.status();
  const Trial& trial = *trial_or;
  const size_t frames = trial.frames();

  MultiposSection out;
  out.unit = unit;
  const HelmetDescription& helmet = session.helmet_description;
  const std::vector<double>& t = trial.Column("t");

  // Channels shown: the helmet's (after exclusion), each with its provenance index.
  std::vector<size_t> index;
  for (const std::string& ch : helmet.accelerometers) {
    auto it = std::find(pc->names.begin(), pc->names.end(), ch);
    if (it == pc->names.end())
      return InputError(cp, "provenance noise: no accelerometer " + ch);
    if (!trial.Has(ch)) return InputError(entry->file_path, "no column " + ch);
    index.push_back(static_cast<size_t>(it - pc->names.begin()));
    out.acc_noise.push_back(pc->noise[index.back()]);
  }
  // The gyros' noise over the rest period (the first hold), as calibrate-static's
  // (multipos/multipos_holds.h HoldNoiseSigma).
  Hold rest;
  rest.start = holds[0].start;
  rest.end = holds[0].end;
  for (const std::string& ch : helmet.gyroscopes)
    out.gyro_noise.push_back(trial.Has(ch) ? HoldNoiseSigma(trial.Column(ch), rest)
                                           : std::numeric_limits<double>::quiet_NaN());
  const size_t N = index.size();

  // Signal over time, the holds drawn over it by the page.
  std::vector<const std::vector<double>*> series;
  Json names = Json::array();
  for (const std::string& ch : helmet.accelerometers) {
    series.push_back(&trial.Column(ch));
    names.push_back(ch);
  }
  const Envelope env = MinMaxEnvelope(t, series, options.max_buckets);
  Json values = Json::array();
  for (const std::vector<double>& y : env.y) values.push_back(RoundedArray(y));
  out.points += env.x.size() * (1 + N);
  out.plots = 1;
  const Json statistic = HoldStatisticJson(prov, trial, *pc, options, cp, warnings, &out);
  const HoldResiduals residuals = HoldResidualsJson(holds, index, *pc, helmet, &out);
  Json gyros, moves;
  SHCT_RETURN_IF_ERROR(GyroMovesJson(prov, holds, cp, &gyros, &moves, &out));

  const Json* norm = Find(prov, "gravity_norm_error_mm_s2");
  const Json* drift = Find(prov, "drift");
  const Json* rule = Find(prov, "hold_rule");
  size_t hold_frames = 0;
  for (const ProvenanceHold& h : holds) hold_frames += h.end - h.start;
  out.section = {{"id", "multipos"},
                 {"session", session.session},
                 {"file", entry->file},
                 {"frames", frames},
                 {"sample_rate_hz", trial.sample_rate_hz},
                 {"unit", unit},
                 {"method", prov.value("method", "")},
                 {"gauge", prov.value("gauge", "")},
                 {"covariance", prov.value("covariance", "")},
                 {"summary",
                  {{"holds", holds.size()},
                   {"hold_frames", hold_frames},
                   {"norm", norm ? *norm : Json(nullptr)},
                   {"gyros", gyros},
                   {"drift", drift ? *drift : Json(nullptr)},
                   {"hold_rule", rule ? *rule : Json(nullptr)}}},
                 {"signal",
                  {{"t", TimeArray(env.x)},
                   {"decimated", env.decimated},
                   {"channels", names},
                   {"values", values},
                   {"statistic", statistic}}},
                 {"channels", residuals.channels},
                 {"holds", residuals.holds},
                 {"worst", residuals.worst},
                 {"moves", moves}};
  out.trial = {{"id", "multipos"},
               {"session", session.session},
               {"kind", "multipos"},
               {"file", entry->file},
               {"frames", frames}};
  return out;
}

}  // namespace shct
