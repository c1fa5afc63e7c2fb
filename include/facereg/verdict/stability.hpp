/// How well the capture pins the transform down where it matters, inside the head: a grouped
/// jackknife of the fine stage. The face points are cut into 4 x 4 equal-count blocks in the face
/// frame; the fine pose without each block in turn (one Newton step of fine's own objective from
/// the final pose, which agrees with re-running fine to a few per cent) and the spread of those
/// poses at points inside the head estimate the standard error of the target registration error,
/// with 15 degrees of freedom (the four quadrants it replaced had 3: their estimate scattered by
/// a factor ~2 either way and refused right fits at 2x noise). A face the CT skin matches rigidly
/// moves the pose as its noise predicts (the spread is ~1 x predicted_spread_mm below); a
/// different or deformed face pulls each block's fit its own way, which the surface residuals
/// alone can hide when the rigid fit absorbs the misfit. @file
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
  int groups = 0;                  ///< blocks with points (each left out once)
  double tre_spread_mm = 0;        ///< max over the probes of the jackknife standard error of the position
  int fine_iterations = 0;         ///< over all the re-runs (JackknifeOptions::rerun)
  double predicted_spread_mm = 0;  ///< predicted_spread_mm(), when the caller computed it
};

struct JackknifeOptions {
  /// Blocks of the face frame: `columns` equal-count strips in u, each cut into `rows` equal-count
  /// blocks in v. The grouped jackknife's variance has (blocks - 1) degrees of freedom.
  int columns = 4;
  int rows = 4;
  /// Re-run fine without each block (the reference the default is checked against, in the tests and
  /// the envelope study's --diagnose) instead of one Newton step of fine's objective from the final
  /// pose (the default: no fine run, ~1 ms for 16 blocks).
  bool rerun = false;
};

/// Block of each camera point (0 .. columns x rows - 1), in the CT face frame at `ct_to_camera`.
std::vector<int> face_blocks(const FaceFrame& frame, const std::vector<Vec3>& camera_points, const Rigid& ct_to_camera, int columns,
                             int rows);

/// `fine` is the result on `camera_points` (camera mm) with options `options`.
Stability jackknife_stability(const FineTarget& target, const FaceFrame& frame, const std::vector<Vec3>& camera_points,
                              const FineResult& fine, const FineOptions& options, const std::vector<Vec3>& probes_ct,
                              const JackknifeOptions& jackknife = {});

/// 6 x 6, the covariance of a small rigid motion (w, t): rotation w (rad) then translation t (mm).
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

/// The Gauss-Newton covariance of the fine pose that the sensor noise alone gives it: of the small
/// motion (w, t) of the posed CT, x -> x + w x x + t in camera mm, from the point-to-plane fit
/// (each inlier, |r| <= 3 sigma_i, weighed by 1 / sigma_i^2), times `points_per_patch` (how many of
/// the fitted points share one noise-correlation patch, >= 1) for the correlated share of each
/// sigma_i^2: `white_sigma_mm` (point_white_sigmas; empty = none) is the share that is independent
/// from point to point and counts once per point (a sandwich H^-1 J^T W C W J H^-1). All infinite
/// when the fit has fewer than 6 inliers or does not pin the pose down.
Matrix6 predicted_pose_covariance(const FineTarget& target, const std::vector<Vec3>& camera_points, const FineResult& fine,
                                  const std::vector<double>& sigma_mm, double points_per_patch,
                                  const std::vector<double>& white_sigma_mm = {});

/// Max over `points_ct` (CT mm, carried to the camera by `ct_to_camera`) of sqrt(trace) of the 3 x 3
/// covariance of the position that `cov` (predicted_pose_covariance) gives them.
double spread_at_mm(const Matrix6& cov, const Rigid& ct_to_camera, const std::vector<Vec3>& points_ct);

/// How far a uniform offset of the camera's skin along the CT normals (the iso-level's choice, partial
/// volume, a sensor reading into the skin) moves the fine pose: the motion (w, t) per mm of offset,
/// x -> x + w x x + t in camera mm, of the same point-to-plane fit predicted_pose_covariance weighs
/// (inliers |r| <= 3 sigma_i, 1 / sigma_i^2), -H^-1 J^T W 1. The residual keeps nothing of such an
/// offset: the face moved along its normals is, to the fit, a near-translation (docs/verdict.md, "A
/// uniform skin offset in `precision`"). Zero when the fit has fewer than 6 inliers.
Vector6 skin_offset_pose_shift(const FineTarget& target, const std::vector<Vec3>& camera_points, const FineResult& fine,
                               const std::vector<double>& sigma_mm);

/// Max over `points_ct` (carried to the camera by `ct_to_camera`) of how far the pose motion
/// `per_mm` (skin_offset_pose_shift) moves them: the target shift per mm of skin offset.
double skin_offset_shift_mm(const Vector6& per_mm, const Rigid& ct_to_camera, const std::vector<Vec3>& points_ct);

/// The standard error of the positions inside the head that the sensor noise alone gives the fine
/// pose, with no re-run: the Gauss-Newton covariance of the point-to-plane fit (each inlier,
/// |r| <= 3 sigma_i, weighed by 1 / sigma_i^2), the correlated noise counted once per
/// `points_per_patch` points and `white_sigma_mm` once per point (predicted_pose_covariance),
/// carried to the probes. Max over the probes of
/// sqrt(trace), as the jackknife. It has no sampling scatter of its own, but knows only the noise the
/// model expects: a shape misfit is the jackknife's to see (the verdict tests their ratio).
double predicted_spread_mm(const FineTarget& target, const std::vector<Vec3>& camera_points, const FineResult& fine,
                           const std::vector<double>& sigma_mm, double points_per_patch, const std::vector<Vec3>& probes_ct,
                           const std::vector<double>& white_sigma_mm = {});

}  // namespace facereg
