// The small rigid motion a 6-DoF Gauss-Newton step gives: the rotation vector xi.head (axis x
// angle) about `pivot`, then the translation xi.tail: x -> R (x - pivot) + pivot + t. The one form
// fine's iterations, the jackknife's one-step refits and the studies' refits apply their steps in.
#pragma once

#include <Eigen/Geometry>

#include "facereg/core/types.hpp"

namespace facereg {

inline Rigid rigid_step(const Eigen::Matrix<double, 6, 1>& xi, const Vec3& pivot = Vec3::Zero()) {
  const Vec3 omega = xi.head<3>();
  const double angle = omega.norm();
  Rigid step = Rigid::Identity();
  if (angle > 0) step.linear() = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
  step.translation() = pivot - step.linear() * pivot + xi.tail<3>();
  return step;
}

}  // namespace facereg
