// Depth edges (docs/simulator.md, "Depth edges"): the real D435 recording's transitional bands as
// measure_depth_edges finds them, the simulator drawing the same kind of band, and a capture with
// mixed pixels at the face's outline and around a tube registering without free-space violations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "facereg/capture/bag.hpp"
#include "facereg/capture/depth_edges.hpp"
#include "facereg/evaluate/evaluate.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/bag_sim.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

std::string real_bag() { return test::source_dir() + "/../shared/data/realsense/single_depth_color_640x480.bag"; }

// The edges the stereo shadow does not reach: the near object's right edge along x, both along y.
struct Pooled {
  int edges = 0, band = 0, holes = 0, between = 0;
  double holes_share() const { return static_cast<double>(holes) / std::max(1, band); }
  double between_share() const { return static_cast<double>(between) / std::max(1, band); }
  double mixed_per_edge() const { return static_cast<double>(between) / std::max(1, edges); }
};
Pooled pooled(const DepthEdgeStats& s) {
  Pooled p;
  for (const EdgeBandStats* b : {&s.x_near_first, &s.y_near_first, &s.y_far_first}) {
    p.edges += b->edges;
    p.band += b->holes + b->valid;
    p.holes += b->holes;
    p.between += b->between();
  }
  return p;
}

TEST(DepthEdges, TheRealD435RecordingHasMixedPixelsAtItsEdges) {
  const BagReader bag(real_bag());
  for (int f = 0; f < bag.frames(); ++f) {
    const DepthEdgeStats s = measure_depth_edges(bag.raw_depth(f), bag.info().depth_units * 1000.0);
    const Pooled p = pooled(s);
    const EdgeBandStats& shadow = s.x_far_first;
    std::printf("frame %d: %d edges, %.1f %% holes, %.1f %% between, %.2f mixed px per edge; shadow side %d edges %.1f %% holes\n", f,
                p.edges, 100 * p.holes_share(), 100 * p.between_share(), p.mixed_per_edge(), shadow.edges,
                100.0 * shadow.holes / (shadow.holes + shadow.valid));
    // Measured: frames 0 / 1: 448 / 498 edges, 59.0 / 65.8 % holes, 35.0 / 28.6 % between, 1.81 / 1.69 px.
    EXPECT_GT(p.edges, 400);
    EXPECT_NEAR(p.holes_share(), 0.63, 0.05);
    EXPECT_NEAR(p.between_share(), 0.30, 0.05);
    EXPECT_NEAR(p.mixed_per_edge(), 1.7, 0.3);
    // The left imager's shadow: far surface left of the near one, 1047-1089 edges, 78-80 % holes.
    EXPECT_GT(shadow.edges, 900);
    EXPECT_NEAR(static_cast<double>(shadow.holes) / (shadow.holes + shadow.valid), 0.79, 0.04);
    // The mixed depths spread evenly from the near surface to the far one: every tenth of 0.1-0.9
    // holds between half and twice its share.
    for (const EdgeBandStats* b : {&s.x_near_first, &s.x_far_first}) {
      const int between = b->between();
      for (int k = 3; k < 11; ++k) {
        EXPECT_GT(b->t[k], between / 8 / 2) << k;
        EXPECT_LT(b->t[k], between / 8 * 2) << k;
      }
    }
  }
}

// The depth imager's own view (simulate --bag's, 1280x720) of a face with a tube: the band is as
// the real one, holes and mixed depths in the real shares; without mixing it is all holes.
TEST(DepthEdges, TheSimulatorDrawsTheRealBand) {
  const auto& ct = test::prepared_ct();
  test::Dress d{20, -10, 0, 520};
  d.tube = true;
  SimulateOptions so = test::dressed(d, 7);
  const Pooled mixed = pooled(measure_depth_edges(simulate_bag(ct.skin, so).recording.depth[0], 1.0));
  so.edge_mixing = 0;
  const Pooled holes = pooled(measure_depth_edges(simulate_bag(ct.skin, so).recording.depth[0], 1.0));
  std::printf("simulated: %d edges, %.1f %% holes, %.1f %% between, %.2f mixed px per edge; without mixing %.1f %% / %.1f %%\n",
              mixed.edges, 100 * mixed.holes_share(), 100 * mixed.between_share(), mixed.mixed_per_edge(), 100 * holes.holes_share(),
              100 * holes.between_share());
  EXPECT_GT(mixed.edges, 500);
  // 1069 edges, 70.4 % holes, 22.0 % between, 1.58 px per edge when written; the real 59-66 %, 29-35 %, 1.7-1.8.
  EXPECT_NEAR(mixed.holes_share(), 0.68, 0.08);
  EXPECT_NEAR(mixed.between_share(), 0.24, 0.08);
  EXPECT_GT(mixed.mixed_per_edge(), 1.2);
  EXPECT_GT(holes.holes_share(), 0.95);  // 0.978 / 0.006
  EXPECT_LT(holes.between_share(), 0.02);
}

// Ten still frames of a turned face with a tube at 500 mm: mixed depths at the outline (face against
// the drape) and around the tube (tube against the skin) in every frame; the fit stays good and the
// camera sees past the fitted skin at few of the face points it tests.
TEST(DepthEdges, MixedPixelsAtTheOutlineAndTubeRegister) {
  const auto& s = test::sample_model();
  const auto& ct = test::prepared_ct();
  test::Dress d{25, 5, 0, 500};
  d.tube = true;
  SimulateOptions so = test::dressed(d, 11);
  so.frames = 10;
  const Simulation sim = simulate(ct.skin, so);
  size_t on_tube = 0, on_skin = 0;
  for (const MixedPixel& m : sim.scene.mixed) {
    const auto label = static_cast<SceneLabel>(sim.scene.label.data[m.index]);
    on_tube += label == SceneLabel::kTube || label == SceneLabel::kHose;
    on_skin += label == SceneLabel::kSkin;
  }
  const Registration r = register_frames(s.model, sim.frames, s.detector);
  const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
  std::printf("mixed pixels %zu (tube %zu, skin %zu): %s, max TRE %.2f mm, free space %.4f (%zu of %zu)\n", sim.scene.mixed.size(), on_tube,
              on_skin, r.ok ? "ok" : r.reason.c_str(), tre.max_mm, r.evidence.free_space_fraction, r.evidence.free_space_violations,
              r.evidence.overlap_points);
  EXPECT_GT(on_tube, 50u);  // 102 and 288 when written (1280x720: the band is the jump's own pixels in 640x480 colour)
  EXPECT_GT(on_skin, 150u);
  EXPECT_TRUE(r.ok) << r.reason;
  EXPECT_LT(tre.max_mm, 1.0);
  EXPECT_LT(r.evidence.free_space_fraction, VerdictThresholds{}.max_free_space_fraction);  // 0.0011 (22 of 19808)
}

}  // namespace
}  // namespace facereg
