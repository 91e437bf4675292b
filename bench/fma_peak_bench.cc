// The measured fp32 FMA peak of one core (docs/kernels.md): a loop of independent FMAs on the
// best Highway target, so that the perception kernel's rate can be read against the machine.
#include <benchmark/benchmark.h>

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "fma_peak_bench.cc"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace paplan_bench {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// 12 independent chains: enough to cover FMA latency × pipes on AVX2 and AVX-512 machines.
float FmaLoop(long long iters, float seed) {
  const hn::ScalableTag<float> d;
  using V = hn::Vec<decltype(d)>;
  V a[12];
  for (int i = 0; i < 12; ++i) a[i] = hn::Set(d, seed + static_cast<float>(i));
  const V m = hn::Set(d, 0.9999999f), c = hn::Set(d, 1e-7f);
  for (long long it = 0; it < iters; ++it)
    for (V& x : a) x = hn::MulAdd(x, m, c);
  V s = a[0];
  for (int i = 1; i < 12; ++i) s = hn::Add(s, a[i]);
  return hn::GetLane(s);
}

long long FloatLanes() { return static_cast<long long>(hn::Lanes(hn::ScalableTag<float>())); }
const char* Target() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace paplan_bench
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace paplan_bench {
HWY_EXPORT(FmaLoop);
HWY_EXPORT(FloatLanes);
HWY_EXPORT(Target);

void BM_FmaPeak_Fp32(benchmark::State& state) {
  constexpr long long kIters = 1 << 18;
  const long long lanes = HWY_DYNAMIC_DISPATCH(FloatLanes)();
  float seed = 1.0f;
  for (auto _ : state) {
    const float r = HWY_DYNAMIC_DISPATCH(FmaLoop)(kIters, seed);
    benchmark::DoNotOptimize(r);
    seed += 1e-3f;
  }
  // 2 flops per FMA lane.
  state.counters["FLOP/s"] = benchmark::Counter(static_cast<double>(state.iterations()) * kIters * 12.0 *
                                                    static_cast<double>(lanes) * 2.0,
                                                benchmark::Counter::kIsRate);
  state.SetLabel(HWY_DYNAMIC_DISPATCH(Target)());
}
BENCHMARK(BM_FmaPeak_Fp32);

}  // namespace paplan_bench
#endif  // HWY_ONCE
