// Intubations the lips' tube never drew (docs/simulator.md, "Other intubations"), on the real
// sample CT: a tube taped at a corner of the mouth, a nasotracheal tube out of a nostril standing
// off the nose, the cuff's pilot line lying on the face, tape wound round the tube. Each measured
// in the render and the depth: where it leaves the face, its diameter, its bend, its clearance
// from the skin; the truth ct_to_camera never moves, and the draws leave earlier captures as
// they were.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ct_sample.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/select.hpp"
#include "facereg/simulate/simulate.hpp"
#include "tube_geometry.hpp"

namespace facereg {
namespace {

using test::sample_skin;

constexpr double kDeg = M_PI / 180;

std::vector<Vec3> skin_points() {
  std::vector<Vec3> p;
  for (const Vec3f& v : sample_skin().vertices) p.push_back(v.cast<double>());
  return p;
}
const test::NearestPoint& skin_index() {
  static const test::NearestPoint index(skin_points());
  return index;
}

// Least (distance to the skin - radius) over the samples from arc length `from` on: how far the
// surface of the thing stands off the face (negative: inside the skin).
double clearance(const std::vector<TubeSample>& samples, size_t from = 0) {
  double least = 1e9;
  for (size_t i = from; i < samples.size(); ++i) least = std::min(least, skin_index().distance(samples[i].centre) - samples[i].radius_mm);
  return least;
}

// The samples of the tube proper that lie outside the face: beyond `inside_mm` of arc length.
std::vector<TubeSample> outside_face(const TubeLayout& t) {
  const std::vector<TubeSample> ett = test::ett_samples(t);
  const size_t from = static_cast<size_t>(std::lround(t.inside_mm / 0.5)) + 1;
  return std::vector<TubeSample>(ett.begin() + static_cast<long>(std::min(from, ett.size())), ett.end());
}

TEST(TubeOrigins, TapedAtAMouthCornerLeavesThereAndBendsToThatSide) {
  SimulateOptions o;
  o.tube = true;
  o.tube_from = TubeFrom::kCorner;
  o.tube_side = TubeSide::kLeft;
  o.tube_bend_deg = 50;
  o.tube_diameter_mm = 10;
  o.seed = 5;
  const Simulation sim = simulate(sample_skin(), o);
  const TubeLayout& t = sim.scene.occluders.tube;
  const FaceAnchors& f = sim.scene.occluders.anchors;
  // The patient's left corner: 25 mm off the midline at the mouth's height, behind the stomion.
  EXPECT_NEAR((t.mouth - f.mouth_corners[1]).norm(), 0, 1e-12);
  EXPECT_NEAR(t.mouth.x(), f.nose_tip.x() + 25, 1e-9);
  EXPECT_NEAR(t.mouth.z(), f.mouth.z(), 1e-9);
  EXPECT_GT(t.mouth.y(), f.mouth.y() + 2) << "the corner lies behind the stomion";
  EXPECT_NEAR((t.path.front().centre - (t.mouth + Vec3(0, t.inside_mm, 0))).norm(), 0, 1e-9);
  const Vec3 out = t.path.back().tangent;
  EXPECT_NEAR(std::acos(out.dot(Vec3(0, -1, 0))) / kDeg, 50, 0.01);
  EXPECT_GT(out.x(), 0.7) << "to the patient's left";
  const std::vector<double> exact = test::axis_distances(sim, false, SceneLabel::kTube, test::ett_samples(t));
  const std::vector<double> noisy = test::axis_distances(sim, true, SceneLabel::kTube, test::ett_samples(t));
  ASSERT_GT(exact.size(), 300u);
  ASSERT_GT(noisy.size(), 200u);
  EXPECT_NEAR(median(exact), 5.0, 0.03);
  // 5.26 since session 14: the edge band (1.5 depth px, 0.9 colour px here; 2 colour px of holes
  // before) keeps the tube's grazing rim, whose 3x noise pushes the distances outward.
  EXPECT_NEAR(median(noisy), 5.0, 0.3);
  // The corner with the tube bending to the chest is the patient's right (-X).
  o.tube_side = TubeSide::kChest;
  EXPECT_LT(layout_occluders(sample_skin(), o).tube.mouth.x(), f.nose_tip.x() - 20);
}

TEST(TubeOrigins, NasotrachealTubeStandsOffTheNoseAndCoversPartOfIt) {
  SimulateOptions o;
  o.noise = 0;
  o.seed = 5;
  const SimulatedScene bare = render_scene(sample_skin(), o);
  o.tube = true;
  o.tube_from = TubeFrom::kNostril;
  o.tube_side = TubeSide::kUp;
  const Simulation sim = simulate(sample_skin(), o);
  const SimulatedScene& s = sim.scene;
  EXPECT_TRUE(s.pose.ct_to_camera.isApprox(bare.pose.ct_to_camera, 0)) << "the truth does not move";
  const TubeLayout& t = s.occluders.tube;
  const FaceAnchors& f = s.occluders.anchors;
  // Drawn as a nasal tube: 8-9.6 mm, 5-20 deg off the face's plane.
  EXPECT_GE(t.diameter_mm, 8);
  EXPECT_LE(t.diameter_mm, 9.6);
  EXPECT_GE(t.bend_deg, 5);
  EXPECT_LE(t.bend_deg, 20);
  // Out of one nostril: 8 mm off the midline, 10 mm behind and 9 mm below the tip, down and forward.
  EXPECT_NEAR(std::abs(t.mouth.x() - f.nose_tip.x()), 8, 1e-9);
  EXPECT_NEAR(t.mouth.y() - f.nose_tip.y(), 10, 1e-9);
  EXPECT_NEAR(t.mouth.z() - f.nose_tip.z(), -9, 1e-9);
  EXPECT_NEAR(std::acos(t.exit_direction.dot(Vec3(0, 0, -1))) / kDeg, 30, 1e-9);
  EXPECT_LT(t.exit_direction.y(), 0);
  // Beyond its bend it runs up the face, bend_deg toward the camera.
  const Vec3 up = t.path.back().tangent;
  EXPECT_NEAR(std::acos(up.dot(Vec3(0, 0, 1))) / kDeg, t.bend_deg, 1e-6);
  EXPECT_LT(up.y(), 0);
  EXPECT_NEAR(up.x(), 0, 1e-9);
  // Its diameter in the depth.
  const std::vector<double> exact = test::axis_distances(sim, false, SceneLabel::kTube, test::ett_samples(t));
  ASSERT_GT(exact.size(), 300u);
  EXPECT_NEAR(median(exact), 0.5 * t.diameter_mm, 0.03);
  // Beyond its straight 5 mm out of the nostril (where the nostril's rim, narrower than the tube,
  // hugs it: 1.6 mm inside the rim's skin vertices at the nostril) it never touches the skin, and
  // beyond the bend it stands 18 mm off the face.
  const std::vector<TubeSample> out = outside_face(t);
  const size_t straight_end = static_cast<size_t>(t.straight_mm / 0.5);
  EXPECT_GT(clearance(out, straight_end), 0.0);
  EXPECT_LT(clearance(out), 0.0) << "the nostril's rim hugs the tube";
  const size_t bend_end = straight_end + static_cast<size_t>(t.bend_radius_mm * t.turn_deg * kDeg / 0.5);
  EXPECT_GT(clearance(out, bend_end), 15.0);
  // In front of the nose tip, seen from the camera: the skin within 15 mm of the tip that the
  // bare capture shows is partly the tube's now.
  int nose = 0, covered = 0;
  const Rigid to_ct = bare.pose.ct_to_camera.inverse();
  for (int y = 0; y < bare.camera.height; ++y)
    for (int x = 0; x < bare.camera.width; ++x) {
      if (bare.label(x, y) != static_cast<uint8_t>(SceneLabel::kSkin)) continue;
      if ((to_ct * bare.camera.unproject(x, y, bare.depth(x, y)) - f.nose_tip).norm() > 15) continue;
      ++nose;
      covered += s.label(x, y) == static_cast<uint8_t>(SceneLabel::kTube);
    }
  ASSERT_GT(nose, 400);
  EXPECT_GT(covered, 0.15 * nose);
  EXPECT_LT(covered, 0.6 * nose);
}

TEST(TubeOrigins, NasotrachealTubeToASideOrTheChest) {
  SimulateOptions o;
  o.tube = true;
  o.tube_from = TubeFrom::kNostril;
  o.seed = 9;
  for (const TubeSide side : {TubeSide::kLeft, TubeSide::kRight, TubeSide::kChest}) {
    o.tube_side = side;
    const OccluderLayout L = layout_occluders(sample_skin(), o);
    const TubeLayout& t = L.tube;
    const Vec3 axis = side == TubeSide::kLeft ? Vec3(1, 0, 0) : side == TubeSide::kRight ? Vec3(-1, 0, 0) : Vec3(0, 0, -1);
    const Vec3 out = t.path.back().tangent;
    EXPECT_NEAR(std::acos(out.dot(axis)) / kDeg, t.bend_deg, 1e-6) << to_string(side);
    EXPECT_LT(out.y(), 0) << to_string(side);
    if (side != TubeSide::kChest) {  // out of the nostril on its own side
      EXPECT_GT((t.mouth.x() - L.anchors.nose_tip.x()) * axis.x(), 0) << to_string(side);
    }
    // It may rest on the ala or the upper lip as it turns (as a real one does), never inside them.
    EXPECT_GT(clearance(outside_face(t), static_cast<size_t>(t.straight_mm / 0.5)), -0.5) << to_string(side);
  }
  // "up" is a nasal tube's way only.
  o.tube_from = TubeFrom::kLips;
  o.tube_side = TubeSide::kUp;
  EXPECT_THROW(validate(o), InputError);
}

TEST(TubeOrigins, PilotLineLeavesTheTubeAndLiesOnTheFaceWithItsBalloon) {
  SimulateOptions o;
  o.noise = 0;
  o.seed = 12;
  o.tube = true;
  o.tube_from = TubeFrom::kNostril;
  o.tube_side = TubeSide::kUp;  // in front of the nose: the line falls onto the cheek
  const OccluderLayout without = layout_occluders(sample_skin(), o);
  o.pilot_line = true;
  const Simulation sim = simulate(sample_skin(), o);
  const PilotLineLayout& p = sim.scene.occluders.pilot_line;
  const TubeLayout& t = sim.scene.occluders.tube;
  ASSERT_TRUE(p.present);
  EXPECT_GE(p.leaves_at_mm, 15);
  EXPECT_LE(p.leaves_at_mm, 35);
  EXPECT_GE(p.length_mm, 80);
  EXPECT_LE(p.length_mm, 150);
  EXPECT_EQ(std::abs(p.side), 1.0);
  // The tube and every other draw are the same with or without it.
  EXPECT_EQ(t.path.back().centre, without.tube.path.back().centre);
  EXPECT_EQ(t.diameter_mm, without.tube.diameter_mm);
  // It starts on the tube's wall: the line's radius beyond the tube's.
  const std::vector<TubeSample>& path = t.path;
  double from_axis = 1e9;
  for (const TubeSample& s : path) from_axis = std::min(from_axis, (s.centre - p.path.front().centre).norm());
  EXPECT_NEAR(from_axis, 0.5 * t.diameter_mm + 0.5 * p.diameter_mm, 0.05);
  // Never inside the skin; lying on it over part of its run (it fell there).
  const double least = clearance(p.path);
  EXPECT_GT(least, -0.3);
  int resting = 0;
  for (const TubeSample& s : p.path) resting += skin_index().distance(s.centre) - s.radius_mm < 1.0;
  EXPECT_GT(resting, 20) << "samples within 1 mm of the skin";
  // The balloon: 10 mm across at its widest; the line 2 mm across in the render.
  double widest = 0;
  for (const TubeSample& s : p.path) widest = std::max(widest, s.radius_mm);
  EXPECT_NEAR(widest, 5.0, 0.01);
  std::vector<TubeSample> line;
  for (const TubeSample& s : p.path)
    if (s.radius_mm == 0.5 * p.diameter_mm) line.push_back(s);
  const std::vector<double> exact = test::axis_distances(sim, false, SceneLabel::kPilotLine, line);
  ASSERT_GT(exact.size(), 50u);
  EXPECT_NEAR(median(exact), 1.0, 0.05);
  EXPECT_TRUE(is_occluder(SceneLabel::kPilotLine));
}

TEST(TubeOrigins, TapeWoundRoundTheTubeIsItsThicknessProudOfIt) {
  SimulateOptions o;
  o.noise = 0;
  o.seed = 14;
  o.yaw_deg = 25;  // the tube's side, not its end, toward the camera
  o.tube = true;
  o.tube_from = TubeFrom::kCorner;
  o.tube_side = TubeSide::kRight;
  o.tube_wrap = true;
  const Simulation sim = simulate(sample_skin(), o);
  const TubeLayout& t = sim.scene.occluders.tube;
  ASSERT_TRUE(t.wrapped);
  EXPECT_GE(t.wrap_mm, 15);
  EXPECT_LE(t.wrap_mm, 30);
  EXPECT_GE(t.wrap_thickness_mm, 0.5);
  EXPECT_LE(t.wrap_thickness_mm, 1.5);
  const std::vector<double> exact = test::axis_distances(sim, false, SceneLabel::kTape, t.wrap, 4);
  ASSERT_GT(exact.size(), 50u);
  EXPECT_NEAR(median(exact), 0.5 * t.diameter_mm + t.wrap_thickness_mm, 0.03);
  // From the skin outward: the wrap starts where the tube leaves the face.
  EXPECT_NEAR((t.wrap.front().centre - t.mouth).norm(), 0, 1e-9);
}

TEST(TubeOrigins, TheLipsTubeIsUnchangedByTheNewDraws) {
  // The new options draw after every earlier value: a capture without them is the one made before.
  SimulateOptions o;
  o.tube = o.tape = true;
  o.seed = 3;
  const OccluderLayout plain = layout_occluders(sample_skin(), o);
  o.pilot_line = o.tube_wrap = true;
  const OccluderLayout dressed = layout_occluders(sample_skin(), o);
  EXPECT_EQ(plain.tube.bend_deg, dressed.tube.bend_deg);
  EXPECT_EQ(plain.tube.diameter_mm, dressed.tube.diameter_mm);
  EXPECT_EQ(plain.tape.width_mm, dressed.tape.width_mm);
  ASSERT_EQ(plain.tube.path.size(), dressed.tube.path.size());
  for (size_t i = 0; i < plain.tube.path.size(); ++i) EXPECT_EQ(plain.tube.path[i].centre, dressed.tube.path[i].centre);
  EXPECT_EQ(plain.tube.turn_deg, plain.tube.bend_deg);
  EXPECT_EQ(plain.tube.mouth, plain.anchors.mouth);
}

}  // namespace
}  // namespace facereg
