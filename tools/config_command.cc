// `paplan config`: what a `planner` object resolves to (core/planner_options.h), and the
// configuration reference docs/configuration.md.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "paplan/core/json_text.h"
#include "paplan/core/planner_options.h"

namespace paplan::tools {

int RunConfig(const ConfigOptions& opt) {
  if (opt.markdown) {
    if (!opt.file.empty() || opt.defaults) throw UsageError("--markdown: takes no FILE and no --defaults");
    const std::string md = core::ConfigurationMarkdown();
    std::fwrite(md.data(), 1, md.size(), stdout);
    return 0;
  }
  if (opt.defaults) {
    if (!opt.file.empty()) throw UsageError("--defaults: takes no FILE");
    PrintJson(core::PlannerConfigJson(core::PlannerConfig{}));  // the library's default configuration
    return 0;
  }
  nlohmann::json planner = nlohmann::json::object();
  if (!opt.file.empty()) planner = ValueOrThrow(core::ReadJsonFile(opt.file));
  PrintJson(core::PlannerConfigJson(ValueOrThrow(core::ParsePlannerConfig(planner, "planner"))));
  return 0;
}

}  // namespace paplan::tools
