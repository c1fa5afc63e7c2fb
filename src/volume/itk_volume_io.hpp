// Internal: the ITK side of volume reading. ITK 5.2 ships its own (older) Eigen, which
// cannot share a translation unit with the system Eigen 3.4, so this interface uses only
// std types and itk_volume_io.cpp is the one file that includes ITK's image IO.
#pragma once

#include <string>
#include <vector>

namespace facereg::detail {

struct RawVolume {
  int size[3] = {0, 0, 0};
  double origin[3] = {0, 0, 0};
  double spacing[3] = {1, 1, 1};
  double direction[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major, columns = axis directions
  std::vector<float> values;
  std::string series_uid;  // DICOM SeriesInstanceUID read
  int series_found = 0;    // DICOM series in the folder
  std::string modality;    // DICOM Modality (0008,0060) of the series read; empty for files
  std::string note;        // which series was chosen and why
};

// Both throw facereg::InputError naming the path, in one line. bin_to_mm > 0: voxels averaged
// in bins of about that size (VolumeReadOptions::bin_to_mm).
RawVolume itk_read_dicom_folder(const std::string& dir, const std::string& series_uid, double bin_to_mm = 0);
RawVolume itk_read_volume_file(const std::string& path, double bin_to_mm = 0);

// GDCM and ITK print warnings to stderr for harmless things (private tags, missing optional
// attributes); the reader reports problems as InputError instead. Idempotent.
void itk_silence_warnings();

}  // namespace facereg::detail
