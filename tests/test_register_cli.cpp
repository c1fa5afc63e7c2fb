// facereg register / evaluate through the CLI: files written, exit codes 0 / 2 / 3, one-line errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "facereg/capture/capture.hpp"
#include "facereg/evaluate/evaluate.hpp"
#include "facereg/simulate/bag_sim.hpp"
#include "facereg/simulate/simulate.hpp"
#include "reg_fixture.hpp"
#include "register_cli_fixture.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

namespace fs = std::filesystem;

using test::ct_model_dir;
using test::lines;
using test::read_json;
using test::write_sim;

TEST(RegisterCli, GenuineCaptureRegistersAndEvaluates) {
  SimulateOptions so;
  so.yaw_deg = -15;
  so.frames = 3;
  so.seed = 21;
  const std::string cap = write_sim("register_cli_genuine", test::prepared_ct().skin, so);
  const std::string out = test::scratch_dir("register_cli_genuine_out");
  auto r = test::run_cli("register --ct-model " + ct_model_dir() + " --capture " + cap + " --out " + out + " --frames 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("status ok (color)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("TRE spread"), std::string::npos) << r.out;
  const auto j = read_json(out + "/registration.json");
  EXPECT_EQ(j["status"], "ok");
  ASSERT_EQ(j["ct_to_camera"].size(), 4u);
  for (const char* k : {"rmse_mm", "inlier_fraction", "overlap", "iterations", "landmark_residual_mm"})
    EXPECT_TRUE(j["metrics"].contains(k)) << k;
  EXPECT_EQ(j["landmarks"]["ids"].size(), j["landmarks"]["camera_mm"].size());
  for (const char* k : {"landmarks", "coarse", "fine", "verdict", "total"}) EXPECT_TRUE(j["timing_s"].contains(k)) << k;
  EXPECT_TRUE(fs::exists(out + "/registered.ply"));
  // The report's residual map takes the fusion the verdict used from registration.json (measured
  // on one frame alone against the fused three, by the library: register_fused).
  const double fusion = j["metrics"]["noise_fusion_factor"].get<double>();
  EXPECT_GT(fusion, 1 / std::sqrt(3.0) + 0.05);  // the simulator's repeating noise, measured
  char kept[96];
  std::snprintf(kept, sizeof kept, "3 frames fused keep %.2f of one frame's noise, as measured", fusion);
  EXPECT_NE(test::slurp(out + "/report.html").find(kept), std::string::npos) << kept;
  r = test::run_cli("evaluate --registration " + out + "/registration.json --truth " + cap + "/ground_truth.json --ct " +
                    test::sample_nrrd());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto e = read_json(out + "/evaluation.json");
  std::printf("%s", r.out.c_str());
  EXPECT_LT(e["tre_mm"]["max"].get<double>(), 1.0);
  EXPECT_LT(e["tre_mm"]["mean"].get<double>(), 0.3);
}

// Without --frame / --frames a recording's leading still frames are fused (load_still_capture):
// all six of a still head, each checked against frame 0 in registration.json; --frame 0 reads
// that frame alone, as before.
TEST(RegisterCli, StillRecordingIsFusedByDefault) {
  SimulateOptions so;
  so.yaw_deg = 10;
  so.frames = 6;
  so.seed = 23;
  const std::string cap = write_sim("register_cli_still", test::prepared_ct().skin, so);
  const std::string out = test::scratch_dir("register_cli_still_out");
  auto r = test::run_cli("register --ct-model " + ct_model_dir() + " --capture " + cap + " --out " + out + " --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = read_json(out + "/registration.json");
  EXPECT_EQ(j["capture"]["frames_fused"], 6);
  EXPECT_EQ(j["capture"]["frames_available"], 6);
  EXPECT_EQ(j["capture"]["fusion_stop"], "capture");
  ASSERT_EQ(j["capture"]["frame_motion"].size(), 5u);
  for (const auto& m : j["capture"]["frame_motion"]) EXPECT_TRUE(m["still"].get<bool>()) << m.dump();
  EXPECT_GT(j["metrics"]["noise_fusion_factor"].get<double>(), 1 / std::sqrt(6.0));  // measured, with its repeating share
  r = test::run_cli("register --ct-model " + ct_model_dir() + " --capture " + cap + " --out " + out + " --no-report --frame 0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = read_json(out + "/registration.json");
  EXPECT_EQ(j["capture"]["frames_fused"], 1);
  EXPECT_EQ(j["capture"]["fusion_stop"], "requested");
  EXPECT_FALSE(j["capture"].contains("frame_motion"));
  EXPECT_EQ(j["metrics"]["noise_fusion_factor"], 1.0);
}

TEST(RegisterCli, WrongPatientExits3WithoutATransform) {
  const auto& ct = test::prepared_ct();
  const Mesh other = warp_head(ct.skin, ct.head_centre, Vec3(1.07, 0.94, 1.05), {ct.nose_tip + Vec3(0, 5, 45)}, 3.0, 12.0);
  const std::string cap = write_sim("register_cli_wrong", other, SimulateOptions{});
  const std::string out = test::scratch_dir("register_cli_wrong_out");
  const auto r = test::run_cli("register --ct-model " + ct_model_dir() + " --capture " + cap + " --out " + out);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  const auto j = read_json(out + "/registration.json");
  EXPECT_EQ(j["status"], "failed");
  EXPECT_FALSE(j["reason"].get<std::string>().empty());
  EXPECT_EQ(j["failed_stage"], "verdict");
  EXPECT_FALSE(j.value("failed_rule", std::string()).empty());
  for (const char* k : {"tre_spread_mm", "cell_chi2", "noise_ratio"}) EXPECT_TRUE(j["metrics"].contains(k)) << k;
  EXPECT_FALSE(j.contains("ct_to_camera"));
  EXPECT_FALSE(fs::exists(out + "/registered.ply"));
}

TEST(RegisterCli, NoFaceExits3) {
  // The back of the head, with a blank colour frame: neither path finds a face.
  const auto& ct = test::prepared_ct();
  Capture c;
  c.camera = test::d415_colour_640();
  c.color = Image<Rgb>(640, 480);
  c.depth = Image<uint16_t>(640, 480, 0);
  const auto view = test::synth_view(ct.skin, test::facing_pose(ct.head_centre, 600, 180), c.camera);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) c.depth(x, y) = static_cast<uint16_t>(std::lround(view.depth_mm(x, y)));
  const std::string cap = test::scratch_dir("register_cli_noface");
  write_capture(cap, c, 0);
  const std::string out = test::scratch_dir("register_cli_noface_out");
  const auto r = test::run_cli("register --ct-model " + ct_model_dir() + " --capture " + cap + " --out " + out);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("no face"), std::string::npos) << r.err;
  EXPECT_EQ(read_json(out + "/registration.json")["status"], "failed");
}

TEST(RegisterCli, BadCaptureExits2WithOneLineNamingTheFile) {
  SimulateOptions so;
  so.seed = 4;
  const std::string good = write_sim("register_cli_bad_src", test::prepared_ct().skin, so);
  struct Case {
    const char* name;
    void (*spoil)(const std::string& dir);
    const char* names;  // the message names this file
  };
  const Case cases[] = {
      {"missing depth", [](const std::string& d) { fs::remove(d + "/depth/000000.png"); }, "depth"},
      {"corrupt depth", [](const std::string& d) { std::ofstream(d + "/depth/000000.png") << "not a png"; }, "000000.png"},
      {"intrinsics not matching",
       [](const std::string& d) {
         auto j = read_json(d + "/camera_intrinsic.json");
         j["width"] = 320;
         std::ofstream(d + "/camera_intrinsic.json") << j.dump();
       },
       "000000"},
      {"all-zero depth",
       [](const std::string& d) {
         Capture c = read_capture(d, 0);
         std::fill(c.depth.data.begin(), c.depth.data.end(), 0);
         write_capture(d, c, 0);
       },
       "000000.png"},
  };
  for (const Case& c : cases) {
    const std::string dir = test::scratch_dir(std::string("register_cli_bad_") + std::to_string(&c - cases));
    fs::copy(good, dir, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    c.spoil(dir);
    const auto r = test::run_cli("register --ct-model " + ct_model_dir() + " --capture " + dir + " --out " + dir + "/out");
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.names), std::string::npos) << c.name << ": " << r.err;
  }
}

// --- RealSense .bag captures (docs/bag.md) ---

Rigid registered(const std::string& registration_json) {
  const auto j = read_json(registration_json);
  Rigid t = Rigid::Identity();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) t.matrix()(r, c) = j["ct_to_camera"][r][c].get<double>();
  return t;
}

TEST(RegisterCli, RealBagWithoutAFaceIsRefused) {
  const std::string out = test::scratch_dir("register_cli_real_bag");
  const std::string bag = test::source_dir() + "/../shared/data/realsense/single_depth_color_640x480.bag";
  for (const char* frames : {"", " --frames 2"}) {
    const auto r = test::run_cli("register --ct-model " + ct_model_dir() + " --capture " + bag + " --out " + out + frames);
    EXPECT_EQ(r.exit_code, 3) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("no face"), std::string::npos) << r.err;
    const auto j = read_json(out + "/registration.json");
    EXPECT_EQ(j["status"], "failed");
    EXPECT_FALSE(j.contains("ct_to_camera"));
    EXPECT_EQ(j["capture"]["kind"], "bag");
    EXPECT_FALSE(fs::exists(out + "/registered.ply"));
  }
}

// The simulator's bag (unaligned depth from the depth imager) registered directly and through
// its converted folder, against the truth of the colour camera; and the same pose simulated
// straight into a folder (depth rendered in the colour camera) for comparison.
TEST(RegisterCli, SimulatedBagRegistersLikeItsFolder) {
  SimulateOptions so;
  so.yaw_deg = 12;
  so.seed = 31;
  // Depth at the D415's native 1280x720 (fx 1004.7), colour 640x480 (fx 616). Until session 13 the
  // bag's depth was 640x360 with the native mode's noise; at that mode's own (2 x per mm, patches
  // 4 x the colour pixels) this pose's spread is 1.14 mm and `precision` refuses it.
  BagSimOptions bo;
  const std::string dir = test::scratch_dir("register_cli_sim_bag");
  const Simulation sim = write_simulated_bag(dir + "/sim.bag", test::prepared_ct().skin, so, bo);
  const Rigid truth = sim.scene.pose.ct_to_camera;
  auto r = test::run_cli("convert --bag " + dir + "/sim.bag --out " + dir + "/folder");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string direct = write_sim("register_cli_sim_bag_direct", test::prepared_ct().skin, so);
  std::map<std::string, Rigid> result;
  for (const std::string& capture : {dir + "/sim.bag", dir + "/folder", direct}) {
    const std::string out = test::scratch_dir("register_cli_sim_bag_out_" + std::to_string(result.size()));
    r = test::run_cli("register --ct-model " + ct_model_dir() + " --capture " + capture + " --out " + out);
    ASSERT_EQ(r.exit_code, 0) << capture << ": " << r.err;
    result[capture] = registered(out + "/registration.json");
  }
  const auto& targets = test::prepared_ct().tre_targets;
  const double bag_vs_folder = compute_tre(targets, result[dir + "/sim.bag"], result[dir + "/folder"]).mean_mm;
  const double bag_tre = compute_tre(targets, result[dir + "/sim.bag"], truth).mean_mm;
  const double direct_tre = compute_tre(targets, result[direct], truth).mean_mm;
  const double bag_vs_direct = compute_tre(targets, result[dir + "/sim.bag"], result[direct]).mean_mm;
  EXPECT_LT(bag_vs_folder, 0.1);
  EXPECT_LT(bag_tre, 2.0);
  std::printf("bag vs its folder %.4f mm, bag TRE %.3f mm, folder-simulated TRE %.3f mm, bag vs folder-simulated %.3f mm\n", bag_vs_folder,
              bag_tre, direct_tre, bag_vs_direct);
}

}  // namespace
}  // namespace facereg
