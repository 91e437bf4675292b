// PerceptionEngine: evaluates the perception cost c_perc (SPEC §6) of a CandidateBatch
// (SPEC §8) with one backend, picked once when the engine is built (STYLE "Kernels").
//
// Backends:
// - kScalar: the float64 reference (perception_reference.h), the oracle. Per candidate it
//   samples with core::EvaluateFlat and evaluates PerceptionCostReference.
// - kSimd: float32 Highway kernels (perception_simd.h), the best of AVX-512 / AVX2+FMA / SSE4 /
//   portable code that the CPU supports, chosen once at construction. Always built.
// - kCuda: the same kernel contract on an NVIDIA GPU, built when nvcc is found
//   (PAPLAN_WITH_CUDA) and available only when a device is present.
// Accuracy contract: c_perc of kSimd/kCuda within 1e-4 relative of kScalar, identical visible
// counts and degenerate flags, except for features within float rounding of a visibility
// boundary (the image border, z_min, z_max), which float32 and float64 may classify differently.
//
// Units: c_perc and pos_std in metres, sample times in seconds, features in the world frame.
// An engine is not thread-safe (it owns its scratch buffers): use one per thread.
#pragma once

#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "paplan/core/camera.h"
#include "paplan/core/candidate_batch.h"
#include "paplan/core/config.h"
#include "paplan/core/status.h"
#include "paplan/kernels/perception_reference.h"

namespace paplan::kernels {

enum class Backend { kScalar, kSimd, kCuda };

const char* ToString(Backend backend);
// "scalar", "simd" or "cuda"; the error names the value.
core::Expected<Backend> ParseBackend(std::string_view name);
// Ok when the backend was built and can run here; otherwise Unavailable, saying why (e.g.
// "cuda: no CUDA device found" or "cuda: not built (nvcc was not found at configure time)").
core::Status CheckBackend(Backend backend);
// kCuda when it is available, else kSimd.
Backend FastestBackend();

// Per-sample results, for `paplan cost` and tests: the samples of lane i are
// samples[first[i] .. first[i + 1]); lanes that were not evaluated have none.
struct PerceptionDetail {
  std::vector<int> first;
  std::vector<SampleCost> samples;
};

// An exact early exit inside the perception cost (docs/scheduler.md, "Cutting the perception
// cost short"). Every sample's term of c_perc is ≥ 0 (SPEC §6), so after the first j of a
// lane's N samples the partial sum over 3N is a lower bound of c_perc, and float64 addition of
// non-negative terms in the same order never decreases, so the bound is exact in floating
// point too. A lane whose TotalCost(k_perc, bound, c_speed) exceeds c_max cannot win: the
// engine stops it there and marks it kPerceptionCut (SPEC §7's pruning, carried into the cost, and
// counted as pruned), with
// c_perc the bound reached. A degenerate sample ends its lane at once (c_perc = +∞ either way).
struct CostCut {
  double k_perc = 0.0;
  double c_max = std::numeric_limits<double>::infinity();
};

class PerceptionEngine {
 public:
  virtual ~PerceptionEngine() = default;

  virtual Backend backend() const = 0;
  // E.g. "scalar (float64 reference)", "simd (AVX3, 16 float lanes)", "cuda (NVIDIA H100)".
  virtual std::string description() const = 0;

  // The frame's camera (validated), perception settings and features (world frame). The engine
  // copies what it needs (float32 tables, device buffers); call again when any of them change.
  virtual core::Status SetScene(const core::Camera& camera, const core::PerceptionConfig& perception,
                                const std::vector<core::Vec3>& features) = 0;

  // Evaluates lanes[0 .. count) of the batch (real lanes, ascending): writes c_perc and, when
  // any sampled pose is degenerate, sets the stage to kPerceptionDegenerate with c_perc = +∞.
  // Other stages are left as they are: perception is the last stage (SPEC §7), and the
  // scheduler marks a lane kEvaluated once it has c_tot. Fails only on set-up or device errors
  // (no scene, a CUDA failure); a degenerate candidate is data, not an error.
  // With a cut (and no detail), a lane may end early as kPerceptionCut (CostCut); the float32 backends
  // on the CPU cut, the others evaluate every lane to the end, which is also exact.
  virtual core::Status Evaluate(core::CandidateBatch* batch, const int* lanes, int count,
                                PerceptionDetail* detail = nullptr, const CostCut* cut = nullptr) = 0;
  // The same for every real lane whose stage is kPending.
  core::Status EvaluatePending(core::CandidateBatch* batch, PerceptionDetail* detail = nullptr);
};

// An engine of the given backend, or the Status of CheckBackend when it is missing.
core::Expected<std::unique_ptr<PerceptionEngine>> MakePerceptionEngine(Backend backend);

}  // namespace paplan::kernels
