// skin.ply written and read back: facereg::write_ply/read_ply vs VTK's vtkPLYWriter/vtkPLYReader
// (bench/vtk_ply_io.cpp), one run (docs/benchmarks.md, "ITK where ITK has it").
//   build/bin/facereg_benchmarks --benchmark_filter=MeshIo_
#include <benchmark/benchmark.h>

#include <string>

#include "facereg/skin/mesh_io.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"
#include "vtk_ply_io.hpp"

namespace {

using namespace facereg;

const Mesh& skin() {
  static const Mesh m = extract_skin(read_volume(std::string(FACEREG_SOURCE_DIR) + "/data/sample/ct.nrrd"));
  return m;
}
const std::string kPath = "/tmp/facereg_bench_mesh_io.ply";

void MeshIo_WritePly_Ours(benchmark::State& state) {
  skin();
  for (auto _ : state) write_ply(skin(), kPath);
}
void MeshIo_WritePly_Vtk(benchmark::State& state) {
  skin();
  for (auto _ : state) vtk_variant::write_ply(skin(), kPath);
}
void MeshIo_ReadPly_Ours(benchmark::State& state) {
  write_ply(skin(), kPath);
  for (auto _ : state) benchmark::DoNotOptimize(read_ply(kPath).triangles.data());
}
void MeshIo_ReadPly_Vtk(benchmark::State& state) {
  write_ply(skin(), kPath);
  for (auto _ : state) benchmark::DoNotOptimize(vtk_variant::read_ply(kPath).triangles.data());
}

BENCHMARK(MeshIo_WritePly_Ours)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MeshIo_WritePly_Vtk)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MeshIo_ReadPly_Ours)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(MeshIo_ReadPly_Vtk)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace
