#include "paplan/core/collision_checker.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "paplan/core/bezier.h"


namespace paplan::core {

namespace collision_detail {

namespace {

// Horner for Z(t) and Ż(t).
inline void DepthAndRate(const Trajectory& traj, double t, double* z, double* dz) {
  double p = traj.c(2, 5), d = 0.0;
  for (int k = 4; k >= 0; --k) {
    d = d * t + p;
    p = p * t + traj.c(2, k);
  }
  *z = p;
  *dz = d;
}

// The time where a monotonic Z crosses l, given Z(t_shallow) < l <= Z(t_deep): safeguarded
// Newton inside the bracket, then a nanosecond towards the shallow end, so that the clipped
// section never misses a point at depth >= l.
double ClipTime(const Trajectory& traj, double t_shallow, double t_deep, double l) {
  double s = t_shallow, d = t_deep;  // Z(s) < l <= Z(d)
  double zs, zd, dz;
  DepthAndRate(traj, s, &zs, &dz);
  DepthAndRate(traj, d, &zd, &dz);
  double t = zd > zs ? s + (d - s) * std::clamp((l - zs) / (zd - zs), 0.05, 0.95) : 0.5 * (s + d);  // secant start
  for (int it = 0; it < 100; ++it) {
    double z, dz;
    DepthAndRate(traj, t, &z, &dz);
    if (z < l) s = t;
    else d = t;
    const double lo = std::min(s, d), hi = std::max(s, d);
    double next = (dz != 0.0) ? t - (z - l) / dz : 0.5 * (s + d);
    if (!(next > lo && next < hi)) next = 0.5 * (s + d);
    const double tol = 1e-10 * std::max(1.0, std::fabs(t));
    if (std::fabs(next - t) <= tol || hi - lo <= tol) {
      t = next;
      break;
    }
    t = next;
  }
  const double step = (t_deep > t_shallow) ? -1e-9 : 1e-9;
  return std::clamp(t + step, std::min(t_shallow, t_deep), std::max(t_shallow, t_deep));
}

}  // namespace

namespace {

// The sections between consecutive break points, clipped to Z ≥ l.
int SectionsFromBreaks(const Trajectory& traj, double l, const double* breaks, int nb, Section* out) {
  int n = 0;
  for (int i = 0; i + 1 < nb; ++i) {
    const double a = breaks[i], b = breaks[i + 1];
    if (!(b > a)) continue;
    double za, zb, dz;
    DepthAndRate(traj, a, &za, &dz);
    DepthAndRate(traj, b, &zb, &dz);
    Section s = (zb >= za) ? Section{a, b} : Section{b, a};
    const double z_deep = std::max(za, zb), z_shallow = std::min(za, zb);
    if (z_deep < l) continue;
    if (z_shallow < l) s.t_shallow = ClipTime(traj, s.t_shallow, s.t_deep, l);
    out[n++] = s;
  }
  return n;
}

// Appends the roots in (0, T) to breaks (ascending). A root within 1e-9 s of the previous break
// or of T (a min-jerk Ż touches zero at T) merges with it: the piece in between is too short to
// change depth.
void AddBreaks(const double* roots, int nr, double T, double* breaks, int* nb) {
  const double eps = 1e-9 * std::max(1.0, T);
  for (int i = 0; i < nr && *nb < kMaxSections; ++i)
    if (roots[i] > breaks[*nb - 1] + eps && roots[i] < T - eps) breaks[(*nb)++] = roots[i];
}

// A trajectory that ends at rest (every min-jerk candidate) has Ż(T) = Z̈(T) = 0, so
// Ż(t) = (t − T)² q(t) with q quadratic: its roots in (0, T), ascending, in closed form. −1 when
// T is not a double root of Ż to rounding (then the caller isolates the quartic's roots).
int RestQuadraticRoots(const Trajectory& traj, double* out) {
  const double T = traj.duration();
  const double d[5] = {traj.c(2, 1), 2.0 * traj.c(2, 2), 3.0 * traj.c(2, 3), 4.0 * traj.c(2, 4), 5.0 * traj.c(2, 5)};
  double scale = 0.0, tk = 1.0;
  for (int k = 0; k < 5; ++k, tk *= T) scale += std::fabs(d[k]) * tk;
  // Two synthetic divisions by (t − T); their remainders are Ż(T) and Z̈(T).
  double a[4], b[3];
  a[3] = d[4];
  for (int k = 2; k >= 0; --k) a[k] = d[k + 1] + T * a[k + 1];
  const double rem1 = d[0] + T * a[0];
  b[2] = a[3];
  for (int k = 1; k >= 0; --k) b[k] = a[k + 1] + T * b[k + 1];
  const double rem2 = a[0] + T * b[0];
  if (!(std::fabs(rem1) <= 1e-9 * scale && std::fabs(rem2) * T <= 1e-9 * scale)) return -1;
  // q(t) = b0 + b1 t + b2 t².
  int n = 0;
  auto keep = [&](double r) {
    if (r > 0.0 && r < T) out[n++] = r;
  };
  if (std::fabs(b[2]) <= 1e-14 * (std::fabs(b[0]) + std::fabs(b[1]) * T)) {
    if (b[1] != 0.0) keep(-b[0] / b[1]);
    return n;
  }
  const double disc = b[1] * b[1] - 4.0 * b[2] * b[0];
  if (disc < 0.0) return 0;
  // The stable pair: no cancellation between −b1 and ±√disc.
  const double qq = -0.5 * (b[1] + std::copysign(std::sqrt(disc), b[1]));
  double r1 = qq / b[2], r2 = qq != 0.0 ? b[0] / qq : r1;
  if (r1 > r2) std::swap(r1, r2);
  keep(r1);
  if (r2 != r1) keep(r2);
  return n;
}

}  // namespace

int DepthSections(const Trajectory& traj, double l, Section* out) {
  const double T = traj.duration();
  double breaks[kMaxSections + 1];
  int nb = 0;
  breaks[nb++] = 0.0;
  // The differences of the depth control points are Ż's Bernstein coefficients (times T/5).
  double Pz[6], dZ[5];
  AxisBezier(traj, 2, 0.0, T, Pz);
  for (int i = 0; i < 5; ++i) dZ[i] = Pz[i + 1] - Pz[i];
  const double tol = bernstein_detail::ZeroLevel(dZ, 4);
  bool up = true, down = true;
  for (int i = 0; i < 5; ++i) {
    up = up && dZ[i] >= -tol;
    down = down && dZ[i] <= tol;
  }
  if (!up && !down) {
    double roots[8];
    int nr = RestQuadraticRoots(traj, roots);
    if (nr < 0) nr = BernsteinRoots(dZ, 4, 0.0, T, roots, 8);
    AddBreaks(roots, nr, T, breaks, &nb);
  }
  breaks[nb++] = T;
  return SectionsFromBreaks(traj, l, breaks, nb, out);
}

int DepthSectionsReference(const Trajectory& traj, double l, Section* out) {
  const double T = traj.duration();
  double breaks[kMaxSections + 1];
  int nb = 0;
  breaks[nb++] = 0.0;
  double roots[Polynomial::kMaxDegree];
  const int nr = traj.Axis(2, 1).RealRootsIn(0.0, T, roots);
  AddBreaks(roots, nr, T, breaks, &nb);
  breaks[nb++] = T;
  return SectionsFromBreaks(traj, l, breaks, nb, out);
}

bool NearestCrossing(const Trajectory& traj, const Pyramid& P, const Section& s, double* t_cross) {
  const double lo = std::min(s.t_shallow, s.t_deep), hi = std::max(s.t_shallow, s.t_deep);
  const bool increasing = s.t_deep >= s.t_shallow;
  double X[6], Y[6], Z[6];
  AxisBezier(traj, 0, lo, hi, X);
  AxisBezier(traj, 1, lo, hi, Y);
  AxisBezier(traj, 2, lo, hi, Z);
  bool found = false;
  double best = s.t_shallow;
  for (int k = 0; k < 4; ++k) {
    const Vec3 n = P.FaceNormal(k);
    double G[6];
    bool inside = true;
    for (int i = 0; i < 6; ++i) {
      G[i] = n.x() * X[i] + n.y() * Y[i] + n.z() * Z[i];
      inside = inside && G[i] >= 0.0;
    }
    if (inside) continue;  // hull: this face is never crossed
    // Only crossings nearer to the deep end than the best so far matter: cut the face's
    // Bernstein form down to that part of the section first.
    double a = lo, b = hi;
    if (found) {
      double L[6], R[6];
      const double tau = (best - lo) / (hi - lo);
      bernstein_detail::Split(G, 5, tau, L, R);
      for (int i = 0; i < 6; ++i) G[i] = increasing ? R[i] : L[i];
      (increasing ? a : b) = best;
    }
    double r;
    if (!BernsteinNearestRoot(G, 5, a, b, increasing, &r)) continue;
    if (increasing ? (r < s.t_deep && r >= best) : (r > s.t_deep && r <= best)) {
      best = r;
      found = true;
    }
  }
  *t_cross = best;
  return found;
}

bool NearestCrossingReference(const Trajectory& traj, const Pyramid& P, const Section& s, double* t_cross) {
  const double lo = std::min(s.t_shallow, s.t_deep), hi = std::max(s.t_shallow, s.t_deep);
  const bool increasing = s.t_deep >= s.t_shallow;
  bool found = false;
  double best = s.t_shallow;
  double roots[Polynomial::kMaxDegree];
  for (int k = 0; k < 4; ++k) {
    const int nr = traj.Dot(P.FaceNormal(k)).RealRootsIn(lo, hi, roots);
    for (int i = 0; i < nr; ++i) {
      const double r = roots[i];
      if (increasing ? (r < s.t_deep && r >= best) : (r > s.t_deep && r <= best)) {
        best = r;
        found = true;
      }
    }
  }
  *t_cross = best;
  return found;
}

bool HullInside(const Trajectory& traj, const Pyramid& P, double a, double b) {
  double X[6], Y[6], Z[6];
  AxisBezier(traj, 0, a, b, X);
  AxisBezier(traj, 1, a, b, Y);
  AxisBezier(traj, 2, a, b, Z);
  bool inside = true;
  for (int i = 0; i < 6; ++i) {
    inside = inside && X[i] >= P.left * Z[i] && X[i] <= P.right * Z[i] && Y[i] >= P.top * Z[i] &&
             Y[i] <= P.bottom * Z[i];
  }
  return inside;
}

}  // namespace collision_detail

namespace {

using collision_detail::Section;

// The RAPPIDS loop of the header, over any pyramid source with Find(p) → const Pyramid*.
// Whether the depth increases into t = T (the last Bernstein difference of Z that is not within
// rounding of zero is positive): then T is the deep end of the last section, the first point
// the loop below looks up.
bool DeepensIntoEnd(const double* Pz) {
  double d[5];
  for (int i = 0; i < 5; ++i) d[i] = Pz[i + 1] - Pz[i];
  const double tol = bernstein_detail::ZeroLevel(d, 4);
  for (int i = 4; i >= 0; --i) {
    if (d[i] > tol) return true;
    if (d[i] < -tol) return false;
  }
  return false;
}

// The RAPPIDS loop of the header, over any pyramid source with Find(p) → const Pyramid*.
template <bool kReference, typename Source>
bool RunCheck(const Trajectory& traj, double l, int max_steps, Source& source) {
  using namespace collision_detail;
  const double T = traj.duration();
  // Most colliding candidates end where no pyramid can be: look there first, before any root.
  // A point at depth ≥ l in no pyramid rejects whatever the loop would do; and when the depth
  // rises into T, the end point is the loop's own first lookup, done early. Neither changes a
  // verdict.
  const Pyramid* first = nullptr;
  {
    double Pz[6];
    AxisBezier(traj, 2, 0.0, T, Pz);
    if (Pz[5] >= l) {
      const Vec3 p_end = traj.Position(T);
      if (!source.MayContain(p_end)) return false;
      if (DeepensIntoEnd(Pz)) {
        first = source.Find(p_end);
        if (first == nullptr) return false;
      }
    }
  }
  Section stack[kMaxSections];
  int n = kReference ? DepthSectionsReference(traj, l, stack) : DepthSections(traj, l, stack);
  // A few more points that every accepted trajectory must have in some pyramid: each section's
  // shallow end (usually where the trajectory reaches depth l) and its middle. Rejecting here
  // skips the roots for most trajectories that leave the field-of-view window, and again
  // changes no verdict.
  for (int i = 0; i < n; ++i) {
    if (!source.MayContain(traj.Position(stack[i].t_shallow)) ||
        !source.MayContain(traj.Position(0.5 * (stack[i].t_shallow + stack[i].t_deep))))
      return false;
  }
  int steps = 0;
  while (n > 0) {
    const Section s = stack[--n];
    if (++steps > max_steps) return false;
    const Pyramid* P = (first != nullptr && s.t_deep == T) ? first : source.Find(traj.Position(s.t_deep));
    first = nullptr;
    if (P == nullptr) return false;
    double t_cross;
    if (!(kReference ? NearestCrossingReference(traj, *P, s, &t_cross) : NearestCrossing(traj, *P, s, &t_cross)))
      continue;
    stack[n++] = Section{s.t_shallow, t_cross};
  }
  return true;
}

struct FixedSource {
  const std::vector<Pyramid>& pyramids;
  bool MayContain(const Vec3& p) const {
    for (const auto& P : pyramids)
      if (P.Contains(p)) return true;
    return false;
  }
  const Pyramid* Find(const Vec3& p) const {
    for (const auto& P : pyramids)
      if (P.ContainsWithBuffer(p)) return &P;
    return nullptr;
  }
};

}  // namespace

bool CheckAgainst(const Trajectory& traj_C, const std::vector<Pyramid>& pyramids, double min_check_depth,
                  int max_steps, bool reference) {
  FixedSource source{pyramids};
  return reference ? RunCheck<true>(traj_C, min_check_depth, max_steps, source)
                   : RunCheck<false>(traj_C, min_check_depth, max_steps, source);
}

// The pyramid source of one PyramidSet::Check: published pyramids, then this check's own.
class PyramidSet::Lookup {
 public:
  Lookup(PyramidSet* set, std::uint64_t tag, CollisionVerdict* verdict)
      : set_(set), tag_(tag), verdict_(verdict), published_(set->count_.load(std::memory_order_acquire)) {}

  bool MayContain(const Vec3& p) const { return set_->builder_.MayContain(p); }

  const Pyramid* Find(const Vec3& p) {
    const Pyramid* slots = set_->slots_.get();
    for (int i = 0; i < published_; ++i)
      if (slots[i].ContainsWithBuffer(p)) return &slots[i];
    // Pyramids published by other threads since this check began (kImmediate).
    if (set_->config_.publish == PublishMode::kImmediate) {
      const int now = set_->count_.load(std::memory_order_acquire);
      for (int i = published_; i < now; ++i)
        if (slots[i].ContainsWithBuffer(p)) return &slots[i];
      published_ = now;
    }
    for (int i = 0; i < n_own_; ++i)
      if (own_[i].ContainsWithBuffer(p)) return &own_[i];
    return Build(p);
  }

 private:
  static constexpr int kOwn = 16;

  const Pyramid* Build(const Vec3& p) {
    const CollisionConfig& cfg = set_->config_;
    if (published_ >= cfg.max_pyramids) return nullptr;
    const double budget_ns = cfg.max_build_seconds * 1e9;
    if (static_cast<double>(set_->build_ns_.load(std::memory_order_relaxed)) >= budget_ns) return nullptr;
    Pyramid P;
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = set_->builder_.Build(p, &P);
    const std::int64_t ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
    set_->build_ns_.fetch_add(ns, std::memory_order_relaxed);
    set_->attempts_.fetch_add(1, std::memory_order_relaxed);
    verdict_->build_ns += ns;
    ++verdict_->build_attempts;
    if (!ok) return nullptr;
    ++verdict_->pyramids_built;
    if (cfg.publish == PublishMode::kImmediate) {
      std::lock_guard<std::mutex> lock(set_->mutex_);
      const int idx = set_->count_.load(std::memory_order_relaxed);
      if (idx < cfg.max_pyramids) {
        set_->slots_[static_cast<std::size_t>(idx)] = P;
        set_->count_.store(idx + 1, std::memory_order_release);
        return &set_->slots_[static_cast<std::size_t>(idx)];
      }
    } else {
      std::lock_guard<std::mutex> lock(set_->mutex_);
      set_->staged_.push_back(Staged{tag_, order_++, P});
    }
    // Full (kImmediate) or not yet published (kDeferred): this check keeps its own copy.
    if (n_own_ == kOwn) return nullptr;
    own_[n_own_] = P;
    return &own_[n_own_++];
  }

  PyramidSet* set_;
  std::uint64_t tag_;
  CollisionVerdict* verdict_;
  int published_;
  int order_ = 0;
  int n_own_ = 0;
  Pyramid own_[kOwn];
};

PyramidSet::PyramidSet(const DepthImage& depth, const Camera& camera, const CollisionConfig& config)
    : builder_(depth, camera, config.pyramid),
      config_(config),
      slots_(new Pyramid[static_cast<std::size_t>(std::max(config.max_pyramids, 0))]) {
  config_.max_pyramids = std::max(config_.max_pyramids, 0);
}

void PyramidSet::SetCameraPose(const Mat3& R_WC, const Vec3& t_WC) {
  R_CW_ = R_WC.transpose();
  t_WC_ = t_WC;
}

CollisionVerdict PyramidSet::Check(const Trajectory& traj_C, std::uint64_t tag) {
  CollisionVerdict verdict;
  Lookup lookup(this, tag, &verdict);
  verdict.free = RunCheck<false>(traj_C, config_.pyramid.min_check_depth, config_.max_steps, lookup);
  return verdict;
}

CollisionVerdict PyramidSet::CheckWorld(const Trajectory& traj_W, std::uint64_t tag) {
  return Check(traj_W.Transformed(R_CW_, t_WC_), tag);
}

void PyramidSet::Publish() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::sort(staged_.begin(), staged_.end(), [](const Staged& a, const Staged& b) {
    return a.tag != b.tag ? a.tag < b.tag : a.order < b.order;
  });
  int n = count_.load(std::memory_order_relaxed);
  for (const Staged& s : staged_) {
    if (n >= config_.max_pyramids) break;
    slots_[static_cast<std::size_t>(n++)] = s.pyramid;
  }
  count_.store(n, std::memory_order_release);
  staged_.clear();
}

}  // namespace paplan::core
