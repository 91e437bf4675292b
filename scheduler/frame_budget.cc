#include "paplan/scheduler/frame_budget.h"

#include <algorithm>

namespace paplan::scheduler {

double FrameBudgetMs(const core::PlannerConfig& config) {
  return config.budget_ms > 0.0 ? config.budget_ms : 1000.0 / core::kFrameRateHz;
}

double BudgetMs(const core::PlannerConfig& config, double margin_ms) {
  return std::max(1.0, FrameBudgetMs(config) - margin_ms);
}

void MeasuredMargin::Observe(double finalize_ms) {
  history_.push_back(finalize_ms);
  if (static_cast<int>(history_.size()) > kWindow) history_.erase(history_.begin());
  ms_ = 1.5 * *std::max_element(history_.begin(), history_.end()) + 0.5;
}

}  // namespace paplan::scheduler
