#include "facereg/capture/skin_colour.hpp"

#include <array>
#include <cmath>

#include "facereg/core/select.hpp"

namespace facereg {

namespace {

using Colour = std::array<float, 3>;

// Mean colour over the (2 r + 1)^2 box of the pixels on the same surface: with depth, within
// `same_surface_mm` of the centre's. The box must not reach across the head's outline (the
// background's colour would make skin at the silhouette look like something else). Pixels without
// depth keep (0, 0, 0): undecided.
Image<Colour> surface_mean(const Capture& cap, int r, double same_surface_mm) {
  const int w = cap.color.width, h = cap.color.height;
  Image<Colour> out(w, h, Colour{0, 0, 0});
  if (cap.depth.width != w || cap.depth.height != h) return out;
  const auto step = static_cast<double>(same_surface_mm / (cap.depth_scale * 1000.0));  // in depth units
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double z = cap.depth(x, y);
      if (z <= 0) continue;
      double sum[3] = {0, 0, 0};
      int n = 0;
      for (int dy = std::max(0, y - r); dy <= std::min(h - 1, y + r); ++dy)
        for (int dx = std::max(0, x - r); dx <= std::min(w - 1, x + r); ++dx) {
          const double zd = cap.depth(dx, dy);
          if (zd <= 0 || std::abs(zd - z) > step) continue;
          const Rgb& p = cap.color(dx, dy);
          sum[0] += p.r;
          sum[1] += p.g;
          sum[2] += p.b;
          ++n;
        }
      for (int k = 0; k < 3; ++k) out(x, y)[k] = static_cast<float>(sum[k] / n);
    }
  return out;
}

double intensity(const Colour& c) { return static_cast<double>(c[0]) + c[1] + c[2]; }

double chroma_distance(const Colour& c, const double ref[3]) {
  const double s = intensity(c);
  double d2 = 0;
  for (int k = 0; k < 3; ++k) d2 += (c[k] / s - ref[k]) * (c[k] / s - ref[k]);
  return std::sqrt(d2);
}

// Grows the mask by r pixels (a square), onto pixels of the same surface only (depth within
// `same_surface_mm` of the marked pixel's): a tape's edge grows into the skin around it, a
// drape behind the head does not grow over the head's outline.
Image<uint8_t> grow_on_surface(const Image<uint8_t>& m, const Capture& cap, int r, double same_surface_mm) {
  if (r <= 0) return m;
  const int w = m.width, h = m.height;
  const auto step = static_cast<double>(same_surface_mm / (cap.depth_scale * 1000.0));
  Image<uint8_t> out = m;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!m(x, y)) continue;
      const double z = cap.depth(x, y);
      for (int dy = std::max(0, y - r); dy <= std::min(h - 1, y + r); ++dy)
        for (int dx = std::max(0, x - r); dx <= std::min(w - 1, x + r); ++dx)
          if (cap.depth(dx, dy) > 0 && std::abs(cap.depth(dx, dy) - z) <= step) out(dx, dy) = 1;
    }
  return out;
}

}  // namespace

SkinColour learn_skin_colour(const Capture& cap, const std::vector<Eigen::Vector2i>& reference, const SkinColourOptions& o) {
  SkinColour s;
  if (cap.color.empty()) return s;
  const Image<Colour> mean = surface_mean(cap, o.smooth_radius_px, o.same_surface_mm);
  std::vector<Colour> colours;
  for (const auto& p : reference)
    if (mean.contains(p.x(), p.y()) && intensity(mean(p.x(), p.y())) >= o.min_intensity) colours.push_back(mean(p.x(), p.y()));
  s.reference_pixels = colours.size();
  if (colours.size() < o.min_reference_pixels) return s;
  std::vector<double> channel[3], level;
  for (const Colour& c : colours) {
    level.push_back(intensity(c));
    for (int k = 0; k < 3; ++k) channel[k].push_back(c[k] / intensity(c));
  }
  for (int k = 0; k < 3; ++k) s.chroma[k] = median(channel[k]);
  s.intensity = median(level);
  std::vector<double> dist;
  for (const Colour& c : colours) dist.push_back(chroma_distance(c, s.chroma));
  s.spread = 1.4826 * median(dist);
  s.valid = s.spread <= o.max_reference_spread;
  return s;
}

Image<uint8_t> find_not_skin(const Capture& cap, const SkinColour& skin, const SkinColourOptions& o) {
  Image<uint8_t> mask(cap.color.width, cap.color.height, 0);
  if (!skin.valid) return mask;
  const Image<Colour> mean = surface_mean(cap, o.smooth_radius_px, o.same_surface_mm);
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x) {
      const double level = intensity(mean(x, y));
      if (level < o.min_intensity) continue;
      // The chromaticity's noise grows as the light falls: the reference's spread, at its own
      // intensity, scaled to this pixel's.
      const double limit = std::max(o.floor, o.sigmas * skin.spread * skin.intensity / level);
      if (chroma_distance(mean(x, y), skin.chroma) > limit) mask(x, y) = 1;
    }
  return grow_on_surface(mask, cap, o.dilate_px, o.same_surface_mm);
}

}  // namespace facereg
