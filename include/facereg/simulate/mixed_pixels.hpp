/// The simulator's mixed pixels at depth edges (SimulateOptions::edge_mixing, docs/simulator.md,
/// "Depth edges") as a mask, for what measures a surface in a simulated capture. @file
#pragma once

#include "facereg/simulate/simulate.hpp"

namespace facereg {

/// 1 = the scene's mixed pixel (SimulatedScene::mixed): a depth between two surfaces, not either's.
Image<uint8_t> mixed_mask(const SimulatedScene& scene);

}  // namespace facereg
