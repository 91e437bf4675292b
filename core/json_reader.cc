#include "paplan/core/json_reader.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "paplan/core/limits.h"

namespace paplan::core {

namespace {

double ToNumber(const nlohmann::json& j, const std::string& path) {
  if (!j.is_number()) throw FieldError(path + ": expected a number, got " + JsonTypeName(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw FieldError(path + ": expected a finite number, got " + NumberText(v));
  return v;
}

}  // namespace

std::string NumberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

JsonObject::JsonObject(const nlohmann::json& j, std::string path) : j_(j), path_(std::move(path)) {
  if (!j_.is_object())
    throw FieldError((path_.empty() ? std::string("(top level)") : path_) + ": expected an object, got " +
                     JsonTypeName(j_));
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
  if (!(v > 0.0)) Fail(key, "must be > 0, got " + NumberText(v));
  return v;
}

double JsonObject::PositiveNumber(const char* key, double fallback, double max_value) const {
  const double v = PositiveNumber(key, fallback);
  if (!(v <= max_value)) Fail(key, "must be in (0, " + NumberText(max_value) + "], got " + NumberText(v));
  return v;
}

double JsonObject::Number(const char* key, double fallback, double min_value, double max_value) const {
  const double v = Number(key, fallback);
  if (!(v >= min_value && v <= max_value))
    Fail(key, "must be in [" + NumberText(min_value) + ", " + NumberText(max_value) + "], got " + NumberText(v));
  return v;
}

long long JsonObject::Integer(const char* key, long long fallback, long long min_value, long long max_value) const {
  if (!Has(key)) return fallback;
  const auto& j = Raw(key);
  if (!j.is_number_integer()) Fail(key, "expected an integer, got " + JsonTypeName(j));
  const std::string range = "must be in [" + std::to_string(min_value) + ", " + std::to_string(max_value) + "], got ";
  if (j.is_number_unsigned()) {
    const unsigned long long u = j.get<unsigned long long>();
    if (u > static_cast<unsigned long long>(max_value)) Fail(key, range + std::to_string(u));
    return static_cast<long long>(u);
  }
  const long long v = j.get<long long>();
  if (v < min_value || v > max_value) Fail(key, range + std::to_string(v));
  return v;
}

std::uint64_t JsonObject::Unsigned(const char* key, std::uint64_t fallback) const {
  if (!Has(key)) return fallback;
  const auto& j = Raw(key);
  if (!j.is_number_integer()) Fail(key, "expected an integer, got " + JsonTypeName(j));
  if (j.is_number_unsigned()) return j.get<std::uint64_t>();
  const long long v = j.get<long long>();
  if (v < 0) Fail(key, "must be >= 0, got " + std::to_string(v));
  return static_cast<std::uint64_t>(v);
}

bool JsonObject::Bool(const char* key, bool fallback) const {
  if (!Has(key)) return fallback;
  const auto& j = Raw(key);
  if (!j.is_boolean()) Fail(key, "expected true or false, got " + JsonTypeName(j));
  return j.get<bool>();
}

std::string JsonObject::String(const char* key, const std::string& fallback) const {
  if (!Has(key)) return fallback;
  const auto& j = Raw(key);
  if (!j.is_string() || JsonTypeName(j) != "string") Fail(key, "expected a string, got " + JsonTypeName(j));
  return j.get<std::string>();
}

double NumberAt(const nlohmann::json& j, const std::string& path) { return ToNumber(j, path); }

Vec3 Vector3At(const nlohmann::json& j, const std::string& path) {
  if (!j.is_array()) throw FieldError(path + ": expected an array of 3 numbers, got " + JsonTypeName(j));
  if (j.size() != 3)
    throw FieldError(path + ": expected an array of 3 numbers, got " + std::to_string(j.size()) + " elements");
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = ToNumber(j[static_cast<std::size_t>(i)], path + "[" + std::to_string(i) + "]");
  return v;
}

Vec3 Vector3At(const nlohmann::json& j, const std::string& path, double max_abs) {
  const Vec3 v = Vector3At(j, path);
  for (int i = 0; i < 3; ++i)
    if (!(std::fabs(v[i]) <= max_abs))
      throw FieldError(path + "[" + std::to_string(i) + "]: must be in [-" + NumberText(max_abs) + ", " + NumberText(max_abs) +
                       "], got " + NumberText(v[i]));
  return v;
}

Vec3 JsonObject::Vector3(const char* key) const { return Vector3At(Raw(key), Field(key)); }

Vec3 JsonObject::Vector3(const char* key, double max_abs) const { return Vector3At(Raw(key), Field(key), max_abs); }

Vec3 JsonObject::Vector3(const char* key, const Vec3& fallback, double max_abs) const {
  return Has(key) ? Vector3(key, max_abs) : fallback;
}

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
  if (!j.is_array()) Fail(key, "expected an array, got " + JsonTypeName(j));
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
