#include "facereg/skin/skin.hpp"

#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataConnectivityFilter.h>

#include <algorithm>
#include <cmath>

#include "facereg/core/error.hpp"
#include "facereg/core/select.hpp"
#include "head_mask.hpp"

namespace facereg {
namespace {

// The field on its box, for gradients at the marching-cubes vertices.
struct Field {
  std::array<int, 3> n{0, 0, 0};
  std::vector<float> values;
  float at(int i, int j, int k) const {
    i = std::clamp(i, 0, n[0] - 1), j = std::clamp(j, 0, n[1] - 1), k = std::clamp(k, 0, n[2] - 1);
    return values[static_cast<size_t>(i) + static_cast<size_t>(n[0]) * (j + static_cast<size_t>(n[1]) * k)];
  }
  // Sobel gradient (per index step) at a grid point: central differences smoothed [1 2 1] across,
  // which keeps the CT's slice-to-slice staircase out of the normals (the shaded picture shows
  // it as stripes otherwise). Clamped at the border.
  Vec3 gradient(int i, int j, int k) const {
    Vec3 g = Vec3::Zero();
    for (int b = -1; b <= 1; ++b)
      for (int c = -1; c <= 1; ++c) {
        const double w = (2 - std::abs(b)) * (2 - std::abs(c)) / 16.0;
        g.x() += w * 0.5 * (at(i + 1, j + b, k + c) - at(i - 1, j + b, k + c));
        g.y() += w * 0.5 * (at(i + b, j + 1, k + c) - at(i + b, j - 1, k + c));
        g.z() += w * 0.5 * (at(i + b, j + c, k + 1) - at(i + b, j + c, k - 1));
      }
    return g;
  }
  // Trilinear interpolation of the grid-point gradients.
  Vec3 gradient_at(const Vec3& p) const {
    const int i0 = static_cast<int>(std::floor(p.x())), j0 = static_cast<int>(std::floor(p.y())), k0 = static_cast<int>(std::floor(p.z()));
    const double fx = p.x() - i0, fy = p.y() - j0, fz = p.z() - k0;
    Vec3 g = Vec3::Zero();
    for (int c = 0; c < 8; ++c) {
      const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
      const double w = (di ? fx : 1 - fx) * (dj ? fy : 1 - fy) * (dk ? fz : 1 - fz);
      if (w > 0) g += w * gradient(i0 + di, j0 + dj, k0 + dk);
    }
    return g;
  }
};

struct EdgeNoise {
  double background = 0;  // volume units
  double sigma_mm = 0;    // median noise / |gradient| over the vertices
};

// The noise of the air next to the head (in the box, not head, below the level: MR noise and
// ghosts, CT air noise) against the steepness of the edge at the vertices: how far noise moves
// the iso-crossing.
EdgeNoise edge_noise(const Volume& volume, const detail::HeadMask& head, const detail::Box3& box, const Field& field,
                     const Mat3& gradient_to_lps, const Mesh& mesh, const Vec3& box_lo) {
  EdgeNoise e;
  // Every second voxel per axis: plenty for a median, an eighth of the memory.
  std::vector<float> air;
  for (int k = box.lo[2]; k <= box.hi[2]; k += 2)
    for (int j = box.lo[1]; j <= box.hi[1]; j += 2)
      for (int i = box.lo[0]; i <= box.hi[0]; i += 2) {
        const size_t idx = volume.index(i, j, k);
        if (!head.solid[idx] && volume.values[idx] < head.iso_hu) air.push_back(volume.values[idx]);
      }
  if (air.size() < 100 || mesh.vertices.empty()) return e;
  const float centre = median(air);
  for (float& v : air) v = std::abs(v - centre);
  e.background = 1.4826 * median(air);
  if (e.background <= 0) return e;
  std::vector<double> sigma;
  const size_t step = std::max<size_t>(1, mesh.vertices.size() / 20000);
  for (size_t v = 0; v < mesh.vertices.size(); v += step) {
    const Vec3 local = volume.to_index(mesh.vertices[v].cast<double>()) - box_lo;
    const double g = (gradient_to_lps * field.gradient_at(local)).norm();
    if (g > 0) sigma.push_back(e.background / g);
  }
  e.sigma_mm = sigma.empty() ? 0 : median(sigma);
  return e;
}

}  // namespace

double skin_model_sigma_mm(const Vec3& spacing_mm, double edge_sigma_mm) {
  const double voxel_mm = std::cbrt(spacing_mm.prod());
  return std::max(0.15 * std::max(1.0, voxel_mm / 1.2), edge_sigma_mm);
}

std::string head_modality(const std::string& dicom_modality, const SkinInfo& info) {
  return dicom_modality.empty() ? info.modality_guess : dicom_modality;
}

Mesh extract_skin(const Volume& volume, const SkinOptions& options, SkinInfo* info) {
  if (volume.voxel_count() == 0 || volume.values.size() != volume.voxel_count()) throw InputError("empty volume");
  const detail::HeadMask head = detail::head_mask(volume, options);
  // Two voxels of margin: the iso-crossing lies within one voxel of the mask, and the
  // gradient needs one more.
  const detail::Box3 box = detail::bounding_box(head.solid, volume.size, 2);
  Field field;
  for (int a = 0; a < 3; ++a) field.n[a] = box.hi[a] - box.lo[a] + 1;
  field.values = detail::skin_field(volume, head, box);

  // Marching cubes in index space (unit spacing, origin at the box corner); the direction
  // matrix, possibly a reflection, is applied afterwards.
  vtkNew<vtkFloatArray> scalars;
  scalars->SetArray(field.values.data(), static_cast<vtkIdType>(field.values.size()), 1);  // no copy, we own it
  vtkNew<vtkImageData> image;
  image->SetDimensions(field.n[0], field.n[1], field.n[2]);
  image->SetOrigin(0, 0, 0);
  image->SetSpacing(1, 1, 1);
  image->GetPointData()->SetScalars(scalars);
  vtkNew<vtkFlyingEdges3D> contour;
  contour->SetInputData(image);
  contour->SetValue(0, head.iso_hu);
  contour->ComputeNormalsOff();
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  // The solid is one 6-connected piece, but marching cubes can split off specks where the
  // surface pinches; keep the one big sheet.
  vtkNew<vtkPolyDataConnectivityFilter> largest;
  largest->SetInputConnection(contour->GetOutputPort());
  largest->SetExtractionModeToLargestRegion();
  largest->Update();
  vtkPolyData* poly = largest->GetOutput();

  Mesh mesh;
  const vtkIdType np = poly->GetNumberOfPoints();
  std::vector<int> remap(static_cast<size_t>(np), -1);
  const Mat3 to_lps = volume.index_to_physical();
  // Gradients are covariant: index-space gradient g maps to LPS as M^-T g.
  const Mat3 gradient_to_lps = to_lps.inverse().transpose();
  const Vec3 box_lo(box.lo[0], box.lo[1], box.lo[2]);
  auto vertex = [&](vtkIdType id) {
    int& slot = remap[static_cast<size_t>(id)];
    if (slot >= 0) return slot;
    double p[3];
    poly->GetPoint(id, p);
    const Vec3 local(p[0], p[1], p[2]);
    // Outward = towards air = down the HU gradient (the field rises into tissue).
    Vec3 n = -(gradient_to_lps * field.gradient_at(local));
    n = n.norm() > 0 ? n.normalized() : Vec3::UnitZ();
    slot = static_cast<int>(mesh.vertices.size());
    mesh.vertices.push_back(volume.to_physical(local + box_lo).cast<float>());
    mesh.normals.push_back(n.cast<float>());
    return slot;
  };
  vtkCellArray* polys = poly->GetPolys();
  vtkNew<vtkIdList> cell;
  mesh.triangles.reserve(static_cast<size_t>(polys->GetNumberOfCells()));
  for (polys->InitTraversal(); polys->GetNextCell(cell);) {
    if (cell->GetNumberOfIds() != 3) continue;
    std::array<int, 3> t{vertex(cell->GetId(0)), vertex(cell->GetId(1)), vertex(cell->GetId(2))};
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    // Winding from the outward normals, so it is right for any direction matrix (det -1 too).
    const Vec3f& a = mesh.vertices[t[0]];
    const Vec3f face = (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a);
    if (face.squaredNorm() < 1e-12f) continue;  // zero area: a corner on a grid point
    if (face.dot(mesh.normals[t[0]] + mesh.normals[t[1]] + mesh.normals[t[2]]) < 0) std::swap(t[1], t[2]);
    mesh.triangles.push_back(t);
  }
  const EdgeNoise edge = edge_noise(volume, head, box, field, gradient_to_lps, mesh, box_lo);
  if (mesh.triangles.empty()) throw InputError("no head in the volume: no skin surface at " + detail::level_text(head));
  if (info) {
    info->iso_hu = head.iso_hu;
    info->air_hu = head.air_hu;
    info->tissue_hu = head.tissue_hu;
    info->hounsfield = head.level.hounsfield;
    info->modality_guess = head.level.modality_guess;
    info->level_rule = std::isnan(options.iso_hu) ? head.level.rule : "given";
    info->head_volume_ml = head.voxels * volume.spacing.prod() / 1000.0;
    info->background_noise = edge.background;
    info->edge_sigma_mm = edge.sigma_mm;
    info->model_sigma_mm = skin_model_sigma_mm(volume.spacing, edge.sigma_mm);
    info->vertices = static_cast<int>(mesh.vertices.size());
    info->triangles = static_cast<int>(mesh.triangles.size());
  }
  return mesh;
}

}  // namespace facereg
