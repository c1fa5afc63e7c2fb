// Stillness between two frames: the rigid motion the depth change says, robustly fitted.
#include "facereg/capture/stillness.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "facereg/core/select.hpp"

namespace facereg {

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

// Samples closer than this (colour px at 640 px) share their noise and count once in the fit's
// error. Calibrated on the simulator's still frames (1x 450 mm to 2x 700 mm, static share 0.5):
// with it noise_mm is 1-1.5 x the motion_rms_mm that noise alone gives (median; at most 2.4 x);
// the frame-to-frame difference is shorter-correlated than one frame's noise (the verdict's 25 px).
constexpr double kNoisePatchPx = 6.0;

}  // namespace

StillnessCheck::StillnessCheck(const Capture& first, const StillnessOptions& options)
    : options_(options), width_(first.depth.width), height_(first.depth.height), first_unit_mm_(first.depth_scale * 1000.0) {
  const int s = std::max(1, options_.stride_px), h = 3;  // normals from +-3 px: smooth enough at 2x noise
  std::vector<double> z;
  for (const uint16_t d : first.depth.data)
    if (d) z.push_back(d * first_unit_mm_);
  if (z.empty()) return;
  const double near_mm = quantile(std::move(z), 0.01), far_mm = near_mm + options_.head_depth_mm;
  const PinholeCamera& cam = first.camera;
  auto point = [&](int x, int y) { return cam.unproject(x, y, first.depth(x, y) * first_unit_mm_); };
  for (int y = h; y < height_ - h; y += s)
    for (int x = h; x < width_ - h; x += s) {
      const double z0 = first.depth(x, y) * first_unit_mm_;
      if (!(z0 > 0) || z0 > far_mm) continue;
      bool ok = true;
      for (const auto& [dx, dy] : {std::pair{h, 0}, {-h, 0}, {0, h}, {0, -h}}) {
        const double zn = first.depth(x + dx, y + dy) * first_unit_mm_;
        ok = ok && zn > 0 && std::abs(zn - z0) < frame_depth_jump_mm(z0);
      }
      if (!ok) continue;
      const Vec3 p = point(x, y);
      Vec3 n = (point(x + h, y) - point(x - h, y)).cross(point(x, y + h) - point(x, y - h));
      if (!(n.norm() > 0)) continue;
      n.normalize();
      if (n.dot(p) > 0) n = -n;
      if (std::abs(n.dot(p.normalized())) < 0.2) continue;  // grazing: the depth says little there
      pixels_.push_back(y * width_ + x);
      points_.push_back(p);
      normals_.push_back(n);
    }
  patch_samples_ = std::max(1.0, std::pow(kNoisePatchPx * cam.width / 640.0 / s, 2));
}

FrameMotion StillnessCheck::check(const Capture& frame) const {
  if (frame.depth.width != width_ || frame.depth.height != height_)
    throw std::invalid_argument("StillnessCheck: the frame's depth is not the first frame's size");
  FrameMotion m;
  const double unit_mm = frame.depth_scale * 1000.0;
  // Point-to-plane residual along each pixel's ray: frame k's depth z_k puts the point at
  // p z_k / z_0, off frame 0's tangent plane by r = (z_k / z_0 - 1) n.p; a small rigid motion
  // (w, t) of the head gives r = (p x n).w + n.t.
  std::vector<Eigen::Matrix<double, 1, 6>> jac;
  std::vector<double> r;
  std::vector<size_t> used;
  size_t jumped = 0;
  for (size_t i = 0; i < pixels_.size(); ++i) {
    const uint16_t d = frame.depth.data[pixels_[i]];
    if (!d) continue;
    const Vec3& p = points_[i];
    const double zk = d * unit_mm;
    if (std::abs(zk - p.z()) > frame_depth_jump_mm(p.z())) {
      ++jumped;
      continue;
    }
    Eigen::Matrix<double, 1, 6> j;
    j << p.cross(normals_[i]).transpose(), normals_[i].transpose();
    jac.push_back(j);
    r.push_back((zk / p.z() - 1) * normals_[i].dot(p));
    used.push_back(i);
  }
  m.samples = used.size();
  m.jumped_share = used.size() + jumped > 0 ? static_cast<double>(jumped) / (used.size() + jumped) : 1.0;
  if (used.size() < 200) {
    m.why = "only " + std::to_string(used.size()) + " head pixels valid in both frames";
    return m;
  }
  // Huber-weighted least squares (a pixel flickering at an edge must not move the fit).
  Vec6 xi = Vec6::Zero();
  double scale = 0;
  Mat6 a = Mat6::Zero();
  std::vector<double> e(r.size());
  for (int iter = 0; iter < 5; ++iter) {
    for (size_t k = 0; k < r.size(); ++k) e[k] = std::abs(r[k] - jac[k] * xi);
    // The RMS of the residuals within 3 robust sigmas: with 1 mm units most differences of a
    // quiet face are 0 or one unit, whose MAD is 0 but whose RMS is the noise.
    const double cut = 3 * std::max(1.4826 * median(e), unit_mm);
    double ss = 0;
    size_t in = 0;
    for (const double v : e)
      if (v <= cut) ss += v * v, ++in;
    scale = std::max(std::sqrt(ss / std::max<size_t>(in, 1)), 0.05);
    a.setZero();
    Vec6 b = Vec6::Zero();
    for (size_t k = 0; k < r.size(); ++k) {
      const double w = std::min(1.0, 2.0 * scale / std::max(e[k], 1e-12));
      a += w * jac[k].transpose() * jac[k];
      b += w * jac[k].transpose() * r[k];
    }
    xi = a.ldlt().solve(b);
  }
  // The displacement of the head's samples, and its standard error from the residual scale with
  // the noise counted once per patch (the samples of a patch share it).
  const Mat6 cov = a.ldlt().solve(Mat6::Identity()) * scale * scale * patch_samples_;
  double sum_sq = 0, var = 0;
  for (const size_t i : used) {
    Eigen::Matrix<double, 3, 6> dj;
    const Vec3& p = points_[i];
    dj << 0, p.z(), -p.y(), 1, 0, 0, -p.z(), 0, p.x(), 0, 1, 0, p.y(), -p.x(), 0, 0, 0, 1;  // d = w x p + t
    const Vec3 d = dj * xi;
    sum_sq += d.squaredNorm();
    m.motion_max_mm = std::max(m.motion_max_mm, d.norm());
    var += (dj * cov * dj.transpose()).trace();
  }
  m.motion_rms_mm = std::sqrt(sum_sq / used.size());
  m.noise_mm = std::sqrt(var / used.size());
  m.limit_mm = std::clamp(options_.noise_factor * m.noise_mm, options_.max_motion_mm, options_.max_motion_cap_mm);
  char buf[200];
  if (m.jumped_share > options_.max_jumped_share) {
    std::snprintf(buf, sizeof buf, "%.0f %% of the head's depth jumped beyond max(10 mm, 2 %% of its depth) (limit %.0f %%)",
                  100 * m.jumped_share, 100 * options_.max_jumped_share);
    m.why = buf;
  } else if (m.motion_rms_mm > m.limit_mm) {
    std::snprintf(buf, sizeof buf, "the head moved %.2f mm RMS (limit %.2f mm at a noise of %.2f mm)", m.motion_rms_mm, m.limit_mm,
                  m.noise_mm);
    m.why = buf;
  } else {
    m.still = true;
  }
  return m;
}

std::vector<FrameMotion> check_leading_frames(const Capture& first, int count, const std::function<Capture(int)>& read,
                                              const std::function<void(Capture&&)>& keep, const StillnessOptions& options) {
  std::vector<FrameMotion> checks;
  if (count < 2) return checks;
  const StillnessCheck still(first, options);
  for (int k = 1; k < count; ++k) {
    Capture frame = read(k);
    checks.push_back(still.check(frame));
    if (!checks.back().still) break;
    keep(std::move(frame));
  }
  return checks;
}

}  // namespace facereg
