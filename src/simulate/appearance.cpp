// The light on the simulated face, the shadows it casts, and where ointment shines
// (docs/simulator.md, "Hair, cap, ointment, light").
#include "facereg/simulate/appearance.hpp"

#include <algorithm>
#include <cmath>

#include "facereg/core/error.hpp"
#include "facereg/simulate/simulate.hpp"

namespace facereg {

const char* to_string(LightKind light) {
  switch (light) {
    case LightKind::kCamera:
      return "camera";
    case LightKind::kOverhead:
      return "overhead";
    case LightKind::kSide:
      return "side";
    case LightKind::kFlat:
      break;
  }
  return "flat";
}

LightKind parse_light(const std::string& s, const std::string& what) {
  for (LightKind k : {LightKind::kCamera, LightKind::kOverhead, LightKind::kSide, LightKind::kFlat})
    if (s == to_string(k)) return k;
  throw InputError(what + ": '" + s + "' is not camera, overhead, side or flat");
}

Lighting lighting(const SimulateOptions& o) {
  Lighting L;  // the lens's light: 60 mm above it, a little ambient, no visible shadow
  const double face = o.distance_mm;
  switch (o.light) {
    case LightKind::kCamera:
      break;
    case LightKind::kOverhead:  // ~800 mm from the face, toward the top of the head (image up) and a little to a side
      L = {Vec3(150, -550, face - 550), 0.08, true};
      break;
    case LightKind::kSide:  // a lamp beside the table, low: half the face in its own shade
      L = {Vec3(700, -100, face - 300), 0.06, true};
      break;
    case LightKind::kFlat:  // a shadowless theatre light: no shading for a face detector to read
      L = {Vec3(0, -60, 0), 1.0, false};
      break;
  }
  return L;
}

Image<uint8_t> cast_shadows(const Mesh& scene, const Rigid& mesh_to_camera, const PinholeCamera& cam, const Image<float>& depth,
                            const Image<uint8_t>& label, const Vec3& light) {
  Image<uint8_t> shadow(cam.width, cam.height, 0);
  Vec3 target = Vec3::Zero();
  int n = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x)
      if (label(x, y)) {
        target += cam.unproject(x, y, depth(x, y));
        ++n;
      }
  if (n == 0) return shadow;
  target /= n;
  // The lamp's own camera, looking at the scene's centre; 1024 px over +-220 mm there.
  const Vec3 zl = (target - light).normalized();
  const Vec3 xl = (std::abs(zl.y()) < 0.9 ? Vec3::UnitY() : Vec3::UnitX()).cross(zl).normalized();
  const Vec3 yl = zl.cross(xl);
  Mat3 R;
  R.row(0) = xl.transpose();
  R.row(1) = yl.transpose();
  R.row(2) = zl.transpose();
  Rigid camera_to_light = Rigid::Identity();
  camera_to_light.linear() = R;
  camera_to_light.translation() = -R * light;
  PinholeCamera lamp;
  lamp.width = lamp.height = 1024;
  lamp.fx = lamp.fy = 512.0 * (target - light).norm() / 220.0;
  lamp.cx = lamp.cy = 511.5;
  const RenderResult seen = render_pinhole(scene, camera_to_light * mesh_to_camera, lamp);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      if (!label(x, y)) continue;
      const Vec3 p = camera_to_light * cam.unproject(x, y, depth(x, y));
      const Eigen::Vector2d q = lamp.project(p);
      const int u = static_cast<int>(std::lround(q.x())), v = static_cast<int>(std::lround(q.y()));
      if (!seen.depth.contains(u, v) || seen.triangle(u, v) < 0) continue;
      if (p.z() > seen.depth(u, v) + 1.5 + 0.01 * p.z()) shadow(x, y) = 1;
    }
  return shadow;
}

Image<uint8_t> ointment_mask(const PinholeCamera& cam, const Rigid& ct_to_camera, const Image<float>& depth, const Image<uint8_t>& label,
                             const Vec3 (&anchors)[3]) {
  Image<uint8_t> mask(cam.width, cam.height, 0);
  const Rigid camera_to_ct = ct_to_camera.inverse();
  const double half_w[3] = {17, 17, 28}, half_h[3] = {8, 8, 9};  // closed eyelids' tear film; the lips with their balm
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      if (label(x, y) != static_cast<uint8_t>(SceneLabel::kSkin)) continue;
      const Vec3 p = camera_to_ct * cam.unproject(x, y, depth(x, y));
      for (int i = 0; i < 3; ++i) {
        const double ex = (p.x() - anchors[i].x()) / half_w[i], ez = (p.z() - anchors[i].z()) / half_h[i];
        if (ex * ex + ez * ez <= 1 && std::abs(p.y() - anchors[i].y()) < 15) mask(x, y) = 1;
      }
    }
  return mask;
}

}  // namespace facereg
