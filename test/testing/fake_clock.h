// Clocks for the frame planner's timing tests (scheduler/frame_clock.h): a fake clock that moves
// only when told, a collision stage that charges each check to it, and the calling thread's
// CPU clock. With them the deadline, the margin and a cancellation stop a count of work, which
// the tests assert exactly, instead of a measurement that the machine's load moves.
#pragma once

#include <time.h>

#include <atomic>
#include <chrono>
#include <cstdint>

#include "paplan/scheduler/frame_clock.h"
#include "paplan/scheduler/stages.h"

namespace paplan::testing {

// Time stands still except when Advance moves it, and by step_per_read at every reading (each
// reading returns the time before its own step). Starts at the clock's epoch. Thread-safe.
class FakeClock final : public scheduler::FrameClock {
 public:
  explicit FakeClock(duration step_per_read = duration::zero()) : step_(step_per_read.count()) {}
  time_point now() const override {
    reads_.fetch_add(1, std::memory_order_relaxed);
    return time_point(duration(ticks_.fetch_add(step_, std::memory_order_relaxed)));
  }
  void Advance(duration d) { ticks_.fetch_add(d.count(), std::memory_order_relaxed); }
  // The time now, without reading the clock (neither counted nor stepped).
  time_point peek() const { return time_point(duration(ticks_.load(std::memory_order_relaxed))); }
  long long reads() const { return reads_.load(std::memory_order_relaxed); }

 private:
  const duration::rep step_;
  mutable std::atomic<duration::rep> ticks_{0};
  mutable std::atomic<long long> reads_{0};
};

inline double Ms(scheduler::FrameClock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// Free space whose work is charged to a FakeClock: each collision check (IsFree) costs
// check_cost, each verification (Verify, the safety net and the second opinion) verify_cost.
// With cancel_at > 0 it sets *cancel during its cancel_at-th check, as a caller's thread
// would while that check runs. Counts its calls; thread-safe.
class ChargedStage final : public scheduler::CollisionStage {
 public:
  ChargedStage(FakeClock* clock, FakeClock::duration check_cost, FakeClock::duration verify_cost = {})
      : clock_(clock), check_cost_(check_cost), verify_cost_(verify_cost) {}
  void CancelAt(long long check, std::atomic<bool>* cancel) {
    cancel_at_ = check;
    cancel_ = cancel;
  }
  bool IsFree(const core::Trajectory&, std::uint64_t) override {
    const long long k = ++checks_;
    clock_->Advance(check_cost_);
    if (cancel_ && k == cancel_at_) {
      cancelled_at_ = clock_->peek();
      *cancel_ = true;
    }
    return true;
  }
  bool Verify(const core::Trajectory&) override {
    ++verifications_;
    clock_->Advance(verify_cost_);
    return true;
  }
  long long pyramids() const override { return 0; }
  long long checks() const { return checks_.load(); }
  long long verifications() const { return verifications_.load(); }
  // The fake time when it cancelled.
  FakeClock::time_point cancelled_at() const { return cancelled_at_; }

 private:
  FakeClock* clock_;
  const FakeClock::duration check_cost_, verify_cost_;
  long long cancel_at_ = 0;
  std::atomic<bool>* cancel_ = nullptr;
  FakeClock::time_point cancelled_at_{};
  std::atomic<long long> checks_{0}, verifications_{0};
};

// The calling thread's CPU time (CLOCK_THREAD_CPUTIME_ID): time the OS gives to other work does
// not pass. Only for a frame planned on one thread (planner.threads 1), where every reading is
// made on the thread that plans it.
class ThreadCpuClock final : public scheduler::FrameClock {
 public:
  time_point now() const override {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return time_point(std::chrono::duration_cast<duration>(std::chrono::seconds(ts.tv_sec) +
                                                           std::chrono::nanoseconds(ts.tv_nsec)));
  }
};

}  // namespace paplan::testing
