#include "facereg/verdict/shape_scale.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "noise_sandwich.hpp"

namespace facereg {

ShapeScale shape_scale(const FineTarget& target, const FaceFrame& frame, const std::vector<Vec3>& cam_pts, const FineResult& fine,
                       const std::vector<double>& sigma_mm, double points_per_patch, const std::vector<double>& white_sigma_mm) {
  using Vec9 = Eigen::Matrix<double, 9, 1>;
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  using Vec8 = Eigen::Matrix<double, 8, 1>;
  using Mat8 = Eigen::Matrix<double, 8, 8>;
  using Mat10 = Eigen::Matrix<double, 10, 10>;
  ShapeScale out;
  // In the CT frame: the camera points mapped by the fine pose against the matched skin.
  const Rigid cam_to_ct = fine.ct_to_camera.inverse();
  std::vector<size_t> used;
  Vec3 centre = Vec3::Zero();
  for (size_t i = 0; i < cam_pts.size() && i < fine.match.size() && i < fine.residual_mm.size() && i < sigma_mm.size(); ++i) {
    const int m = fine.match[i];
    if (m < 0 || !(sigma_mm[i] > 0) || !(std::abs(fine.residual_mm[i]) <= 3.0 * sigma_mm[i])) continue;
    used.push_back(i);
    centre += target.points[m].cast<double>();
  }
  if (used.size() < 9) return out;
  centre /= static_cast<double>(used.size());
  // Residual r = n . (q - m). Moving the camera points by w x (q - c) + t changes it by
  // ((q - c) x n) . w + n . t; the CT skin stretched by 1 + d_k along e_k about c moves m by
  // d_k e_k e_k^T (m - c), which changes it by -d_k (n . e_k) (e_k . (m - c)); the CT skin moved
  // by o along its normals changes it by -o (the tenth parameter, for the depth scale below).
  // Their normal equations and the noise's count (the correlated share once per patch, the
  // quantisation once per point) accumulated as predicted_pose_covariance's (noise_sandwich.hpp).
  NoiseSandwich<10> fit(points_per_patch);
  Vec9 grad = Vec9::Zero();
  double grad_o = 0;
  for (size_t i : used) {
    const int m = fine.match[i];
    const Vec3 q = cam_to_ct * cam_pts[i];
    const Vec3 p = target.points[m].cast<double>();
    const Vec3 n = target.normals[m].cast<double>();
    const double r = n.dot(q - p);
    Eigen::Matrix<double, 10, 1> j;
    j.head<3>() = (q - centre).cross(n);
    j.segment<3>(3) = n;
    for (int k = 0; k < 3; ++k) j[6 + k] = -n.dot(frame.axes.col(k)) * frame.axes.col(k).dot(p - centre);
    j[9] = -1;
    fit.add(j, sigma_mm[i], i < white_sigma_mm.size() ? white_sigma_mm[i] : 0.0);
    const double w = 1.0 / (sigma_mm[i] * sigma_mm[i]);
    grad.noalias() += w * r * j.head<9>();
    grad_o -= w * r;
  }
  const Mat9 info = fit.info.topLeftCorner<9, 9>();
  const Eigen::LDLT<Mat9> ldlt(info);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return out;
  const Vec9 x = ldlt.solve(-grad);
  const Mat9 cov = sandwich_covariance(ldlt, Mat9(fit.meat.topLeftCorner<9, 9>()));
  if (!x.allFinite() || !cov.allFinite()) return out;
  out.points = used.size();
  for (int k = 0; k < 3; ++k) {
    out.scale[k] = 1.0 + x[6 + k];
    out.standard_error[k] = std::sqrt(std::max(0.0, cov(6 + k, 6 + k)));
  }
  // The camera's depth scale: one isotropic scale (d_u = d_v = d_w = d, the three columns summed)
  // with a uniform offset o of the CT skin along its normals free beside it. A depth scale error of
  // the camera is the scale exactly; a skin off the CT's iso-surface (an iso-value's choice, the
  // target shift it causes ~ o) is the offset, which with o held at 0 read as a scale of up to
  // 0.8 % for o = 0.5 mm (facereg_depth_bias_study). Freeing it costs ~10 % of the standard error.
  Eigen::Matrix<double, 8, 9> b = Eigen::Matrix<double, 8, 9>::Zero();
  b.leftCols<6>().setIdentity();
  b.block<1, 3>(6, 6).setOnes();
  // The ten parameters' matrix as the eight's: the scales summed, the offset's row and column kept.
  const auto eight = [&b](const Mat10& m) {
    Mat8 r = b * m.topLeftCorner<9, 9>() * b.transpose();
    const Vec8 with_o = b * m.col(9).head<9>();
    r.block<8, 1>(0, 7) = with_o;
    r.block<1, 8>(7, 0) = with_o.transpose();
    r(7, 7) = m(9, 9);
    return r;
  };
  Vec8 grad8 = b * grad;
  grad8[7] = grad_o;
  const Eigen::LDLT<Mat8> ldlt8(eight(fit.info));
  if (ldlt8.info() != Eigen::Success || !ldlt8.isPositive()) return out;
  const Vec8 x8 = ldlt8.solve(-grad8);
  const double var8 = sandwich_covariance(ldlt8, eight(fit.meat))(6, 6);
  if (!x8.allFinite() || !std::isfinite(var8)) return out;
  out.isotropic = 1.0 + x8[6];
  out.isotropic_se = std::sqrt(std::max(0.0, var8));
  out.normal_offset_mm = x8[7];
  return out;
}

void record_shape_scale(const ShapeScale& shape, const std::vector<Vec3>& camera_points, const FineResult& fine, Evidence& e) {
  e.shape_scale = shape.scale;
  e.shape_scale_se = shape.standard_error;
  e.depth_scale = shape.isotropic;
  e.depth_scale_se = shape.isotropic_se;
  e.depth_scale_skin_offset_mm = shape.normal_offset_mm;
  Vec3 sum = Vec3::Zero();
  size_t n = 0;
  for (size_t i = 0; i < camera_points.size() && i < fine.match.size(); ++i)
    if (fine.match[i] >= 0) {
      sum += camera_points[i];
      ++n;
    }
  e.face_range_mm = n ? (sum / static_cast<double>(n)).norm() : 0.0;
}

void gather_shape_scale(const FineTarget& target, const FaceFrame& frame, const std::vector<Vec3>& camera_points, const FineResult& fine,
                        const std::vector<double>& sigma_mm, const std::vector<double>& white_sigma_mm, const VerdictThresholds& t,
                        Evidence& e) {
  const ShapeScale shape =
      shape_scale(target, frame, camera_points, fine, sigma_mm, kept_points_per_patch(e, t, PatchUse::kMisfit), white_sigma_mm);
  record_shape_scale(shape, camera_points, fine, e);
}

}  // namespace facereg
