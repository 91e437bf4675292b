// The clock a planning frame is timed by, and the caller's way to stop it (SPEC §8).
//
// PlanFrame reads one clock for everything time decides or reports: budget mode's deadline and
// the stop of the second opinion at the frame's budget (frame_planner.h), the finalize time that
// MeasuredMargin turns into the next frame's margin, the stage times, the overrun. The default
// is std::chrono::steady_clock. A test passes a clock that moves only when it says (a fixed step
// per read, or per unit of work its collision stage does), so that what the deadline stops is a
// count of work, the same on any machine and under any load.
//
// Times are std::chrono::steady_clock time points whatever the clock, so a frame's `start`
// keeps its type; a clock other than the steady one picks its own epoch, and only differences
// between its own readings mean anything.
#pragma once

#include <atomic>
#include <chrono>

namespace paplan::scheduler {

class FrameClock {
 public:
  using time_point = std::chrono::steady_clock::time_point;
  using duration = std::chrono::steady_clock::duration;
  virtual ~FrameClock() = default;
  // Never decreasing, and safe to call from several threads at once.
  virtual time_point now() const = 0;
};

// std::chrono::steady_clock: the frame planner's default.
class SteadyFrameClock final : public FrameClock {
 public:
  time_point now() const override { return std::chrono::steady_clock::now(); }
  static const SteadyFrameClock& Instance() {
    static const SteadyFrameClock clock;
    return clock;
  }
};

// What a caller gives one frame besides its input. Both fields are optional.
struct FrameControl {
  const FrameClock* clock = nullptr;  // nullptr: the steady clock
  // Set (by any thread) to stop the search: the frame returns its best so far, with
  // Counters::cancelled. Budget mode reads it wherever it reads the clock for the deadline
  // (before each batch, each collision check and each perception group), so a cancellation is
  // noticed within one such unit of work, well under the 1 ms SPEC §8 asks; deterministic mode
  // reads it before each batch (its count is then short of planner.candidates). The safety net
  // still runs on what was found. nullptr: never cancelled.
  const std::atomic<bool>* cancel = nullptr;

  const FrameClock& frame_clock() const { return clock ? *clock : SteadyFrameClock::Instance(); }
  bool cancelled() const { return cancel && cancel->load(std::memory_order_relaxed); }
};

}  // namespace paplan::scheduler
