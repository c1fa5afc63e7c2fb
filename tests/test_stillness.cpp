// Which frames of a recording `register` fuses by default (issue 8): StillnessCheck against the
// simulator's still frames (noise only, half of it repeating) and its moving heads (simulate
// --motion, docs/tracking.md), and load_still_capture on a recording whose head moves.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "facereg/capture/stillness.hpp"
#include "facereg/evaluate/evaluate.hpp"
#include "facereg/pipeline/load_capture.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/motion.hpp"
#include "facereg/simulate/simulate.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

// RMS displacement of the TRE targets (inside the head) from frame 0's truth to frame k's.
double true_motion_mm(const Rigid& first, const Rigid& frame) {
  const auto& targets = test::prepared_ct().tre_targets;
  double sum = 0;
  for (const Vec3& t : targets) sum += (frame * t - first * t).squaredNorm();
  return std::sqrt(sum / targets.size());
}

// Noise alone is not motion: the quiet near face and the far, turned 2x face with a tube (its
// fitted "motion" between still frames reads 0.3-0.6 mm: the noise term of the limit) stay still.
TEST(Stillness, StillFramesReadStillAtTwiceTheNoise) {
  const Mesh& skin = test::prepared_ct().skin;
  uint64_t seed = 9501;
  for (const auto& d : {test::Dress{0, 0, 0, 450, 1.0}, test::Dress{40, 10, 0, 700, 2.0, DrapeEdge::kNone, true}}) {
    SimulateOptions so = test::dressed(d, seed++);
    so.frames = 6;
    const Simulation sim = simulate(skin, so);
    const StillnessCheck check(sim.frames[0]);
    EXPECT_GT(check.samples(), 3000u) << test::describe(d);
    for (size_t f = 1; f < sim.frames.size(); ++f) {
      const FrameMotion m = check.check(sim.frames[f]);
      std::printf("%s frame %zu: motion %.3f mm RMS, noise %.3f mm, limit %.3f mm\n", test::describe(d).c_str(), f, m.motion_rms_mm,
                  m.noise_mm, m.limit_mm);
      EXPECT_TRUE(m.still) << test::describe(d) << " frame " << f << ": " << m.why;
      EXPECT_EQ(m.jumped_share, 0.0);
    }
  }
}

// The drift (3 mm/s, 2 deg/s) is caught before the head has moved 0.7 mm (the fused
// frames then lie within 0.5 mm of frame 0), a 20 mm / 10 deg jump at its frame.
TEST(Stillness, DriftAndJumpAreCaught) {
  const Mesh& skin = test::prepared_ct().skin;
  const SimulateOptions so = test::dressed({10, 0, 0, 550, 1.0}, 9601);
  for (const char* spec : {"drift=3,2", "jump=3"}) {
    const MotionSpec motion = parse_motion_spec(spec);
    const MovingFrame first = simulate_moving_frame(skin, nullptr, so, motion, 0);
    const StillnessCheck check(first.capture);
    int stop = -1;
    double fused_truth_mm = 0;
    for (int f = 1; f < 10 && stop < 0; ++f) {
      const MovingFrame m = simulate_moving_frame(skin, nullptr, so, motion, f);
      const FrameMotion r = check.check(m.capture);
      const double truth = true_motion_mm(first.ct_to_camera, m.ct_to_camera);
      std::printf("%s frame %d: truth %.3f mm, motion %.3f mm RMS (limit %.3f), jumped %.2f %s\n", spec, f, truth, r.motion_rms_mm,
                  r.limit_mm, r.jumped_share, r.why.c_str());
      if (!r.still)
        stop = f;
      else
        fused_truth_mm = truth;
    }
    if (std::string(spec) == "jump=3") {
      EXPECT_EQ(stop, 3);
    } else {
      EXPECT_GT(stop, 0);
      EXPECT_LT(fused_truth_mm, 0.7);
    }
  }
}

// A recording whose head jumps at frame 4: the default load fuses frames 0-3 and says why it
// stopped; the registration of the fusion is within 1 mm of frame 0's truth. The same recording
// cut to its still part fuses all of it.
TEST(Stillness, RecordingIsNotFusedAcrossAMotion) {
  const auto& ct = test::prepared_ct();
  const test::SampleModel& s = test::sample_model();
  const SimulateOptions so = test::dressed({-15, 5, 0, 520, 1.0}, 9611);
  const MotionSpec motion = parse_motion_spec("jump=4");
  const std::string moving = test::scratch_dir("moving"), still = test::scratch_dir("still");
  Rigid truth = Rigid::Identity();
  for (int f = 0; f < 7; ++f) {
    const MovingFrame m = simulate_moving_frame(ct.skin, nullptr, so, motion, f);
    if (f == 0) truth = m.ct_to_camera;
    write_capture(moving, m.capture, f);
    if (f < 4) write_capture(still, m.capture, f);
  }
  const LoadedCapture loaded = load_still_capture(moving);
  std::printf("moving: %d of %d frames fused (%s: %s)\n", loaded.frames_fused, loaded.frames_available, loaded.fusion_stop.c_str(),
              loaded.fusion_stop_detail.c_str());
  EXPECT_EQ(loaded.frames_available, 7);
  EXPECT_EQ(loaded.frames_fused, 4);
  EXPECT_EQ(loaded.fusion_stop, "motion");
  EXPECT_NE(loaded.fusion_stop_detail.find("frame 4"), std::string::npos) << loaded.fusion_stop_detail;
  ASSERT_EQ(loaded.motion.size(), 4u);
  EXPECT_FALSE(loaded.motion.back().still);
  const Registration r = register_fused(s.model, loaded.capture, loaded.frames_fused, loaded.single, s.detector);
  ASSERT_TRUE(r.ok) << r.reason;
  const TreStats t = compute_tre(ct.tre_targets, r.ct_to_camera, truth);
  std::printf("registered from the still part: max TRE %.3f mm\n", t.max_mm);
  EXPECT_LT(t.max_mm, 1.0);

  const LoadedCapture whole = load_still_capture(still);
  EXPECT_EQ(whole.frames_fused, 4);
  EXPECT_EQ(whole.fusion_stop, "capture");
  const LoadedCapture capped = load_still_capture(still, 2);
  EXPECT_EQ(capped.frames_fused, 2);
  EXPECT_EQ(capped.fusion_stop, "default");
}

}  // namespace
}  // namespace facereg
