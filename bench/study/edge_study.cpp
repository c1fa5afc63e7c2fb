// Depth edges, real against simulated (docs/simulator.md, "Depth edges"): the transitional bands
// measure_depth_edges finds in the raw depth of a recording, and in the depth imager's raw depth of
// simulated captures (simulate --bag's view), side by side with one yardstick.
//   facereg_edge_study --bag REC.bag             every depth frame of a recording
//   facereg_edge_study [CT] [--n N --seed S]     N drawn captures (the envelope's poses, tube), D415 1280x720
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "facereg/capture/bag.hpp"
#include "facereg/capture/depth_edges.hpp"
#include "facereg/simulate/bag_sim.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"
#include "study_main.hpp"

using namespace facereg;

namespace {

constexpr const char* kUsage = "usage: facereg_edge_study [--bag REC.bag] [CT] [--n N] [--seed S] [--no-edge-mixing] [--edge-band PX]";

void print_band(const char* name, const EdgeBandStats& s) {
  const int n = s.holes + s.valid;
  std::printf(
      "  %-13s edges %6d  band %.2f px  clean %5.1f %%  holes %5.1f %%  between(0.1-0.9) %5.1f %%  near-like %5.1f %%  far-like %5.1f %%\n",
      name, s.edges, s.mean_band_px(), s.edges ? 100.0 * s.band[0] / s.edges : 0.0, n ? 100.0 * s.holes / n : 0.0,
      n ? 100.0 * s.between() / n : 0.0, n ? 100.0 * s.between(-1, 0.1) / n : 0.0, n ? 100.0 * s.between(0.9, 2) / n : 0.0);
  std::printf("  %-13s band px:", "");
  for (int k = 0; k <= 12; ++k) std::printf(" %d:%d", k, s.band[k]);
  std::printf("   t:");
  for (int k = 0; k < EdgeBandStats::kBins; ++k) std::printf(" %d", s.t[k]);
  std::printf("\n");
}

void print_stats(const std::string& what, const DepthEdgeStats& s) {
  std::printf("%s\n", what.c_str());
  print_band("x near-first", s.x_near_first);
  print_band("x far-first", s.x_far_first);
  print_band("y near-first", s.y_near_first);
  print_band("y far-first", s.y_far_first);
}

double luminance(const Rgb& c) { return 0.299 * c.r + 0.587 * c.g + 0.114 * c.b; }

// The near surface's reach past the colour edge (depth px; > 0: the depth's near surface extends
// beyond where the colour changes). The near pixel's own 3D point is projected into the colour
// camera and the strongest luminance step within +-8 colour px along the edge's direction taken
// as the true outline. Only edges whose far side the colour camera sees (it sits ~14 mm to the
// depth imager's right: the near object's right edges, x near-first, and the y edges).
void print_fattening(const BagReader& reader, int frame, const std::vector<DepthEdge>& edges) {
  const BagInfo& info = reader.info();
  const Capture cap = reader.read(frame);
  const double ratio = info.depth_camera.pinhole.fx / cap.camera.fx;
  std::vector<double> fat[2];  // x near-first, y
  for (const DepthEdge& e : edges) {
    if (e.along_x && !e.near_first) continue;
    const Vec3 p = info.depth_camera.ray(e.x, e.y) * e.near_mm;
    const Eigen::Vector2d c = cap.camera.project(info.depth_to_color * p);
    const int cx = static_cast<int>(std::lround(c.x())), cy = static_cast<int>(std::lround(c.y()));
    const int dx = e.along_x ? 1 : 0, dy = e.along_x ? 0 : 1, toward_far = e.near_first ? 1 : -1;
    double best = 0, at = 0;
    for (int k = -8; k < 8; ++k) {
      const int x0 = cx + k * dx, y0 = cy + k * dy, x1 = x0 + dx, y1 = y0 + dy;
      if (!cap.color.contains(x0, y0) || !cap.color.contains(x1, y1)) continue;
      const double g = std::abs(luminance(cap.color(x1, y1)) - luminance(cap.color(x0, y0)));
      if (g > best) best = g, at = k + 0.5;
    }
    if (best < 25) continue;  // no clear colour edge there
    const double along = e.along_x ? c.x() - cx : c.y() - cy;
    fat[e.along_x ? 0 : 1].push_back(0.5 - toward_far * (at - along) * ratio);  // a's centre is 0.5 px inside an unfattened edge
  }
  for (int k = 0; k < 2; ++k) {
    std::vector<double>& v = fat[k];
    if (v.empty()) continue;
    std::sort(v.begin(), v.end());
    std::printf("  fattening %s: %zu edges with a colour step >= 25 DN: median %.2f depth px, quartiles %.2f / %.2f\n",
                k ? "y" : "x near-first", v.size(), v[v.size() / 2], v[v.size() / 4], v[3 * v.size() / 4]);
  }
}

// Do the mixed pixels of frame 0 stay in frame 1 (a still scene)? Per band pixel of frame 0's
// edges with a depth between the surfaces (t in 0.1-0.9): frame 1 holds a hole, a depth within
// 0.15 (t) of frame 0's, or another.
void print_persistence(const BagReader& reader, const std::vector<DepthEdge>& edges) {
  if (reader.frames() < 2) return;
  const Image<uint16_t> d0 = reader.raw_depth(0), d1 = reader.raw_depth(1);
  const double unit_mm = reader.info().depth_units * 1000.0;
  int mixed = 0, hole = 0, same = 0, other = 0;
  for (const DepthEdge& e : edges) {
    const int dx = e.along_x ? 1 : 0, dy = e.along_x ? 0 : 1, step = e.near_first ? 1 : -1;
    for (int k = 1; k <= e.band; ++k) {
      const int x = e.x + step * k * dx, y = e.y + step * k * dy;
      if (!d0(x, y)) continue;
      const double t0 = (d0(x, y) * unit_mm - e.near_mm) / (e.far_mm - e.near_mm);
      if (t0 < 0.1 || t0 >= 0.9) continue;
      ++mixed;
      if (!d1(x, y)) {
        ++hole;
        continue;
      }
      const double t1 = (d1(x, y) * unit_mm - e.near_mm) / (e.far_mm - e.near_mm);
      ++(std::abs(t1 - t0) < 0.15 ? same : other);
    }
  }
  std::printf("persistence: %d mixed band pixels in frame 0; in frame 1 %.1f %% a hole, %.1f %% within 0.15 of t, %.1f %% elsewhere\n",
              mixed, 100.0 * hole / std::max(1, mixed), 100.0 * same / std::max(1, mixed), 100.0 * other / std::max(1, mixed));
}

}  // namespace

int main(int argc, char** argv) {
  std::string ct = study::sample_ct_path(), bag;
  int n = 4;
  uint64_t seed = 1;
  bool no_mixing = false;
  double band_px = 0;
  study::parse_arguments(argc, argv, kUsage, ct, [&](const std::string& s, int& i) {
    if (study::parse_draw_option(argc, argv, i, n, seed)) return true;
    if (s == "--bag" && i + 1 < argc) return bag = argv[++i], true;
    if (s == "--no-edge-mixing") return no_mixing = true;
    if (s == "--edge-band" && i + 1 < argc) return band_px = std::atof(argv[++i]), true;
    return false;
  });
  try {
    if (!bag.empty()) {
      const BagReader reader(bag);
      const double unit_mm = reader.info().depth_units * 1000.0;
      for (int f = 0; f < reader.frames(); ++f) {
        std::vector<DepthEdge> edges;
        print_stats(bag + " frame " + std::to_string(f) + " (" + reader.info().device + ", raw depth " +
                        std::to_string(reader.info().depth_camera.pinhole.width) + "x" +
                        std::to_string(reader.info().depth_camera.pinhole.height) + ", fx " +
                        std::to_string(reader.info().depth_camera.pinhole.fx) + ")",
                    measure_depth_edges(reader.raw_depth(f), unit_mm, {}, &edges));
        print_fattening(reader, f, edges);
        if (f == 0) print_persistence(reader, edges);
      }
      return 0;
    }
    const Mesh skin = extract_skin(read_volume(ct));
    std::mt19937_64 rng(seed);
    for (int i = 0; i < n; ++i) {
      SimulateOptions o = study::drawn_pose(rng, seed, i);
      o.tube = true;
      if (no_mixing) o.edge_mixing = 0;
      if (band_px > 0) o.edge_band_px = band_px;
      choose_user_depth_mode(o);
      const BagSimulation sim = simulate_bag(skin, o, {});
      const DepthEdgeStats s = measure_depth_edges(sim.recording.depth[0], o.depth_scale * 1000.0);
      char what[200];
      std::snprintf(what, sizeof what, "capture %d: yaw %.0f pitch %.0f roll %.0f, %.0f mm, depth %dx%d", i, o.yaw_deg, o.pitch_deg,
                    o.roll_deg, o.distance_mm, o.depth_mode.width, o.depth_mode.height);
      print_stats(what, s);
    }
  } catch (const InputError& e) {
    study::usage_error(e.what(), kUsage);
  }
  return 0;
}
