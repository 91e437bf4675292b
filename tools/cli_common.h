// Shared plumbing of the `paplan` subcommands: the exit-code contract of SPEC §9.
//
// A command returns 0 on success. Bad input is reported as UsageError (one line on stderr
// naming the field, exit code 2) before anything is written to stdout, so a failure never
// leaves partial output behind.
#pragma once

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "paplan/core/status.h"
#include "paplan/core/types.h"
#include "paplan/kernels/perception_engine.h"

namespace paplan::tools {

inline constexpr int kExitBadInput = 2;

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Throws UsageError carrying the status message unless ok.
void ThrowIfError(const core::Status& s);
template <typename T>
T ValueOrThrow(core::Expected<T> e) {
  ThrowIfError(e.status());
  return std::move(e).value();
}

// A double, or null for a non-finite value (null means +∞ in the output contract).
nlohmann::json NumberOrNull(double v);

// [x, y, z] and a row-major [[...], [...], [...]], as the input formats read them.
nlohmann::json JsonVector(const core::Vec3& v);
nlohmann::json JsonMatrix(const core::Mat3& m);

// The --backend flag: "" picks the fastest available (SPEC §9); a name that is not one of
// scalar/simd/cuda, or a backend that is not available here, is a UsageError naming --backend.
kernels::Backend ResolveBackend(const std::string& flag);

// Writes the document to stdout in one go, with a trailing newline.
void PrintJson(const nlohmann::json& j);

}  // namespace paplan::tools
