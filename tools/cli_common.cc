#include "cli_common.h"

#include <cmath>
#include <iostream>

namespace paplan::tools {

void ThrowIfError(const core::Status& s) {
  if (!s.ok()) throw UsageError(s.message());
}

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json JsonVector(const core::Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

nlohmann::json JsonMatrix(const core::Mat3& m) {
  return {JsonVector(m.row(0).transpose()), JsonVector(m.row(1).transpose()), JsonVector(m.row(2).transpose())};
}

kernels::Backend ResolveBackend(const std::string& flag) {
  kernels::Backend backend = kernels::FastestBackend();
  if (!flag.empty()) {
    const auto parsed = kernels::ParseBackend(flag);
    if (!parsed.ok()) throw UsageError("--backend: \"" + flag + "\" is not one of scalar, simd, cuda");
    backend = *parsed;
  }
  const core::Status available = kernels::CheckBackend(backend);
  if (!available.ok())
    throw UsageError(std::string("--backend ") + kernels::ToString(backend) + ": not available (" +
                     available.message() + ")");
  return backend;
}

void PrintJson(const nlohmann::json& j) {
  const std::string text = j.dump(2) + "\n";
  std::cout.write(text.data(), static_cast<std::streamsize>(text.size()));
  std::cout.flush();
}

}  // namespace paplan::tools
