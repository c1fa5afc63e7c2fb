/// The patient's skin from CT or MR: the outer air/soft-tissue iso-surface of the head alone
/// (headrest, table and noise dropped, airways and sinuses filled), in LPS mm. @file
#pragma once

#include <limits>
#include <string>

#include "facereg/core/types.hpp"

namespace facereg {

struct SkinOptions {
  /// Level of the surface in the volume's units (HU on a CT); NaN = automatic (auto_skin_level):
  /// midway between the air and soft-tissue histogram peaks (about -500 HU on CT), where a
  /// blurred air/skin step edge crosses its half height.
  double iso_hu = std::numeric_limits<double>::quiet_NaN();
  /// Ball opening (mm) that cuts bridges thinner than about twice this between the head and the
  /// headrest/table before the head is picked as the largest component.
  double opening_radius_mm = 3.0;
  /// A largest component smaller than this is not a head (InputError).
  double min_head_volume_ml = 250.0;
};

struct SkinInfo {
  /// In the volume's units: HU only when `hounsfield` (the names stay for the CT case).
  double iso_hu = 0;  ///< the iso-value used
  double air_hu = 0;  ///< histogram peaks behind the automatic iso-value
  double tissue_hu = 0;
  bool hounsfield = false;     ///< the values looked like HU (air near -1000)
  std::string modality_guess;  ///< "CT" or "MR", from the histogram (see SkinLevel)
  std::string level_rule;      ///< how the level was chosen
  double head_volume_ml = 0;   ///< the kept solid, cavities filled
  /// How well the surface is known (skin_model_sigma_mm): the background noise next to the
  /// head (1.4826 MAD, volume units), the median of noise / |gradient| over the vertices (mm),
  /// and the model sigma the verdict uses for this skin.
  double background_noise = 0;
  double edge_sigma_mm = 0;
  double model_sigma_mm = 0;
  int vertices = 0, triangles = 0;
};

/// The automatic skin level and what it rests on.
struct SkinLevel {
  double iso = 0;              ///< the level, volume units
  double air = 0;              ///< background (air) mode
  double tissue = 0;           ///< soft-tissue mode
  bool hounsfield = false;     ///< a CT in HU: >= 5 % of voxels in air (-1100..-700) and >= 2 % soft tissue
  std::string modality_guess;  ///< "CT" (HU, or raw with soft tissue 850-1200 units above air), else "MR"
  std::string rule;            ///< which rule chose the level, one line
};
/// A CT in HU keeps the CT rule (air peak in -1100..-700, soft tissue in -200..200, midway,
/// clamped to -700..-200). Anything else (CT without its rescale, MR of any weighting and type):
/// Otsu's split of the histogram separates the background (air, MR noise) from the head, the
/// level lies midway between the background's mode and the tissue's mode.
SkinLevel auto_skin_level(const Volume& volume);

/// The iso-value the automatic mode picks for `volume` (auto_skin_level(volume).iso).
double auto_skin_iso_hu(const Volume& volume, double* air_hu = nullptr, double* tissue_hu = nullptr);

/// The skin model's error for the verdict's noise model (NoiseModel::model_sigma_mm): 0.15 mm on
/// voxels up to 1.2 mm (the sample CT's 0.96 x 0.96 x 1.5 mm, geometric mean 1.1 mm), growing with
/// the voxel's geometric mean beyond (a 1.6 mm MR voxel: 0.2 mm); at least the edge's own noise
/// (noise / gradient: low-SNR MR edges place the surface less well than CT's 1000 HU step).
double skin_model_sigma_mm(const Vec3& spacing_mm, double edge_sigma_mm);

/// The modality to report: the DICOM Modality tag when the reader had one, else the skin level's
/// histogram guess.
std::string head_modality(const std::string& dicom_modality, const SkinInfo& info);

/// One connected triangle mesh in LPS mm, outward unit normals, counter-clockwise seen from
/// outside (whatever the volume's direction matrix, reflections included). Vertices lie on the
/// HU iso-surface (marching cubes on the HU, restricted to the head). Open where the head
/// leaves the scanned volume. Throws InputError when the volume holds no head.
Mesh extract_skin(const Volume& volume, const SkinOptions& options = {}, SkinInfo* info = nullptr);

/// Points spread roughly uniformly over the surface (about one per spacing_mm x spacing_mm
/// cell), each with the interpolated outward normal. Deterministic.
PointCloud sample_surface(const Mesh& mesh, double spacing_mm);

}  // namespace facereg
