/// How well the capture pins the transform down where it matters, inside the head: a grouped
/// jackknife of the fine stage. The face points are split into four quadrants (left/right x
/// upper/lower in the face frame); fine is re-run from the final pose without each quadrant in
/// turn, and the spread of those transforms at points inside the head estimates the standard error
/// of the target registration error. A face the CT skin matches rigidly gives the same pose from
/// any three quadrants (noise-sized spread); a different or deformed face pulls each quadrant's fit
/// its own way, which the surface residuals alone can hide when the rigid fit absorbs the misfit. @file
#pragma once

#include <vector>

#include "facereg/core/types.hpp"
#include "facereg/fine/face_region.hpp"
#include "facereg/fine/fine.hpp"

namespace facereg {

/// Points standing for the TRE targets: the centre and the six axis extremes of the skin's
/// bounding box shrunk by `inset_mm` (the evaluation's targets fill the head eroded by 25 mm).
std::vector<Vec3> interior_probe_points(const Mesh& skin, double inset_mm = 25.0);

struct Stability {
  int groups = 0;            ///< quadrants with points (each left out once)
  double tre_spread_mm = 0;  ///< max over the probes of the jackknife standard error of the position
  int fine_iterations = 0;   ///< over all the re-runs
};

/// `fine` is the result on `camera_points` (camera mm) with options `options`.
Stability jackknife_stability(const FineTarget& target, const FaceFrame& frame, const std::vector<Vec3>& camera_points,
                              const FineResult& fine, const FineOptions& options, const std::vector<Vec3>& probes_ct);

}  // namespace facereg
