#include "facereg/verdict/verdict.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "../core/fixed_text.hpp"
#include "facereg/core/select.hpp"

namespace facereg {

void NoiseModel::set_measured(double coefficient, double z_mm, double frame_coefficient) {
  measured_scale = 0;
  measured_fusion = 0;
  scale = 1.0;
  if (!(coefficient > 0 && z_mm > 0)) return;
  // The relief does not average out over fused frames; the sensor noise may, in part.
  auto sensor = [&](double c) {
    const double measured = c * z_mm * z_mm;
    return std::sqrt(std::max(0.0, measured * measured - model_sigma_mm * model_sigma_mm));
  };
  // A stereo camera repeats much of its error on a still scene: fusing keeps between
  // 1 / sqrt(n) (none repeats) and all (all repeats) of one frame's sigma.
  if (frames > 1 && frame_coefficient > 0 && sensor(frame_coefficient) > 0)
    measured_fusion = std::clamp(sensor(coefficient) / sensor(frame_coefficient), independent_fusion_factor(), 1.0);
  measured_scale = sensor(coefficient) / fusion_factor() / (datasheet_coefficient() * z_mm * z_mm);
  if (measured_scale >= kMinMeasuredScale) scale = std::min(measured_scale, kMaxScale);
}

double NoiseModel::independent_fusion_factor() const { return frames > 1 ? 1.0 / std::sqrt(frames) : 1.0; }

double NoiseModel::fusion_factor() const { return measured_fusion > 0 ? measured_fusion : independent_fusion_factor(); }

double NoiseModel::sigma_mm(double z_mm) const { return point_sigma_mm(Vec3(0, 0, z_mm), Vec3(0, 0, -1)); }

namespace {

// cos(incidence) of skin normal n seen from camera point p, and the share of a depth error that
// the point-to-plane residual sees (a depth error moves the point along its ray).
struct Incidence {
  double cos_inc = 1, along_normal = 1;
};
Incidence incidence(const Vec3& p, const Vec3& n) {
  const double dist = p.norm();
  Incidence i;
  i.cos_inc = std::max(std::abs(n.dot(p)) / (dist * n.norm()), 1e-3);
  i.along_normal = i.cos_inc / std::max(std::abs(p.z()) / dist, 1e-3);
  return i;
}

}  // namespace

double NoiseModel::ray_variance_mm2(const Vec3& p, const Vec3& n) const {
  const double sz = sigma_z_mm(p.z()) * fusion_factor() * std::min(1.0 / incidence(p, n).cos_inc, grazing_cap);
  const double sq = depth_unit_mm / std::sqrt(12.0);
  return sz * sz + sq * sq;
}

double NoiseModel::point_sigma_mm(const Vec3& p, const Vec3& n) const {
  if (!(p.norm() > 0)) return model_sigma_mm;
  const double along = incidence(p, n).along_normal;
  return std::sqrt(ray_variance_mm2(p, n) * along * along + model_sigma_mm * model_sigma_mm);
}

double NoiseModel::white_quantisation_mm() const {
  const double own = depth_unit_mm / std::sqrt(12.0);
  // The mean of n frames in a coarser unit: the noise dithers each frame's rounding, the mean
  // keeps 1 / sqrt(n) of it (docs/benchmarks.md, "Fused quantisation").
  if (frames > 1 && frame_depth_unit_mm > depth_unit_mm) return std::max(own, frame_depth_unit_mm / std::sqrt(12.0 * frames));
  return own;
}

double NoiseModel::white_sigma_mm(const Vec3& p, const Vec3& n) const {
  if (!(p.norm() > 0)) return 0;
  return white_quantisation_mm() * incidence(p, n).along_normal;
}

std::function<double(const Vec3&, const Vec3&)> NoiseModel::point_sigma_function() const {
  return [model = *this](const Vec3& p, const Vec3& n) { return model.point_sigma_mm(p, n); };
}

std::vector<double> point_sigmas(const NoiseModel& noise, const FineTarget& target, const std::vector<Vec3>& cam_pts,
                                 const FineResult& fine) {
  const Mat3 rot = fine.ct_to_camera.linear();
  std::vector<double> sigma;
  sigma.reserve(cam_pts.size());
  for (size_t i = 0; i < cam_pts.size(); ++i) {
    const int m = i < fine.match.size() ? fine.match[i] : -1;
    if (m >= 0 && i < fine.point_sigma_mm.size() && fine.point_sigma_mm[i] > 0)
      sigma.push_back(fine.point_sigma_mm[i]);  // what fine weighed with: one source of truth
    else
      sigma.push_back(m >= 0 ? noise.point_sigma_mm(cam_pts[i], rot * target.normals[m].cast<double>()) : noise.sigma_mm(cam_pts[i].z()));
  }
  return sigma;
}

std::vector<double> point_white_sigmas(const NoiseModel& noise, const FineTarget& target, const std::vector<Vec3>& cam_pts,
                                       const FineResult& fine) {
  const Mat3 rot = fine.ct_to_camera.linear();
  std::vector<double> white(cam_pts.size(), 0.0);
  for (size_t i = 0; i < cam_pts.size() && i < fine.match.size(); ++i)
    if (fine.match[i] >= 0) white[i] = noise.white_sigma_mm(cam_pts[i], rot * target.normals[fine.match[i]].cast<double>());
  return white;
}

namespace {

std::string fmt(double v, int precision = 2) { return fixed_text(v, precision); }

// The CT target's nearest depth over the image at a pose, in cells of kCellPx: which target
// points the camera could see there. The overlap's "facing" test alone counts a second layer of
// skin behind the face as facing the camera: an MR's eyelids are thinner than its voxels, so the
// skin level opens the orbit behind them, and a nose cut by the field of view opens the nasal
// cavity (the 1.6 mm T1 of ../shared/data: a second layer in 16 % of the face's columns, 0.5 % on
// the sample CT), and nothing can cover that; nor can anything cover the cheek behind a turned
// face's nose. 2 px cells hold a 1 mm target sample at 400-700 mm; a point more than 3 mm behind
// the nearest one in its cell is hidden (the orbit's surface lies 3-10 mm behind the eyelid).
class NearestDepth {
 public:
  static constexpr int kCellPx = 2;
  static constexpr double kHiddenBehindMm = 3.0;
  NearestDepth(const FineTarget& target, const Rigid& ct_to_camera, const PinholeCamera& camera)
      : camera_(camera), width_(camera.width / kCellPx + 1), z_(static_cast<size_t>(width_ * (camera.height / kCellPx + 1)), HUGE_VALF) {
    for (const Vec3f& p : target.points) {
      const Vec3 c = ct_to_camera * p.cast<double>();
      const long i = cell(c);
      if (i >= 0) z_[static_cast<size_t>(i)] = std::min(z_[static_cast<size_t>(i)], static_cast<float>(c.z()));
    }
  }
  /// Whether camera point `c` is in the image and at most kHiddenBehindMm behind the target's
  /// nearest point in its cell.
  bool visible(const Vec3& c) const {
    const long i = cell(c);
    return i >= 0 && c.z() <= z_[static_cast<size_t>(i)] + kHiddenBehindMm;
  }

 private:
  long cell(const Vec3& c) const {  // -1 outside the image
    if (c.z() <= 0) return -1;
    const Eigen::Vector2d px = camera_.project(c);
    if (!(px.x() >= 0 && px.y() >= 0 && px.x() <= camera_.width - 1 && px.y() <= camera_.height - 1)) return -1;
    return static_cast<long>(static_cast<int>(px.y()) / kCellPx) * width_ + static_cast<int>(px.x()) / kCellPx;
  }
  const PinholeCamera& camera_;
  int width_;
  std::vector<float> z_;
};

// How far the capture's depth at a CT point's nearest pixel may lie from the point (camera frame
// c, skin normal n) before it says that something else is there: 4 sigma of the depth along the
// ray (the sensor's, grown as 1 / cos(incidence) up to the grazing cap and fused, the unit's
// quantisation, the CT model's), what rounding to the nearest pixel (up to 0.71 px off) moves the
// depth on skin slanted at that incidence, and 1 mm for the pose of a genuine fit at the edges.
double depth_tolerance_mm(const NoiseModel& noise, const Vec3& c, const Vec3& n, const PinholeCamera& camera) {
  const double cos_inc = std::clamp(incidence(c, n).cos_inc, 0.1, 1.0);
  const double sigma = std::sqrt(noise.ray_variance_mm2(c, n) + noise.model_sigma_mm * noise.model_sigma_mm);
  const double tan_inc = std::sqrt(1.0 - cos_inc * cos_inc) / cos_inc;
  return 4.0 * sigma + 0.71 * c.z() / camera.fx * tan_inc + 1.0;
}

// What the capture saw at a CT point the overlap tests and no kept camera point covers.
enum class Seen { kUnknown, kHidden, kFreeSpace };
Seen seen_at(const CameraView& view, const NoiseModel& noise, const Vec3& c, const Vec3& n, const PinholeCamera& camera) {
  if (!view.capture) return Seen::kUnknown;
  const Image<uint16_t>& depth = view.capture->depth;
  const Eigen::Vector2d px = camera.project(c);
  const int x = static_cast<int>(std::lround(px.x())), y = static_cast<int>(std::lround(px.y()));
  if (!depth.contains(x, y)) return Seen::kUnknown;
  const double d = view.capture->depth_mm(x, y);
  const double tolerance = depth_tolerance_mm(noise, c, n, camera);
  if (d > 0 && d > c.z() + tolerance) return Seen::kFreeSpace;  // the camera sees past the skin the pose puts there
  auto marks = [&](const Image<uint8_t>* m) { return m && m->contains(x, y) && (*m)(x, y); };
  // Left out as not skin, and not beyond the point: what hides the skin there is no skin.
  if (marks(view.occluders) || marks(view.not_skin)) return Seen::kHidden;
  return Seen::kUnknown;
}

}  // namespace

Evidence gather_evidence(const FineTarget& target, const FaceRegion& ct_region, const std::vector<Vec3>& cam_pts, const FineResult& fine,
                         const CoarseResult& coarse, const Landmarks3D& ct_lm, const Landmarks3D& cam_lm, const NoiseModel& noise,
                         const PinholeCamera& camera, const CameraView& view) {
  Evidence e;
  e.face_points = cam_pts.size();
  e.correspondences = fine.correspondences;
  e.inlier_fraction = fine.inlier_fraction;
  e.inlier_rmse_mm = fine.inlier_rmse_mm;
  e.fine_converged = fine.converged;
  e.fine_convergence = fine.convergence;
  e.focal_px = camera.fx;
  e.depth_focal_px = noise.focal_px;
  if (cam_pts.empty()) return e;

  std::vector<double> z;
  z.reserve(cam_pts.size());
  for (const auto& p : cam_pts) z.push_back(p.z());
  e.median_depth_mm = median(z);
  e.expected_sigma_mm = noise.sigma_mm(e.median_depth_mm);

  const Rigid cam_to_ct = fine.ct_to_camera.inverse();
  const FaceFrame& frame = ct_region.frame;
  const double cell = 0.3 * frame.interocular_mm;

  // Per point: residual against its own expected sigma; per cell: clipped mean residual.
  struct Cell {
    double sum_r = 0, sum_var = 0;
    size_t n = 0;
  };
  std::map<std::pair<int, int>, Cell> cells;
  std::vector<double> normalised;
  size_t inliers = 0;
  double ss = 0;
  std::vector<Vec3f> mapped;
  mapped.reserve(cam_pts.size());
  const std::vector<double> sigma = point_sigmas(noise, target, cam_pts, fine);
  for (size_t i = 0; i < cam_pts.size(); ++i) {
    const Vec3 q = cam_to_ct * cam_pts[i];
    mapped.push_back(q.cast<float>());
    if (fine.match[i] < 0) continue;
    const double s = sigma[i];
    const double r = fine.residual_mm[i];
    normalised.push_back(std::abs(r) / s);
    if (std::abs(r) <= 3.0 * s) {
      ++inliers;
      ss += r * r;
    }
    const Vec3 l = frame.local(q);
    Cell& c = cells[{static_cast<int>(std::floor(l.x() / cell)), static_cast<int>(std::floor(l.y() / cell))}];
    c.sum_r += std::clamp(r, -4.0 * s, 4.0 * s);  // a stray point must not make a cell's bias
    c.sum_var += s * s;
    ++c.n;
  }
  // The verdict's own inlier statistics, on the same per-point sigma as fine's.
  e.inlier_fraction = static_cast<double>(inliers) / static_cast<double>(cam_pts.size());
  e.inlier_rmse_mm = inliers ? std::sqrt(ss / static_cast<double>(inliers)) : 0.0;
  e.noise_ratio = normalised.empty() ? 0.0 : 1.4826 * median(normalised);

  for (const auto& [key, c] : cells) {
    Evidence::Cell out;
    out.u = key.first;
    out.v = key.second;
    out.points = c.n;
    out.mean_mm = c.sum_r / static_cast<double>(c.n);
    out.sigma_mm = std::sqrt(c.sum_var / static_cast<double>(c.n));
    e.cell_stats.push_back(out);
  }

  // Overlap of the CT face region facing the camera and not hidden behind the target itself.
  const PointIndex cam_index(std::move(mapped));
  const Vec3 cam_centre_ct = cam_to_ct.translation();
  const NearestDepth nearest_depth(target, fine.ct_to_camera, camera);
  const Mat3 rot = fine.ct_to_camera.linear();
  size_t visible = 0, covered = 0, hidden = 0, free_space = 0;
  for (size_t j = 0; j < target.size(); ++j) {
    const Vec3 y = target.points[j].cast<double>();
    if (!ct_region.contains(y)) continue;
    const Vec3 ray = (y - cam_centre_ct);
    const double dist = ray.norm();
    if (target.normals[j].cast<double>().dot(-ray / dist) < std::cos(70.0 * M_PI / 180.0)) continue;
    const Vec3 yc = fine.ct_to_camera * y;
    if (!nearest_depth.visible(yc)) continue;  // outside the image, or behind the face
    const float radius = static_cast<float>(std::max(1.5, 3.0 * yc.z() / camera.fx));
    if (cam_index.nearest(target.points[j], radius) >= 0) {
      ++visible;
      ++covered;
      continue;
    }
    const Seen seen = seen_at(view, noise, yc, rot * target.normals[j].cast<double>(), camera);
    if (seen == Seen::kHidden) {
      ++hidden;
      continue;
    }
    ++visible;
    if (seen == Seen::kFreeSpace) ++free_space;
  }
  e.overlap = visible ? static_cast<double>(covered) / static_cast<double>(visible) : 0.0;
  e.overlap_points = visible;
  e.overlap_covered = covered;
  e.overlap_hidden = hidden;
  e.free_space_violations = free_space;
  e.free_space_fraction = visible ? static_cast<double>(free_space) / static_cast<double>(visible) : 0.0;

  // Landmarks after fine.
  std::vector<double> lres;
  for (int id : coarse.ids) {
    if (!ct_lm.valid[id] || !cam_lm.valid[id]) continue;
    lres.push_back((fine.ct_to_camera * ct_lm.points[id] - cam_lm.points[id]).norm());
  }
  e.landmark_pairs = static_cast<int>(lres.size());
  e.landmark_residual_mm = median(lres);
  e.landmark_residual_max_mm = lres.empty() ? 0.0 : *std::max_element(lres.begin(), lres.end());

  // How far fine moved from coarse.
  const Rigid delta = fine.ct_to_camera * coarse.ct_to_camera.inverse();
  e.fine_coarse_rotation_deg = rotation_angle_deg(delta.linear());
  e.fine_coarse_translation_mm = (fine.ct_to_camera * frame.origin - coarse.ct_to_camera * frame.origin).norm();
  return e;
}

double noise_patch_px(const VerdictThresholds& t, double fx_px, PatchUse use, double depth_focal_px) {
  const double scale =
      (fx_px > 0 ? fx_px / t.correlation_fx_px : 1.0) * (depth_focal_px > 0 ? t.correlation_depth_focal_px / depth_focal_px : 1.0);
  return (use == PatchUse::kPoseSpread ? t.pose_correlation_px : t.correlation_px) * scale * scale;
}

double stricter_patch(double calibrated_patch, double measured_scale, PatchUse use) {
  return calibrated_patch * (use == PatchUse::kPoseSpread ? std::max(1.0, measured_scale) : std::min(1.0, measured_scale));
}

double kept_points_per_patch(const Evidence& e, const VerdictThresholds& t, PatchUse use) {
  return stricter_patch(noise_patch_px(t, e.focal_px, use, e.depth_focal_px), e.noise_patch_scale, use) / std::max(1.0, e.pixels_per_point);
}

Verdict decide(Evidence& e, const VerdictThresholds& t) {
  // Cells: the standard error of a cell mean counts one independent sample per noise patch (its
  // area at this focal length, as the capture's own correlation width makes it where that is
  // stricter) over the cell's pixels -- each kept point stands for pixels_per_point of them -- but
  // never more samples than the cell keeps points (kept points a patch apart are independent).
  const double kept_per_patch = kept_points_per_patch(e, t, PatchUse::kMisfit);
  e.cells = e.biased_cells = 0;
  e.max_cell_bias_mm = e.max_cell_bias_z = e.cell_chi2 = 0;
  const double pixels_per_point = std::max(1.0, e.pixels_per_point);
  for (const auto& c : e.cell_stats) {
    const double points = static_cast<double>(c.points);
    if (points * pixels_per_point < static_cast<double>(t.min_cell_points)) continue;
    ++e.cells;
    const double samples = std::min(points, points / kept_per_patch);
    const double se = c.sigma_mm / std::sqrt(std::max(1.0, samples));
    const double bias = std::abs(c.mean_mm);
    e.max_cell_bias_mm = std::max(e.max_cell_bias_mm, bias);
    e.max_cell_bias_z = std::max(e.max_cell_bias_z, bias / se);
    const double se_chi2 = std::max(se, t.cell_chi2_se_floor_mm);
    e.cell_chi2 += (bias / se_chi2) * (bias / se_chi2);
    if (bias > t.bias_floor_mm && bias > t.bias_z * se) ++e.biased_cells;
  }
  if (e.cells) e.cell_chi2 /= e.cells;
  e.misfit_factor = std::sqrt(std::max(1.0, e.cell_chi2 / t.cell_chi2_null));
  e.offset_spread_mm = t.skin_offset_sd_mm * e.offset_shift_per_mm;
  e.precision_spread_mm = std::hypot(e.predicted_spread_mm * e.misfit_factor, e.offset_spread_mm);
  e.spread_ratio = e.predicted_spread_mm > 0 ? e.tre_spread_mm / e.predicted_spread_mm : 0.0;
  // Shape: only a deviation the noise cannot explain counts, and only when it is large enough to
  // misplace the targets (a uniform 0.5 mm skin offset reads as ~0.5 % on a head of 80 mm radius).
  e.shape_scale_deviation = 0;
  e.shape_scale_axis = -1;
  for (int k = 0; k < 3; ++k) {
    const double d = std::abs(e.shape_scale[k] - 1.0);
    if (e.shape_scale_se[k] > 0 && d > t.shape_scale_z * e.shape_scale_se[k] && d > e.shape_scale_deviation) {
      e.shape_scale_deviation = d;
      e.shape_scale_axis = k;
    }
  }
  e.depth_scale_shift_mm = std::abs(e.depth_scale - 1.0) * e.face_range_mm;
  e.depth_scale_shift_se_mm = e.depth_scale_se * e.face_range_mm;
  const bool scale_beyond_noise = e.depth_scale_se > 0 && std::abs(e.depth_scale - 1.0) > t.depth_scale_z * e.depth_scale_se;
  e.depth_scale_deviation_mm = scale_beyond_noise ? e.depth_scale_shift_mm : 0.0;
  Verdict v;
  auto fail = [&](const char* rule, std::string why) {
    v.ok = false;
    v.rule = rule;
    v.reason = std::move(why);
    return v;
  };
  if (e.face_points < t.min_face_points)
    return fail("face_points", "only " + std::to_string(e.face_points) + " camera points in the face region (need " +
                                   std::to_string(t.min_face_points) + ")");
  if (!e.fine_converged) return fail("converged", "fine registration did not converge (" + e.fine_convergence + ")");
  if (e.fine_coarse_rotation_deg > t.max_fine_coarse_rotation_deg || e.fine_coarse_translation_mm > t.max_fine_coarse_translation_mm)
    return fail("fine_vs_coarse", "fine moved " + fmt(e.fine_coarse_rotation_deg, 1) + " deg / " + fmt(e.fine_coarse_translation_mm, 1) +
                                      " mm from the coarse pose (limit " + fmt(t.max_fine_coarse_rotation_deg, 0) + " deg / " +
                                      fmt(t.max_fine_coarse_translation_mm, 0) + " mm): the surfaces and the landmarks disagree");
  if (e.inlier_fraction < t.min_inlier_fraction)
    return fail("inliers", "only " + fmt(100 * e.inlier_fraction, 0) + " % of the face points lie within 3 sigma of the CT skin (need " +
                               fmt(100 * t.min_inlier_fraction, 0) + " %)");
  if (e.noise_ratio > t.max_noise_ratio)
    return fail("noise_ratio", "surface residuals are " + fmt(e.noise_ratio) + " x the sensor noise expected at " +
                                   fmt(e.median_depth_mm, 0) + " mm (limit " + fmt(t.max_noise_ratio) + "): the surfaces do not match");
  if (e.biased_cells > t.max_biased_cells)
    return fail("biased_cells", std::to_string(e.biased_cells) + " face region(s) sit off the CT skin by up to " + fmt(e.max_cell_bias_mm) +
                                    " mm (" + fmt(e.max_cell_bias_z, 1) + " standard errors): a different shape, not noise");
  if (e.cell_chi2 > t.max_cell_chi2)
    return fail("cell_chi2", "the face is off the CT skin all over: mean squared cell bias " + fmt(e.cell_chi2) +
                                 " standard errors^2 (limit " + fmt(t.max_cell_chi2) + "): a different or deformed shape");
  if (e.shape_scale_deviation > t.max_shape_scale_deviation) {
    const int k = e.shape_scale_axis;
    return fail("shape_scale", std::string("the face is not the CT's shape: scale along ") + "uvw"[k] + " " + fmt(e.shape_scale[k], 3) +
                                   " +- " + fmt(e.shape_scale_se[k], 3) + " (limit: 1 +- " + fmt(t.max_shape_scale_deviation, 3) +
                                   " beyond " + fmt(t.shape_scale_z, 1) + " standard errors): a stretched CT or a different head");
  }
  if (e.depth_scale_deviation_mm > t.max_depth_scale_shift_mm)
    return fail("depth_scale", "the face is " + fmt(e.depth_scale, 4) + " +- " + fmt(e.depth_scale_se, 4) +
                                   " x the CT's size: the camera's depth scale is off, which moves the targets ~" +
                                   fmt(e.depth_scale_shift_mm, 1) + " mm along the line of sight (limit " +
                                   fmt(t.max_depth_scale_shift_mm, 1) + " mm beyond " + fmt(t.depth_scale_z, 1) +
                                   " standard errors): calibrate the camera's depth (or correct the capture's depth_scale)");
  if (e.tre_spread_mm > t.max_tre_spread_mm)
    return fail("tre_spread",
                "the face does not pin the pose down: leaving out a sixteenth of it at a time moves points inside the head by " +
                    fmt(e.tre_spread_mm) + " mm (jackknife standard error; limit " + fmt(t.max_tre_spread_mm) + " mm)");
  if (e.spread_ratio > t.max_spread_ratio)
    return fail("tre_spread",
                "the face does not pin the pose down as its noise would: leaving out parts of it moves points inside the head " +
                    fmt(e.spread_ratio) + " x as far as the noise predicts (" + fmt(e.tre_spread_mm) + " / " + fmt(e.predicted_spread_mm) +
                    " mm; limit " + fmt(t.max_spread_ratio) + " x): a face unlike the CT");
  if (e.precision_spread_mm > t.max_predicted_spread_mm)
    return fail("precision",
                "the capture's noise and misfit leave the pose too loose: its standard error at points inside the head is " +
                    fmt(e.precision_spread_mm) + " mm (" + fmt(e.predicted_spread_mm) + " mm from the noise x " + fmt(e.misfit_factor) +
                    " for the misfit, with " + fmt(e.offset_spread_mm) + " mm for a skin offset of " + fmt(t.skin_offset_sd_mm) +
                    " mm; limit " + fmt(t.max_predicted_spread_mm) +
                    " mm: a far-turned face, a noisy sensor or a face unlike the CT; the camera closer (the noise grows with the "
                    "distance squared), the face more head-on or a burst of still frames tightens it)");
  if (e.overlap < t.min_overlap)
    return fail("overlap", "the capture covers only " + fmt(100 * e.overlap, 0) + " % of the CT face region it faces (need " +
                               fmt(100 * t.min_overlap, 0) + " %)");
  if (e.landmark_residual_mm > t.max_landmark_residual_mm)
    return fail("landmarks", "after fine the landmarks disagree by " + fmt(e.landmark_residual_mm, 1) + " mm (median; limit " +
                                 fmt(t.max_landmark_residual_mm, 0) + " mm)");
  if (e.free_space_fraction > t.max_free_space_fraction)
    return fail("free_space", "the camera sees past the fitted CT skin at " + fmt(100 * e.free_space_fraction, 1) +
                                  " % of the face points it tests (limit " + fmt(100 * t.max_free_space_fraction, 0) +
                                  " %): the depth there lies beyond where the pose puts skin, so the pose or the head is wrong");
  v.ok = true;
  return v;
}

}  // namespace facereg
