#include "sim_options.hpp"

#include <cstdio>

namespace facereg::test {

SimulateOptions dressed(const Dress& d, uint64_t seed) {
  SimulateOptions so;
  so.yaw_deg = d.yaw;
  so.pitch_deg = d.pitch;
  so.roll_deg = d.roll;
  so.distance_mm = d.distance;
  so.noise = d.noise;
  so.drape = d.drape;
  so.tube = d.tube;
  so.tape = d.tape;
  so.eye_pads = d.eye_pads;
  so.depth_scale = d.depth_scale;
  so.seed = seed;
  choose_user_depth_mode(so);  // nearer than 1280x720's Min-Z a user records at 848x480
  return so;
}

std::string describe(const Dress& d) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "yaw %+.0f pitch %+.0f roll %+.0f %.0f mm %gx%s%s%s%s%s", d.yaw, d.pitch, d.roll, d.distance, d.noise,
                d.tube ? " tube" : "", d.tape ? " tape" : "", d.eye_pads ? " pads" : "", d.drape == DrapeEdge::kNone ? "" : " drape ",
                d.drape == DrapeEdge::kNone ? "" : to_string(d.drape));
  return buf;
}

}  // namespace facereg::test
