// Mixed ("flying") pixels at depth discontinuities. A D4 window straddling an edge sees the
// texture of both surfaces: the matcher either fails (a hole) or returns a disparity between
// theirs. Measured on the real D435 recording with measure_depth_edges (docs/simulator.md, "Depth
// edges"): per edge crossing a band of ~5.5 depth px, ~63 % of it holes and ~31 % at depths between
// the surfaces spread evenly from the near one to the far one (t uniform), and from one frame to
// the next 70 % of the mixed pixels keep their depth, 12 % become holes, 18 % move.
#include "edge_mixing.hpp"

#include <algorithm>
#include <cmath>

#include "facereg/simulate/mixed_pixels.hpp"
#include "random_streams.hpp"

namespace facereg {
namespace {

// The real recording's frame-to-frame change of its mixed pixels (above).
constexpr double kFrameHole = 0.12, kFrameMove = 0.18;

void mark_band(const Image<uint8_t>& band, Image<uint8_t>& invalid) {
  for (size_t i = 0; i < band.data.size(); ++i)
    if (band.data[i]) invalid.data[i] = 1;
}

}  // namespace

Image<uint8_t> depth_edge_band(const Image<float>& depth, double radius) {
  const int w = depth.width, h = depth.height;
  Image<uint8_t> jump(w, h, 0), band(w, h, 0);
  auto is_jump = [](double a, double b) { return std::abs(a - b) > std::max(8.0, 0.02 * std::min(a, b)); };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (x + 1 < w && is_jump(depth(x, y), depth(x + 1, y))) jump(x, y) = jump(x + 1, y) = 1;
      if (y + 1 < h && is_jump(depth(x, y), depth(x, y + 1))) jump(x, y) = jump(x, y + 1) = 1;
    }
  const int r = static_cast<int>(std::floor(radius));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!jump(x, y)) continue;
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx)
          if (dx * dx + dy * dy <= radius * radius && depth.contains(x + dx, y + dy)) band(x + dx, y + dy) = 1;
    }
  return band;
}

void mark_depth_edges(SimulatedScene& s, const SimulateOptions& o) {
  s.mixed.clear();
  if (!(o.edge_mixing > 0)) {  // windows straddling an edge all dropped by the left-right check
    mark_band(depth_edge_band(s.depth, o.halo_px), s.invalid);
    return;
  }
  // The band is the matching window's reach, fixed in the depth mode's pixels (as the noise's
  // correlation): wider in colour pixels at a lower mode.
  const double radius = o.edge_band_px * depth_mode_px_in_camera(s.camera, o);
  const Image<uint8_t> band = depth_edge_band(s.depth, radius);
  const int reach = static_cast<int>(std::ceil(radius)) + 1, w = s.depth.width, h = s.depth.height;
  std::mt19937_64 rng = sim_random::stream(o.seed, 0, sim_random::kEdgeTag);  // the capture's own: static
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!band(x, y)) continue;
      const double u = sim_random::uniform_open(rng), t = sim_random::uniform_open(rng);  // drawn for every band pixel
      float near = s.depth(x, y), far = near;
      for (int yy = std::max(0, y - reach); yy <= std::min(h - 1, y + reach); ++yy)
        for (int xx = std::max(0, x - reach); xx <= std::min(w - 1, x + reach); ++xx) {
          near = std::min(near, s.depth(xx, yy));
          far = std::max(far, s.depth(xx, yy));
        }
      if (u < o.edge_mixing) {
        s.mixed.push_back({y * w + x, near, far, static_cast<float>(t)});
        s.invalid(x, y) = 0;  // the matcher returns something even in the stereo shadow's edge
      } else {
        s.invalid(x, y) = 1;
      }
    }
}

Image<uint8_t> mixed_mask(const SimulatedScene& s) {
  Image<uint8_t> mask(s.depth.width, s.depth.height, 0);
  for (const MixedPixel& m : s.mixed) mask.data[m.index] = 1;
  return mask;
}

Image<float> mixed_depth_of_frame(const SimulatedScene& s, const SimulateOptions& o, int frame) {
  Image<float> out(s.depth.width, s.depth.height, 0.0f);
  std::mt19937_64 rng = sim_random::stream(o.seed, static_cast<uint32_t>(frame) + 1, sim_random::kEdgeTag);
  for (const MixedPixel& m : s.mixed) {
    const double a = sim_random::uniform_open(rng), c = sim_random::uniform_open(rng);
    // Frame 0 is the capture's static draw; a later frame loses or moves some of it.
    const double t = frame > 0 && a < kFrameHole + kFrameMove && a >= kFrameHole ? c : m.t;
    out.data[m.index] = frame > 0 && a < kFrameHole ? -1.0f : static_cast<float>(m.near_mm + t * (m.far_mm - m.near_mm));
  }
  return out;
}

}  // namespace facereg
