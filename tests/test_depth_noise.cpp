// The depth noise measured from the capture alone (capture/depth_noise.hpp) against the noise the
// simulator put in: 1x and 2x the D415 model, several poses and distances, with and without the
// operating room's occluders. The window size was chosen on noise-free captures (seed 3: the face's
// own relief against the window); these seeds (4101+) only checked it.
#include <gtest/gtest.h>

#include <cstdio>
#include <utility>

#include "facereg/capture/depth_noise.hpp"
#include "facereg/capture/occluders.hpp"
#include "facereg/coarse/surface_search.hpp"
#include "facereg/evaluate/evaluate.hpp"
#include "facereg/face/ct_face.hpp"
#include "facereg/pipeline/load_capture.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/verdict/verdict.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

const Mesh& sample_skin() { return test::prepared_ct().skin; }

// The measured scale against the simulator's (the datasheet coefficient times --noise).
double measured_scale(const Capture& c) {
  const DepthNoiseEstimate e = estimate_depth_noise(c);
  EXPECT_TRUE(e.ok);
  EXPECT_GT(e.windows, 50);
  std::printf("  correlation %.2f px (assumed %.2f), white share %.2f, absorbed %.3f\n", e.correlation_sigma_px,
              e.assumed_correlation_sigma_px, e.white_share, e.absorbed);
  NoiseModel datasheet;  // at the capture's depth mode (848x480 nearer than 1280x720's Min-Z)
  if (c.depth_focal_px > 0) datasheet.focal_px = c.depth_focal_px;
  return e.coefficient / datasheet.datasheet_coefficient();
}

TEST(DepthNoise, FlatTargetGivesTheSimulatedSigma) {
  for (const double distance : {400.0, 650.0}) {
    SimulateOptions o;
    // 0.1 mm units: a fronto-parallel plane at a whole number of millimetres would round most of
    // the 1 mm-unit noise away (no dither from the surface), unlike any face.
    o.depth_scale = 0.0001;
    o.distance_mm = distance;
    choose_user_depth_mode(o);
    o.seed = 4101;
    for (const double k : {1.0, 2.0}) {
      o.noise = k;
      const double s = measured_scale(simulate(flat_target_mesh(), o).frames[0]);
      std::printf("flat %.0f mm noise %.0fx: measured %.3fx\n", distance, k, s);
      EXPECT_NEAR(s / k, 1.0, 0.1) << distance << " mm, " << k << "x";
    }
  }
}

TEST(DepthNoise, FaceCapturesGiveTheSimulatedSigmaWithinTwentyPercent) {
  struct Case {
    double yaw, pitch, roll, distance;
    bool occluded;
  };
  const Case cases[] = {{0, 0, 0, 500, false}, {30, 0, 0, 650, false},  {-25, 15, 0, 420, false},
                        {0, 10, 0, 550, true}, {-40, 0, 20, 600, true}, {35, -15, 0, 700, true}};
  uint64_t seed = 4200;
  for (const Case& c : cases)
    for (const double k : {1.0, 2.0}) {
      SimulateOptions o;
      o.yaw_deg = c.yaw;
      o.pitch_deg = c.pitch;
      o.roll_deg = c.roll;
      o.distance_mm = c.distance;
      choose_user_depth_mode(o);
      o.noise = k;
      o.seed = ++seed;
      o.tube = o.tape = o.eye_pads = c.occluded;
      if (c.occluded) o.drape = DrapeEdge::kChin;
      const double s = measured_scale(simulate(sample_skin(), o).frames[0]);
      std::printf("yaw %+.0f pitch %+.0f roll %+.0f %.0f mm%s noise %.0fx: measured %.3fx\n", c.yaw, c.pitch, c.roll, c.distance,
                  c.occluded ? " occluded" : "", k, s);
      EXPECT_NEAR(s / k, 1.0, 0.2) << "yaw " << c.yaw << " pitch " << c.pitch << " " << c.distance << " mm, " << k << "x";
    }
}

// Issue 8 (variation study, seed 2 row 23): the correction for the noise a window absorbs assumed
// the 7 px stereo window, so a 4 px unit read 1.6x its noise. The width is now read off the
// residuals: at 4, 7 and 12 px (and 7 px at 1280x720, 1.5x the colour pixels) within 20 % of the
// simulator's, and the noise at 4 px within 20 % of the simulated sigma.
TEST(DepthNoise, MeasuresTheNoiseCorrelationWidth) {
  struct Case {
    double window_px;
    int width, height;
    test::Dress dress;
  };
  uint64_t seed = 4500;
  for (const Case& c :
       {Case{4, 640, 480, {10, 0, 0, 600, 1}}, Case{4, 640, 480, {-25, 0, 0, 600, 2}}, Case{7, 640, 480, {20, 0, 0, 600, 1}},
        Case{12, 640, 480, {0, 0, 0, 600, 1}}, Case{12, 640, 480, {-30, 0, 0, 600, 2}}, Case{7, 1280, 720, {15, 0, 0, 600, 1}}}) {
    SimulateOptions o = test::dressed(c.dress, ++seed);
    o.stereo_window_px = c.window_px;
    o.width = c.width;
    o.height = c.height;
    const Capture cap = simulate(sample_skin(), o).frames[0];
    const DepthNoiseEstimate e = estimate_depth_noise(cap);
    const double truth = c.window_px / 2.355 * cap.camera.fx / o.depth_focal_px;
    const double scale = e.coefficient / NoiseModel{}.datasheet_coefficient();
    std::printf("window %.0f px %dx%d %s: correlation %.2f px (simulated %.2f, %d windows, white %.2f), noise %.3fx\n", c.window_px,
                c.width, c.height, test::describe(c.dress).c_str(), e.correlation_sigma_px, truth, e.correlation_windows, e.white_share,
                scale);
    ASSERT_TRUE(e.ok);
    EXPECT_NEAR(e.correlation_sigma_px / truth, 1.0, 0.2) << c.window_px << " px, " << c.width;
    if (c.window_px == 4) {
      EXPECT_NEAR(scale / c.dress.noise, 1.0, 0.2) << "4 px, noise " << c.dress.noise;
    }
  }
}

// Issue 8 (session 8): on intubated, taped 7 px captures the windows on the tube, the hose and
// across the tape's edges hold shape a quadric does not follow; weighed by their variance they
// dominated the pooled residual ACF, which falls off faster there than the noise's: 0.5-0.75 x the
// simulated width, read as a narrower unit (genuine captures refused by cell_chi2). Read on the
// windows whose variance is within DepthNoiseOptions::max_variance_ratio of the median, the width stays
// within the tolerance of the simulated 7 px, so the assumed width is used. Poses and seeds are
// not the envelope captures the diagnosis was made on.
TEST(DepthNoise, TapedIntubatedCapturesReadTheSevenPixelWidth) {
  struct Case {
    test::Dress dress;
    TubeSide side;
  };
  const Case cases[] = {
      {{30, -10, 0, 540, 1, DrapeEdge::kNone, true, true}, TubeSide::kChest},
      {{-20, -20, 0, 560, 1, DrapeEdge::kNone, true, true}, TubeSide::kLeft},
      {{-50, -25, 20, 540, 1, DrapeEdge::kNone, true, false}, TubeSide::kLeft},
      {{-10, -5, 20, 640, 1, DrapeEdge::kChin, true, true}, TubeSide::kChest},
      {{15, 10, -20, 500, 2, DrapeEdge::kNone, true, true}, TubeSide::kRight},
  };
  uint64_t seed = 4600;
  for (const Case& c : cases) {
    SimulateOptions o = test::dressed(c.dress, ++seed);
    o.tube_side = c.side;
    const Capture cap = simulate(sample_skin(), o).frames[0];
    const DepthNoiseEstimate e = estimate_depth_noise(cap);
    const double truth = o.stereo_window_px / 2.355 * cap.camera.fx / o.depth_focal_px;
    const double scale = e.coefficient / NoiseModel{}.datasheet_coefficient();
    std::printf("%s tube %s: correlation %.2f px (simulated %.2f, %d windows), used %.2f, noise %.3fx\n", test::describe(c.dress).c_str(),
                to_string(c.side), e.correlation_sigma_px, truth, e.correlation_windows, e.used_correlation_sigma_px, scale);
    ASSERT_TRUE(e.ok);
    EXPECT_NEAR(e.correlation_sigma_px / truth, 1.0, 0.2) << test::describe(c.dress);
    EXPECT_DOUBLE_EQ(e.used_correlation_sigma_px, e.assumed_correlation_sigma_px) << test::describe(c.dress);
    EXPECT_NEAR(scale / c.dress.noise, 1.0, 0.25) << test::describe(c.dress);
  }
}

TEST(DepthNoise, NoiseModelTakesTheMeasuredScaleBeyondItsBiasAndCapped) {
  NoiseModel m;
  m.model_sigma_mm = 0;  // no skin relief to take out: the scale is the coefficient's ratio
  const double c = m.datasheet_coefficient();
  m.set_measured(2.0 * c, 500);
  EXPECT_DOUBLE_EQ(m.scale, 2.0);
  EXPECT_NEAR(m.sigma_z_mm(500), 2 * 500.0 * 500.0 * c, 1e-12);
  m.set_measured(1.2 * c, 500);  // within the estimator's bias on datasheet-noise faces
  EXPECT_DOUBLE_EQ(m.scale, 1.0);
  EXPECT_DOUBLE_EQ(m.measured_scale, 1.2);
  m.set_measured(0.7 * c, 500);  // below the datasheet: its best case
  EXPECT_DOUBLE_EQ(m.scale, 1.0);
  m.set_measured(5.0 * c, 500);
  EXPECT_DOUBLE_EQ(m.scale, NoiseModel::kMaxScale);
  m.set_measured(0, 500);  // no estimate
  EXPECT_DOUBLE_EQ(m.scale, 1.0);
  EXPECT_DOUBLE_EQ(m.measured_scale, 0);
  // The skin's relief (model_sigma_mm) comes out in quadrature: 0.15 mm at 500 mm is 0.41 of
  // the datasheet sigma (0.362 mm).
  NoiseModel r;
  const double sigma = r.datasheet_coefficient() * 500 * 500;
  r.set_measured(std::hypot(2 * sigma, 0.15) / (500.0 * 500.0), 500);
  EXPECT_NEAR(r.scale, 2.0, 1e-9);
}

// Issue 8: captures at twice the datasheet noise were refused by noise_ratio where the pose was
// right. Measured, the noise model follows the capture: they register (intubated too), and the
// datasheet-only pipeline still refuses them by noise_ratio. Registered as `register` does by
// default, from a burst of ten still frames: since `precision` counts a 0.25 mm skin offset
// (session 11) one frame of the yaw 20 deg face at 550 mm reads 0.71 mm against the 0.67 limit
// (max TRE 0.27 mm).
TEST(DepthNoise, TwiceTheDatasheetNoiseRegistersWhereThePoseIsRight) {
  const auto& ct = test::prepared_ct();
  const FaceDetector detector;
  const CtModel model = make_ct_model(ct.skin, find_ct_face(ct.skin, detector).landmarks);
  struct Case {
    double yaw, pitch, distance;
    bool tube;
  };
  uint64_t seed = 4400;
  int datasheet_refused = 0;
  for (const Case& c : {Case{0, 0, 500, true}, Case{20, 5, 550, false}, Case{-15, 0, 450, true}}) {
    SimulateOptions o;
    o.yaw_deg = c.yaw;
    o.pitch_deg = c.pitch;
    o.distance_mm = c.distance;
    o.tube = c.tube;
    o.noise = 2;
    o.seed = ++seed;
    o.frames = kDefaultStillFrames;
    const Simulation sim = simulate(ct.skin, o);
    const Registration r = register_frames(model, sim.frames, detector);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
    std::printf("yaw %+.0f pitch %+.0f %.0f mm%s, 2x noise: ok=%d (%s) scale %.2f (measured %.2f) noise ratio %.2f, TRE max %.2f mm\n",
                c.yaw, c.pitch, c.distance, c.tube ? " tube" : "", r.ok, r.reason.c_str(), r.noise.scale, r.noise.measured_scale,
                r.evidence.noise_ratio, tre.max_mm);
    EXPECT_TRUE(r.ok) << r.reason;
    EXPECT_NEAR(r.noise.scale, 2.0, 0.4);
    EXPECT_LT(tre.max_mm, 1.0);
    RegisterOptions datasheet;
    datasheet.measure_noise = false;
    datasheet.surface_search = false;
    const Registration d = register_capture(model, sim.frames[0], detector, datasheet);  // one frame of it
    datasheet_refused += !d.ok && d.rule == "noise_ratio";
  }
  EXPECT_EQ(datasheet_refused, 3) << "the datasheet's sigma refuses these captures";
}

// Issue 8 (session 14): the estimate read the band within 200 mm of the nearest 2 % of the depths;
// an intubated face near the camera recorded without Min-Z (as before session 13; a unit whose
// Min-Z lies nearer) puts the hose, ~170 mm in front of the face, in that band, and its windows
// read 3-6x the noise (envelope seed 1 capture 28, 6.0x). Read as register_capture reads it
// (measure_capture_noise: find_occluders' pixels out, the band from the head's nearest broad front)
// the same kind of capture reads its simulated noise within 20 % at 1x and 2x, as a single frame
// and through register_frames' fusion (the first frame read on the same pixels). Not the envelope's
// capture: its pose nearby, other seeds; no noise texture, so the truth is the nominal scale.
TEST(DepthNoise, AHoseNearTheCameraIsNotReadAsNoise) {
  const auto& ct = test::prepared_ct();
  const FaceDetector detector;
  const CtModel model = make_ct_model(ct.skin, find_ct_face(ct.skin, detector).landmarks);
  // Seeds whose drawn tube bend brings the hose up toward the lens (a third of seeds 4700-4759 at
  // this pose read 4-7x on the nearest 2 % band).
  for (const auto& [k, seed] : {std::pair{1.0, 4703}, std::pair{2.0, 4709}}) {
    SimulateOptions o = test::dressed({10, -25, -20, 430, k, DrapeEdge::kNone, true}, seed);
    o.tube_side = TubeSide::kChest;
    o.clip_min_z = false;
    o.depth_mode = DepthMode{1280, 720};
    o.frames = 3;
    const Simulation sim = simulate(ct.skin, o);
    const Capture& first = sim.frames[0];
    NoiseModel datasheet;
    datasheet.focal_px = first.depth_focal_px;
    const double plain = estimate_depth_noise(first).coefficient / datasheet.datasheet_coefficient();
    const Image<uint8_t> occluders = find_occluders(first);
    const DepthNoiseEstimate e = measure_capture_noise(first, occluders, head_front_z(depth_points(first, &occluders)));
    ASSERT_TRUE(e.ok);
    const double scale = e.coefficient / datasheet.datasheet_coefficient();
    RegisterOptions given;
    given.given_pose = sim.scene.pose.ct_to_camera;
    const Registration r = register_frames(model, sim.frames, detector, given);
    std::printf("%s, hose near the camera: nearest 2 %% band %.2fx, on the head %.2fx (%d windows); 3 frames fused: measured scale %.2f\n",
                test::describe({10, -25, -20, 430, k}).c_str(), plain, scale, e.windows, r.noise.measured_scale);
    EXPECT_GT(plain / k, 1.5) << "the hose lies in the nearest-2 % band (the case this guards)";
    EXPECT_NEAR(scale / k, 1.0, 0.2) << k << "x";
    EXPECT_NEAR(r.noise.measured_scale / k, 1.0, 0.2) << k << "x, fused";
  }
}

}  // namespace
}  // namespace facereg
