// Verdict: the noise model's numbers and each refusal rule on hand-made evidence. The verdict
// on real surfaces (genuine vs a different head) is in test_register.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <set>
#include <string>

#include "facereg/verdict/verdict.hpp"

namespace facereg {
namespace {

TEST(Verdict, NoiseModelIsTheD415Formula) {
  NoiseModel n;
  EXPECT_NEAR(n.sigma_z_mm(400), 0.2317, 1e-3);
  EXPECT_NEAR(n.sigma_z_mm(500), 0.3620, 1e-3);
  EXPECT_NEAR(n.sigma_z_mm(700), 0.7096, 1e-3);
  // Residual sigma: + quantisation (1 mm / sqrt 12) + CT model 0.15 mm.
  EXPECT_NEAR(n.sigma_mm(500), std::sqrt(0.3620 * 0.3620 + 1.0 / 12 + 0.15 * 0.15), 1e-3);
  n.frames = 4;  // mean of 4, nothing measured: x 1 / sqrt(4), as if no noise repeated
  n.depth_unit_mm = 0.1;
  EXPECT_NEAR(n.sigma_mm(500), std::sqrt(std::pow(0.3620 * 0.5, 2) + 0.01 / 12 + 0.15 * 0.15), 1e-3);
  // Measured on the fused capture and on one frame: the measured fusion factor (within
  // 1 / sqrt(n) .. 1), the single frame's scale.
  n.model_sigma_mm = 0;
  const double c = n.datasheet_coefficient();
  n.set_measured(0.8 * c, 500, c);
  EXPECT_NEAR(n.fusion_factor(), 0.8, 1e-9);
  EXPECT_DOUBLE_EQ(n.scale, 1.0);
  n.set_measured(0.3 * c, 500, c);  // below what independent frames leave: clamped
  EXPECT_NEAR(n.fusion_factor(), 0.5, 1e-9);
  n.set_measured(1.6 * c, 500, 2 * c);
  EXPECT_NEAR(n.fusion_factor(), 0.8, 1e-9);
  EXPECT_NEAR(n.scale, 2.0, 1e-9);
}

Evidence genuine() {
  Evidence e;
  e.median_depth_mm = 500;
  e.expected_sigma_mm = 0.5;
  e.face_points = 8000;
  e.correspondences = 7990;
  e.inlier_fraction = 0.99;
  e.inlier_rmse_mm = 0.45;
  e.noise_ratio = 0.9;
  e.overlap = 0.95;
  e.landmark_pairs = 21;
  e.landmark_residual_mm = 7;
  e.fine_coarse_rotation_deg = 8;
  e.fine_coarse_translation_mm = 5;
  e.fine_converged = true;
  e.fine_convergence = "converged";
  for (int u = -3; u <= 3; ++u)
    for (int v = -2; v <= 3; ++v) e.cell_stats.push_back({u, v, 200, 0.05 * ((u + v) % 3), 0.5});
  return e;
}

TEST(Verdict, GenuineEvidencePasses) {
  Evidence e = genuine();
  const Verdict v = decide(e);
  EXPECT_TRUE(v.ok) << v.reason;
  EXPECT_EQ(e.cells, 42);
  EXPECT_EQ(e.biased_cells, 0);
}

TEST(Verdict, EachRuleRefusesOnItsOwn) {
  struct Case {
    const char* what;
    void (*spoil)(Evidence&);
    const char* says;
  };
  const Case cases[] = {
      {"few points", [](Evidence& e) { e.face_points = 500; }, "camera points"},
      {"not converged",
       [](Evidence& e) {
         e.fine_converged = false;
         e.fine_convergence = "max_iterations";
       },
       "did not converge"},
      {"slid far", [](Evidence& e) { e.fine_coarse_rotation_deg = 50; }, "from the coarse pose"},
      {"few inliers", [](Evidence& e) { e.inlier_fraction = 0.6; }, "within 3 sigma"},
      {"too rough", [](Evidence& e) { e.noise_ratio = 1.8; }, "sensor noise"},
      // One cell 0.6 mm off with 200 points: SE = 0.5 * sqrt(25 / 200) = 0.18 mm -> 3.4 SE, not
      // enough; 1.0 mm -> 5.7 SE and above the 0.3 mm floor: refused.
      {"biased cell", [](Evidence& e) { e.cell_stats[5].mean_mm = 1.0; }, "off the CT skin"},
      // Every cell 0.4 mm off: 2.3 SE each, no single cell refuses, but together they do.
      {"off all over",
       [](Evidence& e) {
         for (auto& c : e.cell_stats) c.mean_mm = 0.4;
       },
       "off the CT skin all over"},
      {"unstable", [](Evidence& e) { e.tre_spread_mm = 2.0; }, "does not pin the pose down"},
      {"small overlap", [](Evidence& e) { e.overlap = 0.3; }, "covers only"},
      {"landmarks off", [](Evidence& e) { e.landmark_residual_mm = 30; }, "landmarks disagree"},
      {"seen through", [](Evidence& e) { e.free_space_fraction = 0.08; }, "sees past the fitted CT skin"},
  };
  std::set<std::string> rules;  // each case refused by its own, named rule
  for (const Case& c : cases) {
    Evidence e = genuine();
    c.spoil(e);
    const Verdict v = decide(e);
    EXPECT_FALSE(v.ok) << c.what;
    EXPECT_NE(v.reason.find(c.says), std::string::npos) << c.what << ": " << v.reason;
    EXPECT_FALSE(v.rule.empty()) << c.what;
    rules.insert(v.rule);
  }
  EXPECT_EQ(rules.size(), std::size(cases));
  Evidence e = genuine();
  e.cell_stats[5].mean_mm = 0.6;  // 3.4 standard errors: noise can do that
  EXPECT_TRUE(decide(e).ok);
  e.cell_stats[5] = {0, 0, 10000, 0.25, 0.5};  // 10 SE but under the 0.3 mm floor
  EXPECT_TRUE(decide(e).ok);
}

// A cell's standard error counts the face pixels its kept points stand for: the same face kept at
// half the points (each standing for 2 pixels) gives the same cells and numbers; a cell of 30 kept
// points standing for 60 pixels counts (min_cell_points is in pixels). Kept points farther apart
// than a noise patch are each independent: never more samples than points.
TEST(Verdict, CellsCountPixelsNotKeptPoints) {
  Evidence all = genuine();
  Evidence half = genuine();
  for (auto& c : all.cell_stats) c.mean_mm += 0.1;
  for (auto& c : half.cell_stats) {
    c.mean_mm += 0.1;
    c.points /= 2;
  }
  half.pixels_per_point = 2;
  decide(all);
  decide(half);
  EXPECT_EQ(half.cells, all.cells);
  EXPECT_DOUBLE_EQ(half.cell_chi2, all.cell_chi2);
  EXPECT_DOUBLE_EQ(half.max_cell_bias_z, all.max_cell_bias_z);
  Evidence small = genuine();
  small.cell_stats = {{0, 0, 30, 0.0, 0.5}};
  small.pixels_per_point = 2;
  decide(small);
  EXPECT_EQ(small.cells, 1);
  // 30 points standing for 100 pixels each: 30 samples, not 3000 / 25 = 120.
  small.cell_stats = {{0, 0, 30, 0.2, 0.5}};
  small.pixels_per_point = 100;
  decide(small);
  EXPECT_NEAR(small.max_cell_bias_z, 0.2 / (0.5 / std::sqrt(30.0)), 1e-9);
}

// The jackknife against the noise: a spread well under the millimetre limit is still refused when
// it is far beyond what the capture's noise predicts (a face that does not match rigidly).
TEST(Verdict, SpreadRatioRefusesWhatTheMillimetresPass) {
  Evidence e = genuine();
  e.tre_spread_mm = 0.6;  // under the 1.2 mm limit
  e.predicted_spread_mm = 0.4;
  Verdict v = decide(e);
  EXPECT_TRUE(v.ok) << v.reason;
  EXPECT_NEAR(e.spread_ratio, 1.5, 1e-12);
  e.predicted_spread_mm = 0.2;  // 3 x the noise's spread
  v = decide(e);
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.rule, "tre_spread");
  EXPECT_NE(v.reason.find("as its noise would"), std::string::npos) << v.reason;
  e.predicted_spread_mm = 0;  // not measured (the tracker's light verdict): no ratio to test
  EXPECT_TRUE(decide(e).ok);
  EXPECT_EQ(e.spread_ratio, 0);
}

// The shape rule (shape_scale.hpp; on real captures in test_shape_scale.cpp): only a deviation
// beyond both the standard errors and the minimum refuses.
TEST(Verdict, ShapeScaleRefusesOnlyBeyondNoiseAndMinimum) {
  Evidence e = genuine();
  const VerdictThresholds t;
  e.shape_scale = Vec3(1.0, 1.05, 1.0);
  e.shape_scale_se = Vec3(0.005, 0.008, 0.01);
  Verdict v = decide(e, t);
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.rule, "shape_scale");
  EXPECT_NE(v.reason.find("scale along v 1.050"), std::string::npos) << v.reason;
  EXPECT_EQ(e.shape_scale_axis, 1);
  EXPECT_NEAR(e.shape_scale_deviation, 0.05, 1e-12);
  e.shape_scale_se.y() = 0.05 / t.shape_scale_z * 1.01;  // within the noise: kept
  EXPECT_TRUE(decide(e, t).ok);
  e.shape_scale = Vec3(1.0, 1.0 + 0.9 * t.max_shape_scale_deviation, 1.0);  // significant but small: kept
  e.shape_scale_se = Vec3(0.001, 0.001, 0.001);
  EXPECT_TRUE(decide(e, t).ok);
  e.shape_scale_se = Vec3::Zero();  // not measured: nothing to test
  e.shape_scale = Vec3(1.1, 1.1, 1.1);
  EXPECT_TRUE(decide(e, t).ok);
}

}  // namespace
}  // namespace facereg
