#include "health/inspect.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/trial.h"
#include "io/c3d_reader.h"
#include "io/trial_source.h"
#include "session/trial_options.h"

namespace shct {
namespace {

// `gyros`: the helmet's gyros with a column in the trial (all of them when unknown).
std::string CanCalibrate(const TrialEntry& e,
                         const SessionManifest& s,
                         const std::vector<std::string>& gyros) {
  const std::vector<std::string>& all = s.helmet_description.gyroscopes;
  std::string names;
  for (const std::string& g : gyros) names += (names.empty() ? "" : ", ") + g;
  // What a rig trial that turns the helmet adds for the gyros.
  const std::string turning =
      all.empty()     ? ""
      : gyros.empty() ? "; not the gyros (no gyro column)"
      : gyros == all  ? "; gyro sensitivity, axis, offset"
                      : "; gyro sensitivity, axis, offset of " + names + " only";
  switch (e.kind) {
    case TrialKind::kSoReference:
      return "helmet frame {H} from the cross; helmet markers' {H} coordinates";
    case TrialKind::kSoWand:
      return "position of site " + e.site + " (wand tip, SO)";
    case TrialKind::kSoMotion:
      return "accelerometer sensitivity, axis, offset (SO, quasi-static gravity)";
    case TrialKind::kMp:
      return std::string(s.TrialsOfKind(TrialKind::kMp).size() >= 2
                             ? "accelerometer sensitivity, axis, offset (MP, with the "
                               "other mounting)"
                             : "accelerometer sensitivity, axis, offset (MP) — needs a "
                               "second mounting rotated 90°") +
             (turning.empty() || gyros.empty() ? turning : turning + " (refine)");
    case TrialKind::kDpStatic:
      return "accelerometer sensitivity, axis, offset (DP static attitudes)";
    case TrialKind::kDpDynamic:
      return "accelerometer positions and offsets (DP, eq. 15)" +
             (gyros.empty() && !all.empty()
                  ? std::string("; not the gyros (no gyro column: calibrate-gyro needs "
                                "them)")
                  : turning);
    case TrialKind::kDpVerify:
      return "nothing: verification of kinematics against the DP reference";
    case TrialKind::kRest:
      return "offsets of the day (kinematics)";
    case TrialKind::kMultipos:
      return "accelerometer sensitivity, axis, offset from gravity in the holds" +
             std::string(gyros.empty() ? "" : "; gyros from the moves") +
             " (calibrate-static)";
    case TrialKind::kImpact:
      return "nothing: a head impact recording (test trial)";
  }
  return "";
}

void Describe(const Trial& trial, const TrialReadOptions& options, TrialInspection* out) {
  out->frames = trial.frames();
  out->rate_hz = trial.sample_rate_hz;
  out->timing = trial.timing;
  const std::vector<double>& t = trial.Column("t");
  out->duration_s = t.empty() ? 0.0 : t.back() - t.front();
  size_t marker_samples = 0, gaps = 0;
  for (size_t k = 0; k < trial.names.size(); ++k) {
    const std::string& name = trial.names[k];
    const std::vector<double>& col = trial.columns[k];
    switch (ClassifyColumn(name)) {
      case ColumnClass::kAccelerometer:
      case ColumnClass::kGyroscope: {
        if (ClassifyColumn(name) == ColumnClass::kAccelerometer)
          ++out->accelerometers;
        else
          ++out->gyroscopes;
        for (double v : col) {
          if (v <= options.rail_low_v + options.rail_margin_v ||
              v >= options.rail_high_v - options.rail_margin_v)
            ++out->saturated_samples;
        }
        break;
      }
      case ColumnClass::kEncoder: {
        ++out->encoders;
        auto [lo, hi] = std::minmax_element(col.begin(), col.end());
        out->encoder_ranges_deg.push_back({name, {*lo, *hi}});
        break;
      }
      case ColumnClass::kMarker:
        marker_samples += col.size();
        for (double v : col) gaps += std::isnan(v) ? 1 : 0;
        break;
      default:
        break;
    }
  }
  out->markers = static_cast<int>(trial.MarkerNames().size());
  out->marker_gap_percent =
      marker_samples ? 100.0 * static_cast<double>(gaps) / marker_samples : 0.0;
}

// C3D files get their own description (C3dDescription).
void AddFormatDetails(const std::string& path, TrialInspection* out) {
  StatusOr<TrialFormat> format = DetectTrialFormat(path);
  if (!format.ok() || *format != TrialFormat::kC3d) return;
  StatusOr<C3dDescription> d = DescribeC3d(path);
  if (d.ok()) out->details = FormatC3dDescription(*d);
}

}  // namespace

TrialInspection InspectTrial(const std::string& path,
                             const std::vector<std::string>& required,
                             ProgressMeter* progress,
                             double max_time_jitter,
                             const std::map<std::string, std::string>& column_labels) {
  TrialInspection out;
  out.file = path;
  out.kind = "trial";
  out.can_calibrate = "(kind unknown without a manifest)";
  TrialReadOptions options;
  options.required_columns = required;
  options.max_time_jitter = max_time_jitter;
  options.progress = progress;
  options.column_labels = column_labels;
  StatusOr<Trial> trial = ReadTrial(path, options, &out.warnings);
  if (!trial.ok()) {
    out.error = trial.status().message();
    return out;
  }
  out.ok = true;
  Describe(*trial, options, &out);
  AddFormatDetails(path, &out);
  return out;
}

namespace {

std::string Mm(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// The documented defaults a session relies on (SessionInspection::defaults_used).
std::vector<std::string> DefaultsUsed(const SessionManifest& session) {
  std::vector<std::string> out;
  const HelmetDescription& h = session.helmet_description;
  if (h.UsesDefaultElementLocationTolerance()) {
    const std::string d = Mm(kDefaultElementLocationToleranceMm);
    out.push_back(h.path + ": element_location_tolerance_mm not given: the default [" +
                  d + ", " + d + ", " + d +
                  "] mm (1-sigma per axis of {H}, where an element may sit relative to "
                  "the point the SO wand touches; docs/data-contract.md §4) is used" +
                  (h.sites.empty() ? std::string() : " for the sites without their own"));
  }
  size_t wands = 0;
  std::string files;
  for (const TrialEntry* e : session.TrialsOfKind(TrialKind::kSoWand)) {
    if (e->tip_std_mm) continue;
    ++wands;
    if (wands <= 3) files += (files.empty() ? "" : ", ") + e->file;
  }
  if (wands > 0) {
    out.push_back(session.path + ": " + std::to_string(wands) +
                  " so_wand trial(s) without tip_std_mm (" + files +
                  (wands > 3 ? ", ..." : "") + "): the default " + Mm(kDefaultTipStdMm) +
                  " mm (1-sigma of tip_mm) is used");
  }
  return out;
}

}  // namespace

SessionInspection InspectSession(const SessionManifest& session,
                                 ProgressMeter* progress,
                                 const RestCheckOptions& rest_check) {
  SessionInspection out;
  out.defaults_used = DefaultsUsed(session);
  for (const TrialEntry& e : session.trials) {
    TrialInspection ti;
    ti.file = e.file_path;
    ti.kind = TrialKindName(e.kind);
    ti.can_calibrate = CanCalibrate(e, session, session.helmet_description.gyroscopes);
    TrialReadOptions options = TrialOptionsFor(session, e);
    options.progress = progress;
    StatusOr<Trial> trial = ReadTrial(e.file_path, options, &ti.warnings);
    if (!trial.ok()) {
      ti.error = trial.status().message();
      out.problems.push_back(ti.error);
    } else {
      ti.ok = true;
      Describe(*trial, options, &ti);
      if (e.kind == TrialKind::kRest) {
        // What kinematics and refine would refuse (health/rest_check.h).
        std::vector<std::string> channels = session.helmet_description.accelerometers;
        channels.insert(channels.end(), session.helmet_description.gyroscopes.begin(),
                        session.helmet_description.gyroscopes.end());
        const Status rest = CheckRestTrial(*trial, channels, rest_check);
        if (!rest.ok()) {
          out.problems.push_back(rest.message());
          ti.warnings.push_back({"unusable as a rest trial: " + rest.message()});
        }
      }
      std::vector<std::string> present;
      for (const std::string& g : session.helmet_description.gyroscopes)
        if (trial->Has(g)) present.push_back(g);
      ti.can_calibrate = CanCalibrate(e, session, present);
      AddFormatDetails(e.file_path, &ti);
    }
    out.trials.push_back(std::move(ti));
  }
  return out;
}

std::string FormatInspection(const SessionInspection& in) {
  std::ostringstream os;
  char buf[256];
  for (const std::string& d : in.defaults_used) os << "default used: " << d << "\n";
  if (!in.defaults_used.empty()) os << "\n";
  for (const TrialInspection& t : in.trials) {
    os << t.kind << "  " << t.file << "\n";
    if (!t.ok) {
      os << "  INVALID: " << t.error << "\n\n";
      continue;
    }
    std::snprintf(buf, sizeof buf,
                  "  frames %zu   rate %.6g Hz   duration %.3f s\n"
                  "  channels: %d acc, %d gyro, %d enc, %d markers\n"
                  "  marker gaps %.2f %%   saturated samples %zu\n",
                  t.frames, t.rate_hz, t.duration_s, t.accelerometers, t.gyroscopes,
                  t.encoders, t.markers, t.marker_gap_percent, t.saturated_samples);
    os << buf;
    if (t.timing.nominal_interval_s > 0.0)
      os << "  timing: " << FormatTiming(t.timing) << "\n";
    for (const auto& [enc, range] : t.encoder_ranges_deg) {
      std::snprintf(buf, sizeof buf, "  %s range %.3f° … %.3f°\n", enc.c_str(),
                    range.first, range.second);
      os << buf;
    }
    os << "  calibrates: " << t.can_calibrate << "\n";
    os << t.details;
    for (const Warning& w : t.warnings) os << "  warning: " << w.message << "\n";
    os << "\n";
  }
  if (in.ok()) {
    os << "all " << in.trials.size() << " trials valid\n";
  } else {
    os << in.problems.size() << " problem(s):\n";
    for (const auto& p : in.problems) os << "  " << p << "\n";
  }
  return os.str();
}

}  // namespace shct
