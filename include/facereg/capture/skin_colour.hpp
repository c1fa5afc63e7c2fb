/// What the colour frame shows is not this face's skin: tape, eye pads, a drape -- things that lie
/// on the face (a millimetre proud of it, or a cloth) rather than stand off it, so that
/// find_occluders (occluders.hpp) cannot see them in the depth. The skin's colour is learned per
/// capture from pixels the caller names (the forehead: no tape, pad or drape covers it), as a
/// chromaticity (r, g, b) / (r + g + b): under one white light the shading changes the intensity,
/// not the chromaticity. A pixel whose chromaticity lies farther from the skin's than the skin's
/// own spread allows is not skin. Nothing here knows the CT or a fit: the decision is the colour's.
/// What colour cannot tell: skin-coloured or clear tape (clear tape is a tenth of a millimetre and
/// harmless; skin-coloured tape a millimetre proud stays in, and the verdict's cell tests judge
/// it -- tests/test_register.cpp). @file
#pragma once

#include <vector>

#include "facereg/capture/capture.hpp"

namespace facereg {

struct SkinColourOptions {
  /// Colour is averaged over a (2 r + 1)^2 box before its chromaticity is taken: 2 DN of sensor
  /// noise per channel then moves a well-lit pixel's chromaticity by ~0.002 instead of ~0.01.
  int smooth_radius_px = 2;
  /// Not skin: chromaticity distance > max(floor, sigmas x the reference's robust spread scaled to
  /// the pixel's intensity). The floor is the skin's own variation over a face (cheeks and nose
  /// redder than the forehead, ~0.01-0.02). Beige tape (226, 210, 182) on the simulator's skin
  /// (224, 172, 140) is 0.064 away, white 0.11, a blue drape 0.3.
  double sigmas = 4.0;
  double floor = 0.03;
  /// Darker than this (sum of the three channels, 0-765) the chromaticity is noise: never excluded.
  double min_intensity = 30.0;
  /// The mask grows by this many pixels: an edge's mixed pixels, the smoothing box, and colour-to-
  /// depth alignment error of a real D415 (~1-2 px).
  int dilate_px = 3;
  /// The smoothing box and the growth stay on one surface: pixels whose depth is within this of
  /// the centre's (the head's outline against the table steps by >= 30 mm; tape by 1 mm).
  double same_surface_mm = 10.0;
  /// A reference of fewer pixels, or spread wider than this (hair, background, a wrong pose's
  /// forehead on a drape), is no skin colour: nothing is excluded then.
  size_t min_reference_pixels = 100;
  double max_reference_spread = 0.03;
};

struct SkinColour {
  bool valid = false;
  double chroma[3] = {0, 0, 0};  ///< median chromaticity of the reference pixels (r, g, b) / (r + g + b)
  double spread = 0;             ///< 1.4826 x median distance of the reference to it
  double intensity = 0;          ///< median r + g + b of the reference
  size_t reference_pixels = 0;
  /// Learned from the face's pixels in the skin locus, not from the reference the caller named:
  /// that reference was not skin-coloured (forehead_skin_colour: a cap or a drape over the
  /// forehead, or a haze over the lens moving the skin out of the locus).
  bool from_face = false;
};

/// The skin colour of `reference` pixels (x, y) of the colour frame. `in_locus_pixels` (optional):
/// receives how many of the pixels it learned from lie in the skin locus (below), the count
/// learn_skin_colour_in_locus of the same pixels would learn from, without learning twice.
SkinColour learn_skin_colour(const Capture& capture, const std::vector<Eigen::Vector2i>& reference, const SkinColourOptions& options = {},
                             size_t* in_locus_pixels = nullptr);

/// The skin colour learned without knowing where the forehead is (the surface search has no pose
/// yet): from those of the `candidates` pixels whose colour lies in a skin locus -- the region of
/// normalised (r, g) that human skin of many tones occupies under lights from horizon to daylight
/// (Soriano et al., Pattern Recognition 36, 2003), away from the white point. Blue, green and
/// white drapes, white tape and pads, a blue hose lie outside it; beige tape may lie inside, a
/// minority that the median and the spread's median ignore.
SkinColour learn_skin_colour_in_locus(const Capture& capture, const std::vector<Eigen::Vector2i>& candidates,
                                      const SkinColourOptions& options = {});

/// 1 = not skin by its colour (grown by dilate_px on its surface), 0 = skin or undecided (no depth,
/// too dark). All zero when `skin` is not valid. `within` (optional): only the pixels of this box
/// (inclusive) are judged, the rest stay 0 -- the smoothing is the cost, and a caller that needs
/// the face or the head only need not pay for the whole frame.
Image<uint8_t> find_not_skin(const Capture& capture, const SkinColour& skin, const SkinColourOptions& options = {},
                             const Eigen::AlignedBox2i* within = nullptr);

/// Of the pixels `not_skin` marks, those farther than `radius_px` (a square) from every pixel of
/// `pixels` it does not mark: what is not skin and lies apart from the skin -- a drape's expanse --
/// rather than on it or beside it (tape 12-25 mm wide, eye pads: their pixels are near skin).
Image<uint8_t> apart_from_skin(const Image<uint8_t>& not_skin, const std::vector<Eigen::Vector2i>& pixels, int radius_px);

}  // namespace facereg
