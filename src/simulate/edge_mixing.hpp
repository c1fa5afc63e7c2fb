// Depth discontinuities as a D4 stereo matcher returns them (docs/simulator.md, "Depth edges"):
// a band around every jump whose pixels are holes or mixed depths between the two surfaces.
#pragma once

#include "facereg/simulate/simulate.hpp"

namespace facereg {

/// 1 = within `radius` px of a depth jump (> max(8 mm, 2 % of z) between 4-neighbours).
Image<uint8_t> depth_edge_band(const Image<float>& depth, double radius);

/// The band of s.depth into s.invalid (holes) and s.mixed (SimulateOptions::edge_mixing): with
/// mixing off the band is all holes, halo_px colour px wide (the simulator before session 14).
void mark_depth_edges(SimulatedScene& s, const SimulateOptions& options);

/// Frame `frame`'s depth at the scene's mixed pixels: 0 = not mixed, < 0 = a hole in this frame,
/// else the depth (mm) the matcher returns there before the noise.
Image<float> mixed_depth_of_frame(const SimulatedScene& s, const SimulateOptions& options, int frame);

}  // namespace facereg
