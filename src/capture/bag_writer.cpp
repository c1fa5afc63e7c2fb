// Writing a recording in librealsense's .bag layout (docs/bag.md) with rosbag's own writer,
// LZ4 chunks: what the simulator produces, and what BagReader reads back.
#include <console_bridge/console.h>
#include <geometry_msgs/Transform.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Float32.h>
#include <std_msgs/UInt32.h>

#include <cmath>

#include "facereg/capture/bag.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/output_file.hpp"
#include "realsense_msgs.hpp"

namespace facereg {
namespace {

constexpr const char* kDepthStream = "/device_0/sensor_0/Depth_0";
constexpr const char* kColorStream = "/device_0/sensor_1/Color_0";
constexpr uint32_t kFileVersion = 3;  // librealsense's current layout
constexpr uint32_t kFps = 30;

sensor_msgs::CameraInfo camera_info(const StreamCamera& c) {
  sensor_msgs::CameraInfo ci;
  ci.width = static_cast<uint32_t>(c.pinhole.width);
  ci.height = static_cast<uint32_t>(c.pinhole.height);
  ci.distortion_model = distortion_model_name(c.distortion.model);
  ci.D.assign(c.distortion.coeffs.begin(), c.distortion.coeffs.end());
  ci.K = {c.pinhole.fx, 0, c.pinhole.cx, 0, c.pinhole.fy, c.pinhole.cy, 0, 0, 1};
  return ci;
}

geometry_msgs::Transform transform(const Rigid& mm) {
  geometry_msgs::Transform tf;
  const Eigen::Quaterniond q(mm.linear());
  tf.rotation.w = q.w();
  tf.rotation.x = q.x();
  tf.rotation.y = q.y();
  tf.rotation.z = q.z();
  tf.translation.x = mm.translation().x() / 1000.0;
  tf.translation.y = mm.translation().y() / 1000.0;
  tf.translation.z = mm.translation().z() / 1000.0;
  return tf;
}

// An image message of `image` in `encoding` (`bytes` per pixel, written by `put(pixel, out)`).
template <typename T, typename Put>
sensor_msgs::Image image_message(const Image<T>& image, const ros::Time& t, uint32_t seq, const char* encoding, int bytes, const Put& put) {
  sensor_msgs::Image im;
  im.header.seq = seq;
  im.header.stamp = t;
  im.header.frame_id = "0";
  im.width = static_cast<uint32_t>(image.width);
  im.height = static_cast<uint32_t>(image.height);
  im.encoding = encoding;
  im.is_bigendian = 0;
  im.step = static_cast<uint32_t>(bytes * image.width);
  im.data.resize(static_cast<size_t>(im.step) * image.height);
  for (size_t i = 0; i < image.data.size(); ++i) put(image.data[i], &im.data[bytes * i]);
  return im;
}

}  // namespace

namespace {

// The recording into `file` (the temporary of `path`, which the messages name).
void write_bag_file(const std::string& path, const std::string& file, const BagRecording& rec) {
  try {
    rosbag::Bag bag(file, rosbag::bagmode::Write);
    bag.setCompression(rosbag::compression::LZ4);
    const ros::Time info_time = ros::TIME_MIN;  // librealsense writes static information at the first instant
    std_msgs::UInt32 version;
    version.data = kFileVersion;
    bag.write("/file_version", info_time, version);
    auto key_value = [&](const std::string& topic, const std::string& key, const std::string& value) {
      bag.write(topic, info_time, rsmsg::KeyValue{key, value});
    };
    key_value("/device_0/info", "Name", rec.device);
    key_value("/device_0/sensor_0/info", "Name", "Stereo Module");
    key_value("/device_0/sensor_1/info", "Name", "RGB Camera");
    bag.write(std::string(kDepthStream) + "/info", info_time, rsmsg::StreamInfo{kFps, "mono16", 1});
    bag.write(std::string(kColorStream) + "/info", info_time, rsmsg::StreamInfo{kFps, "rgb8", 1});
    bag.write(std::string(kDepthStream) + "/info/camera_info", info_time, camera_info(rec.depth_camera));
    bag.write(std::string(kColorStream) + "/info/camera_info", info_time, camera_info(rec.color_camera));
    std_msgs::Float32 units;
    units.data = static_cast<float>(rec.depth_units);
    bag.write("/device_0/sensor_0/option/Depth Units/value", info_time, units);
    // Extrinsics against the reference stream, the depth stream itself (as librealsense records).
    bag.write(std::string(kDepthStream) + "/tf/0", info_time, transform(Rigid::Identity()));
    bag.write(std::string(kColorStream) + "/tf/0", info_time, transform(rec.depth_to_color));

    for (size_t f = 0; f < rec.depth.size(); ++f) {
      const ros::Time t(rec.times_s[f]);
      const auto seq = static_cast<uint32_t>(f);
      bag.write(std::string(kDepthStream) + "/image/data", t,
                image_message(rec.depth[f], t, seq, "mono16", 2, [](uint16_t d, uint8_t* out) {
                  out[0] = static_cast<uint8_t>(d & 0xff);  // little-endian
                  out[1] = static_cast<uint8_t>(d >> 8);
                }));
      bag.write(std::string(kColorStream) + "/image/data", t,
                image_message(rec.color[f], t, seq, "rgb8", 3, [](const Rgb& c, uint8_t* out) {
                  out[0] = c.r;
                  out[1] = c.g;
                  out[2] = c.b;
                }));
    }
    bag.close();
  } catch (const std::exception& e) {
    throw InputError(path + ": cannot write the bag (" + e.what() + ")");
  }
}

}  // namespace

void write_bag(const std::string& path, const BagRecording& rec) {
  if (rec.depth.size() != rec.color.size() || rec.depth.size() != rec.times_s.size() || rec.depth.empty())
    throw InputError(path + ": a recording needs as many depth and colour frames as times, and at least one");
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  write_atomically(path, [&](const std::string& temporary) { write_bag_file(path, temporary, rec); });
}

}  // namespace facereg
