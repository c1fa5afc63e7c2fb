/// RealSense .bag recordings (ROS 1 bag v2.0 in librealsense's topic layout, docs/bag.md), read
/// and written with Debian's rosbag_storage. Reading gives the same Capture as a capture folder:
/// colour intrinsics, depth aligned to colour (align_depth.hpp), depth_scale = the depth units. @file
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "facereg/capture/align_depth.hpp"
#include "facereg/capture/capture.hpp"

namespace facereg {

/// True when `path` names a .bag file (by extension; the content is checked when read).
bool is_bag_path(const std::string& path);

/// What a bag says about its two streams.
struct BagInfo {
  std::string path;
  std::string device;                    ///< /device_0/info "Name", "" if absent
  std::string depth_topic, color_topic;  ///< the image/data topics used
  StreamCamera depth_camera, color_camera;
  Rigid depth_to_color = Rigid::Identity();          ///< depth point (mm) -> colour point (mm)
  double depth_units = 0.001;                        ///< metres per depth unit
  bool depth_units_from_bag = false;                 ///< false: the 0.001 m default
  std::vector<double> depth_times_s, color_times_s;  ///< header stamps, in bag order
};

/// One recording opened for reading. Every failure (not a bag, truncated, a stream or its
/// camera_info missing, an image that does not match) is an InputError naming the file.
class BagReader {
 public:
  explicit BagReader(const std::string& path);
  ~BagReader();
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  const BagInfo& info() const;
  int frames() const;  ///< depth frames
  /// Depth frame `frame` aligned to colour, with the colour frame nearest to it in time.
  Capture read(int frame) const;
  /// The depth frame as recorded (depth camera's own grid, depth units).
  Image<uint16_t> raw_depth(int frame) const;
  /// Index of the colour frame read with depth frame `frame`.
  int color_index(int frame) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A recording to write in librealsense's layout (the simulator's): frames pair depth[i] with
/// color[i] at times_s[i]; depth at depth_camera's size in depth_units, colour 8-bit RGB.
struct BagRecording {
  StreamCamera depth_camera, color_camera;
  Rigid depth_to_color = Rigid::Identity();
  double depth_units = 0.001;
  std::string device = "Intel RealSense D415 (facereg simulate)";
  std::vector<Image<uint16_t>> depth;
  std::vector<Image<Rgb>> color;
  std::vector<double> times_s;
};
/// Writes `rec` LZ4-compressed with rosbag's own writer. Throws InputError when it cannot.
void write_bag(const std::string& path, const BagRecording& rec);

}  // namespace facereg
