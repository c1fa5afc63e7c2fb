// The landmark-free surface search (coarse/surface_search.hpp) on a capture dlib cannot read
// (yaw 50 deg), on 1 and 2 screening/polishing threads; the whole register_capture there, and on
// intubated captures (the occluders removed first).
#include <benchmark/benchmark.h>

#include <string>

#include "bench_sample.hpp"

namespace facereg::benchdata {
namespace {

struct Turned {
  Capture capture;
  std::vector<Vec3> points;  // every valid depth point, camera mm
};

const Turned& turned() {
  static const Turned t = [] {
    SimulateOptions so;
    so.yaw_deg = 50;
    so.distance_mm = 550;
    so.seed = 5;
    Turned r;
    r.capture = simulate(sample().skin, so).frames.front();
    r.points = depth_points(r.capture);
    return r;
  }();
  return t;
}

// /1, /2: threads; as register_capture runs it, the turns' CT side read from the model
// (CtModel::search_turns). BM_SurfaceSearchTurnsDerived: each turn's CT side derived again.
void search_repeatedly(benchmark::State& state, bool prepared) {
  const Sample& s = sample();
  const Turned& t = turned();
  SurfaceSearchOptions o;
  o.threads = static_cast<int>(state.range(0));
  if (prepared) o.turns = s.model.search_turns.get();
  double score = 0;
  for (auto _ : state) {
    const SurfaceSearchResult r = surface_search(s.model.target, s.model.region.frame, t.points, o);
    score = r.score;
    benchmark::DoNotOptimize(r);
  }
  state.counters["score"] = score;
}
void BM_SurfaceSearch(benchmark::State& state) { search_repeatedly(state, true); }
BENCHMARK(BM_SurfaceSearch)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
void BM_SurfaceSearchTurnsDerived(benchmark::State& state) { search_repeatedly(state, false); }
BENCHMARK(BM_SurfaceSearchTurnsDerived)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The search's starts alone, on one thread: the capture's head and fronts, the 165 turns' fronts
// (/1 read from the model, /0 derived afresh) and a token round (10 points, 1 ICP iteration). /2
// reads them from the model as /1 does, its target without its key (FineTarget::key = 0): the
// search then hashes the target's points and normals to check the cache, as every search did
// before the key was kept with the target.
void BM_SurfaceSearchStarts(benchmark::State& state) {
  const Sample& s = sample();
  const Turned& t = turned();
  SurfaceSearchOptions o;
  o.threads = 1;
  o.rounds = {{10, 1, 1}};
  if (state.range(0)) o.turns = s.model.search_turns.get();
  FineTarget target = s.model.target;
  if (state.range(0) == 2) target.key = 0;
  for (auto _ : state) benchmark::DoNotOptimize(surface_search(target, s.model.region.frame, t.points, o));
}
BENCHMARK(BM_SurfaceSearchStarts)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The key itself (fine_target_key: FNV-1a over the target's points and normals), what /2 above
// pays per search and make_fine_target once.
void BM_FineTargetKey(benchmark::State& state) {
  const Sample& s = sample();
  for (auto _ : state) benchmark::DoNotOptimize(fine_target_key(s.model.target));
}
BENCHMARK(BM_FineTargetKey)->Unit(benchmark::kMicrosecond)->UseRealTime();

// What the model's preparation pays for that (make_ct_model), on 1 and 2 threads.
void BM_PrepareSurfaceSearchTurns(benchmark::State& state) {
  const Sample& s = sample();
  SurfaceSearchOptions o;
  o.threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(prepare_surface_search_turns(s.model.target, s.model.region.frame, o));
}
BENCHMARK(BM_PrepareSurfaceSearchTurns)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RegisterTurnedCapture(benchmark::State& state) {
  const Sample& s = sample();
  const Turned& t = turned();
  bool ok = false;
  for (auto _ : state) {
    const Registration r = register_capture(s.model, t.capture, s.detector);
    ok = r.ok;
    benchmark::DoNotOptimize(r);
  }
  state.counters["ok"] = ok;
}
BENCHMARK(BM_RegisterTurnedCapture)->Unit(benchmark::kMillisecond)->UseRealTime();

// register_capture on `cap`, timed; whether it registered, and by which path, reported.
void register_repeatedly(benchmark::State& state, const Capture& cap) {
  const Sample& s = sample();
  bool ok = false;
  std::string path;
  for (auto _ : state) {
    const Registration r = register_capture(s.model, cap, s.detector);
    ok = r.ok;
    path = r.camera_landmarks.path;
    benchmark::DoNotOptimize(r);
  }
  state.counters["ok"] = ok;
  state.SetLabel(path);
}

// Intubated: /0 frontal at 500 mm (the landmark path), /1 turned 40 deg, pitch -10, 650 mm (no
// face found: the occluders removed, then the surface search), /2 turned 55 deg at 500 mm (the
// search path; its starts used to land on the tube's hose), /3 as /2 at 2x the D415 noise.
void BM_RegisterOccludedCapture(benchmark::State& state) {
  const Sample& s = sample();
  SimulateOptions so;
  so.tube = true;
  so.seed = 5;
  if (state.range(0) == 1) {
    so.yaw_deg = 40;
    so.pitch_deg = -10;
    so.distance_mm = 650;
  } else if (state.range(0) >= 2) {
    so.yaw_deg = 55;
    so.distance_mm = 500;
    so.noise = state.range(0) == 3 ? 2.0 : 1.0;
  }
  const Capture cap = simulate(s.skin, so).frames.front();
  register_repeatedly(state, cap);
}
BENCHMARK(BM_RegisterOccludedCapture)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();

// The envelope's slow kind (docs/benchmarks.md, "Every path within 0.5 s"): far turned and rolled,
// near, 2x the D415 noise with the envelope's +-30 % noise texture, a tube to the side -- dlib finds
// no face in the colour frame nor in any depth picture, so every detection pass runs in vain
// before the surface search, fine and the verdict. Envelope seed 1 #113 (rounded pose, same seed).
void BM_RegisterFarTurnedNoisyCapture(benchmark::State& state) {
  const Sample& s = sample();
  SimulateOptions so;
  so.yaw_deg = -44;
  so.pitch_deg = -10;
  so.roll_deg = 20;
  so.distance_mm = 432;
  so.noise = 2.0;
  so.noise_texture = 0.3;
  so.tube = true;
  so.tube_side = TubeSide::kRight;
  so.seed = 100113;
  const Capture cap = simulate(s.skin, so).frames.front();
  register_repeatedly(state, cap);
}
BENCHMARK(BM_RegisterFarTurnedNoisyCapture)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace facereg::benchdata
