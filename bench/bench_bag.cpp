// Reading a RealSense .bag frame: LZ4 chunks decompressed, depth and colour decoded, depth
// aligned to colour. The recording is the simulator's (simulate --bag defaults): the sample
// CT's face at 500 mm, depth 1280x720 (fx 1004.7 px), colour 1280x720 (fx 922 px), 2 frames.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "facereg/capture/bag.hpp"
#include "facereg/simulate/bag_sim.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"

namespace {

const std::string& sample_bag() {
  static const std::string path = [] {
    const std::string p = (std::filesystem::temp_directory_path() / "facereg_bench_sample.bag").string();
    const facereg::Mesh skin = facereg::extract_skin(facereg::read_volume(std::string(FACEREG_SOURCE_DIR) + "/data/sample/ct.nrrd"));
    facereg::SimulateOptions so;
    so.width = 1280;
    so.height = 720;
    so.frames = 2;
    facereg::write_simulated_bag(p, skin, so);
    return p;
  }();
  return path;
}

// One frame from an open recording: what register / convert pay per frame.
void BM_BagReadAlignFrame1280x720(benchmark::State& state) {
  const facereg::BagReader bag(sample_bag());
  int f = 0;
  for (auto _ : state) benchmark::DoNotOptimize(bag.read(f++ % bag.frames()));
}
BENCHMARK(BM_BagReadAlignFrame1280x720)->Unit(benchmark::kMillisecond);

// Opening the recording too (index, camera_info, tf, the aligner's per-pixel rays) + one frame.
void BM_BagOpenReadAlign1280x720(benchmark::State& state) {
  const std::string& path = sample_bag();
  for (auto _ : state) benchmark::DoNotOptimize(facereg::BagReader(path).read(0));
}
BENCHMARK(BM_BagOpenReadAlign1280x720)->Unit(benchmark::kMillisecond);

// The alignment alone (z-buffer splat of 1280x720 depth into 1280x720 colour).
void BM_AlignDepth1280x720(benchmark::State& state) {
  const facereg::BagReader bag(sample_bag());
  const facereg::BagInfo& i = bag.info();
  const facereg::DepthAligner aligner(i.depth_camera, i.color_camera, i.depth_to_color);
  const facereg::Image<uint16_t> raw = bag.raw_depth(0);
  for (auto _ : state) benchmark::DoNotOptimize(aligner.align(raw, i.depth_units));
}
BENCHMARK(BM_AlignDepth1280x720)->Unit(benchmark::kMillisecond);

}  // namespace
