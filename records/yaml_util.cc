// Shared helpers of the YAML readers and writers (SPEC §5.2, §5.3, §5.7).

#include "records/yaml_util.h"

#include <charconv>
#include <cmath>
#include <system_error>

#include "core/format.h"

namespace shct {
namespace yaml_io {
namespace {

int OneBased(int zero_based) { return zero_based >= 0 ? zero_based + 1 : 0; }

std::string Quote(const std::string& s) {
  constexpr size_t kMaxShown = 40;  // keep the message one readable line
  std::string shown;
  for (char c : s.substr(0, kMaxShown)) {
    const unsigned char u = static_cast<unsigned char>(c);
    shown += (u < 0x20 || u == 0x7f) ? '?' : c;
  }
  if (s.size() > kMaxShown) shown += "...";
  return "'" + shown + "'";
}

std::string Child(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

}  // namespace

Status FieldError(const std::string& file, const Field& field, const std::string& what) {
  const std::string where = field.path.empty() ? "" : field.path + ": ";
  return InputError(file, OneBased(field.mark.line), OneBased(field.mark.column),
                    OneLine(where + what));
}

std::string OneLine(std::string text) {
  for (char& c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) c = '?';
  }
  return text;
}

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Sequence:
      return "a list of " + std::to_string(node.size());
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Scalar:
      if (node.Tag() == "!") return "the quoted string " + Quote(node.Scalar());
      return Quote(node.Scalar());
  }
  return "something else";
}

StatusOr<Field> LoadDocument(std::string_view text, const std::string& file) {
  try {
    Field doc;
    doc.node = YAML::Load(std::string(text));
    doc.mark = doc.node.Mark();
    if (doc.mark.is_null()) doc.mark = YAML::Mark();  // empty document: point at 1:1
    return doc;
  } catch (const YAML::Exception& e) {
    return InputError(file, OneBased(e.mark.line), OneBased(e.mark.column),
                      OneLine("malformed YAML: " + e.msg));
  }
}

StatusOr<MapFields> MapFields::Of(const std::string& file, const Field& field) {
  if (!field.node.IsMap()) {
    return FieldError(file, field,
                      "expected a mapping (key: value), got " + Describe(field.node));
  }
  MapFields m;
  m.file_ = file;
  m.self_ = field;
  for (auto it = field.node.begin(); it != field.node.end(); ++it) {
    // Copies: yaml-cpp's iterator yields a temporary pair (it->first would dangle).
    const std::pair<YAML::Node, YAML::Node> kv_pair = *it;
    const YAML::Node key = kv_pair.first;
    Field key_field{key, key.Mark(), field.path};
    if (!key.IsScalar()) {
      return FieldError(file, key_field, "expected a plain key, got " + Describe(key));
    }
    const std::string name = key.Scalar();
    for (const auto& kv : m.fields_) {
      if (kv.first == name) {
        return FieldError(file, key_field,
                          "key " + Quote(name) + " given twice (first at line " +
                              std::to_string(OneBased(kv.second.mark.line)) + ")");
      }
    }
    Field value{kv_pair.second, kv_pair.second.Mark(), Child(field.path, name)};
    // A missing value has no useful mark of its own: point at its key.
    if (!value.node.IsDefined() || value.node.IsNull() || value.mark.is_null()) {
      value.mark = key.Mark();
    }
    m.fields_.emplace_back(name, value);
  }
  return m;
}

std::optional<Field> MapFields::Get(const std::string& key) const {
  for (const auto& kv : fields_)
    if (kv.first == key) return kv.second;
  return std::nullopt;
}

StatusOr<Field> MapFields::Require(const std::string& key) const {
  std::optional<Field> f = Get(key);
  if (!f) return FieldError(file_, self_, "missing required key '" + key + "'");
  return *f;
}

Status ToString(const std::string& file,
                const Field& field,
                std::string* out,
                bool allow_empty) {
  if (!field.node.IsScalar()) {
    return FieldError(file, field, "expected a name, got " + Describe(field.node));
  }
  if (!allow_empty && field.node.Scalar().empty()) {
    return FieldError(file, field, "expected a non-empty name");
  }
  *out = field.node.Scalar();
  return Status::Ok();
}

Status ToNumber(const std::string& file, const Field& field, double* out) {
  const std::string expected = "expected a number, got ";
  if (!field.node.IsScalar() || field.node.Tag() == "!") {
    return FieldError(file, field, expected + Describe(field.node));
  }
  const std::string& s = field.node.Scalar();
  const char* begin = s.data();
  const char* end = s.data() + s.size();
  if (begin != end && *begin == '+') ++begin;  // from_chars refuses a leading '+'
  double value = 0.0;
  const std::from_chars_result r = std::from_chars(begin, end, value);
  if (begin == end || r.ec == std::errc::invalid_argument || r.ptr != end) {
    return FieldError(file, field, expected + Describe(field.node));
  }
  if (r.ec == std::errc::result_out_of_range || !std::isfinite(value)) {
    return FieldError(file, field, "expected a finite number, got " + Quote(s));
  }
  *out = value;
  return Status::Ok();
}

Status ToSequence(const std::string& file, const Field& field, std::vector<Field>* out) {
  if (!field.node.IsSequence()) {
    return FieldError(file, field, "expected a list, got " + Describe(field.node));
  }
  out->clear();
  size_t i = 0;
  for (auto it = field.node.begin(); it != field.node.end(); ++it, ++i) {
    const YAML::Node element = *it;
    Field f{element, element.Mark(), field.path + "[" + std::to_string(i) + "]"};
    if (element.IsNull() || f.mark.is_null()) f.mark = field.mark;
    out->push_back(f);
  }
  return Status::Ok();
}

Status ToVector3(const std::string& file, const Field& field, Eigen::Vector3d* out) {
  if (!field.node.IsSequence() || field.node.size() != 3) {
    return FieldError(file, field,
                      "expected 3 numbers [x, y, z], got " + Describe(field.node));
  }
  std::vector<Field> elements;
  SHCT_RETURN_IF_ERROR(ToSequence(file, field, &elements));
  for (int k = 0; k < 3; ++k)
    SHCT_RETURN_IF_ERROR(ToNumber(file, elements[k], &(*out)[k]));
  return Status::Ok();
}

Status ToMatrix3(const std::string& file, const Field& field, Eigen::Matrix3d* out) {
  if (!field.node.IsSequence() || field.node.size() != 3) {
    return FieldError(file, field,
                      "expected 3 rows of 3 numbers, got " + Describe(field.node));
  }
  std::vector<Field> rows;
  SHCT_RETURN_IF_ERROR(ToSequence(file, field, &rows));
  for (int r = 0; r < 3; ++r) {
    Eigen::Vector3d row;
    SHCT_RETURN_IF_ERROR(ToVector3(file, rows[r], &row));
    out->row(r) = row.transpose();
  }
  return Status::Ok();
}

Status ToStringList(const std::string& file,
                    const Field& field,
                    std::vector<std::string>* out,
                    std::vector<Field>* elements) {
  if (!field.node.IsSequence()) {
    return FieldError(
        file, field, "expected a list of names [a, b, ...], got " + Describe(field.node));
  }
  std::vector<Field> items;
  SHCT_RETURN_IF_ERROR(ToSequence(file, field, &items));
  out->clear();
  for (const Field& item : items) {
    std::string name;
    SHCT_RETURN_IF_ERROR(ToString(file, item, &name));
    out->push_back(name);
  }
  if (elements) *elements = items;
  return Status::Ok();
}

Status ToStringMap(const std::string& file,
                   const Field& field,
                   std::vector<std::pair<std::string, std::string>>* out,
                   std::vector<Field>* values) {
  StatusOr<MapFields> m = MapFields::Of(file, field);
  if (!m.ok()) return m.status();
  out->clear();
  if (values) values->clear();
  for (const auto& [key, value] : m->fields()) {
    std::string text;
    SHCT_RETURN_IF_ERROR(ToString(file, value, &text));
    out->emplace_back(key, text);
    if (values) values->push_back(value);
  }
  return Status::Ok();
}

void EmitStringMap(YAML::Emitter& out,
                   const std::vector<std::pair<std::string, std::string>>& pairs) {
  out << YAML::Flow << YAML::BeginMap;
  for (const auto& [k, v] : pairs) {
    out << YAML::Key << k << YAML::Value << YAML::DoubleQuoted << v;
  }
  out << YAML::EndMap;
}

void EmitVector3(YAML::Emitter& out, const Eigen::Vector3d& v) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int k = 0; k < 3; ++k) out << internal::FormatNumber(v[k]);
  out << YAML::EndSeq;
}

void EmitMatrix3(YAML::Emitter& out, const Eigen::Matrix3d& m) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int r = 0; r < 3; ++r) EmitVector3(out, m.row(r).transpose());
  out << YAML::EndSeq;
}

void EmitStringList(YAML::Emitter& out, const std::vector<std::string>& names) {
  out << YAML::Flow << YAML::BeginSeq;
  for (const std::string& n : names) out << n;
  out << YAML::EndSeq;
}

StatusOr<std::string> EmittedText(const std::string& path, const YAML::Emitter& out) {
  if (!out.good()) {
    return Status::Error(path + ": cannot format YAML (" + out.GetLastError() + ")");
  }
  return std::string(out.c_str()) + "\n";
}

}  // namespace yaml_io
}  // namespace shct
