/// Coarse registration: the eye and nose landmarks (dlib 27..47) found on both sides, paired by
/// index, fitted by a closed-form rigid transform (Umeyama, no scale). Needs no prior pose.
///
/// The two landmark sets come from different pictures (the CT's normal-angle render and the
/// camera's colour frame), so a few pairs disagree by more than the detector's usual scatter.
/// Outliers are rejected by an exhaustive RANSAC over all triples of pairs (21 pairs give at most
/// 1330 triples: deterministic and < 1 ms), then the fit is refined on the consensus set. @file
#pragma once

#include <string>
#include <vector>

#include "facereg/core/types.hpp"

namespace facereg {

struct CoarseOptions {
  /// A pair is an inlier when its residual after the fit is below this (mm). The two pictures are
  /// different modalities (a normal-angle render of the CT skin, a colour photo), and dlib's shape
  /// model slides along weak edges differently on each: at the true pose the pairs 27..47
  /// disagree by 2-11 mm (median ~6 mm, measured over the simulated pose set), a few by 20+ mm.
  /// 12 mm keeps the former and drops the latter. Coarse only has to land inside the fine
  /// stage's capture range (measured: fine recovers from 18 deg / 45 mm TRE).
  double inlier_threshold_mm = 12.0;
  /// Fewer consensus pairs than this and the pose is not trusted (6 points over 3 of the 4
  /// groups eyes/bridge/nose base is well conditioned; 3 is the bare minimum).
  int min_inliers = 6;
  int first_id = kRegistrationFirst;
  int last_id = kRegistrationLast;
};

struct CoarseResult {
  bool ok = false;
  std::string reason;                      ///< why not ok
  Rigid ct_to_camera = Rigid::Identity();  ///< CT LPS mm -> camera mm
  std::vector<int> ids;                    ///< landmark ids present on both sides
  std::vector<int> inlier_ids;             ///< the consensus set the final fit used
  std::vector<double> residuals_mm;        ///< |T ct - cam| per entry of `ids`, after the final fit
  double rms_mm = 0;                       ///< over inliers
};

/// Least-squares rigid transform mapping src[i] onto dst[i] (Eigen::umeyama, scaling off).
Rigid fit_rigid(const std::vector<Vec3>& src, const std::vector<Vec3>& dst);

CoarseResult coarse_register(const Landmarks3D& ct, const Landmarks3D& camera, const CoarseOptions& options = {});

}  // namespace facereg
