/// Depth of one camera re-projected into another (RealSense: the depth imager into the colour
/// camera), with the lens models librealsense records (rs2_distortion): Brown-Conrady and its
/// "modified" variant map ideal -> distorted image coordinates; "inverse Brown-Conrady" maps
/// distorted -> ideal. Coefficients k1, k2, p1, p2, k3 on normalised coordinates (x/z, y/z). @file
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "facereg/core/types.hpp"
#include "facereg/render/rasterize.hpp"

namespace facereg {

struct LensDistortion {
  enum class Model { kNone, kBrownConrady, kModifiedBrownConrady, kInverseBrownConrady };
  Model model = Model::kNone;
  std::array<double, 5> coeffs{};  ///< k1, k2, p1, p2, k3
  /// No model, or all coefficients zero: the pinhole itself.
  bool is_identity() const;
  /// Ideal normalised coordinates -> distorted normalised coordinates, and back (the direction a
  /// model does not give in closed form is solved by fixed-point iteration, as librealsense does).
  Eigen::Vector2d distort(const Eigen::Vector2d& ideal) const;
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted) const;
};

/// Parses librealsense's distortion_model names ("Brown Conrady", "Inverse Brown Conrady",
/// "Modified Brown Conrady", "None"); false for anything else.
bool parse_distortion_model(const std::string& name, LensDistortion::Model& model);
std::string distortion_model_name(LensDistortion::Model model);

/// A camera as a RealSense stream describes it: pinhole intrinsics and the lens model.
struct StreamCamera {
  PinholeCamera pinhole;
  LensDistortion distortion;
  Vec3 ray(double u, double v) const;            ///< pixel -> point at z = 1
  Eigen::Vector2d project(const Vec3& p) const;  ///< camera point -> pixel
};

/// Re-projects `depth` (units of `depth_units` metres, 0 = none) of camera `from` into camera
/// `to`, where from_to_to maps `from` points (mm) to `to` points (mm). Every depth pixel's square
/// footprint (its corners moved to the other camera at its depth) fills the colour pixels whose
/// centres it covers, so upsampling leaves no holes; where surfaces overlap the nearest wins
/// (z-buffer). Values stay in depth units and are the depth along `to`'s optical axis.
/// The result is `to.pinhole.width x height` in `to`'s pixel grid (distorted when `to` has a lens
/// model; see undistort_image for making it pinhole).
class DepthAligner {
 public:
  DepthAligner(const StreamCamera& from, const StreamCamera& to, const Rigid& from_to_to);
  Image<uint16_t> align(const Image<uint16_t>& depth, double depth_units) const;

 private:
  StreamCamera from_, to_;
  Rigid from_to_to_;
  std::vector<Eigen::Vector3f> corner_rays_;  ///< (W+1) x (H+1) pixel corners, rotated into `to`, at z = 1 of `from`
  std::vector<float> centre_z_;               ///< W x H pixel centres' rotated ray z
  void splat_rows(const Image<uint16_t>& depth, const std::vector<float>& corner_z, float unit_mm, int y0, int y1,
                  Image<uint16_t>& out) const;
};

/// `image` taken through `camera`'s lens resampled (nearest pixel) to the ideal pinhole of the same
/// intrinsics; the image itself when the lens model is the identity.
template <typename T>
Image<T> undistort_image(const Image<T>& image, const StreamCamera& camera) {
  if (camera.distortion.is_identity()) return image;
  const PinholeCamera& c = camera.pinhole;
  Image<T> out(image.width, image.height);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const Eigen::Vector2d d = camera.distortion.distort({(x - c.cx) / c.fx, (y - c.cy) / c.fy});
      const int sx = static_cast<int>(std::lround(d.x() * c.fx + c.cx)), sy = static_cast<int>(std::lround(d.y() * c.fy + c.cy));
      if (image.contains(sx, sy)) out(x, y) = image(sx, sy);
    }
  return out;
}

}  // namespace facereg
