// A surgical cap over the forehead (docs/simulator.md, "Hair, cap, ointment, light"): the forehead
// the crop learns the skin's colour from is the cap's cloth, so before the fix the skin itself read
// "not skin" and the cap was fitted as the forehead (variation study row 40: 0 of 24 registered,
// every wrong fit refused). Now a forehead outside the skin locus teaches nothing: the face's
// pixels in the locus do, the cap is left out, and capped faces register.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "facereg/evaluate/evaluate.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/pipeline/skin_crop.hpp"
#include "facereg/simulate/simulate.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"

namespace facereg {
namespace {

TEST(RegisterCap, TheCapIsNotTakenForTheSkinsColour) {
  const auto& s = test::sample_model();
  const auto& ct = test::prepared_ct();
  SimulateOptions so = test::dressed(test::Dress{10, 0, 0, 500}, 21);
  so.cap = true;
  so.cap_colour = Vec3(92, 140, 192);
  const Simulation sim = simulate(ct.skin, so);
  const Capture& cap = sim.frames[0];
  const std::vector<Vec3> points = depth_points(cap);
  const SkinColour colour = forehead_skin_colour(s.model, cap, points, sim.scene.pose.ct_to_camera);
  ASSERT_TRUE(colour.valid);
  const double skin_r = 224.0 / (224 + 172 + 140), cap_r = 92.0 / (92 + 140 + 192);
  EXPECT_TRUE(colour.from_face);                // the forehead was not skin-coloured
  EXPECT_NEAR(colour.chroma[0], skin_r, 0.01);  // the skin's chromaticity, not the cap's (0.217)
  EXPECT_GT(std::abs(colour.chroma[0] - cap_r), 0.15);
  // The crop leaves the cap out: its points are not fitted as the forehead.
  const FaceCrop crop = crop_skin_face(s.model, cap, points, sim.scene.pose.ct_to_camera, colour, 1u << 30);
  int cap_kept = 0, skin_kept = 0;
  for (const Vec3& p : crop.points) {
    const Eigen::Vector2d px = cap.camera.project(p);
    const auto l = static_cast<SceneLabel>(sim.scene.label(static_cast<int>(std::lround(px.x())), static_cast<int>(std::lround(px.y()))));
    cap_kept += l == SceneLabel::kCap;
    skin_kept += l == SceneLabel::kSkin;
  }
  EXPECT_GT(skin_kept, 5000);
  EXPECT_LT(cap_kept, 0.05 * skin_kept);  // the cap's rim within the colour mask's growth at most
}

TEST(RegisterCap, CappedFacesRegisterFromTenStillFrames) {
  const auto& s = test::sample_model();
  const auto& ct = test::prepared_ct();
  struct Case {
    test::Dress dress;
    bool tube, tape;
  };
  const Case cases[] = {{{0, 0, 0, 500}, false, false}, {{20, 0, 0, 550}, true, false}, {{-15, -10, 0, 500}, true, true}};
  for (const Case& c : cases) {
    test::Dress d = c.dress;
    d.tube = c.tube;
    d.tape = c.tape;
    SimulateOptions so = test::dressed(d, 33);
    so.cap = true;
    so.frames = 10;  // register's default path: ten still frames fused
    const Simulation sim = simulate(ct.skin, so);
    const Registration r = register_frames(s.model, sim.frames, s.detector);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("cap, %s: %s, path %s, precision %.2f mm, max TRE %.2f mm\n", test::describe(d).c_str(), r.ok ? "ok" : r.reason.c_str(),
                r.camera_landmarks.path.c_str(), r.evidence.precision_spread_mm, tre.max_mm);
    EXPECT_TRUE(r.ok) << test::describe(d) << ": " << r.reason;
    EXPECT_LT(tre.max_mm, 0.6) << test::describe(d);
  }
}

// A capped face far and noisy is refused by `precision` with advice: the advice says the forehead
// is covered (what the envelope's capped faces lose most: docs/benchmarks.md, "The envelope on faces
// the CT does not show"), and registration.json's advice says forehead_covered; the same capture
// bare does not say it.
TEST(RegisterCap, TheAdviceSaysTheForeheadIsCovered) {
  const auto& s = test::sample_model();
  const auto& ct = test::prepared_ct();
  double precision_mm[2] = {0, 0};  // capped, bare
  for (const bool capped : {true, false}) {
    SimulateOptions so = test::dressed(test::Dress{30, 10, 0, 680}, 41);
    so.noise = 2.0;
    so.frames = 10;
    so.cap = capped;
    so.cap_colour = Vec3(96, 152, 124);
    const Simulation sim = simulate(ct.skin, so);
    const Registration r = register_frames(s.model, sim.frames, s.detector);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("%s at 680 mm, 2x: %s, rule %s, precision %.2f mm, max TRE %.2f mm\n", capped ? "capped" : "bare", r.ok ? "ok" : "refused",
                r.rule.c_str(), r.evidence.precision_spread_mm, tre.max_mm);
    precision_mm[capped ? 0 : 1] = r.evidence.precision_spread_mm;
    EXPECT_EQ(r.skin_colour.from_face, capped);
    const bool says = r.reason.find("the forehead is covered") != std::string::npos;
    if (capped) {
      ASSERT_FALSE(r.ok);
      EXPECT_EQ(r.rule, "precision");
      EXPECT_TRUE(r.advice.given);
      EXPECT_TRUE(r.advice.forehead_covered);
      EXPECT_TRUE(says) << r.reason;
    } else {
      EXPECT_FALSE(r.advice.forehead_covered);
      EXPECT_FALSE(says) << r.reason;
    }
  }
  // What the cap costs at this pose: 1.12 mm against 0.77 mm bare (the noise and pose the same).
  EXPECT_GT(precision_mm[0], 1.3 * precision_mm[1]);
}

}  // namespace
}  // namespace facereg
