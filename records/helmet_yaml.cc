// Helmet description YAML (SPEC §5.2).

#include "records/helmet_yaml.h"

#include <map>
#include <set>

#include "core/trial.h"
#include "io/atomic_file.h"
#include "records/yaml_util.h"

namespace shct {
namespace {

using yaml_io::Field;
using yaml_io::FieldError;
using yaml_io::MapFields;

// A rigid fit (SPEC §4, SO positions) needs at least three non-collinear markers.
constexpr size_t kMinMarkers = 3;

std::string LineOf(const Field& f) { return std::to_string(f.mark.line + 1); }

Status ReadChannels(const std::string& file,
                    const Field& field,
                    ColumnClass expected_class,
                    const char* expected_form,
                    std::map<std::string, Field>* seen,
                    std::vector<std::string>* out) {
  std::vector<Field> elements;
  SHCT_RETURN_IF_ERROR(yaml_io::ToStringList(file, field, out, &elements));
  for (size_t i = 0; i < out->size(); ++i) {
    const std::string& name = (*out)[i];
    if (ClassifyColumn(name) != expected_class) {
      return FieldError(file, elements[i],
                        std::string("expected a channel name ") + expected_form +
                            " (a trial column), got '" + name + "'");
    }
    auto [it, inserted] = seen->emplace(name, elements[i]);
    if (!inserted) {
      return FieldError(
          file, elements[i],
          "duplicate channel '" + name + "' (first at line " + LineOf(it->second) + ")");
    }
  }
  return Status::Ok();
}

// element_location_tolerance_mm: 3 finite numbers ≥ 0 (1-σ, mm per axis of {H}).
Status ReadTolerance(const std::string& file, const Field& field, Eigen::Vector3d* out) {
  SHCT_RETURN_IF_ERROR(yaml_io::ToVector3(file, field, out));
  if (!(out->minCoeff() >= 0.0)) {
    return FieldError(file, field,
                      "expected 3 tolerances >= 0 (1-sigma, mm per axis of {H}), got a "
                      "negative one");
  }
  return Status::Ok();
}

bool IsUsableMarkerName(const std::string& name) {
  for (char c : name) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u == 0x7f || c == ',' || c == '"' || c == '\'') return false;
  }
  return !name.empty();
}

// Two names mapped to one label would read one file column twice.
Status CheckLabelsUnique(
    const std::string& file,
    const MapFields& top,
    const std::vector<std::pair<std::string, std::string>>& channels,
    const std::vector<std::pair<std::string, std::string>>& markers) {
  std::map<std::string, std::string> seen;
  for (const auto* list : {&channels, &markers}) {
    for (const auto& [name, label] : *list) {
      auto [it, inserted] = seen.emplace(label, name);
      if (!inserted) {
        return FieldError(
            file, top.self(),
            "label '" + label + "' is mapped to both " + it->second + " and " + name);
      }
    }
  }
  return Status::Ok();
}

StatusOr<HelmetDescription> ParseImpl(std::string_view text, const std::string& file) {
  StatusOr<Field> doc = yaml_io::LoadDocument(text, file);
  if (!doc.ok()) return doc.status();
  StatusOr<MapFields> top = MapFields::Of(file, *doc);
  if (!top.ok()) return top.status();

  HelmetDescription helmet;
  helmet.path = file;
  std::map<std::string, Field> channels;  // every channel name → where it was listed

  StatusOr<Field> acc = top->Require("accelerometers");
  if (!acc.ok()) return acc.status();
  SHCT_RETURN_IF_ERROR(ReadChannels(file, *acc, ColumnClass::kAccelerometer, "acc_<N>",
                                    &channels, &helmet.accelerometers));
  if (helmet.accelerometers.empty()) {
    return FieldError(file, *acc, "expected at least one accelerometer channel");
  }
  const std::set<std::string> accelerometers(helmet.accelerometers.begin(),
                                             helmet.accelerometers.end());

  if (std::optional<Field> gyro = top->Get("gyroscopes")) {
    SHCT_RETURN_IF_ERROR(ReadChannels(file, *gyro, ColumnClass::kGyroscope, "gyro_<N>",
                                      &channels, &helmet.gyroscopes));
  }

  if (std::optional<Field> sites = top->Get("sites")) {
    std::vector<Field> entries;
    SHCT_RETURN_IF_ERROR(yaml_io::ToSequence(file, *sites, &entries));
    std::map<std::string, Field> site_names;
    std::map<std::string, std::string> site_of_channel;
    for (const Field& entry : entries) {
      StatusOr<MapFields> m = MapFields::Of(file, entry);
      if (!m.ok()) return m.status();
      Site site;
      StatusOr<Field> name = m->Require("name");
      if (!name.ok()) return name.status();
      SHCT_RETURN_IF_ERROR(yaml_io::ToString(file, *name, &site.name));
      auto [it, inserted] = site_names.emplace(site.name, *name);
      if (!inserted) {
        return FieldError(file, *name,
                          "duplicate site '" + site.name + "' (first at line " +
                              LineOf(it->second) + ")");
      }
      StatusOr<Field> list = m->Require("channels");
      if (!list.ok()) return list.status();
      std::vector<Field> elements;
      SHCT_RETURN_IF_ERROR(yaml_io::ToStringList(file, *list, &site.channels, &elements));
      if (site.channels.empty()) {
        return FieldError(file, *list, "expected at least one accelerometer channel");
      }
      for (size_t i = 0; i < site.channels.size(); ++i) {
        const std::string& ch = site.channels[i];
        if (accelerometers.count(ch) == 0) {
          return FieldError(file, elements[i],
                            "channel '" + ch + "' is not one of the accelerometers");
        }
        auto [other, fresh] = site_of_channel.emplace(ch, site.name);
        if (!fresh) {
          return FieldError(file, elements[i],
                            "channel '" + ch + "' is already in site '" + other->second +
                                "' (a channel has one location)");
        }
      }
      if (std::optional<Field> tol = m->Get("element_location_tolerance_mm")) {
        Eigen::Vector3d v;
        SHCT_RETURN_IF_ERROR(ReadTolerance(file, *tol, &v));
        site.element_location_tolerance_mm = v;
      }
      helmet.sites.push_back(std::move(site));
    }
  }

  if (std::optional<Field> tol = top->Get("element_location_tolerance_mm")) {
    SHCT_RETURN_IF_ERROR(
        ReadTolerance(file, *tol, &helmet.element_location_tolerance_mm));
    helmet.element_location_tolerance_is_default = false;
  }

  if (std::optional<Field> markers = top->Get("markers")) {
    std::vector<Field> elements;
    if (markers->node.IsMap()) {  // {H1: "helmet:H1", ...}: names and their labels
      SHCT_RETURN_IF_ERROR(
          yaml_io::ToStringMap(file, *markers, &helmet.marker_labels, &elements));
      helmet.markers.clear();
      for (const auto& [name, label] : helmet.marker_labels)
        helmet.markers.push_back(name);
    } else {
      SHCT_RETURN_IF_ERROR(
          yaml_io::ToStringList(file, *markers, &helmet.markers, &elements));
    }
    std::map<std::string, Field> seen;
    for (size_t i = 0; i < helmet.markers.size(); ++i) {
      const std::string& name = helmet.markers[i];
      if (!IsUsableMarkerName(name)) {
        return FieldError(file, elements[i],
                          "expected a marker name without spaces, commas or quotes "
                          "(its trial columns are <name>_x, _y, _z), got '" +
                              name + "'");
      }
      auto [it, inserted] = seen.emplace(name, elements[i]);
      if (!inserted) {
        return FieldError(
            file, elements[i],
            "duplicate marker '" + name + "' (first at line " + LineOf(it->second) + ")");
      }
    }
    if (!helmet.markers.empty() && helmet.markers.size() < kMinMarkers) {
      return FieldError(file, *markers,
                        "expected at least 3 helmet markers (the rigid fit of SO trials "
                        "needs 3), got " +
                            std::to_string(helmet.markers.size()));
    }
  }
  if (std::optional<Field> labels = top->Get("channels")) {
    std::vector<Field> values;
    SHCT_RETURN_IF_ERROR(
        yaml_io::ToStringMap(file, *labels, &helmet.channel_labels, &values));
    for (size_t i = 0; i < helmet.channel_labels.size(); ++i) {
      if (channels.count(helmet.channel_labels[i].first) == 0) {
        return FieldError(
            file, values[i],
            "channel '" + helmet.channel_labels[i].first +
                "' is not one of the helmet's accelerometers or gyroscopes");
      }
    }
  }
  SHCT_RETURN_IF_ERROR(
      CheckLabelsUnique(file, *top, helmet.channel_labels, helmet.marker_labels));
  return helmet;
}

}  // namespace

StatusOr<HelmetDescription> ParseHelmetYaml(std::string_view text,
                                            const std::string& name) {
  return yaml_io::Guarded<HelmetDescription>(name, "helmet description",
                                             [&] { return ParseImpl(text, name); });
}

StatusOr<HelmetDescription> ReadHelmetYaml(const std::string& path) {
  StatusOr<std::string> text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseHelmetYaml(*text, path);
}

Status WriteHelmetYaml(const std::string& path, const HelmetDescription& helmet) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "accelerometers" << YAML::Value;
  yaml_io::EmitStringList(out, helmet.accelerometers);
  out << YAML::Key << "gyroscopes" << YAML::Value;
  yaml_io::EmitStringList(out, helmet.gyroscopes);
  out << YAML::Key << "sites" << YAML::Value;
  if (helmet.sites.empty()) out << YAML::Flow;
  out << YAML::BeginSeq;
  for (const Site& site : helmet.sites) {
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << site.name;
    out << YAML::Key << "channels" << YAML::Value;
    yaml_io::EmitStringList(out, site.channels);
    if (site.element_location_tolerance_mm) {
      out << YAML::Key << "element_location_tolerance_mm" << YAML::Value;
      yaml_io::EmitVector3(out, *site.element_location_tolerance_mm);
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  // Only when stated: a helmet read without it is written without it (the default
  // still applies, and is still said).
  if (!helmet.element_location_tolerance_is_default) {
    out << YAML::Key << "element_location_tolerance_mm" << YAML::Value;
    yaml_io::EmitVector3(out, helmet.element_location_tolerance_mm);
  }
  out << YAML::Key << "markers" << YAML::Value;
  if (helmet.marker_labels.empty()) {
    yaml_io::EmitStringList(out, helmet.markers);
  } else {
    yaml_io::EmitStringMap(out, helmet.marker_labels);
  }
  if (!helmet.channel_labels.empty()) {
    out << YAML::Key << "channels" << YAML::Value;
    yaml_io::EmitStringMap(out, helmet.channel_labels);
  }
  out << YAML::EndMap;

  StatusOr<std::string> text = yaml_io::EmittedText(path, out);
  if (!text.ok()) return text.status();
  StatusOr<HelmetDescription> check = ParseHelmetYaml(*text, path);
  if (!check.ok()) {
    return Status::Error(path + ": refusing to write an invalid helmet description (" +
                         check.status().message() + ")");
  }
  return WriteFileAtomically(path, *text);
}

}  // namespace shct
