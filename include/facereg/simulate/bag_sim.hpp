/// The simulator's RealSense .bag (facereg simulate --bag): colour at the colour camera's own
/// intrinsics, depth NOT aligned, rendered from the depth imager's own pose and intrinsics, with
/// the depth->colour extrinsics a D415 reports. The truth stays the colour camera's ct_to_camera. @file
#pragma once

#include "facereg/capture/bag.hpp"
#include "facereg/simulate/motion.hpp"
#include "facereg/simulate/simulate.hpp"

namespace facereg {

/// The depth imager's resolution is SimulateOptions::depth_mode, the one the noise and Min-Z follow.
struct BagSimOptions {
  double depth_fx = 0;  ///< 0: simulated_depth_focal_px (the native focal scaled to the depth mode)
  /// Depth imager (left IR) -> colour camera, mm: the D415's colour camera sits ~15 mm to the
  /// right of the left imager, with a factory rotation well under 0.5 deg.
  Rigid depth_to_color = default_depth_to_color();
  static Rigid default_depth_to_color();
};

struct BagSimulation {
  Simulation color;        ///< the colour camera's simulation: its pose is the truth
  BagRecording recording;  ///< what simulate --bag writes
};

/// The depth imager's pinhole for these options.
PinholeCamera simulated_depth_camera(const SimulateOptions& options, const BagSimOptions& bag);

/// Throws InputError (as simulate) when the face leaves either view. With `motion` (motion.hpp)
/// every frame is rendered at its own pose (`other_skin`: the head from motion->swap_frame on);
/// the colour simulation then holds the unmoved scene and no frames (the truths: moving_pose).
BagSimulation simulate_bag(const Mesh& skin, const SimulateOptions& options, const BagSimOptions& bag = {},
                           const MotionSpec* motion = nullptr, const Mesh* other_skin = nullptr);
/// simulate_bag + write_bag to `path`; returns the colour camera's simulation (the truth).
Simulation write_simulated_bag(const std::string& path, const Mesh& skin, const SimulateOptions& options, const BagSimOptions& bag = {},
                               const MotionSpec* motion = nullptr, const Mesh* other_skin = nullptr);

}  // namespace facereg
