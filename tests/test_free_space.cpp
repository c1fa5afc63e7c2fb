// The overlap's free-space reasoning (gather_evidence with a CameraView): a CT face point behind
// what the capture left out as not skin (a nasal tube, eye pads) is hidden, not uncovered, and a
// pose that puts skin where the camera sees past it collects free-space violations.
#include <gtest/gtest.h>

#include <cstdio>

#include "facereg/evaluate/evaluate.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"

namespace facereg {
namespace {

// The evidence register_capture gathered for `r`, again at `fine` (the pose moved) with `view`.
Evidence evidence_at(const CtModel& model, const Registration& r, const FineResult& fine, const PinholeCamera& camera,
                     const CameraView& view) {
  return gather_evidence(model.target, model.region, r.face_points, fine, r.coarse, model.landmarks, r.camera_landmarks.landmarks, r.noise,
                         camera, view);
}

// A nasotracheal tube up over the nose with eye pads and tape: the overlap without the view (the
// CT's alone, as before session 13) counts the skin behind them as uncovered.
TEST(FreeSpace, NasalTubeAndEyePadsHideTheFaceTheyCover) {
  const auto& s = test::sample_model();
  const auto& ct = test::prepared_ct();
  test::Dress d{0, 0, 0, 500};
  d.tube = true;
  d.tape = true;
  d.eye_pads = true;
  SimulateOptions so = test::dressed(d, 41);
  so.tube_from = TubeFrom::kNostril;
  so.tube_side = TubeSide::kUp;
  so.frames = 10;
  const Simulation sim = simulate(ct.skin, so);
  const Registration r = register_frames(s.model, sim.frames, s.detector);
  const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
  const Evidence ct_alone = evidence_at(s.model, r, r.fine, sim.frames.front().camera, CameraView{});
  const Evidence& e = r.evidence;
  std::printf("nasal tube + pads + tape: %s, max TRE %.2f mm, overlap %.3f (CT alone %.3f), hidden %zu, tested %zu, free %.4f\n",
              r.ok ? "ok" : r.reason.c_str(), tre.max_mm, e.overlap, ct_alone.overlap, e.overlap_hidden, e.overlap_points,
              e.free_space_fraction);
  EXPECT_TRUE(r.ok) << r.reason;
  EXPECT_LT(tre.max_mm, 1.0);
  // 0.493 when written: refused by `overlap` before session 13; 0.505 with the edge band's mixed
  // pixels (session 14): at the limit either way.
  EXPECT_LT(ct_alone.overlap, 0.55);
  EXPECT_EQ(ct_alone.overlap_hidden, 0u);
  EXPECT_EQ(ct_alone.overlap_points, e.overlap_points + e.overlap_hidden);  // the view only moves points out
  EXPECT_EQ(ct_alone.overlap_covered, e.overlap_covered);
  EXPECT_GT(e.overlap, ct_alone.overlap + 0.1);
  EXPECT_GT(e.overlap, 0.8);  // 0.833
  EXPECT_LT(e.free_space_fraction, 0.01);
}

// One frame of a bare face, mildly turned: the fitted pose has no free space; the same pose moved
// 10 mm sideways, up or toward the camera puts skin where the camera sees past it (`free_space`).
TEST(FreeSpace, AWrongPoseSeesThroughTheSkin) {
  const auto& s = test::sample_model();
  const auto& ct = test::prepared_ct();
  SimulateOptions so = test::dressed(test::Dress{10, 5, 0, 500}, 43);
  const Simulation sim = simulate(ct.skin, so);
  const Registration r = register_frames(s.model, sim.frames, s.detector);
  ASSERT_TRUE(r.ok) << r.reason;
  const Capture& cap = sim.frames.front();
  const CameraView view{&cap, nullptr, nullptr};
  const Evidence genuine = evidence_at(s.model, r, r.fine, cap.camera, view);
  std::printf("genuine: overlap %.3f free %.4f (%zu of %zu)\n", genuine.overlap, genuine.free_space_fraction, genuine.free_space_violations,
              genuine.overlap_points);
  EXPECT_LT(genuine.free_space_fraction, 0.01);
  EXPECT_TRUE(verdict_checks(genuine).back().pass);
  for (const Vec3& shift : {Vec3(10, 0, 0), Vec3(0, 10, 0), Vec3(0, 0, -10)}) {
    FineResult moved = r.fine;
    moved.ct_to_camera.pretranslate(shift);
    const Evidence wrong = evidence_at(s.model, r, moved, cap.camera, view);
    std::printf("moved (%.0f, %.0f, %.0f) mm: overlap %.3f free %.4f (%zu of %zu)\n", shift.x(), shift.y(), shift.z(), wrong.overlap,
                wrong.free_space_fraction, wrong.free_space_violations, wrong.overlap_points);
    EXPECT_GT(wrong.free_space_fraction, 0.1) << shift.transpose();  // 0.289, 0.135, 0.959 when written
    const RuleCheck free_space = verdict_checks(wrong).back();       // the rule the fraction refuses by
    EXPECT_EQ(free_space.rule, "free_space");
    EXPECT_FALSE(free_space.pass) << shift.transpose();
  }
}

}  // namespace
}  // namespace facereg
