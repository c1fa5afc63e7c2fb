// The verdict's cell statistics count the face pixels a kept point stands for, not the kept points
// (issue 8): the same capture cropped to max_face_points 8000 and 16000 -- a close frontal face,
// where 8000 keeps under half its pixels -- gives the same cells, cell chi2 and largest cell z
// within their scatter (0.72 / 0.69 measured). Counted by the kept points (the rule before),
// 16000 points read ~2 x the chi2 of 8000 (0.28 / 0.52): the verdict hung on a speed option.
#include <gtest/gtest.h>

#include <cstdio>

#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"

namespace facereg {
namespace {

struct Cells {
  Evidence evidence;     // as decide() left it
  double kept_chi2 = 0;  // the same evidence counted by its kept points (pixels_per_point 1)
};

Cells at_points(const Capture& cap, const Rigid& truth, size_t max_points) {
  const auto& s = test::sample_model();
  RegisterOptions o;
  o.max_face_points = max_points;
  o.given_pose = truth;  // the crop and fine from the truth: what is compared is the verdict's counting
  const Registration r = register_capture(s.model, cap, s.detector, o);
  Cells c;
  c.evidence = r.evidence;
  Evidence kept = r.evidence;
  kept.pixels_per_point = 1;
  decide(kept, o.verdict);
  c.kept_chi2 = kept.cell_chi2;
  const Evidence& e = c.evidence;
  std::printf("max_face_points %zu: %s, %zu points x %.2f px, cells %d, chi2 %.3f (kept points: %.3f), max cell z %.2f\n", max_points,
              r.ok ? "ok" : r.rule.c_str(), e.face_points, e.pixels_per_point, e.cells, e.cell_chi2, c.kept_chi2, e.max_cell_bias_z);
  return c;
}

TEST(VerdictCells, DoNotDependOnTheSubsampling) {
  const auto& ct = test::prepared_ct();
  for (uint64_t seed : {3u, 4u}) {
    test::Dress d{0, -10, 0, 430};
    const Simulation sim = simulate(ct.skin, test::dressed(d, seed));
    const Rigid truth = sim.scene.pose.ct_to_camera;
    const Cells a = at_points(sim.frames[0], truth, 8000);
    const Cells b = at_points(sim.frames[0], truth, 16000);
    // The test has teeth: 8000 keeps under half of the ~22000 pixels, 16000 twice as many, and
    // the kept-point count's chi2 nearly doubles with them (0.28 -> 0.52 measured).
    ASSERT_GT(a.evidence.pixels_per_point, 2.0);
    ASSERT_GT(a.evidence.pixels_per_point / b.evidence.pixels_per_point, 1.8);
    EXPECT_GT(b.kept_chi2, 1.6 * a.kept_chi2);
    // The pixel count's: the same cells (a cell at the region's edge may cross the 40 px line),
    // chi2 and max z within the scatter of a mean over ~40 cells of independent noise samples
    // (relative SE of a chi2 mean ~ sqrt(2 / 40) = 0.22; the two crops share most of their noise).
    EXPECT_NEAR(a.evidence.cells, b.evidence.cells, 2);
    EXPECT_NEAR(b.evidence.cell_chi2 / a.evidence.cell_chi2, 1.0, 0.25);
    EXPECT_NEAR(b.evidence.max_cell_bias_z / a.evidence.max_cell_bias_z, 1.0, 0.3);
  }
}

}  // namespace
}  // namespace facereg
