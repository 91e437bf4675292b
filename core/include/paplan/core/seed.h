// Seeds derived from seeds: every random draw of the planner and the simulator follows from one
// seed through these, so a seed fixes a whole flight.
#pragma once

#include <cstdint>

namespace paplan::core {

// SplitMix64's finaliser: a bijective 64-bit mix, good enough to decorrelate counters.
inline std::uint64_t Mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// A seed derived from a parent seed and a stream index (run i, frame k, ...).
inline std::uint64_t DeriveSeed(std::uint64_t seed, std::uint64_t stream) {
  return Mix64(seed ^ Mix64(stream + 0x632BE59BD9B4E019ull));
}

}  // namespace paplan::core
