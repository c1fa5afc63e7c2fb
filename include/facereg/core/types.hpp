/// Plain data types shared by every stage of the pipeline.
/// Units: millimetres. CT points are patient LPS; camera points are the colour
/// camera's optical frame (x right, y down, z forward). @file
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace facereg {

using Vec3 = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Rigid = Eigen::Isometry3d;

/// The angle of rotation `r` (deg, 0..180): from its trace, clamped against rounding.
inline double rotation_angle_deg(const Mat3& r) { return std::acos(std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI; }

/// A scalar volume on a regular grid with its patient geometry.
/// Voxel (i, j, k) (i fastest) sits at origin + direction * diag(spacing) * (i, j, k).
struct Volume {
  std::array<int, 3> size{0, 0, 0};
  Vec3 origin = Vec3::Zero();
  Vec3 spacing = Vec3::Ones();
  Mat3 direction = Mat3::Identity();  ///< columns: LPS unit vectors of i, j, k
  std::vector<float> values;          ///< CT: Hounsfield units

  size_t index(int i, int j, int k) const {
    return static_cast<size_t>(i) +
           static_cast<size_t>(size[0]) * (static_cast<size_t>(j) + static_cast<size_t>(size[1]) * static_cast<size_t>(k));
  }
  float at(int i, int j, int k) const { return values[index(i, j, k)]; }
  /// Continuous index -> LPS mm.
  Mat3 index_to_physical() const { return direction * spacing.asDiagonal(); }
  Vec3 to_physical(const Vec3& ijk) const { return origin + index_to_physical() * ijk; }
  Vec3 to_index(const Vec3& lps) const { return index_to_physical().inverse() * (lps - origin); }
  size_t voxel_count() const { return static_cast<size_t>(size[0]) * size[1] * size[2]; }
};

/// Triangle mesh; normals are per vertex, unit length, pointing outward (into air).
struct Mesh {
  std::vector<Vec3f> vertices;
  std::vector<Vec3f> normals;
  std::vector<std::array<int, 3>> triangles;  ///< counter-clockwise seen from outside
};

/// Points with optional unit normals (normals empty or same size as points).
struct PointCloud {
  std::vector<Vec3> points;
  std::vector<Vec3> normals;
  size_t size() const { return points.size(); }
  bool has_normals() const { return !normals.empty() && normals.size() == points.size(); }
};

/// Row-major image, pixel (x, y) at data[y * width + x].
template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  std::vector<T> data;
  Image() = default;
  Image(int w, int h, T fill = T{}) : width(w), height(h), data(static_cast<size_t>(w) * h, fill) {}
  T& operator()(int x, int y) { return data[static_cast<size_t>(y) * width + x]; }
  const T& operator()(int x, int y) const { return data[static_cast<size_t>(y) * width + x]; }
  bool empty() const { return data.empty(); }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
};

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

/// dlib's 68-point face landmarks; a landmark the stage could not place is absent.
constexpr int kLandmarkCount = 68;
/// Eyes and nose (dlib 27..47): rigid under intubation, they drive the coarse fit.
constexpr int kRegistrationFirst = 27;
constexpr int kRegistrationLast = 47;

struct Landmarks2D {
  std::array<Eigen::Vector2d, kLandmarkCount> px;  ///< pixel coordinates (x right, y down)
  double detector_score = 0.0;                     ///< dlib detection confidence
  Eigen::AlignedBox2d face_box;
};

struct Landmarks3D {
  std::array<Vec3, kLandmarkCount> points;
  std::array<bool, kLandmarkCount> valid{};
  int valid_count() const {
    int n = 0;
    for (bool v : valid) n += v;
    return n;
  }
};

}  // namespace facereg
