// The advice on a `precision` refusal (verdict/advice.hpp): a noisy far capture refused for its
// spread is told how near the camera must come, the law that says so agrees with the fit's own
// covariance re-weighed at that distance, and the same face re-captured there registers; which
// refusals the advice speaks for; registration.json's `advice` as `register` writes it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "facereg/evaluate/evaluate.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/verdict/advice.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "register_cli_fixture.hpp"
#include "sim_options.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

// Ten still frames of a face turned yaw -35, pitch -15 deg at 680 mm, 2x noise, tube and tape
// (one of the calibration study's poses; not a capture the advice was written on), and the same
// face with its median depth at `depth_mm` (0: as drawn), another noise seed.
SimulateOptions far_options(uint64_t seed, double shift_mm = 0) {
  test::Dress d{-35, -15, 0, 680, 2.0};
  d.tube = d.tape = true;
  SimulateOptions o = test::dressed(d, seed);
  o.frames = 10;
  o.distance_mm += shift_mm;
  return o;
}

Simulation far_capture(uint64_t seed, double shift_mm = 0) { return simulate(test::prepared_ct().skin, far_options(seed, shift_mm)); }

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
  EXPECT_TRUE(a.given);
  EXPECT_NE(r.reason.find("would be expected to pass"), std::string::npos);
  // The capture says its depth mode (1280x720): the nose must stay beyond its Min-Z (439 mm), so the
  // nearest advised is Min-Z + the face's relief (its median over its nearest point) + 10 mm, not
  // the 420 mm the prediction aims at; there the spread is predicted under the limit, over the aim.
  EXPECT_TRUE(a.depth_mode_known);
  EXPECT_FALSE(a.depth_mode_changed);  // 848x480's Min-Z is nearer, but its spread 2.3 x at one depth
  EXPECT_EQ(a.depth_mode.width, 1280);
  EXPECT_NEAR(a.min_z_mm, 1004.7 * 55 / 126, 1e-6);
  std::printf("face relief %.1f mm, nearest %.1f mm\n", a.relief_mm, a.nearest_mm);
  EXPECT_GT(a.relief_mm, 15);  // 26 mm at this pose: the nose turned away
  EXPECT_LT(a.relief_mm, 60);
  EXPECT_NEAR(a.nearest_mm, a.min_z_mm + a.relief_mm + AdviceOptions{}.min_z_margin_mm, 1e-6);
  EXPECT_FALSE(a.nearest_by_frame);
  EXPECT_TRUE(a.passes_at_advised);
  EXPECT_DOUBLE_EQ(a.advised_depth_mm, a.nearest_mm);  // clamped: the aim lies nearer than the nose allows
  EXPECT_NEAR(a.advised_depth_mm, 475, 10);
  EXPECT_LT(a.advised_depth_mm, r.evidence.median_depth_mm - 40);
  EXPECT_DOUBLE_EQ(a.aimed_mm, AdviceOptions{}.margin * a.limit_mm);
  EXPECT_GT(a.predicted_at_advised_mm, a.aimed_mm);
  EXPECT_LE(a.predicted_at_advised_mm, a.limit_mm);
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
  // The exponent read between k = 1 and 0.75 extrapolated to the advised k = 0.61 falls 7 % short
  // of the full covariance there; the advice reads it again between 1 and its own k (register.cpp).
  const double first = spread_distance_exponent(s.model.target, r.face_points, r.fine, r.noise, per_patch, s.model.probes);
  const double at_first = predict_precision_spread_mm(noise_only, r.noise, VerdictThresholds{}, a.advised_depth_mm, 0, {}, first);
  const double fit_own =
      predict_precision_spread_mm(noise_only, r.noise, VerdictThresholds{}, a.advised_depth_mm, 0, {}, a.distance_exponent);
  std::printf("exponent %.3f read to k 0.75: %.4f mm; %.3f read to the advised k: %.4f mm\n", first, at_first, a.distance_exponent,
              fit_own);
  EXPECT_NEAR(first, 2.76, 0.05);
  EXPECT_LT(a.distance_exponent, first);
  EXPECT_NEAR(fit_own / full, 1.0, 0.02);
  std::printf("at k = %.3f: law %.4f mm, full covariance %.4f mm (now %.4f)\n", k, law, full, r.evidence.predicted_spread_mm);
  // The same capture in 848x480 (f 665.6 px): the stereo noise 1.51 x per point, the noise patch
  // 2.28 x the colour pixels: at one depth the spread ~ (1004.7 / 665.6)^2 = 2.28 x, less the
  // quantisation's and the CT model's share, which do not change.
  const double coarse = predict_precision_spread_mm(noise_only, r.noise, VerdictThresholds{}, a.advised_depth_mm, 0, {}, 0, 665.6);
  std::printf("848x480 at the advised depth: %.4f mm against %.4f (x %.3f)\n", coarse, law, coarse / law);
  EXPECT_GT(coarse / law, 1.9);
  EXPECT_LT(coarse / law, 2.28);

  // Where the capture does not say its mode (a folder without depth_focal_px), the floor is the
  // fixed 400 mm and the advice is the prediction's own (420 mm; 520 at session 11's margin of 0.9).
  std::vector<Capture> unknown = sim.frames;
  for (Capture& c : unknown) c.depth_focal_px = 0;
  const CaptureAdvice u = register_frames(s.model, unknown, s.detector).advice;
  std::printf("mode unknown: advised %.0f (nearest %.0f), predicted %.3f\n", u.advised_depth_mm, u.nearest_mm, u.predicted_at_advised_mm);
  EXPECT_FALSE(u.depth_mode_known);
  EXPECT_DOUBLE_EQ(u.nearest_mm, AdviceOptions{}.min_face_depth_mm);
  EXPECT_GT(u.advised_depth_mm, u.nearest_mm);  // not clamped: the prediction reached the aim
  EXPECT_NEAR(u.advised_depth_mm, 420, 10);
  EXPECT_NEAR(u.predicted_at_advised_mm, u.aimed_mm, 0.03);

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

// The rule that refuses first, in decide()'s order, on the evidence as it stands (decide() itself
// would recompute the cells' figures).
std::string first_failing(const Evidence& e, const VerdictThresholds& t) {
  for (const RuleCheck& c : verdict_checks(e, t))
    if (!c.pass) return c.rule;
  return "";
}

// Which refusals the advice speaks for: `precision` whatever fails after it; a rule the noise
// inflates alike (AdviceOptions::mendable_rules) refusing first; not a fit whose inliers fail first
// (a capture nearer does not mend a wrong match), nor one `precision` passes.
TEST(Advice, SpeaksForRefusalsANearerCaptureCanMend) {
  const auto& s = test::sample_model();
  const Registration r = register_frames(s.model, far_capture(6101).frames, s.detector);
  ASSERT_EQ(r.rule, "precision");
  const VerdictThresholds t;
  Evidence e = r.evidence;
  EXPECT_EQ(first_failing(e, t), "precision");
  EXPECT_TRUE(advice_applies(e, t));
  e.overlap = 0;  // after `precision` in decide()'s order: it still refused first
  EXPECT_TRUE(advice_applies(e, t));
  e = r.evidence;
  e.cell_chi2 = 2 * t.max_cell_chi2;  // cell_chi2 refuses first, `precision` fails too
  EXPECT_EQ(first_failing(e, t), "cell_chi2");
  EXPECT_TRUE(advice_applies(e, t));
  AdviceOptions none;
  none.mendable_rules.clear();
  EXPECT_FALSE(advice_applies(e, t, none));
  Verdict cells;
  cells.rule = "cell_chi2";
  cells.reason = "the face is off the CT skin all over";
  const std::string said = refusal_with_advice(cells, r.advice);
  EXPECT_EQ(said.rfind(cells.reason, 0), 0u) << said;
  EXPECT_NE(said.find("the pose's standard error inside the head is too wide as well (1.36 mm; limit 0.67 mm)"), std::string::npos) << said;
  EXPECT_NE(said.find("would be expected to pass"), std::string::npos) << said;
  e.tre_spread_mm = 2 * t.max_tre_spread_mm;
  EXPECT_TRUE(advice_applies(e, t));
  e.overlap = 0;  // a wrong pose's mark: a mendable rule refusing first no longer speaks for it
  EXPECT_FALSE(advice_applies(e, t));
  e.overlap = r.evidence.overlap;
  e.inlier_fraction = 0.5 * t.min_inlier_fraction;
  EXPECT_EQ(first_failing(e, t), "inliers");
  EXPECT_FALSE(advice_applies(e, t));
  e = r.evidence;
  e.cell_chi2 = 2 * t.max_cell_chi2;
  e.precision_spread_mm = 0.5 * t.max_predicted_spread_mm;  // refused by cell_chi2 alone
  EXPECT_FALSE(advice_applies(e, t));
}

// registration.json's `advice` as `register` writes it for the same refused far capture: the
// fields a navigation user reads (the advised face depth, expected to pass there, the spread it
// aims at, what set the nearest depth) and the refusal line saying the same depth.
TEST(Advice, RegistrationJsonSaysTheAdvisedDepth) {
  const std::string cap = test::write_sim("advice_cli_far", test::prepared_ct().skin, far_options(6101));
  const std::string out = test::scratch_dir("advice_cli_far_out");
  const auto run = test::run_cli("register --ct-model " + test::ct_model_dir() + " --capture " + cap + " --out " + out + " --no-report");
  ASSERT_EQ(run.exit_code, 3) << run.err;
  const auto j = test::read_json(out + "/registration.json");
  EXPECT_EQ(j["status"], "failed");
  EXPECT_EQ(j["failed_rule"], "precision");
  ASSERT_TRUE(j.contains("advice")) << j.dump();
  const auto& a = j["advice"];
  std::printf("advice: %s\n", a.dump().c_str());
  const double face = a["face_depth_mm"].get<double>(), advised = a["advised_face_depth_mm"].get<double>();
  const double limit = a["limit_mm"].get<double>();
  EXPECT_NEAR(face, 707, 15);
  EXPECT_GT(a["precision_spread_mm"].get<double>(), limit);
  EXPECT_TRUE(a["given_with_refusal"].get<bool>());
  EXPECT_TRUE(a["expected_to_pass_at_advised"].get<bool>());
  EXPECT_NEAR(limit, 2.0 / 3.0, 1e-9);
  EXPECT_DOUBLE_EQ(a["aimed_mm"].get<double>(), AdviceOptions{}.margin * limit);
  // The simulated folder says its depth mode: the nearest is 1280x720's Min-Z under the face's relief.
  EXPECT_EQ(a["depth_mode"], "1280x720");
  EXPECT_EQ(a["depth_mode_changed"], false);
  EXPECT_NEAR(a["depth_min_z_mm"].get<double>(), 438.6, 0.1);
  EXPECT_GT(a["predicted_at_advised_mm"].get<double>(), a["aimed_mm"].get<double>());
  EXPECT_LE(a["predicted_at_advised_mm"].get<double>(), limit);
  EXPECT_DOUBLE_EQ(advised, a["nearest_face_depth_mm"].get<double>());
  EXPECT_LT(advised, face - 40);
  EXPECT_GT(a["distance_exponent"].get<double>(), 2);
  EXPECT_GT(a["limit_face_depth_mm"].get<double>(), advised);
  EXPECT_EQ(a["nearest_set_by"], "sensor");
  EXPECT_NEAR(a["nearest_face_depth_mm"].get<double>(),
              a["depth_min_z_mm"].get<double>() + a["face_relief_mm"].get<double>() + AdviceOptions{}.min_z_margin_mm, 1e-6);
  EXPECT_EQ(a["frames_fused"], 10);
  EXPECT_EQ(a["frames_needed"], 0);
  char said[64];
  std::snprintf(said, sizeof said, "the camera at <= %.0f mm from the face", advised);
  EXPECT_NE(j["reason"].get<std::string>().find(said), std::string::npos) << j["reason"];

  // The same folder without its depth mode (an Open3D recorder's): the fixed 400 mm floor and no
  // mode; `register --depth-mode 1280x720` gives it back.
  const std::string intrinsics = cap + "/camera_intrinsic.json";
  auto k = test::read_json(intrinsics);
  ASSERT_TRUE(k.contains("depth_focal_px"));
  EXPECT_NEAR(k["depth_focal_px"].get<double>(), 1004.7, 1e-9);
  k.erase("depth_focal_px");
  std::ofstream(intrinsics) << k.dump(2) << "\n";
  for (const std::string mode : {"", "1280x720"}) {
    const std::string out2 = test::scratch_dir("advice_cli_far_out_mode" + mode);
    const auto again = test::run_cli("register --ct-model " + test::ct_model_dir() + " --capture " + cap + " --out " + out2 +
                                     " --no-report" + (mode.empty() ? "" : " --depth-mode " + mode));
    ASSERT_EQ(again.exit_code, 3) << again.err;
    const auto b = test::read_json(out2 + "/registration.json")["advice"];
    std::printf("--depth-mode '%s': advised %.0f, nearest %.0f\n", mode.c_str(), b["advised_face_depth_mm"].get<double>(),
                b["nearest_face_depth_mm"].get<double>());
    if (mode.empty()) {
      EXPECT_FALSE(b.contains("depth_mode"));
      EXPECT_DOUBLE_EQ(b["nearest_face_depth_mm"].get<double>(), AdviceOptions{}.min_face_depth_mm);
      EXPECT_DOUBLE_EQ(std::fmod(b["advised_face_depth_mm"].get<double>(), 10.0), 0.0);  // rounded down to 10 mm
    } else {
      EXPECT_EQ(b["depth_mode"], "1280x720");
      EXPECT_DOUBLE_EQ(b["advised_face_depth_mm"].get<double>(), advised);
    }
  }
  const auto wrong = test::run_cli("register --ct-model " + test::ct_model_dir() + " --capture " + cap + " --out " + out +
                                   " --no-report --depth-mode 848");
  EXPECT_EQ(wrong.exit_code, 2) << wrong.err;
}

}  // namespace
}  // namespace facereg
