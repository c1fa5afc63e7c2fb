/// Accuracy against a known truth: target registration error (TRE) over a fixed set of points
/// inside the head, and the rotation / translation error of the transform. @file
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "facereg/core/types.hpp"

namespace facereg {

/// Exact squared Euclidean distance (mm^2) from every voxel to the nearest voxel with
/// mask == 0, on a grid of `size` voxels with `spacing` mm (Felzenszwalb & Huttenlocher's
/// separable transform, the skin's). Mask voxels with no zero voxel anywhere get +infinity.
std::vector<float> squared_distance_to_zero(const std::vector<uint8_t>& mask, const std::array<int, 3>& size, const Vec3& spacing);

/// The head: voxels above `iso_hu`, the largest 6-connected component, with cavities filled
/// (3D: not reachable from the volume border through air; then per axial slice, which closes the
/// airways and sinuses open to the outside through the nose, mouth or the cut neck).
std::vector<uint8_t> head_mask(const Volume& ct, float iso_hu);

struct TreTargetOptions {
  float iso_hu = -300.0f;    ///< skin iso-value (use the skin stage's)
  double erosion_mm = 25.0;  ///< targets at least this deep inside the head
  int count = 200;
  uint32_t seed = 20240601u;  ///< fixed: every run and every method sees the same targets
};

/// `count` voxel centres (LPS mm) of the head mask eroded by `erosion_mm`, drawn without
/// replacement by a seeded std::mt19937 (its output sequence is fixed by the standard).
std::vector<Vec3> tre_targets(const Volume& ct, const TreTargetOptions& options = {});

struct TreStats {
  size_t targets = 0;
  double mean_mm = 0, median_mm = 0, max_mm = 0;
  double rotation_error_deg = 0;    ///< angle of R_est * R_true^T
  double translation_error_mm = 0;  ///< |T_est c - T_true c| at the targets' centroid c (the CT origin is arbitrary)
};

/// TRE = |T_est p - T_true p| over the targets (both CT -> camera).
TreStats compute_tre(const std::vector<Vec3>& targets, const Rigid& estimate, const Rigid& truth);

}  // namespace facereg
