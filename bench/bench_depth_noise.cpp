// The capture's own depth-noise estimate (capture/depth_noise.hpp), which register_capture runs
// once per capture: a frontal 500 mm capture of the sample CT, bare and in the operating room.
#include <benchmark/benchmark.h>

#include "bench_sample.hpp"
#include "facereg/capture/depth_noise.hpp"
#include "facereg/simulate/simulate.hpp"

namespace {

// The sample CT's skin, prepared once with the other benchmarks' sample.
const facereg::Mesh& skin() { return facereg::benchdata::sample().skin; }

void BM_EstimateDepthNoise640x480(benchmark::State& state) {
  facereg::SimulateOptions o;
  o.seed = 1;
  o.tube = o.tape = o.eye_pads = state.range(0) != 0;
  if (state.range(0)) o.drape = facereg::DrapeEdge::kChin;
  const facereg::Capture capture = facereg::simulate(skin(), o).frames[0];
  facereg::DepthNoiseEstimate e;
  for (auto _ : state) benchmark::DoNotOptimize(e = facereg::estimate_depth_noise(capture));
  state.counters["windows"] = e.windows;
}
BENCHMARK(BM_EstimateDepthNoise640x480)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
