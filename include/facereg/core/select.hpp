/// Picking from lists: a quantile of values, an evenly spaced subset of points. @file
#pragma once

#include <algorithm>
#include <vector>

namespace facereg {

/// The value below which `fraction` of `v` lies: element floor(fraction * n) of the sorted values
/// (n / 2, the upper middle, for the median). T{} when `v` is empty.
template <typename T>
T quantile(std::vector<T> v, double fraction) {
  if (v.empty()) return T{};
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(fraction * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

template <typename T>
T median(std::vector<T> v) {
  return quantile(std::move(v), 0.5);
}

/// At most `count` items of `items`, evenly spaced in their order (all of them when there are
/// fewer): in pixel order that keeps the spatial coverage.
template <typename T>
std::vector<T> evenly_spaced(const std::vector<T>& items, size_t count) {
  if (items.size() <= count) return items;
  std::vector<T> out;
  const double step = static_cast<double>(items.size()) / static_cast<double>(count);
  for (double i = 0; i < static_cast<double>(items.size()); i += step) out.push_back(items[static_cast<size_t>(i)]);
  return out;
}

}  // namespace facereg
