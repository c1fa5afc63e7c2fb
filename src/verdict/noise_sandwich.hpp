// The covariance of a weighted least-squares fit to point-to-plane residuals whose noise has two
// parts: a correlated one (the stereo noise and the CT model's smooth error), which counts once
// per noise patch of `points_per_patch` fitted points, and a white one (the depth unit's
// quantisation, NoiseModel::white_sigma_mm), which counts once per point. With the weights
// W = diag(1 / sigma_i^2) and H = J^T W J the fit's covariance is the sandwich H^-1 M H^-1,
// M = J^T W C W J ~ sum_i j_i j_i^T (per_patch (sigma_i^2 - white_i^2) + white_i^2) / sigma_i^4.
// No white share: M = per_patch H, per_patch H^-1. One accumulation for every fit the verdict
// gives a standard error (predicted_pose_covariance, shape_scale), so that they count alike.
#pragma once

#include <algorithm>

#include <Eigen/Core>

namespace facereg {

template <int N>
struct NoiseSandwich {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  explicit NoiseSandwich(double points_per_patch) : per_patch(std::max(1.0, points_per_patch)) {}
  // One residual of sigma `sigma` (> 0), of which `white_sigma` (capped at sigma) is white, with
  // the derivative `j` against the N parameters.
  void add(const Vec& j, double sigma, double white_sigma) {
    const double var = sigma * sigma;
    const double white = std::min(var, white_sigma * white_sigma);
    const Mat jj = j * j.transpose() / var;
    info += jj;
    meat += jj * ((per_patch * (var - white) + white) / var);
  }
  double per_patch;
  Mat info = Mat::Zero();  // H
  Mat meat = Mat::Zero();  // M
};

// H^-1 M H^-1 with H^-1 from `solver` (an Eigen factorisation of H).
template <class Solver, class Mat>
Mat sandwich_covariance(const Solver& solver, const Mat& meat) {
  const Mat inv = solver.solve(Mat::Identity());
  return inv * meat * inv;
}

}  // namespace facereg
