#include "cli_common.h"

#include <cmath>
#include <iostream>

namespace paplan::tools {

void ThrowIfError(const core::Status& s) {
  if (!s.ok()) throw UsageError(s.message());
}

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

void PrintJson(const nlohmann::json& j) {
  const std::string text = j.dump(2) + "\n";
  std::cout.write(text.data(), static_cast<std::streamsize>(text.size()));
  std::cout.flush();
}

}  // namespace paplan::tools
