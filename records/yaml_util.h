#pragma once
// Shared helpers of the YAML readers and writers (helmet SPEC §5.2, rig §5.3, session
// manifest §5.7); internal to io/. A reader walks the document field by field and
// turns every problem into one line "file:line:col: <path>: what was expected"
// (SPEC §5), where <path> is the place in the document, e.g. `joints[1].axis`
// (0-based list indices). Unknown keys are ignored (extend, never break); a key given
// twice in one mapping is an error (yaml-cpp alone would silently keep the first).
//
// Writers emit numbers in the shortest text that reads back to the same double, and
// validate what they emit by parsing it again before anything is written.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/status.h"

namespace shct {
namespace yaml_io {

// A value in the document and where to point the user when it is wrong.
struct Field {
  YAML::Node node;   // may be a Null node (key present, value missing)
  YAML::Mark mark;   // the value, or its key when the value is missing
  std::string path;  // "joints[1].axis"; empty for the document itself
};

// "file:line:col: path: what" with yaml-cpp's 0-based mark made 1-based.
Status FieldError(const std::string& file, const Field& field, const std::string& what);
// `text` with control characters (newlines...) replaced by '?': messages are one line.
std::string OneLine(std::string text);
// A short description of what a node holds, for "got ..." in messages.
std::string Describe(const YAML::Node& node);

// parse(), a reader's walk of the document `file`, with whatever it throws turned into
// the reader's error: a yaml-cpp exception "file:line:col: malformed YAML: ...", any
// other "file: cannot read <what>: ..." (what: "helmet description", ...).
template <class T, class Parse>
StatusOr<T> Guarded(const std::string& file, const std::string& what, Parse parse) {
  try {
    return parse();
  } catch (const YAML::Exception& e) {
    return InputError(file, e.mark.line + 1, e.mark.column + 1,
                      OneLine("malformed YAML: " + e.msg));
  } catch (const std::exception& e) {
    return InputError(file, "cannot read " + what + ": " + e.what());
  }
}

// Parses `text` (yaml-cpp exceptions become "file:line:col: malformed YAML: ...").
// An empty document is returned as a Null node.
StatusOr<Field> LoadDocument(std::string_view text, const std::string& file);

// The keys of a mapping, checked: scalar keys, none twice.
class MapFields {
 public:
  static StatusOr<MapFields> Of(const std::string& file, const Field& field);
  // The value under `key`, or nullopt when absent.
  std::optional<Field> Get(const std::string& key) const;
  // The value under `key`, or "missing required key 'key'" pointing at the mapping.
  StatusOr<Field> Require(const std::string& key) const;
  const Field& self() const { return self_; }
  // Every (key, value), in document order.
  const std::vector<std::pair<std::string, Field>>& fields() const { return fields_; }

 private:
  std::string file_;
  Field self_;
  std::vector<std::pair<std::string, Field>> fields_;
};

// Scalar → text as written (plain or quoted); rejects empty text unless allow_empty.
Status ToString(const std::string& file,
                const Field& field,
                std::string* out,
                bool allow_empty = false);
// Plain scalar → finite double (decimal notation; quoted text is a string in YAML, and
// .inf/.nan are refused because no quantity of the contract may be infinite).
Status ToNumber(const std::string& file, const Field& field, double* out);
// Sequence → its elements, paths "path[i]".
Status ToSequence(const std::string& file, const Field& field, std::vector<Field>* out);
// Sequence of exactly 3 numbers.
Status ToVector3(const std::string& file, const Field& field, Eigen::Vector3d* out);
// Sequence of 3 sequences of 3 numbers, row by row.
Status ToMatrix3(const std::string& file, const Field& field, Eigen::Matrix3d* out);
// Sequence of non-empty scalars; `elements` (optional) receives each element's Field.
Status ToStringList(const std::string& file,
                    const Field& field,
                    std::vector<std::string>* out,
                    std::vector<Field>* elements = nullptr);
// Mapping of names to non-empty scalars ({acc_1: "Voltage.1", ...}), in document
// order; `keys` (optional) receives each key's Field (its value's location).
Status ToStringMap(const std::string& file,
                   const Field& field,
                   std::vector<std::pair<std::string, std::string>>* out,
                   std::vector<Field>* values = nullptr);
// Flow mapping of names to names.
void EmitStringMap(YAML::Emitter& out,
                   const std::vector<std::pair<std::string, std::string>>& pairs);

// Flow sequences of numbers (core/format.h FormatNumber: the shortest text that reads
// back exactly): [1, 0, 0] and [[1, 0, 0], [0, 1, 0], [0, 0, 1]].
void EmitVector3(YAML::Emitter& out, const Eigen::Vector3d& v);
void EmitMatrix3(YAML::Emitter& out, const Eigen::Matrix3d& m);
// Flow sequence of names.
void EmitStringList(YAML::Emitter& out, const std::vector<std::string>& names);
// The emitter's text (plus a final newline), or its error if it failed.
StatusOr<std::string> EmittedText(const std::string& path, const YAML::Emitter& out);

}  // namespace yaml_io
}  // namespace shct
