// Big CTs (issue 13): a CT finer than the skin needs is averaged in bins while it is read
// (VolumeReadOptions::bin_to_mm, as ct-face reads). Guarded on the sample upsampled 2x in-plane
// (512x512x108 at 0.48 mm): binned back, it must give the sample's grid and the same face.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "ct_sample.hpp"
#include "facereg/face/ct_face.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"
#include "test_support.hpp"

namespace facereg::test {
namespace {

// The sample trilinearly upsampled 2x along i and j, the fine voxels placed so that each 2x2
// block is centred on the coarse voxel it came from (its mean is that voxel smoothed by
// [1 6 1] / 8 per axis).
GridData upsampled_in_plane(const Volume& v) {
  GridData g = to_grid(v);
  g.size[0] = 2 * v.size[0], g.size[1] = 2 * v.size[1];
  g.spacing[0] = v.spacing.x() / 2, g.spacing[1] = v.spacing.y() / 2;
  const Vec3 shift = v.direction.col(0) * (-v.spacing.x() / 4) + v.direction.col(1) * (-v.spacing.y() / 4);
  for (int r = 0; r < 3; ++r) g.origin[r] = v.origin[r] + shift[r];
  g.values.assign(static_cast<size_t>(g.size[0]) * g.size[1] * g.size[2], 0.0f);
  auto coarse = [&](int i, int j, int k) { return v.at(std::clamp(i, 0, v.size[0] - 1), std::clamp(j, 0, v.size[1] - 1), k); };
  size_t out = 0;
  for (int k = 0; k < g.size[2]; ++k)
    for (int fj = 0; fj < g.size[1]; ++fj)
      for (int fi = 0; fi < g.size[0]; ++fi, ++out) {
        // Fine index f sits at coarse index f / 2 - 1/4.
        const int i = fi / 2, j = fj / 2, di = fi % 2 ? 1 : -1, dj = fj % 2 ? 1 : -1;
        g.values[out] = static_cast<float>(0.5625 * coarse(i, j, k) + 0.1875 * (coarse(i + di, j, k) + coarse(i, j + dj, k)) +
                                           0.0625 * coarse(i + di, j + dj, k));
      }
  return g;
}

TEST(BigCt, FineGridIsBinnedBackToTheSameFace) {
  const Volume& ct = sample_ct();
  const std::string dir = scratch_dir("big_ct");
  write_volume_file(upsampled_in_plane(ct), dir + "/fine.nrrd");
  VolumeReadOptions o;
  o.bin_to_mm = 1.0;
  VolumeReadInfo info;
  const Volume binned = read_volume(dir + "/fine.nrrd", o, &info);
  ASSERT_EQ(binned.size, ct.size);
  EXPECT_NEAR((binned.spacing - ct.spacing).norm(), 0.0, 1e-6);
  EXPECT_NEAR((binned.origin - ct.origin).norm(), 0.0, 1e-3);
  EXPECT_NE(info.note.find("2x2x1 voxel bins"), std::string::npos) << info.note;

  // The same face, as far as dlib's landmarks repeat: on a picture of the [1 6 1]/8-smoothed
  // skin they moved 3.26 mm mean, 5.38 mm max from the sample's (ct-face on the same
  // upsampled grid, 2026-12-14); the registration's fine stage does not rest on them. The grid
  // checks above are the exact part of this guard.
  const CtFace face = find_ct_face(sample_skin(), detector());
  const CtFace again = find_ct_face(extract_skin(binned), detector());
  double sum = 0, worst = 0;
  for (int i = kRegistrationFirst; i <= kRegistrationLast; ++i) {
    ASSERT_TRUE(again.landmarks.valid[i]) << i;
    const double d = (again.landmarks.points[i] - face.landmarks.points[i]).norm();
    sum += d, worst = std::max(worst, d);
  }
  const double mean = sum / (kRegistrationLast - kRegistrationFirst + 1);
  std::printf("binned 2x2x1 sample: registration landmarks moved %.2f mm mean, %.2f mm max\n", mean, worst);
  EXPECT_LT(mean, 4.5);
  EXPECT_LT(worst, 8.0);
}

// A DICOM series is streamed in slabs while it is binned: the same voxels as the file read whole.
TEST(BigCt, StreamedDicomSeriesBinsLikeTheFile) {
  const Volume& ct = sample_ct();
  const std::string dir = scratch_dir("big_ct_dicom");
  const GridData fine = upsampled_in_plane(ct);
  write_volume_file(fine, dir + "/fine.nrrd");
  std::filesystem::create_directories(dir + "/dicom");
  write_dicom_series(fine, dir + "/dicom", "2.25.4242", 3);
  VolumeReadOptions o;
  o.bin_to_mm = 1.0;
  const Volume from_file = read_volume(dir + "/fine.nrrd", o), from_dicom = read_volume(dir + "/dicom", o);
  ASSERT_EQ(from_dicom.size, from_file.size);
  // The DICOM reader may stack the slices the other way: compare voxels at the same LPS point.
  double worst = 0, off_grid = 0;
  for (int k = 0; k < from_dicom.size[2]; ++k)
    for (int j = 0; j < from_dicom.size[1]; j += 3)
      for (int i = 0; i < from_dicom.size[0]; i += 3) {
        const Vec3 q = from_file.to_index(from_dicom.to_physical(Vec3(i, j, k)));
        const Vec3 r = q.array().round().matrix();
        off_grid = std::max(off_grid, (q - r).norm());
        ASSERT_TRUE(r.minCoeff() >= 0 && r.x() < from_file.size[0] && r.y() < from_file.size[1] && r.z() < from_file.size[2]);
        const float file_hu = from_file.at(static_cast<int>(r.x()), static_cast<int>(r.y()), static_cast<int>(r.z()));
        worst = std::max(worst, std::abs(double(from_dicom.at(i, j, k)) - file_hu));
      }
  EXPECT_LT(off_grid, 1e-3);
  EXPECT_LE(worst, 0.5 + 1e-3);  // the series stores whole HU: each fine voxel rounds by 0.5 at most
}

}  // namespace
}  // namespace facereg::test
