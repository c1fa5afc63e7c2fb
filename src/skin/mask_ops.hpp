// Internal: binary-volume operations behind the skin's head mask and the evaluation's head
// mask (mask_ops.cpp; faster here than ITK's filters, see there). Masks are one byte per voxel
// in the Volume's index order (i fastest); 0 = off, 1 = on. std-only, so that an ITK-only
// translation unit (bench/itk_mask_ops.cpp) can share it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace facereg::detail {

using Mask = std::vector<uint8_t>;
using Size3 = std::array<int, 3>;
using Spacing3 = std::array<double, 3>;

// Exact squared Euclidean distance in mm^2 from every voxel to the nearest `on` voxel of `mask`
// (separable; Felzenszwalb & Huttenlocher); 0 on the mask, +infinity everywhere when it is empty.
std::vector<float> squared_distance_to(const Mask& mask, const Size3& size, const Spacing3& spacing_mm);

// Keeps only the largest 6-connected component of `mask`; returns its voxel count.
size_t keep_largest_component(Mask& mask, const Size3& size);

// Clears every 6-connected component of `mask` that holds an `on` voxel of `seeds`.
void drop_components_reaching(Mask& mask, const Size3& size, const Mask& seeds);

// Turns on the closed cavities of `mask`: off voxels the volume border cannot reach through
// off voxels (6-connected).
void fill_enclosed(Mask& mask, const Size3& size);

// Per slice across `axis`, turns on the holes: off pixels the slice border cannot reach
// (4-connected).
void fill_slice_holes(Mask& mask, const Size3& size, int axis);

}  // namespace facereg::detail
