/// Fine registration: rigid point-to-plane ICP of the camera face points onto the CT skin.
/// Gauss-Newton on the 6 rigid DoF, Geman-McClure kernel with its scale from the expected sensor
/// noise, correspondences bounded by a distance that shrinks over the iterations, and only
/// correspondences on CT skin facing the camera. The CT side (points, normals, KD-tree) is built
/// once into a FineTarget and reused for every capture. @file
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "facereg/core/types.hpp"
#include "facereg/fine/point_index.hpp"

namespace facereg {

struct FineTarget {
  std::vector<Vec3f> points;                ///< CT skin, LPS mm
  std::vector<Vec3f> normals;               ///< outward unit normals
  std::shared_ptr<const PointIndex> index;  ///< over `points`; shared: copies of a target are cheap
  /// fine_target_key of `points` and `normals`, computed once by make_fine_target (0: not computed),
  /// so that a cache built on the target (SurfaceSearchTurns) is checked against it for free. Like
  /// `index`, it is of the points as built: a target whose points or normals change needs both anew.
  uint64_t key = 0;
  size_t size() const { return points.size(); }
};

/// `ct_skin` must carry normals. Throws std::invalid_argument otherwise.
FineTarget make_fine_target(const PointCloud& ct_skin);

/// FNV-1a over the target's points and normals (their bytes and counts): never 0.
uint64_t fine_target_key(const FineTarget& target);

struct FineOptions {
  int max_iterations = 40;
  /// Correspondence bound: starts at the coarse stage's error budget and shrinks by `shrink` per
  /// iteration down to `final_max_distance_mm` (~6 sigma of the sensor noise at 700 mm, so no
  /// genuine point is cut off but a tube or a bump is).
  double initial_max_distance_mm = 12.0;
  double final_max_distance_mm = 4.0;
  double shrink = 0.75;
  /// Expected point-to-plane residual scale (sensor + model noise, mm): the Geman-McClure scale is
  /// kernel_sigmas * noise_sigma_mm at the end (and max(that, bound / 3) while the bound shrinks),
  /// inliers are |r| <= inlier_sigmas * noise_sigma_mm.
  double noise_sigma_mm = 0.5;
  double kernel_sigmas = 3.0;
  double inlier_sigmas = 3.0;
  /// Per point: the expected point-to-plane sigma (mm) of camera point p (camera mm) on skin of
  /// unit normal n (camera frame, its matched CT normal under the current pose); set, it replaces
  /// noise_sigma_mm for that point's kernel scale, IRLS weight (1 / sigma_i^2) and inlier test
  /// (NoiseModel::point_sigma_mm, verdict.hpp). Empty: noise_sigma_mm for every point.
  std::function<double(const Vec3& p, const Vec3& n)> point_sigma_mm;
  /// Converged when an update moves less than this (rotation rad, translation mm) once the bound
  /// has reached its final value.
  double rotation_tolerance_rad = 5e-5;  ///< 5 um at 100 mm from the face
  double translation_tolerance_mm = 5e-3;
  /// Correspondences cycling between sets at the final bound (a step turning back on the one before)
  /// are frozen, and fine converges on them, when the step is shorter than this many standard errors
  /// of the pose (Mahalanobis length under fine's weights, which ignore the noise's correlation: the
  /// verdict's predicted spread is larger); a longer cycle runs out of iterations. 0: never frozen.
  double settle_max_step_se = 1.0;
  int min_correspondences = 50;
};

struct FineResult {
  Rigid ct_to_camera = Rigid::Identity();
  int iterations = 0;
  bool converged = false;
  std::string convergence;  ///< "converged", "max_iterations", "too_few_correspondences", "degenerate"
  /// Converged on correspondences frozen after they oscillated (FineOptions::settle_max_step_se).
  bool settled = false;
  size_t source_points = 0;
  size_t correspondences = 0;  ///< within the final bound, on skin facing the camera
  size_t inliers = 0;          ///< |r| <= inlier_sigmas * noise_sigma_mm
  double inlier_fraction = 0;  ///< inliers / source_points
  double inlier_rmse_mm = 0;
  double final_max_distance_mm = 0;
  /// Per source point at the final pose: the target index (-1: none within the final bound) and
  /// the signed point-to-plane residual (mm, > 0 = camera point in front of the skin; NaN: none).
  std::vector<int> match;
  std::vector<float> residual_mm;
  /// Per source point, when FineOptions::point_sigma_mm was set: the expected sigma (mm) fine weighed
  /// its final match with -- its own, taken at its first match in the final bound and kept -- for the
  /// verdict and the jackknife to use as they are (point_sigmas, verdict.hpp); NaN: no final match.
  /// Empty when fine used noise_sigma_mm for every point.
  std::vector<float> point_sigma_mm;
};

FineResult fine_register(const FineTarget& target, const std::vector<Vec3>& camera_points, const Rigid& initial_ct_to_camera,
                         const FineOptions& options = {});

}  // namespace facereg
