// Where the simulated camera is: the D415 colour intrinsics and the CT->camera pose.
#include <cmath>
#include <limits>
#include <string>

#include "facereg/core/error.hpp"
#include "facereg/simulate/simulate.hpp"

namespace facereg {
namespace {

constexpr double kDeg = M_PI / 180.0;

[[noreturn]] void bad(const std::string& what) { throw InputError("simulate options: " + what); }

}  // namespace

PinholeCamera d415_color_camera(int width, int height) {
  // OV2740 at 1920x1080: HFOV 69.4 deg (D400 datasheet). Other aspect ratios are centre crops
  // of the scaled sensor (640x480 -> 1440x1080 crop), hence the larger of the two scales; this
  // gives fx ~ 616 px at 640x480, which is what librealsense reports for that mode.
  const double f_native = 960.0 / std::tan(0.5 * 69.4 * kDeg);
  const double scale = std::max(width / 1920.0, height / 1080.0);
  PinholeCamera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = f_native * scale;
  cam.cx = 0.5 * (width - 1);  // pixel centres at integer coordinates
  cam.cy = 0.5 * (height - 1);
  return cam;
}

double simulated_depth_focal_px(const SimulateOptions& o) { return depth_mode_focal_px(o.depth_mode, o.depth_focal_px); }
double depth_mode_px_in_camera(const PinholeCamera& cam, const SimulateOptions& o) { return cam.fx / simulated_depth_focal_px(o); }

double simulated_min_z_mm(const SimulateOptions& o) {
  return o.clip_min_z ? depth_min_z_mm(simulated_depth_focal_px(o), o.depth_mode.disparity_shift_px, o.baseline_mm) : 0.0;
}

void choose_user_depth_mode(SimulateOptions& o, double margin_mm) {
  if (!o.clip_min_z) return;
  o.depth_mode = DepthMode{1280, 720, o.depth_mode.disparity_shift_px};
  if (o.distance_mm < simulated_min_z_mm(o) + margin_mm) o.depth_mode = DepthMode{848, 480, o.depth_mode.disparity_shift_px};
}

double d415_depth_rms_mm(double z_mm, const SimulateOptions& o) {
  return o.noise * z_mm * z_mm * o.subpixel / (simulated_depth_focal_px(o) * o.baseline_mm);
}

void validate(const SimulateOptions& o) {
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(o.yaw_deg) || !finite(o.pitch_deg) || !finite(o.roll_deg)) bad("yaw, pitch and roll must be finite");
  if (std::abs(o.yaw_deg) > 90 || std::abs(o.pitch_deg) > 60 || std::abs(o.roll_deg) > 90)
    bad("pose out of range (|yaw| <= 90, |pitch| <= 60, |roll| <= 90 deg): the face would leave the camera");
  if (!(o.distance_mm >= 150 && o.distance_mm <= 3000)) bad("--distance must be 150..3000 mm (D415 working range)");
  if (!(o.depth_scale >= 1e-5 && o.depth_scale <= 0.01)) bad("--depth-scale must be 1e-5..0.01 m per unit");
  if (!(o.noise >= 0 && o.noise <= 100)) bad("--noise must be 0..100");
  if (o.width < 16 || o.height < 16 || o.width > 4096 || o.height > 4096) bad("--width/--height must be 16..4096 px");
  if (!(o.fx >= 0) || !(o.fy >= 0) || !finite(o.fx) || !finite(o.fy)) bad("--fx/--fy must be positive (0 = D415 default)");
  if (o.frames < 1 || o.frames > 10000) bad("--frames must be 1..10000");
  if (!(o.dropout >= 0 && o.dropout < 1)) bad("dropout must be in [0, 1)");
  if (!depth_mode_in_range(o.depth_mode)) bad("--depth-mode must be 16..4096 px each way");
  if (!(o.depth_mode.disparity_shift_px >= 0 && o.depth_mode.disparity_shift_px <= 512)) bad("--disparity-shift must be 0..512 px");
  if (!(o.stereo_window_px >= 1 && o.stereo_window_px <= 31)) bad("--stereo-window must be 1..31 px");
  if (!(o.edge_mixing >= 0 && o.edge_mixing <= 1)) bad("--edge-mixing must be 0..1");
  if (!(o.edge_band_px >= 0.5 && o.edge_band_px <= 10)) bad("--edge-band must be 0.5..10 px");
  if (!(o.static_noise_share >= 0 && o.static_noise_share <= 1)) bad("--static-noise-share must be 0..1");
  if (!(std::abs(o.skin_offset_mm) <= 5)) bad("--skin-offset must be -5..5 mm");
  if (!(o.skin_deform_mm >= 0 && o.skin_deform_mm <= 5)) bad("--skin-deform must be 0..5 mm");
  if (!(o.skin_deform_wavelength_mm >= 20 && o.skin_deform_wavelength_mm <= 500)) bad("--skin-wavelength must be 20..500 mm");
  if (!(o.tube_bend_deg >= 0 && o.tube_bend_deg <= 90)) bad("--tube-bend must be 0..90 deg (0 = drawn in 30..70)");
  if (!(o.tube_diameter_mm == 0 || (o.tube_diameter_mm >= 5 && o.tube_diameter_mm <= 20)))
    bad("--tube-diameter must be 5..20 mm (0 = drawn in 9..12)");
  if (o.tube_side == TubeSide::kUp && o.tube_from != TubeFrom::kNostril)
    bad("--tube-side up is a nasotracheal tube's way over the nose: it needs --tube-from nostril");
  if (o.tube_from == TubeFrom::kNostril && o.tube_bend_deg > 60) bad("--tube-bend from a nostril must be 0..60 deg off the face's plane");
  if ((o.pilot_line || o.tube_wrap) && !o.tube) bad("--pilot-line and --tube-wrap need --tube");
  if (!(o.noise_texture >= 0 && o.noise_texture <= 0.9)) bad("--noise-texture must be 0..0.9");
  if (!(std::abs(o.depth_bias_pct) <= 10)) bad("--depth-bias must be -10..10 %");
  if (!(o.depth_ring_pct >= 0 && o.depth_ring_pct <= 10)) bad("--depth-ring must be 0..10 %");
  for (const Vec3* c : {&o.tape_colour, &o.pad_colour, &o.drape_colour, &o.hair_colour, &o.cap_colour})
    if (c->minCoeff() >= 0 && !(c->maxCoeff() <= 255))
      bad("--tape-colour/--pad-colour/--drape-colour/--hair-colour/--cap-colour: components must be 0..255");
  if (!(o.skin_colour.minCoeff() >= 0 && o.skin_colour.maxCoeff() <= 255)) bad("--skin-colour: components must be 0..255");
  if (!(o.beard_mm == 0 || (o.beard_mm >= 1 && o.beard_mm <= 30))) bad("--beard-mm must be 1..30 mm (0 = drawn in 5..20)");
  if (o.beard_mm > 0 && !o.beard) bad("--beard-mm needs --beard");
  if (!(o.haze >= 0 && o.haze <= 0.6)) bad("--haze must be 0..0.6");
  // The deepest drape pixel must fit the 16-bit depth range.
  if (o.distance_mm + 1000 > 65535.0 * o.depth_scale * 1000.0) bad("--depth-scale too small for --distance: depth would overflow 16 bits");
}

SimulatedPose simulated_pose(const Mesh& skin, const SimulateOptions& o) {
  if (skin.vertices.empty()) throw InputError("simulate: the skin mesh is empty");
  Eigen::AlignedBox3d box;
  for (const Vec3f& v : skin.vertices) box.extend(v.cast<double>());
  SimulatedPose pose;
  pose.head_centre_ct = box.center();

  // Frontal: rows are the camera axes in LPS (x = +X left, y = -Z inferior, z = +Y posterior).
  Mat3 frontal;
  frontal << 1, 0, 0,  //
      0, 0, -1,        //
      0, 1, 0;
  const Mat3 head = (Eigen::AngleAxisd(o.roll_deg * kDeg, Vec3::UnitY()) * Eigen::AngleAxisd(o.pitch_deg * kDeg, Vec3::UnitX()) *
                     Eigen::AngleAxisd(o.yaw_deg * kDeg, Vec3::UnitZ()))
                        .toRotationMatrix();
  const Mat3 R = frontal * head;

  // Head centre on the optical axis; slide along it until the nearest vertex is at distance_mm.
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  for (const Vec3f& v : skin.vertices) {
    const double z = (R * (v.cast<double>() - pose.head_centre_ct)).z();
    if (z < zmin) {
      zmin = z;
      pose.nearest_ct = v.cast<double>();
    }
    zmax = std::max(zmax, z);
  }
  const double tz = o.distance_mm - zmin;
  pose.ct_to_camera = Rigid::Identity();
  pose.ct_to_camera.linear() = R;
  pose.ct_to_camera.translation() = Vec3(0, 0, tz) - R * pose.head_centre_ct;
  pose.farthest_z_mm = zmax + tz;
  return pose;
}

}  // namespace facereg
