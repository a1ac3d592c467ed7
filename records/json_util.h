#pragma once
// Shared helpers of the JSON readers and writers (calibration SPEC §5.4, verification
// §5.6); internal to io/. Syntax errors are reported as "file:line:col: malformed
// JSON: ..." (nlohmann reports a byte offset; it is turned into line:col here).
// Content errors name the file and the place in the document as a path with 0-based
// indices: "calib.json: accelerometers[3].axis: expected 3 numbers, got ...".
//
// A key given twice in one object: the last one is kept (nlohmann; not detected).
//
// Writers print 2-space indented JSON with arrays of plain values on one line (as in
// SPEC §5.4) and doubles in their shortest round-trip form (nlohmann's dump).

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "core/status.h"

namespace shct {
namespace json_io {

using Json = nlohmann::ordered_json;

// Deepest nesting of arrays/objects accepted (a guard for the stack, SPEC §5 documents
// nest a few levels).
constexpr int kMaxJsonDepth = 512;

// Parses `text` keeping object members in file order.
StatusOr<Json> ParseJson(std::string_view text, const std::string& file);
// The document as text (2-space indent, trailing newline); fails only on strings that
// are not valid UTF-8.
StatusOr<std::string> FormatJson(const Json& json, const std::string& file);

// "file: path: what".
Status PathError(const std::string& file,
                 const std::string& path,
                 const std::string& what);
// "a string 'abc'", "an array of 2", ... for "got ..." in messages.
std::string Describe(const Json& value);

// Finite number (integers accepted).
Status ToNumber(const std::string& file,
                const std::string& path,
                const Json& value,
                double* out);
// Array of exactly 3 finite numbers.
Status ToVector3(const std::string& file,
                 const std::string& path,
                 const Json& value,
                 Eigen::Vector3d* out);
// Non-empty string.
Status ToString(const std::string& file,
                const std::string& path,
                const Json& value,
                std::string* out);

// An object member by member; unknown members are ignored (extend, never break).
class JsonObject {
 public:
  // Fails unless `value` is an object. `file` and `value` must outlive this.
  static StatusOr<JsonObject> Of(const std::string& file,
                                 const Json& value,
                                 const std::string& path);
  // The member, or nullptr when absent.
  const Json* Find(const std::string& key) const;
  // The member, or "missing required key" naming this object.
  StatusOr<const Json*> Require(const std::string& key) const;
  std::string PathOf(const std::string& key) const;
  const std::string& path() const { return path_; }

  // Required members of a given type.
  Status Number(const std::string& key, double* out) const;
  // A number >= 0, else "expected <what> >= 0, got ..." (e.g. what = "an RMSE").
  Status NonNegativeNumber(const std::string& key,
                           const std::string& what,
                           double* out) const;
  Status Vector3(const std::string& key, Eigen::Vector3d* out) const;
  Status String(const std::string& key, std::string* out) const;

 private:
  JsonObject(const std::string* file, const Json* json, std::string path)
      : file_(file), json_(json), path_(std::move(path)) {}
  const std::string* file_;
  const Json* json_;
  std::string path_;
};

}  // namespace json_io
}  // namespace shct
