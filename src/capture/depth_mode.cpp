// The D415's depth modes: focal length and Min-Z (depth_mode.hpp).
#include "facereg/capture/depth_mode.hpp"

#include <cstdio>

namespace facereg {

double depth_mode_focal_px(const DepthMode& mode, double native_focal_px) { return native_focal_px * mode.width / 1280.0; }

double depth_min_z_mm(double depth_focal_px, double disparity_shift_px, double baseline_mm) {
  return depth_focal_px * baseline_mm / (kD4DisparityRangePx + disparity_shift_px);
}

bool depth_mode_in_range(const DepthMode& m) { return m.width >= 16 && m.height >= 16 && m.width <= 4096 && m.height <= 4096; }

std::string depth_mode_text(const DepthMode& m) { return std::to_string(m.width) + "x" + std::to_string(m.height); }

bool parse_depth_mode(const char* text, DepthMode& mode) {
  DepthMode m = mode;
  char tail = 0;
  if (std::sscanf(text, "%dx%d%c", &m.width, &m.height, &tail) != 2 || !depth_mode_in_range(m)) return false;
  mode = m;
  return true;
}

}  // namespace facereg
