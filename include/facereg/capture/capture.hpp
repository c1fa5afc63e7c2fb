/// One RGB-D capture in the Open3D RealSense recorder layout (see DEVELOPERS.md):
/// camera_intrinsic.json, color/NNNNNN.{jpg,png}, depth/NNNNNN.png (uint16, aligned to colour). @file
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "facereg/core/types.hpp"
#include "facereg/render/rasterize.hpp"

namespace facereg {

struct Capture {
  PinholeCamera camera;        ///< colour intrinsics; depth is aligned to colour
  double depth_scale = 0.001;  ///< metres per depth unit
  /// The depth imagers' focal length (px) in the mode the depth was recorded at (depth_mode.hpp:
  /// it sets the noise per mm of depth, the noise correlation's width and Min-Z); 0 = not known
  /// (a folder without "depth_focal_px": taken as the native 1280 x 720's where needed).
  double depth_focal_px = 0;
  Image<Rgb> color;
  Image<uint16_t> depth;  ///< 0 = no data
  double depth_mm(int x, int y) const { return depth(x, y) * depth_scale * 1000.0; }
};

/// Between frames of one camera, a pixel whose depth changes by more than this (at depth z_mm) is
/// on another surface -- flicker at an edge, a head moved by centimetres -- not noise: what
/// fuse_frames leaves out of a pixel's mean and what the stillness check counts as a jump.
inline double frame_depth_jump_mm(double z_mm) { return std::max(10.0, 0.02 * z_mm); }

/// Every valid depth pixel back-projected into the camera frame (mm), in pixel order; without
/// the pixels `skip` marks (non-zero), when given (e.g. find_occluders).
std::vector<Vec3> depth_points(const Capture& capture, const Image<uint8_t>* skip = nullptr);

/// Number of frames in a capture folder (counted from depth/). Throws InputError.
int count_frames(const std::string& dir);
/// Reads frame `frame` (0-based index into the sorted depth/ and color/ files). Throws InputError
/// naming the file and the problem (missing, corrupt, size not matching the intrinsics, all-zero depth).
/// `with_color` false: the depth alone (color left empty, its file not looked for): the later
/// frames of a fusion, whose colour is not used (fuse_frames takes the first frame's).
Capture read_capture(const std::string& dir, int frame = 0, bool with_color = true);
/// Writes `capture` as frame `frame` (color as PNG), each file written whole or not at all
/// (output_file.hpp). Creates folders as needed.
void write_capture(const std::string& dir, const Capture& capture, int frame = 0);
/// Removes what read_capture would take for frames of a capture folder (camera_intrinsic.json,
/// color/*.{png,jpg,jpeg}, depth/*.png): a capture written into a used folder holds only its own
/// frames. Absent folder is fine; InputError naming a file that cannot be removed.
void clear_capture(const std::string& dir);

}  // namespace facereg
