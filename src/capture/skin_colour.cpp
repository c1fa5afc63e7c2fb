#include "facereg/capture/skin_colour.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "facereg/core/select.hpp"

namespace facereg {

namespace {

using Colour = std::array<float, 3>;

// Mean colour over the (2 r + 1)^2 box of the pixels on the same surface: with depth, within
// `step` depth units of the centre's. The box must not reach across the head's outline (the
// background's colour would make skin at the silhouette look like something else). A pixel without
// depth, or outside the frame, gets (0, 0, 0): undecided.
Colour surface_mean_at(const Capture& cap, int x, int y, int r, double step) {
  const int w = cap.color.width, h = cap.color.height;
  if (cap.depth.width != w || cap.depth.height != h || !cap.depth.contains(x, y)) return {0, 0, 0};
  const double z = cap.depth(x, y);
  if (z <= 0) return {0, 0, 0};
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
  return {static_cast<float>(sum[0] / n), static_cast<float>(sum[1] / n), static_cast<float>(sum[2] / n)};
}

double depth_step(const Capture& cap, double mm) { return mm / (cap.depth_scale * 1000.0); }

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
  const double step = depth_step(cap, same_surface_mm);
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

// Soriano et al.'s skin locus in normalised (r, g) (Pattern Recognition 36, 2003): between two
// parabolas fitted to skin of many tones under lights from 2300 K to 6500 K, and not within
// sqrt(0.001) = 0.032 of the white point (white and grey things: tape, gauze, a white drape).
bool in_skin_locus(const Colour& c) {
  const double s = intensity(c);
  const double r = c[0] / s, g = c[1] / s;
  const double upper = -1.3767 * r * r + 1.0743 * r + 0.1452;
  const double lower = -0.776 * r * r + 0.5601 * r + 0.1766;
  const double white = (r - 0.33) * (r - 0.33) + (g - 0.33) * (g - 0.33);
  return r > 0.2 && r < 0.6 && g < upper && g > lower && white > 0.001;
}

// The reference's colours are smoothed where they are, not over the whole frame.
// `in_locus` (optional): how many of the reference's bright enough pixels lie in the skin locus.
SkinColour learn_from(const Capture& cap, const std::vector<Eigen::Vector2i>& reference, bool locus_only, const SkinColourOptions& o,
                      size_t* in_locus = nullptr) {
  SkinColour s;
  if (in_locus) *in_locus = 0;
  if (cap.color.empty()) return s;
  const double step = depth_step(cap, o.same_surface_mm);
  std::vector<Colour> colours;
  for (const auto& p : reference) {
    const Colour c = surface_mean_at(cap, p.x(), p.y(), o.smooth_radius_px, step);
    if (intensity(c) < o.min_intensity) continue;
    const bool locus = (locus_only || in_locus) && in_skin_locus(c);
    if (in_locus) *in_locus += locus;
    if (!locus_only || locus) colours.push_back(c);
  }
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

}  // namespace

SkinColour learn_skin_colour(const Capture& cap, const std::vector<Eigen::Vector2i>& reference, const SkinColourOptions& o,
                             size_t* in_locus_pixels) {
  return learn_from(cap, reference, false, o, in_locus_pixels);
}

SkinColour learn_skin_colour_in_locus(const Capture& cap, const std::vector<Eigen::Vector2i>& candidates, const SkinColourOptions& o) {
  return learn_from(cap, candidates, true, o);
}

Image<uint8_t> find_not_skin(const Capture& cap, const SkinColour& skin, const SkinColourOptions& o, const Eigen::AlignedBox2i* within) {
  Image<uint8_t> mask(cap.color.width, cap.color.height, 0);
  if (!skin.valid || cap.depth.width != mask.width || cap.depth.height != mask.height) return mask;
  int x0 = 0, y0 = 0, x1 = mask.width - 1, y1 = mask.height - 1;
  if (within) {
    x0 = std::max(x0, within->min().x());
    y0 = std::max(y0, within->min().y());
    x1 = std::min(x1, within->max().x());
    y1 = std::min(y1, within->max().y());
  }
  const double step = depth_step(cap, o.same_surface_mm);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const Colour c = surface_mean_at(cap, x, y, o.smooth_radius_px, step);
      const double level = intensity(c);
      if (level < o.min_intensity) continue;
      // The chromaticity's noise grows as the light falls: the reference's spread, at its own
      // intensity, scaled to this pixel's.
      const double limit = std::max(o.floor, o.sigmas * skin.spread * skin.intensity / level);
      if (chroma_distance(c, skin.chroma) > limit) mask(x, y) = 1;
    }
  return grow_on_surface(mask, cap, o.dilate_px, o.same_surface_mm);
}

Image<uint8_t> apart_from_skin(const Image<uint8_t>& not_skin, const std::vector<Eigen::Vector2i>& pixels, int r) {
  const int w = not_skin.width, h = not_skin.height;
  Image<uint8_t> skin(w, h, 0);
  for (const auto& p : pixels)
    if (skin.contains(p.x(), p.y()) && !not_skin(p.x(), p.y())) skin(p.x(), p.y()) = 1;
  // An integral image of the skin: any skin within the box around a pixel, in constant time.
  std::vector<int> sum(static_cast<size_t>(w + 1) * (h + 1), 0);
  auto at = [&](int x, int y) -> int& { return sum[static_cast<size_t>(y) * (w + 1) + x]; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) at(x + 1, y + 1) = skin(x, y) + at(x + 1, y) + at(x, y + 1) - at(x, y);
  Image<uint8_t> apart(w, h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!not_skin(x, y)) continue;
      const int x0 = std::max(0, x - r), y0 = std::max(0, y - r), x1 = std::min(w, x + r + 1), y1 = std::min(h, y + r + 1);
      apart(x, y) = at(x1, y1) - at(x1, y0) - at(x0, y1) + at(x0, y0) == 0;
    }
  return apart;
}

}  // namespace facereg
