// The report of one registration (the frontal bench sample, accepted): render, pictures, PNG,
// page. The CT volume and the registration are outside the timed loop (register has them).
#include <benchmark/benchmark.h>

#include <nlohmann/json.hpp>

#include "bench_sample.hpp"
#include "facereg/report/report.hpp"

namespace {

using namespace facereg;

// registration.json as register writes it, the parts the page reads.
nlohmann::json sample_registration(const benchdata::Sample& s) {
  const Registration& r = s.reg;
  nlohmann::json j;
  j["status"] = r.ok ? "ok" : "failed";
  const Mat4 m = r.ok ? r.ct_to_camera.matrix() : r.fine.ct_to_camera.matrix();
  for (int i = 0; i < 4; ++i) j["ct_to_camera"].push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3)});
  for (int id : r.coarse.ids) {
    const Vec3 &c = s.model.landmarks.points[id], &k = r.camera_landmarks.landmarks.points[id];
    j["landmarks"]["ids"].push_back(id);
    j["landmarks"]["ct_lps_mm"].push_back({c.x(), c.y(), c.z()});
    j["landmarks"]["camera_mm"].push_back({k.x(), k.y(), k.z()});
  }
  j["landmarks"]["camera_path"] = r.camera_landmarks.path;
  j["capture"] = {{"dir", "bench"}, {"frame", 0}, {"frames_fused", 1}};
  j["ct"] = "data/sample/ct.nrrd";
  add_report_fields(j, r, s.model, VerdictThresholds{});
  return j;
}

void BM_ReportPage640x480(benchmark::State& state) {
  const auto& s = benchdata::sample();
  const Volume ct = read_volume(std::string(FACEREG_SOURCE_DIR) + "/data/sample/ct.nrrd");
  const nlohmann::json j = sample_registration(s);
  const ReportScene scene{&s.model.skin, s.model.landmarks, &ct, &s.capture};
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string html = report_html(j, scene);
    bytes = html.size();
    benchmark::DoNotOptimize(html.data());
  }
  state.counters["page_kB"] = static_cast<double>(bytes) / 1024.0;
  state.counters["accepted"] = s.reg.ok ? 1 : 0;
}
BENCHMARK(BM_ReportPage640x480)->Unit(benchmark::kMillisecond);

}  // namespace
