// Budget mode's time rule (SPEC §8): the frame's budget, the part of it the search gets (the
// budget less a margin for what follows the search), and the margin measured from the frames
// planned so far. The deadline itself is kept by PlanFrame (frame_planner.h) on the caller's
// clock (frame_clock.h).
#pragma once

#include <vector>

#include "paplan/core/config.h"

namespace paplan::scheduler {

inline constexpr double kDefaultMarginMs = 5.0;

// The frame's whole budget: config.budget_ms if set, else the frame period (1000/15 ms).
double FrameBudgetMs(const core::PlannerConfig& config);
// When budget mode stops searching: the frame budget minus the margin (at least 1 ms).
double BudgetMs(const core::PlannerConfig& config, double margin_ms = kDefaultMarginMs);

// The budget-mode margin, measured rather than assumed: kDefaultMarginMs until a frame has been
// observed, then 1.5 × the largest finalize time (Counters::finalize_ms) of the last kWindow
// frames, plus 0.5 ms. A caller planning frame after frame passes ms() to PlanFrame and
// observes each result (RecedingHorizonPlanner does).
class MeasuredMargin {
 public:
  static constexpr int kWindow = 30;
  double ms() const { return ms_; }
  void Observe(double finalize_ms);

 private:
  double ms_ = kDefaultMarginMs;
  std::vector<double> history_;
};

}  // namespace paplan::scheduler
