/// A moving head for the tracking tests (facereg simulate --frames N --motion SPEC): slow drift,
/// breathing-like motion and sudden jumps, each frame rendered at its own pose with fresh sensor
/// noise, and optionally another head from a given frame on (a swapped patient must be refused).
/// The motion is a rigid motion of the head in the camera frame about the head centre (as the
/// pose of simulate.hpp puts it), against frame 0. @file
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "facereg/simulate/simulate.hpp"

namespace facereg {

struct MotionSpec {
  double fps = 30;  ///< the D415's frame rate: frame f is at time f / fps
  /// Drift: constant velocities along a direction and about an axis drawn from the seed.
  double drift_mm_per_s = 0, drift_deg_per_s = 0;
  /// Breathing: a sinusoidal translation of this amplitude (peak, mm) and frequency, mostly
  /// along the optical axis (a supine patient under a camera above), phase from the seed.
  double breathing_mm = 0, breathing_hz = 0.25;
  /// Jumps: from its frame on, the head is moved by `mm` along a direction and turned by `deg`
  /// about an axis, both drawn from the seed (the head stays there).
  struct Jump {
    int frame = 0;
    double mm = 20, deg = 10;
  };
  std::vector<Jump> jumps;
  int swap_frame = -1;  ///< from this frame on the camera sees another head (-1: never)
  bool moves() const { return drift_mm_per_s > 0 || drift_deg_per_s > 0 || breathing_mm > 0 || !jumps.empty(); }
};

/// "drift=MM_PER_S,DEG_PER_S;breathing=MM,HZ;jump=FRAME[,MM,DEG];swap=FRAME;fps=F", any subset
/// in any order (jump may repeat). Throws InputError naming the item that cannot be read.
MotionSpec parse_motion_spec(const std::string& spec);

/// The head's motion at `frame` against frame 0, in the camera frame, turning about the camera
/// point `pivot` (the head centre at frame 0). Deterministic for (spec, seed, frame).
Rigid head_motion(const MotionSpec& spec, uint64_t seed, int frame, const Vec3& pivot);

/// The truth of frame `frame` for `head` (its CT frame -> camera), without rendering.
Rigid moving_pose(const Mesh& head, const SimulateOptions& options, const MotionSpec& spec, int frame);

struct MovingFrame {
  Capture capture;
  Rigid ct_to_camera = Rigid::Identity();  ///< the truth of this frame (the swapped head's own CT frame when swapped)
  double time_s = 0;
  bool swapped = false;
};

/// Frame `frame` of the sequence: options' pose moved by head_motion, the sensor noise of
/// (options.seed, frame). `other_skin` is the head seen from spec.swap_frame on (required then).
/// Throws InputError when the face leaves the view.
MovingFrame simulate_moving_frame(const Mesh& skin, const Mesh* other_skin, const SimulateOptions& options, const MotionSpec& spec,
                                  int frame);

}  // namespace facereg
