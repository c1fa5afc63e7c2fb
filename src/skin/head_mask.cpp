#include "head_mask.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "facereg/core/error.hpp"

namespace facereg {

namespace detail {

std::string level_text(const HeadMask& head) {
  const double v = head.iso_hu;
  std::string s = std::to_string(v);
  s.erase(s.find_last_not_of('0') + 1);
  if (s.back() == '.') s.pop_back();
  return head.level.hounsfield ? s + " HU" : "level " + s + " (volume units)";
}

namespace {

// The grid the opening runs on: the volume's voxels binned `factor` at a time per axis.
struct Coarse {
  Size3 factor{1, 1, 1}, size{0, 0, 0};
  Vec3 spacing = Vec3::Ones();
  size_t voxels() const { return static_cast<size_t>(size[0]) * size[1] * size[2]; }
  size_t cell_of(size_t idx, const Size3& fine) const {
    const int i = static_cast<int>(idx % fine[0]);
    const size_t rest = idx / fine[0];
    return cell(i, static_cast<int>(rest % fine[1]), static_cast<int>(rest / fine[1]));
  }
  size_t cell(int i, int j, int k) const {
    return static_cast<size_t>(i / factor[0]) +
           static_cast<size_t>(size[0]) * (j / factor[1] + static_cast<size_t>(size[1]) * (k / factor[2]));
  }
};

Coarse coarse_grid(const Volume& volume, double radius_mm) {
  Coarse c;
  for (int a = 0; a < 3; ++a) {
    c.factor[a] = std::clamp(static_cast<int>(std::lround(radius_mm / (2.0 * volume.spacing[a]))), 1, 4);
    c.size[a] = (volume.size[a] + c.factor[a] - 1) / c.factor[a];
    c.spacing[a] = volume.spacing[a] * c.factor[a];
  }
  return c;
}

}  // namespace

void keep_largest_filled(Mask& mask, const Volume& volume) {
  keep_largest_component(mask, volume.size);
  // Airways, sinuses and the ear canals' far ends give inner surfaces the camera never sees:
  // fill closed cavities, then per axial slice (the grid axis nearest LPS S) the holes: the
  // nasal cavity opens only through the nostrils, which open downwards, so in axial slices it
  // is enclosed.
  fill_enclosed(mask, volume.size);
  int axial = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(volume.direction(2, a)) > std::abs(volume.direction(2, axial))) axial = a;
  fill_slice_holes(mask, volume.size, axial);
}

HeadMask head_mask(const Volume& volume, const SkinOptions& options) {
  HeadMask head;
  head.level = auto_skin_level(volume);
  head.iso_hu = std::isnan(options.iso_hu) ? head.level.iso : options.iso_hu;
  head.air_hu = head.level.air;
  head.tissue_hu = head.level.tissue;
  const size_t n = volume.voxel_count();
  const Size3 size = volume.size;
  Mask above(n);
  for (size_t i = 0; i < n; ++i) above[i] = volume.values[i] > head.iso_hu;

  // Opening by a ball: erode (distance to the background > r), keep the largest core, grow it
  // back by r inside the original mask. Bridges thinner than about 2r (headrest pads, sheets,
  // cables) do not survive the erosion, so the headrest is not part of the core, and the
  // regrowth stops about r short of the head on any bridge. Head/not-head is a coarse
  // decision: it runs on cells of about r/2 (each cell on only when all its voxels are), which
  // keeps the two distance transforms cheap; the skin itself keeps the full resolution.
  const double r = options.opening_radius_mm;
  const Coarse coarse = coarse_grid(volume, r);
  Mask coarse_off(coarse.voxels());
  for (size_t c = 0; c < coarse_off.size(); ++c) coarse_off[c] = 1;
  size_t idx = 0;
  for (int k = 0; k < size[2]; ++k)
    for (int j = 0; j < size[1]; ++j)
      for (int i = 0; i < size[0]; ++i, ++idx)
        if (!above[idx]) coarse_off[coarse.cell(i, j, k)] = 0;
  for (auto& c : coarse_off) c = !c;
  const Spacing3 coarse_spacing{coarse.spacing.x(), coarse.spacing.y(), coarse.spacing.z()};
  std::vector<float> dist2 = squared_distance_to(coarse_off, coarse.size, coarse_spacing);
  Mask core(coarse.voxels());
  for (size_t c = 0; c < core.size(); ++c) core[c] = dist2[c] > r * r;
  if (keep_largest_component(core, coarse.size) == 0)  // r too large for this grid: no opening
    for (size_t c = 0; c < core.size(); ++c) core[c] = !coarse_off[c];
  dist2 = squared_distance_to(core, coarse.size, coarse_spacing);
  // A voxel may sit anywhere in its cell: grow by the cell diagonal more.
  const double grow = r + coarse.spacing.norm();
  Mask near(coarse.voxels());
  for (size_t c = 0; c < near.size(); ++c) near[c] = dist2[c] <= grow * grow;
  Mask solid(n);
  idx = 0;
  for (int k = 0; k < size[2]; ++k)
    for (int j = 0; j < size[1]; ++j)
      for (int i = 0; i < size[0]; ++i, ++idx) solid[idx] = above[idx] && near[coarse.cell(i, j, k)];
  // The opening also shaves thin parts of the head itself (the auricles). Thin pieces that stay
  // within kThinReachMm of the core are head (an auricle reaches about 30 mm beyond the skull,
  // 25 mm beyond the core); a thin piece reaching farther is an object (the sample's headrest
  // arc spans 23-57 mm from the skull as one piece) and goes whole, bridge included.
  constexpr double kThinReachMm = 35.0;
  const float reach2 = static_cast<float>(kThinReachMm * kThinReachMm);
  Mask thin(n), far(n);
  for (size_t v = 0; v < n; ++v) {
    thin[v] = above[v] && !solid[v];
    far[v] = thin[v] && dist2[coarse.cell_of(v, size)] > reach2;
  }
  drop_components_reaching(thin, size, far);
  for (size_t v = 0; v < n; ++v) solid[v] |= thin[v];
  keep_largest_filled(solid, volume);

  head.voxels = static_cast<size_t>(std::count(solid.begin(), solid.end(), 1));
  const double voxel_ml = volume.spacing.prod() / 1000.0;
  if (head.voxels * voxel_ml < options.min_head_volume_ml)
    throw InputError("no head in the volume: the largest object above " + level_text(head) + " is " +
                     std::to_string(static_cast<int>(std::lround(head.voxels * voxel_ml))) + " mL (a head is > " +
                     std::to_string(static_cast<int>(options.min_head_volume_ml)) + " mL)");
  head.solid = std::move(solid);
  return head;
}

Box3 bounding_box(const Mask& mask, const Size3& size, int margin) {
  Box3 box;
  box.lo = {size[0], size[1], size[2]};
  size_t idx = 0;
  for (int k = 0; k < size[2]; ++k)
    for (int j = 0; j < size[1]; ++j)
      for (int i = 0; i < size[0]; ++i, ++idx)
        if (mask[idx]) {
          box.lo = {std::min(box.lo[0], i), std::min(box.lo[1], j), std::min(box.lo[2], k)};
          box.hi = {std::max(box.hi[0], i), std::max(box.hi[1], j), std::max(box.hi[2], k)};
        }
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = std::max(0, box.lo[a] - margin);
    box.hi[a] = std::min(size[a] - 1, box.hi[a] + margin);
  }
  return box;
}

std::vector<float> skin_field(const Volume& volume, const HeadMask& head, const Box3& box) {
  const int nx = box.hi[0] - box.lo[0] + 1, ny = box.hi[1] - box.lo[1] + 1, nz = box.hi[2] - box.lo[2] + 1;
  std::vector<float> field(static_cast<size_t>(nx) * ny * nz);
  const float iso = static_cast<float>(head.iso_hu);
  // At least a tenth of the air/tissue contrast either side of the level (100 HU on CT), in
  // the volume's own units.
  const double margin = std::max(0.1 * std::abs(head.tissue_hu - head.air_hu), 1e-3 * std::max(1.0, std::abs(head.iso_hu)));
  const float air = static_cast<float>(std::min(head.air_hu, head.iso_hu - margin));
  const float tissue = static_cast<float>(std::max(head.tissue_hu, head.iso_hu + margin));
  size_t out = 0;
  for (int k = box.lo[2]; k <= box.hi[2]; ++k)
    for (int j = box.lo[1]; j <= box.hi[1]; ++j)
      for (int i = box.lo[0]; i <= box.hi[0]; ++i, ++out) {
        const size_t idx = volume.index(i, j, k);
        const float hu = volume.values[idx];
        if (head.solid[idx])
          field[out] = hu > iso ? hu : tissue;  // filled cavity voxels read as tissue
        else
          field[out] = hu > iso ? air : hu;  // not head: whatever is above iso becomes air
      }
  return field;
}

}  // namespace detail
}  // namespace facereg
