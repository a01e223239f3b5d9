#include "rhid/common/json_reader.hpp"

#include "rhid/common/limits.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

namespace rhid {

namespace {
// Line and column of a byte offset, for syntax errors.
std::pair<int, int> lineColumn(const std::string& text, std::size_t offset) {
  int line = 1, column = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}
}  // namespace

namespace {
std::string readText(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) throw Error(file.string() + ": expected a file, found a directory");
  std::ifstream in(file);
  if (!in || !isReadableFile(file)) throw Error(file.string() + ": cannot open file (" + whyNotReadable(file) + ")");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

nlohmann::json parseText(const std::string& text, const std::filesystem::path& file) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const auto [line, column] = lineColumn(text, e.byte == 0 ? 0 : e.byte - 1);
    std::string what = e.what();
    // nlohmann's message starts with "[json.exception.parse_error.101] parse error at line..".
    const auto pos = what.find("syntax error");
    if (pos != std::string::npos) what = what.substr(pos);
    throw Error(file.string() + ":" + std::to_string(line) + ":" + std::to_string(column) +
                ": malformed JSON: " + what);
  } catch (const nlohmann::json::exception& e) {
    // E.g. out_of_range.406 "number overflow parsing '1e999'": placed at the quoted token.
    std::string what = e.what();
    const auto bracket = what.find("] ");
    if (bracket != std::string::npos) what = what.substr(bracket + 2);
    std::string where = file.string();
    const auto q1 = what.find('\''), q2 = what.rfind('\'');
    if (q1 != std::string::npos && q2 > q1) {
      const auto pos = text.find(what.substr(q1 + 1, q2 - q1 - 1));
      if (pos != std::string::npos) {
        const auto [line, column] = lineColumn(text, pos);
        where += ":" + std::to_string(line) + ":" + std::to_string(column);
      }
    }
    throw Error(where + ": malformed JSON: " + what);
  }
}

// An input iterator over the text that counts the characters the parser has consumed, so that
// a SAX event can be placed in the text (the lexer reads at most one character past a token).
class CountingIterator {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;
  CountingIterator(const char* p, std::size_t* count) : p_(p), count_(count) {}
  reference operator*() const { return *p_; }
  CountingIterator& operator++() {
    ++p_;
    ++*count_;
    return *this;
  }
  CountingIterator operator++(int) {
    CountingIterator old = *this;
    ++*this;
    return old;
  }
  bool operator==(const CountingIterator& o) const { return p_ == o.p_; }
  bool operator!=(const CountingIterator& o) const { return p_ != o.p_; }

 private:
  const char* p_;
  std::size_t* count_;
};

// SAX pass over an already valid text: records the line of every value by JSON pointer and
// rejects keys repeated within one object.
class LocationRecorder : public nlohmann::json_sax<nlohmann::json> {
 public:
  LocationRecorder(const std::string& text, const std::size_t* consumed, const std::string& file, JsonLocations& out)
      : text_(text), consumed_(consumed), file_(file), out_(out) {
    for (std::size_t i = 0; i < text.size(); ++i)
      if (text[i] == '\n') newlines_.push_back(i);
  }

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override {
    value();
    stack_.push_back({false, 0, {}, {}});
    return true;
  }
  bool key(string_t& key) override {
    Level& level = stack_.back();
    if (!level.keys.insert(key).second) {
      throw Error(file_ + ":" + std::to_string(currentLine()) + ": " + pointerOf(stack_.size() - 1) + "/" + key +
                  ": the key \"" + key + "\" appears twice in this object (expected unique keys)");
    }
    level.key = key;
    out_.add(pointerOf(stack_.size() - 1) + "/" + key, currentLine());
    return true;
  }
  bool end_object() override {
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t) override {
    value();
    stack_.push_back({true, 0, {}, {}});
    return true;
  }
  bool end_array() override {
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override { return false; }

 private:
  struct Level {
    bool array;
    int next_index;
    std::string key;
    std::set<std::string> keys;
  };
  // The pointer of the value at the given depth (the first `depth` levels).
  std::string pointerOf(std::size_t depth) const {
    std::string p;
    for (std::size_t i = 0; i < depth; ++i) {
      const Level& l = stack_[i];
      p += "/" + (l.array ? std::to_string(l.next_index - 1) : l.key);
    }
    return p;
  }
  // A value starts: array elements get their own line (members have their key's).
  bool value() {
    if (stack_.empty()) {
      out_.add("", currentLine());
    } else if (stack_.back().array) {
      ++stack_.back().next_index;
      out_.add(pointerOf(stack_.size()), currentLine());
    }
    return true;
  }
  // Line of the last character of the token just read: step back over a look-ahead character.
  int currentLine() const {
    std::size_t i = *consumed_ == 0 ? 0 : *consumed_ - 1;
    while (i > 0 && i < text_.size() && (std::isspace(static_cast<unsigned char>(text_[i])) || text_[i] == ',' ||
                                          text_[i] == ']' || text_[i] == '}' || text_[i] == ':'))
      --i;
    return 1 + static_cast<int>(std::lower_bound(newlines_.begin(), newlines_.end(), i) - newlines_.begin());
  }

  const std::string& text_;
  const std::size_t* consumed_;
  const std::string& file_;
  JsonLocations& out_;
  std::vector<std::size_t> newlines_;
  std::vector<Level> stack_;
};
}  // namespace

namespace {

// No config of the project nests deeper than a few levels; a file nested thousands deep cost
// time and memory as the square of its depth in the locating pass (a pointer per value).
constexpr int kMaxJsonDepth = 64;

void checkNesting(const std::string& text, const std::string& file) {
  int depth = 0, line = 1;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (c == '\n') ++line;
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        throw Error(file + ":" + std::to_string(line) + ": expected JSON nested at most " + std::to_string(kMaxJsonDepth) +
                    " levels deep (arrays and objects), found deeper");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

}  // namespace

// Every file is read with the locating pass, so that a key repeated in one object is an error
// in every file (the parser alone keeps the last one silently).
nlohmann::json readJsonFile(const std::filesystem::path& file) { return readJsonDocument(file).value; }

JsonDocument readJsonDocument(const std::filesystem::path& file) {
  JsonDocument doc;
  doc.file = file.string();
  const std::string text = readText(file);
  checkNesting(text, doc.file);
  doc.value = parseText(text, file);
  auto locations = std::make_shared<JsonLocations>();
  std::size_t consumed = 0;
  LocationRecorder recorder(text, &consumed, doc.file, *locations);
  nlohmann::json::sax_parse(CountingIterator(text.data(), &consumed),
                            CountingIterator(text.data() + text.size(), &consumed), &recorder);
  doc.locations = std::move(locations);
  return doc;
}

int JsonLocations::line(const std::string& pointer) const {
  std::string p = pointer;
  while (true) {
    const auto it = lines_.find(p);
    if (it != lines_.end()) return it->second;
    if (p.empty()) return 0;
    p = p.substr(0, p.rfind('/'));
  }
}

std::string jsonWhere(const std::string& file, const JsonLocations* locations, const std::string& pointer) {
  const int line = locations ? locations->line(pointer) : 0;
  std::string out = file;
  if (line > 0) {
    out += ':';
    out += std::to_string(line);
  }
  out += ": ";
  out += pointer.empty() ? std::string("/") : pointer;
  return out;
}

std::string shortened(const std::string& text) {
  constexpr std::size_t kMax = 160;
  if (text.size() <= kMax) return text;
  return text.substr(0, kMax) + "... (" + std::to_string(text.size()) + " characters)";
}

std::string describeJson(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null: return "null";
    case nlohmann::json::value_t::boolean: return std::string("the boolean ") + (value.get<bool>() ? "true" : "false");
    case nlohmann::json::value_t::string:
      // As JSON: a NUL or a newline in the value would cut or break the one-line message.
      return "the string " +
             nlohmann::json(shortened(value.get<std::string>())).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    case nlohmann::json::value_t::array: return "an array of " + std::to_string(value.size());
    case nlohmann::json::value_t::object: return "an object";
    case nlohmann::json::value_t::number_integer:
    case nlohmann::json::value_t::number_unsigned:
    case nlohmann::json::value_t::number_float: return "the number " + value.dump();
    default: return "an unsupported value";
  }
}

JsonObject::JsonObject(const nlohmann::json& value, std::string file, std::string pointer,
                       const JsonLocations* locations)
    : value_(value), file_(std::move(file)), pointer_(std::move(pointer)), locations_(locations) {
  if (!value_.is_object())
    throw Error(jsonWhere(file_, locations_, pointer_) + ": expected an object, got " + describeJson(value_));
}

JsonObject::JsonObject(const JsonDocument& document)
    : JsonObject(document.value, document.file, "", document.locations.get()) {}

const nlohmann::json* JsonObject::peek(const std::string& key) const {
  return value_.contains(key) ? &value_.at(key) : nullptr;
}

bool JsonObject::has(const std::string& key) const { return value_.contains(key); }
bool JsonObject::isNull(const std::string& key) const { return value_.contains(key) && value_.at(key).is_null(); }

void JsonObject::fail(const std::string& key, const std::string& expected, const nlohmann::json* got) const {
  std::string message = jsonWhere(file_, locations_, pointer(key)) + ": expected " + expected;
  if (got != nullptr) message += ", got " + describeJson(*got);
  throw Error(message);
}

const nlohmann::json& JsonObject::at(const std::string& key) {
  if (!value_.contains(key)) fail(key, "this required field (it is missing)");
  used_.insert(key);
  return value_.at(key);
}

double JsonObject::number(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_number()) fail(key, "a number", &v);
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(key, "a finite number", &v);
  return d;
}

double JsonObject::positive(const std::string& key) {
  const double d = number(key);
  if (!(d > 0.0)) fail(key, "a number > 0", &value_.at(key));
  return d;
}

double JsonObject::nonNegative(const std::string& key) {
  const double d = number(key);
  if (!(d >= 0.0)) fail(key, "a number >= 0", &value_.at(key));
  return d;
}

double JsonObject::seconds(const std::string& key) {
  const double d = number(key);
  if (!(d >= kMinSeconds) || d > kMaxSeconds)
    fail(key, "a time in seconds, at least 0.001 (one control step) and at most 1e6", &value_.at(key));
  return d;
}

double JsonObject::nonNegativeSeconds(const std::string& key) {
  const double d = number(key);
  if (!(d >= 0.0) || d > kMaxSeconds) fail(key, "a time in seconds, >= 0 and at most 1e6", &value_.at(key));
  return d;
}

int JsonObject::integer(const std::string& key) {
  return integer(key, std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
}

int JsonObject::integer(const std::string& key, int min, int max) {
  const auto& v = at(key);
  const bool any_int = min == std::numeric_limits<int>::min() && max == std::numeric_limits<int>::max();
  const std::string expected =
      any_int ? "an integer that fits in 32 bits" : "an integer from " + std::to_string(min) + " to " + std::to_string(max);
  if (!v.is_number_integer()) fail(key, any_int ? "an integer" : expected, &v);
  // Compared before narrowing: get<int>() of 4294967301 would be 5.
  bool in_range = false;
  if (v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    in_range = max >= 0 && u <= static_cast<std::uint64_t>(max) && (min <= 0 || u >= static_cast<std::uint64_t>(min));
  } else {
    const std::int64_t i = v.get<std::int64_t>();
    in_range = i >= min && i <= max;
  }
  if (!in_range) fail(key, expected, &v);
  return static_cast<int>(v.get<std::int64_t>());
}

bool JsonObject::boolean(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_boolean()) fail(key, "true or false", &v);
  return v.get<bool>();
}

void JsonObject::requireUniqueName(const std::string& key, const std::string& name, std::set<std::string>& used,
                                   const std::string& among) const {
  if (name.empty()) fail(key, "a non-empty name", peek(key));
  if (!used.insert(name).second) fail(key, "a name used once among " + among + " (\"" + shortened(name) + "\" repeats)");
}

std::string JsonObject::string(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_string()) fail(key, "a string", &v);
  std::string s = v.get<std::string>();
  // A NUL or another control character would be cut or garbled on the way (DDS strings end at
  // the first NUL: two names "a\u0000x" and "a\u0000y" would both arrive as "a").
  for (const char c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) fail(key, "a string without control characters", &v);
  return s;
}

std::string JsonObject::choice(const std::string& key, const std::vector<std::string>& allowed) {
  const std::string s = string(key);
  for (const auto& a : allowed)
    if (a == s) return s;
  std::string list;
  for (std::size_t i = 0; i < allowed.size(); ++i) list += (i ? ", " : "") + std::string("\"") + allowed[i] + "\"";
  fail(key, "one of " + list, &value_.at(key));
}

std::vector<double> JsonObject::numbers(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_array()) fail(key, "an array of numbers", &v);
  std::vector<double> out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
      fail(key + "/" + std::to_string(i), "a finite number", &v[i]);
    out.push_back(v[i].get<double>());
  }
  return out;
}

JsonObject JsonObject::object(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_object()) fail(key, "an object", &v);
  return JsonObject(v, file_, pointer(key), locations_);
}

std::vector<JsonObject> JsonObject::objects(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_array()) fail(key, "an array of objects", &v);
  std::vector<JsonObject> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_object()) fail(key + "/" + std::to_string(i), "an object", &v[i]);
    out.emplace_back(v[i], file_, pointer(key) + "/" + std::to_string(i), locations_);
  }
  return out;
}

const nlohmann::json& JsonObject::raw(const std::string& key) { return at(key); }

std::vector<std::string> JsonObject::keys() const {
  std::vector<std::string> out;
  for (auto it = value_.begin(); it != value_.end(); ++it) out.push_back(it.key());
  return out;
}

void JsonObject::finish() const {
  for (auto it = value_.begin(); it != value_.end(); ++it) {
    if (!used_.count(it.key())) {
      throw Error(jsonWhere(file_, locations_, pointer(it.key())) + ": unknown field \"" + it.key() + "\"");
    }
  }
}

void JsonObject::allowOnly(const std::vector<std::string>& allowed) const {
  for (auto it = value_.begin(); it != value_.end(); ++it) {
    if (std::find(allowed.begin(), allowed.end(), it.key()) != allowed.end()) continue;
    std::string list;
    for (std::size_t i = 0; i < allowed.size(); ++i) list += (i ? ", " : "") + allowed[i];
    throw Error(jsonWhere(file_, locations_, pointer(it.key())) + ": unknown field \"" + it.key() +
                "\" (expected one of: " + list + ")");
  }
}

Eigen::Vector3d JsonObject::position(const std::string& key) {
  const Eigen::Vector3d p = vector<3>(key);
  if (p.cwiseAbs().maxCoeff() > kMaxDistance)
    fail(key, "a position [x, y, z] in m, each within " + std::to_string(static_cast<int>(kMaxDistance)) +
                  " m of the origin", peek(key));
  return p;
}

Eigen::Vector3d JsonObject::angles(const std::string& key) {
  const Eigen::Vector3d a = vector<3>(key);
  if (a.cwiseAbs().maxCoeff() > kMaxAngle) fail(key, "angles [roll, pitch, yaw] in rad, each within [-2 pi, 2 pi]", peek(key));
  return a;
}

double JsonObject::length(const std::string& key) {
  return within(key, 0.0, kMaxDistance, "a length in m, >= 0 and at most 1000");
}

double JsonObject::positiveLength(const std::string& key) {
  return within(key, kMinLength, kMaxDistance, "a length in m, at least 1e-6 and at most 1000");
}

double JsonObject::positiveAtMost(const std::string& key, double hi, const std::string& expected) {
  const double d = number(key);
  if (!(d > 0.0 && d <= hi)) fail(key, expected, peek(key));
  return d;
}

Eigen::Vector3d JsonObject::offset(const std::string& key) {
  const Eigen::Vector3d o = vector<3>(key);
  if (o.cwiseAbs().maxCoeff() > kMaxDistance) fail(key, "an offset [x, y, z] in m, each within [-1000, 1000]", peek(key));
  return o;
}

Eigen::Vector3d JsonObject::halfExtents(const std::string& key) {
  const Eigen::Vector3d h = vector<3>(key);
  if (!(h.minCoeff() >= kMinLength && h.maxCoeff() <= kMaxDistance))
    fail(key, "three half extents in m, each at least 1e-6 and at most 1000", peek(key));
  return h;
}

double JsonObject::angle(const std::string& key) {
  return within(key, -kMaxAngle, kMaxAngle, "an angle in rad within [-2 pi, 2 pi]");
}

double JsonObject::within(const std::string& key, double lo, double hi, const std::string& expected) {
  const double d = number(key);
  if (!(d >= lo && d <= hi)) fail(key, expected, peek(key));
  return d;
}

double JsonObject::gain(const std::string& key) {
  const double g = number(key);
  if (!(g > 0.0 && g <= kMaxGain)) fail(key, "a gain > 0 and at most 1e6", peek(key));
  return g;
}

double JsonObject::gainOrZero(const std::string& key) {
  const double g = number(key);
  if (!(g >= 0.0 && g <= kMaxGain)) fail(key, "a gain >= 0 and at most 1e6", peek(key));
  return g;
}

bool isReadableFile(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec) || ec) return false;
  return static_cast<bool>(std::ifstream(file));
}

std::string whyNotReadable(const std::filesystem::path& file) {
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(file, ec);
  if (!std::filesystem::exists(st)) return "it does not exist";
  if (std::filesystem::is_directory(st)) return "it is a directory";
  if (!std::filesystem::is_regular_file(st)) return "it is not a regular file";
  return "it cannot be read";
}

std::filesystem::path JsonObject::existingFile(const std::string& key, const std::filesystem::path& dir,
                                               const std::string& what) {
  const std::string name = string(key);
  const std::filesystem::path p = std::filesystem::path(name).is_absolute() ? std::filesystem::path(name) : dir / name;
  if (name.empty()) fail(key, what + " (got an empty path)");
  if (!isReadableFile(p)) fail(key, what + " (" + shortened(p.string()) + ": " + whyNotReadable(p) + ")");
  return p;
}

}  // namespace rhid
