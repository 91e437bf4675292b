#!/usr/bin/env bash
# One-shot GPU check of the cuda perception backend, for a machine with an NVIDIA GPU:
# builds with CUDA required, runs the CUDA equivalence tests against the float64 reference and
# the engine benchmark (Simd and Cuda in the same run). Writes everything to ${OUT:-/tmp}/cuda_check.
# Usage: bench/cuda_check.sh [cuda-architectures, default: native]
set -euo pipefail
arch=${1:-native}
src=$(cd "$(dirname "$0")/.." && pwd)
out=${OUT:-/tmp}/cuda_check
build=${BUILD:-$src/build-cuda}
mkdir -p "$out"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee "$out/gpu.txt"
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release -DPAPLAN_WITH_CUDA=ON \
  -DCMAKE_CUDA_ARCHITECTURES="$arch" > "$out/configure.txt" 2>&1
cmake --build "$build" -j"$(nproc)" --target perception_engine_test cost_command_test paplan_bench \
  > "$out/build.txt" 2>&1
"$build/test/perception_engine_test" --gtest_filter='*cuda*' 2>&1 | tee "$out/equivalence.txt" | tail -5
"$build/test/cost_command_test" 2>&1 | tail -3 | tee "$out/cost_command.txt"
"$build/bench/paplan_bench" --benchmark_filter='PerceptionCost_(Simd|Cuda)/features:(150|1000)/samples:(15|60)' \
  --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  --benchmark_out="$out/bench.json" --benchmark_out_format=json 2>&1 | tee "$out/bench.txt" | grep median
