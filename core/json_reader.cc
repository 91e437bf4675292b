#include "paplan/core/json_reader.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace paplan::core {

namespace {

// Markers as decoded strings, and as they are written into the JSON text (escaped U+0001).
constexpr const char* kNan = "\x01paplan:NaN";
constexpr const char* kInf = "\x01paplan:Infinity";
constexpr const char* kNegInf = "\x01paplan:-Infinity";
constexpr const char* kNanText = "\"\\u0001paplan:NaN\"";
constexpr const char* kInfText = "\"\\u0001paplan:Infinity\"";
constexpr const char* kNegInfText = "\"\\u0001paplan:-Infinity\"";

// Replaces bare NaN / Infinity / -Infinity tokens (outside strings) by marker strings.
std::string MarkNonFinite(const std::string& in) {
  std::string out;
  out.reserve(in.size());
  bool in_str = false;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const char c = in[i];
    if (in_str) {
      out += c;
      if (c == '\\' && i + 1 < in.size()) out += in[++i];
      else if (c == '"') in_str = false;
      continue;
    }
    if (c == '"') {
      in_str = true;
      out += c;
      continue;
    }
    auto match = [&](const char* tok) { return in.compare(i, std::char_traits<char>::length(tok), tok) == 0; };
    if (match("NaN")) {
      out += kNanText;
      i += 2;
    } else if (match("-Infinity")) {
      out += kNegInfText;
      i += 8;
    } else if (match("Infinity")) {
      out += kInfText;
      i += 7;
    } else {
      out += c;
    }
  }
  return out;
}

std::string TypeName(const nlohmann::json& j) {
  if (j.is_string()) {
    const auto& s = j.get_ref<const std::string&>();
    if (s == kNan) return "NaN";
    if (s == kInf) return "Infinity";
    if (s == kNegInf) return "-Infinity";
  }
  return j.type_name();
}

double ToNumber(const nlohmann::json& j, const std::string& path) {
  if (!j.is_number()) throw FieldError(path + ": expected a number, got " + TypeName(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw FieldError(path + ": expected a finite number, got " + std::to_string(v));
  return v;
}

}  // namespace

Expected<nlohmann::json> ParseJsonText(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(MarkNonFinite(text));
  } catch (const nlohmann::json::parse_error& e) {
    std::string what = e.what();
    // "[json.exception.parse_error.101] parse error at line 1, column 2: ..." → drop the tag.
    const auto pos = what.find("] ");
    if (pos != std::string::npos) what = what.substr(pos + 2);
    return Status::InvalidArgument(source + ": invalid JSON: " + what);
  }
}

Expected<nlohmann::json> ReadJsonFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound(path + ": cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ParseJsonText(ss.str(), path);
}

JsonObject::JsonObject(const nlohmann::json& j, std::string path) : j_(j), path_(std::move(path)) {
  if (!j_.is_object())
    throw FieldError((path_.empty() ? std::string("(top level)") : path_) + ": expected an object, got " +
                     TypeName(j_));
}

std::string JsonObject::Field(const char* key) const { return path_.empty() ? key : path_ + "." + key; }

bool JsonObject::Has(const char* key) const { return j_.contains(key); }

void JsonObject::Fail(const char* key, const std::string& why) const { throw FieldError(Field(key) + ": " + why); }

const nlohmann::json& JsonObject::Raw(const char* key) const {
  auto it = j_.find(key);
  if (it == j_.end()) Fail(key, "missing required field");
  return *it;
}

double JsonObject::Number(const char* key) const { return ToNumber(Raw(key), Field(key)); }

double JsonObject::Number(const char* key, double fallback) const {
  return Has(key) ? Number(key) : fallback;
}

double JsonObject::PositiveNumber(const char* key, double fallback) const {
  const double v = Number(key, fallback);
  if (!(v > 0.0)) Fail(key, "must be > 0, got " + std::to_string(v));
  return v;
}

long long JsonObject::Integer(const char* key, long long fallback, long long min_value) const {
  if (!Has(key)) return fallback;
  const auto& j = Raw(key);
  if (!j.is_number_integer()) Fail(key, "expected an integer, got " + TypeName(j));
  const long long v = j.is_number_unsigned() ? static_cast<long long>(j.get<unsigned long long>()) : j.get<long long>();
  if (v < min_value) Fail(key, "must be >= " + std::to_string(min_value) + ", got " + std::to_string(v));
  return v;
}

bool JsonObject::Bool(const char* key, bool fallback) const {
  if (!Has(key)) return fallback;
  const auto& j = Raw(key);
  if (!j.is_boolean()) Fail(key, "expected true or false, got " + TypeName(j));
  return j.get<bool>();
}

std::string JsonObject::String(const char* key, const std::string& fallback) const {
  if (!Has(key)) return fallback;
  const auto& j = Raw(key);
  if (!j.is_string() || TypeName(j) != "string") Fail(key, "expected a string, got " + TypeName(j));
  return j.get<std::string>();
}

double NumberAt(const nlohmann::json& j, const std::string& path) { return ToNumber(j, path); }

Vec3 Vector3At(const nlohmann::json& j, const std::string& path) {
  if (!j.is_array()) throw FieldError(path + ": expected an array of 3 numbers, got " + TypeName(j));
  if (j.size() != 3)
    throw FieldError(path + ": expected an array of 3 numbers, got " + std::to_string(j.size()) + " elements");
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = ToNumber(j[static_cast<std::size_t>(i)], path + "[" + std::to_string(i) + "]");
  return v;
}

Vec3 JsonObject::Vector3(const char* key) const { return Vector3At(Raw(key), Field(key)); }

Vec3 JsonObject::Vector3(const char* key, const Vec3& fallback) const {
  return Has(key) ? Vector3(key) : fallback;
}

Mat3 JsonObject::Matrix3(const char* key, const Mat3& fallback) const {
  if (!Has(key)) return fallback;
  const auto& j = Raw(key);
  if (!j.is_array() || j.size() != 3) Fail(key, "expected a 3x3 row-major array of arrays");
  Mat3 m;
  for (int r = 0; r < 3; ++r)
    m.row(r) = Vector3At(j[static_cast<std::size_t>(r)], Field(key) + "[" + std::to_string(r) + "]").transpose();
  return m;
}

JsonObject JsonObject::Object(const char* key) const { return JsonObject(Raw(key), Field(key)); }

const nlohmann::json& JsonObject::Array(const char* key) const {
  const auto& j = Raw(key);
  if (!j.is_array()) Fail(key, "expected an array, got " + TypeName(j));
  return j;
}

void JsonObject::RejectUnknown(std::initializer_list<const char*> known) const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (!ok) throw FieldError(Field(it.key().c_str()) + ": unknown field");
  }
}

}  // namespace paplan::core
