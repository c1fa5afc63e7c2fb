// The advice on a `precision` refusal (verdict/advice.hpp): a noisy far capture refused for its
// spread is told how near the camera must come, the law that says so agrees with the fit's own
// covariance re-weighed at that distance, and the same face re-captured there registers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "facereg/evaluate/evaluate.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/verdict/advice.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"

namespace facereg {
namespace {

// Ten still frames of a face turned yaw -35, pitch -15 deg at 680 mm, 2x noise, tube and tape
// (one of the calibration study's poses; not a capture the advice was written on), and the same
// face with its median depth at `depth_mm` (0: as drawn), another noise seed.
Simulation far_capture(uint64_t seed, double shift_mm = 0) {
  test::Dress d{-35, -15, 0, 680, 2.0};
  d.tube = d.tape = true;
  SimulateOptions o = test::dressed(d, seed);
  o.frames = 10;
  o.distance_mm += shift_mm;
  return simulate(test::prepared_ct().skin, o);
}

TEST(Advice, RefusedFarNoisyCaptureIsAdvisedADistanceWhereItRegisters) {
  const auto& s = test::sample_model();
  const Simulation sim = far_capture(6101);
  const Registration r = register_frames(s.model, sim.frames, s.detector);
  const TreStats tre = compute_tre(test::prepared_ct().tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
  const CaptureAdvice& a = r.advice;
  std::printf("refused: %s\nface depth %.0f mm, precision %.3f mm (predicted %.3f x misfit %.2f), max TRE %.2f mm\n", r.reason.c_str(),
              r.evidence.median_depth_mm, r.evidence.precision_spread_mm, r.evidence.predicted_spread_mm, r.evidence.misfit_factor,
              tre.max_mm);
  std::printf("advice: limit depth %.0f, advised %.0f (nearest %.0f), predicted %.3f; static share %.2f, frames needed %d (%.3f at %d)\n",
              a.limit_depth_mm, a.advised_depth_mm, a.nearest_mm, a.predicted_at_advised_mm, a.static_share, a.frames_needed,
              a.predicted_at_max_frames_mm, a.max_frames);
  ASSERT_FALSE(r.ok);
  ASSERT_EQ(r.rule, "precision");
  ASSERT_TRUE(a.computed);
  EXPECT_NE(r.reason.find("would be expected to pass"), std::string::npos);
  // Within the band the verdict was measured on (400-800 mm), nearer than now, and expected to pass.
  EXPECT_TRUE(a.passes_at_advised);
  EXPECT_GE(a.advised_depth_mm, 450);
  EXPECT_LT(a.advised_depth_mm, r.evidence.median_depth_mm - 40);
  EXPECT_NEAR(a.predicted_at_advised_mm, 0.9 * a.limit_mm, 0.03);
  EXPECT_GT(a.limit_depth_mm, a.advised_depth_mm);
  // The simulator's sensor repeats half its noise variance from frame to frame: the measured
  // fusion reads that share back, and more frames alone cannot reach the limit at 2x and this far.
  EXPECT_NEAR(a.static_share, 0.5, 0.15);
  EXPECT_EQ(a.frames_needed, 0);

  // The law against the fit's full covariance re-weighed at the advised depth: the stereo noise of
  // every point x k^2 (its own grazing kept) and k^2 x the points per patch (the face on 1 / k^2 of
  // the pixels), k = advised / now. The misfit's share held out of both.
  const double k = a.advised_depth_mm / r.evidence.median_depth_mm;
  NoiseModel nearer = r.noise;
  nearer.scale *= k * k;
  const Mat3 rot = r.fine.ct_to_camera.linear();
  std::vector<double> sigma(r.face_points.size(), 1.0);
  for (size_t i = 0; i < r.face_points.size(); ++i)
    if (r.fine.match[i] >= 0)
      sigma[i] = nearer.point_sigma_mm(r.face_points[i], rot * s.model.target.normals[r.fine.match[i]].cast<double>());
  const double per_patch = kept_points_per_patch(r.evidence, VerdictThresholds{}, PatchUse::kPoseSpread);
  const double full = predicted_spread_mm(s.model.target, r.face_points, r.fine, sigma, per_patch * k * k, s.model.probes,
                                          point_white_sigmas(nearer, s.model.target, r.face_points, r.fine));
  Evidence noise_only = r.evidence;
  noise_only.precision_spread_mm = noise_only.predicted_spread_mm;
  noise_only.misfit_factor = 1;
  noise_only.cell_chi2 = 0;
  const double law = predict_precision_spread_mm(noise_only, r.noise, VerdictThresholds{}, a.advised_depth_mm);
  const double exponent = spread_distance_exponent(s.model.target, r.face_points, r.fine, r.noise, per_patch, s.model.probes);
  const double fit_own = predict_precision_spread_mm(noise_only, r.noise, VerdictThresholds{}, a.advised_depth_mm, 0, {}, exponent);
  std::printf("exponent %.3f: %.4f mm\n", exponent, fit_own);
  EXPECT_NEAR(fit_own / full, 1.0, 0.05);
  std::printf("at k = %.3f: law %.4f mm, full covariance %.4f mm (now %.4f)\n", k, law, full, r.evidence.predicted_spread_mm);

  // The same face re-captured at the advised depth (the camera moved along its axis), new noise.
  const Simulation again = far_capture(6102, a.advised_depth_mm - r.evidence.median_depth_mm);
  const Registration r2 = register_frames(s.model, again.frames, s.detector);
  ASSERT_TRUE(r2.ok || r2.stage == "verdict") << r2.reason;
  const TreStats tre2 = compute_tre(test::prepared_ct().tre_targets, r2.fine.ct_to_camera, again.scene.pose.ct_to_camera);
  std::printf("re-capture: %s, face depth %.0f mm, precision %.3f mm (advice predicted %.3f), max TRE %.2f mm\n",
              r2.ok ? "ok" : r2.reason.c_str(), r2.evidence.median_depth_mm, r2.evidence.precision_spread_mm, a.predicted_at_advised_mm,
              tre2.max_mm);
  EXPECT_TRUE(r2.ok) << r2.reason;
  EXPECT_LT(tre2.max_mm, 1.5);
  EXPECT_NEAR(r2.evidence.median_depth_mm, a.advised_depth_mm, 10);
  EXPECT_NEAR(r2.evidence.precision_spread_mm / a.predicted_at_advised_mm, 1.0, 0.2);
}

}  // namespace
}  // namespace facereg
