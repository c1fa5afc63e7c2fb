// What the operating room shows and the CT does not, in the simulator, on the real sample CT
// (docs/simulator.md, "Hair, cap, ointment, light"): hair and a cap proud of the skin by their
// thickness where they belong, the hair's depth noisier and holed; the lamps' shading and cast
// shadows, a flat light without shading, the skin's albedo, the haze's contrast, the ointment's
// holes and outliers. The truth never moves and the earlier draws do not change.
#include <gtest/gtest.h>

#include <cmath>

#include "facereg/core/select.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

const Mesh& sample_skin() {
  static const Mesh skin = [] { return extract_skin(read_volume(test::sample_nrrd())); }();
  return skin;
}

bool is(const SimulatedScene& s, int x, int y, SceneLabel l) { return s.label(x, y) == static_cast<uint8_t>(l); }

// How far the dressed scene's exact depth lies in front of the bare one on pixels labelled `l`
// where the skin faces the camera (at the outline a layer proud of the skin hides skin far behind).
std::vector<double> proud_of_skin(const SimulatedScene& bare, const SimulatedScene& dressed, SceneLabel l) {
  std::vector<double> out;
  for (int y = 0; y < bare.depth.height; ++y)
    for (int x = 0; x < bare.depth.width; ++x)
      if (is(dressed, x, y, l) && is(bare, x, y, SceneLabel::kSkin) && bare.normal(x, y).z() < -0.8f && dressed.normal(x, y).z() < -0.8f)
        out.push_back(bare.depth(x, y) - dressed.depth(x, y));
  return out;
}

TEST(Appearance, HairAndCapStandProudOfTheSkinWhereTheyBelong) {
  SimulateOptions o;
  o.seed = 4;
  const SimulatedScene bare = render_scene(sample_skin(), o);
  o.eyebrows = o.moustache = o.beard = o.cap = true;
  o.beard_mm = 12;
  const SimulatedScene s = render_scene(sample_skin(), o);
  EXPECT_EQ(s.pose.ct_to_camera.matrix(), bare.pose.ct_to_camera.matrix());
  const HairLayout& h = s.occluders.hair;
  const CapLayout& cap = s.occluders.cap;
  EXPECT_EQ(h.beard_mm, 12);
  EXPECT_GE(h.eyebrow_mm, 1);
  EXPECT_LE(h.eyebrow_mm, 3);
  EXPECT_GE(h.moustache_mm, 3);
  EXPECT_LE(h.moustache_mm, 8);
  EXPECT_GE(cap.thickness_mm, 3);
  EXPECT_LE(cap.thickness_mm, 10);
  // Hair: never more than the thickest patch x its fuzz (1.0) off the skin, a good part of it
  // several mm proud (the beard and moustache, frontal: along the view).
  const std::vector<double> hair = proud_of_skin(bare, s, SceneLabel::kHair);
  ASSERT_GT(hair.size(), 1000u);
  EXPECT_LT(quantile(hair, 0.99), 12 / 0.8 + 0.5);  // along the view, the normal within 37 deg of it
  EXPECT_GT(quantile(hair, 0.75), 2.0);
  EXPECT_GT(quantile(hair, 0.02), -0.01);
  // The cap: above the brows only, about its thickness proud at its middle, 1 mm at its band.
  const std::vector<double> capped = proud_of_skin(bare, s, SceneLabel::kCap);
  ASSERT_GT(capped.size(), 1000u);
  EXPECT_GT(quantile(capped, 0.9), 0.8 * cap.thickness_mm);
  EXPECT_LT(quantile(capped, 0.99), cap.thickness_mm + cap.fold_mm + 2.5);  // along converging normals on the dome
  const Rigid to_ct = s.pose.ct_to_camera.inverse();
  const double edge_z = 0.5 * (s.occluders.anchors.eyes[0].z() + s.occluders.anchors.eyes[1].z()) + cap.edge_mm;
  int below_edge = 0, brows_above_eyes = 0, brows = 0;
  for (int y = 0; y < s.depth.height; ++y)
    for (int x = 0; x < s.depth.width; ++x) {
      const Vec3 p = to_ct * s.camera.unproject(x, y, bare.depth(x, y));  // the skin under it
      if (is(s, x, y, SceneLabel::kCap) && p.z() < edge_z - 2) ++below_edge;
      if (is(s, x, y, SceneLabel::kHair) && p.z() > s.occluders.anchors.nose_tip.z()) {
        ++brows;
        brows_above_eyes += p.z() > s.occluders.anchors.eyes[0].z() + 5;
      }
    }
  EXPECT_EQ(below_edge, 0);
  ASSERT_GT(brows, 150);  // the eyebrows: above the nose tip, every one above the eyes
  EXPECT_EQ(brows_above_eyes, brows);
}

TEST(Appearance, HairDepthIsNoisierAndHoled) {
  SimulateOptions o;
  o.seed = 6;
  o.beard = o.moustache = true;
  const Simulation sim = simulate(sample_skin(), o);
  const SimulatedScene& s = sim.scene;
  const Capture& c = sim.frames[0];
  int hair = 0, hair_lost = 0, skin = 0, skin_lost = 0;
  std::vector<double> hair_err, skin_err;
  for (int y = 0; y < s.depth.height; ++y)
    for (int x = 0; x < s.depth.width; ++x) {
      if (s.invalid(x, y)) continue;
      const bool on_hair = is(s, x, y, SceneLabel::kHair), on_skin = is(s, x, y, SceneLabel::kSkin);
      if (!on_hair && !on_skin) continue;
      const bool lost = c.depth(x, y) == 0;
      (on_hair ? hair : skin) += 1;
      (on_hair ? hair_lost : skin_lost) += lost;
      if (!lost) (on_hair ? hair_err : skin_err).push_back(std::abs(c.depth(x, y) * 1.0 - s.depth(x, y)));
    }
  ASSERT_GT(hair, 1000);
  EXPECT_NEAR(hair_lost / static_cast<double>(hair), s.occluders.hair.dropout, 0.04);
  EXPECT_NEAR(skin_lost / static_cast<double>(skin), o.dropout, 0.005);
  // Twice the noise, over the 1 mm quantisation: the median error well above the skin's.
  EXPECT_GT(median(hair_err), 1.3 * median(skin_err));
}

// Mean and spread of the red channel over the skin pixels of frame 0.
void skin_stats(const Simulation& sim, double& mean, double& sd) {
  double s1 = 0, s2 = 0;
  int n = 0;
  for (int y = 0; y < sim.scene.depth.height; ++y)
    for (int x = 0; x < sim.scene.depth.width; ++x)
      if (is(sim.scene, x, y, SceneLabel::kSkin)) {
        const double v = sim.frames[0].color(x, y).r;
        s1 += v;
        s2 += v * v;
        ++n;
      }
  mean = s1 / n;
  sd = std::sqrt(std::max(0.0, s2 / n - mean * mean));
}

TEST(Appearance, LampsShadeAndShadowAFlatLightDoesNotAndTheSkinHasItsAlbedo) {
  SimulateOptions o;
  o.seed = 2;
  o.yaw_deg = 15;
  double mean = 0, sd_camera = 0, sd_flat = 0, sd_haze = 0;
  const Simulation camera = simulate(sample_skin(), o);
  EXPECT_TRUE(camera.scene.shadow.empty());  // the lens's light: no shadows, as before
  skin_stats(camera, mean, sd_camera);
  o.light = LightKind::kFlat;
  o.skin_colour = Vec3(70, 45, 35);
  const Simulation flat = simulate(sample_skin(), o);
  skin_stats(flat, mean, sd_flat);
  EXPECT_NEAR(mean, 70, 0.5);  // the albedo itself
  EXPECT_LT(sd_flat, 2.5);     // the sensor's 2 DN, no shading
  EXPECT_GT(sd_camera, 10 * sd_flat);
  for (const LightKind k : {LightKind::kOverhead, LightKind::kSide}) {
    o.light = k;
    o.skin_colour = Vec3(224, 172, 140);
    const Simulation lit = simulate(sample_skin(), o);
    int skin = 0, shadowed = 0, dark = 0;
    for (int y = 0; y < lit.scene.depth.height; ++y)
      for (int x = 0; x < lit.scene.depth.width; ++x) {
        if (!is(lit.scene, x, y, SceneLabel::kSkin)) continue;
        ++skin;
        if (!lit.scene.shadow(x, y)) continue;
        ++shadowed;
        dark += lit.frames[0].color(x, y).r < 224 * lighting(o).ambient + 8;  // ambient only
      }
    EXPECT_GT(shadowed, 0.01 * skin) << to_string(k);
    EXPECT_LT(shadowed, 0.5 * skin) << to_string(k);
    EXPECT_EQ(dark, shadowed) << to_string(k);
    EXPECT_EQ(lit.frames[0].depth.data, camera.frames[0].depth.data) << to_string(k);  // the light moves no depth
  }
  o.light = LightKind::kCamera;
  o.haze = 0.4;
  const Simulation hazy = simulate(sample_skin(), o);
  skin_stats(hazy, mean, sd_haze);
  EXPECT_NEAR(sd_haze, 0.6 * sd_camera, 0.05 * sd_camera);
}

TEST(Appearance, OintmentHolesAndDisplacesTheDepthOnTheEyesAndLips) {
  SimulateOptions o;
  o.seed = 8;
  const Simulation plain = simulate(sample_skin(), o);
  o.ointment = true;
  const Simulation shiny = simulate(sample_skin(), o);
  const SimulatedScene& s = shiny.scene;
  int on = 0, lost = 0, behind = 0, changed_off = 0;
  for (int y = 0; y < s.depth.height; ++y)
    for (int x = 0; x < s.depth.width; ++x) {
      const uint16_t d = shiny.frames[0].depth(x, y), d0 = plain.frames[0].depth(x, y);
      if (!s.ointment(x, y)) {
        changed_off += d != d0;
        continue;
      }
      if (s.invalid(x, y) || d0 == 0) continue;
      ++on;
      lost += d == 0;
      behind += d > 0 && d * 1.0 > s.depth(x, y) + 2;
    }
  ASSERT_GT(on, 800);         // both eyes and the lips, frontal at 500 mm
  EXPECT_EQ(changed_off, 0);  // only the shiny skin changes
  EXPECT_GT(lost, 0.2 * on);
  EXPECT_LT(lost, 0.95 * on);
  EXPECT_GT(behind, 0.03 * (on - lost));
}

TEST(Appearance, TheEarlierDrawsDoNotChange) {
  SimulateOptions o;
  o.tube = o.tape = o.eye_pads = true;
  o.drape = DrapeEdge::kChin;
  o.seed = 3;
  const OccluderLayout plain = layout_occluders(sample_skin(), o);
  o.eyebrows = o.beard = o.cap = o.ointment = true;
  const OccluderLayout dressed = layout_occluders(sample_skin(), o);
  EXPECT_EQ(plain.tube.bend_deg, dressed.tube.bend_deg);
  EXPECT_EQ(plain.tape.width_mm, dressed.tape.width_mm);
  EXPECT_EQ(plain.eye_pads.thickness_mm, dressed.eye_pads.thickness_mm);
  EXPECT_EQ(plain.drape.gap_mm, dressed.drape.gap_mm);
  EXPECT_EQ(plain.noise_texture.phase, dressed.noise_texture.phase);
  EXPECT_EQ(plain.hair.beard_mm, dressed.hair.beard_mm);  // drawn whether used or not
}

}  // namespace
}  // namespace facereg
