// Reading a RealSense .bag (docs/bag.md): streams found by their topics, intrinsics from
// camera_info, depth units from the depth sensor's option, depth->colour from the streams'
// tf (both relative to the recording's reference stream), frames paired nearest in bag time.
// rosbag reports problems by exceptions (and console_bridge lines): both stop here, as one
// InputError naming the file.
#include <console_bridge/console.h>
#include <geometry_msgs/Transform.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Float32.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>

#include "facereg/capture/bag.hpp"
#include "facereg/core/error.hpp"
#include "realsense_msgs.hpp"

namespace facereg {
namespace {

namespace fs = std::filesystem;

constexpr double kDefaultDepthUnits = 0.001;  // librealsense's default: 1 mm

// The rigid transform of a tf message, in mm.
Rigid to_rigid(const geometry_msgs::Transform& tf) {
  Eigen::Quaterniond q(tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z);
  Rigid r = Rigid::Identity();
  r.linear() = q.normalized().toRotationMatrix();
  r.translation() = 1000.0 * Vec3(tf.translation.x, tf.translation.y, tf.translation.z);
  return r;
}

// The value of field `name` in a record header (fields: 32-bit length, then "name=value"), or "".
std::string header_field(const std::string& header, const std::string& name) {
  size_t at = 0;
  while (at + 4 <= header.size()) {
    uint32_t len;
    std::memcpy(&len, header.data() + at, 4);
    if (len > header.size() - at - 4) break;
    const std::string field = header.substr(at + 4, len);
    if (field.size() > name.size() && field.compare(0, name.size() + 1, name + "=") == 0) return field.substr(name.size() + 1);
    at += 4 + len;
  }
  return "";
}

uint64_t field_u64(const std::string& value) {
  uint64_t v = 0;
  if (value.size() == 8) std::memcpy(&v, value.data(), 8);
  return value.size() == 8 ? v : UINT64_MAX;
}

// A record header is fields of a 32-bit length then "name=value", tiling it exactly (rosbag's
// parser reads a field's length without checking it against the header's).
bool fields_tile(const std::string& header) {
  size_t at = 0;
  while (at < header.size()) {
    uint32_t len;
    if (header.size() - at < 4) return false;
    std::memcpy(&len, header.data() + at, 4);
    if (len > header.size() - at - 4 || header.find('=', at + 4) >= at + 4 + len) return false;
    at += 4 + len;
  }
  return true;
}

bool read_u32(std::ifstream& in, uint64_t at, uint32_t& v) {
  in.seekg(static_cast<std::streamoff>(at));
  return static_cast<bool>(in.read(reinterpret_cast<char*>(&v), 4));
}

// The records (32-bit header length, header, 32-bit data length, data) in [begin, end) of the
// file (`within` names that span in the message), each inside it with a well-formed header;
// `visit(start, header, data_at, data_len)` returns "" or what is wrong. Reads the headers
// only, skipping the data.
template <typename Visit>
std::string walk_records(std::ifstream& in, uint64_t begin, uint64_t end, const char* within, const Visit& visit) {
  for (uint64_t at = begin; at < end;) {
    const std::string record = "the record at byte " + std::to_string(at);
    uint32_t header_len = 0, data_len = 0;
    if (!read_u32(in, at, header_len) || header_len > end - at - 4 || end - at - 4 - header_len < 4)
      return record + " runs past the end of " + within;
    std::string header(header_len, '\0');
    const uint64_t data_at = at + 8 + header_len;
    if (!in.read(header.data(), header_len) || !read_u32(in, data_at - 4, data_len) || data_len > end - data_at)
      return record + " declares " + std::to_string(data_len) + " bytes of data, past the end of " + within;
    if (!fields_tile(header)) return record + " has a malformed header";
    if (const std::string wrong = visit(at, header, data_at, data_len); !wrong.empty()) return wrong;
    at = data_at + data_len;
  }
  return "";
}

// The bag's records must lie inside the file (and an uncompressed chunk's inside the chunk)
// with well-formed headers, and the positions rosbag seeks to (the bag header's index_pos, each
// chunk info's chunk_pos) must be where a record starts: rosbag allocates whatever length it
// reads there (a lying length: 4 GB from an 11 KB file) and parses header fields past their
// header's end. LZ4/BZ2 chunks are checked by rosbag after decompressing (not here). Returns ""
// or what is wrong.
std::string check_record_layout(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const uint64_t size = fs::file_size(path, ec);
  if (ec) return "cannot read its size";
  std::set<uint64_t> starts;
  std::vector<uint64_t> seeks;
  const auto any = [](uint64_t, const std::string&, uint64_t, uint32_t) { return std::string(); };
  const std::string wrong = walk_records(
      in, 13, size, "the file", [&](uint64_t at, const std::string& header, uint64_t data_at, uint32_t data_len) {  // 13: "#ROSBAG V2.0\n"
        starts.insert(at);
        const std::string op = header_field(header, "op");
        if (op == "\x03") seeks.push_back(field_u64(header_field(header, "index_pos")));
        if (op == "\x06") seeks.push_back(field_u64(header_field(header, "chunk_pos")));
        if (op == "\x05" && header_field(header, "compression") == "none")
          return walk_records(in, data_at, data_at + data_len, "its chunk", any);
        return std::string();
      });
  if (!wrong.empty()) return wrong;
  starts.insert(size);  // an empty index (a bag being written) starts at the end
  for (uint64_t seek : seeks)
    if (!starts.count(seek)) return "an index points to byte " + std::to_string(seek) + ", where no record starts";
  return "";
}

}  // namespace

bool is_bag_path(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".bag";
}

struct BagReader::Impl {
  rosbag::Bag bag;
  BagInfo info;
  std::vector<rosbag::MessageInstance> depth_frames, color_frames;
  std::vector<int> color_for_depth;
  std::unique_ptr<DepthAligner> aligner;

  [[noreturn]] void fail(const std::string& what) const { throw InputError(info.path + ": " + what); }

  // The first message on `topic` of type T, or null.
  template <typename T>
  boost::shared_ptr<T> first(const std::string& topic) const {
    rosbag::View view(bag, rosbag::TopicQuery(topic));
    for (const rosbag::MessageInstance& m : view)
      if (auto p = m.instantiate<T>()) return p;
    return nullptr;
  }

  StreamCamera camera(const std::string& stream, const std::string& what) const {
    const std::string topic = stream + "/info/camera_info";
    const auto ci = first<sensor_msgs::CameraInfo>(topic);
    if (!ci) fail("no camera_info for the " + what + " stream (" + topic + ")");
    StreamCamera c;
    c.pinhole.width = static_cast<int>(ci->width);
    c.pinhole.height = static_cast<int>(ci->height);
    c.pinhole.fx = ci->K[0];
    c.pinhole.fy = ci->K[4];
    c.pinhole.cx = ci->K[2];
    c.pinhole.cy = ci->K[5];
    if (c.pinhole.width <= 0 || c.pinhole.height <= 0 || c.pinhole.width > 100000 || c.pinhole.height > 100000 || !(c.pinhole.fx > 0) ||
        !(c.pinhole.fy > 0) || !std::isfinite(c.pinhole.cx) || !std::isfinite(c.pinhole.cy))
      fail(topic + ": needs a size and finite fx, fy > 0, cx, cy (K)");
    if (!parse_distortion_model(ci->distortion_model, c.distortion.model))
      fail(topic + ": unknown distortion model \"" + ci->distortion_model + "\"");
    for (size_t i = 0; i < ci->D.size() && i < 5; ++i) c.distortion.coeffs[i] = ci->D[i];
    return c;
  }

  // The stream's extrinsics against the recording's reference stream (<stream>/tf/<ref>).
  bool reference_to(const std::string& stream, Rigid& out) const {
    rosbag::View all(bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections())
      if (c->topic.rfind(stream + "/tf/", 0) == 0)
        if (const auto tf = first<geometry_msgs::Transform>(c->topic)) {
          out = to_rigid(*tf);
          return true;
        }
    return false;
  }

  void open(const std::string& path) {
    info.path = path;
    std::error_code ec;
    if (!fs::exists(path, ec)) fail("missing");
    if (!fs::is_regular_file(path, ec)) fail("not a file");
    {
      char magic[13] = {};
      std::ifstream(path, std::ios::binary).read(magic, sizeof magic);
      if (std::string(magic, sizeof magic) != "#ROSBAG V2.0\n") fail("not a ROS bag (it does not start with \"#ROSBAG V2.0\")");
    }
    if (const std::string damage = check_record_layout(path); !damage.empty()) fail("a truncated or damaged ROS bag (" + damage + ")");
    try {
      bag.open(path, rosbag::bagmode::Read);
    } catch (const std::exception& e) {
      fail(std::string("a truncated or damaged ROS bag (") + e.what() + ")");
    }
    // Streams by topic: /device_D/sensor_S/{Depth,Color}_N/image/data (the lowest one of each).
    const std::regex image_topic(R"(^(/device_\d+/sensor_\d+)/(Depth|Color)_\d+/image/data$)");
    std::string depth_sensor;
    bool realsense = false;
    {
      rosbag::View all(bag);
      for (const rosbag::ConnectionInfo* c : all.getConnections()) {
        realsense |= c->topic.rfind("/device_", 0) == 0;
        std::smatch m;
        if (c->datatype != "sensor_msgs/Image" || !std::regex_match(c->topic, m, image_topic)) continue;
        std::string& topic = m[2] == "Depth" ? info.depth_topic : info.color_topic;
        if (topic.empty() || c->topic < topic) topic = c->topic;
        if (m[2] == "Depth" && topic == c->topic) depth_sensor = m[1];
      }
    }
    if (!realsense) fail("a ROS bag but not a RealSense recording (no /device_N/... topics)");
    if (info.depth_topic.empty()) fail("no depth stream (no /device_N/sensor_N/Depth_N/image/data topic)");
    if (info.color_topic.empty()) fail("no colour stream (no /device_N/sensor_N/Color_N/image/data topic)");
    const std::string depth_stream = info.depth_topic.substr(0, info.depth_topic.size() - std::strlen("/image/data"));
    const std::string color_stream = info.color_topic.substr(0, info.color_topic.size() - std::strlen("/image/data"));
    info.depth_camera = camera(depth_stream, "depth");
    info.color_camera = camera(color_stream, "colour");

    info.depth_units = kDefaultDepthUnits;
    if (const auto units = first<std_msgs::Float32>(depth_sensor + "/option/Depth Units/value")) {
      if (!(units->data > 0) || !std::isfinite(units->data) || units->data > 1)
        fail(depth_sensor + "/option/Depth Units/value: " + std::to_string(units->data) + " is not a depth unit in metres");
      info.depth_units = units->data;
      info.depth_units_from_bag = true;
    }

    Rigid ref_to_depth = Rigid::Identity(), ref_to_color = Rigid::Identity();
    const bool have_depth_tf = reference_to(depth_stream, ref_to_depth);
    if (!reference_to(color_stream, ref_to_color)) fail("no depth->colour extrinsics (no " + color_stream + "/tf/N transform)");
    if (!have_depth_tf) ref_to_depth = Rigid::Identity();  // the depth stream is the reference
    info.depth_to_color = ref_to_color * ref_to_depth.inverse();

    for (auto* stream : {&depth_frames, &color_frames}) {
      const std::string& topic = stream == &depth_frames ? info.depth_topic : info.color_topic;
      rosbag::View view(bag, rosbag::TopicQuery(topic));
      for (const rosbag::MessageInstance& m : view) {
        stream->push_back(m);
        (stream == &depth_frames ? info.depth_times_s : info.color_times_s).push_back(m.getTime().toSec());
      }
    }
    if (depth_frames.empty()) fail("no depth frames on " + info.depth_topic);
    if (color_frames.empty()) fail("no colour frames on " + info.color_topic);
    // camera_info's size makes the aligner's tables (a ray per depth pixel) and the colour
    // images: a size the frames cannot hold (100000 x 100000 beside 8x6 frames) is refused here,
    // before those are made, so what is allocated stays in proportion to the file.
    check_holds(depth_frames.front(), info.depth_camera.pinhole, 2, "depth");
    check_holds(color_frames.front(), info.color_camera.pinhole, 3, "colour");
    // Nearest colour frame in time for each depth frame (both lists are in time order).
    for (double t : info.depth_times_s) {
      const auto& ct = info.color_times_s;
      auto it = std::lower_bound(ct.begin(), ct.end(), t);
      size_t i = static_cast<size_t>(it - ct.begin());
      if (i == ct.size() || (i > 0 && t - ct[i - 1] <= ct[i] - t)) --i;
      color_for_depth.push_back(static_cast<int>(i));
    }
    if (const auto name =
            [&] {
              rosbag::View view(bag, rosbag::TopicQuery("/device_0/info"));
              for (const rosbag::MessageInstance& m : view)
                if (auto kv = m.instantiate<rsmsg::KeyValue>(); kv && kv->key == "Name") return kv->value;
              return std::string();
            }();
        !name.empty())
      info.device = name;

    StreamCamera color_pinhole = info.color_camera;  // colour is undistorted before depth lands on it
    color_pinhole.distortion = {};
    aligner = std::make_unique<DepthAligner>(info.depth_camera, color_pinhole, info.depth_to_color);
  }

  void check_holds(const rosbag::MessageInstance& m, const PinholeCamera& cam, int bytes_per_pixel, const std::string& what) const {
    const size_t need = static_cast<size_t>(cam.width) * static_cast<size_t>(cam.height) * static_cast<size_t>(bytes_per_pixel);
    if (m.size() < need)
      fail(m.getTopic() + ": its first frame holds " + std::to_string(m.size()) + " bytes, fewer than the " + std::to_string(cam.width) +
           "x" + std::to_string(cam.height) + " " + what + " pixels of its camera_info need");
  }

  void check_frame(int frame) const {
    if (frame < 0 || frame >= static_cast<int>(depth_frames.size()))
      fail("frame " + std::to_string(frame) + " requested but the bag holds " + std::to_string(depth_frames.size()) + " depth frames");
  }

  boost::shared_ptr<sensor_msgs::Image> image(const rosbag::MessageInstance& m, const std::string& what) const {
    auto img = m.instantiate<sensor_msgs::Image>();
    if (!img) fail(what + ": cannot decode the sensor_msgs/Image on " + m.getTopic());
    return img;
  }

  // Depth units of one frame: newer librealsense appends a float32 after the image.
  double frame_units(const rosbag::MessageInstance& m, const sensor_msgs::Image& img) const {
    if (m.size() != ros::serialization::serializationLength(img) + sizeof(float)) return info.depth_units;
    std::vector<uint8_t> raw(m.size());
    ros::serialization::OStream s(raw.data(), static_cast<uint32_t>(raw.size()));
    m.write(s);
    float units;
    std::memcpy(&units, raw.data() + raw.size() - sizeof(float), sizeof(float));
    return units > 0 && units < 1 && std::isfinite(units) ? units : info.depth_units;
  }

  void check_image(const sensor_msgs::Image& img, const PinholeCamera& cam, int bytes_per_pixel, const std::string& what) const {
    if (static_cast<int>(img.width) != cam.width || static_cast<int>(img.height) != cam.height)
      fail(what + " is " + std::to_string(img.width) + "x" + std::to_string(img.height) + " but its camera_info says " +
           std::to_string(cam.width) + "x" + std::to_string(cam.height));
    if (img.step < img.width * static_cast<uint32_t>(bytes_per_pixel) || img.data.size() < static_cast<size_t>(img.step) * img.height)
      fail(what + " holds fewer bytes than its size and encoding \"" + img.encoding + "\" need");
  }

  Image<uint16_t> depth(int frame, double* units) const {
    check_frame(frame);
    const std::string what = "depth frame " + std::to_string(frame);
    const auto img = image(depth_frames[frame], what);
    if (img->encoding != "mono16" && img->encoding != "16UC1")
      fail(what + ": encoding \"" + img->encoding + "\" is not 16-bit depth (mono16 / 16UC1)");
    const PinholeCamera& cam = info.depth_camera.pinhole;
    check_image(*img, cam, 2, what);
    Image<uint16_t> out(cam.width, cam.height);
    for (int y = 0; y < cam.height; ++y) {
      const uint8_t* row = img->data.data() + static_cast<size_t>(y) * img->step;
      for (int x = 0; x < cam.width; ++x) {
        const uint8_t lo = row[2 * x + (img->is_bigendian ? 1 : 0)], hi = row[2 * x + (img->is_bigendian ? 0 : 1)];
        out(x, y) = static_cast<uint16_t>(lo | hi << 8);
      }
    }
    if (units) *units = frame_units(depth_frames[frame], *img);
    return out;
  }

  Image<Rgb> color(int index) const {
    const std::string what = "colour frame " + std::to_string(index);
    const auto img = image(color_frames[index], what);
    const std::map<std::string, std::array<int, 4>> layouts = {
        {"rgb8", {3, 0, 1, 2}}, {"bgr8", {3, 2, 1, 0}}, {"rgba8", {4, 0, 1, 2}}, {"bgra8", {4, 2, 1, 0}}};  // bytes, r, g, b
    const auto layout = layouts.find(img->encoding);
    if (layout == layouts.end()) fail(what + ": encoding \"" + img->encoding + "\" is not 8-bit colour (rgb8, bgr8, rgba8, bgra8)");
    const auto [n, r, g, b] = layout->second;
    const PinholeCamera& cam = info.color_camera.pinhole;
    check_image(*img, cam, n, what);
    Image<Rgb> out(cam.width, cam.height);
    for (int y = 0; y < cam.height; ++y) {
      const uint8_t* row = img->data.data() + static_cast<size_t>(y) * img->step;
      for (int x = 0; x < cam.width; ++x) out(x, y) = {row[n * x + r], row[n * x + g], row[n * x + b]};
    }
    return out;
  }
};

BagReader::BagReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);  // its lines would break "one line per error"
  try {
    impl_->open(path);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path + ": cannot read the bag (" + e.what() + ")");
  }
}

BagReader::~BagReader() = default;

const BagInfo& BagReader::info() const { return impl_->info; }
int BagReader::frames() const { return static_cast<int>(impl_->depth_frames.size()); }

int BagReader::color_index(int frame) const {
  impl_->check_frame(frame);
  return impl_->color_for_depth[frame];
}

Image<uint16_t> BagReader::raw_depth(int frame) const {
  try {
    return impl_->depth(frame, nullptr);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(impl_->info.path + ": cannot read depth frame " + std::to_string(frame) + " (" + e.what() + ")");
  }
}

Capture BagReader::read(int frame) const {
  try {
    Capture cap;
    double units = impl_->info.depth_units;
    const Image<uint16_t> raw = impl_->depth(frame, &units);
    cap.camera = impl_->info.color_camera.pinhole;
    cap.depth_scale = units;
    cap.depth_focal_px = impl_->info.depth_camera.pinhole.fx;  // the recorded mode's: its noise, correlation and Min-Z
    cap.depth = impl_->aligner->align(raw, units);
    cap.color = undistort_image(impl_->color(impl_->color_for_depth[frame]), impl_->info.color_camera);
    if (std::none_of(cap.depth.data.begin(), cap.depth.data.end(), [](uint16_t d) { return d != 0; }))
      impl_->fail("depth frame " + std::to_string(frame) + " has no depth inside the colour image");
    return cap;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(impl_->info.path + ": cannot read frame " + std::to_string(frame) + " (" + e.what() + ")");
  }
}

}  // namespace facereg
