// Shared by the MR tests: the T1 head of ../shared/data (read, skinned and its face found once
// per test process) and the volume variations the skin and landmark steps were not tuned on.
#pragma once

#include <string>

#include "facereg/core/types.hpp"
#include "facereg/face/ct_face.hpp"
#include "facereg/skin/skin.hpp"

namespace facereg::test {

std::string t1_path();  // ../shared/data/mri/T1_head_ext2.nii.gz from the source folder

struct PreparedHead {
  Volume volume;
  SkinInfo skin_info;
  Mesh skin;
  CtFace face;  // landmarks at the field's edge already dropped
  std::array<LandmarkPlace, kLandmarkCount> places{};
};
const PreparedHead& prepared_t1();
// extract_skin + find_ct_face + drop_landmarks_at_field_edge on any head volume.
PreparedHead prepare_head(Volume volume);

// Variations. Rician noise of `sigma` (what magnitude MR does to the background and the edge);
// a smooth multiplicative bias field (1.25 at the head centre, falling with the squared
// distance to 0.75 at 100 mm, never below 0.5: a coil's sensitivity falling to its edges);
// trilinear resampling of the same physical box to `spacing_mm`.
Volume with_rician_noise(const Volume& v, double sigma, unsigned seed);
Volume with_bias_field(const Volume& v, const Vec3& centre_lps);
Volume resampled(const Volume& v, double spacing_mm);

}  // namespace facereg::test
