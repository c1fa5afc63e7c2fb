#include "facereg/verdict/stability.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Cholesky>

#include "../core/rigid_step.hpp"
#include "facereg/core/parallel.hpp"
#include "facereg/core/select.hpp"
#include "noise_sandwich.hpp"

namespace facereg {

std::vector<Vec3> interior_probe_points(const Mesh& skin, double inset_mm) {
  Eigen::AlignedBox3d box;
  for (const Vec3f& v : skin.vertices) box.extend(v.cast<double>());
  if (box.isEmpty()) return {};
  const Vec3 c = box.center();
  const Vec3 half = (0.5 * box.sizes() - Vec3::Constant(inset_mm)).cwiseMax(0.0);
  std::vector<Vec3> probes{c};
  for (int axis = 0; axis < 3; ++axis)
    for (double side : {-1.0, 1.0}) {
      Vec3 p = c;
      p[axis] += side * half[axis];
      probes.push_back(p);
    }
  return probes;
}

std::vector<int> face_blocks(const FaceFrame& frame, const std::vector<Vec3>& cam_pts, const Rigid& ct_to_camera, int columns, int rows) {
  // Equal-count columns in u, then equal-count rows in v within each column: every block holds
  // 1 / (columns x rows) of the points, however the face is turned or cropped.
  const Rigid cam_to_ct = ct_to_camera.inverse();
  std::vector<Eigen::Vector2d> uv;
  uv.reserve(cam_pts.size());
  for (const Vec3& p : cam_pts) uv.push_back(frame.local(cam_to_ct * p).head<2>());
  std::vector<size_t> order(cam_pts.size());
  std::iota(order.begin(), order.end(), size_t{0});
  auto by = [&](int k) { return [&uv, k](size_t a, size_t b) { return uv[a][k] < uv[b][k]; }; };
  std::sort(order.begin(), order.end(), by(0));
  std::vector<int> block(cam_pts.size(), 0);
  const size_t n = order.size();
  for (int c = 0; c < columns; ++c) {
    const auto first = order.begin() + static_cast<std::ptrdiff_t>(n * c / columns);
    const auto last = order.begin() + static_cast<std::ptrdiff_t>(n * (c + 1) / columns);
    std::sort(first, last, by(1));
    const size_t m = static_cast<size_t>(last - first);
    for (size_t k = 0; k < m; ++k) block[first[k]] = c * rows + static_cast<int>(k * rows / m);
  }
  return block;
}

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

// The fine pose without each block, by one Newton step of fine's own objective (Geman-McClure
// on the point-to-plane residuals of its final correspondences) from the final pose: the
// converged full fit has gradient ~0, so leaving block b out leaves -g_b, and the fit of the rest
// moves by (H - H_b)^-1 g_b to first order. H is the objective's Hessian (rho''(r) = k^4 (k^2 -
// 3 r^2) / (k^2 + r^2)^3), not fine's IRLS weights (k^2 / (k^2 + r^2))^2: at k = 3 sigma those are
// 1.36 x larger on Gaussian noise, and a step with them stops 0.73 of the way to where a re-run
// converges (measured: docs/verdict.md). Correspondences sliding is second order.
std::vector<Rigid> one_step_leave_outs(const FineTarget& target, const std::vector<Vec3>& cam_pts, const FineResult& fine,
                                       const FineOptions& o, const std::vector<int>& block, int blocks) {
  const Rigid a = fine.ct_to_camera.inverse();
  Vec3 pivot = Vec3::Zero();
  for (const Vec3& p : cam_pts) pivot += a * p;
  pivot /= static_cast<double>(std::max<size_t>(1, cam_pts.size()));
  std::vector<Mat6> h(blocks, Mat6::Zero());
  std::vector<Vec6> g(blocks, Vec6::Zero());
  for (size_t i = 0; i < cam_pts.size() && i < fine.match.size(); ++i) {
    const int j = fine.match[i];
    if (j < 0) continue;
    const Vec3 q = a * cam_pts[i];
    const Vec3 n = target.normals[j].cast<double>();
    const double r = n.dot(q - target.points[j].cast<double>());
    // Fine's per-point objective at its final bound: rho(r; k_i) / sigma_i^2 (fine.cpp), with the
    // sigma_i fine weighed with when it carried them.
    const double sigma = i < fine.point_sigma_mm.size() ? static_cast<double>(fine.point_sigma_mm[i])
                         : o.point_sigma_mm             ? o.point_sigma_mm(cam_pts[i], a.linear().transpose() * n)
                                                        : o.noise_sigma_mm;
    const double k = std::max(o.kernel_sigmas * sigma, o.final_max_distance_mm / 3.0);
    const double k2 = k * k;
    const double d = k2 + r * r;
    const double w = k2 * k2 / (d * d) / (sigma * sigma);                                 // rho'(r) / r
    const double curvature = k2 * k2 * (k2 - 3 * r * r) / (d * d * d) / (sigma * sigma);  // rho''(r)
    Vec6 jac;
    jac << (q - pivot).cross(n), n;
    h[block[i]].noalias() += curvature * jac * jac.transpose();
    g[block[i]].noalias() += w * r * jac;
  }
  Mat6 h_all = Mat6::Zero();
  Vec6 g_all = Vec6::Zero();
  for (int b = 0; b < blocks; ++b) {
    h_all += h[b];
    g_all += g[b];
  }
  std::vector<Rigid> out;
  for (int b = 0; b < blocks; ++b) {
    const Eigen::LDLT<Mat6> ldlt(h_all - h[b]);
    const Vec6 xi = ldlt.solve(-(g_all - g[b]));
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !xi.allFinite()) continue;  // no minimum without b
    out.push_back((rigid_step(xi, pivot) * a).inverse());                                  // fine's step, as fine applies it
  }
  return out;
}

// The same by re-running fine without each block (from the final pose, converged bound): the
// reference the one-step estimate is checked against.
std::vector<Rigid> rerun_leave_outs(const FineTarget& target, const std::vector<Vec3>& cam_pts, const FineResult& fine,
                                    const FineOptions& options, const std::vector<int>& block, int blocks, int* iterations) {
  FineOptions o = options;
  o.initial_max_distance_mm = o.final_max_distance_mm;  // re-runs start converged
  std::vector<std::pair<int, FineResult>> runs;
  for (int b = 0; b < blocks; ++b) runs.push_back({b, {}});
  for_each_parallel(runs, default_workers(), [&](std::pair<int, FineResult>& run) {
    std::vector<Vec3> kept;
    kept.reserve(cam_pts.size());
    for (size_t i = 0; i < cam_pts.size(); ++i)
      if (block[i] != run.first) kept.push_back(cam_pts[i]);
    if (kept.size() < cam_pts.size()) run.second = fine_register(target, kept, fine.ct_to_camera, o);
  });
  std::vector<Rigid> out;
  for (const auto& [b, r] : runs) {
    if (r.source_points == 0) continue;  // an empty block: nothing left out
    *iterations += r.iterations;
    out.push_back(r.ct_to_camera);
  }
  return out;
}

// The verdict's rows of a fit: each inlier (|r| <= 3 sigma_i) with its derivative against the small
// motion (w, t) of the posed CT skin, ((x x n), n) in camera mm; `row(i, j)` for each. Returns how many.
template <class Row>
size_t for_each_fitted_row(const FineTarget& target, const std::vector<Vec3>& cam_pts, const FineResult& fine,
                           const std::vector<double>& sigma_mm, Row row) {
  const Mat3 rot = fine.ct_to_camera.linear();
  size_t used = 0;
  for (size_t i = 0; i < cam_pts.size() && i < fine.match.size() && i < sigma_mm.size(); ++i) {
    const int m = fine.match[i];
    if (m < 0 || !(std::abs(fine.residual_mm[i]) <= 3.0 * sigma_mm[i])) continue;
    const Vec3 x = fine.ct_to_camera * target.points[m].cast<double>();
    const Vec3 n = rot * target.normals[m].cast<double>();
    Vec6 j;
    j << x.cross(n), n;
    row(i, j);
    ++used;
  }
  return used;
}

}  // namespace

Stability jackknife_stability(const FineTarget& target, const FaceFrame& frame, const std::vector<Vec3>& cam_pts, const FineResult& fine,
                              const FineOptions& options, const std::vector<Vec3>& probes, const JackknifeOptions& jo) {
  Stability s;
  if (cam_pts.empty() || probes.empty() || jo.columns < 1 || jo.rows < 1) return s;
  const int blocks = jo.columns * jo.rows;
  const std::vector<int> block = face_blocks(frame, cam_pts, fine.ct_to_camera, jo.columns, jo.rows);
  const std::vector<Rigid> leave_outs = jo.rerun ? rerun_leave_outs(target, cam_pts, fine, options, block, blocks, &s.fine_iterations)
                                                 : one_step_leave_outs(target, cam_pts, fine, options, block, blocks);
  s.groups = static_cast<int>(leave_outs.size());
  if (s.groups < 2) return s;
  // Grouped jackknife: var = (g - 1) / g * sum |d_b - mean d|^2, d_b = T_without_b p - T p.
  const double g = s.groups;
  for (const Vec3& probe : probes) {
    std::vector<Vec3> d;
    for (const Rigid& t : leave_outs) d.push_back(t * probe - fine.ct_to_camera * probe);
    Vec3 mean = Vec3::Zero();
    for (const Vec3& x : d) mean += x / g;
    double ss = 0;
    for (const Vec3& x : d) ss += (x - mean).squaredNorm();
    s.tre_spread_mm = std::max(s.tre_spread_mm, std::sqrt((g - 1) / g * ss));
  }
  return s;
}

Matrix6 predicted_pose_covariance(const FineTarget& target, const std::vector<Vec3>& cam_pts, const FineResult& fine,
                                  const std::vector<double>& sigma_mm, double points_per_patch, const std::vector<double>& white_sigma_mm) {
  // Small motion (w, t) of the posed CT skin: x -> x + w x x + t; the point-to-plane residual
  // n . (x - p) changes by (x x n) . w + n . t. Weighed by 1 / sigma_i^2 (H = J^T W J), the fit's
  // covariance is the sandwich H^-1 (J^T W C W J) H^-1 with C the noise's: its correlated part
  // (stereo noise and, the conservative side, the CT model's smooth error) counts once per
  // patch of points_per_patch points, its white part (quantisation) once per point
  // (noise_sandwich.hpp, shared with shape_scale). All correlated (no white sigmas) is
  // points_per_patch x H^-1, as before.
  NoiseSandwich<6> fit(points_per_patch);
  const size_t used = for_each_fitted_row(target, cam_pts, fine, sigma_mm, [&](size_t i, const Vec6& j) {
    fit.add(j, sigma_mm[i], i < white_sigma_mm.size() ? white_sigma_mm[i] : 0.0);
  });
  const Mat6 unknown = Mat6::Constant(std::numeric_limits<double>::infinity());
  if (used < 6) return unknown;
  const Eigen::LDLT<Mat6> ldlt(fit.info);
  if (ldlt.info() != Eigen::Success) return unknown;
  return sandwich_covariance(ldlt, fit.meat);
}

Vector6 skin_offset_pose_shift(const FineTarget& target, const std::vector<Vec3>& cam_pts, const FineResult& fine,
                               const std::vector<double>& sigma_mm) {
  // The residual n . (x - p) of a camera skin moved out by d along the normals is -d at every point;
  // the 6-DoF fit answers with H^-1 J^T W d (predicted_pose_covariance's J and W).
  Mat6 h = Mat6::Zero();
  Vec6 g = Vec6::Zero();
  const size_t used = for_each_fitted_row(target, cam_pts, fine, sigma_mm, [&](size_t i, const Vec6& j) {
    const double w = 1.0 / (sigma_mm[i] * sigma_mm[i]);
    h.noalias() += w * j * j.transpose();
    g.noalias() += w * j;
  });
  if (used < 6) return Vec6::Zero();
  const Eigen::LDLT<Mat6> ldlt(h);
  const Vec6 xi = ldlt.solve(g);
  return ldlt.info() == Eigen::Success && xi.allFinite() ? xi : Vec6::Zero();
}

double skin_offset_shift_mm(const Vector6& per_mm, const Rigid& ct_to_camera, const std::vector<Vec3>& points_ct) {
  double worst = 0;
  for (const Vec3& point : points_ct) {
    const Vec3 p = ct_to_camera * point;
    worst = std::max(worst, (per_mm.head<3>().cross(p) + per_mm.tail<3>()).norm());
  }
  return worst;
}

double spread_at_mm(const Matrix6& cov, const Rigid& ct_to_camera, const std::vector<Vec3>& points_ct) {
  if (!cov.allFinite()) return std::numeric_limits<double>::infinity();
  double worst = 0;
  for (const Vec3& point : points_ct) {
    const Vec3 p = ct_to_camera * point;
    Eigen::Matrix<double, 3, 6> a;
    Mat3 cross_p;  // cross_p * w = p x w
    cross_p << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    a << -cross_p, Mat3::Identity();  // displacement of p: w x p + t
    worst = std::max(worst, (a * cov * a.transpose()).trace());
  }
  return std::sqrt(worst);
}

double predicted_spread_mm(const FineTarget& target, const std::vector<Vec3>& cam_pts, const FineResult& fine,
                           const std::vector<double>& sigma_mm, double points_per_patch, const std::vector<Vec3>& probes,
                           const std::vector<double>& white_sigma_mm) {
  return spread_at_mm(predicted_pose_covariance(target, cam_pts, fine, sigma_mm, points_per_patch, white_sigma_mm), fine.ct_to_camera,
                      probes);
}

}  // namespace facereg
