/// The face points a fit takes, with what their colour shows is not skin left out (tape, eye
/// pads, a drape: skin_colour.hpp) -- one crop for register_capture (under the coarse pose) and
/// the tracker (under the last accepted pose), so that a tracked frame leaves out what its full
/// registration left out. Decided from the colour alone, before fine: nothing that merely misfits
/// the CT is left out. @file
#pragma once

#include <vector>

#include "facereg/capture/skin_colour.hpp"
#include "facereg/pipeline/register.hpp"

namespace facereg {

/// The skin colour of the forehead `ct_to_camera` points at (no tape, pad or drape covers it):
/// learned from the colour pixels of those `points` (camera mm) that map into the CT face
/// frame's forehead region (forehead_region). A forehead whose pixels mostly lie outside the skin
/// locus is covered: then the face's pixels in the locus teach it (SkinColour::from_face).
SkinColour forehead_skin_colour(const CtModel& model, const Capture& capture, const std::vector<Vec3>& points, const Rigid& ct_to_camera,
                                const SkinColourOptions& options = {});

/// crop_face of `points` under `ct_to_camera`, leaving out each point whose colour pixel
/// find_not_skin marks for `colour` (FaceCrop::left_out counts them), judged only in the box the
/// CT face target covers under the pose (+ 8 px: a point off the skin may project beside it). A
/// `colour` not valid leaves nothing out. `not_skin` (optional): receives find_not_skin's mask, for
/// the verdict's view of what hides the face (CameraView).
FaceCrop crop_skin_face(const CtModel& model, const Capture& capture, const std::vector<Vec3>& points, const Rigid& ct_to_camera,
                        const SkinColour& colour, size_t max_points, const SkinColourOptions& options = {},
                        Image<uint8_t>* not_skin = nullptr);

}  // namespace facereg
