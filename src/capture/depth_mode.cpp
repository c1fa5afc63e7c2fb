// The D415's depth modes: focal length and Min-Z (depth_mode.hpp).
#include "facereg/capture/depth_mode.hpp"

#include <cstdio>

namespace facereg {

double depth_mode_focal_px(const DepthMode& mode, double native_focal_px) { return native_focal_px * mode.width / 1280.0; }

double depth_min_z_mm(double depth_focal_px, double disparity_shift_px, double baseline_mm) {
  return depth_focal_px * baseline_mm / (kD4DisparityRangePx + disparity_shift_px);
}

bool parse_depth_mode(const char* text, DepthMode& mode) {
  int w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(text, "%dx%d%c", &w, &h, &tail) != 2 || w < 16 || h < 16 || w > 4096 || h > 4096) return false;
  mode.width = w;
  mode.height = h;
  return true;
}

}  // namespace facereg
