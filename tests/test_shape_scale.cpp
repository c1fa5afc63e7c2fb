// The verdict's shape rule (verdict/shape_scale.hpp): a head stretched 5 % superior-inferiorly --
// a CT whose slice spacing is wrong -- captured with every occluder on (tube, tape, eye pads, a
// drape to the chin: the cell tests see too little of the face to catch it) is refused by
// `shape_scale`, and a genuine capture so dressed is accepted with its per-axis scale within the
// limit. docs/verdict.md, "A head of the wrong shape". And the isotropic scale a camera's depth scale
// error reads as (docs/verdict.md, "The camera's depth scale").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "facereg/evaluate/evaluate.hpp"
#include "facereg/pipeline/load_capture.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/track/track.hpp"
#include "facereg/verdict/shape_scale.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"

namespace facereg {
namespace {

test::Dress occluded_dress() {
  test::Dress d{30, 0, 0, 650};
  d.depth_scale = 0.0001;
  d.tube = d.tape = d.eye_pads = true;
  d.drape = DrapeEdge::kChin;
  return d;
}

SimulateOptions occluded_options(uint64_t seed) { return test::dressed(occluded_dress(), seed); }

Registration occluded(const Mesh& skin, uint64_t seed, TreStats* tre) {
  const auto& s = test::sample_model();
  // A burst of ten still frames, as `register` registers by default: since `precision` counts a
  // 0.25 mm skin offset (session 11) one frame of the genuine head reads 0.77 mm (limit 0.67).
  SimulateOptions so = occluded_options(seed);
  so.frames = kDefaultStillFrames;
  const test::Dress d = occluded_dress();
  const Simulation sim = simulate(skin, so);
  const Registration r = register_frames(s.model, sim.frames, s.detector);
  *tre = compute_tre(test::prepared_ct().tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
  const Evidence& e = r.evidence;
  std::printf("%s seed %llu: path %s, %s, max TRE %.2f mm, shape %.3f / %.3f / %.3f (SE %.3f / %.3f / %.3f)\n", test::describe(d).c_str(),
              static_cast<unsigned long long>(seed), r.camera_landmarks.path.c_str(), r.ok ? "ok" : r.rule.c_str(), tre->max_mm,
              e.shape_scale.x(), e.shape_scale.y(), e.shape_scale.z(), e.shape_scale_se.x(), e.shape_scale_se.y(), e.shape_scale_se.z());
  return r;
}

// The case main accepted at the 0.75 mm precision limit with max TRE 4.01 mm (the verdict study's
// "head z1.05", yaw 30, 650 mm, seed 7), and the genuine head at the same pose.
TEST(ShapeScale, StretchedOccludedHeadRefusedGenuineAccepted) {
  const auto& ct = test::prepared_ct();
  const VerdictThresholds t;
  TreStats tre;
  const Mesh stretched = warp_head(ct.skin, ct.head_centre, Vec3(1, 1, 1.05));
  const Registration bad = occluded(stretched, 7, &tre);
  EXPECT_FALSE(bad.ok);
  // Ten frames' cells see it first (cell_chi2, before shape_scale in decide()'s order); the shape
  // rule refuses it on its own too.
  EXPECT_TRUE(bad.rule == "shape_scale" || bad.rule == "cell_chi2") << bad.reason;
  EXPECT_GT(bad.evidence.shape_scale_deviation, t.max_shape_scale_deviation);
  // The stretch is found along v (up the face, ~ superior): 1.036 of the true 1.05 (v is not
  // exactly S-I, and the rigid fit absorbs a little of it).
  EXPECT_GT(bad.evidence.shape_scale.y(), 1.025);
  EXPECT_LT(bad.evidence.shape_scale.y(), 1.06);
  EXPECT_GT(tre.max_mm, 2.0);

  const Registration good = occluded(ct.skin, 8, &tre);
  EXPECT_TRUE(good.ok) << good.reason;
  EXPECT_LT(tre.max_mm, 1.0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(std::abs(good.evidence.shape_scale[k] - 1.0), t.max_shape_scale_deviation) << "axis " << k;
    EXPECT_GT(good.evidence.shape_scale_se[k], 0.0) << "axis " << k;
  }
}

// The tracker's light verdict has the rule too: a tracked frame of the genuine head (frontal, 500
// mm, nothing on the face: the tracker leaves out no tape by colour) carries the per-axis scale and
// its standard errors (what decide() tests; the rule's own refusals are in test_verdict.cpp), within
// the limit (a swapped head is refused on the tracking step: test_track.cpp).
TEST(ShapeScale, TrackerMeasuresTheShape) {
  const auto& s = test::sample_model();
  const auto& ct = test::prepared_ct();
  const VerdictThresholds t;
  const test::Dress d{0, 0, 0, 500};
  Tracker tracker(s.model, s.detector);
  const TrackFrame first = tracker.process(simulate(ct.skin, test::dressed(d, 8)).frames[0], 0, 0);
  ASSERT_TRUE(first.ok) << first.reason;
  const TrackFrame same = tracker.process(simulate(ct.skin, test::dressed(d, 9)).frames[0], 1, 1.0 / 30);
  const Evidence& e = same.evidence;
  std::printf("tracked genuine frame: path %s %s, shape %.3f / %.3f / %.3f (SE %.3f / %.3f / %.3f)\n", same.path.c_str(),
              same.track_rule.c_str(), e.shape_scale.x(), e.shape_scale.y(), e.shape_scale.z(), e.shape_scale_se.x(), e.shape_scale_se.y(),
              e.shape_scale_se.z());
  EXPECT_EQ(same.path, "track") << same.track_reason;
  EXPECT_TRUE(same.ok) << same.reason;
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(e.shape_scale_se[k], 0.0) << "axis " << k;
    EXPECT_LT(std::abs(e.shape_scale[k] - 1.0), t.max_shape_scale_deviation) << "axis " << k;
  }
}

// A camera whose depth scale is 0.5 % long (SimulateOptions::depth_bias_pct), frontal at 450 mm:
// the face reads (1 + e) its size and the fit lays the CT (1 + e) as far, the targets shifted by
// e x the face's range (~2.4 mm) while the surface rules pass it. What the tool must do: read the
// scale (it moves by e against the same capture from a true camera, paired noise), predict the
// shift, and refuse by `depth_scale` -- here, near, where the face can tell; beyond ~500 mm it
// cannot (docs/verdict.md, "The camera's depth scale"). The true camera's capture is accepted.
TEST(ShapeScale, DepthScaleErrorIsReadAndItsShiftPredicted) {
  const auto& s = test::sample_model();
  const auto& ct = test::prepared_ct();
  const test::Dress d{0, 0, 0, 450};
  SimulateOptions so = test::dressed(d, 900);
  const Simulation plain_sim = simulate(ct.skin, so);
  so.depth_bias_pct = 0.5;
  const Simulation biased_sim = simulate(ct.skin, so);
  const Registration plain = register_capture(s.model, plain_sim.frames[0], s.detector);
  const Registration biased = register_capture(s.model, biased_sim.frames[0], s.detector);
  const TreStats tre = compute_tre(ct.tre_targets, biased.fine.ct_to_camera, biased_sim.scene.pose.ct_to_camera);
  const Evidence& p = plain.evidence;
  const Evidence& b = biased.evidence;
  std::printf(
      "depth scale: true camera %.4f +- %.4f, 0.5 %% long %.4f +- %.4f (range %.0f mm, shift %.2f +- %.2f mm, %s); max TRE %.2f mm\n",
      p.depth_scale, p.depth_scale_se, b.depth_scale, b.depth_scale_se, b.face_range_mm, b.depth_scale_shift_mm, b.depth_scale_shift_se_mm,
      biased.ok ? "accepted" : biased.rule.c_str(), tre.max_mm);
  ASSERT_TRUE(plain.fine.converged && biased.fine.converged);
  EXPECT_NEAR(b.depth_scale - p.depth_scale, 0.005, 0.0015);  // measured 0.0050
  EXPECT_GT(b.depth_scale_se, 0.0);
  EXPECT_LT(b.depth_scale_se, 0.0015);  // measured 0.0009
  EXPECT_NEAR(b.face_range_mm, 480, 60);
  // The fit moved the targets by e x the face's range against the true camera's fit, as
  // depth_scale_shift_mm assumes.
  const double moved = compute_tre(ct.tre_targets, biased.fine.ct_to_camera, plain.fine.ct_to_camera).mean_mm;
  EXPECT_NEAR(moved, 0.005 * b.face_range_mm, 0.5);
  EXPECT_GT(tre.max_mm, 2.0);
  EXPECT_TRUE(plain.ok) << plain.reason;
  EXPECT_FALSE(biased.ok);
  EXPECT_EQ(biased.rule, "depth_scale") << biased.reason;
}

// The standard errors count the noise as the pose's predicted spread counts it
// (predicted_pose_covariance): the depth unit's quantisation, white from pixel to pixel, once per
// point, the rest once per noise patch. Each axis's variance is then a weighted mean of the
// inliers' c_i = (P (sigma_i^2 - w_i^2) + w_i^2) / (P sigma_i^2) (P points per patch, w_i the white
// share) times the all-per-patch variance, so its ratio lies in [min c_i, max c_i]; the scales
// themselves do not change. Frontal at 450 mm in 1 mm units, where the quantisation is a large
// share of sigma^2, the errors fall; in 0.1 mm units they stay.
TEST(ShapeScale, QuantisationCountsOncePerPointAsInThePoseSpread) {
  const auto& s = test::sample_model();
  const auto& ct = test::prepared_ct();
  const VerdictThresholds t;
  for (const double unit : {0.001, 0.0001}) {
    test::Dress d{0, 0, 0, 450};
    d.depth_scale = unit;
    const Registration r = register_capture(s.model, simulate(ct.skin, test::dressed(d, 901)).frames[0], s.detector);
    ASSERT_TRUE(r.fine.converged) << r.reason;
    const std::vector<double> sigma = point_sigmas(r.noise, s.model.target, r.face_points, r.fine);
    const std::vector<double> white = point_white_sigmas(r.noise, s.model.target, r.face_points, r.fine);
    const double per_patch = kept_points_per_patch(r.evidence, t, PatchUse::kMisfit);
    const ShapeScale all_per_patch = shape_scale(s.model.target, s.model.region.frame, r.face_points, r.fine, sigma, per_patch);
    const ShapeScale counted = shape_scale(s.model.target, s.model.region.frame, r.face_points, r.fine, sigma, per_patch, white);
    double c_min = 1, c_max = 0;
    for (size_t i = 0; i < sigma.size(); ++i) {
      if (r.fine.match[i] < 0 || !(std::abs(r.fine.residual_mm[i]) <= 3.0 * sigma[i])) continue;
      const double var = sigma[i] * sigma[i], w = std::min(var, white[i] * white[i]);
      const double c = (per_patch * (var - w) + w) / (per_patch * var);
      c_min = std::min(c_min, c);
      c_max = std::max(c_max, c);
    }
    std::printf(
        "%s units: %.1f kept points per patch, c %.3f-%.3f; SE %.5f / %.5f / %.5f -> %.5f / %.5f / %.5f, depth scale SE %.5f -> %.5f\n",
        unit == 0.001 ? "1 mm" : "0.1 mm", per_patch, c_min, c_max, all_per_patch.standard_error.x(), all_per_patch.standard_error.y(),
        all_per_patch.standard_error.z(), counted.standard_error.x(), counted.standard_error.y(), counted.standard_error.z(),
        all_per_patch.isotropic_se, counted.isotropic_se);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(r.evidence.shape_scale_se[k], counted.standard_error[k]) << "axis " << k;  // the pipeline counts so
      EXPECT_NEAR(counted.scale[k], all_per_patch.scale[k], 1e-12) << "axis " << k;
      const double ratio = std::pow(counted.standard_error[k] / all_per_patch.standard_error[k], 2);
      EXPECT_GE(ratio, c_min - 1e-9) << "axis " << k;
      EXPECT_LE(ratio, c_max + 1e-9) << "axis " << k;
      if (unit == 0.001) {
        EXPECT_LT(ratio, 0.9) << "axis " << k;  // the quantisation's share at 450 mm
      } else {
        EXPECT_GT(ratio, 0.97) << "axis " << k;
      }
    }
    EXPECT_EQ(r.evidence.depth_scale_se, counted.isotropic_se);
    EXPECT_NEAR(counted.isotropic, all_per_patch.isotropic, 1e-12);
    EXPECT_LT(counted.isotropic_se, all_per_patch.isotropic_se * (unit == 0.001 ? 0.95 : 1.0 + 1e-12));
  }
}

}  // namespace
}  // namespace facereg
