#include "facereg/capture/occluders.hpp"

#include <algorithm>
#include <cmath>

#include "facereg/core/select.hpp"

namespace facereg {

Image<uint8_t> find_occluders(const Capture& cap, const OccluderOptions& o) {
  const int w = cap.depth.width, h = cap.depth.height;
  Image<uint8_t> mask(w, h, 0);
  // Only what is in front of the drapes behind the head can stand off it: the rest is not walked.
  std::vector<double> z_all;
  z_all.reserve(cap.depth.data.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (cap.depth(x, y)) z_all.push_back(cap.depth_mm(x, y));
  if (z_all.empty()) return mask;
  // Nothing can stand off_mm in front of anything when it is within that of the farthest depth
  // (the drapes behind the head): skipped, which is most of the image.
  const double z_far = *std::max_element(z_all.begin(), z_all.end());
  const double z_head_max = std::min(quantile(std::move(z_all), 0.02) + o.head_depth_mm, z_far - o.stand_off_mm);
  Image<float> depth(w, h, 0.0f);
  for (size_t i = 0; i < depth.data.size(); ++i) depth.data[i] = static_cast<float>(cap.depth.data[i] * cap.depth_scale * 1000.0);
  // Four image directions: across a tube in any orientation one of them is within 22.5 deg of
  // its normal, where the crossing is at most 1 / cos(22.5) = 1.08 x its width.
  const int dirs[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double z = depth(x, y);
      if (z <= 0 || z > z_head_max) continue;
      const double deeper = z + o.stand_off_mm;
      // half_width_mm in pixels at this depth (per unit step; diagonal steps are sqrt(2) longer).
      const double reach_px = o.half_width_mm * cap.camera.fx / z;
      // Pixels without depth do not count toward the reach: the D415 leaves a band of them
      // beside every edge of a thing standing off (the right imager's shadow, up to ~10 px).
      auto deeper_within = [&](int dx, int dy) {
        const int steps = static_cast<int>(reach_px / std::sqrt(static_cast<double>(dx * dx + dy * dy)));
        for (int s = 1, valid = 0; valid < steps && s <= 3 * steps; ++s) {
          const int px = x + s * dx, py = y + s * dy;
          if (!depth.contains(px, py)) return false;
          const float d = depth(px, py);
          if (d <= 0) continue;
          if (d > deeper) return true;
          ++valid;
        }
        return false;
      };
      for (const auto& d : dirs)
        if (deeper_within(d[0], d[1]) && deeper_within(-d[0], -d[1])) {
          mask(x, y) = 1;
          break;
        }
    }
  // A tube is a long object: its pixels form one large patch. What else passes the test comes in
  // small patches -- a convex corner of the head's outline against the drapes, the nose tip between
  // its nostrils' dropouts -- and is kept.
  Image<int> seen(w, h, 0);
  std::vector<int> patch, stack;
  for (int y0 = 0; y0 < h; ++y0)
    for (int x0 = 0; x0 < w; ++x0) {
      if (!mask(x0, y0) || seen(x0, y0)) continue;
      patch.clear();
      stack.assign(1, y0 * w + x0);
      seen(x0, y0) = 1;
      double area_mm2 = 0;
      while (!stack.empty()) {
        const int i = stack.back();
        stack.pop_back();
        patch.push_back(i);
        const int x = i % w, y = i / w;
        const double mm_per_px = depth(x, y) / cap.camera.fx;
        area_mm2 += mm_per_px * mm_per_px;
        const int nb[4][2] = {{x + 1, y}, {x - 1, y}, {x, y + 1}, {x, y - 1}};
        for (const auto& n : nb)
          if (mask.contains(n[0], n[1]) && mask(n[0], n[1]) && !seen(n[0], n[1])) {
            seen(n[0], n[1]) = 1;
            stack.push_back(n[1] * w + n[0]);
          }
      }
      if (area_mm2 < o.min_area_mm2)
        for (int i : patch) mask.data[static_cast<size_t>(i)] = 0;
    }
  return mask;
}

}  // namespace facereg
