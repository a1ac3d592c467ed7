// Session manifest YAML (SPEC §5.7).

#include "records/session_yaml.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <system_error>

#include "core/format.h"
#include "core/trial.h"
#include "io/atomic_file.h"
#include "records/helmet_yaml.h"
#include "records/rig_yaml.h"
#include "records/yaml_util.h"

namespace shct {
namespace {

namespace fs = std::filesystem;
using yaml_io::Field;
using yaml_io::FieldError;
using yaml_io::MapFields;

constexpr TrialKind kAllKinds[] = {
    TrialKind::kSoReference, TrialKind::kSoWand,   TrialKind::kSoMotion,
    TrialKind::kMp,          TrialKind::kDpStatic, TrialKind::kDpDynamic,
    TrialKind::kDpVerify,    TrialKind::kRest,     TrialKind::kMultipos,
    TrialKind::kImpact,
};

std::string KindList() {
  std::string s;
  for (TrialKind k : kAllKinds)
    s += std::string(s.empty() ? "" : ", ") + TrialKindName(k);
  return s;
}

// The manifest as parsed, with where each path was written (for later messages).
struct ParsedTrial {
  TrialEntry entry;
  Field file, rig, site;
};
struct ParsedManifest {
  SessionManifest manifest;
  Field helmet;
  std::optional<Field> gravity;  // gravity_mm_s2, when the manifest states it
  std::vector<ParsedTrial> trials;
};

Status ReadTrial(const std::string& file, const Field& field, ParsedTrial* out) {
  StatusOr<MapFields> m = MapFields::Of(file, field);
  if (!m.ok()) return m.status();
  TrialEntry& t = out->entry;
  t.manifest_line = field.mark.line + 1;

  StatusOr<Field> kind = m->Require("kind");
  if (!kind.ok()) return kind.status();
  std::string kind_name;
  SHCT_RETURN_IF_ERROR(yaml_io::ToString(file, *kind, &kind_name));
  if (!ParseTrialKind(kind_name, &t.kind)) {
    return FieldError(
        file, *kind,
        "unknown trial kind '" + kind_name + "'; expected one of " + KindList());
  }

  StatusOr<Field> trial_file = m->Require("file");
  if (!trial_file.ok()) return trial_file.status();
  SHCT_RETURN_IF_ERROR(yaml_io::ToString(file, *trial_file, &t.file));
  out->file = *trial_file;

  if (t.kind == TrialKind::kSoWand) {
    StatusOr<Field> site = m->Require("site");
    if (!site.ok()) return site.status();
    SHCT_RETURN_IF_ERROR(yaml_io::ToString(file, *site, &t.site));
    out->site = *site;
    StatusOr<Field> tip = m->Require("tip_mm");
    if (!tip.ok()) return tip.status();
    SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(file, *tip, &t.tip_mm));
    if (!(t.tip_mm > 0.0)) {
      return FieldError(file, *tip,
                        "expected a positive distance from WAND_2 to the tip (mm), got " +
                            internal::FormatNumber(t.tip_mm));
    }
    if (std::optional<Field> tip_std = m->Get("tip_std_mm")) {
      double v = 0.0;
      SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(file, *tip_std, &v));
      if (!(v >= 0.0)) {
        return FieldError(
            file, *tip_std,
            "expected the 1-sigma of tip_mm, >= 0 mm, got " + internal::FormatNumber(v));
      }
      t.tip_std_mm = v;
    }
  }
  if (TrialKindNeedsRig(t.kind)) {
    StatusOr<Field> rig = m->Require("rig");
    if (!rig.ok()) return rig.status();
    SHCT_RETURN_IF_ERROR(yaml_io::ToString(file, *rig, &t.rig));
    out->rig = *rig;
  }
  if (t.kind == TrialKind::kRest) {
    if (std::optional<Field> g = m->Get("gravity_in_helmet")) {
      Eigen::Vector3d v;
      SHCT_RETURN_IF_ERROR(yaml_io::ToVector3(file, *g, &v));
      const double norm = v.stableNorm();
      if (!(norm > 0.0) || !std::isfinite(norm)) {
        return FieldError(file, *g, "expected a non-zero direction of gravity in {H}");
      }
      t.gravity_in_helmet = v / norm;
    }
  }
  if (t.kind == TrialKind::kMultipos) {
    if (std::optional<Field> unit = m->Get("unit")) {
      SHCT_RETURN_IF_ERROR(yaml_io::ToString(file, *unit, &t.channel_unit));
      if (t.channel_unit.empty())
        return FieldError(file, *unit, "expected the channels' unit (e.g. V, counts)");
    }
  }
  return Status::Ok();
}

StatusOr<ParsedManifest> ParseStructure(const std::string& text,
                                        const std::string& file) {
  StatusOr<Field> doc = yaml_io::LoadDocument(text, file);
  if (!doc.ok()) return doc.status();
  StatusOr<MapFields> top = MapFields::Of(file, *doc);
  if (!top.ok()) return top.status();

  ParsedManifest parsed;
  SessionManifest& s = parsed.manifest;
  s.path = file;
  StatusOr<Field> session = top->Require("session");
  if (!session.ok()) return session.status();
  SHCT_RETURN_IF_ERROR(yaml_io::ToString(file, *session, &s.session));

  StatusOr<Field> helmet = top->Require("helmet");
  if (!helmet.ok()) return helmet.status();
  SHCT_RETURN_IF_ERROR(yaml_io::ToString(file, *helmet, &s.helmet));
  parsed.helmet = *helmet;

  if (std::optional<Field> g = top->Get("gravity_mm_s2")) {
    SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(file, *g, &s.gravity_mm_s2));
    parsed.gravity = g;
    if (!(s.gravity_mm_s2 > 0.0)) {
      return FieldError(file, *g,
                        "expected a positive magnitude of gravity (mm/s^2), got " +
                            internal::FormatNumber(s.gravity_mm_s2));
    }
  }
  if (std::optional<Field> ppm = top->Get("sample_rate_std_ppm")) {
    SHCT_RETURN_IF_ERROR(yaml_io::ToNumber(file, *ppm, &s.sample_rate_std_ppm));
    if (!(s.sample_rate_std_ppm >= 0.0)) {
      return FieldError(file, *ppm,
                        "expected a 1-sigma of the sample rate >= 0 (ppm), got " +
                            internal::FormatNumber(s.sample_rate_std_ppm));
    }
  }

  // Name mappings (SPEC §5.1): our channel (acc_N, gyro_N, enc_N) or marker → the
  // trial files' label.
  if (std::optional<Field> labels = top->Get("channels")) {
    std::vector<Field> values;
    SHCT_RETURN_IF_ERROR(yaml_io::ToStringMap(file, *labels, &s.channel_labels, &values));
    for (size_t i = 0; i < s.channel_labels.size(); ++i) {
      const ColumnClass c = ClassifyColumn(s.channel_labels[i].first);
      if (c != ColumnClass::kAccelerometer && c != ColumnClass::kGyroscope &&
          c != ColumnClass::kEncoder) {
        return FieldError(file, values[i],
                          "expected a channel name acc_<N>, gyro_<N> or enc_<N> as the "
                          "key, got '" +
                              s.channel_labels[i].first + "'");
      }
    }
  }
  if (std::optional<Field> labels = top->Get("markers")) {
    SHCT_RETURN_IF_ERROR(yaml_io::ToStringMap(file, *labels, &s.marker_labels));
  }

  StatusOr<Field> trials = top->Require("trials");
  if (!trials.ok()) return trials.status();
  std::vector<Field> entries;
  SHCT_RETURN_IF_ERROR(yaml_io::ToSequence(file, *trials, &entries));
  for (const Field& entry : entries) {
    ParsedTrial t;
    SHCT_RETURN_IF_ERROR(ReadTrial(file, entry, &t));
    parsed.trials.push_back(std::move(t));
  }
  return parsed;
}

StatusOr<ParsedManifest> ParseGuarded(const std::string& text, const std::string& file) {
  return yaml_io::Guarded<ParsedManifest>(file, "session manifest",
                                          [&] { return ParseStructure(text, file); });
}

std::string Resolve(const std::string& manifest, const std::string& relative) {
  const fs::path p(relative);
  if (p.is_absolute()) return relative;
  return (fs::path(manifest).parent_path() / p).string();
}

// The file `resolved` (written at `field` of the manifest) must exist.
Status CheckExists(const std::string& manifest,
                   const Field& field,
                   const std::string& what,
                   const std::string& resolved) {
  std::error_code ec;
  const fs::file_status st = fs::status(resolved, ec);
  if (!fs::exists(st)) {
    return FieldError(manifest, field, what + " '" + resolved + "' not found");
  }
  if (fs::is_directory(st)) {
    return FieldError(manifest, field,
                      what + " '" + resolved + "' is a folder, expected a file");
  }
  return Status::Ok();
}

// One g₀ (header): |a − b| ≤ kGravityAgreement · max(a, b) agrees.
constexpr double kGravityAgreement = 1e-5;

bool SameGravity(double a, double b) {
  return std::abs(a - b) <= kGravityAgreement * std::max(a, b);
}

// "dp.yaml:1 (gravity_mm_s2 9806.65, trial dp_static.csv)"
std::string RigGravity(const TrialEntry& t) {
  const RigDescription& r = *t.rig_description;
  return r.path + ":" + std::to_string(r.gravity_line) + " (gravity_mm_s2 " +
         internal::FormatNumber(r.gravity_mm_s2) + ", trial " + t.file + ")";
}

// The manifest's g₀ against its rigs' (header "One g₀"): refused when two stated values
// disagree; then the session's (stated, else the first stating rig's, else the
// default) is every rig's.
Status ReconcileGravity(const std::string& path,
                        const std::optional<Field>& stated,
                        SessionManifest* s) {
  constexpr const char* kFix =
      "; one g₀ per session: state the same value in both, or in one only (the stated "
      "one then applies to the session and all its rigs)";
  const TrialEntry* first = nullptr;  // the first trial whose rig states g₀
  for (const TrialEntry& t : s->trials) {
    if (!t.rig_description || t.rig_description->gravity_line == 0) continue;
    const double rig = t.rig_description->gravity_mm_s2;
    if (stated) {
      if (!SameGravity(s->gravity_mm_s2, rig))
        return FieldError(path, *stated,
                          internal::FormatNumber(s->gravity_mm_s2) +
                              " mm/s² disagrees with the rig file " + RigGravity(t) +
                              kFix);
    } else if (first == nullptr) {
      first = &t;
    } else if (!SameGravity(first->rig_description->gravity_mm_s2, rig)) {
      return InputError(t.rig_description->path, t.rig_description->gravity_line, 1,
                        "gravity_mm_s2: " + internal::FormatNumber(rig) +
                            " mm/s² disagrees with the rig file " + RigGravity(*first) +
                            ", both in the session " + path + kFix);
    }
  }
  if (!stated && first != nullptr)
    s->gravity_mm_s2 = first->rig_description->gravity_mm_s2;
  for (TrialEntry& t : s->trials)
    if (t.rig_description) t.rig_description->gravity_mm_s2 = s->gravity_mm_s2;
  return Status::Ok();
}

std::string SiteList(const HelmetDescription& helmet) {
  if (helmet.sites.empty()) return "it has no sites";
  std::string s = "its sites: ";
  for (size_t i = 0; i < helmet.sites.size(); ++i)
    s += (i ? ", " : "") + helmet.sites[i].name;
  return s;
}

}  // namespace

StatusOr<SessionManifest> ReadSessionYaml(const std::string& path) {
  StatusOr<std::string> text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  StatusOr<ParsedManifest> parsed = ParseGuarded(*text, path);
  if (!parsed.ok()) return parsed.status();
  SessionManifest& s = parsed->manifest;

  s.helmet_path = Resolve(path, s.helmet);
  SHCT_RETURN_IF_ERROR(CheckExists(path, parsed->helmet, "helmet file", s.helmet_path));
  StatusOr<HelmetDescription> helmet = ReadHelmetYaml(s.helmet_path);
  if (!helmet.ok()) return helmet.status();
  s.helmet_description = *helmet;

  std::map<std::string, RigDescription> rigs;  // resolved path → rig, each read once
  for (ParsedTrial& p : parsed->trials) {
    TrialEntry& t = p.entry;
    t.file_path = Resolve(path, t.file);
    SHCT_RETURN_IF_ERROR(CheckExists(path, p.file, "trial file", t.file_path));
    if (t.kind == TrialKind::kSoWand &&
        s.helmet_description.FindSite(t.site) == nullptr) {
      return FieldError(path, p.site,
                        "site '" + t.site + "' is not in the helmet " + s.helmet_path +
                            " (" + SiteList(s.helmet_description) + ")");
    }
    if (TrialKindNeedsRig(t.kind)) {
      t.rig_path = Resolve(path, t.rig);
      auto it = rigs.find(t.rig_path);
      if (it == rigs.end()) {
        SHCT_RETURN_IF_ERROR(CheckExists(path, p.rig, "rig file", t.rig_path));
        StatusOr<RigDescription> rig = ReadRigYaml(t.rig_path);
        if (!rig.ok()) return rig.status();
        it = rigs.emplace(t.rig_path, *rig).first;
      }
      t.rig_description = it->second;
    }
    s.trials.push_back(t);
  }
  SHCT_RETURN_IF_ERROR(ReconcileGravity(path, parsed->gravity, &s));
  return std::move(parsed->manifest);
}

Status WriteSessionYaml(const std::string& path, const SessionManifest& session) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "session" << YAML::Value << session.session;
  out << YAML::Key << "helmet" << YAML::Value << session.helmet;
  out << YAML::Key << "gravity_mm_s2" << YAML::Value
      << internal::FormatNumber(session.gravity_mm_s2);
  if (session.sample_rate_std_ppm != 0.0)
    out << YAML::Key << "sample_rate_std_ppm" << YAML::Value
        << internal::FormatNumber(session.sample_rate_std_ppm);
  if (!session.channel_labels.empty()) {
    out << YAML::Key << "channels" << YAML::Value;
    yaml_io::EmitStringMap(out, session.channel_labels);
  }
  if (!session.marker_labels.empty()) {
    out << YAML::Key << "markers" << YAML::Value;
    yaml_io::EmitStringMap(out, session.marker_labels);
  }
  out << YAML::Key << "trials" << YAML::Value;
  if (session.trials.empty()) out << YAML::Flow;
  out << YAML::BeginSeq;
  for (const TrialEntry& t : session.trials) {
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "kind" << YAML::Value << TrialKindName(t.kind);
    out << YAML::Key << "file" << YAML::Value << t.file;
    if (t.kind == TrialKind::kSoWand) {
      out << YAML::Key << "site" << YAML::Value << t.site;
      out << YAML::Key << "tip_mm" << YAML::Value << internal::FormatNumber(t.tip_mm);
      if (t.tip_std_mm)
        out << YAML::Key << "tip_std_mm" << YAML::Value
            << internal::FormatNumber(*t.tip_std_mm);
    }
    if (TrialKindNeedsRig(t.kind)) out << YAML::Key << "rig" << YAML::Value << t.rig;
    if (t.kind == TrialKind::kRest) {
      out << YAML::Key << "gravity_in_helmet" << YAML::Value;
      yaml_io::EmitVector3(out, t.gravity_in_helmet);
    }
    if (t.kind == TrialKind::kMultipos && t.channel_unit != "V")
      out << YAML::Key << "unit" << YAML::Value << t.channel_unit;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;

  StatusOr<std::string> text = yaml_io::EmittedText(path, out);
  if (!text.ok()) return text.status();
  StatusOr<ParsedManifest> check = ParseGuarded(*text, path);
  if (!check.ok()) {
    return Status::Error(path + ": refusing to write an invalid session manifest (" +
                         check.status().message() + ")");
  }
  return WriteFileAtomically(path, *text);
}

}  // namespace shct
