// Seeded random numbers for the simulator, reproducible on every standard library.
//
// std::normal_distribution and std::uniform_real_distribution are implementation-defined, so
// the same seed would give other noise with another libstdc++/libc++. These helpers map the raw
// std::mt19937_64 output (which the standard pins down) to doubles themselves.
// Counter-based noise (Hash, HashUniform) gives every pixel of a depth frame its own stream,
// so a frame rendered on any number of threads is bit-identical.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Core>

#include "paplan/core/seed.h"

namespace paplan::sim {

using Rng = std::mt19937_64;

using core::DeriveSeed;
using core::Mix64;

// [0, 1) with 53 random bits.
inline double ToUnit(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

inline double Uniform01(Rng& rng) { return ToUnit(rng()); }
inline double Uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * Uniform01(rng); }

// A standard normal from two uniforms (Box–Muller; 1 − u keeps the log finite).
inline double NormalFromUniforms(double u1, double u2) {
  return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * M_PI * u2);
}
inline double Normal(Rng& rng) {
  const double u1 = Uniform01(rng);
  return NormalFromUniforms(u1, Uniform01(rng));
}
inline Eigen::Vector2d Normal2(Rng& rng) {
  const double r = std::sqrt(-2.0 * std::log(1.0 - Uniform01(rng)));
  const double a = 2.0 * M_PI * Uniform01(rng);
  return Eigen::Vector2d(r * std::cos(a), r * std::sin(a));
}
inline Eigen::Vector3d Normal3(Rng& rng) {
  const double x = Normal(rng), y = Normal(rng);
  return Eigen::Vector3d(x, y, Normal(rng));
}

// The k-th uniform of the counter stream `key`: for per-pixel noise.
inline double HashUniform(std::uint64_t key, std::uint64_t k) { return ToUnit(Mix64(key * 4 + k)); }

}  // namespace paplan::sim
