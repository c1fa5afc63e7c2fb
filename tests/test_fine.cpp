// Fine stage on synthetic depth views of the sample CT skin: a known pose, D415 noise and
// quantisation, a perturbed start -> the pose is recovered to well under the sensor noise.
#include <gtest/gtest.h>

#include <chrono>

#include "facereg/evaluate/evaluate.hpp"
#include "facereg/fine/fine.hpp"
#include "facereg/pipeline/register.hpp"
#include "model_fixture.hpp"
#include "reg_fixture.hpp"
#include "sim_options.hpp"

namespace facereg {
namespace {

const FineTarget& face_target() {
  static const FineTarget t = make_fine_target(test::ct_face_cloud());
  return t;
}

std::vector<Vec3> face_points(const Rigid& truth, const test::SynthOptions& o) { return test::camera_face_points(truth, o); }

// `t` turned by `deg` about `axis` through the CT point `pivot`, then shifted (camera mm).
Rigid perturb(const Rigid& t, const Vec3& pivot, double deg, const Vec3& axis, const Vec3& shift_mm) {
  Rigid d = Rigid::Identity();
  d.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  const Vec3 c = t * pivot;
  d.translation() = c - d.linear() * c + shift_mm;
  return d * t;
}

struct Case {
  double distance, yaw, pitch, unit_mm;
};

TEST(Fine, RecoversKnownPoseUnderD415Noise) {
  const auto& ct = test::prepared_ct();
  const FineTarget& target = face_target();
  for (const Case c : {Case{500, 0, 0, 1.0}, Case{400, 30, 0, 0.1}, Case{700, -30, 10, 1.0}, Case{600, 0, -10, 0.1}}) {
    const Rigid truth = test::facing_pose(ct.head_centre, c.distance + 90.0, c.yaw, c.pitch);
    test::SynthOptions so;
    so.depth_unit_mm = c.unit_mm;
    const auto pts = face_points(truth, so);
    FineOptions fo;
    fo.noise_sigma_mm = std::hypot(c.distance * c.distance * 0.08 / (1004.7 * 55.0), c.unit_mm / std::sqrt(12.0));
    const Rigid start = perturb(truth, ct.nose_tip, 4.0, Vec3(1, 2, 0.5), Vec3(3, -4, 5));
    const auto t0 = std::chrono::steady_clock::now();
    const FineResult r = fine_register(target, pts, start, fo);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const TreStats tre = compute_tre(ct.tre_targets, r.ct_to_camera, truth);
    const TreStats tre0 = compute_tre(ct.tre_targets, start, truth);
    std::printf(
        "d=%.0f yaw=%.0f pitch=%.0f unit=%.1f: %zu pts, %d it (%s), inl %.3f rmse %.3f, TRE start %.2f -> mean %.3f max %.3f, %.1f ms\n",
        c.distance, c.yaw, c.pitch, c.unit_mm, pts.size(), r.iterations, r.convergence.c_str(), r.inlier_fraction, r.inlier_rmse_mm,
        tre0.mean_mm, tre.mean_mm, tre.max_mm, ms);
    EXPECT_TRUE(r.converged);
    EXPECT_LT(tre.max_mm, 0.3);
    EXPECT_GT(r.inlier_fraction, 0.9);
  }
}

// Far (660-700 mm) turned intubated faces at twice the D415 noise, the envelope's noisiest kind:
// near the optimum the matches can cycle between two or three sets (the nearest neighbours of a
// few dozen points flipping, or one point at the bound's edge going in and out), and fine, which
// then never met its tolerance, ran out of iterations -- the verdict refused the fit as not
// converged. 4 of 80 such captures cycled (seeds 8101-8180 over these four turns); with session 14's
// edge band (mixed pixels at the outline and the tube) 14 of 160 (the same seeds at the two turns
// below; 8109, 8154 and 8170 no longer cycle, 8113, 8116 and 8127 do); three of them,
// fine from the true pose on the pipeline's own face points: without settling (settle_max_step_se
// 0, the fine of session 7) not converged; with it converged, within 1 mm of the truth and within
// about the cycle's own amplitude (0.1 mm at the TRE targets) of where it cycled, and judged by
// the verdict on its evidence, not by `converged`.
TEST(Fine, SettlesMatchesThatCycle) {
  const auto& s = test::sample_model();
  const auto& ct = test::prepared_ct();
  struct Cycling {
    test::Dress dress;
    uint64_t seed;
  };
  for (const Cycling& c :
       {Cycling{{-25, -15, -20, 690, 2.0}, 8113}, Cycling{{30, 20, 0, 670, 2.0}, 8116}, Cycling{{30, 20, 0, 670, 2.0}, 8127}}) {
    test::Dress d = c.dress;
    d.tube = true;
    const Simulation sim = simulate(ct.skin, test::dressed(d, c.seed));
    const Rigid& truth = sim.scene.pose.ct_to_camera;
    RegisterOptions ro;
    ro.given_pose = truth;
    const Registration r = register_capture(s.model, sim.frames[0], s.detector, ro);
    FineOptions fo = fine_options_for(ro.fine, r.noise, r.face_points);
    fo.settle_max_step_se = 0;
    const FineResult cycling = fine_register(s.model.target, r.face_points, truth, fo);
    const TreStats tre = compute_tre(ct.tre_targets, r.fine.ct_to_camera, truth);
    const TreStats moved = compute_tre(ct.tre_targets, r.fine.ct_to_camera, cycling.ct_to_camera);
    std::printf("%s seed %llu: %d it (%s%s), max TRE %.2f mm (%.3f mm from the cycle), verdict %s; unsettled: %d it (%s)\n",
                test::describe(d).c_str(), static_cast<unsigned long long>(c.seed), r.fine.iterations, r.fine.convergence.c_str(),
                r.fine.settled ? ", settled" : "", tre.max_mm, moved.max_mm, r.ok ? "ok" : r.rule.c_str(), cycling.iterations,
                cycling.convergence.c_str());
    EXPECT_FALSE(cycling.converged) << c.seed;
    EXPECT_TRUE(r.fine.converged) << c.seed;
    EXPECT_TRUE(r.fine.settled) << c.seed;
    EXPECT_LT(r.fine.iterations, 30) << c.seed;
    EXPECT_LT(tre.max_mm, 1.0) << c.seed;
    EXPECT_LT(moved.max_mm, 0.2) << c.seed;
    EXPECT_NE(r.rule, "converged") << c.seed;
    EXPECT_GT(r.evidence.tre_spread_mm, 0.0) << c.seed;  // the jackknife ran: it runs on converged fits only
  }
}

}  // namespace
}  // namespace facereg
