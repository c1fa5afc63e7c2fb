// Issue 15: heads that are not a CT in HU. The T1 of ../shared/data gives a skin and a face with
// plausible landmarks, and so do variations of it the level and landmark steps were not tuned
// on (Rician noise, a bias field, 1 mm and 2 mm grids); a defaced copy is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ct_sample.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/select.hpp"
#include "mri_sample.hpp"
#include "test_support.hpp"

namespace facereg::test {
namespace {

// Inner (39-42) and outer (36-45) eye corners, mm.
double inner_eyes(const Landmarks3D& lm) { return (lm.points[39] - lm.points[42]).norm(); }
double outer_eyes(const Landmarks3D& lm) { return (lm.points[36] - lm.points[45]).norm(); }

// Registration landmarks 27-47 found, eye corners at anatomical distances.
void expect_plausible_face(const PreparedHead& h, const std::string& what) {
  const Landmarks3D& lm = h.face.landmarks;
  // Found: on the skin, or reported on the field's cut (the nose tip touches the front edge;
  // on coarser or finer grids it may fall within 1.5 voxels of it).
  int at_edge = 0;
  for (int i = kRegistrationFirst; i <= kRegistrationLast; ++i) {
    at_edge += h.places[i] == LandmarkPlace::at_field_edge;
    EXPECT_TRUE(lm.valid[i] || h.places[i] == LandmarkPlace::at_field_edge) << what << ": landmark " << i;
  }
  EXPECT_LE(at_edge, 1) << what;
  EXPECT_GT(inner_eyes(lm), 25.0) << what;
  EXPECT_LT(inner_eyes(lm), 40.0) << what;
  EXPECT_GT(outer_eyes(lm), 75.0) << what;
  EXPECT_LT(outer_eyes(lm), 105.0) << what;
  // Not mirrored nor upside down: the subject's right eye on the patient's right (-x in LPS),
  // the eyes above the nose base.
  EXPECT_LT(lm.points[36].x(), lm.points[45].x()) << what;
  EXPECT_GT(lm.points[39].z(), lm.points[33].z() + 20) << what;
  std::printf("%s: level %.1f (air %.1f, tissue %.1f, %s), model sigma %.3f mm, %zu triangles, score %.2f, eyes %.1f / %.1f mm\n",
              what.c_str(), h.skin_info.iso_hu, h.skin_info.air_hu, h.skin_info.tissue_hu, h.skin_info.modality_guess.c_str(),
              h.skin_info.model_sigma_mm, h.skin.triangles.size(), h.face.detector_score, inner_eyes(lm), outer_eyes(lm));
}

// Median over the registration landmarks valid in both of the distance between them. dlib's
// points move by several mm between two renders of nearly the same face (measured here:
// 3.7-7.8 mm median on the variations); the bound catches a different face or a flipped one.
double median_landmark_shift(const Landmarks3D& a, const Landmarks3D& b) {
  std::vector<double> d;
  for (int i = kRegistrationFirst; i <= kRegistrationLast; ++i)
    if (a.valid[i] && b.valid[i]) d.push_back((a.points[i] - b.points[i]).norm());
  return d.empty() ? 1e9 : median(d);
}

TEST(Mri, T1GivesSkinAndPlausibleFace) {
  const PreparedHead& t1 = prepared_t1();
  EXPECT_FALSE(t1.skin_info.hounsfield);
  EXPECT_EQ(t1.skin_info.modality_guess, "MR");
  // uint8 T1: background 0, soft tissue around 60-90; the level between them.
  EXPECT_GT(t1.skin_info.iso_hu, 15);
  EXPECT_LT(t1.skin_info.iso_hu, 50);
  EXPECT_GT(t1.skin_info.head_volume_ml, 2000);
  EXPECT_EQ(mesh_pieces(t1.skin), 1);
  // A 1.6 mm voxel: a larger model error than the CT's 0.15 mm.
  EXPECT_GT(t1.skin_info.model_sigma_mm, 0.18);
  EXPECT_LT(t1.skin_info.model_sigma_mm, 0.5);
  EXPECT_TRUE(t1.face.face_direction.isApprox(-Vec3::UnitY())) << t1.face.face_direction.transpose();
  expect_plausible_face(t1, "T1");
}

TEST(Mri, LandmarksOffTheFieldAreReported) {
  const PreparedHead& t1 = prepared_t1();
  // The chin is cut off: the jaw line's lowest points (7-9) are not on the skin inside the field.
  int off = 0;
  for (int i = 6; i <= 10; ++i) off += t1.places[i] != LandmarkPlace::on_skin;
  EXPECT_GE(off, 1);
  for (int i = 0; i < kLandmarkCount; ++i) EXPECT_EQ(t1.face.landmarks.valid[i], t1.places[i] == LandmarkPlace::on_skin) << i;
  std::printf("off the field or on its cut:");
  for (int i = 0; i < kLandmarkCount; ++i)
    if (t1.places[i] != LandmarkPlace::on_skin) std::printf(" %d (%s)", i, to_string(t1.places[i]));
  std::printf("\n");
}

TEST(Mri, NoisyT1) {
  const PreparedHead& t1 = prepared_t1();
  const PreparedHead noisy = prepare_head(with_rician_noise(t1.volume, 5.0, 3));
  expect_plausible_face(noisy, "T1 + Rician noise sigma 5");
  EXPECT_GT(noisy.skin_info.background_noise, 2.0);                               // the noise was seen...
  EXPECT_GT(noisy.skin_info.model_sigma_mm, t1.skin_info.model_sigma_mm - 1e-9);  // ...and counted
  EXPECT_LT(median_landmark_shift(noisy.face.landmarks, t1.face.landmarks), 10.0);
}

TEST(Mri, BiasFieldT1) {
  const PreparedHead& t1 = prepared_t1();
  Vec3 lo = Vec3::Constant(1e9), hi = -lo;
  for (const auto& p : t1.skin.vertices) lo = lo.cwiseMin(p.cast<double>()), hi = hi.cwiseMax(p.cast<double>());
  const PreparedHead biased = prepare_head(with_bias_field(t1.volume, 0.5 * (lo + hi)));
  expect_plausible_face(biased, "T1 x bias field");
  EXPECT_LT(median_landmark_shift(biased.face.landmarks, t1.face.landmarks), 10.0);
}

TEST(Mri, ResampledT1) {
  const PreparedHead& t1 = prepared_t1();
  for (double spacing : {1.0, 2.0}) {
    const PreparedHead r = prepare_head(resampled(t1.volume, spacing));
    expect_plausible_face(r, "T1 on a " + std::to_string(spacing) + " mm grid");
    EXPECT_LT(median_landmark_shift(r.face.landmarks, t1.face.landmarks), 10.0) << spacing;
  }
}

// Defacing as anonymisation does it: everything in front of a coronal plane behind the eyes and
// below the brow is zeroed.
Volume defaced(const PreparedHead& h) {
  const Landmarks3D& lm = h.face.landmarks;
  const double plane_y = 0.5 * (lm.points[36].y() + lm.points[45].y()) + 15.0;  // 15 mm behind the outer eye corners
  const double brow_z = 0.5 * (lm.points[19].z() + lm.points[24].z()) + 10.0;
  Volume v = h.volume;
  for (int k = 0; k < v.size[2]; ++k)
    for (int j = 0; j < v.size[1]; ++j)
      for (int i = 0; i < v.size[0]; ++i) {
        const Vec3 p = v.to_physical(Vec3(i, j, k));
        if (p.y() < plane_y && p.z() < brow_z) v.values[v.index(i, j, k)] = 0;
      }
  return v;
}

TEST(Mri, DefacedT1IsRefusedWithTheReason) {
  const PreparedHead& t1 = prepared_t1();
  ASSERT_TRUE(t1.face.landmarks.valid[19] && t1.face.landmarks.valid[24] && t1.face.landmarks.valid[36] && t1.face.landmarks.valid[45]);
  const std::string dir = scratch_dir("mri_defaced");
  write_volume_file(to_grid(defaced(t1)), dir + "/defaced.nii.gz");
  const RunResult r = run_cli("ct-face --ct " + dir + "/defaced.nii.gz --out " + dir + "/out");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("no face found"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("defaced"), std::string::npos) << r.err;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// The CLI end to end on the T1: ct-face says the modality, the level and the off-field
// landmarks; simulate renders the MR head; register --ct-model takes the MR model sigma.
TEST(MriCli, CtFaceSimulateRegister) {
  const std::string dir = scratch_dir("mri_cli");
  const RunResult face = run_cli("ct-face --ct " + t1_path() + " --out " + dir + "/model");
  ASSERT_EQ(face.exit_code, 0) << face.err;
  const nlohmann::json j = read_json(dir + "/model/ct_face.json");
  EXPECT_EQ(j["modality"], "MR");
  EXPECT_NE(j["skin"]["units"], "HU");
  EXPECT_FALSE(j["skin"].contains("iso_hu"));
  EXPECT_NEAR(j["skin"]["level"].get<double>(), prepared_t1().skin_info.iso_hu, 1e-9);
  const double sigma = j["skin"]["model_sigma_mm"].get<double>();
  EXPECT_GT(sigma, 0.18);
  EXPECT_FALSE(j["landmarks_off_field"].empty());
  for (int i : j["landmarks_off_field"]) {
    EXPECT_TRUE(j["landmarks_lps_mm"][i].is_null()) << i;
    EXPECT_NE(j["landmark_places"][i], "on_skin") << i;
  }
  for (int i = kRegistrationFirst; i <= kRegistrationLast; ++i) EXPECT_TRUE(j["landmarks_lps_mm"][i].is_array()) << i;

  const RunResult sim = run_cli("simulate --ct " + t1_path() + " --out " + dir + "/capture --yaw 10 --seed 4");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const RunResult reg = run_cli("register --ct-model " + dir + "/model --capture " + dir + "/capture --out " + dir + "/reg");
  ASSERT_EQ(reg.exit_code, 0) << reg.err;
  const nlohmann::json r = read_json(dir + "/reg/registration.json");
  EXPECT_EQ(r["status"], "ok");
  EXPECT_EQ(r["model"]["modality"], "MR");
  EXPECT_NEAR(r["model"]["model_sigma_mm"].get<double>(), sigma, 1e-12);
}

}  // namespace
}  // namespace facereg::test
