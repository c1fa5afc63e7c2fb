// How to capture a face whose `precision` spread is too wide: the camera's distance and the frames
// fused that the capture's own evidence predicts would pass (advice.hpp).
#include "facereg/verdict/advice.hpp"

#include "../core/fixed_text.hpp"
#include "facereg/core/select.hpp"
#include "facereg/verdict/stability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

namespace facereg {

namespace {

std::string fmt(double v, int digits) { return fixed_text(v, digits); }

// The share of one frame's noise variance a still scene repeats, from the fusion factor f
// measured on n frames: f^2 = s + (1 - s) / n. -1 when not measured.
double static_share_of(const NoiseModel& noise) {
  if (noise.frames <= 1 || !(noise.measured_fusion > 0)) return -1;
  const double n = noise.frames;
  const double f = noise.measured_fusion;
  return std::clamp((f * f - 1.0 / n) / (1.0 - 1.0 / n), 0.0, 1.0);
}

// The pose variance (up to the face's geometry, common to every distance) the law gives per point
// noise at the median depth: correlated c^2 once per patch, white w^2 once per kept point.
struct PointNoise {
  double correlated2 = 0, white2 = 0;
};

PointNoise point_noise(const NoiseModel& noise, double z_mm, double depth_ratio, double fusion, double white_mm) {
  // As NoiseModel::point_sigma_mm head-on: the stereo noise (x fusion), the fused depth's own unit,
  // the CT model's floor; of that, white_mm is the white share predicted_pose_covariance counts per point.
  const double stereo = noise.sigma_z_mm(z_mm) * depth_ratio * depth_ratio * fusion;
  const double unit = noise.depth_unit_mm / std::sqrt(12.0);
  const double sigma2 = stereo * stereo + unit * unit + noise.model_sigma_mm * noise.model_sigma_mm;
  PointNoise p;
  p.white2 = std::min(sigma2, white_mm * white_mm);
  p.correlated2 = sigma2 - p.white2;
  return p;
}

}  // namespace

FaceInFrame face_in_frame(const std::vector<Vec3>& points, const PinholeCamera& camera, double depth_focal_px) {
  FaceInFrame f;
  f.camera = camera;
  f.depth_focal_px = depth_focal_px;
  std::vector<double> z;
  z.reserve(points.size());
  for (const Vec3& p : points)
    if (p.z() > 0) z.push_back(p.z());
  if (!z.empty()) f.relief_mm = median(z) - *std::min_element(z.begin(), z.end());
  f.u_min = f.v_min = std::numeric_limits<double>::infinity();
  f.u_max = f.v_max = -std::numeric_limits<double>::infinity();
  for (const Vec3& p : points) {
    if (!(p.z() > 0)) continue;
    const Eigen::Vector2d px = camera.project(p);
    f.u_min = std::min(f.u_min, px.x());
    f.u_max = std::max(f.u_max, px.x());
    f.v_min = std::min(f.v_min, px.y());
    f.v_max = std::max(f.v_max, px.y());
  }
  if (!(f.u_min <= f.u_max)) f.u_min = f.u_max = f.v_min = f.v_max = 0;
  return f;
}

double spread_distance_exponent(const FineTarget& target, const std::vector<Vec3>& points, const FineResult& fine, const NoiseModel& noise,
                                double points_per_patch, const std::vector<Vec3>& probes, double ratio) {
  auto spread = [&](double k) {
    NoiseModel at = noise;
    at.scale *= k * k;
    const Mat3 rot = fine.ct_to_camera.linear();
    std::vector<double> sigma(points.size(), 1.0);
    for (size_t i = 0; i < points.size() && i < fine.match.size(); ++i)
      if (fine.match[i] >= 0) sigma[i] = at.point_sigma_mm(points[i], rot * target.normals[fine.match[i]].cast<double>());
    return predicted_spread_mm(target, points, fine, sigma, points_per_patch * k * k, probes, point_white_sigmas(at, target, points, fine));
  };
  const double here = spread(1.0), there = spread(ratio);
  if (!std::isfinite(here) || !std::isfinite(there) || !(here > 0) || !(there > 0)) return 0;
  return std::log(there / here) / std::log(ratio);
}

double predict_precision_spread_mm(const Evidence& e, const NoiseModel& noise, const VerdictThresholds& t, double depth_mm, int frames,
                                   const AdviceOptions& options, double distance_exponent, double depth_focal_px) {
  const double z = e.median_depth_mm;
  if (!(e.predicted_spread_mm > 0) || !std::isfinite(e.predicted_spread_mm) || !(z > 0) || e.face_points == 0 || !(depth_mm > 0))
    return std::numeric_limits<double>::infinity();
  const double k = depth_mm / z;
  // Frames: the fused noise keeps sqrt(s + (1 - s) / n) of one frame's, s the repeated share as this
  // capture's fusion measured it; the frames' rounding, dithered, keeps unit / sqrt(12 n).
  const int n_now = std::max(1, noise.frames);
  const int n = frames > 0 ? frames : n_now;
  double fusion_ratio = 1, white_mm = noise.white_quantisation_mm();
  const double s = static_share_of(noise);
  if (n != n_now && s >= 0) {
    fusion_ratio = std::sqrt(s + (1 - s) / n) / noise.measured_fusion;
    NoiseModel other = noise;
    other.frames = n;
    white_mm = other.white_quantisation_mm();
  }
  // Another depth mode: the stereo noise ~ 1 / f, the window's colour pixels ~ 1 / f^2.
  const double mode = depth_focal_px > 0 ? noise.focal_px / depth_focal_px : 1.0;
  const double fusion = noise.fusion_factor();
  const PointNoise here = point_noise(noise, z, 1.0, fusion, noise.white_quantisation_mm());
  const PointNoise there = point_noise(noise, z, k, fusion * fusion_ratio * mode, white_mm);
  // Patches and points: a patch is fixed in pixels and the face covers 1 / k^2 of its pixels at k x
  // the depth; the kept points are at most as many as now (the crop's cap; fewer are the strict side).
  const double per_patch = kept_points_per_patch(e, t, PatchUse::kPoseSpread);
  const double kept = static_cast<double>(e.face_points);
  const double pixels = kept * std::max(1.0, e.pixels_per_point);
  const double patch_px = per_patch * std::max(1.0, e.pixels_per_point) * mode * mode;
  const double pixels_there = pixels / (k * k);
  const double kept_there = std::min(kept, pixels_there);
  const double per_patch_there = patch_px / std::max(1.0, pixels_there / kept_there);
  const double v_here = (here.correlated2 * std::max(1.0, per_patch) + here.white2) / kept;
  const double v_there = (there.correlated2 * std::max(1.0, per_patch_there) + there.white2) / kept_there;
  // The law for the frames; for the distance the fit's own exponent when given (the law's k^3
  // counts every point's sigma as a head-on one's).
  double noise_ratio = std::sqrt(v_there / v_here);
  if (distance_exponent > 0) {
    const PointNoise fused = point_noise(noise, z, 1.0, fusion * fusion_ratio * mode, white_mm);
    const double v_frames = (fused.correlated2 * std::max(1.0, per_patch * mode * mode) + fused.white2) / kept;
    noise_ratio = std::sqrt(v_frames / v_here) * std::pow(k, distance_exponent);
  }
  const double predicted_there = e.predicted_spread_mm * noise_ratio;
  // The misfit factor: of the cells' chi2, what a capture of noise alone scores (noise_chi2) stays
  // as it is at any distance (bias and standard error scale alike); the rest is a misfit of fixed
  // size in mm, whose chi2 grows as the cells' standard error (~ the predicted spread) shrinks, so
  // that its share of the pose's variance stays what it is now.
  const double chi2 = std::max(0.0, e.cell_chi2);
  const double noise_chi2 = std::min(chi2, options.noise_cell_chi2);
  const double misfit_chi2 = (chi2 - noise_chi2) / (noise_ratio * noise_ratio);
  const double misfit_factor = std::sqrt(std::max(1.0, (noise_chi2 + misfit_chi2) / t.cell_chi2_null));
  // Whatever else precision_spread_mm holds beyond predicted x misfit factor is held as it is.
  const double now = e.predicted_spread_mm * e.misfit_factor;
  const double other2 = std::max(0.0, e.precision_spread_mm * e.precision_spread_mm - now * now);
  const double spread = predicted_there * misfit_factor;
  return std::sqrt(spread * spread + other2);
}

CaptureAdvice advise_capture(const Evidence& e, const NoiseModel& noise, const VerdictThresholds& t, const FaceInFrame& frame,
                             const AdviceOptions& o) {
  CaptureAdvice a;
  a.limit_mm = t.max_predicted_spread_mm;
  a.face_depth_mm = e.median_depth_mm;
  a.precision_spread_mm = e.precision_spread_mm;
  a.frames = std::max(1, noise.frames);
  a.static_share = static_share_of(noise);
  a.distance_exponent = frame.distance_exponent;
  const double z = e.median_depth_mm;
  if (!std::isfinite(predict_precision_spread_mm(e, noise, t, z, 0, o, frame.distance_exponent))) return a;
  a.computed = true;
  a.noise_share = e.precision_spread_mm > 0 ? std::min(1.0, std::pow(e.predicted_spread_mm / e.precision_spread_mm, 2)) : 1.0;

  // Nearer, the face's offsets from the principal point grow as z / z': the nearest depth at which
  // its box stays frame_margin inside the frame.
  double fit_ratio = 0;
  const PinholeCamera& c = frame.camera;
  if (c.width > 0 && c.height > 0 && frame.u_max > frame.u_min) {
    auto need = [](double offset, double room) { return offset > 0 && room > 0 ? offset / room : 0.0; };
    const double mu = o.frame_margin * c.width, mv = o.frame_margin * c.height;
    fit_ratio = std::max({need(c.cx - frame.u_min, c.cx - mu), need(frame.u_max - c.cx, c.width - mu - c.cx),
                          need(c.cy - frame.v_min, c.cy - mv), need(frame.v_max - c.cy, c.height - mv - c.cy)});
  }
  a.relief_mm = frame.relief_mm;
  a.aimed_mm = o.margin * a.limit_mm;
  // The distance advised in one depth mode (focal 0: the capture's, mode unknown): the nearest is
  // the verdict's band, the mode's Min-Z under the face's relief, or the frame's.
  auto advise_in = [&](double focal) {
    CaptureAdvice m = a;
    const double sensor =
        focal > 0 ? std::max(o.min_face_depth_mm, depth_min_z_mm(focal) + frame.relief_mm + o.min_z_margin_mm) : o.min_face_depth_mm;
    m.min_z_mm = focal > 0 ? depth_min_z_mm(focal) : 0.0;
    m.nearest_mm = std::max(sensor, fit_ratio * z);
    m.nearest_by_frame = fit_ratio * z > sensor;
    const double farthest = std::max(m.nearest_mm, o.max_face_depth_mm);
    // The spread grows with the depth: the depth where it reaches `level`, within [nearest, farthest].
    auto spread_at = [&](double depth) { return predict_precision_spread_mm(e, noise, t, depth, 0, o, frame.distance_exponent, focal); };
    auto depth_reaching = [&](double level) {
      if (spread_at(m.nearest_mm) >= level) return m.nearest_mm;
      if (spread_at(farthest) <= level) return farthest;
      double lo = m.nearest_mm, hi = farthest;
      for (int i = 0; i < 40; ++i) {
        const double mid = 0.5 * (lo + hi);
        (spread_at(mid) <= level ? lo : hi) = mid;
      }
      return lo;
    };
    m.limit_depth_mm = depth_reaching(a.limit_mm);
    m.advised_depth_mm = std::max(m.nearest_mm, 10.0 * std::floor(depth_reaching(a.aimed_mm) / 10.0));
    m.predicted_at_advised_mm = spread_at(m.advised_depth_mm);
    m.passes_at_advised = m.predicted_at_advised_mm <= a.limit_mm;
    return m;
  };
  if (!(frame.depth_focal_px > 0)) {
    a = advise_in(0);
  } else {
    // Each mode at its own nearest: the one that reaches the aim (else passes, else predicts the
    // least); the capture's own first, so a tie keeps it.
    std::vector<DepthMode> modes = o.depth_modes;
    std::stable_sort(modes.begin(), modes.end(), [&](const DepthMode& x, const DepthMode& y) {
      return std::abs(depth_mode_focal_px(x) - frame.depth_focal_px) < std::abs(depth_mode_focal_px(y) - frame.depth_focal_px);
    });
    bool first = true;
    for (const DepthMode& mode : modes) {
      const double focal = depth_mode_focal_px(mode);
      const bool own = std::abs(focal - frame.depth_focal_px) < 0.5;
      CaptureAdvice m = advise_in(own ? frame.depth_focal_px : focal);
      m.depth_mode_known = true;
      m.depth_mode = mode;
      m.depth_mode_changed = !own;
      auto rank = [&](const CaptureAdvice& x) {
        return std::tuple(x.predicted_at_advised_mm <= x.aimed_mm + 1e-9, x.passes_at_advised, -x.predicted_at_advised_mm);
      };
      if (first || rank(m) > rank(a)) a = m;
      first = false;
    }
  }

  a.max_frames = std::max(o.max_frames, a.frames);
  if (a.static_share >= 0) {
    a.predicted_at_max_frames_mm = predict_precision_spread_mm(e, noise, t, z, a.max_frames, o, frame.distance_exponent);
    for (int n = a.frames + 1; n <= o.max_frames && a.frames_needed == 0; ++n)
      if (predict_precision_spread_mm(e, noise, t, z, n, o, frame.distance_exponent) <= a.aimed_mm) a.frames_needed = n;
  }
  return a;
}

bool advice_applies(const Evidence& e, const VerdictThresholds& t, const AdviceOptions& o) {
  // `precision` refusing first: as it always was, whatever fails after it. A mendable rule refusing
  // first: only when nothing but `precision` and mendable rules fails (a re-capture's wrong pose,
  // 130 mm off, was refused by cell_chi2 with `precision` failing too, and by overlap after it).
  bool first = true, precision = false, all_mendable = true;
  for (const RuleCheck& c : verdict_checks(e, t)) {
    if (c.pass) continue;
    if (c.rule == "precision") {
      if (first) return true;
      precision = true;
    } else if (std::find(o.mendable_rules.begin(), o.mendable_rules.end(), c.rule) == o.mendable_rules.end()) {
      all_mendable = false;
    }
    first = false;
  }
  return precision && all_mendable;
}

std::string advice_sentence(const CaptureAdvice& a) {
  if (!a.computed) return "";
  std::string s = "predicted from this capture's own noise and misfit: ";
  // A coarser depth mode sees nearer: the re-capture must record in it, or the nose gets no depth.
  const std::string mode =
      a.depth_mode_changed ? " with the depth recorded at " + depth_mode_text(a.depth_mode) + " (its Min-Z " + fmt(a.min_z_mm, 0) + " mm)"
                           : "";
  if (a.passes_at_advised && a.advised_depth_mm < a.face_depth_mm)
    s += "the camera at <= " + fmt(a.advised_depth_mm, 0) + " mm from the face (now " + fmt(a.face_depth_mm, 0) + " mm)" + mode +
         " would be expected to pass (" + fmt(a.predicted_at_advised_mm, 2) + " mm there)";
  else if (a.passes_at_advised && !mode.empty())
    s += "the camera at " + fmt(a.advised_depth_mm, 0) + " mm from the face (now " + fmt(a.face_depth_mm, 0) + " mm)" + mode +
         " would be expected to pass (" + fmt(a.predicted_at_advised_mm, 2) + " mm there)";
  else if (a.passes_at_advised)
    s += "the capture would pass up to " + fmt(a.limit_depth_mm, 0) + " mm from the face (now " + fmt(a.face_depth_mm, 0) + " mm)";
  else
    s += "even at " + fmt(a.advised_depth_mm, 0) + " mm from the face (now " + fmt(a.face_depth_mm, 0) + " mm; the nearest " +
         (a.nearest_by_frame   ? "at which the face stays in the colour frame"
          : a.depth_mode_known ? "at which the face's nearest point stays beyond the " + depth_mode_text(a.depth_mode) +
                                     " depth mode's Min-Z (" + fmt(a.min_z_mm, 0) + " mm)"
                               : std::string("advised for the D415")) +
         ") it would be " + fmt(a.predicted_at_advised_mm, 2) +
         " mm: this pose does not hold the information at this noise; turn the face more head-on";
  if (a.passes_at_advised && a.nearest_by_frame && a.advised_depth_mm <= a.nearest_mm)
    s += ", the nearest at which the face stays in the colour frame";
  if (a.static_share >= 0) {
    const std::string repeated = "the sensor repeats " + fmt(100 * a.static_share, 0) + " % of its noise from frame to frame";
    if (a.frames_needed > 0)
      s += "; or " + std::to_string(a.frames_needed) + " still frames fused at this distance (now " + std::to_string(a.frames) + "; " +
           repeated + ")";
    else
      s += "; more still frames would not do it (" + repeated + ": " + fmt(a.predicted_at_max_frames_mm, 2) + " mm with " +
           std::to_string(a.max_frames) + ")";
  } else if (a.frames <= 1) {
    s += "; fusing a burst of still frames helps by as much of the noise as changes from frame to frame (not measurable on one frame)";
  }
  if (a.forehead_covered)
    s += "; the forehead is covered (its colour is not the skin's: a cap or a drape over it, or a haze over the lens), and the fit "
         "lacks the forehead the pose leans on most: uncover it (the cap's edge above the hairline) before re-capturing, if you can";
  return s;
}

std::string refusal_with_advice(const Verdict& v, const CaptureAdvice& a) {
  std::string s = v.reason;
  // A mendable rule refused first: the advice is `precision`'s, which its reason does not name.
  if (v.rule != "precision")
    s += "; the pose's standard error inside the head is too wide as well (" + fmt(a.precision_spread_mm, 2) + " mm; limit " +
         fmt(a.limit_mm, 2) + " mm), and the sensor's noise inflates both alike";
  return s + "; " + advice_sentence(a);
}

}  // namespace facereg
