// End to end on simulated D415 captures of the sample CT (issue 4): the fixed pose set is
// registered with max TRE < 1 mm and median TRE < 0.3 mm; a different head is refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>

#include "facereg/evaluate/evaluate.hpp"
#include "facereg/face/ct_face.hpp"
#include "facereg/pipeline/load_capture.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"

namespace facereg {
namespace {

const test::SampleModel& shared() { return test::sample_model(); }

struct Pose {
  double yaw, pitch, distance, depth_scale;
  bool tube;
};

std::string describe(const Pose& p) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "yaw %+.0f pitch %+.0f %.0f mm scale %g%s", p.yaw, p.pitch, p.distance, p.depth_scale,
                p.tube ? " tube" : "");
  return buf;
}

SimulateOptions options_for(const Pose& p, uint64_t seed) {
  test::Dress d{p.yaw, p.pitch, 0, p.distance};
  d.tube = p.tube;
  d.depth_scale = p.depth_scale;
  return test::dressed(d, seed);
}

// A pose at a sensor noise scale, with the tube's side, whether it must register and the max TRE
// it must stay under when accepted.
struct NoisyCase {
  Pose pose;
  double noise;
  TubeSide side = TubeSide::kChest;
  bool must_register = true;
  double max_tre_mm = 1.0;
};

void print(const Registration& r) {
  const Evidence& e = r.evidence;
  std::printf(
      "  ok=%d stage=%s reason=%s path=%s lifted=%d coarse inl %zu/%zu rms %.2f | pts %zu it %d %s | inl %.3f rmse %.3f sig %.3f ratio "
      "%.2f ovl %.2f lm %.2f/%.2f dR %.2f dt %.2f cells %d biased %d maxbias %.3f (z %.1f) chi2 %.2f spread %.2f | skin colour %d (%zu px, "
      "spread %.4f) not skin %zu | occluders %.0f "
      "landmarks %.0f coarse %.0f fine %.1f verdict %.0f total %.0f "
      "ms\n",
      r.ok, r.stage.c_str(), r.reason.c_str(), r.camera_landmarks.path.c_str(), r.camera_landmarks.lifted, r.coarse.inlier_ids.size(),
      r.coarse.ids.size(), r.coarse.rms_mm, e.face_points, r.fine.iterations, r.fine.convergence.c_str(), e.inlier_fraction,
      e.inlier_rmse_mm, e.expected_sigma_mm, e.noise_ratio, e.overlap, e.landmark_residual_mm, e.landmark_residual_max_mm,
      e.fine_coarse_rotation_deg, e.fine_coarse_translation_mm, e.cells, e.biased_cells, e.max_cell_bias_mm, e.max_cell_bias_z, e.cell_chi2,
      e.tre_spread_mm, r.skin_colour.valid, r.skin_colour.reference_pixels, r.skin_colour.spread, r.not_skin_pixels,
      1e3 * r.timing.occluders_s, 1e3 * r.timing.landmarks_s, 1e3 * r.timing.coarse_s, 1e3 * r.timing.fine_s, 1e3 * r.timing.verdict_s,
      1e3 * r.timing.total_s);
}

TEST(Register, PoseSetMeetsTheAccuracyTargets) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  const std::vector<Pose> poses = {
      {0, 0, 500, 0.001, false},  {0, 0, 500, 0.0001, true},    {30, 0, 500, 0.001, false},  {-30, 0, 500, 0.0001, true},
      {0, 10, 450, 0.001, true},  {0, -10, 550, 0.0001, false}, {0, 0, 400, 0.001, true},    {0, 0, 700, 0.0001, false},
      {30, 0, 650, 0.0001, true}, {-30, 10, 600, 0.001, false}, {0, 0, 700, 0.001, true},    {-30, -10, 400, 0.001, false},
      {20, 0, 550, 0.001, true},  {20, 0, 550, 0.001, false},   {-20, 5, 500, 0.001, false}, {10, -5, 600, 0.0001, true},
  };
  std::vector<double> medians;
  for (size_t i = 0; i < poses.size(); ++i) {
    const Pose& p = poses[i];
    const SimulateOptions so = options_for(p, i == 12 ? 0 : 100 + i);
    const Simulation sim = simulate(ct.skin, so);
    const Registration r = register_capture(s.model, sim.frames[0], s.detector);
    std::printf("%s\n", describe(p).c_str());
    print(r);
    EXPECT_TRUE(r.ok) << describe(p) << ": " << r.reason;
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    const TreStats tre_c = compute_tre(ct.tre_targets, r.coarse.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("  coarse TRE mean %.2f rot %.2f\n", tre_c.mean_mm, tre_c.rotation_error_deg);
    std::printf("  TRE mean %.3f median %.3f max %.3f, rot %.3f deg, trans %.3f mm\n", tre.mean_mm, tre.median_mm, tre.max_mm,
                tre.rotation_error_deg, tre.translation_error_mm);
    if (!r.ok) continue;
    EXPECT_LT(tre.max_mm, 1.0) << describe(p);
    medians.push_back(tre.median_mm);
  }
  ASSERT_FALSE(medians.empty());
  std::sort(medians.begin(), medians.end());
  EXPECT_LT(medians[medians.size() / 2], 0.3);
}

struct Warp {
  Vec3 scale;
  double bump_mm;
};

// A different head: the sample skin warped non-rigidly (anisotropic scaling of 5-8 % about the
// head centre and/or Gaussian bumps of 3 mm, radius 12 mm, on forehead, brow, cheek and nose),
// simulated, then registered against the ORIGINAL CT: must be refused.
TEST(Register, DifferentHeadIsRefused) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  const FaceFrame& f = s.model.region.frame;
  auto at = [&](double u, double v, double w) -> Vec3 { return f.origin + f.axes * Vec3(u, v, w); };
  const std::vector<Vec3> bumps = {at(0, 50, 5), at(-30, 20, 0), at(35, -25, -10), at(15, -15, 15)};
  struct Case {
    Vec3 scale;
    double bump_mm;
    Pose pose;
  };
  const std::vector<Case> cases = {
      {{1.06, 0.95, 1.04}, 3.0, {0, 0, 500, 0.001, false}}, {{1.06, 0.95, 1.04}, 3.0, {30, 0, 650, 0.0001, true}},
      {{1.06, 0.95, 1.04}, 0.0, {0, 0, 700, 0.001, false}}, {{1.08, 1.0, 0.95}, 0.0, {-30, 10, 600, 0.001, false}},
      {{1.0, 1.0, 1.0}, 3.0, {0, -10, 450, 0.0001, true}},
  };
  for (const Case& c : cases) {
    const Mesh other = warp_head(ct.skin, ct.head_centre, c.scale, bumps, c.bump_mm, 12.0);
    const Simulation sim = simulate(other, options_for(c.pose, 7));
    const Registration r = register_capture(s.model, sim.frames[0], s.detector);
    std::printf("warp %.2f %.2f %.2f bump %.1f, %s\n", c.scale.x(), c.scale.y(), c.scale.z(), c.bump_mm, describe(c.pose).c_str());
    print(r);
    EXPECT_FALSE(r.ok) << describe(c.pose);
    // The landmark pose is refused by the verdict; the surface search then gets its chance and
    // must be refused too, at whichever stage.
    EXPECT_NE(r.reason.find("the landmark pose was refused"), std::string::npos) << r.reason;
    EXPECT_NE(r.reason.find("surface search"), std::string::npos) << r.reason;
  }
}

// The skin the camera sees is not the CT's (simulator skin_offset_mm / skin_deform_mm, and a
// head stretched 5 % superior-inferiorly): small changes register, and whatever the verdict
// accepts has max TRE < 2 mm. The refused cases below were accepted, with TRE 2.3-3.3 mm, before
// the verdict's all-cells and jackknife tests (docs/verdict.md has the whole study).
TEST(Register, SkinChangeIsAcceptedOnlyWhileTheTreStaysSmall) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  struct Case {
    const char* what;
    double offset_mm, deform_mm, stretch_z;
    Pose pose;
    int expect_ok;  // 1 accept, 0 refuse
  };
  const Case cases[] = {
      {"skin 0.5 mm outside the iso-surface", 0.5, 0, 1.0, {0, 0, 500, 0.001, false}, 1},
      {"skin 0.5 mm inside the iso-surface", -0.5, 0, 1.0, {30, 0, 650, 0.0001, true}, 1},
      {"skin moved 0.25 mm RMS", 0, 0.25, 1.0, {30, 0, 650, 0.0001, true}, 1},
      {"skin moved 0.5 mm RMS (TRE 2.3 mm)", 0, 0.5, 1.0, {15, -5, 700, 0.001, false}, 0},
      {"skin moved 0.75 mm RMS (TRE 3.3 mm)", 0, 0.75, 1.0, {15, -5, 700, 0.001, false}, 0},
      {"head stretched 5 % (TRE 3.3 mm)", 0, 0, 1.05, {15, -5, 700, 0.001, false}, 0},
  };
  for (const Case& c : cases) {
    const Mesh skin = c.stretch_z == 1.0 ? ct.skin : warp_head(ct.skin, ct.head_centre, Vec3(1, 1, c.stretch_z));
    SimulateOptions so = options_for(c.pose, 7);
    so.skin_offset_mm = c.offset_mm;
    so.skin_deform_mm = c.deform_mm;
    const Simulation sim = simulate(skin, so);
    const Registration r = register_capture(s.model, sim.frames[0], s.detector);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("%s, %s: TRE max %.2f mm\n", c.what, describe(c.pose).c_str(), tre.max_mm);
    print(r);
    EXPECT_EQ(r.ok ? 1 : 0, c.expect_ok) << c.what << ": " << r.reason;
    if (r.ok) {
      EXPECT_LT(tre.max_mm, 2.0) << c.what;
    }
  }
}

// Beyond ~35 deg of yaw dlib finds no face (half of it is out of sight) in colour nor depth: the
// landmark-free surface search proposes the pose; fine and the verdict judge it as usual. A
// different head at such a turn must still be refused, and so must a far-turned head with a tube
// whose search lands nowhere (the tube in front of a profile misplaces the search's start).
// Registered as `register` registers by default, from a burst of ten still frames: since
// `precision` counts a 0.25 mm skin offset (session 11) one frame of the yaw -50 deg face at 600 mm
// reads 0.68 mm against the 0.67 limit (max TRE 0.23 mm); the search is judged on the same frames.
TEST(Register, FarTurnedHeadsRegisterBySurfaceSearch) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  const std::vector<Pose> poses = {{45, 0, 550, 0.001, false}, {-50, 10, 600, 0.001, false}, {60, -10, 500, 0.0001, false}};
  for (const Pose& p : poses) {
    SimulateOptions so = options_for(p, 5);
    so.frames = kDefaultStillFrames;
    const Simulation sim = simulate(ct.skin, so);
    const Registration r = register_frames(s.model, sim.frames, s.detector);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("%s: path %s, search score %.2f (runner-up %.2f), TRE max %.2f mm\n", describe(p).c_str(), r.camera_landmarks.path.c_str(),
                r.search.score, r.search.runner_up_score, tre.max_mm);
    print(r);
    EXPECT_EQ(r.camera_landmarks.path, "surface_search") << describe(p);
    EXPECT_TRUE(r.ok) << describe(p) << ": " << r.reason;
    EXPECT_LT(tre.max_mm, 1.0) << describe(p);
    if (&p == &poses.front()) {
      // The search's answer does not depend on how many threads screen the starts.
      const Registration single = register_capture(s.model, sim.frames[0], s.detector);
      const std::vector<Vec3> pts = depth_points(sim.frames[0]);
      SurfaceSearchOptions one, two;
      one.threads = 1;
      two.threads = 2;
      const SurfaceSearchResult a = surface_search(s.model.target, s.model.region.frame, pts, one);
      const SurfaceSearchResult b = surface_search(s.model.target, s.model.region.frame, pts, two);
      EXPECT_TRUE(a.ct_to_camera.isApprox(b.ct_to_camera, 1e-12));
      EXPECT_EQ(a.score, b.score);
      // Stopped from the start (a caller that no longer needs it), it proposes nothing.
      const std::atomic<int> stop{-1};
      SurfaceSearchOptions stopped;
      stopped.gate = &stop;
      const SurfaceSearchResult d = surface_search(s.model.target, s.model.region.frame, pts, stopped);
      EXPECT_FALSE(d.ok);
      EXPECT_EQ(d.reason, "cancelled");
      // register_capture starts the search beside the depth path's views (the colour frame showed
      // no face), on the cores they leave; without the depth path it runs after the colour one
      // alone, on every core: the same answer.
      RegisterOptions colour_only;
      colour_only.landmarks.depth_fallback = false;
      const Registration after = register_capture(s.model, sim.frames[0], s.detector, colour_only);
      EXPECT_TRUE(after.search.ct_to_camera.isApprox(single.search.ct_to_camera, 1e-12));
      EXPECT_EQ(after.search.score, single.search.score);
      EXPECT_TRUE(after.fine.ct_to_camera.isApprox(single.fine.ct_to_camera, 1e-12));
      // Every rival far from the best called "close": the forehead and nose decide. On main's
      // target they picked the true pose by a clear margin; with the cheeks in the face region
      // (branch precise: the target reaches 1.2 d + 20 mm below the brows) a rival 20+ deg away
      // sees as much of them (0.93 vs 0.95) and the search calls it ambiguous -- a refusal, never
      // a wrong pose (the default search, above, still lands within 0.2 mm).
      SurfaceSearchOptions all_close;
      all_close.max_runner_up_ratio = 0;
      all_close.rounds = {{200, 6, 24}, {800, 10, 12}, {800, 10, 12}};  // enough survivors to have rivals far apart
      const SurfaceSearchResult c = surface_search(s.model.target, s.model.region.frame, pts, all_close);
      std::printf("  all rivals close: ok %d, forehead/nose seen %.2f vs %.2f, TRE max %.1f mm\n", c.ok, c.evidence, c.runner_up_evidence,
                  compute_tre(ct.tre_targets, c.ct_to_camera, sim.scene.pose.ct_to_camera).max_mm);
      if (c.ok) {
        EXPECT_GT(c.evidence, 1.2 * c.runner_up_evidence);
        EXPECT_LT(compute_tre(ct.tre_targets, c.ct_to_camera, sim.scene.pose.ct_to_camera).max_mm, 5.0);
      } else {
        EXPECT_NE(c.reason.find("ambiguous"), std::string::npos) << c.reason;
      }
    }
  }
  const FaceFrame& f = s.model.region.frame;
  const Mesh other = warp_head(ct.skin, ct.head_centre, Vec3(1.06, 0.95, 1.04), {f.origin + f.axes * Vec3(0, 50, 5)}, 3.0);
  const Registration r = register_capture(s.model, simulate(other, options_for(poses[0], 5)).frames[0], s.detector);
  print(r);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("no face found"), std::string::npos) << r.reason;

  const Pose tube{40, -10, 650, 0.001, true};
  const Simulation sim = simulate(ct.skin, options_for(tube, 5));
  const Registration t = register_capture(s.model, sim.frames[0], s.detector);
  print(t);
  if (t.ok) {
    // Registered since the tube is found and left out (issue 8); it was refused before. 650 mm
    // and a turned head: the envelope bound for a registration, 1.5 mm.
    EXPECT_LT(compute_tre(ct.tre_targets, t.ct_to_camera, sim.scene.pose.ct_to_camera).max_mm, 1.5);
  } else {
    EXPECT_NE(t.reason.find("no face found"), std::string::npos) << t.reason;
  }
}

// The search's turns prepared once on the CT model (CtModel::search_turns, which register_capture
// hands the search) give the same result as the turns derived afresh for each capture, bit for
// bit: far turned, rolled, near and far, 2x noise, a tube and tape, a drape. Turns the model was
// not prepared for (as many, turned 1 deg further), or prepared for another target, are derived
// afresh, not read from it.
TEST(Register, PreparedSearchTurnsGiveTheSamePosesBitForBit) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  ASSERT_TRUE(s.model.search_turns);
  test::Dress far{-44, -22, 0, 535}, rolled{46, -24, -20, 595}, near{-38, -27, 20, 420}, draped{32, 1, -20, 676};
  rolled.noise = 2;
  rolled.tube = rolled.tape = true;
  near.noise = 2;
  draped.tube = draped.tape = true;
  draped.drape = DrapeEdge::kChin;
  const std::vector<test::Dress> dresses = {far, rolled, near, draped};
  for (const test::Dress& d : dresses) {
    const std::vector<Vec3> pts = depth_points(simulate(ct.skin, test::dressed(d, 7)).frames[0]);
    SurfaceSearchOptions derived, prepared, other_grid;
    prepared.turns = s.model.search_turns.get();
    other_grid.turns = s.model.search_turns.get();
    for (double& yaw : other_grid.yaw_deg) yaw += 1;  // as many turns, not the same
    other_grid.rounds = {{200, 6, 4}};
    const SurfaceSearchResult a = surface_search(s.model.target, s.model.region.frame, pts, derived);
    const SurfaceSearchResult b = surface_search(s.model.target, s.model.region.frame, pts, prepared);
    std::printf("%s: search ok %d score %.3f, start yaw %.0f pitch %.0f roll %.0f\n", test::describe(d).c_str(), b.ok, b.score, b.yaw_deg,
                b.pitch_deg, b.roll_deg);
    EXPECT_EQ(a.ok, b.ok) << test::describe(d);
    EXPECT_EQ(a.reason, b.reason) << test::describe(d);
    EXPECT_TRUE(a.ct_to_camera.matrix() == b.ct_to_camera.matrix()) << test::describe(d);
    EXPECT_EQ(a.score, b.score) << test::describe(d);
    EXPECT_EQ(a.runner_up_score, b.runner_up_score) << test::describe(d);
    EXPECT_EQ(a.hypotheses, b.hypotheses) << test::describe(d);
    if (&d != &dresses.front()) continue;
    SurfaceSearchOptions other_derived = other_grid;
    other_derived.turns = nullptr;
    const SurfaceSearchResult c = surface_search(s.model.target, s.model.region.frame, pts, other_grid);
    const SurfaceSearchResult e = surface_search(s.model.target, s.model.region.frame, pts, other_derived);
    EXPECT_TRUE(c.ct_to_camera.matrix() == e.ct_to_camera.matrix()) << test::describe(d);
    EXPECT_EQ(c.score, e.score) << test::describe(d);
    // The key is the target's own (FineTarget::key, kept since make_fine_target): turns prepared
    // on another target -- the same skin 5 mm to the left, as many points -- are not read for this
    // one (a read would start every turn 5 mm off); a target without its key is hashed on the
    // search and still reads the model's turns.
    PointCloud moved;
    for (size_t i = 0; i < s.model.target.size(); ++i) {
      moved.points.push_back(s.model.target.points[i].cast<double>() + Vec3(5, 0, 0));
      moved.normals.push_back(s.model.target.normals[i].cast<double>());
    }
    const FineTarget other = make_fine_target(moved);
    ASSERT_NE(other.key, s.model.target.key);
    EXPECT_EQ(s.model.target.key, fine_target_key(s.model.target));
    const auto other_turns = prepare_surface_search_turns(other, s.model.region.frame);
    SurfaceSearchOptions foreign = derived;
    foreign.turns = other_turns.get();
    const SurfaceSearchResult f = surface_search(s.model.target, s.model.region.frame, pts, foreign);
    EXPECT_TRUE(a.ct_to_camera.matrix() == f.ct_to_camera.matrix()) << test::describe(d);
    EXPECT_EQ(a.score, f.score) << test::describe(d);
    FineTarget keyless = s.model.target;
    keyless.key = 0;
    const SurfaceSearchResult k = surface_search(keyless, s.model.region.frame, pts, prepared);
    EXPECT_TRUE(b.ct_to_camera.matrix() == k.ct_to_camera.matrix()) << test::describe(d);
    EXPECT_EQ(b.score, k.score) << test::describe(d);
  }
}

// Intubated (issue 8): the tube stands off the face, is found in the depth and left out of the
// crop, the depth picture and the search; the face registers at every pose below with max TRE
// < 1 mm, whichever path found the pose. A different head with a tube is still refused.
TEST(Register, IntubatedCapturesRegister) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  const NoisyCase cases[] = {
      {{0, 0, 500, 0.001, true}, 1},
      {{30, 0, 550, 0.001, true}, 1},
      {{-30, 0, 550, 0.0001, true}, 1},
      {{0, 15, 600, 0.001, true}, 1},
      // 2x the D415 model: the noise measured from the capture (depth_noise.hpp) sets fine's
      // weights and the verdict's sigma; with the datasheet's, noise_ratio refused it.
      {{0, 0, 550, 0.001, true}, 2},
  };
  for (const NoisyCase& c : cases) {
    SimulateOptions so = options_for(c.pose, 31);
    so.noise = c.noise;
    const Simulation sim = simulate(ct.skin, so);
    const Registration r = register_capture(s.model, sim.frames[0], s.detector);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("%s noise %.0fx: path %s, occluder px %zu, TRE max %.2f mm\n", describe(c.pose).c_str(), c.noise,
                r.camera_landmarks.path.c_str(), r.occluder_pixels, tre.max_mm);
    print(r);
    // A tube nearer than 1280x720's Min-Z (frontal at 500 mm) has no depth: little to find, and
    // its holes take nothing from the face (0 pixels found of 515 with depth by the lips before
    // session 14; 826 of 817 since its edge band has mixed pixels: that piece is found, no more).
    size_t tube_with_depth = 0;
    for (size_t p = 0; p < sim.scene.label.data.size(); ++p)
      tube_with_depth += is_occluder(static_cast<SceneLabel>(sim.scene.label.data[p])) && sim.frames[0].depth.data[p] != 0;
    std::printf("  occluder pixels with depth %zu\n", tube_with_depth);
    if (tube_with_depth > 1000)
      EXPECT_GT(r.occluder_pixels, 500u) << describe(c.pose);
    else
      EXPECT_LT(r.occluder_pixels, tube_with_depth + 100) << describe(c.pose);
    EXPECT_TRUE(r.ok) << describe(c.pose) << ": " << r.reason;
    EXPECT_LT(tre.max_mm, 1.0) << describe(c.pose);
  }
  const FaceFrame& f = s.model.region.frame;
  const Mesh other = warp_head(ct.skin, ct.head_centre, Vec3(1.06, 0.95, 1.04), {f.origin + f.axes * Vec3(0, 50, 5)}, 3.0);
  const Registration r = register_capture(s.model, simulate(other, options_for({30, 0, 550, 0.001, true}, 31)).frames[0], s.detector);
  print(r);
  EXPECT_FALSE(r.ok);
}

// The surface-search path where it used to fail (issue 8): far-turned intubated faces (the tube
// and its hose came nearer the camera than the face and placed every start on them; the starts
// now go to the capture's fronts once things narrower than a tube are opened away) register with
// max TRE < 1 mm, at the D415 noise and at twice it (two 2x ones: no longer refused by a
// noisy_search guard, the misfit-scaled `precision` rule judges them, docs/verdict.md). The 550 mm
// 2x one without a tube, pinned down less (1.52 mm when written), may be refused but if accepted
// stays under the verdict's 2 mm. The yaw -60 one with the tube to its left (0.61 mm) was refused
// in session 7 by `cell_chi2` (1.38, limit 1.3): the windows on the tube read its noise correlation
// narrow; read on the windows of noise alone (session 8, depth_noise.hpp) it registers with cell
// chi2 0.59, so it must again. Since `precision` bounds the calibrated spread at 2/3 mm (session 9,
// docs/verdict.md "What `precision` bounds") the 2x ones sit at that limit and may be refused: the
// yaw +55 one (0.54 mm) reads 0.60 mm x misfit 1.12 = 0.67 mm, and the 550 mm one without a tube,
// whose fit is now 1.99 mm off, 0.68 mm (main accepted it). (Far-turned different heads:
// FarTurnedHeadsRegisterBySurfaceSearch; misfit at 2x: NoisyMisfitOnTheSearchPathIsRefused.)
TEST(Register, FarTurnedIntubatedAndNoisyFacesOnTheSearchPath) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  const NoisyCase cases[] = {
      {{55, 0, 500, 0.001, true}, 1, TubeSide::kChest, true, 1.0},  {{-50, -10, 450, 0.001, true}, 2, TubeSide::kChest, true, 1.0},
      {{-60, 10, 550, 0.001, true}, 1, TubeSide::kLeft, true, 1.0}, {{50, 0, 550, 0.001, false}, 2, TubeSide::kChest, false, 2.0},
      {{55, 0, 500, 0.001, true}, 2, TubeSide::kChest, false, 1.0},
  };
  for (const NoisyCase& c : cases) {
    SimulateOptions so = options_for(c.pose, 41);
    so.noise = c.noise;
    so.tube_side = c.side;
    const Simulation sim = simulate(ct.skin, so);
    const Registration r = register_capture(s.model, sim.frames[0], s.detector);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("%s noise %.0fx tube %s: path %s, search score %.2f, TRE max %.2f mm, predicted spread %.2f mm\n", describe(c.pose).c_str(),
                c.noise, to_string(c.side), r.camera_landmarks.path.c_str(), r.search.score, tre.max_mm, r.evidence.predicted_spread_mm);
    print(r);
    EXPECT_EQ(r.camera_landmarks.path, "surface_search") << describe(c.pose);
    if (c.must_register) {
      EXPECT_TRUE(r.ok) << describe(c.pose) << ": " << r.reason;
    }
    if (r.ok) {
      EXPECT_LT(tre.max_mm, c.max_tre_mm) << describe(c.pose);
    } else {
      EXPECT_FALSE(r.reason.empty());
    }
  }
}

// At twice the D415 noise the cell tests see less of a face that does not match the CT: a face
// deformed by 0.75 mm RMS (yaw 30, 650 mm, tube; facereg_verdict_study's row) passed them on the
// search path with cell chi2 1.24 and max TRE 2.49 mm. The `precision` rule scales the predicted
// spread by the cells' unexplained structure and refuses it; so is a stretched head at 2x.
TEST(Register, NoisyMisfitOnTheSearchPathIsRefused) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  struct Case {
    const char* what;
    double deform_mm, stretch_z;
    Pose pose;
  };
  const Case cases[] = {
      {"skin moved 0.75 mm RMS, 2x noise (TRE 2.49 mm)", 0.75, 1.0, {30, 0, 650, 0.0001, true}},
      {"head stretched 5 %, 2x noise", 0, 1.05, {30, 0, 650, 0.0001, true}},
  };
  for (const Case& c : cases) {
    const Mesh skin = c.stretch_z == 1.0 ? ct.skin : warp_head(ct.skin, ct.head_centre, Vec3(1, 1, c.stretch_z));
    SimulateOptions so = options_for(c.pose, 7);
    so.noise = 2;
    so.skin_deform_mm = c.deform_mm;
    const Simulation sim = simulate(skin, so);
    const Registration r = register_capture(s.model, sim.frames[0], s.detector);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("%s, %s: path %s, %s, TRE max %.2f mm\n", c.what, describe(c.pose).c_str(), r.camera_landmarks.path.c_str(),
                r.ok ? "ok" : r.rule.c_str(), tre.max_mm);
    print(r);
    EXPECT_FALSE(r.ok) << c.what;
  }
}

// Tape across the upper lip and cheeks, pads over both eyes, a drape to the chin, a tube: what
// lies on the face is found by its colour against the forehead's (capture/skin_colour.hpp) and
// left out of the crop, fine and the verdict's cells. Registered with max TRE < 1 mm.
TEST(Register, TapedPaddedDrapedCapturesRegister) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  const test::Dress cases[] = {
      {0, 0, 0, 500, 1, DrapeEdge::kChin, true, true, true},
      {30, 0, 0, 550, 1, DrapeEdge::kChin, true, true, true},
      {-30, 0, 0, 550, 1, DrapeEdge::kChin, true, true, true},
  };
  for (const test::Dress& d : cases) {
    const Simulation sim = simulate(ct.skin, test::dressed(d, 43));
    const Registration r = register_capture(s.model, sim.frames[0], s.detector);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("%s: path %s, not-skin px %zu, TRE max %.2f mm\n", test::describe(d).c_str(), r.camera_landmarks.path.c_str(),
                r.not_skin_pixels, tre.max_mm);
    print(r);
    EXPECT_GT(r.not_skin_pixels, 1000u) << test::describe(d);
    EXPECT_TRUE(r.ok) << test::describe(d) << ": " << r.reason;
    EXPECT_LT(tre.max_mm, 1.0) << test::describe(d);
  }
}

// Colours the skin-colour thresholds were not set on (they were set on white and beige tape,
// white pads, a blue drape): tan paper tape with a green drape, black tape with a white drape
// (without pads: with them, dlib finds no face) register; tape the colour of the skin cannot be told from it and stays in the crop, a
// millimetre proud -- registered accurately or refused, never accepted wrong. A drape to the nose
// tip hides the nose's lower half and the cheeks: registered accurately or refused.
TEST(Register, UntunedColoursAndDrapeToTheNose) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  struct Case {
    test::Dress dress;
    Vec3 tape, drape;  // < 0: the simulator's default
    bool must_register;
  };
  const Vec3 none = Vec3::Constant(-1);
  const Case cases[] = {
      {{-20, 10, 0, 500, 1, DrapeEdge::kChin, true, true, true}, Vec3(205, 180, 150), Vec3(60, 140, 95), true},
      // Black tape across the lip and cheeks: dlib finds no face in the colour frame (nor in the
      // depth views), the surface search decides, the drape left out (it was refused, fine did not
      // converge, while the search fitted the drape too).
      {{20, -5, 0, 550, 1, DrapeEdge::kChin, true, true, true}, Vec3(40, 40, 44), Vec3(235, 235, 230), true},
      {{10, 0, 0, 500, 1, DrapeEdge::kChin, true, true, false}, Vec3(40, 40, 44), Vec3(235, 235, 230), true},
      {{0, 0, 0, 500, 1, DrapeEdge::kChin, true, true, false}, Vec3(222, 174, 142), none, false},  // skin-coloured tape
      {{0, 0, 0, 550, 1, DrapeEdge::kNose, true, true, true}, none, none, false},
      {{25, 10, 0, 600, 1, DrapeEdge::kNose, true, true, false}, none, Vec3(60, 140, 95), false},
  };
  for (const Case& c : cases) {
    SimulateOptions so = test::dressed(c.dress, 47);
    so.tape_colour = c.tape;
    so.drape_colour = c.drape;
    const Simulation sim = simulate(ct.skin, so);
    const Registration r = register_capture(s.model, sim.frames[0], s.detector);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("%s, tape (%.0f %.0f %.0f): path %s, not-skin px %zu, TRE max %.2f mm\n", test::describe(c.dress).c_str(),
                sim.scene.occluders.tape.colour.x(), sim.scene.occluders.tape.colour.y(), sim.scene.occluders.tape.colour.z(),
                r.camera_landmarks.path.c_str(), r.not_skin_pixels, tre.max_mm);
    print(r);
    if (c.must_register) {
      EXPECT_TRUE(r.ok) << test::describe(c.dress) << ": " << r.reason;
      EXPECT_LT(tre.max_mm, 1.0) << test::describe(c.dress);
    } else if (r.ok) {
      EXPECT_LT(tre.max_mm, 1.5) << test::describe(c.dress);
    }
  }
}

// A drape to the chin with the head turned beyond what dlib finds (issue 8): the drape is as near
// as the face and broader, and the surface search used to fit it (envelope seed 1: 7 of the 10
// refused 1x draped captures, fine did not converge, TRE 140-210 mm). The search now leaves out
// what is not skin-coloured and lies apart from the skin, the colour learned without a pose in the
// skin locus (capture/skin_colour.hpp): registered with max TRE < 1 mm, in the drape colour the
// thresholds were set on (blue) and in others (green, white). Another head, draped and turned, is refused.
TEST(Register, DrapedTurnedFacesOnTheSearchPath) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  const FaceFrame& f = s.model.region.frame;
  const Mesh other = warp_head(ct.skin, ct.head_centre, Vec3(1.06, 0.95, 1.04), {f.origin + f.axes * Vec3(0, 50, 5)}, 3.0);
  struct Case {
    const Mesh* skin;
    test::Dress dress;
    Vec3 drape;  // < 0: the simulator's blue
  };
  const Case cases[] = {
      {&ct.skin, {50, -10, 0, 450, 1, DrapeEdge::kChin, true, true, false}, Vec3::Constant(-1)},
      {&ct.skin, {-45, 5, 20, 600, 1, DrapeEdge::kChin, true, true, false}, Vec3(60, 140, 95)},
      {&ct.skin, {40, -20, -20, 520, 1, DrapeEdge::kChin, true, true, false}, Vec3(235, 235, 230)},
      {&other, {50, -10, 0, 450, 1, DrapeEdge::kChin, true, true, false}, Vec3::Constant(-1)},
  };
  for (const Case& c : cases) {
    SimulateOptions so = test::dressed(c.dress, 53);
    so.drape_colour = c.drape;
    const Simulation sim = simulate(*c.skin, so);
    const Registration r = register_capture(s.model, sim.frames[0], s.detector);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("%s%s: path %s, search score %.2f, TRE max %.2f mm\n", c.skin == &other ? "another head, " : "",
                test::describe(c.dress).c_str(), r.camera_landmarks.path.c_str(), r.search.score, tre.max_mm);
    print(r);
    EXPECT_EQ(r.camera_landmarks.path, "surface_search") << test::describe(c.dress);
    if (c.skin == &other) {
      EXPECT_FALSE(r.ok) << "another head, " << test::describe(c.dress);
      continue;
    }
    EXPECT_TRUE(r.ok) << test::describe(c.dress) << ": " << r.reason;
    EXPECT_LT(tre.max_mm, 1.0) << test::describe(c.dress);
  }
}

// What the colour leaves out is decided before the fit, so a different head and a deformed face
// under tape, pads and a drape keep the evidence that refuses them.
TEST(Register, OccludedWrongHeadsAndDeformedFacesAreRefused) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  const FaceFrame& f = s.model.region.frame;
  const Mesh other = warp_head(ct.skin, ct.head_centre, Vec3(1.06, 0.95, 1.04), {f.origin + f.axes * Vec3(0, 50, 5)}, 3.0);
  const Mesh stretched = warp_head(ct.skin, ct.head_centre, Vec3(1, 1, 1.05));
  struct Case {
    const char* what;
    const Mesh* skin;
    double deform_mm;
    test::Dress dress;
  };
  const Case cases[] = {
      {"another head", &other, 0, {0, 0, 0, 500, 1, DrapeEdge::kChin, true, true, true}},
      {"another head", &other, 0, {30, 0, 0, 550, 1, DrapeEdge::kChin, true, true, true}},
      {"head stretched 5 %", &stretched, 0, {15, -5, 0, 700, 1, DrapeEdge::kChin, true, true, true}},
      {"skin moved 0.75 mm RMS", &ct.skin, 0.75, {15, -5, 0, 700, 1, DrapeEdge::kChin, true, true, true}},
  };
  for (const Case& c : cases) {
    SimulateOptions so = test::dressed(c.dress, 7);
    so.skin_deform_mm = c.deform_mm;
    const Simulation sim = simulate(*c.skin, so);
    const Registration r = register_capture(s.model, sim.frames[0], s.detector);
    std::printf("%s, %s: not-skin px %zu\n", c.what, test::describe(c.dress).c_str(), r.not_skin_pixels);
    print(r);
    EXPECT_FALSE(r.ok) << c.what << ", " << test::describe(c.dress);
  }
}

// The depth path: a blank colour frame (no light) still registers, from the depth surface.
TEST(Register, BlankColourFallsBackToTheDepthSurface) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  SimulateOptions so;
  so.yaw_deg = 15;
  so.seed = 3;
  const Simulation sim = simulate(ct.skin, so);
  Capture cap = sim.frames[0];
  for (auto& p : cap.color.data) p = Rgb{};
  const Registration r = register_capture(s.model, cap, s.detector);
  print(r);
  EXPECT_EQ(r.camera_landmarks.path, "depth");
  ASSERT_TRUE(r.ok) << r.reason;
  const TreStats tre = compute_tre(ct.tre_targets, r.ct_to_camera, sim.scene.pose.ct_to_camera);
  std::printf("  depth path TRE mean %.3f max %.3f\n", tre.mean_mm, tre.max_mm);
  EXPECT_LT(tre.max_mm, 1.0);
}

// Fused frames: the median of 5 frames registers at least as well as one frame.
TEST(Register, FusedFramesRegister) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  SimulateOptions so;
  so.distance_mm = 650;
  so.frames = 5;
  so.seed = 11;
  const Simulation sim = simulate(ct.skin, so);
  RegisterOptions ro;
  ro.frames = 5;
  const Registration r = register_capture(s.model, fuse_frames(sim.frames), s.detector, ro);
  print(r);
  ASSERT_TRUE(r.ok) << r.reason;
  const TreStats tre = compute_tre(ct.tre_targets, r.ct_to_camera, sim.scene.pose.ct_to_camera);
  std::printf("  5 fused frames TRE mean %.3f max %.3f\n", tre.mean_mm, tre.max_mm);
  EXPECT_LT(tre.max_mm, 0.5);
}

// A given pose (RegisterOptions::given_pose: the studies give the truth, to measure the ceiling of
// a perfect coarse stage) skips the landmarks and the search, never the verdict: a far-turned
// intubated face dlib cannot find registers from its true pose, another head from its own true pose
// is refused.
TEST(Register, GivenPoseSkipsTheCoarseStageNotTheVerdict) {
  const auto& s = shared();
  const auto& ct = test::prepared_ct();
  test::Dress d{50, 5, 0, 550};
  d.tube = true;
  const Simulation sim = simulate(ct.skin, test::dressed(d, 21));
  RegisterOptions ro;
  ro.given_pose = sim.scene.pose.ct_to_camera;
  const Registration r = register_capture(s.model, sim.frames[0], s.detector, ro);
  print(r);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.camera_landmarks.path, "given");
  EXPECT_EQ(r.evidence.landmark_pairs, 0);
  EXPECT_LT(compute_tre(ct.tre_targets, r.ct_to_camera, sim.scene.pose.ct_to_camera).max_mm, 1.0);

  const FaceFrame& f = s.model.region.frame;
  auto at = [&](double u, double v, double w) -> Vec3 { return f.origin + f.axes * Vec3(u, v, w); };
  const std::vector<Vec3> bumps = {at(0, 50, 5), at(-30, 20, 0), at(35, -25, -10), at(15, -15, 15)};
  const Mesh other = warp_head(ct.skin, ct.head_centre, {1.06, 0.95, 1.04}, bumps, 3.0, 12.0);
  const Simulation wrong = simulate(other, test::dressed(test::Dress{}, 7));
  ro.given_pose = wrong.scene.pose.ct_to_camera;
  const Registration w = register_capture(s.model, wrong.frames[0], s.detector, ro);
  print(w);
  EXPECT_FALSE(w.ok);
  EXPECT_EQ(w.stage, "verdict");
}

}  // namespace
}  // namespace facereg
