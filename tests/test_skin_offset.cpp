// A CT skin uniformly off the patient's (issue 8, docs/verdict.md "A uniform skin offset in
// `precision`"): the fit cannot see it in its residual, so `precision` counts it as an unknown of
// VerdictThresholds::skin_offset_sd_mm, through the pose's own response to an offset. Checked on
// the sample CT against the simulator's skin offset, on the same noise with and without it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "facereg/evaluate/evaluate.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"

namespace facereg {
namespace {

// Frontal at 450 mm, 1x: the pose the noise pins down best, where an offset's shift stands out
// most against the noise's spread. Registered from the true pose (the offset's effect on fine, not
// the coarse stage's).
TEST(SkinOffset, PrecisionCountsTheShiftAnOffsetCauses) {
  const auto& s = test::sample_model();
  const auto& ct = test::prepared_ct();
  SimulateOptions so = test::dressed({0, 0, 0, 450, 1.0}, 31);
  const Simulation clean = simulate(ct.skin, so);
  so.skin_offset_mm = 0.4;
  const Simulation offset = simulate(ct.skin, so);  // the same noise: only the skin moved
  RegisterOptions ro;
  ro.given_pose = clean.scene.pose.ct_to_camera;
  const Registration r0 = register_capture(s.model, clean.frames[0], s.detector, ro);
  const Registration r1 = register_capture(s.model, offset.frames[0], s.detector, ro);
  ASSERT_TRUE(r0.fine.converged && r1.fine.converged);
  const Rigid& truth = clean.scene.pose.ct_to_camera;
  const TreStats t0 = compute_tre(ct.tre_targets, r0.fine.ct_to_camera, truth),
                 t1 = compute_tre(ct.tre_targets, r1.fine.ct_to_camera, truth);
  double moved = 0;  // how far the offset moved the worst target
  for (const Vec3& t : ct.tre_targets) moved = std::max(moved, (r1.fine.ct_to_camera * t - r0.fine.ct_to_camera * t).norm());
  const Evidence& e = r1.evidence;
  std::printf(
      "max TRE clean %.3f, offset %.3f mm; worst target moved %.3f mm (linear at the probes %.3f); predicted %.3f, misfit %.2f, "
      "offset spread %.3f, precision %.3f mm; %s\n",
      t0.max_mm, t1.max_mm, moved, 0.4 * e.offset_shift_per_mm, e.predicted_spread_mm, e.misfit_factor, e.offset_spread_mm,
      e.precision_spread_mm, r1.ok ? "accepted" : r1.rule.c_str());
  // ~1.3 mm of target shift per mm of offset (docs/benchmarks.md, "A skin offset fitted beside the pose?").
  EXPECT_GT(e.offset_shift_per_mm, 1.0);
  EXPECT_LT(e.offset_shift_per_mm, 1.7);
  EXPECT_NEAR(r0.evidence.offset_shift_per_mm / e.offset_shift_per_mm, 1.0, 0.05);  // the fit's geometry, not the offset's
  // The linear response is the one the offset causes (the probes bound the targets: the box corners).
  EXPECT_GT(moved, 0.7 * 0.4 * e.offset_shift_per_mm);
  EXPECT_LT(moved, 1.15 * 0.4 * e.offset_shift_per_mm);
  // precision: the noise's spread (x the misfit) and the offset's, in quadrature.
  const VerdictThresholds t;
  EXPECT_NEAR(e.offset_spread_mm, t.skin_offset_sd_mm * e.offset_shift_per_mm, 1e-9);
  EXPECT_NEAR(e.precision_spread_mm, std::hypot(e.predicted_spread_mm * e.misfit_factor, e.offset_spread_mm), 1e-9);
  // Honest: the noise's spread alone puts this fit's error beyond three standard errors (0.53 mm
  // against 3 x 0.15; 2.8 x the misfit-scaled spread main's precision tested); with the offset
  // counted it lies within 1.5 of them. The transform is fine's either way.
  EXPECT_GT(t1.max_mm, 3.0 * e.predicted_spread_mm);
  EXPECT_LT(t1.max_mm, 2.0 * e.precision_spread_mm);
  EXPECT_TRUE(r1.ok) << r1.reason;
}

}  // namespace
}  // namespace facereg
