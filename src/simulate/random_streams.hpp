// The simulator's random streams (docs/simulator.md, "Frames and determinism"): one
// std::mt19937_64 per (seed, index, tag), so any frame, and any part of a capture that has a tag
// of its own, is regenerated alone and adding a part leaves the others' draws unchanged.
#pragma once

#include <cstdint>
#include <random>

namespace facereg::sim_random {

inline std::mt19937_64 stream(uint64_t seed, uint32_t index, uint32_t tag) {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), index, tag};
  return std::mt19937_64(seq);
}

/// Uniform in (0, 1) from the generator's top 53 bits (portable, unlike std's distributions).
inline double uniform_open(std::mt19937_64& rng) { return (static_cast<double>(rng() >> 11) + 0.5) * (1.0 / 9007199254740992.0); }

constexpr uint32_t kFrameTag = 0x0d415u, kStaticTag = 0x57a71cu, kShineTag = 0x5a1bu, kEdgeTag = 0xed9e5u;

}  // namespace facereg::sim_random
