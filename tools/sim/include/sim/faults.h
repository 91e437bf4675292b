// Fault injection in the closed loop (docs/fault_injection.md): the `--faults SPEC`
// grammar, its parameters, and the per-run injector that draws the faults frame by frame.
//
// Grammar: SPEC = "" | "none" | CLASS (";" CLASS)*, CLASS = NAME [":" KEY "=" NUMBER ("," KEY
// "=" NUMBER)*]; blanks around the tokens are ignored. A class named without parameters takes
// its defaults; "all" turns every class on at its defaults (a class also named explicitly, before
// or after it, takes its own parameters). A class named twice, a key given twice, an unknown
// class or key, a value that is not a finite number or out of its range: InvalidArgument naming
// the field, "vio_jump.m: must be >= 0, got -1".
//
//   class       key       default  unit   meaning
//   depth_drop  p         0.05     -      per frame, the probability that a burst of lost depth frames starts
//               burst     3        frames the burst's length (integer >= 1)
//   depth_blind p         0.02     -      per frame, the probability that a blind burst starts
//               burst     5        frames (integer >= 1)
//               fraction  1        -      the share of the pixels made invalid, (0, 1]
//   latency     p         0.05     -      per planned frame, the probability that its plan is late
//               ms        250      ms     how late: ceil(ms · rate_hz / 1000) frame periods
//   vio_jump    rate      0.1      1/s    Poisson rate of re-localisation jumps
//               m         0.3      m      the jump's horizontal length, in a uniformly random direction
//               deg       5        deg    the jump's yaw, of random sign, [0, 180]
//   vio_reset   rate      0.02     1/s    Poisson rate of VIO failures that re-initialise
//               s         1        s      how long the VIO is lost (round(s · rate_hz) frames, at least 1)
//   starve      rate      0.05     1/s    Poisson rate of feature starvation
//               s         0.2      s      its length (round(s · rate_hz) frames, at least 1)
//               keep      0        -      features the sensor still reports (the first ones; integer >= 0)
//               from, to  (none)   s      also starve in the flight-time window [from, to); when it is
//                                         given and rate is not, rate is 0
//   gust        rate      0.05     1/s    Poisson rate of gusts
//               mps       2        m/s    the velocity impulse, horizontal, uniformly random direction
//   wind        mps       2        m/s    a steady horizontal wind
//               dir       (random) deg    its azimuth, counterclockwise from +x (default: drawn per run)
//               drag      0.4      1/s    the linear drag coefficient per unit mass, a = drag (w − v)
// A Poisson rate λ is sampled at the frames: an event starts at a frame with probability
// 1 − exp(−λ / rate_hz), at most one of a class per frame; a burst class draws no new onset while
// a burst is on.
// Random streams: the injector of run i draws from DeriveSeed(DeriveSeed(run seed, fault
// stream), class), one stream per class, a fixed number of draws per frame and class whatever
// happens in the flight; nothing is drawn without faults, so fault-free runs are unchanged.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>

#include "paplan/core/status.h"
#include "sim/random.h"
#include "sim/world.h"

namespace paplan::sim {

enum class FaultClass : int { kDepthDrop, kDepthBlind, kLatency, kVioJump, kVioReset, kStarve, kGust, kWind };
inline constexpr int kFaultClasses = 8;
const char* ToString(FaultClass c);

struct FaultSpec {
  static constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();
  struct DepthDrop {
    bool on = false;
    double p = 0.05;
    int burst = 3;
  } depth_drop;
  struct DepthBlind {
    bool on = false;
    double p = 0.02;
    int burst = 5;
    double fraction = 1.0;
  } depth_blind;
  struct Latency {
    bool on = false;
    double p = 0.05;
    double ms = 250.0;
  } latency;
  struct VioJump {
    bool on = false;
    double rate = 0.1;
    double m = 0.3;
    double deg = 5.0;
  } vio_jump;
  struct VioReset {
    bool on = false;
    double rate = 0.02;
    double s = 1.0;
  } vio_reset;
  struct Starve {
    bool on = false;
    double rate = 0.05;
    double s = 0.2;
    int keep = 0;
    double from = kUnset, to = kUnset;  // the window, s of flight time; NaN: none
  } starve;
  struct Gust {
    bool on = false;
    double rate = 0.05;
    double mps = 2.0;
  } gust;
  struct Wind {
    bool on = false;
    double mps = 2.0;
    double dir = kUnset;  // deg; NaN: drawn per run
    double drag = 0.4;
  } wind;

  bool on(FaultClass c) const;
  bool any() const;
  // The ranges of the table above (a spec built in code, not parsed).
  Status Validate() const;
};

// SPEC (see above) → the faults; InvalidArgument naming the field, without a "--faults: " prefix.
Expected<FaultSpec> ParseFaults(const std::string& spec);
// The canonical spec: every class that is on with all its parameters, "" without faults;
// ParseFaults(ToString(f)) gives f back (up to %.9g).
std::string ToString(const FaultSpec& f);

// The faults that acted at one frame, one bit per FaultClass (wind is never marked: it blows all
// the time), and their names joined by '+' in class order ("depth_drop+gust"; "" when none).
using FaultMarks = std::array<bool, kFaultClasses>;
std::string FaultNames(const FaultMarks& marks);

// Per run, the frames at which each class acted (the frames.csv rows whose `injected` names it).
struct FaultCounts {
  std::array<int, kFaultClasses> frames{};
  void Add(const FaultMarks& marks);
  FaultCounts& operator+=(const FaultCounts& c);
  int operator[](FaultClass c) const { return frames[static_cast<int>(c)]; }
};

// What the injector draws for one frame (closed_loop.cc decides what acts).
struct FrameInjection {
  bool depth_drop = false;       // the depth frame is lost: the planner is not called
  bool depth_blind = false;      // blind_fraction of the pixels invalid (before the depth policy)
  double blind_fraction = 0.0;
  std::uint64_t blind_key = 0;   // pixel i is invalid when HashUniform(blind_key, i) < fraction (or fraction = 1)
  int late_frames = 0;           // > 0: this frame's plan takes this many frame periods
  bool vio_jump = false;         // the estimate jumps by jump_m and jump_yaw_rad
  Vec3 jump_m = Vec3::Zero();
  double jump_yaw_rad = 0.0;
  bool vio_lost = false;         // vio_reset: the VIO is lost at this frame (dead reckoning)
  bool vio_restart = false;      // vio_reset: the loss is over, the VIO re-initialises at this frame
  bool starve = false;           // the feature sensor reports at most starve_keep features
  int starve_keep = 0;
  bool gust = false;             // a velocity impulse gust_mps after the frame's plan
  Vec3 gust_mps = Vec3::Zero();
};

class FaultInjector {
 public:
  // seed: the run's fault stream; rate_hz: the frame rate.
  FaultInjector(const FaultSpec& spec, std::uint64_t seed, double rate_hz);
  // Frame k at flight time t; call it for k = 0, 1, 2, ... in order.
  FrameInjection Next(int k, double t);
  // The steady wind (world frame, m/s), zero without one, and its drag (1/s).
  Vec3 wind_mps() const { return wind_; }
  double wind_drag() const { return spec_.wind.on ? spec_.wind.drag : 0.0; }

 private:
  Rng& rng(FaultClass c) { return rng_[static_cast<int>(c)]; }
  FaultSpec spec_;
  double dt_;
  std::uint64_t seed_;
  std::array<Rng, kFaultClasses> rng_;
  int drop_left_ = 0, blind_left_ = 0, starve_left_ = 0;
  int lost_left_ = 0;  // vio_reset: lost frames to come
  bool restart_next_ = false;
  Vec3 wind_ = Vec3::Zero();
};

}  // namespace paplan::sim
