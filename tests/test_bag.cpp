// RealSense .bag recordings: the real D435 recording read against an independent reading
// (python3-rosbag, tests/bag_reference.py), depth->colour alignment on known geometry, lens
// models, simulated bags read back, and malformed bags refused with one line.
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <std_msgs/String.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "facereg/capture/bag.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/select.hpp"
#include "facereg/simulate/bag_sim.hpp"
#include "reg_fixture.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

namespace fs = std::filesystem;

std::string real_bag() { return test::source_dir() + "/../shared/data/realsense/single_depth_color_640x480.bag"; }

// stdout of tests/bag_reference.py on `bag`, as JSON (run once per bag: it takes seconds).
const nlohmann::json& reference_reading(const std::string& bag) {
  static std::map<std::string, nlohmann::json> readings;
  if (auto it = readings.find(bag); it != readings.end()) return it->second;
  const std::string cmd = std::string(FACEREG_PYTHON) + " " + test::source_dir() + "/tests/bag_reference.py " + bag;
  std::string text;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
    EXPECT_EQ(pclose(p), 0) << cmd;
  }
  return readings[bag] = nlohmann::json::parse(text);
}

void expect_camera(const StreamCamera& c, const nlohmann::json& j) {
  EXPECT_EQ(c.pinhole.width, j["width"].get<int>());
  EXPECT_EQ(c.pinhole.height, j["height"].get<int>());
  EXPECT_DOUBLE_EQ(c.pinhole.fx, j["fx"].get<double>());
  EXPECT_DOUBLE_EQ(c.pinhole.fy, j["fy"].get<double>());
  EXPECT_DOUBLE_EQ(c.pinhole.cx, j["cx"].get<double>());
  EXPECT_DOUBLE_EQ(c.pinhole.cy, j["cy"].get<double>());
  EXPECT_EQ(distortion_model_name(c.distortion.model), j["distortion_model"].get<std::string>());
  for (size_t i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(c.distortion.coeffs[i], j["coeffs"][i].get<double>());
}

TEST(BagReal, MatchesAnIndependentReading) {
  const nlohmann::json& ref = reference_reading(real_bag());
  const BagReader bag(real_bag());
  const BagInfo& i = bag.info();
  expect_camera(i.depth_camera, ref["depth_camera"]);
  expect_camera(i.color_camera, ref["color_camera"]);
  EXPECT_DOUBLE_EQ(i.depth_units, ref["depth_units"].get<double>());
  EXPECT_TRUE(i.depth_units_from_bag);
  EXPECT_EQ(bag.frames(), ref["depth_frames"].get<int>());
  EXPECT_EQ(bag.frames(), 2);
  EXPECT_EQ(static_cast<int>(i.color_times_s.size()), ref["color_frames"].get<int>());
  for (size_t f = 0; f < i.depth_times_s.size(); ++f) EXPECT_NEAR(i.depth_times_s[f], ref["depth_times_s"][f].get<double>(), 1e-9);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(i.depth_to_color.matrix()(r, c), ref["depth_to_color_mm"][r][c].get<double>(), 1e-6);
  // The D435's colour camera ~14 mm from the left imager, rotated < 1 deg.
  EXPECT_NEAR(i.depth_to_color.translation().norm(), 14.34, 0.01);
  EXPECT_LT(rotation_angle_deg(i.depth_to_color.linear()), 1.0);
  EXPECT_EQ(i.device, "Intel RealSense D435");
  // The raw frame decodes to the same values.
  const Image<uint16_t> raw = bag.raw_depth(0);
  std::vector<double> valid;
  for (uint16_t d : raw.data)
    if (d) valid.push_back(d);
  EXPECT_EQ(static_cast<int>(valid.size()), ref["first_depth_valid"].get<int>());
  EXPECT_EQ(median(valid), ref["first_depth_median"].get<double>());
}

// The raw depth pixels whose centres land in the colour image, as colour-frame z (mm). With
// `seen_in` (the aligned capture), only those the colour camera itself sees: the aligned depth at
// the colour pixel their centre lands on is on their surface (the alignment's same-surface rule).
// The others are hidden from the colour camera behind nearer objects (the 14 mm baseline's
// parallax) and can have no colour pixel in any correct alignment: a candidate cause of the
// median gap below, ruled out.
std::vector<double> raw_depth_in_colour_view(const BagInfo& i, const Image<uint16_t>& raw, const Capture* seen_in = nullptr) {
  std::vector<double> z;
  const PinholeCamera& c = i.color_camera.pinhole;
  for (int y = 0; y < raw.height; ++y)
    for (int x = 0; x < raw.width; ++x) {
      if (!raw(x, y)) continue;
      const Vec3 p = i.depth_to_color * (i.depth_camera.ray(x, y) * raw(x, y) * i.depth_units * 1000.0);
      const Eigen::Vector2d px = i.color_camera.project(p);
      if (!(px.x() >= -0.5 && px.y() >= -0.5 && px.x() < c.width - 0.5 && px.y() < c.height - 0.5)) continue;
      if (seen_in) {
        const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
        if (!seen_in->depth.contains(u, v) || !seen_in->depth(u, v) ||
            std::abs(seen_in->depth_mm(u, v) - p.z()) > std::max(8.0, 0.02 * p.z()))
          continue;
      }
      z.push_back(p.z());
    }
  return z;
}

TEST(BagReal, AlignedDepthKeepsTheRawDepth) {
  const nlohmann::json& ref = reference_reading(real_bag());
  const BagReader bag(real_bag());
  const BagInfo& i = bag.info();
  for (int f = 0; f < bag.frames(); ++f) {
    const Capture cap = bag.read(f);
    ASSERT_EQ(cap.depth.width, 640);
    EXPECT_DOUBLE_EQ(cap.depth_scale, i.depth_units);
    EXPECT_DOUBLE_EQ(cap.camera.fx, i.color_camera.pinhole.fx);
    std::vector<double> aligned;
    for (uint16_t d : cap.depth.data)
      if (d) aligned.push_back(d * cap.depth_scale * 1000.0);
    const Image<uint16_t> raw = bag.raw_depth(f);
    const double raw_all = median([&] {
      std::vector<double> v;
      for (uint16_t d : raw.data)
        if (d) v.push_back(d);
      return v;
    }());
    const double raw_in_view = median(raw_depth_in_colour_view(i, raw));
    const double raw_seen = median(raw_depth_in_colour_view(i, raw, &cap));
    // The check (the aligned median within 1 % of the raw depth's) against the raw depth
    // as the colour camera sees it, computed without our aligner (tests/bag_reference.py: each
    // raw pixel weighed by the colour-image area of its piece of surface). Measured, frames 0 / 1:
    // aligned 1543 / 1545 mm, reference 1542.9 / 1544.8 mm, areas 298747 / 299026 colour pixels
    // against 298687 / 299063 (0.02 %).
    const double reference = ref["colour_view_median_mm"][f].get<double>();
    EXPECT_NEAR(median(aligned) / reference, 1.0, 0.003) << "frame " << f << ": aligned " << median(aligned) << " reference " << reference;
    EXPECT_NEAR(aligned.size() / ref["colour_view_area_px"][f].get<double>(), 1.0, 0.005);
    // Unweighted, the raw pixels in the colour view have a 2.1 % higher median (1576 / 1578 mm;
    // all raw pixels 1471 / 1478, the depth view is wider): from 14 mm to the side the colour
    // camera sees the slanted near surfaces (desk, objects at 0.4-1.4 m) ~4 % larger than the
    // depth camera does, and the 1.7 m wall holding 26 % of the pixels makes the median steep
    // (docs/bag.md). Pixels hidden from the colour camera are no part of it (same median).
    EXPECT_NEAR(raw_seen / raw_in_view, 1.0, 0.002);
    EXPECT_NEAR(median(aligned) / raw_in_view, 1.0, 0.03);
    std::printf("frame %d: aligned median %.1f mm, reference %.1f, raw seen by colour %.1f, raw in view %.1f, raw overall %.1f\n", f,
                median(aligned), reference, raw_seen, raw_in_view, raw_all);
    // Every colour pixel in view gets a depth: (613/390)^2 = 2.47 colour pixels per depth pixel.
    const double per_depth_pixel = aligned.size() / static_cast<double>(raw_depth_in_colour_view(i, raw).size());
    EXPECT_GT(per_depth_pixel, 2.44);
    EXPECT_LT(per_depth_pixel, 2.53);
  }
}

// Mean colour gradient across the depth edges of `depth`: high when depth edges sit on the
// colour image's edges.
double edge_agreement(const Image<uint16_t>& depth, const Image<Rgb>& color) {
  auto gray = [&](int x, int y) { return 0.3 * color(x, y).r + 0.59 * color(x, y).g + 0.11 * color(x, y).b; };
  double sum = 0;
  int n = 0;
  for (int y = 1; y + 1 < depth.height; ++y)
    for (int x = 1; x + 1 < depth.width; ++x) {
      const double a = depth(x - 1, y), b = depth(x + 1, y);
      if (a && b && std::abs(a - b) > 0.1 * std::min(a, b)) sum += std::abs(gray(x + 1, y) - gray(x - 1, y)), ++n;
    }
  return n ? sum / n : 0;
}

TEST(BagReal, ExtrinsicsPutDepthEdgesOnColourEdges) {
  const BagReader bag(real_bag());
  const BagInfo& i = bag.info();
  const Capture cap = bag.read(0);
  StreamCamera color = i.color_camera;
  color.distortion = {};
  const Image<uint16_t> unmoved = DepthAligner(i.depth_camera, color, Rigid::Identity()).align(bag.raw_depth(0), i.depth_units);
  // Measured: 62 DN with the recorded extrinsics, 1.2 DN without them.
  EXPECT_GT(edge_agreement(cap.depth, cap.color), 40.0);
  EXPECT_GT(edge_agreement(cap.depth, cap.color), 10 * edge_agreement(unmoved, cap.color));
}

// --- alignment on known geometry ---

// A wall at z = 700 mm (depth camera) with a 100 x 80 mm card at z = 500 mm in front of it.
struct CardScene {
  static constexpr double kWall = 700, kCard = 500, kHalfW = 50, kHalfH = 40;
  // First hit along the ray from `origin` in `dir` (depth-camera frame): z of the hit, card or wall.
  static Vec3 hit(const Vec3& origin, const Vec3& dir, bool& card) {
    const Vec3 c = origin + dir * ((kCard - origin.z()) / dir.z());
    card = std::abs(c.x()) <= kHalfW && std::abs(c.y()) <= kHalfH;
    return card ? c : Vec3(origin + dir * ((kWall - origin.z()) / dir.z()));
  }
};

Image<uint16_t> render_depth(const StreamCamera& cam) {
  Image<uint16_t> d(cam.pinhole.width, cam.pinhole.height);
  for (int y = 0; y < d.height; ++y)
    for (int x = 0; x < d.width; ++x) {
      bool card;
      d(x, y) = static_cast<uint16_t>(std::lround(CardScene::hit(Vec3::Zero(), cam.ray(x, y), card).z()));
    }
  return d;
}

StreamCamera camera(int w, int h, double f) {
  StreamCamera c;
  c.pinhole = {w, h, f, f, 0.5 * (w - 1), 0.5 * (h - 1)};
  return c;
}

TEST(BagAlign, CardAndWallLandAtTheRightColourPixels) {
  Rigid d2c = Rigid::Identity();
  d2c.linear() = Eigen::AngleAxisd(0.4 * M_PI / 180, Vec3(0.3, 1, 0.2).normalized()).toRotationMatrix();
  d2c.translation() = Vec3(15, 0.2, -0.3);
  // Upsampling (depth coarser than colour: every depth pixel fills ~2 x 2 colour pixels) and
  // downsampling (the D415's finer depth: nearest per colour pixel).
  for (const auto& [depth, color] :
       {std::pair{camera(640, 360, 460), camera(1280, 720, 920)}, std::pair{camera(1280, 720, 1004.7), camera(640, 480, 616)}}) {
    const Image<uint16_t> aligned = DepthAligner(depth, color, d2c).align(render_depth(depth), 0.001);
    const Rigid c2d = d2c.inverse();
    // Per colour pixel: what the colour ray hits, and whether the depth camera sees that point.
    int wrong = 0, checked = 0, holes_in_view = 0;
    for (int y = 1; y + 1 < aligned.height; ++y)
      for (int x = 1; x + 1 < aligned.width; ++x) {
        // Labels of the 3x3 neighbourhood: a pixel whose neighbours all agree is > 1 px from an edge.
        int labels[3] = {0, 0, 0};  // wall, card, shadow (seen by colour, hidden from depth)
        double expect_z = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            bool card;
            const Vec3 p = CardScene::hit(c2d.translation(), c2d.linear() * color.ray(x + dx, y + dy), card);
            // Hidden from the depth camera: behind the card from its side, or outside its view.
            bool card_from_depth;
            CardScene::hit(Vec3::Zero(), p.normalized(), card_from_depth);
            const Eigen::Vector2d in_depth = depth.project(p);
            const bool outside = in_depth.x() < -0.5 || in_depth.y() < -0.5 || in_depth.x() >= depth.pinhole.width - 0.5 ||
                                 in_depth.y() >= depth.pinhole.height - 0.5;
            const int label = card ? 1 : (card_from_depth || outside) ? 2 : 0;
            ++labels[label];
            if (dx == 0 && dy == 0) expect_z = label == 2 ? 0 : (d2c * p).z();
          }
        if (labels[0] != 9 && labels[1] != 9 && labels[2] != 9) continue;
        ++checked;
        const double got = aligned(x, y);
        if (expect_z == 0) {
          wrong += got != 0;
        } else {
          holes_in_view += got == 0;
          wrong += std::abs(got - expect_z) > 1.0;  // 1 mm: the depth unit's rounding, twice
        }
      }
    EXPECT_GT(checked, aligned.width * aligned.height * 0.9);
    EXPECT_EQ(wrong, 0) << depth.pinhole.width << " -> " << color.pinhole.width;
    EXPECT_EQ(holes_in_view, 0);
  }
}

TEST(BagAlign, LensModelsRoundTrip) {
  using M = LensDistortion::Model;
  for (M m : {M::kBrownConrady, M::kModifiedBrownConrady, M::kInverseBrownConrady}) {
    LensDistortion d{m, {0.12, -0.05, 0.0015, -0.002, 0.01}};
    for (double x = -0.6; x <= 0.6; x += 0.1)
      for (double y = -0.4; y <= 0.4; y += 0.1) {
        const Eigen::Vector2d p(x, y);
        EXPECT_LT((d.undistort(d.distort(p)) - p).norm(), 1e-9) << distortion_model_name(m);
      }
  }
  // "Inverse" Brown-Conrady undistorts with the polynomial Brown-Conrady distorts with.
  const LensDistortion bc{M::kBrownConrady, {0.12, -0.05, 0.0015, -0.002, 0.01}}, inverse{M::kInverseBrownConrady, bc.coeffs};
  EXPECT_LT((inverse.undistort({0.3, -0.2}) - bc.distort({0.3, -0.2})).norm(), 1e-15);
  EXPECT_GT((bc.distort({0.3, -0.2}) - Eigen::Vector2d(0.3, -0.2)).norm(), 1e-3);
}

// The simulator's face, noise-free: its bag's depth (rendered by the depth imager) aligned to
// colour against the depth the colour camera itself sees (rendered in the colour camera).
TEST(BagAlign, SimulatedFaceMatchesTheColourCameraRendering) {
  SimulateOptions so;
  so.noise = 0;
  so.dropout = 0;
  so.yaw_deg = 15;
  BagSimOptions bo;
  so.depth_mode = {848, 480};  // a D415 mode, coarser than colour: alignment upsamples
  so.width = 1280;
  so.height = 720;
  const BagSimulation sim = simulate_bag(test::prepared_ct().skin, so, bo);
  const BagRecording& rec = sim.recording;
  const Image<uint16_t> aligned = DepthAligner(rec.depth_camera, rec.color_camera, rec.depth_to_color).align(rec.depth[0], rec.depth_units);
  const Image<uint16_t>& truth = sim.color.frames[0].depth;
  const Image<uint8_t>& label = sim.color.scene.label;
  std::vector<double> diff;
  std::vector<std::pair<int, int>> positions;
  int skin = 0, skin_hole = 0;
  for (int y = 2; y + 2 < truth.height; ++y)
    for (int x = 2; x + 2 < truth.width; ++x) {
      // Skin pixels away from depth edges (both renderings valid in a 5x5 neighbourhood).
      bool interior = true;
      for (int dy = -2; dy <= 2 && interior; ++dy)
        for (int dx = -2; dx <= 2 && interior; ++dx)
          interior = truth(x + dx, y + dy) && label(x + dx, y + dy) == static_cast<uint8_t>(SceneLabel::kSkin) &&
                     std::abs(truth(x + dx, y + dy) - truth(x, y)) < 4;
      if (!interior) continue;
      ++skin;
      if (!aligned(x, y)) {
        ++skin_hole;
        continue;
      }
      diff.push_back(aligned(x, y) - double(truth(x, y)));
      positions.emplace_back(x, y);
    }
  ASSERT_GT(skin, 30000);
  std::vector<double> abs_diff;
  for (double d : diff) abs_diff.push_back(std::abs(d));
  // The skin tilts up to ~1.5 mm per colour pixel: a depth pixel's value holds over its whole
  // footprint, so the nearest-footprint error is about half that slope; the bias must be ~0.
  EXPECT_LT(quantile(abs_diff, 0.5), 0.6);
  EXPECT_LT(quantile(abs_diff, 0.95), 2.0);
  EXPECT_LT(std::abs(quantile(diff, 0.5)), 0.25);
  // No systematic offset or tilt: the sub-unit depth->colour correction survives the 1 mm units
  // (plain rounding measured a mean of +0.145 mm and a tilt of 0.0028 mm per pixel).
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < diff.size(); ++k) {
    const Eigen::Vector3d f(1, positions[k].first - 640.0, positions[k].second - 360.0);
    normal += f * f.transpose();
    rhs += f * diff[k];
  }
  const Eigen::Vector3d fit = normal.ldlt().solve(rhs);
  EXPECT_LT(std::abs(fit(0)), 0.03);
  EXPECT_LT(std::abs(fit(1)), 0.0003);
  EXPECT_LT(std::abs(fit(2)), 0.0003);
  EXPECT_LT(skin_hole, skin / 1000);
  std::printf("skin px %d, holes %d, |aligned - colour render| median %.2f p95 %.2f mm; fit %.3f mm + %.5f x + %.5f y mm/px\n", skin,
              skin_hole, quantile(abs_diff, 0.5), quantile(abs_diff, 0.95), fit(0), fit(1), fit(2));
}

// --- writing and reading back ---

BagRecording card_recording(int frames) {
  BagRecording rec;
  rec.depth_camera = camera(640, 360, 460);
  rec.color_camera = camera(1280, 720, 920);
  rec.depth_to_color.translation() = Vec3(15, 0, 0);
  for (int f = 0; f < frames; ++f) {
    rec.depth.push_back(render_depth(rec.depth_camera));
    rec.color.push_back(Image<Rgb>(1280, 720, Rgb{static_cast<uint8_t>(10 * f), 20, 30}));
    rec.times_s.push_back(0.1 + f / 30.0);
  }
  return rec;
}

TEST(BagWrite, ReadsBackWhatWasWritten) {
  const std::string path = test::scratch_dir("bag_write") + "/card.bag";
  BagRecording rec = card_recording(3);
  rec.depth_camera.distortion = {LensDistortion::Model::kBrownConrady, {0.01, 0, 0, 0, 0}};
  rec.depth_units = 0.0001;
  write_bag(path, rec);
  const BagReader bag(path);
  EXPECT_EQ(bag.frames(), 3);
  EXPECT_DOUBLE_EQ(bag.info().depth_units, static_cast<float>(0.0001));
  EXPECT_EQ(bag.info().depth_camera.distortion.model, LensDistortion::Model::kBrownConrady);
  EXPECT_DOUBLE_EQ(bag.info().depth_camera.distortion.coeffs[0], 0.01);
  EXPECT_LT((bag.info().depth_to_color.matrix() - rec.depth_to_color.matrix()).norm(), 1e-9);
  EXPECT_EQ(bag.raw_depth(2).data, rec.depth[2].data);
  EXPECT_EQ(bag.color_index(1), 1);
  EXPECT_EQ(bag.read(1).color(5, 5).r, 10);
  // The independent reader agrees on the layout (and LZ4 chunks are what it decompresses).
  const nlohmann::json ref = reference_reading(path);
  EXPECT_EQ(ref["depth_frames"].get<int>(), 3);
  EXPECT_EQ(ref["color_camera"]["fx"].get<double>(), 920);
  rosbag::Bag raw(path);
  rosbag::View view(raw);
  EXPECT_EQ(view.size(), 11u + 3 * 2);
}

// --- malformed bags: InputError, one line naming the file ---

// A copy of the real bag without the topics `drop` matches.
void copy_without(const std::string& to, const std::string& drop) {
  rosbag::Bag in(real_bag());
  rosbag::Bag out(to, rosbag::bagmode::Write);
  out.setCompression(rosbag::compression::LZ4);
  for (const rosbag::MessageInstance& m : rosbag::View(in))
    if (m.getTopic().find(drop) == std::string::npos) out.write(m.getTopic(), m.getTime(), m);
}

TEST(BagBad, EachRefusedWithOneLineNamingTheFile) {
  const std::string dir = test::scratch_dir("bag_bad");
  const std::string truncated = dir + "/truncated.bag", no_depth = dir + "/no_depth.bag", no_color = dir + "/no_color.bag",
                    no_info = dir + "/no_camera_info.bag", other = dir + "/chatter.bag", text = dir + "/text.bag";
  {
    std::ifstream in(real_bag(), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() * 2 / 3);
  }
  copy_without(no_depth, "/Depth_0/");
  copy_without(no_color, "/Color_0/");
  copy_without(no_info, "/Depth_0/info/camera_info");
  {
    rosbag::Bag b(other, rosbag::bagmode::Write);
    std_msgs::String s;
    s.data = "hello";
    b.write("/chatter", ros::Time(1.0), s);
  }
  std::ofstream(text) << "this is not a recording\n";
  const std::vector<std::pair<std::string, std::string>> cases = {{truncated, "truncated"},
                                                                  {no_depth, "no depth stream"},
                                                                  {no_color, "no colour stream"},
                                                                  {no_info, "no camera_info for the depth stream"},
                                                                  {other, "not a RealSense recording"},
                                                                  {text, "not a ROS bag"}};
  for (const auto& [path, what] : cases) {
    // convert for each; register (which reads the capture through the same load_capture as
    // every command) for two, since each of its runs also loads the landmark model.
    std::vector<std::string> commands = {"convert --bag " + path + " --out " + dir + "/out"};
    if (path == truncated || path == no_depth)
      commands.push_back("register --ct " + test::sample_nrrd() + " --capture " + path + " --out " + dir + "/reg");
    for (const std::string& cmd : commands) {
      const auto r = test::run_cli(cmd);
      EXPECT_EQ(r.exit_code, 2) << cmd << "\n" << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
      EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
      EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    }
  }
}

}  // namespace
}  // namespace facereg
