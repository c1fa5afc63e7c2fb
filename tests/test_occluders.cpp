// The operating room's occluders in the simulator, on the real sample CT: the tube's size, origin
// and bend measured in the depth, tape and pads proud of the skin by their thickness, the drape
// covering below its line, labels, colours, the noise texture, determinism and the recorded
// parameters. The truth ct_to_camera never moves.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "facereg/core/select.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"
#include "test_support.hpp"
#include "tube_geometry.hpp"

namespace facereg {
namespace {

const Mesh& sample_skin() {
  static const Mesh skin = [] { return extract_skin(read_volume(test::sample_nrrd())); }();
  return skin;
}

bool has(const SimulatedScene& s, int x, int y, SceneLabel l) { return s.label(x, y) == static_cast<uint8_t>(l); }

// Distances from the endotracheal tube's axis of the depth pixels labelled tube (not the
// connector), away from the part's ends. `measured` = the capture's depth, else the exact render.
std::vector<double> tube_axis_distances(const Simulation& sim, bool measured) {
  return test::axis_distances(sim, measured, SceneLabel::kTube, test::ett_samples(sim.scene.occluders.tube));
}

TEST(Occluders, TubeHasItsDiameterInTheDepthStartsAtTheMouthAndBendsAsAsked) {
  SimulateOptions o;
  o.tube = true;
  o.tube_bend_deg = 50;
  o.seed = 5;
  for (const double diameter : {9.0, 12.0}) {
    o.tube_diameter_mm = diameter;
    const Simulation sim = simulate(sample_skin(), o);
    const std::vector<double> exact = tube_axis_distances(sim, false), noisy = tube_axis_distances(sim, true);
    ASSERT_GT(exact.size(), 300u) << diameter;
    ASSERT_GT(noisy.size(), 200u) << diameter;
    // Facets (48 per ring) sit at most 0.01 mm inside the circle; the D415 noise is symmetric.
    EXPECT_NEAR(median(exact), 0.5 * diameter, 0.03) << diameter;
    EXPECT_NEAR(median(noisy), 0.5 * diameter, 0.25) << diameter;
  }
  // Starts inside the mouth, below the nose tip on the midline, and leaves the lips anteriorly.
  const OccluderLayout L = layout_occluders(sample_skin(), o);
  const FaceAnchors& f = L.anchors;
  EXPECT_NEAR(f.mouth.x(), f.nose_tip.x(), 1e-9);
  EXPECT_NEAR(f.mouth.z(), f.nose_tip.z() - 33, 1e-9);
  EXPECT_GT(f.mouth.y(), f.nose_tip.y() + 5);
  const TubeLayout& t = L.tube;
  EXPECT_NEAR((t.path.front().centre - (f.mouth + Vec3(0, t.inside_mm, 0))).norm(), 0, 1e-9);
  // Beyond the bend: 50 deg off the anterior axis, toward the chest (inferior), in the midline plane.
  const Vec3 out = t.path.back().tangent;
  EXPECT_NEAR(std::acos(out.dot(Vec3(0, -1, 0))) * 180 / M_PI, 50, 0.01);
  EXPECT_LT(out.z(), -0.7);
  EXPECT_NEAR(out.x(), 0, 1e-9);
  for (const TubeSample& s : t.path) EXPECT_NEAR(s.centre.x(), f.mouth.x(), 1e-9);
}

TEST(Occluders, TubeBendsTowardTheChestOrEitherSideInTheImage) {
  // Frontal: the patient's left is the image right, inferior is image down.
  std::map<TubeSide, Eigen::Vector2d> end_px;
  Eigen::Vector2d mouth_px;
  for (const TubeSide side : {TubeSide::kChest, TubeSide::kLeft, TubeSide::kRight}) {
    SimulateOptions o;
    o.tube = true;
    o.tube_side = side;
    o.noise = 0;
    const SimulatedScene s = render_scene(sample_skin(), o);
    const TubeLayout& t = s.occluders.tube;
    EXPECT_GE(t.bend_deg, 30);
    EXPECT_LE(t.bend_deg, 70);
    EXPECT_GE(t.diameter_mm, 9);
    EXPECT_LE(t.diameter_mm, 12);
    mouth_px = s.camera.project(s.pose.ct_to_camera * t.mouth);
    // The far end of the ETT (just before the connector), seen as tube.
    const TubeSample* last = nullptr;
    for (const TubeSample& p : t.path)
      if (p.radius_mm == 0.5 * t.diameter_mm) last = &p;
    end_px[side] = s.camera.project(s.pose.ct_to_camera * last->centre);
    EXPECT_TRUE(has(s, std::lround(end_px[side].x()), std::lround(end_px[side].y()), SceneLabel::kTube)) << to_string(side);
  }
  EXPECT_GT(end_px[TubeSide::kChest].y(), mouth_px.y() + 40);
  EXPECT_NEAR(end_px[TubeSide::kChest].x(), mouth_px.x(), 2);
  EXPECT_GT(end_px[TubeSide::kLeft].x(), mouth_px.x() + 40);
  EXPECT_LT(end_px[TubeSide::kRight].x(), mouth_px.x() - 40);
}

TEST(Occluders, TapeAndPadsLieTheirThicknessProudOfTheSkin) {
  SimulateOptions o;
  o.noise = 0;
  o.seed = 17;
  const SimulatedScene bare = render_scene(sample_skin(), o);
  o.tape = true;
  o.eye_pads = true;
  const SimulatedScene s = render_scene(sample_skin(), o);
  const double tape = s.occluders.tape.thickness_mm;
  EXPECT_GE(tape, 0.5);
  EXPECT_LE(tape, 1.0);
  EXPECT_GE(s.occluders.tape.width_mm, 15);
  EXPECT_LE(s.occluders.tape.width_mm, 25);
  // Along the skin normal: the ray gap times the cosine of incidence.
  std::map<SceneLabel, std::vector<double>> proud;
  for (int y = 0; y < s.camera.height; ++y)
    for (int x = 0; x < s.camera.width; ++x) {
      const auto l = static_cast<SceneLabel>(s.label(x, y));
      if ((l != SceneLabel::kTape && l != SceneLabel::kEyePad) || !has(bare, x, y, SceneLabel::kSkin)) continue;
      const Vec3 ray = s.camera.unproject(x, y, 1.0).normalized();
      const double cos_inc = -bare.normal(x, y).cast<double>().dot(ray);
      if (cos_inc < 0.5) continue;
      proud[l].push_back((bare.depth(x, y) - s.depth(x, y)) / ray.z() * cos_inc);
    }
  ASSERT_GT(proud[SceneLabel::kTape].size(), 2000u);
  EXPECT_NEAR(median(proud[SceneLabel::kTape]), tape, 0.05);
  EXPECT_GT(quantile(proud[SceneLabel::kTape], 0.05), 0.8 * tape);
  EXPECT_LT(quantile(proud[SceneLabel::kTape], 0.95), 1.2 * tape);
  // Pads: domed, thickness at the rim 40 % of the centre's (2..4 mm).
  const double pad = s.occluders.eye_pads.thickness_mm;
  ASSERT_GT(proud[SceneLabel::kEyePad].size(), 2000u);
  EXPECT_GT(quantile(proud[SceneLabel::kEyePad], 0.02), 0.35 * pad);
  EXPECT_LT(quantile(proud[SceneLabel::kEyePad], 0.98), 1.25 * pad);  // offsets along converging normals in the socket
  // Each eye's centre is under its pad.
  for (const Vec3& eye : s.occluders.eye_pads.centres) {
    const Eigen::Vector2d px = s.camera.project(s.pose.ct_to_camera * eye);
    EXPECT_TRUE(has(s, std::lround(px.x()), std::lround(px.y()), SceneLabel::kEyePad));
  }
}

TEST(Occluders, DrapeCoversTheSkinBelowItsLine) {
  SimulateOptions o;
  o.noise = 0;
  o.seed = 23;
  const SimulatedScene bare = render_scene(sample_skin(), o);
  for (const DrapeEdge edge : {DrapeEdge::kNose, DrapeEdge::kChin}) {
    o.drape = edge;
    const SimulatedScene s = render_scene(sample_skin(), o);
    const DrapeLayout& d = s.occluders.drape;
    EXPECT_GE(d.gap_mm, 5);
    EXPECT_LE(d.gap_mm, 20);
    int below = 0, below_covered = 0, above = 0, above_skin = 0;
    for (const Vec3f& v : sample_skin().vertices) {
      const Vec3 c = s.pose.ct_to_camera * v.cast<double>();
      const Eigen::Vector2d px = s.camera.project(c);
      const int x = std::lround(px.x()), y = std::lround(px.y());
      if (!bare.depth.contains(x, y) || !has(bare, x, y, SceneLabel::kSkin) || std::abs(bare.depth(x, y) - c.z()) > 1) continue;
      // Near the line the ray to a skin point passes the cloth's edge (it runs 5-30 mm in front).
      if (v.z() < d.edge_z - 8) {
        ++below;
        below_covered += has(s, x, y, SceneLabel::kDrape) && s.depth(x, y) < c.z() - d.gap_mm + 0.5;
      } else if (v.z() > d.edge_z + 10) {
        ++above;
        above_skin += has(s, x, y, SceneLabel::kSkin);
      }
    }
    if (edge == DrapeEdge::kNose) {
      ASSERT_GT(below, 5000) << "the sample's skin below the nose tip";
    }
    EXPECT_GE(below_covered, 0.99 * below) << to_string(edge);
    EXPECT_GE(above_skin, 0.98 * above) << to_string(edge);
    int drape = 0;
    for (uint8_t l : s.label.data) drape += l == static_cast<uint8_t>(SceneLabel::kDrape);
    EXPECT_GT(drape, 10000) << to_string(edge);
  }
}

TEST(Occluders, EveryOccluderShowsInDepthAndColourWithItsLabel) {
  SimulateOptions o;
  o.seed = 31;
  o.yaw_deg = 10;
  o.depth_mode = {848, 480};  // the tube's connector stands nearer than 1280x720's Min-Z (439 mm): holes there
  const Simulation bare = simulate(sample_skin(), o);
  o.tube = o.tape = o.eye_pads = o.headrest = true;
  o.drape = DrapeEdge::kChin;
  const Simulation sim = simulate(sample_skin(), o);
  EXPECT_TRUE(sim.scene.pose.ct_to_camera.isApprox(bare.scene.pose.ct_to_camera, 0)) << "the truth does not move";
  struct Seen {
    int pixels = 0, measured = 0, nearer = 0;
    Vec3 colour = Vec3::Zero();
  };
  std::map<SceneLabel, Seen> seen;
  const SimulatedScene& s = sim.scene;
  for (int y = 0; y < s.camera.height; ++y)
    for (int x = 0; x < s.camera.width; ++x) {
      const auto l = static_cast<SceneLabel>(s.label(x, y));
      Seen& e = seen[l];
      ++e.pixels;
      e.measured += sim.frames[0].depth(x, y) != 0;
      e.nearer += s.depth(x, y) < bare.scene.depth(x, y) - 0.3;
      const Rgb c = sim.frames[0].color(x, y);
      e.colour += Vec3(c.r, c.g, c.b);
    }
  const Vec3 skin = seen[SceneLabel::kSkin].colour / seen[SceneLabel::kSkin].pixels;
  for (const SceneLabel l :
       {SceneLabel::kTube, SceneLabel::kHose, SceneLabel::kTape, SceneLabel::kEyePad, SceneLabel::kDrape, SceneLabel::kHeadrest}) {
    const Seen& e = seen[l];
    ASSERT_GT(e.pixels, 300) << static_cast<int>(l);
    EXPECT_TRUE(is_occluder(l));
    EXPECT_GT(e.measured, 0.5 * e.pixels) << static_cast<int>(l) << ": in the depth";
    EXPECT_GT(e.nearer, 0.9 * e.pixels) << static_cast<int>(l) << ": in front of what it hides";
    // Its own colour: the blue channel against the red differs from skin's (skin b/r 0.63).
    const Vec3 c = e.colour / e.pixels;
    EXPECT_GT(std::abs(c.z() / c.x() - skin.z() / skin.x()), 0.2) << static_cast<int>(l) << ": colour " << c.transpose();
  }
  EXPECT_FALSE(is_occluder(SceneLabel::kSkin));
  EXPECT_FALSE(is_occluder(SceneLabel::kBackground));
}

TEST(Occluders, DrawnFromTheSeedWithinRangesDeterministicAndGivenValuesKept) {
  SimulateOptions o;
  o.tube = o.tape = o.eye_pads = o.headrest = true;
  o.drape = DrapeEdge::kNose;
  std::vector<double> bends;
  for (uint64_t seed : {101u, 102u, 103u, 104u}) {
    o.seed = seed;
    const OccluderLayout a = layout_occluders(sample_skin(), o), b = layout_occluders(sample_skin(), o);
    EXPECT_EQ(a.tube.bend_deg, b.tube.bend_deg);
    EXPECT_EQ(a.drape.fold_phases, b.drape.fold_phases);
    EXPECT_GE(a.headrest.gap_mm, 10);
    EXPECT_LE(a.headrest.gap_mm, 25);
    bends.push_back(a.tube.bend_deg);
  }
  std::sort(bends.begin(), bends.end());
  EXPECT_GT(bends.back() - bends.front(), 3) << "seeds must vary the tube";
  o.tube_bend_deg = 42;
  o.tube_diameter_mm = 10.5;
  const OccluderLayout given = layout_occluders(sample_skin(), o);
  EXPECT_EQ(given.tube.bend_deg, 42);
  EXPECT_EQ(given.tube.diameter_mm, 10.5);
  // A given value does not shift the other draws.
  o.tube_bend_deg = 0;
  EXPECT_EQ(layout_occluders(sample_skin(), o).drape.gap_mm, given.drape.gap_mm);
  // Same seed, same capture.
  o.noise_texture = 0.3;
  EXPECT_EQ(simulate(sample_skin(), o).frames[0].depth.data, simulate(sample_skin(), o).frames[0].depth.data);
}

TEST(Occluders, NoiseTextureScalesTheNoiseSmoothlyAcrossTheImage) {
  SimulateOptions o;
  o.distance_mm = 500;
  o.depth_scale = 0.0001;  // 0.1 mm units: each residual within 0.05 mm of the exact noise
  o.noise = 3;
  o.dropout = 0;
  o.seed = 77;
  const Simulation plain = simulate(flat_target_mesh(), o);
  o.noise_texture = 0.3;
  const Simulation textured = simulate(flat_target_mesh(), o);
  const Image<float>& gain = textured.scene.noise_gain;
  const auto [lo, hi] = std::minmax_element(gain.data.begin(), gain.data.end());
  EXPECT_GE(*lo, 0.7f - 1e-6f);
  EXPECT_LE(*hi, 1.3f + 1e-6f);
  EXPECT_GT(*hi - *lo, 0.15f) << "a visible texture across the image";
  // Smooth: neighbouring gains differ by far less than the amplitude.
  EXPECT_LT(std::abs(gain(320, 240) - gain(321, 240)), 0.005f);
  // The same noise field, multiplied by the gain at each pixel.
  int n = 0, off = 0;
  for (int y = 100; y < 380; y += 3)
    for (int x = 100; x < 540; x += 3) {
      const double r0 = plain.frames[0].depth_mm(x, y) - plain.scene.depth(x, y);
      const double r1 = textured.frames[0].depth_mm(x, y) - textured.scene.depth(x, y);
      if (plain.frames[0].depth(x, y) == 0 || std::abs(r0) < 0.5) continue;
      ++n;
      off += std::abs(r1 - gain(x, y) * r0) > 0.05 + 0.05 * 1.3;  // both quantised
    }
  EXPECT_GT(n, 1000);
  EXPECT_LT(off, 0.01 * n);
  // Default 0: captures made before the texture existed are unchanged.
  EXPECT_TRUE(plain.scene.noise_gain.data == Image<float>(640, 480, 1.f).data);
}

}  // namespace
}  // namespace facereg
