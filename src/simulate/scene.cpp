// The noise-free scene: skin and occluders rendered exactly, a drape plane behind, and the pixels a
// D415 can never measure (grazing incidence, stereo occlusion shadow, the edge band's holes).
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "edge_mixing.hpp"
#include "facereg/core/error.hpp"
#include "facereg/simulate/simulate.hpp"

namespace facereg {
namespace {

constexpr double kDeg = M_PI / 180.0;

void append(Mesh& to, const Mesh& from) {
  const int offset = static_cast<int>(to.vertices.size());
  to.vertices.insert(to.vertices.end(), from.vertices.begin(), from.vertices.end());
  to.normals.insert(to.normals.end(), from.normals.begin(), from.normals.end());
  for (const auto& t : from.triangles) to.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
}

// Marks pixels the right imager cannot see. The D415 measures depth in the left imager with the
// right one B to its right (+x); in a rectified pair a pixel at column u and disparity d = f B / z
// appears at u - d in the right image, hidden when a nearer pixel further right lands on or left
// of it. That is the invalid band RealSense shows on the left of every foreground edge.
void mark_occlusion_shadow(const Image<float>& depth, double f_px, double baseline_mm, Image<uint8_t>& invalid) {
  for (int y = 0; y < depth.height; ++y) {
    double min_right = std::numeric_limits<double>::infinity();  // min over u' > u of u' - d(u')
    for (int x = depth.width - 1; x >= 0; --x) {
      const double z = depth(x, y);
      if (!(z > 0)) continue;
      const double r = x - f_px * baseline_mm / z;
      if (r >= min_right + 0.5) invalid(x, y) = 1;  // half a pixel: the stereo matcher's resolution
      min_right = std::min(min_right, r);
    }
  }
}

}  // namespace

Mesh flat_target_mesh(double size_mm) {
  const float h = static_cast<float>(0.5 * size_mm);
  Mesh m;
  // y = 0 plane, normal -Y (anterior); counter-clockwise seen from -Y. The centre comes first:
  // it is the target's "nose tip" (first most anterior vertex), which must stay in view.
  m.vertices = {{0, 0, 0}, {-h, 0, -h}, {h, 0, -h}, {h, 0, h}, {-h, 0, h}};
  m.normals.assign(5, Vec3f(0, -1, 0));
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 1}};
  return m;
}

SimulatedScene render_scene(const Mesh& skin, const SimulateOptions& o) {
  validate(o);
  SimulatedScene s;
  s.camera = d415_color_camera(o.width, o.height);
  if (o.fx > 0) s.camera.fx = o.fx;
  if (o.fy > 0) s.camera.fy = o.fy;
  s.pose = simulated_pose(skin, o);
  s.pose.ct_to_camera = o.head_motion * s.pose.ct_to_camera;
  if (o.render_other_view) {  // the depth imager of simulate --bag: same head pose, its own camera
    s.camera = o.view_camera;
    s.pose.ct_to_camera = o.color_to_view * s.pose.ct_to_camera;
  }
  const PinholeCamera& cam = s.camera;

  // The face must be in view: the nose tip (most anterior skin point) well inside the image.
  Vec3 nose = skin.vertices[0].cast<double>();
  for (const Vec3f& v : skin.vertices)
    if (v.y() < nose.y()) nose = v.cast<double>();
  const Eigen::Vector2d px = cam.project(s.pose.ct_to_camera * nose);
  if (px.x() < 0.1 * cam.width || px.x() > 0.9 * cam.width || px.y() < 0.1 * cam.height || px.y() > 0.9 * cam.height)
    throw InputError("simulate: the face leaves the view at this pose (the nose tip projects to pixel (" + std::to_string(px.x()) + ", " +
                     std::to_string(px.y()) + "))");

  // The pose and the occluders' placement come from the CT skin; the camera sees the patient's
  // skin, and tape and pads lie on it. first_triangle[i] starts the i-th labelled part.
  s.occluders = layout_occluders(skin, o);
  Mesh scene = patient_skin(skin, o);
  std::vector<std::pair<int, SceneLabel>> parts{{0, SceneLabel::kSkin}};
  for (const LabelledMesh& m : occluder_meshes(s.occluders, scene)) {
    parts.push_back({static_cast<int>(scene.triangles.size()), m.label});
    append(scene, m.mesh);
  }
  s.noise_gain = noise_gain_image(s.occluders.noise_texture, cam.width, cam.height);
  const RenderResult r = render_pinhole(scene, s.pose.ct_to_camera, cam);

  // Drape / table: a fronto-parallel plane behind the head (the patient lies on it and the
  // camera looks down on the face), so it stays put when the head turns.
  s.background_z_mm = s.pose.farthest_z_mm + o.background_gap_mm;
  s.depth = Image<float>(cam.width, cam.height, static_cast<float>(s.background_z_mm));
  s.label = Image<uint8_t>(cam.width, cam.height, static_cast<uint8_t>(SceneLabel::kBackground));
  s.normal = Image<Vec3f>(cam.width, cam.height, Vec3f(0, 0, -1));
  s.invalid = Image<uint8_t>(cam.width, cam.height, 0);
  const double cos_invalid = std::cos(o.grazing_invalid_deg * kDeg);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const int t = r.triangle(x, y);
      if (t < 0 || !(r.depth(x, y) < s.background_z_mm)) continue;
      s.depth(x, y) = r.depth(x, y);
      const auto part = std::upper_bound(parts.begin(), parts.end(), t, [](int tri, const auto& p) { return tri < p.first; }) - 1;
      s.label(x, y) = static_cast<uint8_t>(part->second);
      // Orient toward the camera: inside a nostril the camera may see a surface's back side.
      const Vec3 ray = cam.unproject(x, y, 1.0).normalized();
      Vec3 n = r.normal(x, y).cast<double>();
      if (n.dot(ray) > 0) n = -n;
      s.normal(x, y) = n.cast<float>();
      if (-n.dot(ray) < cos_invalid) s.invalid(x, y) = 1;  // grazing: too little texture per pixel to match
    }
  // Disparity in colour pixels: depth is aligned to colour, so the shadow is sized for its focal length.
  mark_occlusion_shadow(s.depth, cam.fx, o.baseline_mm, s.invalid);
  mark_depth_edges(s, o);  // holes and mixed depths around depth jumps
  const Lighting light = lighting(o);
  if (light.shadows) s.shadow = cast_shadows(scene, s.pose.ct_to_camera, cam, s.depth, s.label, light.position_mm);
  if (o.ointment) {
    const FaceAnchors& f = s.occluders.anchors;
    const Vec3 shiny[3] = {f.eyes[0], f.eyes[1], f.mouth};
    s.ointment = ointment_mask(cam, s.pose.ct_to_camera, s.depth, s.label, shiny);
  }
  // Nearer than Min-Z the disparity lies beyond the matcher's search range: no depth there.
  const double min_z = simulated_min_z_mm(o);
  for (size_t i = 0; i < s.depth.data.size(); ++i)
    if (s.depth.data[i] < min_z) s.invalid.data[i] = 1;
  return s;
}

}  // namespace facereg
