// facereg track on the command line: simulate --motion writes a moving sequence (folder or
// .bag), track writes one JSON object per frame, evaluate --track scores them per frame.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "facereg/verdict/verdict.hpp"
#include "register_cli_fixture.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

std::vector<nlohmann::json> read_jsonl(const std::string& path) {
  std::vector<nlohmann::json> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) out.push_back(nlohmann::json::parse(line));
  return out;
}

void expect_tracked(const std::string& capture, const std::string& truth_dir, const std::string& out, int frames, int jump) {
  const auto t = test::run_cli("track --ct-model " + test::ct_model_dir() + " --capture " + capture + " --out " + out);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const auto rows = read_jsonl(out + "/track.jsonl");
  ASSERT_EQ(static_cast<int>(rows.size()), frames);
  for (int f = 0; f < frames; ++f) {
    const auto& r = rows[f];
    EXPECT_EQ(r["frame"], f);
    EXPECT_TRUE(r.contains("stamp_s") && r.contains("residuals") && r.contains("time_s") && r.contains("path"));
    EXPECT_EQ(r["status"], "ok") << r.dump();
    // `precision` judged every frame, the tracked ones too: a spread was computed, under the limit.
    const double spread = r["residuals"].value("precision_spread_mm", 0.0);
    EXPECT_GT(spread, 0.0) << "frame " << f;
    EXPECT_LE(spread, VerdictThresholds{}.max_predicted_spread_mm) << "frame " << f;
    EXPECT_EQ(r.contains("ct_to_camera"), r["status"] == "ok");
    const std::string expected = f == 0 ? "register" : f == jump ? "re-register" : "track";
    EXPECT_EQ(r["path"], expected) << "frame " << f;
  }
  EXPECT_NEAR(rows[1]["stamp_s"].get<double>() - rows[0]["stamp_s"].get<double>(), 1.0 / 30, 1e-6);
  const auto e =
      test::run_cli("evaluate --track " + out + "/track.jsonl --truth " + truth_dir + "/ground_truth.json --ct " + test::sample_nrrd());
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const auto j = test::read_json(out + "/track_evaluation.json");
  EXPECT_EQ(j["summary"]["frames"], frames);
  EXPECT_EQ(j["summary"]["accepted"], frames);
  EXPECT_LT(j["summary"]["max_tre_mm"].get<double>(), 1.0);
  EXPECT_EQ(j["frames"].size(), static_cast<size_t>(frames));
  EXPECT_TRUE(j["frames"][1].contains("tre_mm"));
}

TEST(TrackCli, FolderAndBagAreTrackedAndScoredPerFrame) {
  const std::string dir = test::scratch_dir("track_cli_folder");
  auto s = test::run_cli("simulate --ct " + test::sample_nrrd() + " --out " + dir + " --frames 6 --motion 'drift=3,2;jump=4' --seed 3");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto gt = test::read_json(dir + "/ground_truth.json");
  ASSERT_EQ(gt["frames"].size(), 6u);
  EXPECT_EQ(gt["ct_to_camera"], gt["frames"][0]["ct_to_camera"]);
  EXPECT_NE(gt["frames"][3]["ct_to_camera"], gt["frames"][4]["ct_to_camera"]);
  expect_tracked(dir, dir, test::scratch_dir("track_cli_folder_out"), 6, 4);

  const std::string bag_dir = test::scratch_dir("track_cli_bag");
  const std::string bag = bag_dir + "/moving.bag";
  s = test::run_cli("simulate --ct " + test::sample_nrrd() + " --out " + bag_dir + " --bag " + bag +
                    " --width 640 --height 480 --frames 4 --motion 'drift=3,2' --seed 5");  // depth at the native 1280x720
  ASSERT_EQ(s.exit_code, 0) << s.err;
  expect_tracked(bag, bag_dir, test::scratch_dir("track_cli_bag_out"), 4, -1);
}

TEST(TrackCli, BadInputIsOneLine) {
  const std::string dir = test::scratch_dir("track_cli_bad");
  auto r = test::run_cli("simulate --ct " + test::sample_nrrd() + " --out " + dir + " --frames 3 --motion 'drift=3'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(test::lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("drift=3"), std::string::npos) << r.err;
  r = test::run_cli("simulate --ct " + test::sample_nrrd() + " --out " + dir + " --frames 3 --motion 'swap=1'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--swap-ct"), std::string::npos) << r.err;
  r = test::run_cli("track --ct-model " + dir + " --capture " + dir + "/missing --out " + dir + "/out");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(test::lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("missing"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace facereg
