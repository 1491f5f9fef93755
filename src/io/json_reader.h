// Strict reading of hydtune's JSON files: every error names the file, the JSON path and what was
// expected; unknown keys are errors with a "did you mean" suggestion; values may carry units.
#pragma once

#include <cstddef>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/units.h"

namespace hydtune {

using Json = nlohmann::json;

inline constexpr std::size_t kDefaultMaxConfigBytes = 16u << 20;  // 16 MiB
inline constexpr int kMaxJsonDepth = 64;

// Reads and parses a JSON file. InputError (naming the file, and line:column for a syntax error)
// on: a missing/unreadable file, a file over max_bytes, nesting deeper than kMaxJsonDepth, binary
// garbage, invalid JSON, a number that overflows.
Json LoadJsonFile(const std::string& path, std::size_t max_bytes = kDefaultMaxConfigBytes);
// The same for text already in memory; `name` is used in messages.
Json ParseJsonText(const std::string& text, const std::string& name);

// A view on one JSON object at `path` ("" for the root; "valve", "runs[2].controller") in `file`.
// Each accessor marks its key as known. Finish() throws InputError for any key that was present
// but never asked for, suggesting the nearest known key.
class ObjectReader {
 public:
  ObjectReader(const Json& obj, std::string file, std::string path);

  bool Has(const std::string& key);  // marks key known
  // Numbers: a JSON number (SI), or a string "<number> <unit>" of the given dimension.
  double Number(const std::string& key, Dimension dim);
  double Number(const std::string& key, Dimension dim, double default_value);
  std::optional<double> OptionalNumber(const std::string& key, Dimension dim);
  // Checks after reading (throw InputError naming file and key).
  double Positive(const std::string& key, Dimension dim);
  double Positive(const std::string& key, Dimension dim, double default_value);
  double NonNegative(const std::string& key, Dimension dim, double default_value);
  long long Integer(const std::string& key, long long default_value, long long min,
                    long long max);
  bool Bool(const std::string& key, bool default_value);
  std::string String(const std::string& key);
  std::string String(const std::string& key, const std::string& default_value);
  // A string that must be one of `choices`.
  std::string Choice(const std::string& key, const std::vector<std::string>& choices,
                     const std::string& default_value);
  std::vector<double> NumberArray(const std::string& key, Dimension dim);

  ObjectReader Object(const std::string& key);  // required child object
  std::optional<ObjectReader> OptionalObject(const std::string& key);
  // Raw access for polymorphic values (string-or-object, arrays of objects).
  const Json& Raw(const std::string& key);  // required
  const Json* OptionalRaw(const std::string& key);
  // A child reader for an element of an array value: path "key[i]".
  ObjectReader Element(const std::string& key, std::size_t i);

  void Finish() const;  // unknown keys -> InputError with suggestion
  // "schema" must be `schema` ("hydtune.plant/1", ...); InputError naming the key otherwise.
  void RequireSchema(const std::string& schema);

  // "file: key 'path.key': message" as an InputError.
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;
  std::string KeyPath(const std::string& key) const;
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  const Json& json() const { return *obj_; }

 private:
  const Json* obj_;
  std::string file_;
  std::string path_;
  std::set<std::string> known_;
};

// Levenshtein-nearest candidate within a small distance, or "" if none is close.
std::string NearestName(const std::string& name, const std::vector<std::string>& candidates);

// Every file hydtune writes: written to a temporary name in the same folder and put in place by
// ReplaceFile (replace_file.h), so an interrupted run leaves no half-written file. Throws
// InputError if the folder is not writable.
void WriteFileAtomic(const std::string& path, const std::string& content);
// Stable, pretty JSON text (2-space indent, round-trip doubles) with a trailing newline.
std::string DumpJson(const Json& j);

}  // namespace hydtune
