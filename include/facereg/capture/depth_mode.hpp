/// The D415's depth modes: the depth imagers' focal length at each output resolution and the
/// nearest depth each can see (Min-Z). Intel's figures (docs/simulator.md, "Depth modes and Min-Z"):
/// the imagers' native 1280 x 720 at HFOV 65 deg (f = 1004.7 px); a lower mode is the same field
/// scaled, so f scales with it; the stereo matcher searches a disparity range of 126 px starting at
/// the disparity shift, so nothing nearer than Min-Z = f * B / (126 + shift) gets a depth. @file
#pragma once

#include <string>

namespace facereg {

struct DepthMode {
  int width = 1280, height = 720;
  double disparity_shift_px = 0;  ///< the D4's "disparity shift": moves the search window nearer
};

inline constexpr double kD415NativeDepthFocalPx = 1004.7;  ///< 640 / tan(32.5 deg), at 1280 x 720
inline constexpr double kD415BaselineMm = 55.0;
inline constexpr double kD4DisparityRangePx = 126.0;  ///< the disparity search range (Intel's Min-Z formula)

/// The depth imagers' focal length (px) at `mode`: the native one scaled by W / 1280, the field's
/// width kept (665.6 px at 848 x 480: 1280 / 848 = 1.51 x the noise per mm; as simulate --bag drew
/// its depth camera before depth modes). `native_focal_px` is the unit's own at 1280 x 720.
double depth_mode_focal_px(const DepthMode& mode, double native_focal_px = kD415NativeDepthFocalPx);

/// The nearest depth (mm) with depth at a depth focal length (px): f * B / (range + shift).
double depth_min_z_mm(double depth_focal_px, double disparity_shift_px = 0, double baseline_mm = kD415BaselineMm);

/// Whether the mode's size is one the simulator and the readers take: 16..4096 px each way.
bool depth_mode_in_range(const DepthMode& mode);

/// "1280x720"; parse_depth_mode reads that form back (false when it is not W x H in range).
std::string depth_mode_text(const DepthMode& mode);
const char* const kDepthModeHelp = "the depth imagers' resolution, WxH (1280x720 native; 848x480, 640x360, ...)";
bool parse_depth_mode(const char* text, DepthMode& mode);

}  // namespace facereg
