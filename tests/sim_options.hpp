// Simulated captures for the registration tests, dressed as the operating room dresses a face:
// one builder of SimulateOptions from a pose, a noise scale and the occluders (so that the tests
// do not each repeat it).
#pragma once

#include <cstdint>
#include <string>

#include "facereg/simulate/simulate.hpp"

namespace facereg::test {

struct Dress {
  double yaw = 0, pitch = 0, roll = 0, distance = 500;  // deg, deg, deg, mm (SimulateOptions)
  double noise = 1.0;                                   // x the D415 model
  DrapeEdge drape = DrapeEdge::kNone;
  bool tube = false, tape = false, eye_pads = false;
  double depth_scale = 0.001;  // metres per depth unit
};

// The simulator's defaults for everything else (colours, tube size and bend drawn from `seed`), in
// the depth mode a user would record in at that distance (choose_user_depth_mode: 848x480 nearer
// than 449 mm, else 1280x720).
SimulateOptions dressed(const Dress& dress, uint64_t seed);
// "yaw +30 pitch +0 roll +0 550 mm 1x tube tape pads drape chin" (what is on, in that order).
std::string describe(const Dress& dress);

}  // namespace facereg::test
