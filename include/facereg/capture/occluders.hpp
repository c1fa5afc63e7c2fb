/// Things standing off the face in the depth image: an endotracheal tube and its connector and
/// hose, a tube holder -- thin objects with air between them and the skin. Found from the depth
/// alone (no CT, no pose, no idea where the tube goes): a pixel belongs to an occluder when, along
/// some image direction, the surface on BOTH sides of it within `half_width_mm` lies at least
/// `stand_off_mm` deeper. A free-standing cylinder of diameter <= 2 x half_width_mm passes that
/// test across its axis wherever it stands off; the face mostly does not, because the skin is
/// attached; what of it does (the nose tip, convex corners of the head's outline against the
/// drapes) comes in small patches, dropped by area (measured in tests/test_occluders.cpp against
/// the simulator's labels, frontal to profile).
/// Tape and eye pads (a millimetre proud of the skin) are not found here: the fine stage's robust
/// kernel and the verdict deal with those. @file
#pragma once

#include "facereg/capture/capture.hpp"

namespace facereg {

struct OccluderOptions {
  /// A tube is 9-12 mm across, its connector ~15 mm, a corrugated hose ~22 mm: 15 mm either side
  /// covers all of them. The nose tip's half-width at 25 mm of protrusion is larger (~17-20 mm).
  double half_width_mm = 15.0;
  /// Farther in front of what is beside it than the nose tip is in front of the alae (~15-20 mm).
  double stand_off_mm = 25.0;
  double head_depth_mm = 250.0;  ///< pixels farther than this behind the 2nd-percentile depth are not examined
  /// Connected patches smaller than this are not occluders: the visible part of a tube leaving the
  /// mouth is >= 12 mm x 60 mm; the head's own corners and the nose tip pass the test in patches of
  /// ~20-200 mm^2 (tests/test_occluders.cpp).
  double min_area_mm2 = 400.0;
};

/// 1 = occluder, 0 = not (or no depth). Same size as the depth image.
Image<uint8_t> find_occluders(const Capture& capture, const OccluderOptions& options = {});

}  // namespace facereg
