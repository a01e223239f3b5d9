#pragma once
// Strict reading of JSON configuration files. Every accessor names the file and the JSON
// pointer of the field in its error; unknown fields are rejected by finish(); numbers must be
// finite. Nothing is silently defaulted: optional fields are optional by the caller's choice.

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "rhid/common/error.hpp"

namespace rhid {

// Parses a file; a missing file, a directory, malformed JSON or a key repeated in one object
// gives an rhid::Error naming the file and the line (and, for syntax errors, the column).
nlohmann::json readJsonFile(const std::filesystem::path& file);

// A regular file that can be opened for reading. Never throws (a name too long for the file
// system, say, is simply not a readable file).
bool isReadableFile(const std::filesystem::path& file);
// Why a path is not a readable regular file: "it does not exist", "it is a directory", "it is
// not a regular file" (a device, a pipe) or "it cannot be read".
std::string whyNotReadable(const std::filesystem::path& file);

// Source lines of the values of a parsed file, by JSON pointer (as JsonObject spells them:
// "/robots/robot1/states/0/t_d"). A member's line is the line of its key; an array element's
// is the line where the element starts.
class JsonLocations {
 public:
  void add(const std::string& pointer, int line) { lines_.emplace(pointer, line); }
  // The line of the pointer, or of its nearest enclosing value that has one; 0 if none.
  int line(const std::string& pointer) const;

 private:
  std::map<std::string, int> lines_;
};

// A file parsed with the lines of its values; a key repeated in one object is an error (JSON
// parsers silently keep one of them).
struct JsonDocument {
  std::string file;
  nlohmann::json value;
  std::shared_ptr<const JsonLocations> locations;
};
JsonDocument readJsonDocument(const std::filesystem::path& file);

// A text for a one-line message: one over 160 characters is cut, with its length said.
std::string shortened(const std::string& text);

// "file:line: /pointer" when the line is known, else "file: /pointer" (the form of every
// error message of the readers).
std::string jsonWhere(const std::string& file, const JsonLocations* locations, const std::string& pointer);

// A JSON object being read: tracks which keys were consumed so that finish() can reject the
// rest as unknown. With locations, every message also names the line of the offending value.
class JsonObject {
 public:
  JsonObject(const nlohmann::json& value, std::string file, std::string pointer,
             const JsonLocations* locations = nullptr);
  // The root object of a document (which must outlive the JsonObject).
  explicit JsonObject(const JsonDocument& document);

  bool has(const std::string& key) const;
  // True when the key is present and null.
  bool isNull(const std::string& key) const;

  double number(const std::string& key);
  double positive(const std::string& key);     // > 0
  double nonNegative(const std::string& key);  // >= 0
  double seconds(const std::string& key);             // a time: kMinSeconds .. kMaxSeconds
  double nonNegativeSeconds(const std::string& key);  // a time: >= 0 and at most kMaxSeconds
  int integer(const std::string& key);                      // any value an int holds
  int integer(const std::string& key, int min, int max);    // min <= value <= max
  bool boolean(const std::string& key);
  std::string string(const std::string& key);  // no control characters (NUL, newline, ...)
  // One of the listed words.
  std::string choice(const std::string& key, const std::vector<std::string>& allowed);
  std::vector<double> numbers(const std::string& key);  // an array of finite numbers
  template <int N>
  Eigen::Matrix<double, N, 1> vector(const std::string& key) {
    const std::vector<double> v = numbers(key);
    if (static_cast<int>(v.size()) != N) fail(key, "an array of " + std::to_string(N) + " numbers", &at(key));
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i) out[i] = v[i];
    return out;
  }
  // A position [m]: 3 numbers, each within kMaxDistance of the origin.
  Eigen::Vector3d position(const std::string& key);
  // Roll, pitch, yaw [rad]: 3 numbers, each of magnitude at most kMaxAngle.
  Eigen::Vector3d angles(const std::string& key);
  // A length [m]: >= 0 (or, positiveLength, at least kMinLength) and at most kMaxDistance.
  double length(const std::string& key);
  double positiveLength(const std::string& key);
  // An offset [m] (3 numbers, each of magnitude at most kMaxDistance) and half extents [m] (3
  // numbers, each at least kMinLength and at most kMaxDistance).
  Eigen::Vector3d offset(const std::string& key);
  Eigen::Vector3d halfExtents(const std::string& key);
  // An angle [rad] of magnitude at most kMaxAngle.
  double angle(const std::string& key);
  // A number in [lo, hi]; `expected` says what it is ("a threshold > 0 and at most 1", ...).
  double within(const std::string& key, double lo, double hi, const std::string& expected);
  // A number in (0, hi].
  double positiveAtMost(const std::string& key, double hi, const std::string& expected);
  // A control gain: > 0 (or, gainOrZero, >= 0) and at most kMaxGain.
  double gain(const std::string& key);
  double gainOrZero(const std::string& key);
  JsonObject object(const std::string& key);
  std::vector<JsonObject> objects(const std::string& key);  // an array of objects
  // A path to a readable file, relative to dir unless absolute; fails as "<what> (<path> cannot
  // be opened)" otherwise.
  std::filesystem::path existingFile(const std::string& key, const std::filesystem::path& dir,
                                     const std::string& what = "an existing file");
  const nlohmann::json& raw(const std::string& key);        // consumed, not checked
  // Fails on `key` unless `name` (read from it) is non-empty and not yet in `used`, then adds
  // it; `among` says where names must differ ("the scenario's obstacles").
  void requireUniqueName(const std::string& key, const std::string& name, std::set<std::string>& used,
                         const std::string& among) const;

  // Keys of this object (for maps keyed by name).
  std::vector<std::string> keys() const;
  void finish() const;  // rejects keys never consumed
  // Rejects every key not in the list now, naming the keys that are allowed.
  void allowOnly(const std::vector<std::string>& allowed) const;

  [[noreturn]] void fail(const std::string& key, const std::string& expected,
                         const nlohmann::json* got = nullptr) const;
  const std::string& file() const { return file_; }
  std::string pointer(const std::string& key) const { return pointer_ + "/" + key; }
  const std::string& pointer() const { return pointer_; }
  const JsonLocations* locations() const { return locations_; }
  // The value of a key without consuming it (nullptr when absent).
  const nlohmann::json* peek(const std::string& key) const;

 private:
  const nlohmann::json& at(const std::string& key);
  const nlohmann::json& value_;
  std::string file_;
  std::string pointer_;
  const JsonLocations* locations_ = nullptr;
  std::set<std::string> used_;
};

// Short description of a JSON value for error messages: "a string", "the number -1", ...
std::string describeJson(const nlohmann::json& value);

}  // namespace rhid
