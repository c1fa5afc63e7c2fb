/// What a stereo depth camera returns at depth discontinuities, measured on a depth image alone:
/// along every row (x) and column (y), where a smooth surface ends and, a few pixels on, another
/// one at least `jump_mm` nearer or farther begins, the pixels in between are the edge's
/// transitional band: holes (0), or depths between the two surfaces ("mixed" or flying pixels),
/// or depths near one of them. Used on the real D435 recording (docs/simulator.md, "Depth edges")
/// and on the simulator's captures, so the two are compared with one yardstick. @file
#pragma once

#include <array>
#include <vector>

#include "facereg/core/types.hpp"

namespace facereg {

struct DepthEdgeOptions {
  /// Two neighbours lie on one smooth surface when their depths differ by less than
  /// max(step_mm, step_rel * z): a surface up to ~75 deg from the view at 1 m and the D4's
  /// neighbour-to-neighbour noise (its errors are correlated over the matching window) pass.
  double step_mm = 4.0, step_rel = 0.015;
  double jump_mm = 30.0;  ///< the surfaces either side differ by more than this (and 3 steps)
  int max_band_px = 24;   ///< wider transitional bands are not one edge (the stereo shadow of a near object can be ~20 px)
};

/// The edges of one direction and one order (near surface first or far surface first).
struct EdgeBandStats {
  static constexpr int kMaxBand = 32;
  static constexpr int kBins = 14;                      ///< t = (z - near) / (far - near) in bins of 0.1 from -0.2 to 1.2
  int edges = 0;                                        ///< edges found
  std::array<int, kMaxBand + 1> band{};                 ///< edges by transitional pixel count (0 = a clean step)
  int holes = 0;                                        ///< transitional pixels without depth
  int valid = 0;                                        ///< transitional pixels with depth
  std::array<int, kBins> t{};                           ///< valid transitional pixels by t (clamped into the end bins)
  double mean_band_px() const;                          ///< mean transitional pixels per edge
  int between(double lo = 0.1, double hi = 0.9) const;  ///< valid transitional pixels with t in [lo, hi)
};

struct DepthEdgeStats {
  /// x: along rows; y: along columns. near_first: the near surface at the smaller coordinate (the
  /// near object's right edge in x, its bottom edge in y); far_first the other side. The left-
  /// imager-referenced stereo shadow falls where the far surface is left of the near one (x far_first).
  EdgeBandStats x_near_first, x_far_first, y_near_first, y_far_first;
};

/// One edge found: where the near surface's last pixel is, and its band.
struct DepthEdge {
  int x = 0, y = 0;        ///< the near surface's last pixel before the band
  bool along_x = true;     ///< found along a row (else a column)
  bool near_first = true;  ///< the near surface at the smaller coordinate
  int band = 0;            ///< transitional pixels
  double near_mm = 0, far_mm = 0;
};

/// The statistics of `depth` (depth units of unit_mm millimetres, 0 = no data); `edges`, when
/// given, receives every edge counted.
DepthEdgeStats measure_depth_edges(const Image<uint16_t>& depth, double unit_mm, const DepthEdgeOptions& options = {},
                                   std::vector<DepthEdge>* edges = nullptr);

}  // namespace facereg
