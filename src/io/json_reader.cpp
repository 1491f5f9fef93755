#include "io/json_reader.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>

#include "core/errors.h"
#include "io/replace_file.h"

namespace hydtune {
namespace {

struct LineCol {
  std::size_t line;
  std::size_t col;
};

// 1-based line and column (in bytes) of byte offset `offset`.
LineCol LocateOffset(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  LineCol lc{1, 1};
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++lc.line;
      line_start = i + 1;
    }
  }
  lc.col = offset - line_start + 1;
  return lc;
}

std::string Where(const std::string& name, const std::string& text, std::size_t offset) {
  const LineCol lc = LocateOffset(text, offset);
  return name + ":" + std::to_string(lc.line) + ":" + std::to_string(lc.col);
}

// Offset of the first byte that is not part of well-formed UTF-8 (no overlongs, surrogates or
// code points above U+10FFFF), or npos.
std::size_t FindInvalidUtf8(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = p[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len;
    unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return i;
    }
    if (i + len > n) return i;
    if (p[i + 1] < lo || p[i + 1] > hi) return i;
    for (std::size_t k = 2; k < len; ++k)
      if ((p[i + k] & 0xC0) != 0x80) return i;
    i += len;
  }
  return std::string::npos;
}

// Bracket depth outside strings, checked before nlohmann sees the text.
void CheckDepth(const std::string& text, const std::string& name) {
  int depth = 0;
  bool in_string = false;
  bool escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) {
        throw InputError(Where(name, text, i) + ": JSON nested deeper than " +
                         std::to_string(kMaxJsonDepth) + " levels");
      }
    } else if (c == ']' || c == '}') {
      if (depth > 0) --depth;  // a stray closer is nlohmann's to report
    }
  }
}

// "[json.exception.parse_error.101] parse error at line 1, column 5: syntax error ..." ->
// "syntax error ..." (we print our own position).
std::string ParseReason(const std::string& what) {
  std::string s = what;
  if (const auto close = s.find("] ");
      s.rfind("[json.exception.", 0) == 0 && close != std::string::npos) {
    s = s.substr(close + 2);
  }
  if (s.rfind("parse error", 0) == 0) {
    if (const auto colon = s.find(": "); colon != std::string::npos) s = s.substr(colon + 2);
  }
  return s;
}

// SAX handler building the DOM like nlohmann's own, but keeping the error position for every
// error (nlohmann's DOM parser drops it for number overflow) and refusing duplicate keys, which
// nlohmann would silently resolve to the last value.
class StrictDomBuilder {
 public:
  explicit StrictDomBuilder(Json& root) : root_(root) {}

  bool null() { return Put(nullptr) != nullptr; }
  bool boolean(bool b) { return Put(b) != nullptr; }
  bool number_integer(Json::number_integer_t v) { return Put(v) != nullptr; }
  bool number_unsigned(Json::number_unsigned_t v) { return Put(v) != nullptr; }
  bool number_float(Json::number_float_t v, const Json::string_t&) { return Put(v) != nullptr; }
  bool string(Json::string_t& s) { return Put(std::move(s)) != nullptr; }
  bool binary(Json::binary_t& b) { return Put(Json::binary(std::move(b))) != nullptr; }
  bool start_object(std::size_t) { return Open(Json::object()); }
  bool start_array(std::size_t) { return Open(Json::array()); }
  bool end_object() {
    stack_.pop_back();
    return true;
  }
  bool end_array() {
    stack_.pop_back();
    return true;
  }
  bool key(Json::string_t& k) {
    Frame& top = stack_.back();
    if (top.value->contains(k)) {
      duplicate_ = top.path.empty() ? k : top.path + "." + k;
      return false;
    }
    top.key = std::move(k);
    return true;
  }
  bool parse_error(std::size_t position, const std::string&, const Json::exception& ex) {
    error_position_ = position;
    error_ = ex.what();
    return false;
  }

  std::size_t error_position() const { return error_position_; }
  const std::string& error() const { return error_; }
  const std::string& duplicate() const { return duplicate_; }

 private:
  struct Frame {
    Json* value;
    std::string path;
    std::string key;  // pending key of an object
  };

  std::string ChildPath() const {
    if (stack_.empty()) return "";
    const Frame& top = stack_.back();
    if (top.value->is_array()) return top.path + "[" + std::to_string(top.value->size()) + "]";
    return top.path.empty() ? top.key : top.path + "." + top.key;
  }

  // Pointers stay valid: a container only grows while it is the innermost open one.
  Json* Put(Json&& v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Frame& top = stack_.back();
    if (top.value->is_array()) {
      top.value->push_back(std::move(v));
      return &top.value->back();
    }
    Json& slot = (*top.value)[top.key];
    slot = std::move(v);
    return &slot;
  }

  bool Open(Json&& container) {
    std::string path = ChildPath();
    Json* j = Put(std::move(container));
    stack_.push_back({j, std::move(path), {}});
    return true;
  }

  Json& root_;
  std::vector<Frame> stack_;
  std::size_t error_position_ = 0;
  std::string error_;
  std::string duplicate_;
};

std::string Quoted(const std::string& s) {
  constexpr std::size_t kMax = 60;
  if (s.size() <= kMax) return "\"" + s + "\"";
  return "\"" + s.substr(0, kMax) + "...\"";
}

// What a value is, for "got ..." in messages.
std::string Describe(const Json& v) {
  switch (v.type()) {
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return "the string " + Quoted(v.get<std::string>());
    case Json::value_t::null:
      return "null";
    default:
      return v.dump();
  }
}

// The value as the user wrote it: "-3 mm" for a string, "-0.003" for a number.
std::string ValueText(const Json& v) {
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

std::string WithArticle(const std::string& noun) {
  const char c = noun.empty() ? 'x' : noun[0];
  const bool vowel = c == 'a' || c == 'e' || c == 'i' || c == 'o' || c == 'u';
  return (vowel ? "an " : "a ") + noun;
}

std::string NumberHint(Dimension dim) {
  if (dim == Dimension::kDimensionless) return "a number";
  return WithArticle(DimensionName(dim)) +
         " (a number in SI units, or a string \"<number> <unit>\")";
}

std::size_t Levenshtein(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

Json LoadJsonFile(const std::string& path, std::size_t max_bytes) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw InputError(path + ": cannot open (" + std::strerror(errno) + ")");
  struct FileCloser {
    std::FILE* f;
    ~FileCloser() { std::fclose(f); }
  } closer{f};

  struct stat st {};
  if (::fstat(::fileno(f), &st) == 0) {
    if (S_ISDIR(st.st_mode))
      throw InputError(path + ": cannot open (" + std::strerror(EISDIR) + ")");
    if (S_ISREG(st.st_mode) && static_cast<unsigned long long>(st.st_size) > max_bytes) {
      throw InputError(path + ": file is " + std::to_string(st.st_size) +
                       " bytes, over the limit of " + std::to_string(max_bytes) + " bytes");
    }
  }
  // Also bounded for pipes and other files whose size stat cannot tell.
  std::string text;
  char buf[1 << 16];
  while (true) {
    const std::size_t n = std::fread(buf, 1, sizeof buf, f);
    text.append(buf, n);
    if (text.size() > max_bytes) {
      throw InputError(path + ": file is over the limit of " + std::to_string(max_bytes) +
                       " bytes");
    }
    if (n < sizeof buf) {
      if (std::ferror(f)) throw InputError(path + ": read error (" + std::strerror(errno) + ")");
      break;
    }
  }
  return ParseJsonText(text, path);
}

Json ParseJsonText(const std::string& text, const std::string& name) {
  if (const auto nul = text.find('\0'); nul != std::string::npos) {
    throw InputError(Where(name, text, nul) + ": NUL byte: binary data, not a JSON text file");
  }
  if (const auto bad = FindInvalidUtf8(text); bad != std::string::npos) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned char>(text[bad]));
    throw InputError(Where(name, text, bad) + ": invalid UTF-8 (byte " + hex +
                     "): binary data, not a JSON text file");
  }
  CheckDepth(text, name);

  Json root;
  StrictDomBuilder builder(root);
  bool ok = false;
  try {
    ok = Json::sax_parse(text, &builder);
  } catch (const Json::exception& e) {
    throw InputError(name + ": invalid JSON: " + ParseReason(e.what()));
  }
  if (!ok) {
    if (!builder.duplicate().empty())
      throw InputError(name + ": duplicate key '" + builder.duplicate() + "'");
    // nlohmann's position counts the offending character itself.
    const std::size_t pos = builder.error_position();
    throw InputError(Where(name, text, pos > 0 ? pos - 1 : 0) +
                     ": invalid JSON: " + ParseReason(builder.error()));
  }
  return root;
}

ObjectReader::ObjectReader(const Json& obj, std::string file, std::string path)
    : obj_(&obj), file_(std::move(file)), path_(std::move(path)) {
  if (!obj.is_object()) {
    const std::string prefix = file_.empty() ? "" : file_ + ": ";
    if (path_.empty())
      throw InputError(prefix + "expected a JSON object at the top level, got " + Describe(obj));
    throw InputError(prefix + "key '" + path_ + "': expected an object, got " + Describe(obj));
  }
}

std::string ObjectReader::KeyPath(const std::string& key) const {
  if (path_.empty()) return key;
  if (key.empty()) return path_;
  return path_ + "." + key;
}

void ObjectReader::Fail(const std::string& key, const std::string& message) const {
  std::string out = file_.empty() ? "" : file_ + ": ";
  const std::string key_path = KeyPath(key);
  if (!key_path.empty()) out += "key '" + key_path + "': ";
  throw InputError(out + message);
}

void ObjectReader::RequireSchema(const std::string& schema) {
  const std::string got = String("schema");
  if (got != schema) Fail("schema", "expected \"" + schema + "\", got \"" + got + "\"");
}

bool ObjectReader::Has(const std::string& key) {
  known_.insert(key);
  return obj_->contains(key);
}

const Json* ObjectReader::OptionalRaw(const std::string& key) {
  if (!Has(key)) return nullptr;
  return &obj_->at(key);
}

const Json& ObjectReader::Raw(const std::string& key) {
  if (const Json* v = OptionalRaw(key)) return *v;
  // A present but misspelled key is the usual cause of a missing one.
  std::vector<std::string> unasked;
  for (const auto& [k, v] : obj_->items())
    if (!known_.contains(k)) unasked.push_back(k);
  const std::string near = NearestName(key, unasked);
  Fail(key, "required key is missing" +
                (near.empty() ? std::string() : " (is '" + near + "' a misspelling of it?)"));
}

namespace {

double ToNumber(const ObjectReader& r, const std::string& key, const Json& v, Dimension dim) {
  if (v.is_number()) {
    const double d = v.get<double>();
    if (!std::isfinite(d)) r.Fail(key, "'" + v.dump() + "' is not a finite number");
    return d;
  }
  if (v.is_string()) {
    try {
      return ParseQuantity(v.get<std::string>(), dim);
    } catch (const std::invalid_argument& e) {
      r.Fail(key, e.what());
    }
  }
  r.Fail(key, "expected " + NumberHint(dim) + ", got " + Describe(v));
}

}  // namespace

double ObjectReader::Number(const std::string& key, Dimension dim) {
  return ToNumber(*this, key, Raw(key), dim);
}

double ObjectReader::Number(const std::string& key, Dimension dim, double default_value) {
  const Json* v = OptionalRaw(key);
  return v ? ToNumber(*this, key, *v, dim) : default_value;
}

std::optional<double> ObjectReader::OptionalNumber(const std::string& key, Dimension dim) {
  const Json* v = OptionalRaw(key);
  if (!v) return std::nullopt;
  return ToNumber(*this, key, *v, dim);
}

double ObjectReader::Positive(const std::string& key, Dimension dim) {
  const double d = Number(key, dim);
  if (!(d > 0.0))
    Fail(key, "expected a positive " + std::string(DimensionName(dim)) + ", got " +
                  ValueText(obj_->at(key)));
  return d;
}

double ObjectReader::Positive(const std::string& key, Dimension dim, double default_value) {
  if (!Has(key)) return default_value;
  return Positive(key, dim);
}

double ObjectReader::NonNegative(const std::string& key, Dimension dim, double default_value) {
  if (!Has(key)) return default_value;
  const double d = Number(key, dim);
  if (!(d >= 0.0))
    Fail(key, "expected a non-negative " + std::string(DimensionName(dim)) + ", got " +
                  ValueText(obj_->at(key)));
  return d;
}

long long ObjectReader::Integer(const std::string& key, long long default_value, long long min,
                                long long max) {
  const Json* v = OptionalRaw(key);
  if (!v) return default_value;
  const std::string expected =
      "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "], got ";
  long long n = 0;
  if (v->is_number_unsigned()) {
    const auto u = v->get<Json::number_unsigned_t>();
    if (u > static_cast<Json::number_unsigned_t>(std::numeric_limits<long long>::max()))
      Fail(key, expected + v->dump());
    n = static_cast<long long>(u);
  } else if (v->is_number_integer()) {
    n = v->get<long long>();
  } else if (v->is_number_float()) {
    // 1e6 is a float in JSON; accept it when it is a whole number in range.
    const double d = v->get<double>();
    if (!(d == std::floor(d) && d >= static_cast<double>(min) && d <= static_cast<double>(max)))
      Fail(key, expected + v->dump());
    n = static_cast<long long>(d);
  } else {
    Fail(key, expected + Describe(*v));
  }
  if (n < min || n > max) Fail(key, expected + v->dump());
  return n;
}

bool ObjectReader::Bool(const std::string& key, bool default_value) {
  const Json* v = OptionalRaw(key);
  if (!v) return default_value;
  if (!v->is_boolean()) Fail(key, "expected true or false, got " + Describe(*v));
  return v->get<bool>();
}

std::string ObjectReader::String(const std::string& key) {
  const Json& v = Raw(key);
  if (!v.is_string()) Fail(key, "expected a string, got " + Describe(v));
  return v.get<std::string>();
}

std::string ObjectReader::String(const std::string& key, const std::string& default_value) {
  if (!Has(key)) return default_value;
  return String(key);
}

std::string ObjectReader::Choice(const std::string& key, const std::vector<std::string>& choices,
                                 const std::string& default_value) {
  const std::string s = String(key, default_value);
  if (std::find(choices.begin(), choices.end(), s) != choices.end()) return s;
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "'" : ", '") + c + "'";
  const std::string near = NearestName(s, choices);
  Fail(key, "expected one of " + list + ", got '" + s + "'" +
                (near.empty() ? std::string() : " (did you mean '" + near + "'?)"));
}

std::vector<double> ObjectReader::NumberArray(const std::string& key, Dimension dim) {
  const Json& v = Raw(key);
  if (!v.is_array()) Fail(key, "expected an array of " + NumberHint(dim) + ", got " + Describe(v));
  std::vector<double> out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    out.push_back(ToNumber(*this, key + "[" + std::to_string(i) + "]", v[i], dim));
  return out;
}

ObjectReader ObjectReader::Object(const std::string& key) {
  return ObjectReader(Raw(key), file_, KeyPath(key));
}

std::optional<ObjectReader> ObjectReader::OptionalObject(const std::string& key) {
  const Json* v = OptionalRaw(key);
  if (!v) return std::nullopt;
  return ObjectReader(*v, file_, KeyPath(key));
}

ObjectReader ObjectReader::Element(const std::string& key, std::size_t i) {
  const Json& v = Raw(key);
  if (!v.is_array()) Fail(key, "expected an array, got " + Describe(v));
  if (i >= v.size())
    throw std::logic_error("ObjectReader::Element: index " + std::to_string(i) +
                           " out of range for '" + KeyPath(key) + "'");
  return ObjectReader(v[i], file_, KeyPath(key) + "[" + std::to_string(i) + "]");
}

void ObjectReader::Finish() const {
  const std::vector<std::string> known(known_.begin(), known_.end());
  for (const auto& [k, v] : obj_->items()) {  // sorted order
    if (known_.contains(k)) continue;
    std::string out = file_.empty() ? "" : file_ + ": ";
    out += "unknown key '" + KeyPath(k) + "'";
    const std::string near = NearestName(k, known);
    if (!near.empty()) {
      out += " (did you mean '" + near + "'?)";
    } else if (!known.empty()) {
      std::string list;
      for (const auto& n : known) list += (list.empty() ? "" : ", ") + n;
      out += " (known keys: " + list + ")";
    }
    throw InputError(out);
  }
}

std::string NearestName(const std::string& name, const std::vector<std::string>& candidates) {
  const std::size_t limit = std::max<std::size_t>(2, name.size() / 3);
  std::string best;
  std::size_t best_distance = limit + 1;
  for (const auto& c : candidates) {
    const std::size_t d = Levenshtein(name, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  return best;
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw InputError(path + ": cannot write (" + std::strerror(errno) + ")");
  const bool wrote = std::fwrite(content.data(), 1, content.size(), f) == content.size();
  int err = wrote ? 0 : errno;
  if (std::fclose(f) != 0 && err == 0) err = errno;
  if (!wrote || err != 0) {
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot write (" + std::strerror(err != 0 ? err : EIO) + ")");
  }
  if ((err = ReplaceFile(tmp, path)) != 0) {
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot write (rename failed: " + std::strerror(err) + ")");
  }
}

std::string DumpJson(const Json& j) {
  // replace: a string that is not UTF-8 must not make writing a result throw.
  return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

}  // namespace hydtune
