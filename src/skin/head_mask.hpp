// Internal: the CT voxels that make up the head (cavities filled), and the scalar field whose
// iso-surface is its skin.
#pragma once

#include "facereg/skin/skin.hpp"
#include "mask_ops.hpp"

namespace facereg::detail {

struct HeadMask {
  Mask solid;  // head tissue plus filled airways/sinuses
  double iso_hu = 0, air_hu = 0, tissue_hu = 0;
  SkinLevel level;    // the automatic level and what it rests on (iso_hu may be the caller's)
  size_t voxels = 0;  // in `solid`
};

// "-497.5 HU" or "level 34.5 (volume units)": the level in messages.
std::string level_text(const HeadMask& head);

// Keeps the largest 6-connected component of `mask` (a grid of `volume`) and fills its closed
// cavities and its holes in axial slices (airways and sinuses open through the nose or mouth).
void keep_largest_filled(Mask& mask, const Volume& volume);

// Throws InputError when no component reaches options.min_head_volume_ml.
HeadMask head_mask(const Volume& volume, const SkinOptions& options);

// A box of voxels [lo, hi] (inclusive) in index space.
struct Box3 {
  std::array<int, 3> lo{0, 0, 0}, hi{-1, -1, -1};
};

// The field marching cubes runs on, over `box`: real HU where the skin separates the head from
// the air next to it (so the surface stays sub-voxel, on the HU iso-surface), forced below
// iso for anything above iso that is not head (headrest, table, noise) and above iso for
// filled cavities, so those give no surface.
std::vector<float> skin_field(const Volume& volume, const HeadMask& head, const Box3& box);

// Bounding box of `mask`, grown by `margin` voxels and clipped to the volume.
Box3 bounding_box(const Mask& mask, const Size3& size, int margin);

}  // namespace facereg::detail
