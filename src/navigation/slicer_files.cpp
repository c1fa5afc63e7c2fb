#include "facereg/navigation/slicer_files.hpp"

#include <vtkCellArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataWriter.h>

#include <array>
#include <filesystem>

#include "facereg/core/error.hpp"
#include "facereg/core/output_file.hpp"
#include "itk_transform_io.hpp"

namespace facereg {
namespace {

namespace fs = std::filesystem;

std::array<double, 16> row_major(const Rigid& t) {
  std::array<double, 16> m{};
  const Mat4 mat = t.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[4 * r + c] = mat(r, c);
  return m;
}

void write_point_model(const std::vector<Vec3>& points, const std::string& path) {
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToFloat();
  vtkNew<vtkCellArray> verts;
  for (const Vec3& p : points) {
    const vtkIdType id = pts->InsertNextPoint(p.data());
    verts->InsertNextCell(1, &id);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(pts);
  poly->SetVerts(verts);
  vtkNew<vtkPolyDataWriter> writer;
  writer->SetInputData(poly);
  writer->SetFileName(path.c_str());
  writer->SetFileTypeToBinary();
  writer->SetFileVersion(vtkPolyDataWriter::VTK_LEGACY_READER_VERSION_4_2);  // VTK 8 (Slicer 4.11) reads 4.2, not 5.1
  // Slicer reads the coordinate system from this header line (SPACE=LPS or SPACE=RAS).
  writer->SetHeader("facereg camera face points, camera mm (x right, y down, z forward) as SPACE=LPS");
  if (writer->Write() != 1) throw InputError(path + ": cannot write the face model");
}

}  // namespace

Mat4 lps_to_ras(const Mat4& transform) {
  const Mat4 f = Eigen::Vector4d(-1, -1, 1, 1).asDiagonal();
  return f * transform * f;
}

void write_slicer_files(const Rigid& ct_to_camera, const std::vector<Vec3>& camera_face_points, const std::string& out_dir) {
  const fs::path dir(out_dir);
  write_atomically((dir / kCameraModelToCtFile).string(),
                   [&](const std::string& p) { detail::write_itk_affine(row_major(ct_to_camera), p); });
  write_atomically((dir / kCtVolumeToCameraFile).string(),
                   [&](const std::string& p) { detail::write_itk_affine(row_major(ct_to_camera.inverse()), p); });
  write_atomically((dir / kCameraFaceModelFile).string(), [&](const std::string& p) { write_point_model(camera_face_points, p); });
}

void remove_slicer_files(const std::string& out_dir) {
  for (const char* name : {kCameraModelToCtFile, kCtVolumeToCameraFile, kCameraFaceModelFile})
    remove_output((fs::path(out_dir) / name).string());
}

}  // namespace facereg
