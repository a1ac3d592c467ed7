// Shared helpers of the JSON readers and writers (SPEC §5.4, §5.6).

#include "records/json_util.h"

#include <algorithm>
#include <cmath>

namespace shct {
namespace json_io {
namespace {

std::string OneLine(std::string text) {
  for (char& c : text) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) c = '?';
  }
  return text;
}

// 1-based line and column of the byte at 0-based `offset` of `text`.
void LineColumn(std::string_view text, size_t offset, int* line, int* col) {
  offset = std::min(offset, text.size());
  const std::string_view before = text.substr(0, offset);
  *line = 1 + static_cast<int>(std::count(before.begin(), before.end(), '\n'));
  const size_t nl = before.rfind('\n');
  *col = static_cast<int>(nl == std::string_view::npos ? offset + 1 : offset - nl);
}

// nlohmann's what() is "[json.exception.parse_error.101] parse error at line 3,
// column 8: syntax error ..."; keep what follows the location.
std::string Reason(const std::string& what) {
  const size_t column = what.find("column ");
  if (column != std::string::npos) {
    const size_t colon = what.find(": ", column);
    if (colon != std::string::npos) return what.substr(colon + 2);
  }
  const size_t bracket = what.find("] ");
  return bracket == std::string::npos ? what : what.substr(bracket + 2);
}

bool IsFlat(const Json& array) {
  return std::none_of(array.begin(), array.end(),
                      [](const Json& v) { return v.is_structured(); });
}

void Format(const Json& j, int indent, std::string* out) {
  const std::string pad(indent + 2, ' ');
  if (j.is_object()) {
    if (j.empty()) {
      *out += "{}";
      return;
    }
    *out += "{\n";
    bool first = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!first) *out += ",\n";
      first = false;
      *out += pad + Json(it.key()).dump() + ": ";
      Format(it.value(), indent + 2, out);
    }
    *out += "\n" + std::string(indent, ' ') + "}";
  } else if (j.is_array()) {
    if (j.empty() || IsFlat(j)) {
      *out += "[";
      for (size_t i = 0; i < j.size(); ++i) *out += (i ? ", " : "") + j[i].dump();
      *out += "]";
      return;
    }
    *out += "[\n";
    for (size_t i = 0; i < j.size(); ++i) {
      if (i) *out += ",\n";
      *out += pad;
      Format(j[i], indent + 2, out);
    }
    *out += "\n" + std::string(indent, ' ') + "]";
  } else {
    *out += j.dump();
  }
}

}  // namespace

StatusOr<Json> ParseJson(std::string_view text, const std::string& file) {
  // nlohmann parses iteratively but copies and prints recursively: refuse absurd
  // nesting before it can exhaust the stack (the contract's documents nest < 10 deep).
  int depth = 0;
  bool in_string = false, escaped = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) {
        int line = 0, col = 0;
        LineColumn(text, i, &line, &col);
        return InputError(file, line, col,
                          "malformed JSON: nested deeper than " +
                              std::to_string(kMaxJsonDepth) + " levels");
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  try {
    return Json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is the 1-based index of the last byte read, the one that broke the parse.
    int line = 0, col = 0;
    LineColumn(text, e.byte > 0 ? e.byte - 1 : 0, &line, &col);
    return InputError(file, line, col, "malformed JSON: " + OneLine(Reason(e.what())));
  } catch (const nlohmann::json::exception& e) {
    // E.g. "number overflow parsing '1e400'": point at the token if it can be found.
    const std::string reason = OneLine(Reason(e.what()));
    const size_t open = reason.find('\''), close = reason.rfind('\'');
    if (open != std::string::npos && close > open + 1) {
      const size_t at = text.find(reason.substr(open + 1, close - open - 1));
      if (at != std::string_view::npos) {
        int line = 0, col = 0;
        LineColumn(text, at, &line, &col);
        return InputError(file, line, col, "malformed JSON: " + reason);
      }
    }
    return InputError(file, "malformed JSON: " + reason);
  }
}

StatusOr<std::string> FormatJson(const Json& json, const std::string& file) {
  try {
    std::string out;
    Format(json, 0, &out);
    return out + "\n";
  } catch (const nlohmann::json::exception& e) {
    return Status::Error(file + ": cannot format JSON (" + Reason(e.what()) + ")");
  }
}

Status PathError(const std::string& file,
                 const std::string& path,
                 const std::string& what) {
  // One line, whatever the keys and names hold.
  return InputError(file, OneLine(path.empty() ? what : path + ": " + what));
}

std::string Describe(const Json& value) {
  switch (value.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array of " + std::to_string(value.size());
    case Json::value_t::string: {
      std::string s = value.get<std::string>();
      if (s.size() > 40) s = s.substr(0, 40) + "...";  // keep the message short
      return "the string " + Json(s).dump(-1, ' ', false, Json::error_handler_t::replace);
    }
    case Json::value_t::boolean:
      return value.get<bool>() ? "true" : "false";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return "the number " + value.dump();
    default:
      return "an unexpected value";
  }
}

Status ToNumber(const std::string& file,
                const std::string& path,
                const Json& value,
                double* out) {
  if (!value.is_number()) {
    return PathError(file, path, "expected a number, got " + Describe(value));
  }
  const double v = value.get<double>();
  if (!std::isfinite(v)) return PathError(file, path, "expected a finite number");
  *out = v;
  return Status::Ok();
}

Status ToVector3(const std::string& file,
                 const std::string& path,
                 const Json& value,
                 Eigen::Vector3d* out) {
  if (!value.is_array() || value.size() != 3) {
    return PathError(file, path, "expected 3 numbers [x, y, z], got " + Describe(value));
  }
  for (int k = 0; k < 3; ++k) {
    SHCT_RETURN_IF_ERROR(
        ToNumber(file, path + "[" + std::to_string(k) + "]", value[k], &(*out)[k]));
  }
  return Status::Ok();
}

Status ToString(const std::string& file,
                const std::string& path,
                const Json& value,
                std::string* out) {
  if (!value.is_string()) {
    return PathError(file, path, "expected a string, got " + Describe(value));
  }
  *out = value.get<std::string>();
  if (out->empty()) return PathError(file, path, "expected a non-empty string");
  return Status::Ok();
}

StatusOr<JsonObject> JsonObject::Of(const std::string& file,
                                    const Json& value,
                                    const std::string& path) {
  if (!value.is_object()) {
    return PathError(file, path, "expected an object {...}, got " + Describe(value));
  }
  return JsonObject(&file, &value, path);
}

const Json* JsonObject::Find(const std::string& key) const {
  auto it = json_->find(key);
  return it == json_->end() ? nullptr : &*it;
}

StatusOr<const Json*> JsonObject::Require(const std::string& key) const {
  const Json* v = Find(key);
  if (v == nullptr) {
    return PathError(*file_, path_, "missing required key \"" + key + "\"");
  }
  return v;
}

std::string JsonObject::PathOf(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

Status JsonObject::Number(const std::string& key, double* out) const {
  StatusOr<const Json*> v = Require(key);
  if (!v.ok()) return v.status();
  return ToNumber(*file_, PathOf(key), **v, out);
}

Status JsonObject::NonNegativeNumber(const std::string& key,
                                     const std::string& what,
                                     double* out) const {
  SHCT_RETURN_IF_ERROR(Number(key, out));
  if (*out < 0.0)
    return PathError(*file_, PathOf(key),
                     "expected " + what + " >= 0, got " + Json(*out).dump());
  return Status::Ok();
}

Status JsonObject::Vector3(const std::string& key, Eigen::Vector3d* out) const {
  StatusOr<const Json*> v = Require(key);
  if (!v.ok()) return v.status();
  return ToVector3(*file_, PathOf(key), **v, out);
}

Status JsonObject::String(const std::string& key, std::string* out) const {
  StatusOr<const Json*> v = Require(key);
  if (!v.ok()) return v.status();
  return ToString(*file_, PathOf(key), **v, out);
}

}  // namespace json_io
}  // namespace shct
