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
  int groups = 0;                  ///< quadrants with points (each left out once)
  double tre_spread_mm = 0;        ///< max over the probes of the jackknife standard error of the position
  int fine_iterations = 0;         ///< over all the re-runs
  double predicted_spread_mm = 0;  ///< predicted_spread_mm(), when the caller computed it
};

/// `fine` is the result on `camera_points` (camera mm) with options `options`.
Stability jackknife_stability(const FineTarget& target, const FaceFrame& frame, const std::vector<Vec3>& camera_points,
                              const FineResult& fine, const FineOptions& options, const std::vector<Vec3>& probes_ct);

/// The standard error of the positions inside the head that the sensor noise alone gives the fine
/// pose, with no re-run: the Gauss-Newton covariance of the point-to-plane fit (each inlier,
/// |r| <= 3 sigma_i, weighed by 1 / sigma_i^2), times `points_per_patch` (how many of the fitted
/// points share one noise-correlation patch, >= 1), carried to the probes. Max over the probes of
/// sqrt(trace), as the jackknife. It has no sampling scatter of its own (the four-group jackknife's
/// estimate has three degrees of freedom: one capture in seven reads less than half its true
/// spread), but knows only the noise the model expects: a shape misfit is the jackknife's to see.
double predicted_spread_mm(const FineTarget& target, const std::vector<Vec3>& camera_points, const FineResult& fine,
                           const std::vector<double>& sigma_mm, double points_per_patch, const std::vector<Vec3>& probes_ct);

}  // namespace facereg
