/// PCL baselines for the benchmark of issue 5: the published pipeline (landmark ICP, then
/// ICP with normals), keypoint pipelines (ISS3D / Harris3D / SIFT keypoints, FPFH descriptors,
/// sample-consensus prerejective alignment, then the same fine stage) and a PCL fine stage to
/// duel ours on identical clouds and starting pose.
///
/// This header is PCL-free: PCL lives only in src/baselines/*.cpp (library facereg_baselines).
/// Every function takes the camera face cloud (camera mm, x right, y down, z forward) and the
/// CT cloud (LPS mm) and returns ct_to_camera, like the pipeline. Internally PCL registers the
/// camera cloud (source) onto the CT cloud (target) and the result is inverted. @file
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "facereg/core/types.hpp"

namespace facereg::baselines {

/// Wall-clock seconds. total_s covers the whole call (conversion to PCL clouds, normals, trees,
/// coarse and fine), so it is >= coarse_s + fine_s.
struct StageTimes {
  double coarse_s = 0.0;
  double fine_s = 0.0;
  double total_s = 0.0;
};

/// The published fine stage: pcl::IterativeClosestPointWithNormals (point-to-plane LLS),
/// normals by pcl::NormalEstimation from k nearest neighbours. Everything else is PCL's default
/// (unbounded correspondence distance, transformation epsilon 0, no fitness epsilon), as published.
struct FineParams {
  int max_iterations = 150;
  int normal_neighbours = 10;
  double max_correspondence_mm = 0.0;   ///< <= 0: PCL's default (unbounded)
  double transformation_epsilon = 0.0;  ///< PCL's default
  /// Duel: use the clouds' own normals where present instead of estimating them (our fine stage
  /// gets the CT skin normals from the mesh; PCL should see the same).
  bool use_given_normals = false;
};

struct PclFineResult {
  Rigid ct_to_camera = Rigid::Identity();
  bool converged = false;      ///< PCL's hasConverged()
  int iterations = 0;          ///< ICP iterations run
  double fitness_rmse_mm = 0;  ///< sqrt(PCL getFitnessScore()) at the result (all source points)
  double prepare_s = 0;        ///< conversion, normals, target KD-tree
  double align_s = 0;          ///< align() only
};

/// The published fine stage alone from `initial_ct_to_camera` (fine-stage duel, step 6).
PclFineResult pcl_fine(const PointCloud& camera, const PointCloud& ct, const Rigid& initial_ct_to_camera, const FineParams& params = {});

/// The result of a coarse + fine baseline.
struct BaselineResult {
  std::string method;
  bool coarse_converged = false;  ///< the coarse algorithm reported success (ICP converged / SAC found a pose)
  bool fine_converged = false;
  Rigid coarse_ct_to_camera = Rigid::Identity();
  Rigid fine_ct_to_camera = Rigid::Identity();
  /// The coarse stage's own fitness, as the paper reported it: landmark ICP: sqrt(getFitnessScore())
  /// over the landmark clouds; keypoints: over the keypoint clouds.
  double coarse_fitness_rmse_mm = 0;
  double fine_fitness_rmse_mm = 0;  ///< sqrt(getFitnessScore()) of the fine ICP over the face clouds
  int fine_iterations = 0;
  int camera_features = 0;  ///< landmarks or keypoints found on the camera cloud
  int ct_features = 0;      ///< ... on the CT cloud
  StageTimes times;
};

/// (a) The published pipeline as published: pcl::IterativeClosestPoint on the two landmark
/// clouds (valid camera 27..47 vs valid CT 27..47 as unordered clouds: no correspondences given,
/// identity initial guess, 200 iterations, PCL defaults otherwise), then the fine stage on the
/// face clouds from that pose.
struct PublishedParams {
  int landmark_icp_iterations = 200;
  FineParams fine;
};
BaselineResult published_pipeline(const Landmarks3D& camera_landmarks, const Landmarks3D& ct_landmarks, const PointCloud& camera,
                                  const PointCloud& ct, const PublishedParams& params = {});

/// (b) Keypoint baselines. Both clouds are voxel-downsampled, normals estimated, keypoints
/// detected, FPFH computed at the keypoints (search surface: the downsampled cloud), and
/// pcl::SampleConsensusPrerejective aligns camera keypoints to CT keypoints; then the fine stage
/// (on the full clouds) from that pose; when SAC finds no pose the fine stage is skipped and the
/// result is the identity with coarse_converged = fine_converged = false. Defaults are the documented bench parameters
/// (docs/benchmarks.md, "Bench (issue 5)").
enum class Keypoint { ISS3D, Harris3D, SIFT };
std::string keypoint_name(Keypoint k);  ///< "ISS3D", "Harris3D", "SIFT"

struct KeypointParams {
  double voxel_mm = 2.0;          ///< VoxelGrid leaf for features
  double normal_radius_mm = 6.0;  ///< normals for keypoints and FPFH (radius search)
  double fpfh_radius_mm = 15.0;   ///< FPFH support radius
  /// ISS3D
  double iss_salient_radius_mm = 8.0;
  double iss_non_max_radius_mm = 5.0;
  double iss_gamma_21 = 0.975;
  double iss_gamma_32 = 0.975;
  int iss_min_neighbours = 5;
  /// Harris3D (HARRIS response on the normals)
  double harris_radius_mm = 8.0;
  double harris_threshold = 1e-4;
  /// SIFT on PointNormal with the curvature as the intensity (PCL's example)
  double sift_min_scale_mm = 2.0;
  int sift_octaves = 4;
  int sift_scales_per_octave = 5;
  double sift_min_contrast = 0.001;
  /// SampleConsensusPrerejective
  int sac_iterations = 50000;
  int sac_samples = 3;
  int sac_correspondence_randomness = 5;
  double sac_similarity = 0.9;
  double sac_max_correspondence_mm = 5.0;  ///< inlier distance (2.5 x voxel)
  double sac_inlier_fraction = 0.25;
  unsigned sac_seed = 5;  ///< std::srand seed (PCL draws with rand())
  FineParams fine;
};
BaselineResult keypoint_pipeline(Keypoint keypoint, const PointCloud& camera, const PointCloud& ct, const KeypointParams& params = {});

/// Root-mean-square distance from each camera point mapped by camera_to_ct = inverse(ct_to_camera)
/// to its nearest CT point (all camera points, no cap): the uniform RMSE of the bench tables.
class SurfaceDistance {
 public:
  explicit SurfaceDistance(const PointCloud& ct);
  ~SurfaceDistance();
  SurfaceDistance(const SurfaceDistance&) = delete;
  SurfaceDistance& operator=(const SurfaceDistance&) = delete;
  double rmse_mm(const PointCloud& camera, const Rigid& ct_to_camera) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facereg::baselines
