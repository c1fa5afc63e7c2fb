#include "tube_geometry.hpp"

#include <cmath>

#include "facereg/simulate/mixed_pixels.hpp"

namespace facereg::test {

std::vector<TubeSample> ett_samples(const TubeLayout& t) {
  std::vector<TubeSample> ett;
  for (const TubeSample& p : t.path)
    if (p.label == SceneLabel::kTube && p.radius_mm == 0.5 * t.diameter_mm) ett.push_back(p);
  return ett;
}

std::vector<double> axis_distances(const Simulation& sim, bool measured, SceneLabel label, const std::vector<TubeSample>& axis,
                                   size_t skip_ends) {
  const SimulatedScene& s = sim.scene;
  const Rigid to_ct = s.pose.ct_to_camera.inverse();
  const Image<uint8_t> mixed = mixed_mask(s);  // between the tube and what lies behind: not its surface
  std::vector<double> d;
  for (int y = 0; y < s.camera.height; ++y)
    for (int x = 0; x < s.camera.width; ++x) {
      if (s.label(x, y) != static_cast<uint8_t>(label)) continue;
      const Capture& c = sim.frames[0];
      if (measured && (c.depth(x, y) == 0 || mixed(x, y))) continue;
      const Vec3 p = to_ct * s.camera.unproject(x, y, measured ? c.depth_mm(x, y) : s.depth(x, y));
      size_t best = 0;
      for (size_t i = 1; i < axis.size(); ++i)
        if ((p - axis[i].centre).squaredNorm() < (p - axis[best].centre).squaredNorm()) best = i;
      if (best < skip_ends || best + skip_ends >= axis.size()) continue;  // the ends: the skin, a step
      const Vec3 r = p - axis[best].centre;
      if (std::abs(r.dot(axis[best].tangent)) > 0.5) continue;
      d.push_back((r - r.dot(axis[best].tangent) * axis[best].tangent).norm());
    }
  return d;
}

}  // namespace facereg::test
