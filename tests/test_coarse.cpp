// Coarse stage: closed-form rigid fit of landmark pairs with outlier rejection; the head the
// landmark-free search works on.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "facereg/coarse/coarse.hpp"
#include "facereg/coarse/surface_search.hpp"

namespace facereg {
namespace {

// 21 points laid out like dlib 27..47 on an adult face (LPS mm, anterior = -y): bridge, nose
// base, two eyes.
Landmarks3D face_like() {
  Landmarks3D l;
  const double pts[21][3] = {{0, -85, 70},   {0, -88, 60},  {0, -98, 50},   {0, -110, 39},  {-12, -98, 28}, {-6, -88, 26},  {0, -108, 26},
                             {6, -88, 27},   {12, -96, 28}, {-37, -65, 66}, {-30, -71, 71}, {-22, -72, 71}, {-15, -69, 65}, {-22, -70, 62},
                             {-31, -70, 62}, {19, -70, 64}, {25, -72, 69},  {34, -72, 69},  {42, -69, 64},  {35, -71, 60},  {26, -70, 61}};
  for (int i = 0; i < 21; ++i) {
    l.points[27 + i] = Vec3(pts[i][0], pts[i][1], pts[i][2]);
    l.valid[27 + i] = true;
  }
  return l;
}

Rigid some_pose() {
  Rigid t = Rigid::Identity();
  t.linear() = (Eigen::AngleAxisd(0.4, Vec3(0.2, 1, 0.1).normalized()) * Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX())).toRotationMatrix();
  t.translation() = Vec3(10, -20, 600);
  return t;
}

TEST(Coarse, ExactPairsGiveTheExactPose) {
  const Landmarks3D ct = face_like();
  const Rigid t = some_pose();
  Landmarks3D cam = ct;
  for (int i = 27; i <= 47; ++i) cam.points[i] = t * ct.points[i];
  const CoarseResult r = coarse_register(ct, cam);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_EQ(r.inlier_ids.size(), 21u);
  EXPECT_LT((r.ct_to_camera.matrix() - t.matrix()).norm(), 1e-6);
  EXPECT_LT(r.rms_mm, 1e-6);
}

TEST(Coarse, OutlierPairsAreRejected) {
  const Landmarks3D ct = face_like();
  const Rigid t = some_pose();
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 2.0);  // dlib-like scatter per axis
  Landmarks3D cam = ct;
  for (int i = 27; i <= 47; ++i) cam.points[i] = t * ct.points[i] + Vec3(noise(rng), noise(rng), noise(rng));
  // Four pairs badly wrong (an eye corner on the nose, a lift onto a tube...).
  const int bad[4] = {29, 33, 38, 45};
  const Vec3 offsets[4] = {{25, 0, 0}, {0, -30, 5}, {0, 0, 40}, {-20, 20, 0}};
  for (int k = 0; k < 4; ++k) cam.points[bad[k]] += offsets[k];
  const CoarseResult r = coarse_register(ct, cam);
  ASSERT_TRUE(r.ok) << r.reason;
  for (int b : bad) EXPECT_EQ(std::count(r.inlier_ids.begin(), r.inlier_ids.end(), b), 0) << b;
  EXPECT_GE(r.inlier_ids.size(), 15u);
  EXPECT_LT(rotation_angle_deg(r.ct_to_camera.linear() * t.linear().transpose()), 3.0);
  EXPECT_LT((r.ct_to_camera * ct.points[30] - t * ct.points[30]).norm(), 3.0);
  // Without rejection the same pairs would be off by far more.
  CoarseOptions all;
  all.inlier_threshold_mm = 1e6;
  const CoarseResult naive = coarse_register(ct, cam, all);
  EXPECT_GT((naive.ct_to_camera * ct.points[30] - t * ct.points[30]).norm(), (r.ct_to_camera * ct.points[30] - t * ct.points[30]).norm());
}

TEST(Coarse, TooFewOrCollinearPairsRefuse) {
  const Landmarks3D ct = face_like();
  Landmarks3D cam = ct;
  for (int i = 32; i <= 47; ++i) cam.valid[i] = false;  // only the bridge 27..31 left
  CoarseResult r = coarse_register(ct, cam);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("only 5"), std::string::npos) << r.reason;
  // The bridge 27..30 plus a point on its line: collinear.
  CoarseOptions o;
  o.min_inliers = 4;
  Landmarks3D line = ct;
  for (int i = 31; i <= 47; ++i) line.valid[i] = false;
  r = coarse_register(line, line, o);
  EXPECT_FALSE(r.ok);
}

// A camera's view (fx 600, every 2nd pixel of 640 x 480) of a wall at 900 mm, a face-sized dome
// (140 x 180 mm, 30 mm of relief, its nearest at 450 mm) and, optionally, a 22 mm hose standing
// straight up at 250 mm in front of it -- the envelope's intubated captures whose hose rises toward
// the lens. The head is cut 200 mm behind its nearest front: behind the face with or without the
// hose. (The fronts' cells were sized at the median depth, the wall's, where the hose spans more
// cells than a 22 mm thing should: it stood as the front, the cut at 450 mm took no face, and
// the search fitted the CT to the hose and the wall.)
TEST(SurfaceSearch, HeadIsCutBehindTheFaceNotBehindAHoseInFrontOfIt) {
  for (const bool hose : {false, true}) {
    std::vector<Vec3> pts;
    size_t face = 0;
    for (int v = 0; v < 480; v += 2)
      for (int u = 0; u < 640; u += 2) {
        const Vec3 ray((u - 320) / 600.0, (v - 240) / 600.0, 1.0);
        double z = 900;
        const double fx = ray.x() * 450 / 70, fy = ray.y() * 450 / 90;  // the dome's footprint at 450 mm
        const bool on_face = fx * fx + fy * fy < 1;
        if (on_face) z = 450 + 30 * (fx * fx + fy * fy);
        const bool on_hose = hose && std::abs(ray.x() * 250 - 40) < 11 && ray.y() > -0.2;
        if (on_hose) z = 250;
        face += on_face && !on_hose;
        pts.push_back(ray * z);
      }
    const std::vector<Vec3> head = head_points(pts, 200);
    const auto count = [&](double z0, double z1) {
      return std::count_if(head.begin(), head.end(), [&](const Vec3& p) { return p.z() >= z0 && p.z() <= z1; });
    };
    EXPECT_EQ(static_cast<size_t>(count(449, 481)), face) << "hose " << hose;  // all of the face
    EXPECT_EQ(count(899, 901), 0) << "hose " << hose;                          // none of the wall
  }
}

}  // namespace
}  // namespace facereg
