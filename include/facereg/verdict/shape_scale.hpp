/// Is the face the CT's shape? Per-axis scale factors of the CT skin about the face's centre, in
/// the face frame's axes (u across, v up, w out), fitted jointly with the six rigid parameters to
/// fine's final point-to-plane residuals: a linear least-squares step from the fine pose, so a
/// rotation or a shift cannot absorb a stretch. A CT whose slice spacing is wrong is stretched
/// superior-inferiorly exactly so; a different head differs most in its proportions. The cell
/// tests see such a head only as residual structure, and with the eyes padded and the mouth taped
/// they lose the power to (docs/verdict.md, "A head of the wrong shape"). @file
#pragma once

#include <vector>

#include "facereg/core/types.hpp"
#include "facereg/fine/face_region.hpp"
#include "facereg/fine/fine.hpp"
#include "facereg/verdict/verdict.hpp"

namespace facereg {

struct ShapeScale {
  Vec3 scale = Vec3::Ones();           ///< s_u, s_v, s_w: the face is the CT skin stretched by these about its centre
  Vec3 standard_error = Vec3::Zero();  ///< of each, from the noise model (0 = not measured)
  size_t points = 0;                   ///< inliers the fit used
  /// One scale for all three axes and a uniform offset of the CT skin along its normals, fitted
  /// with the rigid pose instead of the three scales: the face is the CT skin (1 + d) its size and o
  /// off it. A camera whose depth scale is off by e sees the face (1 + e) its size (and (1 + e) as
  /// far), so `isotropic` reads 1 + e; a skin off the CT's iso-surface reads as the offset, not as
  /// a scale (docs/verdict.md, "The camera's depth scale").
  double isotropic = 1;
  double isotropic_se = 0;      ///< its standard error, as standard_error's (0 = not measured)
  double normal_offset_mm = 0;  ///< o: the camera's skin outside (+) or inside (-) the CT's
};

/// `fine` is the result on `camera_points` (camera mm); `sigma_mm` each point's expected residual
/// sigma (point_sigmas); `points_per_patch` how many fitted points share one noise-correlation
/// patch (>= 1, as predicted_spread_mm); `white_sigma_mm` the white share of each sigma
/// (point_white_sigmas; empty = none). Inliers |r| <= 3 sigma_i, each weighed by 1 / sigma_i^2.
/// The residual's derivative w.r.t. s_k is -n . e_k e_k^T (m - c) (m the matched CT point, c the
/// centroid of the matched points, e_k the face axis); the standard errors are those of the
/// Gauss-Newton covariance with the noise counted as predicted_pose_covariance counts it: the
/// correlated share of each sigma_i^2 once per patch, the white share once per point (a sandwich;
/// no white share: the covariance times points_per_patch). Not measured (scale 1, error 0) with
/// < 9 inliers or a singular fit.
ShapeScale shape_scale(const FineTarget& target, const FaceFrame& frame, const std::vector<Vec3>& camera_points, const FineResult& fine,
                       const std::vector<double>& sigma_mm, double points_per_patch, const std::vector<double>& white_sigma_mm = {});

/// Stores `shape` in `evidence` (shape_scale, its errors, depth_scale) with the distance of the
/// matched camera points' centroid from the camera centre (Evidence::face_range_mm).
void record_shape_scale(const ShapeScale& shape, const std::vector<Vec3>& camera_points, const FineResult& fine, Evidence& evidence);

/// The shape rule's evidence of a fit, as register_capture and the tracker both gather it:
/// shape_scale over `camera_points` counted per noise patch as `thresholds` count the misfit
/// (kept_points_per_patch of `evidence`, PatchUse::kMisfit), stored by record_shape_scale.
/// `sigma_mm`, `white_sigma_mm`: each point's sigma and its white share, point_sigmas and
/// point_white_sigmas of the fit (register_capture passes those its predicted spread weighed
/// with, the tracker computes them for it).
void gather_shape_scale(const FineTarget& target, const FaceFrame& frame, const std::vector<Vec3>& camera_points, const FineResult& fine,
                        const std::vector<double>& sigma_mm, const std::vector<double>& white_sigma_mm, const VerdictThresholds& thresholds,
                        Evidence& evidence);

}  // namespace facereg
