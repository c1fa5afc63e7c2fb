// simulate --bag: the same pose seen by the colour camera and by the depth imager (docs/bag.md).
#include "facereg/simulate/bag_sim.hpp"

#include <cmath>

#include "facereg/core/error.hpp"

namespace facereg {

Rigid BagSimOptions::default_depth_to_color() {
  Rigid t = Rigid::Identity();
  // 0.3 deg about a skew axis: every rotation component is exercised, none is large.
  t.linear() = Eigen::AngleAxisd(0.3 * M_PI / 180.0, Vec3(0.4, 1.0, 0.3).normalized()).toRotationMatrix();
  t.translation() = Vec3(14.8, 0.12, -0.25);
  return t;
}

PinholeCamera simulated_depth_camera(const SimulateOptions& options, const BagSimOptions& b) {
  PinholeCamera cam;
  cam.width = options.depth_mode.width;
  cam.height = options.depth_mode.height;
  cam.fx = cam.fy = b.depth_fx > 0 ? b.depth_fx : simulated_depth_focal_px(options);
  cam.cx = 0.5 * (cam.width - 1);
  cam.cy = 0.5 * (cam.height - 1);
  return cam;
}

BagSimulation simulate_bag(const Mesh& skin, const SimulateOptions& options, const BagSimOptions& b, const MotionSpec* motion,
                           const Mesh* other_skin) {
  validate(options);
  if (!(b.depth_fx >= 0)) throw InputError("simulate: the depth camera needs fx >= 0");
  BagSimulation out;
  SimulateOptions depth_view = options;
  depth_view.render_other_view = true;
  const PinholeCamera cam = depth_view.view_camera = simulated_depth_camera(options, b);
  depth_view.color_to_view = b.depth_to_color.inverse();
  Simulation depth;
  if (motion) {  // each frame at its own pose, both views
    out.color.scene = render_scene(skin, options);
    for (int f = 0; f < options.frames; ++f) {
      out.color.frames.push_back(simulate_moving_frame(skin, other_skin, options, *motion, f).capture);
      depth.frames.push_back(simulate_moving_frame(skin, other_skin, depth_view, *motion, f).capture);
    }
  } else {
    out.color = simulate(skin, options);
    depth = simulate(skin, depth_view);
  }

  BagRecording& rec = out.recording;
  rec.depth_camera.pinhole = cam;
  rec.color_camera.pinhole = out.color.scene.camera;
  // The lens models a D415 reports, with the zero coefficients of its rectified streams.
  rec.depth_camera.distortion.model = LensDistortion::Model::kBrownConrady;
  rec.color_camera.distortion.model = LensDistortion::Model::kInverseBrownConrady;
  rec.depth_to_color = b.depth_to_color;
  rec.depth_units = options.depth_scale;
  for (size_t f = 0; f < out.color.frames.size(); ++f) {
    rec.depth.push_back(depth.frames[f].depth);
    rec.color.push_back(out.color.frames[f].color);
    rec.times_s.push_back(0.1 + static_cast<double>(f) / (motion ? motion->fps : 30.0));  // the D415's 30 fps by default
  }
  return out;
}

Simulation write_simulated_bag(const std::string& path, const Mesh& skin, const SimulateOptions& options, const BagSimOptions& bag,
                               const MotionSpec* motion, const Mesh* other_skin) {
  BagSimulation sim = simulate_bag(skin, options, bag, motion, other_skin);
  write_bag(path, sim.recording);
  return std::move(sim.color);
}

}  // namespace facereg
