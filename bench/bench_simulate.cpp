// The D415 simulator: one 640x480 frame of the sample CT's skin (data/sample/ct.nrrd), split
// into the noise-free scene (render + invalid masks) and the per-frame sensor model.
#include <benchmark/benchmark.h>

#include "facereg/capture/stillness.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"

namespace {

const facereg::Mesh& skin() {
  static const facereg::Mesh mesh = facereg::extract_skin(facereg::read_volume(std::string(FACEREG_SOURCE_DIR) + "/data/sample/ct.nrrd"));
  return mesh;
}

// What `facereg simulate` does per capture once the skin exists: scene + one frame.
void BM_SimulateFrame640x480(benchmark::State& state) {
  facereg::SimulateOptions o;
  o.tube = state.range(0) != 0;
  skin();  // the CT read and skin extraction are not part of a frame
  for (auto _ : state) benchmark::DoNotOptimize(facereg::simulate(skin(), o));
  state.counters["triangles"] = static_cast<double>(skin().triangles.size());
}
BENCHMARK(BM_SimulateFrame640x480)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_SimulateScene640x480(benchmark::State& state) {
  const facereg::SimulateOptions o;
  skin();
  for (auto _ : state) benchmark::DoNotOptimize(facereg::render_scene(skin(), o));
}
BENCHMARK(BM_SimulateScene640x480)->Unit(benchmark::kMillisecond);

void BM_SimulateSensorFrame640x480(benchmark::State& state) {
  const facereg::SimulateOptions o;
  const facereg::SimulatedScene scene = facereg::render_scene(skin(), o);
  int frame = 0;
  for (auto _ : state) benchmark::DoNotOptimize(facereg::simulate_frame(scene, o, frame++));
}
BENCHMARK(BM_SimulateSensorFrame640x480)->Unit(benchmark::kMillisecond);

// What `register --frames N` and register_frames add per capture before registering: fusing N
// 640x480 frames (per-pixel mean near the median, a finer depth unit).
void BM_FuseFrames640x480(benchmark::State& state) {
  facereg::SimulateOptions o;
  o.frames = static_cast<int>(state.range(0));
  const facereg::Simulation sim = facereg::simulate(skin(), o);
  for (auto _ : state) benchmark::DoNotOptimize(facereg::fuse_frames(sim.frames));
}
BENCHMARK(BM_FuseFrames640x480)->Arg(3)->Arg(5)->Arg(10)->Unit(benchmark::kMillisecond);

// What `register`'s default adds before fusing N frames: the stillness check of frames 1..N-1
// against frame 0 (load_still_capture; frame 0's samples and normals once).
void BM_StillnessCheck640x480(benchmark::State& state) {
  facereg::SimulateOptions o;
  o.frames = static_cast<int>(state.range(0));
  o.noise = 2.0;
  const facereg::Simulation sim = facereg::simulate(skin(), o);
  for (auto _ : state) {
    const facereg::StillnessCheck check(sim.frames[0]);
    for (size_t f = 1; f < sim.frames.size(); ++f) benchmark::DoNotOptimize(check.check(sim.frames[f]));
  }
}
BENCHMARK(BM_StillnessCheck640x480)->Arg(5)->Arg(10)->Unit(benchmark::kMillisecond);

}  // namespace
