// Transitional bands at depth discontinuities along rows and columns (depth_edges.hpp).
#include "facereg/capture/depth_edges.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>
#include <vector>

namespace facereg {
namespace {

// One line of the image (a row or a column): depths in mm, 0 = none.
// `at(i)` is pixel i of the line as (x, y), for the edges' list.
template <class At>
void scan_line(const std::vector<double>& z, const DepthEdgeOptions& o, EdgeBandStats& near_first, EdgeBandStats& far_first, bool along_x,
               At at, std::vector<DepthEdge>* edges) {
  const int n = static_cast<int>(z.size());
  auto tol = [&](double a, double b) { return std::max(o.step_mm, o.step_rel * std::min(a, b)); };
  // smooth[i]: i and i + 1 lie on one surface.
  std::vector<char> smooth(n, 0);
  for (int i = 0; i + 1 < n; ++i) smooth[i] = z[i] > 0 && z[i + 1] > 0 && std::abs(z[i + 1] - z[i]) < tol(z[i], z[i + 1]);
  const int max_band = std::min(o.max_band_px, EdgeBandStats::kMaxBand);
  for (int a = 2; a + 3 < n; ++a) {
    if (!(smooth[a - 2] && smooth[a - 1] && !smooth[a])) continue;  // a ends a surface of >= 3 px
    for (int b = a + 1; b <= a + 1 + max_band && b + 2 < n; ++b) {
      if (!(smooth[b] && smooth[b + 1] && !smooth[b - 1])) continue;  // b starts one
      const double za = z[a], zb = z[b];
      const double near = std::min(za, zb), far = std::max(za, zb);
      if (far - near > std::max(o.jump_mm, 3 * tol(near, near))) {
        EdgeBandStats& s = za < zb ? near_first : far_first;
        ++s.edges;
        ++s.band[b - a - 1];
        if (edges) {
          DepthEdge e;
          std::tie(e.x, e.y) = at(za < zb ? a : b);
          e.along_x = along_x;
          e.near_first = za < zb;
          e.band = b - a - 1;
          e.near_mm = near;
          e.far_mm = far;
          edges->push_back(e);
        }
        for (int i = a + 1; i < b; ++i) {
          if (!(z[i] > 0)) {
            ++s.holes;
            continue;
          }
          ++s.valid;
          const double t = (z[i] - near) / (far - near);
          const int bin = std::clamp(static_cast<int>(std::floor((t + 0.2) / 0.1)), 0, EdgeBandStats::kBins - 1);
          ++s.t[bin];
        }
      }
      break;  // the first surface after a is the other side, whether or not it is an edge
    }
  }
}

}  // namespace

double EdgeBandStats::mean_band_px() const {
  long sum = 0;
  for (int k = 0; k <= kMaxBand; ++k) sum += static_cast<long>(k) * band[k];
  return edges > 0 ? static_cast<double>(sum) / edges : 0.0;
}

int EdgeBandStats::between(double lo, double hi) const {
  int count = 0;
  for (int k = 0; k < kBins; ++k) {
    const double centre = -0.2 + 0.1 * (k + 0.5);
    if (centre >= lo && centre < hi) count += t[k];
  }
  return count;
}

DepthEdgeStats measure_depth_edges(const Image<uint16_t>& depth, double unit_mm, const DepthEdgeOptions& o, std::vector<DepthEdge>* edges) {
  DepthEdgeStats s;
  std::vector<double> line;
  for (int y = 0; y < depth.height; ++y) {
    line.assign(depth.width, 0.0);
    for (int x = 0; x < depth.width; ++x) line[x] = depth(x, y) * unit_mm;
    scan_line(
        line, o, s.x_near_first, s.x_far_first, true, [y](int i) { return std::pair<int, int>(i, y); }, edges);
  }
  for (int x = 0; x < depth.width; ++x) {
    line.assign(depth.height, 0.0);
    for (int y = 0; y < depth.height; ++y) line[y] = depth(x, y) * unit_mm;
    scan_line(
        line, o, s.y_near_first, s.y_far_first, false, [x](int i) { return std::pair<int, int>(x, i); }, edges);
  }
  return s;
}

}  // namespace facereg
