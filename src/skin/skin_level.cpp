// The automatic skin level: from the volume's own histogram, for CT in HU, CT stored without its
// rescale (raw, air ~ 0) and MR (any units).
#include <algorithm>
#include <cmath>
#include <vector>

#include "facereg/skin/skin.hpp"

namespace facereg {
namespace {

// A histogram of the finite values over [lo, hi), `bins` bins.
struct Histogram {
  double lo = 0, width = 1;
  std::vector<double> count;
  double centre(int b) const { return lo + (b + 0.5) * width; }
};

Histogram histogram(const std::vector<float>& values, double lo, double hi, int bins) {
  Histogram h;
  h.lo = lo;
  h.width = (hi - lo) / bins;
  h.count.assign(bins, 0);
  for (float v : values) {
    const int b = static_cast<int>(std::floor((v - lo) / h.width));
    if (b >= 0 && b < bins) ++h.count[b];
  }
  return h;
}

// Otsu's threshold bin: the split maximising the between-class variance (the first bin of the
// upper class).
int otsu_split(const std::vector<double>& count) {
  double total = 0, sum = 0;
  for (size_t b = 0; b < count.size(); ++b) total += count[b], sum += b * count[b];
  double w0 = 0, sum0 = 0, best = -1;
  int split = 1;
  for (size_t b = 0; b + 1 < count.size(); ++b) {
    w0 += count[b], sum0 += b * count[b];
    const double w1 = total - w0;
    if (w0 <= 0 || w1 <= 0) continue;
    const double m0 = sum0 / w0, m1 = (sum - sum0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) best = between, split = static_cast<int>(b) + 1;
  }
  return split;
}

// The most populous bin of [from, to) after a 5-bin triangular smoothing (noisy counts, and
// integer data on bins narrower than one unit, leave spiky histograms).
int mode(const std::vector<double>& count, int from, int to) {
  const int n = static_cast<int>(count.size());
  int best = from;
  double best_count = -1;
  for (int b = from; b < to; ++b) {
    double c = 0;
    for (int d = -2; d <= 2; ++d)
      if (b + d >= 0 && b + d < n) c += (3 - std::abs(d)) * count[b + d];
    if (c > best_count) best_count = c, best = b;
  }
  return best;
}

// A CT in HU: a clear share of air around -1000 HU and of soft tissue around 0 HU. Raw CT
// (air ~ 0) and MR (non-negative, or normalised around 0) hold almost nothing below -700.
bool looks_like_hounsfield(const std::vector<float>& values) {
  size_t air = 0, soft = 0;
  for (float v : values) {
    air += v >= -1100 && v < -700;
    soft += v >= -200 && v < 200;
  }
  const double n = static_cast<double>(values.size());
  return air > 0.05 * n && soft > 0.02 * n;
}

// The CT rule (today's reference): 10 HU bins, the air peak in [-1100, -700) and the soft-tissue
// peak in [-200, 200), the level midway, clamped to the -700..-200 HU that surface-rendering
// practice uses for skin on CT. CT stores integer HU: a half-integer level keeps the surface off
// the grid points, where marching cubes would emit zero-area triangles.
SkinLevel hounsfield_level(const std::vector<float>& values) {
  constexpr double lo = -1100, bin = 10;
  const Histogram h = histogram(values, lo, 300, 140);
  auto peak = [&](double from, double to, double fallback) {
    const int b0 = static_cast<int>((from - lo) / bin), b1 = static_cast<int>((to - lo) / bin);
    int best = -1;
    for (int b = b0; b < b1; ++b)
      if (h.count[b] > 0 && (best < 0 || h.count[b] > h.count[best])) best = b;
    return best < 0 ? fallback : h.centre(best);
  };
  SkinLevel s;
  s.hounsfield = true;
  s.modality_guess = "CT";
  s.rule = "CT in HU: midway between the air and soft-tissue histogram peaks";
  s.air = peak(-1100, -700, -1000);
  s.tissue = peak(-200, 200, 20);
  s.iso = std::floor(std::clamp(0.5 * (s.air + s.tissue), -700.0, -200.0)) + 0.5;
  return s;
}

// Any other head volume: Otsu's split of the histogram (background against everything else),
// the background's mode below it and the tissue's mode above it, the level midway. The top
// 0.5 % (vessels with contrast, fat, bone, artefacts) is left out of the range so that it does
// not squeeze the bulk of the tissue into a few bins.
SkinLevel histogram_level(const std::vector<float>& values) {
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  bool integral = true;
  for (float v : values) {
    if (!std::isfinite(v)) continue;
    lo = std::min(lo, v), hi = std::max(hi, v);
    integral = integral && v == std::floor(v);
  }
  SkinLevel s;
  if (!(hi > lo)) {
    s.iso = s.air = s.tissue = std::isfinite(lo) ? lo : 0;
    return s;
  }
  const Histogram fine = histogram(values, lo, std::nextafter(hi, std::numeric_limits<float>::infinity()), 4096);
  double total = 0, seen = 0;
  for (double c : fine.count) total += c;
  double top = hi;
  for (size_t b = 0; b < fine.count.size(); ++b)
    if ((seen += fine.count[b]) >= 0.995 * total) {
      top = fine.centre(static_cast<int>(b)) + 0.5 * fine.width;
      break;
    }
  // Integer data (uint8/uint16, raw CT): whole-unit bins once the range is narrow, so that
  // no bin is empty by construction.
  const int bins = integral && top - lo < 256 ? std::max(2, static_cast<int>(std::ceil(top - lo)) + 1) : 256;
  const double range_hi = integral && top - lo < 256 ? lo + bins : top;
  const Histogram h = histogram(values, lo, range_hi, bins);
  const int split = otsu_split(h.count);
  s.air = h.centre(mode(h.count, 0, split));
  s.tissue = h.centre(mode(h.count, split, bins));
  if (integral) s.air = std::floor(s.air), s.tissue = std::floor(s.tissue);
  // Integer data: a half-integer level keeps the surface off the grid points (see above).
  s.iso = integral ? std::floor(0.5 * (s.air + s.tissue)) + 0.5 : 0.5 * (s.air + s.tissue);
  // A CT without its rescale keeps the HU spacing: soft tissue about 1000 units above air.
  const double contrast = s.tissue - s.air;
  s.modality_guess = contrast > 850 && contrast < 1200 ? "CT" : "MR";
  s.rule = "histogram: midway between the background and tissue modes either side of Otsu's split";
  return s;
}

}  // namespace

SkinLevel auto_skin_level(const Volume& volume) {
  return looks_like_hounsfield(volume.values) ? hounsfield_level(volume.values) : histogram_level(volume.values);
}

double auto_skin_iso_hu(const Volume& volume, double* air_hu, double* tissue_hu) {
  const SkinLevel s = auto_skin_level(volume);
  if (air_hu) *air_hu = s.air;
  if (tissue_hu) *tissue_hu = s.tissue;
  return s.iso;
}

}  // namespace facereg
