// The D415 simulator on the real sample CT (data/sample/ct.nrrd, scripts/fetch_sample.sh) and
// on its flat target: noise statistics, quantisation, determinism, the capture round trip
// through the CLI, and the truth of ct_to_camera.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "facereg/capture/capture.hpp"
#include "facereg/core/error.hpp"
#include "facereg/face/ct_face.hpp"
#include "facereg/simulate/mixed_pixels.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

const Mesh& sample_skin() {
  static const Mesh skin = [] { return extract_skin(read_volume(test::sample_nrrd())); }();
  return skin;
}

Vec3 nose_tip(const Mesh& skin) {
  Vec3 best = skin.vertices[0].cast<double>();
  for (const Vec3f& v : skin.vertices)
    if (v.y() < best.y()) best = v.cast<double>();
  return best;
}

// Noise residuals (measured - exact) over a centred square patch, in units of the D415 sigma at
// each pixel's depth; also the lag-1 horizontal correlation of the raw residuals.
struct NoiseStats {
  double std_mm = 0, sigma_mm = 0, normalised_std = 0, lag1_correlation = 0;
  int n = 0;
};
NoiseStats patch_noise(const Simulation& sim, const SimulateOptions& o, int half) {
  const auto& s = sim.scene;
  const Capture& c = sim.frames[0];
  const int cx = s.camera.width / 2, cy = s.camera.height / 2;
  double sum = 0, sum2 = 0, sumn2 = 0, sig = 0, lag = 0, lag_n = 0;
  int n = 0;
  for (int y = cy - half; y <= cy + half; ++y)
    for (int x = cx - half; x <= cx + half; ++x) {
      if (c.depth(x, y) == 0) continue;
      const double r = c.depth_mm(x, y) - s.depth(x, y);
      const double sz = d415_depth_rms_mm(s.depth(x, y), o);
      sum += r;
      sum2 += r * r;
      sumn2 += (r / sz) * (r / sz);
      sig += sz;
      ++n;
      if (c.depth(x + 1, y) != 0) {
        lag += r * (c.depth_mm(x + 1, y) - s.depth(x + 1, y));
        ++lag_n;
      }
    }
  NoiseStats st;
  st.n = n;
  const double mean = sum / n;
  st.std_mm = std::sqrt(sum2 / n - mean * mean);
  st.sigma_mm = sig / n;
  st.normalised_std = std::sqrt(sumn2 / n);
  st.lag1_correlation = (lag / lag_n) / (sum2 / n);
  return st;
}

SimulateOptions flat_options(double distance) {
  SimulateOptions o;
  o.distance_mm = distance;
  o.depth_scale = 0.0001;  // 0.1 mm units: quantisation (0.029 mm RMS) stays out of the statistic
  o.dropout = 0;
  o.seed = 11;
  return o;
}

// 400 mm is nearer than 1280x720's Min-Z (439 mm): there a user records at 848x480 (f 665.6 px).
TEST(Simulate, DepthNoiseMatchesTheD415RmsAt400And700mm) {
  for (const double z : {400.0, 700.0}) {
    SimulateOptions o = flat_options(z);
    const double f = z < 440 ? 665.6 : 1004.7;
    if (z < 440) o.depth_mode = {848, 480};
    const Simulation sim = simulate(flat_target_mesh(), o);
    const NoiseStats st = patch_noise(sim, o, 60);
    const double expected = z * z * 0.08 / (f * 55.0);  // 0.350 mm at 400 (848x480), 0.709 mm at 700 (1280x720)
    EXPECT_NEAR(st.sigma_mm, expected, 1e-3 * expected);
    EXPECT_GT(st.n, 14000);
    EXPECT_NEAR(st.std_mm / expected, 1.0, 0.25) << "z " << z << " measured " << st.std_mm << " expected " << expected;
    EXPECT_NEAR(st.normalised_std, 1.0, 0.1) << z;
    // Stereo windows correlate neighbours (white noise would give ~0): 7 px of the mode's, sigma
    // 1.83 px at this colour focal (lag 1: 0.93) at 1280x720, 2.75 px (0.97) at 848x480.
    const double s = 7.0 / 2.355 * sim.scene.camera.fx / f;
    EXPECT_NEAR(st.lag1_correlation, std::exp(-1.0 / (4 * s * s)), 0.04) << z;
    RecordProperty(z == 400 ? "std_400" : "std_700", std::to_string(st.std_mm));
    std::printf("flat target at %.0f mm: measured std %.4f mm, sigma_z %.4f mm, lag-1 correlation %.2f\n", z, st.std_mm, expected,
                st.lag1_correlation);
  }
}

// --stereo-window: the noise keeps its sigma and correlates over the window given. Gaussian-blurred
// white noise of sigma s px has lag-1 correlation exp(-1 / (4 s^2)), s = window / 2.355 * fx / 1004.7
// (0.79 at 4 px, 0.93 at the default 7, 0.97 at 12, at 640x480).
TEST(Simulate, StereoWindowSetsTheNoiseCorrelation) {
  for (const double window : {4.0, 12.0}) {
    SimulateOptions o = flat_options(450);  // beyond 1280x720's Min-Z
    o.stereo_window_px = window;
    const Simulation sim = simulate(flat_target_mesh(), o);
    const NoiseStats st = patch_noise(sim, o, 60);
    const double s = window / 2.355 * sim.scene.camera.fx / o.depth_focal_px;
    EXPECT_NEAR(st.std_mm / d415_depth_rms_mm(450, o), 1.0, 0.25) << window;
    EXPECT_NEAR(st.lag1_correlation, std::exp(-1.0 / (4 * s * s)), 0.04) << window;
    std::printf("window %.0f px: std %.4f mm (sigma_z %.4f), lag-1 correlation %.3f (Gaussian %.3f)\n", window, st.std_mm,
                d415_depth_rms_mm(450, o), st.lag1_correlation, std::exp(-1.0 / (4 * s * s)));
  }
  SimulateOptions bad;
  bad.stereo_window_px = 0;
  EXPECT_THROW(validate(bad), InputError);
}

// The depth mode (SimulateOptions::depth_mode): Min-Z = f B / (126 + shift) with f the mode's focal
// (Intel's formula: 439 mm at 1280x720, 291 mm at 848x480); nothing nearer gets a depth. A coarser
// mode's noise is 1280 / 848 = 1.51 x per mm and correlates over 1.51 x the colour pixels.
TEST(Simulate, DepthModeSetsMinZNoiseAndCorrelation) {
  SimulateOptions o = flat_options(420);
  EXPECT_NEAR(simulated_min_z_mm(o), 1004.7 * 55 / 126, 1e-9);
  EXPECT_NEAR(simulated_min_z_mm(o), 438.6, 0.1);
  const NoiseStats native = patch_noise(simulate(flat_target_mesh(), o), o, 60);
  EXPECT_EQ(native.n, 0) << "a wall at 420 mm is nearer than 1280x720's Min-Z: no depth";
  o.depth_mode.disparity_shift_px = 40;  // the search window moved nearer: Min-Z 333 mm
  EXPECT_NEAR(simulated_min_z_mm(o), 1004.7 * 55 / 166, 1e-9);
  EXPECT_GT(patch_noise(simulate(flat_target_mesh(), o), o, 60).n, 14000);
  o.depth_mode = {848, 480};
  EXPECT_NEAR(simulated_depth_focal_px(o), 665.6, 0.05);
  EXPECT_NEAR(simulated_min_z_mm(o), 290.5, 0.1);
  const Simulation sim = simulate(flat_target_mesh(), o);
  EXPECT_DOUBLE_EQ(sim.frames[0].depth_focal_px, simulated_depth_focal_px(o));
  const NoiseStats st = patch_noise(sim, o, 60);
  const double expected = 420.0 * 420.0 * 0.08 / (665.6 * 55.0);
  const double s = 7.0 / 2.355 * sim.scene.camera.fx / 665.6;  // 2.75 px at 640x480 (1.83 px at 1280x720's focal)
  std::printf("848x480 at 420 mm: std %.4f mm (sigma_z %.4f), lag-1 correlation %.3f (Gaussian %.3f)\n", st.std_mm, expected,
              st.lag1_correlation, std::exp(-1.0 / (4 * s * s)));
  EXPECT_GT(st.n, 14000);
  EXPECT_NEAR(d415_depth_rms_mm(420, o) / d415_depth_rms_mm(420, flat_options(420)), 1280.0 / 848.0, 0.01);
  EXPECT_NEAR(st.std_mm / expected, 1.0, 0.25);
  EXPECT_NEAR(st.lag1_correlation, std::exp(-1.0 / (4 * s * s)), 0.04);
  o = flat_options(420);
  o.clip_min_z = false;  // the simulator before Min-Z: depth at any range
  EXPECT_GT(patch_noise(simulate(flat_target_mesh(), o), o, 60).n, 14000);
  SimulateOptions bad;
  bad.depth_mode = {8, 480};
  EXPECT_THROW(validate(bad), InputError);
}

// The face's nose nearer than Min-Z: those pixels have no depth, the rest of the face keeps the very
// depth the simulator drew without Min-Z.
TEST(Simulate, FaceNearerThanMinZLosesItsNose) {
  SimulateOptions o;
  o.distance_mm = 410;  // the nose tip 29 mm nearer than 1280x720's Min-Z
  const Simulation sim = simulate(sample_skin(), o);
  SimulateOptions unclipped = o;
  unclipped.clip_min_z = false;
  const Simulation all = simulate(sample_skin(), unclipped);
  int near = 0, near_with_depth = 0, near_unclipped = 0, beyond = 0, beyond_same = 0;
  // A mixed pixel (the edge band) may lie nearer than Min-Z where its surfaces do not: not counted.
  const Image<uint8_t> mixed = mixed_mask(sim.scene);
  for (int y = 0; y < sim.scene.camera.height; ++y)
    for (int x = 0; x < sim.scene.camera.width; ++x) {
      if (sim.scene.label(x, y) != static_cast<uint8_t>(SceneLabel::kSkin) || mixed(x, y)) continue;
      if (sim.scene.depth(x, y) < simulated_min_z_mm(o)) {
        ++near;
        near_with_depth += sim.frames[0].depth(x, y) != 0;
        near_unclipped += all.frames[0].depth(x, y) != 0;
      } else {
        ++beyond;
        beyond_same += sim.frames[0].depth(x, y) == all.frames[0].depth(x, y);
      }
    }
  std::printf("face at 410 mm, 1280x720: %d skin pixels nearer than Min-Z (%d with depth; %d without Min-Z), %d beyond (%d the same)\n",
              near, near_with_depth, near_unclipped, beyond, beyond_same);
  EXPECT_GT(near, 2000);  // the nose and the brows: 7871 at this pose
  EXPECT_EQ(near_with_depth, 0);
  EXPECT_GT(near_unclipped, near / 2);
  EXPECT_EQ(beyond_same, beyond);
  o.depth_mode = {848, 480};  // what a user records in at this range: the nose is back
  const Simulation coarse = simulate(sample_skin(), o);
  int nose = 0;
  for (int y = 0; y < coarse.scene.camera.height; ++y)
    for (int x = 0; x < coarse.scene.camera.width; ++x)
      nose += coarse.scene.depth(x, y) < 438.6 && coarse.scene.label(x, y) == static_cast<uint8_t>(SceneLabel::kSkin) &&
              coarse.frames[0].depth(x, y) != 0;
  EXPECT_GT(nose, near / 2);
}

// Over the frames of a still target a pixel varies by the temporal part of the noise only:
// sqrt(1 - static share) of the single-frame sigma (all of it at share 0).
TEST(Simulate, TemporalNoiseOverFramesIsTheNonStaticShare) {
  for (const double share : {0.0, SimulateOptions{}.static_noise_share}) {
    SimulateOptions o = flat_options(550);
    o.frames = 24;
    o.static_noise_share = share;
    const Simulation sim = simulate(flat_target_mesh(), o);
    const double expected = d415_depth_rms_mm(550, o) * std::sqrt(1 - share);
    double acc = 0;
    int n = 0;
    for (int y = 200; y < 280; y += 8)
      for (int x = 280; x < 360; x += 8) {
        double s = 0, s2 = 0;
        for (const Capture& c : sim.frames) {
          s += c.depth_mm(x, y);
          s2 += c.depth_mm(x, y) * c.depth_mm(x, y);
        }
        const double k = static_cast<double>(sim.frames.size());
        acc += (s2 - s * s / k) / (k - 1);
        ++n;
      }
    std::printf("static share %.2f: temporal std %.4f mm, expected %.4f mm\n", share, std::sqrt(acc / n), expected);
    EXPECT_NEAR(std::sqrt(acc / n) / expected, 1.0, 0.15) << "share " << share;
  }
}

TEST(Simulate, NoiseGrowsAtGrazingIncidenceAndScalesWithK) {
  SimulateOptions o = flat_options(500);
  o.yaw_deg = 60;  // the target turned 60 deg: 1/cos = 2 at the image centre
  const Simulation sim = simulate(flat_target_mesh(), o);
  const NoiseStats st = patch_noise(sim, o, 20);
  EXPECT_NEAR(st.normalised_std, 2.0, 0.3);
  SimulateOptions o2 = flat_options(500);
  o2.noise = 2.5;
  const Simulation sim2 = simulate(flat_target_mesh(), o2);
  const NoiseStats st2 = patch_noise(sim2, o2, 60);  // sigma scaled by K: normalised stays 1
  EXPECT_NEAR(st2.std_mm / d415_depth_rms_mm(500, flat_options(500)), 2.5, 0.5);
}

// --depth-bias / --depth-ring: the unit's own depth error on a noise-free flat wall at 600 mm, in
// 0.1 mm units: the bias scales every depth by (1 + PCT / 100), the ring adds +PCT/2 % at the
// principal point and -PCT/2 % half way to the corner; the colour and the truth do not change.
TEST(Simulate, DepthBiasAndRingScaleTheDepthAsDocumented) {
  SimulateOptions o = flat_options(600);
  o.noise = 0;
  const Simulation plain = simulate(flat_target_mesh(), o);
  o.depth_bias_pct = 0.5;
  const Simulation biased = simulate(flat_target_mesh(), o);
  o.depth_bias_pct = 0;
  o.depth_ring_pct = 1.0;
  const Simulation ring = simulate(flat_target_mesh(), o);
  const PinholeCamera& cam = plain.scene.camera;
  const int cx = static_cast<int>(cam.cx), cy = static_cast<int>(cam.cy);
  const double half_diagonal = 0.5 * std::hypot(cam.width, cam.height);
  const int trough_x = cx + static_cast<int>(std::lround(0.5 * half_diagonal));  // r = R / 2 along the row
  auto z = [](const Simulation& s, int x, int y) { return s.frames[0].depth(x, y) * 0.1; };
  for (const auto& [x, y] : {std::pair{cx, cy}, std::pair{trough_x, cy}, std::pair{40, 40}}) {
    ASSERT_GT(plain.frames[0].depth(x, y), 0);
    EXPECT_NEAR(z(biased, x, y) / z(plain, x, y), 1.005, 2e-4) << x << "," << y;
  }
  EXPECT_NEAR(z(ring, cx, cy) / z(plain, cx, cy), 1.005, 2e-4);
  EXPECT_NEAR(z(ring, trough_x, cy) / z(plain, trough_x, cy), 0.995, 2e-4);
  EXPECT_EQ(
      std::memcmp(biased.frames[0].color.data.data(), plain.frames[0].color.data.data(), plain.frames[0].color.data.size() * sizeof(Rgb)),
      0);
  EXPECT_TRUE(biased.scene.pose.ct_to_camera.isApprox(plain.scene.pose.ct_to_camera));
  o.depth_ring_pct = -1;
  EXPECT_THROW(validate(o), InputError);
}

TEST(Simulate, DepthIsQuantisedAndInvalidIsZero) {
  SimulateOptions o;
  o.noise = 0;
  o.dropout = 0;
  for (const double scale : {0.001, 0.00025}) {
    o.depth_scale = scale;
    const Simulation sim = simulate(sample_skin(), o);
    const auto& s = sim.scene;
    const Capture& c = sim.frames[0];
    const double unit = scale * 1000;
    int valid = 0, zero_where_valid = 0, nonzero_where_invalid = 0, off = 0;
    const Image<uint8_t> mixed = mixed_mask(s);  // their depth lies between two surfaces by design
    for (int y = 0; y < c.depth.height; ++y)
      for (int x = 0; x < c.depth.width; ++x) {
        if (s.invalid(x, y)) {
          nonzero_where_invalid += c.depth(x, y) != 0;
          continue;
        }
        if (c.depth(x, y) == 0) {
          ++zero_where_valid;
          continue;
        }
        ++valid;
        // Rounded to the nearest unit, not truncated.
        off += !mixed(x, y) && std::abs(c.depth(x, y) * unit - s.depth(x, y)) > 0.5 * unit + 1e-4;
      }
    EXPECT_EQ(nonzero_where_invalid, 0);
    EXPECT_EQ(zero_where_valid, 0);
    EXPECT_EQ(off, 0) << scale;
    EXPECT_GT(valid, 250000);
    EXPECT_DOUBLE_EQ(c.depth_scale, scale);
  }
  // Dropouts: about 1 % of the measurable pixels, all exactly 0.
  SimulateOptions d;
  d.seed = 5;
  const Simulation sim = simulate(sample_skin(), d);
  int measurable = 0, dropped = 0;
  for (size_t i = 0; i < sim.scene.invalid.data.size(); ++i)
    if (!sim.scene.invalid.data[i]) {
      ++measurable;
      dropped += sim.frames[0].depth.data[i] == 0;
    }
  EXPECT_NEAR(static_cast<double>(dropped) / measurable, 0.01, 0.002);
}

TEST(Simulate, InvalidPixelsAtGrazingAnglesAndAroundTheHead) {
  SimulateOptions o;
  o.noise = 0;
  const Simulation sim = simulate(sample_skin(), o);
  const auto& s = sim.scene;
  // The head is surrounded by pixels without its depth (the edge band's holes and mixed depths,
  // grazing skin); the stereo shadow falls on the left of the head: the left band is wider.
  const int y = static_cast<int>(std::lround(s.camera.project(s.pose.ct_to_camera * s.pose.head_centre_ct).y()));
  int first_skin = -1, last_skin = -1;
  for (int x = 0; x < s.camera.width; ++x)
    if (s.label(x, y) == static_cast<uint8_t>(SceneLabel::kSkin)) {
      if (first_skin < 0) first_skin = x;
      last_skin = x;
    }
  ASSERT_GT(first_skin, 0);
  int left_band = 0, right_band = 0;
  const Image<uint8_t> mixed = mixed_mask(s);
  for (int x = first_skin - 1; x >= 0 && (s.invalid(x, y) || mixed(x, y)); --x) ++left_band;
  for (int x = last_skin + 1; x < s.camera.width && (s.invalid(x, y) || mixed(x, y)); ++x) ++right_band;
  // Shadow width = f B (1/z_head_edge - 1/z_drape) in colour px: ~10-20 px at 500 mm.
  EXPECT_GT(left_band, right_band + 5);
  EXPECT_GE(right_band, 1);
  EXPECT_LE(right_band, 4);
  // Nothing invalid far from the head on the drape.
  EXPECT_EQ(s.invalid(20, 20), 0);
  EXPECT_EQ(s.label(20, 20), static_cast<uint8_t>(SceneLabel::kBackground));
  EXPECT_NEAR(s.depth(20, 20), s.background_z_mm, 1e-3);
  EXPECT_GT(s.background_z_mm, s.pose.farthest_z_mm);
}

TEST(Simulate, DeterministicForASeed) {
  SimulateOptions o;
  o.seed = 42;
  o.frames = 2;
  const Simulation a = simulate(sample_skin(), o);
  const Simulation b = simulate(sample_skin(), o);
  EXPECT_EQ(a.frames[0].depth.data, b.frames[0].depth.data);
  EXPECT_EQ(a.frames[1].depth.data, b.frames[1].depth.data);
  EXPECT_EQ(0, std::memcmp(a.frames[1].color.data.data(), b.frames[1].color.data.data(), a.frames[1].color.data.size() * sizeof(Rgb)));
  EXPECT_NE(a.frames[0].depth.data, a.frames[1].depth.data) << "frames must have independent noise";
  // Any frame can be regenerated alone.
  EXPECT_EQ(simulate_frame(a.scene, o, 1).depth.data, a.frames[1].depth.data);
  SimulatedScene unshared = a.scene;  // as simulate --motion renders it, frame by frame
  unshared.static_noise = Image<float>();
  EXPECT_EQ(simulate_frame(unshared, o, 1).depth.data, a.frames[1].depth.data);
  // Frame 0 does not depend on the static share (single-frame captures are the same for any share).
  SimulateOptions independent = o;
  independent.static_noise_share = 0;
  const Simulation c = simulate(sample_skin(), independent);
  EXPECT_EQ(c.frames[0].depth.data, a.frames[0].depth.data);
  EXPECT_NE(c.frames[1].depth.data, a.frames[1].depth.data);
  o.seed = 43;
  EXPECT_NE(simulate(sample_skin(), o).frames[0].depth.data, a.frames[0].depth.data);
}

TEST(Simulate, CliWritesACaptureTheReaderReads) {
  const std::string dir = test::scratch_dir("simulate_cli");
  const auto r =
      test::run_cli("simulate --ct " + test::sample_nrrd() + " --out " + dir + " --yaw 20 --pitch -5 --seed 9 --frames 2 --tube");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(count_frames(dir), 2);
  SimulateOptions o;
  o.yaw_deg = 20;
  o.pitch_deg = -5;
  o.seed = 9;
  o.frames = 2;
  o.tube = true;
  const Simulation sim = simulate(sample_skin(), o);
  for (int f = 0; f < 2; ++f) {
    const Capture c = read_capture(dir, f);
    int differ = 0, first = -1;
    for (size_t i = 0; i < c.depth.data.size(); ++i)
      if (c.depth.data[i] != sim.frames[f].depth.data[i]) {
        if (first < 0) first = static_cast<int>(i);
        ++differ;
      }
    EXPECT_EQ(differ, 0) << "frame " << f << " first at " << first;
    EXPECT_EQ(0, std::memcmp(c.color.data.data(), sim.frames[f].color.data.data(), c.color.data.size() * sizeof(Rgb)));
    EXPECT_DOUBLE_EQ(c.camera.fx, sim.scene.camera.fx);
    EXPECT_DOUBLE_EQ(c.camera.cy, sim.scene.camera.cy);
    EXPECT_DOUBLE_EQ(c.depth_scale, 0.001);
  }
  std::ifstream in(dir + "/ground_truth.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  const Mat4 m = sim.scene.pose.ct_to_camera.matrix();
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(j["ct_to_camera"][i][k].get<double>(), m(i, k), 1e-9);
  EXPECT_EQ(j["parameters"]["yaw_deg"].get<double>(), 20);
  EXPECT_EQ(j["parameters"]["tube"].get<bool>(), true);
  // The tube actually drawn from the seed is recorded.
  EXPECT_EQ(j["occluders"]["tube"]["present"].get<bool>(), true);
  EXPECT_DOUBLE_EQ(j["occluders"]["tube"]["bend_deg"].get<double>(), sim.scene.occluders.tube.bend_deg);
  EXPECT_DOUBLE_EQ(j["occluders"]["tube"]["diameter_mm"].get<double>(), sim.scene.occluders.tube.diameter_mm);
  EXPECT_EQ(j["occluders"]["tube"]["side"].get<std::string>(), "chest");
  EXPECT_EQ(j["parameters"]["seed"].get<int>(), 9);
  EXPECT_EQ(j["parameters"]["width"].get<int>(), 640);
  // Default intrinsics: the D415 colour camera at 640x480 (fx ~ 616 px).
  EXPECT_NEAR(j["parameters"]["fx"].get<double>(), 616.2, 0.5);

  const auto bad = test::run_cli("simulate --ct /nonexistent.nrrd --out " + dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("facereg simulate:"), std::string::npos) << bad.err;
  const auto bad_pose = test::run_cli("simulate --flat-target --yaw 120 --out " + dir);
  EXPECT_EQ(bad_pose.exit_code, 2);
}

// TODO(ct_face): use the CT landmarks of include/facereg/face/ct_face.hpp once it exists; until
// then, face points = the most anterior skin vertex in each 12 mm (X, Z) cell of the face above
// the nose tip (the sample CT ends just below the nose), facing anterior within 45 deg.
std::vector<Vec3> face_points(const Mesh& skin) {
  const Vec3 nose = nose_tip(skin);
  std::map<std::pair<int, int>, Vec3> best;
  for (size_t i = 0; i < skin.vertices.size(); ++i) {
    const Vec3 v = skin.vertices[i].cast<double>();
    if (std::abs(v.x() - nose.x()) > 45 || v.z() < nose.z() + 5 || v.z() > nose.z() + 75) continue;
    if (-skin.normals[i].y() < std::cos(M_PI / 4)) continue;
    const auto key =
        std::make_pair(static_cast<int>(std::floor((v.x() - nose.x()) / 12)), static_cast<int>(std::floor((v.z() - nose.z()) / 12)));
    auto it = best.find(key);
    if (it == best.end() || v.y() < it->second.y()) best[key] = v;
  }
  std::vector<Vec3> out{nose};
  for (const auto& kv : best) out.push_back(kv.second);
  return out;
}

// CT points mapped by ct_to_camera and projected land on skin pixels and, where the exact render
// sees them and the D415 measures them, the noise-free depth agrees with their z within 1 mm.
// points[0] must be a point every pose sees (nose tip).
void expect_points_land_on_the_face(const Mesh& skin, const std::vector<Vec3>& points, double min_on_skin, double min_visible,
                                    double min_measured) {
  const std::vector<std::array<double, 3>> poses = {{0, 0, 0}, {30, 0, 0}, {-30, 0, 0}, {0, 10, 0}, {0, -10, 0}, {15, 5, 8}};
  for (const auto& p : poses) {
    SimulateOptions o;
    o.yaw_deg = p[0];
    o.pitch_deg = p[1];
    o.roll_deg = p[2];
    o.noise = 0;
    o.dropout = 0;
    o.depth_scale = 0.0001;
    const Simulation sim = simulate(skin, o);
    const auto& s = sim.scene;
    const Capture& c = sim.frames[0];
    int on_skin = 0, visible = 0, measured = 0, agree = 0;
    std::vector<double> errors;
    for (size_t i = 0; i < points.size(); ++i) {
      const Vec3 q = s.pose.ct_to_camera * points[i];
      const Eigen::Vector2d uv = s.camera.project(q);
      const int x = static_cast<int>(std::lround(uv.x())), y = static_cast<int>(std::lround(uv.y()));
      ASSERT_TRUE(c.depth.contains(x, y));
      if (s.label(x, y) != static_cast<uint8_t>(SceneLabel::kSkin)) continue;
      ++on_skin;
      // Turned, a point beside the nose can be hidden behind it: the exact render says so.
      if (std::abs(s.depth(x, y) - q.z()) > 1.0) continue;
      ++visible;
      // The D415 loses some visible points (grazing flank, the nose's stereo shadow on the cheek).
      if (c.depth(x, y) == 0) continue;
      ++measured;
      const double err = std::abs(c.depth_mm(x, y) - q.z());
      errors.push_back(err);
      agree += err < 1.0;
      if (i == 0) {
        EXPECT_LT(err, 1.0) << "nose tip";
      }
    }
    const std::string pose = "pose (" + std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " + std::to_string(p[2]) + ")";
    std::printf("%s: %zu points, %d on skin, %d visible, %d measured, %d within 1 mm\n", pose.c_str(), points.size(), on_skin, visible,
                measured, agree);
    EXPECT_GE(on_skin, min_on_skin * points.size()) << pose;
    EXPECT_GE(visible, min_visible * points.size()) << pose;
    EXPECT_GE(measured, min_measured * visible) << pose;
    EXPECT_EQ(agree, measured) << pose;
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    EXPECT_LT(errors[errors.size() / 2], 0.3) << pose;
    // The exact truth: with the principal point shifted so the nose tip projects onto a pixel
    // centre, the rendered depth there is its camera z.
    const Vec3 q = s.pose.ct_to_camera * points[0];
    PinholeCamera cam = s.camera;
    const Eigen::Vector2d uv = cam.project(q);
    cam.cx += std::round(uv.x()) - uv.x();
    cam.cy += std::round(uv.y()) - uv.y();
    const RenderResult r = render_pinhole(skin, s.pose.ct_to_camera, cam);
    EXPECT_NEAR(r.depth(static_cast<int>(std::round(uv.x())), static_cast<int>(std::round(uv.y()))), q.z(), 0.01);
  }
}

TEST(Simulate, CtPointsMappedByCtToCameraLandOnTheFaceAtTheirDepth) {
  const std::vector<Vec3> points = face_points(sample_skin());
  ASSERT_GT(points.size(), 30u);
  expect_points_land_on_the_face(sample_skin(), points, 1.0, 0.85, 0.8);
}

TEST(Simulate, CtLandmarksLandOnTheFaceAtTheirDepth) {
  const FaceDetector detector;
  const CtFace face = find_ct_face(sample_skin(), detector);
  // The registration set (eyes and nose, 27-47): rigid, and what the coarse stage uses.
  std::vector<Vec3> points{nose_tip(sample_skin())};
  for (int i = kRegistrationFirst; i <= kRegistrationLast; ++i)
    if (face.landmarks.valid[i]) points.push_back(face.landmarks.points[i]);
  std::printf("%d valid CT landmarks, %zu of 27-47\n", face.landmarks.valid_count(), points.size() - 1);
  ASSERT_GE(points.size(), 18u);
  // Every landmark lands on skin; a few are hidden turned (far eye corner behind the nose) or
  // unmeasured (deep eye corners at grazing incidence, the nose's stereo shadow).
  expect_points_land_on_the_face(sample_skin(), points, 1.0, 0.75, 0.6);
}

TEST(Simulate, DistanceIsTheNearestSkinPointAndPosesTurnAsDocumented) {
  SimulateOptions o;
  o.distance_mm = 450;
  const SimulatedPose frontal = simulated_pose(sample_skin(), o);
  EXPECT_NEAR((frontal.ct_to_camera * frontal.nearest_ct).z(), 450, 1e-9);
  // Frontal axes: LPS +X -> camera +x, -Z -> +y, +Y -> +z.
  const Mat3 R = frontal.ct_to_camera.linear();
  EXPECT_NEAR(R(0, 0), 1, 1e-12);
  EXPECT_NEAR(R(1, 2), -1, 1e-12);
  EXPECT_NEAR(R(2, 1), 1, 1e-12);
  // Head centre on the optical axis.
  const Vec3 hc = frontal.ct_to_camera * frontal.head_centre_ct;
  EXPECT_NEAR(hc.x(), 0, 1e-9);
  EXPECT_NEAR(hc.y(), 0, 1e-9);
  // +yaw: the nose moves to the image right (+x); +pitch: down (+y); +roll: the top of the head right.
  const Vec3 nose = nose_tip(sample_skin());
  const Vec3 top = frontal.head_centre_ct + Vec3(0, 0, 80);
  auto cam_point = [&](double yaw, double pitch, double roll, const Vec3& p) {
    SimulateOptions t = o;
    t.yaw_deg = yaw;
    t.pitch_deg = pitch;
    t.roll_deg = roll;
    return Vec3(simulated_pose(sample_skin(), t).ct_to_camera * p);
  };
  EXPECT_GT(cam_point(20, 0, 0, nose).x(), cam_point(0, 0, 0, nose).x() + 10);
  EXPECT_GT(cam_point(0, 10, 0, nose).y(), cam_point(0, 0, 0, nose).y() + 5);
  EXPECT_GT(cam_point(0, 0, 10, top).x(), cam_point(0, 0, 0, top).x() + 5);
}

TEST(Simulate, TubeOccludesTheLowerFaceInDepthAndColour) {
  SimulateOptions o;
  o.noise = 0;
  const Simulation without = simulate(sample_skin(), o);
  o.tube = true;
  const Simulation with = simulate(sample_skin(), o);
  const auto& s = with.scene;
  int tube = 0, nearer = 0;
  double tube_blue = 0, skin_blue = 0;
  int skin_n = 0;
  for (int y = 0; y < s.camera.height; ++y)
    for (int x = 0; x < s.camera.width; ++x) {
      const auto l = static_cast<SceneLabel>(s.label(x, y));
      if (l == SceneLabel::kTube || l == SceneLabel::kHose) {
        ++tube;
        nearer += s.depth(x, y) < without.scene.depth(x, y) - 5;
        tube_blue += with.frames[0].color(x, y).b;
      } else if (l == SceneLabel::kSkin) {
        ++skin_n;
        skin_blue += with.frames[0].color(x, y).b;
      }
    }
  EXPECT_GT(tube, 2000);  // 9-12 mm tube, 15 mm connector, 22 mm hose at 500 mm
  EXPECT_GT(nearer, 0.95 * tube);
  EXPECT_GT(tube_blue / tube, skin_blue / skin_n + 30);
  // The tube (toward the chest by default) leaves the mouth below the nose tip in the image and
  // covers skin that was visible; above the nose there is none. Its geometry: tests/test_occluders.cpp.
  const Eigen::Vector2d nose_px = s.camera.project(s.pose.ct_to_camera * nose_tip(sample_skin()));
  const Eigen::Vector2d mouth_px = s.camera.project(s.pose.ct_to_camera * s.occluders.tube.mouth);
  EXPECT_GT(mouth_px.y(), nose_px.y() + 20);
  const int nx = static_cast<int>(std::lround(nose_px.x())), ny = static_cast<int>(std::lround(nose_px.y()));
  EXPECT_EQ(s.label(nx, static_cast<int>(std::lround(mouth_px.y())) + 10), static_cast<uint8_t>(SceneLabel::kTube));
  EXPECT_NE(s.label(nx, ny - 30), static_cast<uint8_t>(SceneLabel::kTube));
}

TEST(Simulate, ColourIsSkinOnTheFaceAndDrapeBehind) {
  SimulateOptions o;
  const Simulation sim = simulate(sample_skin(), o);
  const auto& s = sim.scene;
  const Eigen::Vector2d hc = s.camera.project(s.pose.ct_to_camera * s.pose.head_centre_ct);
  const Rgb face = sim.frames[0].color(static_cast<int>(hc.x()), static_cast<int>(hc.y()) - 40);  // forehead
  EXPECT_GT(face.r, face.g);
  EXPECT_GT(face.g, face.b);
  EXPECT_GT(face.r, 150);
  const Rgb drape = sim.frames[0].color(10, 10);
  EXPECT_GT(drape.b, drape.r + 30);
}

// The skin the camera sees (skin_offset_mm, skin_deform_mm): each vertex moves along its own
// normal by the documented amounts, the field is smooth, seeded and zero-mean, and the pose (the
// truth) does not move with it.
TEST(Simulate, SkinChangeMovesTheSeenSurfaceAlongItsNormals) {
  const Mesh& skin = sample_skin();
  SimulateOptions o;
  o.skin_offset_mm = 0.5;
  const Mesh offset = patient_skin(skin, o);
  ASSERT_EQ(offset.vertices.size(), skin.vertices.size());
  double worst = 0;
  for (size_t i = 0; i < skin.vertices.size(); ++i) {
    const Vec3f d = offset.vertices[i] - skin.vertices[i];
    worst = std::max(worst,
                     static_cast<double>(std::abs(d.dot(skin.normals[i]) - 0.5f) + (d - d.dot(skin.normals[i]) * skin.normals[i]).norm()));
  }
  EXPECT_LT(worst, 1e-4);  // float vertices ~100 mm from the origin

  o = {};
  o.skin_deform_mm = 1.0;
  o.seed = 3;
  const Mesh deformed = patient_skin(skin, o);
  double sum = 0, sum2 = 0, tilt = 0;
  for (size_t i = 0; i < skin.vertices.size(); ++i) {
    const double d = (deformed.vertices[i] - skin.vertices[i]).dot(skin.normals[i]);
    sum += d;
    sum2 += d * d;
    tilt = std::max(tilt, std::acos(std::min(1.0f, deformed.normals[i].dot(skin.normals[i]))) * 180 / M_PI);
  }
  const double n = static_cast<double>(skin.vertices.size());
  EXPECT_NEAR(std::sqrt(sum2 / n), 1.0, 0.35);  // RMS over one head: a sample of a random field
  EXPECT_LT(std::abs(sum / n), 0.6);
  // Smooth: 1 mm over a 60 mm wavelength tilts the surface by at most a few degrees per wave.
  EXPECT_GT(tilt, 1.0);
  EXPECT_LT(tilt, 30.0);
  EXPECT_EQ(patient_skin(skin, o).vertices[1234], deformed.vertices[1234]);
  o.seed = 4;
  EXPECT_NE(patient_skin(skin, o).vertices[1234], deformed.vertices[1234]);

  // The truth is the pose of the CT skin, whatever the camera sees; and a noise-free frontal
  // capture of the 1 mm offset skin is 1 mm nearer at the nose tip.
  o = {};
  o.noise = 0;
  o.depth_scale = 0.0001;
  const Simulation plain = simulate(skin, o);
  o.skin_offset_mm = 1.0;
  const Simulation moved = simulate(skin, o);
  EXPECT_TRUE(moved.scene.pose.ct_to_camera.isApprox(plain.scene.pose.ct_to_camera));
  const Vec3 tip = plain.scene.pose.ct_to_camera * nose_tip(skin);
  const Eigen::Vector2d px = plain.scene.camera.project(tip);
  const int x = static_cast<int>(std::lround(px.x())), y = static_cast<int>(std::lround(px.y()));
  EXPECT_NEAR(plain.scene.depth(x, y) - moved.scene.depth(x, y), 1.0, 0.1);
  o.skin_deform_mm = 6;
  EXPECT_THROW(simulate(skin, o), InputError);
}

TEST(Simulate, RejectsOptionsItCannotSimulate) {
  SimulateOptions o;
  o.distance_mm = 50;
  EXPECT_THROW(simulate(flat_target_mesh(), o), InputError);
  o = {};
  o.frames = 0;
  EXPECT_THROW(simulate(flat_target_mesh(), o), InputError);
  o = {};
  o.depth_scale = 0;
  EXPECT_THROW(simulate(flat_target_mesh(), o), InputError);
  o = {};
  o.yaw_deg = 200;
  EXPECT_THROW(simulate(flat_target_mesh(), o), InputError);
  EXPECT_THROW(simulate(Mesh{}, SimulateOptions{}), InputError);
}

}  // namespace
}  // namespace facereg
