// The Slicer files: the ITK transform files read back by ITK's own reader, the LPS->RAS form,
// the camera face model, no transform left behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "facereg/core/error.hpp"
#include "facereg/core/output_file.hpp"
#include "facereg/navigation/igtl_sender.hpp"
#include "facereg/navigation/slicer_files.hpp"
#include "itk_transform_reader.hpp"
#include "reg_fixture.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

namespace fs = std::filesystem;

// 20 points around a head's place in a CT (LPS mm), seeded: nothing here is tuned to them.
std::vector<Vec3> ct_points() {
  std::mt19937 rng(10);
  std::uniform_real_distribution<double> u(-110.0, 110.0);
  std::vector<Vec3> pts;
  for (int i = 0; i < 20; ++i) pts.push_back(Vec3(12, -30, 140) + Vec3(u(rng), u(rng), u(rng)));
  return pts;
}

std::vector<std::array<double, 3>> as_arrays(const std::vector<Vec3>& pts) {
  std::vector<std::array<double, 3>> out;
  for (const Vec3& p : pts) out.push_back({p.x(), p.y(), p.z()});
  return out;
}

TEST(SlicerFiles, ItkReaderMapsCtPointsAsCtToCameraAndTheInverseFileMapsThemBack) {
  const Rigid ct_to_camera = test::facing_pose(Vec3(12, -30, 140), 580, 23, -9, 4);
  const std::string dir = test::scratch_dir("slicer_files_round_trip");
  const std::vector<Vec3> face = {Vec3(1, 2, 600), Vec3(-3, 4, 590), Vec3(5, -6, 610)};
  write_slicer_files(ct_to_camera, face, dir);

  const std::string model_to_ct = test::slurp(dir + "/" + kCameraModelToCtFile);
  EXPECT_EQ(model_to_ct.rfind("#Insight Transform File V1.0", 0), 0u) << model_to_ct;
  EXPECT_NE(model_to_ct.find("Transform: AffineTransform_double_3_3"), std::string::npos) << model_to_ct;

  const auto pts = ct_points();
  const auto forward = test::map_with_itk_transform_file(dir + "/" + kCameraModelToCtFile, as_arrays(pts));
  EXPECT_EQ(forward.class_name, "AffineTransform");
  std::vector<Vec3> camera;
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    camera.push_back(Vec3(forward.mapped[i][0], forward.mapped[i][1], forward.mapped[i][2]));
    worst = std::max(worst, (camera[i] - ct_to_camera * pts[i]).norm());
  }
  EXPECT_LT(worst, 1e-6) << "ITK's reading of " << kCameraModelToCtFile << " vs ct_to_camera, mm";

  const auto back = test::map_with_itk_transform_file(dir + "/" + kCtVolumeToCameraFile, as_arrays(camera));
  worst = 0;
  for (size_t i = 0; i < pts.size(); ++i)
    worst = std::max(worst, (Vec3(back.mapped[i][0], back.mapped[i][1], back.mapped[i][2]) - pts[i]).norm());
  EXPECT_LT(worst, 1e-6) << kCtVolumeToCameraFile << " after " << kCameraModelToCtFile << ", mm";

  // The model: VTK legacy polydata labelled LPS (Slicer reads the label from the header line).
  const std::string model = test::slurp(dir + "/" + kCameraFaceModelFile);
  EXPECT_NE(model.substr(0, 200).find("SPACE=LPS"), std::string::npos) << model.substr(0, 200);
  EXPECT_NE(model.find("POINTS 3 float"), std::string::npos);
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_FALSE(is_temporary_name(e.path().string())) << e.path();

  remove_slicer_files(dir);
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(SlicerFiles, RasFormFlipsXAndYOnBothSides) {
  const Rigid t = test::facing_pose(Vec3(-20, 15, 90), 640, -31, 12, -6);
  const Mat4 ras = lps_to_ras(t.matrix());
  // A point given in RAS, mapped by the RAS form, is the LPS result relabelled RAS.
  for (const Vec3& lps : ct_points()) {
    const Vec3 in_ras(-lps.x(), -lps.y(), lps.z());
    const Vec3 out_lps = t * lps;
    const Vec3 out_ras = (ras * in_ras.homogeneous()).head<3>();
    EXPECT_LT((out_ras - Vec3(-out_lps.x(), -out_lps.y(), out_lps.z())).norm(), 1e-9);
  }
  EXPECT_TRUE(lps_to_ras(ras).isApprox(t.matrix(), 1e-12));
}

TEST(IgtlEndpoint, ParsesHostPortAndNamesBadText) {
  const IgtlEndpoint e = parse_igtl_endpoint("127.0.0.1:18944");
  EXPECT_EQ(e.host, "127.0.0.1");
  EXPECT_EQ(e.port, 18944);
  for (const char* bad : {"127.0.0.1", ":18944", "host:0", "host:70000", "host:12x"}) {
    try {
      parse_igtl_endpoint(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& err) {
      EXPECT_NE(std::string(err.what()).find(bad), std::string::npos) << err.what();
    }
  }
  EXPECT_THROW(check_igtl_device_name("ABCDEFGHIJKLMNOPQRSTU"), InputError);  // 21 characters
  EXPECT_NO_THROW(check_igtl_device_name("CtVolumeToCamera"));
}

}  // namespace
}  // namespace facereg
