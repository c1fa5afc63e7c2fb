/// A static KD-tree (nanoflann) over 3D points: bounded nearest-neighbour queries. @file
#pragma once

#include <memory>
#include <vector>

#include "facereg/core/types.hpp"

namespace facereg {

class PointIndex {
 public:
  explicit PointIndex(std::vector<Vec3f> points);
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  /// Index of the nearest point strictly within `max_distance_mm` of `q`, or -1.
  int nearest(const Vec3f& q, float max_distance_mm) const;
  const std::vector<Vec3f>& points() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facereg
