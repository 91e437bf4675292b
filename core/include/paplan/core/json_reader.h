// Field-checked reading of JSON input, so that every error names its field (SPEC §9). The
// documents come from json_text.h's parser.
//
// JsonObject wraps one JSON object and its dotted path ("planner", "candidates[3]"). Each
// getter validates the type and finiteness and throws FieldError with a one-line message,
// e.g. "camera.fx: expected a number, got string". The API functions of config.h,
// planner_options.h and frame.h catch it (CatchFieldErrors, or a catch of their own) and return
// it as a Status. The tools that read fields with JsonObject themselves catch it at their
// boundary: `paplan run`'s stream reader (tools/run_command.cc: the frame's error line) and the
// Python module (tools/python/paplan_module.cc: ValueError).
#pragma once

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "paplan/core/json_text.h"
#include "paplan/core/status.h"
#include "paplan/core/types.h"

namespace paplan::core {

// Runs a parser body that throws FieldError (or one of nlohmann's exceptions) and turns the
// throw into a Status: what the API functions of config.h and planner_options.h return.
template <typename T, typename F>
Expected<T> CatchFieldErrors(F&& body) {
  try {
    return body();
  } catch (const FieldError& e) {
    return Status::InvalidArgument(e.what());
  } catch (const nlohmann::json::exception& e) {
    return Status::InvalidArgument(e.what());
  }
}

class JsonObject {
 public:
  JsonObject(const nlohmann::json& j, std::string path);

  const std::string& path() const { return path_; }
  std::string Field(const char* key) const;
  bool Has(const char* key) const;
  const nlohmann::json& Raw(const char* key) const;  // required, any type

  double Number(const char* key) const;
  double Number(const char* key, double fallback) const;
  double Number(const char* key, double fallback, double min_value, double max_value) const;  // in [min, max]
  double PositiveNumber(const char* key, double fallback) const;  // > 0
  double PositiveNumber(const char* key, double fallback, double max_value) const;  // in (0, max]
  // An integer in [min_value, max_value], range-checked on the JSON value itself (never narrowed).
  long long Integer(const char* key, long long fallback, long long min_value,
                    long long max_value = std::numeric_limits<long long>::max()) const;
  std::uint64_t Unsigned(const char* key, std::uint64_t fallback) const;  // any integer in [0, 2^64)
  bool Bool(const char* key, bool fallback) const;
  std::string String(const char* key, const std::string& fallback) const;
  Vec3 Vector3(const char* key) const;
  Vec3 Vector3(const char* key, const Vec3& fallback) const;
  // The same with every component in [-max_abs, max_abs].
  Vec3 Vector3(const char* key, double max_abs) const;
  Vec3 Vector3(const char* key, const Vec3& fallback, double max_abs) const;
  Mat3 Matrix3(const char* key, const Mat3& fallback) const;  // row-major nested arrays
  JsonObject Object(const char* key) const;
  // The array at key; throws unless it is one.
  const nlohmann::json& Array(const char* key) const;

  // Throws for a key not in the list (catches typos such as "fxx").
  void RejectUnknown(std::initializer_list<const char*> known) const;

  [[noreturn]] void Fail(const char* key, const std::string& why) const;

 private:
  const nlohmann::json& j_;
  std::string path_;
};

// A number as the error messages write it (the stream's default format: 1e+06, 0.5).
std::string NumberText(double v);

// Element helpers for arrays of numbers.
double NumberAt(const nlohmann::json& j, const std::string& path);
Vec3 Vector3At(const nlohmann::json& j, const std::string& path);
Vec3 Vector3At(const nlohmann::json& j, const std::string& path, double max_abs);

}  // namespace paplan::core
