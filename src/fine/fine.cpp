#include "facereg/fine/fine.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "../core/fnv1a.hpp"
#include "../core/rigid_step.hpp"

namespace facereg {

FineTarget make_fine_target(const PointCloud& ct_skin) {
  if (!ct_skin.has_normals()) throw std::invalid_argument("make_fine_target: the CT skin points need normals");
  FineTarget t;
  t.points.reserve(ct_skin.size());
  t.normals.reserve(ct_skin.size());
  for (size_t i = 0; i < ct_skin.size(); ++i) {
    t.points.push_back(ct_skin.points[i].cast<float>());
    t.normals.push_back(ct_skin.normals[i].normalized().cast<float>());
  }
  t.index = std::make_shared<const PointIndex>(t.points);
  t.key = fine_target_key(t);
  return t;
}

uint64_t fine_target_key(const FineTarget& target) {
  Fnv1a h;
  h.add_all(target.points);
  h.add_all(target.normals);
  return h.value ? h.value : 1;  // 0 means "not computed"
}

FineResult fine_register(const FineTarget& target, const std::vector<Vec3>& camera_points, const Rigid& initial_ct_to_camera,
                         const FineOptions& o) {
  FineResult res;
  res.source_points = camera_points.size();
  const PointIndex& tree = *target.index;
  Rigid a = initial_ct_to_camera.inverse();  // camera -> CT: the source moves onto the target
  // Each point's expected sigma: its own (the sensor's noise depends on depth and on the angle it
  // sees the skin at) or the one for all. A point's own is taken once, at its first match in the
  // final bound, and kept: weights that followed every change of match could cycle instead of
  // converging (an envelope capture at 58 deg yaw did).
  std::vector<float> own_sigma(o.point_sigma_mm ? camera_points.size() : 0, 0.0f);
  auto sigma_of = [&](size_t i, const Vec3f& n_ct, bool keep) {
    if (!o.point_sigma_mm) return o.noise_sigma_mm;
    if (own_sigma[i] > 0) return static_cast<double>(own_sigma[i]);
    const double s = o.point_sigma_mm(camera_points[i], a.linear().transpose() * n_ct.cast<double>());
    if (keep) own_sigma[i] = static_cast<float>(s);
    return s;
  };

  // Visibility: a camera point can only lie on skin that faces the camera, n . (y - c) < 0 with c
  // the camera centre in CT coordinates. Rejects matches onto the inner side of thin structures.
  auto visible = [&](const Vec3f& n, const Vec3f& y, const Vec3f& c) { return n.dot(y - c) < 0.0f; };

  double bound = o.initial_max_distance_mm;
  res.convergence = "max_iterations";
  const size_t n_src = camera_points.size();
  std::vector<int> match(n_src, -1);  // of the last full pass
  bool last_pass_full = false;
  // Near the optimum of a noisy capture the matches can flip between two (or three) sets at every
  // step -- the nearest neighbours of a few dozen points, or one outlier at the bound's edge going
  // in and out: the pose then cycles between poses 10-70 um apart and never meets the tolerance
  // (envelope captures at 2x noise, 640-700 mm, cycled for 30 iterations and were refused as not
  // converged). A step at the final bound that turns back on the one before (opposite in the
  // metric of the objective's Hessian) and is shorter than `settle_max_step_se` standard errors of
  // the pose freezes the matches: Gauss-Newton on one fixed set converges, to that set's optimum,
  // and the verdict judges that fit like any other. A longer cycle is left to run out.
  Eigen::Matrix<double, 6, 1> last_xi = Eigen::Matrix<double, 6, 1>::Zero();  // of the last pass at the final bound
  bool frozen = false;
  int it = 0;
  for (; it < o.max_iterations; ++it) {
    const bool at_final = bound <= o.final_max_distance_mm + 1e-9;
    // While the bound still shrinks the pose is far from final: every 4th point gives the same
    // step direction at a quarter of the queries (9k points: 44 -> 24 ms, same TRE); the final
    // iterations use all points.
    const size_t stride = at_final ? 1 : 4;
    const Eigen::Matrix3f rf = a.linear().cast<float>();
    const Vec3f tf = a.translation().cast<float>();
    const Vec3f cam = tf;
    // Linearise about the centroid of the moved source (conditioning of the rotation block).
    Vec3 pivot = Vec3::Zero();
    for (size_t i = 0; i < n_src; i += stride) pivot += a * camera_points[i];
    pivot /= std::max<size_t>(1, (n_src + stride - 1) / stride);

    Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    size_t used = 0;
    for (size_t i = 0; i < n_src; i += stride) {
      const Vec3f q = rf * camera_points[i].cast<float>() + tf;
      int j = frozen ? match[i] : tree.nearest(q, static_cast<float>(bound));
      if (!frozen) {
        if (j >= 0 && !visible(target.normals[j], target.points[j], cam)) j = -1;
        if (stride == 1) match[i] = j;
      }
      if (j < 0) continue;
      const Vec3f& n = target.normals[j];
      const double r = n.dot(q - target.points[j]);
      const double sigma = sigma_of(i, n, at_final);
      const double k = std::max(o.kernel_sigmas * sigma, bound / 3.0);
      const double s = k * k / (k * k + r * r);
      const double w = s * s / (sigma * sigma);  // Geman-McClure IRLS weight of r / sigma
      const Vec3 nd = n.cast<double>();
      Eigen::Matrix<double, 6, 1> jac;
      jac.head<3>() = (q.cast<double>() - pivot).cross(nd);
      jac.tail<3>() = nd;
      h.noalias() += w * jac * jac.transpose();
      g.noalias() += w * r * jac;
      ++used;
    }
    last_pass_full = stride == 1;
    if (used < static_cast<size_t>(o.min_correspondences) / stride) {
      res.convergence = "too_few_correspondences";
      break;
    }
    Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(h);
    const Eigen::Matrix<double, 6, 1> xi = ldlt.solve(-g);
    if (ldlt.info() != Eigen::Success || !xi.allFinite()) {
      res.convergence = "degenerate";
      break;
    }
    const double angle = xi.head<3>().norm();
    a = rigid_step(xi, pivot) * a;
    if (at_final && angle < o.rotation_tolerance_rad && xi.tail<3>().norm() < o.translation_tolerance_mm) {
      res.converged = true;
      res.convergence = "converged";
      ++it;
      break;
    }
    if (at_final && !frozen) {
      // xi' H xi: the step's squared Mahalanobis length under the noise fine weighs with.
      const double step_se2 = xi.dot(h * xi);
      frozen = xi.dot(h * last_xi) < 0 && step_se2 < o.settle_max_step_se * o.settle_max_step_se;
      last_xi = xi;
    }
    bound = std::max(o.final_max_distance_mm, bound * o.shrink);
  }
  res.iterations = it;
  res.settled = frozen && res.converged;
  res.final_max_distance_mm = bound;

  // Evidence at the final pose. After convergence the last step moved the points by < 1 um, so
  // the last full pass's matches stand (saves one pass of queries); otherwise match afresh.
  const Vec3f cam = a.translation().cast<float>();
  res.match.assign(n_src, -1);
  res.residual_mm.assign(n_src, std::numeric_limits<float>::quiet_NaN());
  res.point_sigma_mm.assign(o.point_sigma_mm ? n_src : 0, std::numeric_limits<float>::quiet_NaN());
  double ss = 0;
  for (size_t i = 0; i < n_src; ++i) {
    const Vec3f q = (a * camera_points[i]).cast<float>();
    int j = res.converged && last_pass_full ? match[i] : tree.nearest(q, static_cast<float>(bound));
    if (j >= 0 && !visible(target.normals[j], target.points[j], cam)) j = -1;
    if (j < 0) continue;
    const float r = target.normals[j].dot(q - target.points[j]);
    res.match[i] = j;
    res.residual_mm[i] = r;
    ++res.correspondences;
    const double sigma = sigma_of(i, target.normals[j], false);
    if (o.point_sigma_mm) res.point_sigma_mm[i] = static_cast<float>(sigma);
    if (std::abs(r) <= o.inlier_sigmas * sigma) {
      ++res.inliers;
      ss += static_cast<double>(r) * r;
    }
  }
  res.inlier_fraction = res.source_points ? static_cast<double>(res.inliers) / static_cast<double>(res.source_points) : 0.0;
  res.inlier_rmse_mm = res.inliers ? std::sqrt(ss / static_cast<double>(res.inliers)) : 0.0;
  res.ct_to_camera = a.inverse();
  return res;
}

}  // namespace facereg
