#include "facereg/evaluate/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "../skin/head_mask.hpp"

namespace facereg {

std::vector<float> squared_distance_to_zero(const std::vector<uint8_t>& mask, const std::array<int, 3>& size, const Vec3& spacing) {
  detail::Mask zero(mask.size());
  for (size_t i = 0; i < mask.size(); ++i) zero[i] = mask[i] == 0;
  return detail::squared_distance_to(zero, size, {spacing.x(), spacing.y(), spacing.z()});
}

std::vector<uint8_t> head_mask(const Volume& ct, float iso_hu) {
  std::vector<uint8_t> m(ct.voxel_count());
  for (size_t i = 0; i < m.size(); ++i) m[i] = ct.values[i] > iso_hu;
  detail::keep_largest_filled(m, ct);  // drops the headrest, the table and noise; fills airways
  return m;
}

std::vector<Vec3> tre_targets(const Volume& ct, const TreTargetOptions& o) {
  const auto mask = head_mask(ct, o.iso_hu);
  const auto d2 = squared_distance_to_zero(mask, ct.size, ct.spacing);
  const float limit = static_cast<float>(o.erosion_mm * o.erosion_mm);
  std::vector<size_t> deep;
  for (size_t i = 0; i < d2.size(); ++i)
    if (mask[i] && d2[i] >= limit && std::isfinite(d2[i])) deep.push_back(i);
  // Partial Fisher-Yates with raw mt19937 draws (std::uniform_int_distribution is
  // implementation-defined; this is not, so the targets are the same on every platform).
  std::mt19937 rng(o.seed);
  const size_t count = std::min(deep.size(), static_cast<size_t>(std::max(0, o.count)));
  std::vector<Vec3> out;
  out.reserve(count);
  const size_t nx = ct.size[0], ny = ct.size[1];
  for (size_t t = 0; t < count; ++t) {
    const size_t pick = t + rng() % (deep.size() - t);
    std::swap(deep[t], deep[pick]);
    const size_t idx = deep[t];
    out.push_back(
        ct.to_physical(Vec3(static_cast<double>(idx % nx), static_cast<double>((idx / nx) % ny), static_cast<double>(idx / (nx * ny)))));
  }
  return out;
}

TreStats compute_tre(const std::vector<Vec3>& targets, const Rigid& est, const Rigid& truth) {
  TreStats s;
  s.targets = targets.size();
  const Mat3 dr = est.linear() * truth.linear().transpose();
  s.rotation_error_deg = rotation_angle_deg(dr);
  if (targets.empty()) return s;
  std::vector<double> e;
  Vec3 c = Vec3::Zero();
  for (const auto& p : targets) {
    e.push_back((est * p - truth * p).norm());
    c += p;
  }
  c /= static_cast<double>(targets.size());
  s.translation_error_mm = (est * c - truth * c).norm();
  double sum = 0;
  for (double v : e) sum += v;
  s.mean_mm = sum / static_cast<double>(e.size());
  s.max_mm = *std::max_element(e.begin(), e.end());
  std::vector<double> sorted = e;
  std::sort(sorted.begin(), sorted.end());
  const size_t m = sorted.size();
  s.median_mm = m % 2 ? sorted[m / 2] : 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]);
  return s;
}

}  // namespace facereg
