// The skin's mask operations (src/skin/mask_ops.cpp) vs ITK's filters (bench/itk_mask_ops.cpp), on the sample CT's real masks, in
// one run (docs/benchmarks.md, "ITK where ITK has it").
//   build/bin/facereg_benchmarks --benchmark_filter=MaskOps_
#include <benchmark/benchmark.h>

#include <string>

#include "facereg/evaluate/evaluate.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"
#include "itk_mask_ops.hpp"

namespace {

using namespace facereg;
using namespace facereg::detail;

// The sample's masks at the automatic skin level: above the level; the head (largest piece,
// cavities filled); the largest piece alone (the input of the cavity fill).
struct Masks {
  Volume ct;
  Mask above, head, not_head, largest;
  Spacing3 spacing{};
};

const Masks& masks() {
  static const Masks* m = [] {
    auto* r = new Masks;
    r->ct = read_volume(std::string(FACEREG_SOURCE_DIR) + "/data/sample/ct.nrrd");
    const double iso = auto_skin_iso_hu(r->ct);
    r->spacing = {r->ct.spacing.x(), r->ct.spacing.y(), r->ct.spacing.z()};
    r->above.resize(r->ct.voxel_count());
    for (size_t i = 0; i < r->above.size(); ++i) r->above[i] = r->ct.values[i] > iso;
    r->head = head_mask(r->ct, static_cast<float>(iso));
    r->not_head.resize(r->head.size());
    for (size_t i = 0; i < r->head.size(); ++i) r->not_head[i] = !r->head[i];
    r->largest = r->above;
    keep_largest_component(r->largest, r->ct.size);
    return r;
  }();
  return *m;
}

// Distance to the head (the opening's regrowth) and to the air (the erosion, the TRE targets).
void MaskOps_DistanceToHead_Ours(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) benchmark::DoNotOptimize(squared_distance_to(m.head, m.ct.size, m.spacing).data());
}
void MaskOps_DistanceToHead_ItkMaurer(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) benchmark::DoNotOptimize(itk_variant::squared_distance_to(m.head, m.ct.size, m.spacing).data());
}
void MaskOps_DistanceToAir_Ours(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) benchmark::DoNotOptimize(squared_distance_to(m.not_head, m.ct.size, m.spacing).data());
}
void MaskOps_DistanceToAir_ItkMaurer(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) benchmark::DoNotOptimize(itk_variant::squared_distance_to(m.not_head, m.ct.size, m.spacing).data());
}

void MaskOps_LargestComponent_Ours(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) {
    Mask x = m.above;
    benchmark::DoNotOptimize(keep_largest_component(x, m.ct.size));
  }
}
void MaskOps_LargestComponent_ItkKeepNObjects(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) {
    Mask x = m.above;
    benchmark::DoNotOptimize(itk_variant::keep_largest_component(x, m.ct.size));
  }
}

// The pieces above the level that hold a voxel off the head (headrest, table): dropped whole.
void MaskOps_DropReaching_Ours(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) {
    Mask x = m.above;
    drop_components_reaching(x, m.ct.size, m.not_head);
    benchmark::DoNotOptimize(x.data());
  }
}
void MaskOps_DropReaching_ItkReconstruction(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) {
    Mask x = m.above;
    itk_variant::drop_components_reaching(x, m.ct.size, m.not_head);
    benchmark::DoNotOptimize(x.data());
  }
}

void MaskOps_FillCavities_Ours(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) {
    Mask x = m.largest;
    fill_enclosed(x, m.ct.size);
    benchmark::DoNotOptimize(x.data());
  }
}
void MaskOps_FillCavities_ItkFillhole(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) {
    Mask x = m.largest;
    itk_variant::fill_enclosed(x, m.ct.size);
    benchmark::DoNotOptimize(x.data());
  }
}
void MaskOps_FillSliceHoles_Ours(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) {
    Mask x = m.largest;
    fill_slice_holes(x, m.ct.size, 2);
    benchmark::DoNotOptimize(x.data());
  }
}
void MaskOps_FillSliceHoles_ItkSliceBySliceFillhole(benchmark::State& state) {
  const Masks& m = masks();
  for (auto _ : state) {
    Mask x = m.largest;
    itk_variant::fill_slice_holes(x, m.ct.size, 2);
    benchmark::DoNotOptimize(x.data());
  }
}

BENCHMARK(MaskOps_DistanceToHead_Ours)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MaskOps_DistanceToHead_ItkMaurer)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MaskOps_DistanceToAir_Ours)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MaskOps_DistanceToAir_ItkMaurer)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MaskOps_LargestComponent_Ours)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MaskOps_LargestComponent_ItkKeepNObjects)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MaskOps_DropReaching_Ours)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MaskOps_DropReaching_ItkReconstruction)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MaskOps_FillCavities_Ours)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MaskOps_FillCavities_ItkFillhole)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MaskOps_FillSliceHoles_Ours)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MaskOps_FillSliceHoles_ItkSliceBySliceFillhole)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace
