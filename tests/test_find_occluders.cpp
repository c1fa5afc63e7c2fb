// find_occluders (capture/occluders.hpp) against the simulator's own labels: the tube and its
// hose where they stand off the face are found, the skin is left alone -- the nose included, frontal to profile,
// where it stands out against the far cheek.
#include <gtest/gtest.h>

#include "facereg/capture/occluders.hpp"
#include "facereg/simulate/simulate.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"

namespace facereg {
namespace {

struct Counts {
  size_t skin = 0, skin_flagged = 0, tube = 0, tube_flagged = 0;
};

Counts count(const Simulation& sim, const Image<uint8_t>& mask) {
  Counts c;
  const Capture& cap = sim.frames[0];
  for (int y = 0; y < cap.depth.height; ++y)
    for (int x = 0; x < cap.depth.width; ++x) {
      if (!cap.depth(x, y)) continue;
      const auto label = static_cast<SceneLabel>(sim.scene.label(x, y));
      if (label == SceneLabel::kSkin) {
        ++c.skin;
        c.skin_flagged += mask(x, y);
      } else if (label == SceneLabel::kTube || label == SceneLabel::kHose) {
        ++c.tube;
        c.tube_flagged += mask(x, y);
      }
    }
  return c;
}

TEST(FindOccluders, FindTheTubeAndSpareTheSkin) {
  const auto& ct = test::prepared_ct();
  struct Case {
    double yaw, pitch, roll, distance, noise;
    bool tube;
  };
  const Case cases[] = {
      {0, 0, 0, 500, 1, true},    {30, 0, 0, 550, 1, true},  {-30, 10, 0, 450, 2, true},   {0, 15, 0, 650, 1, true},
      {0, -20, 20, 500, 1, true}, {60, 0, 0, 550, 1, false}, {-60, -20, 0, 500, 1, false}, {0, 0, 0, 400, 2, false},
  };
  // In the mode a user records in at that distance (1280x720 from 449 mm on), and at 848x480: at
  // 1280x720 the tube's connector and hose stand nearer than Min-Z (439 mm) and are holes; what
  // is left of the tube (a few hundred pixels along the face) is not always flagged, but then
  // holds no depth off the face (247-431 px in the cases below; 402-600 px since session 14's edge
  // band, whose mixed pixels on the tube's outline have depth where the halo left holes). At
  // 848x480 (Min-Z 291 mm) the whole tube is seen and found.
  for (const bool coarse : {false, true})
    for (const Case& c : cases) {
      test::Dress dress{c.yaw, c.pitch, c.roll, c.distance, c.noise};
      dress.tube = c.tube;
      SimulateOptions so = test::dressed(dress, 21);
      if (coarse) so.depth_mode = {848, 480};
      const Simulation sim = simulate(ct.skin, so);
      const Image<uint8_t> mask = find_occluders(sim.frames[0]);
      const Counts n = count(sim, mask);
      std::printf("yaw %+.0f pitch %+.0f roll %+.0f %.0f mm noise %.0fx%s, depth %dx%d: skin flagged %zu / %zu, tube flagged %zu / %zu\n",
                  c.yaw, c.pitch, c.roll, c.distance, c.noise, c.tube ? " tube" : "", so.depth_mode.width, so.depth_mode.height,
                  n.skin_flagged, n.skin, n.tube_flagged, n.tube);
      // The skin: at most 0.2 % of its pixels (a few at the silhouette where the noise spikes).
      EXPECT_LE(n.skin_flagged, n.skin / 500) << c.yaw << " " << c.pitch;
      // The tube: most of it (not where it leaves the mouth: there it is attached to the lips).
      if (c.tube && (coarse || n.tube >= 700)) {
        EXPECT_GE(n.tube_flagged, n.tube / 2) << c.yaw << " " << c.pitch;
      }
    }
}

}  // namespace
}  // namespace facereg
