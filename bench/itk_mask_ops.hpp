// ITK's filters for the operations of src/skin/mask_ops.hpp (bench/itk_mask_ops.cpp).
#pragma once

#include "../src/skin/mask_ops.hpp"

namespace facereg::detail::itk_variant {

std::vector<float> squared_distance_to(const Mask& mask, const Size3& size, const Spacing3& spacing_mm);  // Maurer
size_t keep_largest_component(Mask& mask, const Size3& size);                                             // BinaryShapeKeepNObjects
void drop_components_reaching(Mask& mask, const Size3& size, const Mask& seeds);                          // BinaryReconstructionByDilation
void fill_enclosed(Mask& mask, const Size3& size);                                                        // BinaryFillhole
void fill_slice_holes(Mask& mask, const Size3& size, int axis);  // SliceBySlice + 2D BinaryFillhole

}  // namespace facereg::detail::itk_variant
