#pragma once

#include <string>

#include "facereg/core/types.hpp"

namespace facereg {

struct VolumeReadOptions {
  /// DICOM: pick this series; empty = the CT series with most slices, else the T1 MR series with
  /// most slices, else any MR, localizers and single slices last.
  std::string series_uid;
  /// > 0: average voxels in bins of round(bin_to_mm / spacing) per axis while reading, so that a
  /// fine CT (512x512x400 at 0.5 mm) arrives at about this resolution without its full grid ever
  /// being held as float (DICOM series are streamed in slabs). 0: the file's own grid.
  double bin_to_mm = 0;
};

struct VolumeReadInfo {
  std::string source_kind;  ///< "dicom" or "file"
  std::string series_uid;   ///< DICOM series read
  int series_found = 0;     ///< DICOM series in the folder
  std::string modality;     ///< DICOM Modality tag ("CT", "MR", ...); empty for volume files (no such tag)
  std::string note;         ///< human-readable, e.g. which series was chosen and why
};

/// Reads a DICOM folder or a .nii/.nii.gz/.nrrd/.nhdr/.mha/.mhd file in LPS mm: a CT's values in
/// HU (DICOM rescale applied), anything else in its stored units.
/// Throws InputError naming the path and the problem.
Volume read_volume(const std::string& path, const VolumeReadOptions& options = {}, VolumeReadInfo* info = nullptr);

}  // namespace facereg
