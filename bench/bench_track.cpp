// Tracking (issue 12) on 640x480 frames of the sample CT, CT model loaded: one tracked frame
// (occluders, crop, fine from the last pose, light verdict) against the goal of 30 frames/s, and
// a re-registration (the tracking step refused after a jump, then the full registration).
#include <benchmark/benchmark.h>

#include <future>

#include "bench_sample.hpp"
#include "facereg/simulate/motion.hpp"
#include "facereg/track/track.hpp"

namespace {

using namespace facereg;

// Frames 0..n-1 of a drifting, breathing head (3 mm/s, 2 deg/s, 1 mm at 0.25 Hz), optionally a jump.
std::vector<Capture> sequence(int n, const std::string& spec) {
  const auto& s = benchdata::sample();
  SimulateOptions so;
  so.distance_mm = 500;
  so.seed = 1;
  const MotionSpec m = parse_motion_spec(spec);
  std::vector<Capture> out;
  for (int f = 0; f < n; ++f) out.push_back(simulate_moving_frame(s.skin, nullptr, so, m, f).capture);
  return out;
}

// Played forth and back (0, 1, .., n-1, n-2, .., 1, 0, ..) so every step is one frame's motion.
void BM_TrackFrame640x480(benchmark::State& state) {
  const auto& s = benchdata::sample();
  static const std::vector<Capture> frames = sequence(16, "drift=3,2;breathing=1,0.25");
  Tracker tracker(s.model, s.detector);
  tracker.process(frames[0], 0, 0);
  int i = 0, dir = 1, refused = 0, re_registered = 0;
  for (auto _ : state) {
    if (i + dir < 0 || i + dir >= static_cast<int>(frames.size())) dir = -dir;
    i += dir;
    const TrackFrame r = tracker.process(frames[i], i, 0);
    refused += !r.ok;
    re_registered += r.path != "track";
  }
  state.SetItemsProcessed(state.iterations());  // items/s = frames/s
  state.counters["refused"] = refused;
  state.counters["full_registrations"] = re_registered;
}
BENCHMARK(BM_TrackFrame640x480)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// As facereg track runs it: the next frame prepared (occluders, depth points) on the second
// core while this one is tracked. Wall time per frame is the throughput.
void BM_TrackPipelined640x480(benchmark::State& state) {
  const auto& s = benchdata::sample();
  static const std::vector<Capture> frames = sequence(16, "drift=3,2;breathing=1,0.25");
  Tracker tracker(s.model, s.detector);
  tracker.process(frames[0], 0, 0);
  int i = 0, dir = 1, refused = 0;
  auto step = [&] {
    if (i + dir < 0 || i + dir >= static_cast<int>(frames.size())) dir = -dir;
    i += dir;
    return i;
  };
  int now = step();
  std::future<PreparedFrame> next = std::async(std::launch::async, [&, f = now] { return tracker.prepare(frames[f]); });
  for (auto _ : state) {
    const PreparedFrame prepared = next.get();
    const int f = now;
    now = step();
    next = std::async(std::launch::async, [&, g = now] { return tracker.prepare(frames[g]); });
    refused += !tracker.process(frames[f], f, 0, &prepared).ok;
  }
  next.get();
  state.SetItemsProcessed(state.iterations());
  state.counters["refused"] = refused;
}
BENCHMARK(BM_TrackPipelined640x480)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();

// Alternating between the frames before and after a 20 mm / 10 deg jump: every frame fails the
// tracking step and is registered in full.
void BM_TrackReRegister640x480(benchmark::State& state) {
  const auto& s = benchdata::sample();
  static const std::vector<Capture> frames = [] {
    std::vector<Capture> all = sequence(2, "jump=1");
    return all;
  }();
  Tracker tracker(s.model, s.detector);
  tracker.process(frames[0], 0, 0);
  int i = 0, refused = 0, re_registered = 0;
  for (auto _ : state) {
    i = 1 - i;
    const TrackFrame r = tracker.process(frames[i], i, 0);
    refused += !r.ok;
    re_registered += r.path == "re-register";
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["refused"] = refused;
  state.counters["re_registered"] = re_registered;
}
BENCHMARK(BM_TrackReRegister640x480)->Unit(benchmark::kMillisecond);

}  // namespace
