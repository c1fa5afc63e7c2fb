// Depth re-projected into another camera: lens models and the footprint-splatting z-buffer.
#include "facereg/capture/align_depth.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "facereg/core/parallel.hpp"

namespace facereg {
namespace {

using Vec2 = Eigen::Vector2d;

// The Brown-Conrady polynomial (librealsense's rs2_project_point_to_pixel): radial k1, k2, k3
// and tangential p1, p2. `modified` scales by the radial factor before the tangential terms.
Vec2 brown_conrady(const std::array<double, 5>& k, const Vec2& p, bool modified) {
  const double r2 = p.squaredNorm();
  const double f = 1 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2;
  const Vec2 radial = p * f;
  const Vec2 q = modified ? radial : p;  // where the tangential terms are evaluated
  return {radial.x() + 2 * k[2] * q.x() * q.y() + k[3] * (r2 + 2 * q.x() * q.x()),
          radial.y() + 2 * k[3] * q.x() * q.y() + k[2] * (r2 + 2 * q.y() * q.y())};
}

// Solves forward(x) = target for x by fixed-point iteration (the models are near the identity).
template <typename Fn>
Vec2 invert(const Fn& forward, const Vec2& target) {
  Vec2 x = target;
  for (int i = 0; i < 20; ++i) {
    const Vec2 step = forward(x) - target;
    x -= step;
    if (step.squaredNorm() < 1e-20) break;
  }
  return x;
}

}  // namespace

bool LensDistortion::is_identity() const {
  return model == Model::kNone || std::all_of(coeffs.begin(), coeffs.end(), [](double c) { return c == 0.0; });
}

Eigen::Vector2d LensDistortion::distort(const Eigen::Vector2d& ideal) const {
  if (is_identity()) return ideal;
  switch (model) {
    case Model::kBrownConrady:
      return brown_conrady(coeffs, ideal, false);
    case Model::kModifiedBrownConrady:
      return brown_conrady(coeffs, ideal, true);
    case Model::kInverseBrownConrady:
      return invert([&](const Vec2& d) { return brown_conrady(coeffs, d, false); }, ideal);
    case Model::kNone:
      break;
  }
  return ideal;
}

Eigen::Vector2d LensDistortion::undistort(const Eigen::Vector2d& distorted) const {
  if (is_identity()) return distorted;
  switch (model) {
    case Model::kBrownConrady:
      return invert([&](const Vec2& p) { return brown_conrady(coeffs, p, false); }, distorted);
    case Model::kModifiedBrownConrady:
      return invert([&](const Vec2& p) { return brown_conrady(coeffs, p, true); }, distorted);
    case Model::kInverseBrownConrady:
      return brown_conrady(coeffs, distorted, false);
    case Model::kNone:
      break;
  }
  return distorted;
}

bool parse_distortion_model(const std::string& name, LensDistortion::Model& model) {
  using M = LensDistortion::Model;
  if (name == "Brown Conrady" || name == "plumb_bob")
    model = M::kBrownConrady;
  else if (name == "Modified Brown Conrady")
    model = M::kModifiedBrownConrady;
  else if (name == "Inverse Brown Conrady")
    model = M::kInverseBrownConrady;
  else if (name == "None" || name.empty())
    model = M::kNone;
  else
    return false;
  return true;
}

std::string distortion_model_name(LensDistortion::Model model) {
  switch (model) {
    case LensDistortion::Model::kBrownConrady:
      return "Brown Conrady";
    case LensDistortion::Model::kModifiedBrownConrady:
      return "Modified Brown Conrady";
    case LensDistortion::Model::kInverseBrownConrady:
      return "Inverse Brown Conrady";
    case LensDistortion::Model::kNone:
      break;
  }
  return "None";
}

Vec3 StreamCamera::ray(double u, double v) const {
  const Vec2 p = distortion.undistort({(u - pinhole.cx) / pinhole.fx, (v - pinhole.cy) / pinhole.fy});
  return {p.x(), p.y(), 1.0};
}

Eigen::Vector2d StreamCamera::project(const Vec3& p) const {
  const Vec2 d = distortion.distort({p.x() / p.z(), p.y() / p.z()});
  return {d.x() * pinhole.fx + pinhole.cx, d.y() * pinhole.fy + pinhole.cy};
}

DepthAligner::DepthAligner(const StreamCamera& from, const StreamCamera& to, const Rigid& from_to_to)
    : from_(from), to_(to), from_to_to_(from_to_to) {
  const int w = from.pinhole.width, h = from.pinhole.height;
  const Mat3 r = from_to_to.linear();
  // Rays depend on the pixel only: rotated once here, each frame scales them by its depth.
  corner_rays_.resize(static_cast<size_t>(w + 1) * (h + 1));
  for (int j = 0; j <= h; ++j)
    for (int i = 0; i <= w; ++i) corner_rays_[static_cast<size_t>(j) * (w + 1) + i] = (r * from.ray(i - 0.5, j - 0.5)).cast<float>();
  centre_z_.resize(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) centre_z_[static_cast<size_t>(y) * w + x] = static_cast<float>((r * from.ray(x, y)).z());
}

namespace {

// 4x4 Bayer thresholds in (0, 1): floor(v + threshold) is v rounded, unbiased over any 4x4 block.
constexpr float kBayer4[4][4] = {{0.5f / 16, 8.5f / 16, 2.5f / 16, 10.5f / 16},
                                 {12.5f / 16, 4.5f / 16, 14.5f / 16, 6.5f / 16},
                                 {3.5f / 16, 11.5f / 16, 1.5f / 16, 9.5f / 16},
                                 {15.5f / 16, 7.5f / 16, 13.5f / 16, 5.5f / 16}};

// ceil for the pixel range, without a libm call per corner.
inline int ceil_int(float v) {
  const int i = static_cast<int>(v);
  return i + (v > static_cast<float>(i));
}

}  // namespace

// Same surface: the jump a depth edge makes (the simulator's halo rule, docs/simulator.md).
static inline bool same_surface(float a, float b) { return std::abs(a - b) <= std::max(8.0f, 0.02f * std::min(a, b)); }

void DepthAligner::splat_rows(const Image<uint16_t>& depth, const std::vector<float>& corner_z, float unit_mm, int y0, int y1,
                              Image<uint16_t>& out) const {
  const int w = from_.pinhole.width;
  const PinholeCamera& c = to_.pinhole;
  const Eigen::Vector3f t = from_to_to_.translation().cast<float>();
  const bool pinhole = to_.distortion.is_identity();
  const float fx = static_cast<float>(c.fx), fy = static_cast<float>(c.fy), cx = static_cast<float>(c.cx), cy = static_cast<float>(c.cy);
  const float max_value = std::numeric_limits<uint16_t>::max();
  for (int y = y0; y < y1; ++y)
    for (int x = 0; x < w; ++x) {
      const uint16_t d = depth(x, y);
      if (!d) continue;
      const float z = d * unit_mm;
      const float value = (centre_z_[static_cast<size_t>(y) * w + x] * z + t.z()) / unit_mm;  // in depth units, not rounded
      if (!(value >= 1.0f) || value >= max_value) continue;
      // The footprint: the bounding box of the pixel's four corners moved to `to`. A corner sits
      // at the depth the surface has there (shared with the neighbours on the same surface, so
      // footprints of a sloping or curved surface stay watertight after the parallax), or at the
      // pixel's own depth across a depth edge.
      float u0 = std::numeric_limits<float>::max(), v0 = u0, u1 = -u0, v1 = -u0;
      bool behind = false;
      for (int k = 0; k < 4; ++k) {
        const size_t corner = static_cast<size_t>(y + (k >> 1)) * (w + 1) + x + (k & 1);
        const float zc = same_surface(corner_z[corner], z) ? corner_z[corner] : z;
        const Eigen::Vector3f& ray = corner_rays_[corner];
        const float pz = ray.z() * zc + t.z();
        behind |= !(pz > 0);
        float u, v;
        if (pinhole) {
          const float inv = 1.0f / pz;
          u = fx * (ray.x() * zc + t.x()) * inv + cx;
          v = fy * (ray.y() * zc + t.y()) * inv + cy;
        } else {
          const Eigen::Vector2d px = to_.project((ray * zc + t).cast<double>());
          u = static_cast<float>(px.x());
          v = static_cast<float>(px.y());
        }
        u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
      }
      if (behind) continue;
      // Colour pixel centres (integers) inside [u0, u1) x [v0, v1): adjacent footprints of one
      // surface share their edges, so each centre gets one depth pixel (or, where the boxes of
      // tilted footprints overlap, the nearest).
      const int xa = std::max(0, ceil_int(u0)), xb = std::min(c.width - 1, ceil_int(u1) - 1);
      const int ya = std::max(0, ceil_int(v0)), yb = std::min(c.height - 1, ceil_int(v1) - 1);
      // Rounded with an ordered dither: the depth-to-colour correction (up to ~1 unit, a tilt
      // across the image) is below the unit, and plain rounding of the recorded integer plus it
      // would drop it everywhere (a systematic tilt of the surface); dithered, it stays in the mean.
      for (int yy = ya; yy <= yb; ++yy) {
        uint16_t* row = &out.data[static_cast<size_t>(yy) * c.width];
        const float* dither = kBayer4[yy & 3];
        for (int xx = xa; xx <= xb; ++xx) {
          const auto val = static_cast<uint16_t>(value + dither[xx & 3]);
          if (!row[xx] || val < row[xx]) row[xx] = val;
        }
      }
    }
}

Image<uint16_t> DepthAligner::align(const Image<uint16_t>& depth, double depth_units) const {
  const PinholeCamera& c = to_.pinhole;
  if (depth.width != from_.pinhole.width || depth.height != from_.pinhole.height) return Image<uint16_t>(c.width, c.height, 0);
  const float unit_mm = static_cast<float>(depth_units * 1000.0);
  // Depth at each pixel corner: the mean of the valid pixels around it that lie on the surface
  // of the nearest of them (0 = none).
  const int w = depth.width, hh = depth.height;
  std::vector<float> corner_z(static_cast<size_t>(w + 1) * (hh + 1), 0.0f);
  for (int j = 0; j <= hh; ++j)
    for (int i = 0; i <= w; ++i) {
      float zs[4];
      int n = 0;
      float nearest = std::numeric_limits<float>::max();
      for (int k = 0; k < 4; ++k) {
        const int x = i - 1 + (k & 1), y = j - 1 + (k >> 1);
        if (x < 0 || y < 0 || x >= w || y >= hh || !depth(x, y)) continue;
        zs[n++] = depth(x, y) * unit_mm;
        nearest = std::min(nearest, zs[n - 1]);
      }
      float sum = 0;
      int m = 0;
      for (int k = 0; k < n; ++k)
        if (same_surface(zs[k], nearest)) sum += zs[k], ++m;
      if (m) corner_z[static_cast<size_t>(j) * (w + 1) + i] = sum / m;
    }
  // Bands of depth rows on a few threads, each into its own z-buffer (footprints of different
  // bands may land on the same colour pixel), merged nearest-wins: the same result as one pass.
  const int h = depth.height, bands = std::max(1, std::min(default_workers(), 4));
  std::vector<Image<uint16_t>> partial(bands, Image<uint16_t>(c.width, c.height, 0));
  std::vector<int> ids(bands);
  for (int b = 0; b < bands; ++b) ids[b] = b;
  for_each_parallel(ids, bands, [&](int b) { splat_rows(depth, corner_z, unit_mm, h * b / bands, h * (b + 1) / bands, partial[b]); });
  Image<uint16_t>& out = partial[0];
  for (int b = 1; b < bands; ++b)
    for (size_t i = 0; i < out.data.size(); ++i) {
      const uint16_t v = partial[b].data[i];
      if (v && (!out.data[i] || v < out.data[i])) out.data[i] = v;
    }
  return std::move(out);
}

}  // namespace facereg
