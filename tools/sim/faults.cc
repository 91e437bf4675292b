#include "sim/faults.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <set>
#include <vector>

namespace paplan::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// %.9g, the canonical spec's and the messages' number format.
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// One parameter of a class: its key, its range and where it lives in FaultSpec.
struct Param {
  const char* key;
  double lo, hi;
  bool lo_open;   // (lo, hi] instead of [lo, hi]
  bool integer;
  bool optional;  // NaN: not given (ToString leaves it out)
  std::function<double&(FaultSpec&)> real;  // a double field, or
  std::function<int&(FaultSpec&)> whole;    // an integer one
};

struct ClassInfo {
  FaultClass c;
  std::function<bool&(FaultSpec&)> on;
  std::vector<Param> params;
};

Param Real(const char* key, double lo, double hi, bool lo_open, std::function<double&(FaultSpec&)> f,
           bool optional = false) {
  return {key, lo, hi, lo_open, false, optional, std::move(f), {}};
}
Param Whole(const char* key, double lo, double hi, std::function<int&(FaultSpec&)> f) {
  return {key, lo, hi, false, true, false, {}, std::move(f)};
}

const std::vector<ClassInfo>& Classes() {
  static const std::vector<ClassInfo> kClasses = {
      {FaultClass::kDepthDrop,
       [](FaultSpec& f) -> bool& { return f.depth_drop.on; },
       {Real("p", 0, 1, false, [](FaultSpec& f) -> double& { return f.depth_drop.p; }),
        Whole("burst", 1, 100000, [](FaultSpec& f) -> int& { return f.depth_drop.burst; })}},
      {FaultClass::kDepthBlind,
       [](FaultSpec& f) -> bool& { return f.depth_blind.on; },
       {Real("p", 0, 1, false, [](FaultSpec& f) -> double& { return f.depth_blind.p; }),
        Whole("burst", 1, 100000, [](FaultSpec& f) -> int& { return f.depth_blind.burst; }),
        Real("fraction", 0, 1, true, [](FaultSpec& f) -> double& { return f.depth_blind.fraction; })}},
      {FaultClass::kLatency,
       [](FaultSpec& f) -> bool& { return f.latency.on; },
       {Real("p", 0, 1, false, [](FaultSpec& f) -> double& { return f.latency.p; }),
        Real("ms", 0, 10000, true, [](FaultSpec& f) -> double& { return f.latency.ms; })}},
      {FaultClass::kVioJump,
       [](FaultSpec& f) -> bool& { return f.vio_jump.on; },
       {Real("rate", 0, kInf, false, [](FaultSpec& f) -> double& { return f.vio_jump.rate; }),
        Real("m", 0, kInf, false, [](FaultSpec& f) -> double& { return f.vio_jump.m; }),
        Real("deg", 0, 180, false, [](FaultSpec& f) -> double& { return f.vio_jump.deg; })}},
      {FaultClass::kVioReset,
       [](FaultSpec& f) -> bool& { return f.vio_reset.on; },
       {Real("rate", 0, kInf, false, [](FaultSpec& f) -> double& { return f.vio_reset.rate; }),
        Real("s", 0, 3600, true, [](FaultSpec& f) -> double& { return f.vio_reset.s; })}},
      {FaultClass::kStarve,
       [](FaultSpec& f) -> bool& { return f.starve.on; },
       {Real("rate", 0, kInf, false, [](FaultSpec& f) -> double& { return f.starve.rate; }),
        Real("s", 0, 3600, true, [](FaultSpec& f) -> double& { return f.starve.s; }),
        Whole("keep", 0, 100000, [](FaultSpec& f) -> int& { return f.starve.keep; }),
        Real("from", 0, kInf, false, [](FaultSpec& f) -> double& { return f.starve.from; }, true),
        Real("to", 0, kInf, false, [](FaultSpec& f) -> double& { return f.starve.to; }, true)}},
      {FaultClass::kGust,
       [](FaultSpec& f) -> bool& { return f.gust.on; },
       {Real("rate", 0, kInf, false, [](FaultSpec& f) -> double& { return f.gust.rate; }),
        Real("mps", 0, 50, false, [](FaultSpec& f) -> double& { return f.gust.mps; })}},
      {FaultClass::kWind,
       [](FaultSpec& f) -> bool& { return f.wind.on; },
       {Real("mps", 0, 50, false, [](FaultSpec& f) -> double& { return f.wind.mps; }),
        Real("dir", -360, 360, false, [](FaultSpec& f) -> double& { return f.wind.dir; }, true),
        Real("drag", 0, 100, false, [](FaultSpec& f) -> double& { return f.wind.drag; })}},
  };
  return kClasses;
}

double Get(const Param& p, FaultSpec& f) { return p.whole ? static_cast<double>(p.whole(f)) : p.real(f); }

// "" when v is in p's range, else why not.
std::string RangeError(const Param& p, double v) {
  if (p.optional && std::isnan(v)) return "";
  const bool in = std::isfinite(v) && (p.lo_open ? v > p.lo : v >= p.lo) && v <= p.hi &&
                  (!p.integer || v == std::floor(v));
  if (in) return "";
  std::string what = p.integer ? "an integer " : "";
  if (p.hi == kInf) {
    what += std::string(p.lo_open ? "> " : ">= ") + Num(p.lo);
  } else {
    what += std::string("in ") + (p.lo_open ? "(" : "[") + Num(p.lo) + ", " + Num(p.hi) + "]";
  }
  return "must be " + what + ", got " + Num(v);
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t i = s.find(sep, start);
    out.push_back(s.substr(start, i == std::string::npos ? std::string::npos : i - start));
    if (i == std::string::npos) return out;
    start = i + 1;
  }
}

std::string ClassList() {
  std::string list;
  for (const ClassInfo& c : Classes()) list += (list.empty() ? "" : "|") + std::string(ToString(c.c));
  return list + "|all";
}

std::string KeyList(const ClassInfo& c) {
  std::string list;
  for (const Param& p : c.params) list += (list.empty() ? "" : ", ") + std::string(p.key);
  return list;
}

// The cross-parameter rule: the starvation window.
Status CheckWindow(const FaultSpec& f) {
  if (!f.starve.on) return Status::Ok();
  const bool from = !std::isnan(f.starve.from), to = !std::isnan(f.starve.to);
  if (from != to) return Status::InvalidArgument(std::string("starve.") + (from ? "to" : "from") + ": needed with starve." + (from ? "from" : "to"));
  if (from && !(f.starve.to > f.starve.from))
    return Status::InvalidArgument("starve.to: must be > starve.from (" + Num(f.starve.from) + "), got " + Num(f.starve.to));
  return Status::Ok();
}

// The probability that a Poisson process of `rate` per second has an event in dt.
double PerFrame(double rate, double dt) { return 1.0 - std::exp(-rate * dt); }

int Frames(double s, double dt) { return std::max(1, static_cast<int>(std::lround(s / dt))); }

}  // namespace

const char* ToString(FaultClass c) {
  switch (c) {
    case FaultClass::kDepthDrop: return "depth_drop";
    case FaultClass::kDepthBlind: return "depth_blind";
    case FaultClass::kLatency: return "latency";
    case FaultClass::kVioJump: return "vio_jump";
    case FaultClass::kVioReset: return "vio_reset";
    case FaultClass::kStarve: return "starve";
    case FaultClass::kGust: return "gust";
    case FaultClass::kWind: return "wind";
  }
  return "?";
}

bool FaultSpec::on(FaultClass c) const {
  FaultSpec copy = *this;
  return Classes()[static_cast<std::size_t>(c)].on(copy);
}

bool FaultSpec::any() const {
  return depth_drop.on || depth_blind.on || latency.on || vio_jump.on || vio_reset.on || starve.on || gust.on ||
         wind.on;
}

Status FaultSpec::Validate() const {
  FaultSpec f = *this;
  for (const ClassInfo& c : Classes()) {
    if (!c.on(f)) continue;
    for (const Param& p : c.params) {
      const std::string why = RangeError(p, Get(p, f));
      if (!why.empty()) return Status::InvalidArgument(std::string(ToString(c.c)) + "." + p.key + ": " + why);
    }
  }
  return CheckWindow(f);
}

Expected<FaultSpec> ParseFaults(const std::string& text) {
  FaultSpec f;
  const std::string all = Trim(text);
  if (all.empty() || all == "none") return f;
  std::set<std::string> named;
  bool everything = false;
  for (const std::string& raw : Split(all, ';')) {
    const std::string item = Trim(raw);
    if (item.empty()) return Status::InvalidArgument("an empty class (\";\" at an end or twice in a row)");
    const std::size_t colon = item.find(':');
    const std::string name = Trim(item.substr(0, colon));
    if (name == "all") {
      if (colon != std::string::npos) return Status::InvalidArgument("all: takes no parameters");
      if (everything) return Status::InvalidArgument("all: given twice");
      everything = true;
      continue;
    }
    const ClassInfo* info = nullptr;
    for (const ClassInfo& c : Classes())
      if (name == ToString(c.c)) info = &c;
    if (info == nullptr)
      return Status::InvalidArgument((name.empty() ? std::string("a class") : "\"" + name + "\"") +
                                     ": unknown fault class (expected " + ClassList() + ")");
    if (!named.insert(name).second) return Status::InvalidArgument(name + ": given twice");
    info->on(f) = true;
    if (colon == std::string::npos) continue;
    std::set<std::string> keys;
    for (const std::string& kv_raw : Split(item.substr(colon + 1), ',')) {
      const std::string kv = Trim(kv_raw);
      const std::size_t eq = kv.find('=');
      const std::string key = Trim(kv.substr(0, eq));
      if (kv.empty() || eq == std::string::npos || key.empty())
        return Status::InvalidArgument(name + ": expected key=value, got \"" + kv + "\"");
      const Param* param = nullptr;
      for (const Param& p : info->params)
        if (key == p.key) param = &p;
      const std::string field = name + "." + key;
      if (param == nullptr)
        return Status::InvalidArgument(field + ": unknown parameter (" + name + " has " + KeyList(*info) + ")");
      if (!keys.insert(key).second) return Status::InvalidArgument(field + ": given twice");
      const std::string value = Trim(kv.substr(eq + 1));
      errno = 0;
      char* end = nullptr;
      const double v = value.empty() ? 0.0 : std::strtod(value.c_str(), &end);
      if (value.empty() || end != value.c_str() + value.size() || errno == ERANGE || !std::isfinite(v))
        return Status::InvalidArgument(field + ": expected a finite number, got \"" + value + "\"");
      const std::string why = RangeError(*param, v);
      if (!why.empty()) return Status::InvalidArgument(field + ": " + why);
      if (param->whole) param->whole(f) = static_cast<int>(v);
      else param->real(f) = v;
    }
    // A window without a rate: only the window.
    if (info->c == FaultClass::kStarve && (keys.count("from") || keys.count("to")) && !keys.count("rate"))
      f.starve.rate = 0.0;
  }
  if (everything)
    for (const ClassInfo& c : Classes()) c.on(f) = true;  // the named ones keep their parameters
  if (Status s = CheckWindow(f); !s.ok()) return s;
  return f;
}

std::string ToString(const FaultSpec& spec) {
  FaultSpec f = spec;
  std::string out;
  for (const ClassInfo& c : Classes()) {
    if (!c.on(f)) continue;
    out += (out.empty() ? "" : ";") + std::string(ToString(c.c));
    char sep = ':';
    for (const Param& p : c.params) {
      const double v = Get(p, f);
      if (p.optional && std::isnan(v)) continue;
      out += sep + std::string(p.key) + "=" + Num(v);
      sep = ',';
    }
  }
  return out;
}

std::string FaultNames(const FaultMarks& marks) {
  std::string out;
  for (int i = 0; i < kFaultClasses; ++i)
    if (marks[i]) out += (out.empty() ? "" : "+") + std::string(ToString(static_cast<FaultClass>(i)));
  return out;
}

void FaultCounts::Add(const FaultMarks& marks) {
  for (int i = 0; i < kFaultClasses; ++i) frames[i] += marks[i] ? 1 : 0;
}

FaultCounts& FaultCounts::operator+=(const FaultCounts& c) {
  for (int i = 0; i < kFaultClasses; ++i) frames[i] += c.frames[i];
  return *this;
}

FaultInjector::FaultInjector(const FaultSpec& spec, std::uint64_t seed, double rate_hz)
    : spec_(spec), dt_(1.0 / rate_hz), seed_(seed) {
  for (int i = 0; i < kFaultClasses; ++i) rng_[i].seed(DeriveSeed(seed, static_cast<std::uint64_t>(i) + 1));
  if (spec_.wind.on) {
    const double dir = std::isnan(spec_.wind.dir) ? Uniform(rng(FaultClass::kWind), 0.0, 2.0 * M_PI)
                                                  : spec_.wind.dir * M_PI / 180.0;
    wind_ = spec_.wind.mps * Vec3(std::cos(dir), std::sin(dir), 0.0);
  }
}

FrameInjection FaultInjector::Next(int k, double t) {
  FrameInjection in;
  // Every class that is on draws the same number of uniforms at every frame.
  if (spec_.depth_drop.on) {
    const double u = Uniform01(rng(FaultClass::kDepthDrop));
    if (drop_left_ > 0) {
      in.depth_drop = true;
      --drop_left_;
    } else if (u < spec_.depth_drop.p) {
      in.depth_drop = true;
      drop_left_ = spec_.depth_drop.burst - 1;
    }
  }
  if (spec_.depth_blind.on) {
    const double u = Uniform01(rng(FaultClass::kDepthBlind));
    if (blind_left_ > 0) {
      in.depth_blind = true;
      --blind_left_;
    } else if (u < spec_.depth_blind.p) {
      in.depth_blind = true;
      blind_left_ = spec_.depth_blind.burst - 1;
    }
    if (in.depth_blind) {
      in.blind_fraction = spec_.depth_blind.fraction;
      in.blind_key = DeriveSeed(DeriveSeed(seed_, 100 + static_cast<int>(FaultClass::kDepthBlind)),
                                static_cast<std::uint64_t>(k));
    }
  }
  if (spec_.latency.on) {
    const double u = Uniform01(rng(FaultClass::kLatency));
    if (u < spec_.latency.p)
      in.late_frames = std::max(1, static_cast<int>(std::ceil(spec_.latency.ms * 1e-3 / dt_ - 1e-9)));
  }
  if (spec_.vio_jump.on) {
    Rng& r = rng(FaultClass::kVioJump);
    const double u = Uniform01(r), a = Uniform(r, 0.0, 2.0 * M_PI), sign = Uniform01(r) < 0.5 ? -1.0 : 1.0;
    if (u < PerFrame(spec_.vio_jump.rate, dt_)) {
      in.vio_jump = true;
      in.jump_m = spec_.vio_jump.m * Vec3(std::cos(a), std::sin(a), 0.0);
      in.jump_yaw_rad = sign * spec_.vio_jump.deg * M_PI / 180.0;
    }
  }
  if (spec_.vio_reset.on) {
    const double u = Uniform01(rng(FaultClass::kVioReset));
    if (lost_left_ > 0) {
      in.vio_lost = true;
      if (--lost_left_ == 0) restart_next_ = true;
    } else if (restart_next_) {
      in.vio_restart = true;
      restart_next_ = false;
    } else if (u < PerFrame(spec_.vio_reset.rate, dt_)) {
      in.vio_lost = true;
      lost_left_ = Frames(spec_.vio_reset.s, dt_) - 1;
      if (lost_left_ == 0) restart_next_ = true;
    }
  }
  if (spec_.starve.on) {
    const double u = Uniform01(rng(FaultClass::kStarve));
    if (starve_left_ > 0) {
      in.starve = true;
      --starve_left_;
    } else if (u < PerFrame(spec_.starve.rate, dt_)) {
      in.starve = true;
      starve_left_ = Frames(spec_.starve.s, dt_) - 1;
    }
    if (!std::isnan(spec_.starve.from) && t >= spec_.starve.from - 1e-9 && t < spec_.starve.to - 1e-9)
      in.starve = true;
    in.starve_keep = spec_.starve.keep;
  }
  if (spec_.gust.on) {
    Rng& r = rng(FaultClass::kGust);
    const double u = Uniform01(r), a = Uniform(r, 0.0, 2.0 * M_PI);
    if (u < PerFrame(spec_.gust.rate, dt_)) {
      in.gust = true;
      in.gust_mps = spec_.gust.mps * Vec3(std::cos(a), std::sin(a), 0.0);
    }
  }
  return in;
}

}  // namespace paplan::sim
