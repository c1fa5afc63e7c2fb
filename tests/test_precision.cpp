// The fine fit's precision at elevated noise (issue 8): the per-point noise model against the
// residuals the simulator's sensor gives, and the cheeks' lever arm on a far-turned face. Both
// crop the face under the TRUE pose and run fine from it: what is measured is the fit, not the
// coarse stage (facereg_fine_precision_study does the same over many poses, docs/benchmarks.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "facereg/capture/depth_noise.hpp"
#include "facereg/core/select.hpp"
#include "facereg/evaluate/evaluate.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/verdict/stability.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"

namespace facereg {
namespace {

struct TruthFit {
  FaceCrop crop;
  NoiseModel noise;
  FineResult fine;
  double predicted_spread_mm = 0;
};

// Crop under the truth (as register_capture crops under a pose), measured noise, fine from the truth.
TruthFit fit_from_truth(const CtModel& model, const Simulation& sim) {
  const Capture& cap = sim.frames[0];
  const RegisterOptions ro;
  const Image<uint8_t> occluders = find_occluders(cap, ro.occluders);
  TruthFit t;
  t.crop = crop_face(model, depth_points(cap, &occluders), sim.scene.pose.ct_to_camera, ro.max_face_points);
  t.noise.depth_unit_mm = cap.depth_scale * 1000.0;
  t.noise.model_sigma_mm = model.model_sigma_mm;
  const DepthNoiseEstimate e = estimate_depth_noise(cap);
  t.noise.set_measured(e.coefficient, e.median_depth_mm);
  t.fine = fine_register(model.target, t.crop.points, sim.scene.pose.ct_to_camera, fine_options_for(ro.fine, t.noise, t.crop.points));
  const double per_patch = noise_patch_px(ro.verdict, cap.camera.fx, PatchUse::kPoseSpread) * static_cast<double>(t.crop.points.size()) /
                           static_cast<double>(t.crop.pixels);
  t.predicted_spread_mm =
      predicted_spread_mm(model.target, t.crop.points, t.fine, point_sigmas(t.noise, model.target, t.crop.points, t.fine), per_patch,
                          model.probes, point_white_sigmas(t.noise, model.target, t.crop.points, t.fine));
  return t;
}

// The sensor's depth error grows as 1 / cos(incidence) (simulator and D415 alike), but it moves the
// point along its ray, which the point-to-plane residual sees x cos(incidence): the residual's
// sigma does not grow with the angle. NoiseModel::point_sigma_mm says so; sigma(z) x grazing (the
// depth error itself) would put the oblique points' sigma 2-3 x too high and weigh them away.
TEST(Precision, PointSigmaFollowsTheResidualsAcrossIncidence) {
  const CtModel& model = test::sample_model().model;
  const Simulation sim = simulate(test::prepared_ct().skin, test::dressed({45, 5, 0, 550, 2.0}, 5101));
  const TruthFit t = fit_from_truth(model, sim);
  ASSERT_TRUE(t.fine.converged);
  const Mat3 rot = t.fine.ct_to_camera.linear();
  // |r| / sigma_i for the per-point model and the "depth error" model, per band: < 30, 55-78 deg.
  std::vector<double> model_ratio[2], depth_ratio[2];
  for (size_t i = 0; i < t.crop.points.size(); ++i) {
    const int m = t.fine.match[i];
    if (m < 0) continue;
    const Vec3& p = t.crop.points[i];
    const Vec3 n = rot * model.target.normals[m].cast<double>();
    const double cos_inc = std::abs(n.dot(p.normalized()));
    const double deg = std::acos(std::min(1.0, cos_inc)) * 180 / M_PI;
    const int band = deg < 30 ? 0 : (deg >= 55 && deg < 78 ? 1 : -1);
    if (band < 0) continue;
    const double r = std::abs(t.fine.residual_mm[i]);
    model_ratio[band].push_back(r / t.noise.point_sigma_mm(p, n));
    depth_ratio[band].push_back(r / (t.noise.sigma_mm(p.z()) * std::min(1.0 / cos_inc, t.noise.grazing_cap)));
  }
  ASSERT_GT(model_ratio[1].size(), 300u);
  auto robust = [](const std::vector<double>& a) { return 1.4826 * median(a); };
  const double head_on = robust(model_ratio[0]), oblique = robust(model_ratio[1]);
  const double depth_oblique = robust(depth_ratio[1]) / robust(depth_ratio[0]);
  std::printf("residual / point sigma: %.3f head-on (%zu), %.3f oblique (%zu); as a depth error: oblique / head-on %.3f\n", head_on,
              model_ratio[0].size(), oblique, model_ratio[1].size(), depth_oblique);
  EXPECT_NEAR(head_on, 1.0, 0.15);  // the measured scale and the model agree on the face
  EXPECT_NEAR(oblique / head_on, 1.0, 0.2);
  EXPECT_LT(depth_oblique, 0.6);  // the grazing factor on the residual would be wrong by > 1.6 x (0.41 when written)
}

// A face turned 50 deg at 2x noise shows one cheek: the region's cheekbones (face_region, |u| <= 1.2 d
// below the brows) lengthen the lever arm the rotation rests on. The noise-predicted spread inside the
// head falls: a property of the geometry, not of one noise draw. One draw's error can go either way
// (on these two it grew, 1.40 -> 1.67 and 0.64 -> 0.84 mm, when written); over 96 fits from the truth
// the RMS max TRE fell 0.93 -> 0.87 and 1.08 -> 0.86 mm (facereg_fine_precision_study, seeds 11, 12),
// so here it is only held under the 2 mm the verdict must never accept.
TEST(Precision, CheeksPinATurnedFaceDown) {
  const CtModel& with_cheeks = test::sample_model().model;
  CtModel without = with_cheeks;  // the target (region + 20 mm margin) already holds the cheeks
  without.region.u_half_cheek = 0;
  const auto& ct = test::prepared_ct();
  for (const test::Dress d : {test::Dress{50, 0, 0, 600, 2.0}, test::Dress{-55, 10, 20, 550, 2.0}}) {
    const Simulation sim = simulate(ct.skin, test::dressed(d, 5102));
    const TruthFit a = fit_from_truth(without, sim), b = fit_from_truth(with_cheeks, sim);
    const TreStats ta = compute_tre(ct.tre_targets, a.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    const TreStats tb = compute_tre(ct.tre_targets, b.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("%s: points %zu -> %zu, predicted spread %.3f -> %.3f mm, max TRE %.2f -> %.2f mm\n", test::describe(d).c_str(),
                a.crop.pixels, b.crop.pixels, a.predicted_spread_mm, b.predicted_spread_mm, ta.max_mm, tb.max_mm);
    EXPECT_GT(b.crop.pixels, a.crop.pixels * 1.1);
    EXPECT_LT(b.predicted_spread_mm, 0.93 * a.predicted_spread_mm);
    EXPECT_LT(tb.max_mm, 2.0);
  }
}

// The stereo window is fixed in the depth imagers' pixels: at 1280x720 (colour fx 924 px) it spans
// 2.25 x the colour pixels it spans at 640x480, so the face holds no more independent noise patches
// and the pose is no better known. The predicted spread counted pixels / 25 and read 1.5 x too
// small at 1280x720, which let a far-turned 2x-noise face through precision with max TRE 2.01 mm
// (facereg_variation_study). The same capture at both resolutions: the same predicted spread.
TEST(Precision, PredictedSpreadDoesNotGrowWithTheColourResolution) {
  const test::SampleModel& m = test::sample_model();
  const auto& ct = test::prepared_ct();
  EXPECT_NEAR(noise_patch_px(VerdictThresholds{}, d415_color_camera(1280, 720).fx), 25.0 * 2.25, 0.05);
  EXPECT_NEAR(noise_patch_px(VerdictThresholds{}, d415_color_camera(640, 480).fx), 25.0, 1e-4);
  EXPECT_NEAR(noise_patch_px(VerdictThresholds{}, d415_color_camera(1280, 720).fx, PatchUse::kPoseSpread), 42.1 * 2.25, 0.1);
  SimulateOptions so = test::dressed(test::Dress{-20, 5, 0, 600, 2.0, DrapeEdge::kNone, true}, 5203);
  const Registration low = register_capture(m.model, simulate(ct.skin, so).frames[0], m.detector);
  so.width = 1280;
  so.height = 720;
  const Simulation sim = simulate(ct.skin, so);
  const Registration high = register_capture(m.model, sim.frames[0], m.detector);
  std::printf("predicted spread 640x480 %.3f mm (%s), 1280x720 %.3f mm (%s)\n", low.evidence.predicted_spread_mm,
              low.ok ? "ok" : low.rule.c_str(), high.evidence.predicted_spread_mm, high.ok ? "ok" : high.rule.c_str());
  ASSERT_GT(low.evidence.predicted_spread_mm, 0);
  EXPECT_NEAR(high.evidence.predicted_spread_mm / low.evidence.predicted_spread_mm, 1.0, 0.2);
  if (high.ok) {
    EXPECT_LT(compute_tre(ct.tre_targets, high.fine.ct_to_camera, sim.scene.pose.ct_to_camera).max_mm, 2.0);
  }
}

// The rounding error between two depth grids of one scene, per pixel (mm; NaN where either grid
// has no skin depth): its mean, RMS and correlation at a lag, as the quantisation tests read it.
struct ErrorField {
  int width = 0, height = 0, count = 0;
  std::vector<double> e;
  double mean = 0, var = 0;
  double rms() const { return std::sqrt(var); }
  double rho(int dx, int dy) const {
    double c = 0;
    int m = 0;
    for (int y = std::max(0, -dy); y < height - std::max(0, dy); ++y)
      for (int x = std::max(0, -dx); x < width - std::max(0, dx); ++x) {
        const double u = e[static_cast<size_t>(y) * width + x], t = e[static_cast<size_t>(y + dy) * width + x + dx];
        if (std::isnan(u) || std::isnan(t)) continue;
        c += (u - mean) * (t - mean);
        ++m;
      }
    return c / m / var;
  }
};

template <class Value>
ErrorField error_field(int width, int height, Value value) {
  ErrorField f{width, height, 0, std::vector<double>(static_cast<size_t>(width) * height, std::nan(""))};
  double sum = 0, sum_sq = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double v = value(x, y);
      if (std::isnan(v)) continue;
      f.e[static_cast<size_t>(y) * width + x] = v;
      sum += v, sum_sq += v * v, ++f.count;
    }
  if (f.count) f.mean = sum / f.count, f.var = sum_sq / f.count - f.mean * f.mean;
  return f;
}

// predicted_pose_covariance counts the depth unit's quantisation once per point, not per noise
// patch: the quantisation error e = q(z) - z of the sensor's depth on a face is white (measured on
// the simulator: same seed, 1 mm units against 0.05 mm ones). On a smooth face one would expect
// neighbours to share it, but the skin's depth moves ~0.45 mm per pixel (median) at 450 mm, and a
// sawtooth shifted by a random fraction of its period averages to no correlation: |rho| <= 0.05
// at lags 1-3 px, even without noise; its integral over 13 x 13 px is 0.8-1.2 px against the stereo
// noise's 42 (docs/verdict.md). A depth smoothed or correlated by the sensor would fail this.
TEST(Precision, DepthQuantisationIsWhiteOnTheFace) {
  const Mesh& skin = test::prepared_ct().skin;
  for (const double noise : {0.0, 1.0}) {
    test::Dress d{0, 0, 0, 450, noise};
    SimulateOptions coarse = test::dressed(d, 9401), fine = coarse;
    fine.depth_scale = 5e-5;
    const Simulation a = simulate(skin, coarse), b = simulate(skin, fine);
    const Image<uint16_t>& qa = a.frames[0].depth;
    const Image<uint16_t>& qb = b.frames[0].depth;
    const ErrorField f = error_field(qa.width, qa.height, [&](int x, int y) {
      if (a.scene.label(x, y) != static_cast<uint8_t>(SceneLabel::kSkin) || !qa(x, y) || !qb(x, y)) return std::nan("");
      return qa(x, y) * 1.0 - qb(x, y) * 0.05;  // mm
    });
    ASSERT_GT(f.count, 10000);
    EXPECT_NEAR(f.rms(), 1.0 / std::sqrt(12.0), 0.01) << noise;  // unit / sqrt(12), as NoiseModel has it
    double area = 0;
    for (int dy = -6; dy <= 6; ++dy)
      for (int dx = -6; dx <= 6; ++dx) {
        const double r = f.rho(dx, dy);
        area += r;
        if (std::abs(dx) + std::abs(dy) >= 1 && std::max(std::abs(dx), std::abs(dy)) <= 3) {
          EXPECT_LT(std::abs(r), 0.1) << noise << " lag " << dx << "," << dy;
        }
      }
    std::printf("quantisation error at %.0fx noise: RMS %.3f mm, rho(1,0) %.3f, rho(0,1) %.3f, area %.2f px\n", noise, f.rms(), f.rho(1, 0),
                f.rho(0, 1), area);
    EXPECT_GT(area, 0.6) << noise;
    EXPECT_LT(area, 1.6) << noise;
  }
}

// Twelve noise draws of one capture of the sample CT's own skin (0 deg, 650 mm, 2x noise: where
// `precision` binds), each registered by fine from the truth: nothing but noise is left in them.
struct NoiseDraws {
  double rms_worst_mm = 0;        ///< RMS error over the draws at the worst of the 200 TRE targets
  std::vector<double> predicted;  ///< the predicted spread at the worst target, per draw
  std::vector<double> precision;  ///< ... times the verdict's misfit factor, per draw
  std::vector<double> cell_chi2;  ///< the verdict's cell chi2, per draw
};

const NoiseDraws& noise_draws() {
  static const NoiseDraws d = [] {
    NoiseDraws out;
    const test::SampleModel& m = test::sample_model();
    const auto& ct = test::prepared_ct();
    std::vector<double> sum_sq(ct.tre_targets.size(), 0.0);
    int fits = 0;
    for (uint64_t seed = 9301; seed <= 9312; ++seed) {
      const Simulation sim = simulate(ct.skin, test::dressed({0, 0, 0, 650, 2.0}, seed));
      const Rigid& truth = sim.scene.pose.ct_to_camera;
      RegisterOptions ro;
      ro.given_pose = truth;
      const Registration r = register_capture(m.model, sim.frames[0], m.detector, ro);
      EXPECT_TRUE(r.fine.converged) << seed;
      if (!r.fine.converged) continue;
      ++fits;
      for (size_t j = 0; j < ct.tre_targets.size(); ++j)
        sum_sq[j] += (r.fine.ct_to_camera * ct.tre_targets[j] - truth * ct.tre_targets[j]).squaredNorm();
      const std::vector<double> sigma = point_sigmas(r.noise, m.model.target, r.face_points, r.fine);
      const Matrix6 cov = predicted_pose_covariance(m.model.target, r.face_points, r.fine, sigma,
                                                    kept_points_per_patch(r.evidence, ro.verdict, PatchUse::kPoseSpread),
                                                    point_white_sigmas(r.noise, m.model.target, r.face_points, r.fine));
      out.predicted.push_back(spread_at_mm(cov, r.fine.ct_to_camera, ct.tre_targets));
      out.precision.push_back(out.predicted.back() * r.evidence.misfit_factor);
      out.cell_chi2.push_back(r.evidence.cell_chi2);
      // The verdict's seven probes stand for the targets: the same spread within a few per cent.
      EXPECT_NEAR(r.evidence.predicted_spread_mm / out.predicted.back(), 1.0, 0.08) << seed;
    }
    if (fits) out.rms_worst_mm = std::sqrt(*std::max_element(sum_sq.begin(), sum_sq.end()) / fits);
    return out;
  }();
  return d;
}

// Fused frames (session 9 leftover): the mean of n frames in 1 mm units against the mean of the same
// frames in 0.05 mm units (same seed). The sensor noise dithers each frame's rounding, so the mean
// keeps unit / sqrt(12 n) of it (measured 1.05-1.12 x that at 1x 450 mm .. 2x 650 mm, n = 5, 10),
// still white; noise-free frames all round alike and keep the whole unit / sqrt(12). The verdict
// counts unit / sqrt(12 n) as white (NoiseModel::white_quantisation_mm): never more than measured.
TEST(Precision, FusedQuantisationIsWhiteAndAveraged) {
  const Mesh& skin = test::prepared_ct().skin;
  NoiseModel model;
  model.depth_unit_mm = 0.125;  // fuse_frames' unit for 1 mm frames
  model.frame_depth_unit_mm = 1.0;
  for (const double noise : {1.0, 0.0}) {
    const int n = 5;
    SimulateOptions coarse = test::dressed({0, 0, 0, 450, noise}, 9401), fine = coarse;
    coarse.frames = fine.frames = n;
    fine.depth_scale = 5e-5;
    const Capture qa = fuse_frames(simulate(skin, coarse).frames);
    const Simulation b = simulate(skin, fine);
    const Capture qb = fuse_frames(b.frames);
    const ErrorField f = error_field(qa.depth.width, qa.depth.height, [&](int x, int y) {
      if (b.scene.label(x, y) != static_cast<uint8_t>(SceneLabel::kSkin) || !qa.depth(x, y) || !qb.depth(x, y)) return std::nan("");
      return qa.depth_mm(x, y) - qb.depth_mm(x, y);
    });
    ASSERT_GT(f.count, 10000);
    const double rms = f.rms(), rho = f.rho(1, 0);
    model.frames = n;
    std::printf("%.0fx noise, %d frames fused: quantisation RMS %.3f mm, rho(1,0) %.3f; counted white %.3f mm\n", noise, n, rms, rho,
                model.white_quantisation_mm());
    EXPECT_LT(std::abs(rho), 0.1) << noise;
    EXPECT_LE(model.white_quantisation_mm(), rms) << noise;  // the strict side: never more white than measured
    if (noise > 0) {
      EXPECT_NEAR(rms / (1 / std::sqrt(12.0 * n)), 1.08, 0.08);
    } else {
      EXPECT_NEAR(rms, 1 / std::sqrt(12.0), 0.01);
    }
  }
  model.frames = 1;
  EXPECT_DOUBLE_EQ(model.white_quantisation_mm(), 0.125 / std::sqrt(12.0));  // one frame: its own unit, as before
}

// The predicted spread is a standard error: over repeated noise draws of one capture, fine from the
// truth, the RMS error at the worst of the 200 TRE targets is what it predicts there. Counted with
// the cells' 25 px noise patch (the prediction until session 9) it ran 1.35 x short at this pose
// (24 draws, facereg_calibration_study), and `precision` let 2 mm fits through at its limit; the
// correlation's integral (VerdictThresholds::pose_correlation_px) gives ~1.0 (docs/verdict.md, "What
// `precision` bounds"). Twelve draws measure the RMS to ~10 %: the band catches the old 1.35.
TEST(Precision, PredictedSpreadIsTheRmsErrorOverNoiseDraws) {
  const NoiseDraws& d = noise_draws();
  ASSERT_GE(d.predicted.size(), 10u);
  const double ratio = d.rms_worst_mm / median(d.predicted);
  std::printf("RMS error at the worst target %.3f mm over %zu draws, predicted %.3f mm: ratio %.2f\n", d.rms_worst_mm, d.predicted.size(),
              median(d.predicted), ratio);
  EXPECT_GT(ratio, 0.8);
  EXPECT_LT(ratio, 1.2);
}

// The misfit factor's null (VerdictThresholds::cell_chi2_null, 0.6) against the cell chi2 of noise
// alone. Measured (session 10, docs/verdict.md "The misfit factor's null"): fits from the truth with
// no misfit score a mean 0.75-0.83 (envelope seeds 1-3, the calibration study's poses bare), at this
// pose 0.86 (its 24 draws) and 0.77 (these 12). So on a rigid face the factor is ~1.1-1.2 and
// `precision`'s spread reads the RMS error at ~0.85-0.9 x, not 1 x: a margin kept on purpose,
// because a null at the measured 0.8 accepts heads stretched anterior-posterior at 2.2-4.8 mm that
// 0.6 refuses (the verdict study's --scales: 14 accepted >= 2 mm against 7). This catches either
// drifting: the cells' standard error changed so that noise alone reads a chi2 at or under the null
// (the margin gone), or far above it (every fit inflated much more than the measured ~0.88 x).
TEST(Precision, MisfitFactorNullSitsUnderTheChi2OfNoiseAlone) {
  const NoiseDraws& d = noise_draws();
  ASSERT_GE(d.cell_chi2.size(), 10u);
  double mean_chi2 = 0;
  for (double c : d.cell_chi2) mean_chi2 += c / static_cast<double>(d.cell_chi2.size());
  const double null = VerdictThresholds{}.cell_chi2_null;
  const double ratio = d.rms_worst_mm / median(d.precision);
  std::printf("cell chi2 of noise alone: mean %.2f, median %.2f over %zu draws (null %.2f); RMS error / precision spread %.2f\n", mean_chi2,
              median(d.cell_chi2), d.cell_chi2.size(), null, ratio);
  EXPECT_GT(mean_chi2, 1.1 * null);  // a margin of at least 5 % in the factor
  EXPECT_LT(mean_chi2, 1.1);
  EXPECT_GT(ratio, 0.7);
  EXPECT_LT(ratio, 1.1);
}

}  // namespace
}  // namespace facereg
