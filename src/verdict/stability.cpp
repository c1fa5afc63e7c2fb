#include "facereg/verdict/stability.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "facereg/core/parallel.hpp"
#include "facereg/core/select.hpp"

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

Stability jackknife_stability(const FineTarget& target, const FaceFrame& frame, const std::vector<Vec3>& cam_pts, const FineResult& fine,
                              const FineOptions& options, const std::vector<Vec3>& probes) {
  Stability s;
  if (cam_pts.empty() || probes.empty()) return s;
  // Quadrants about the median face-frame u and v of the points, so each holds about a quarter.
  const Rigid cam_to_ct = fine.ct_to_camera.inverse();
  std::vector<Eigen::Vector2d> uv;
  uv.reserve(cam_pts.size());
  for (const Vec3& p : cam_pts) uv.push_back(frame.local(cam_to_ct * p).head<2>());
  auto median_of = [&](int k) {
    std::vector<double> v;
    v.reserve(uv.size());
    for (const auto& q : uv) v.push_back(q[k]);
    return median(std::move(v));
  };
  const double mu = median_of(0), mv = median_of(1);
  auto quadrant = [&](size_t i) { return (uv[i].x() > mu ? 1 : 0) + (uv[i].y() > mv ? 2 : 0); };

  // Re-runs start converged: the correspondence bound starts at its final value.
  FineOptions o = options;
  o.initial_max_distance_mm = o.final_max_distance_mm;
  // The four re-runs are independent: one per worker thread.
  struct LeaveOut {
    int quadrant = 0;
    bool ran = false;
    FineResult result;
  };
  std::vector<LeaveOut> runs(4);
  for (int q = 0; q < 4; ++q) runs[q].quadrant = q;
  for_each_parallel(runs, default_workers(), [&](LeaveOut& run) {
    std::vector<Vec3> kept;
    kept.reserve(cam_pts.size());
    for (size_t i = 0; i < cam_pts.size(); ++i)
      if (quadrant(i) != run.quadrant) kept.push_back(cam_pts[i]);
    if (kept.size() == cam_pts.size()) return;  // empty quadrant: nothing left out
    run.result = fine_register(target, kept, fine.ct_to_camera, o);
    run.ran = true;
  });
  std::vector<std::vector<Vec3>> displacement(probes.size());  // T_without_q p - T p, per quadrant
  for (const LeaveOut& run : runs) {
    if (!run.ran) continue;
    s.fine_iterations += run.result.iterations;
    ++s.groups;
    for (size_t k = 0; k < probes.size(); ++k)
      displacement[k].push_back(run.result.ct_to_camera * probes[k] - fine.ct_to_camera * probes[k]);
  }
  if (s.groups < 2) return s;
  // Grouped jackknife: var = (g - 1) / g * sum |d_q - mean d|^2.
  const double g = s.groups;
  for (const auto& d : displacement) {
    Vec3 mean = Vec3::Zero();
    for (const Vec3& x : d) mean += x / g;
    double ss = 0;
    for (const Vec3& x : d) ss += (x - mean).squaredNorm();
    s.tre_spread_mm = std::max(s.tre_spread_mm, std::sqrt((g - 1) / g * ss));
  }
  return s;
}

double predicted_spread_mm(const FineTarget& target, const std::vector<Vec3>& cam_pts, const FineResult& fine,
                           const std::vector<double>& sigma_mm, double points_per_patch, const std::vector<Vec3>& probes) {
  // Small motion (w, t) of the posed CT skin: x -> x + w x x + t; the point-to-plane residual
  // n . (x - p) changes by (x x n) . w + n . t.
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  Mat6 info = Mat6::Zero();
  const Mat3 rot = fine.ct_to_camera.linear();
  size_t used = 0;
  for (size_t i = 0; i < cam_pts.size() && i < fine.match.size() && i < sigma_mm.size(); ++i) {
    const int m = fine.match[i];
    if (m < 0 || !(std::abs(fine.residual_mm[i]) <= 3.0 * sigma_mm[i])) continue;
    const Vec3 x = fine.ct_to_camera * target.points[m].cast<double>();
    const Vec3 n = rot * target.normals[m].cast<double>();
    Vec6 j;
    j << x.cross(n), n;
    info += j * j.transpose() / (sigma_mm[i] * sigma_mm[i]);
    ++used;
  }
  if (used < 6) return std::numeric_limits<double>::infinity();
  const Eigen::LDLT<Mat6> ldlt(info);
  if (ldlt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  const Mat6 cov = std::max(1.0, points_per_patch) * ldlt.solve(Mat6::Identity());
  double worst = 0;
  for (const Vec3& probe : probes) {
    const Vec3 p = fine.ct_to_camera * probe;
    Eigen::Matrix<double, 3, 6> a;
    Mat3 cross_p;  // cross_p * w = p x w
    cross_p << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    a << -cross_p, Mat3::Identity();  // displacement of p: w x p + t
    worst = std::max(worst, (a * cov * a.transpose()).trace());
  }
  return std::sqrt(worst);
}

}  // namespace facereg
