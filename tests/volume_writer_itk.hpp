// Test helper: writes volumes with ITK/GDCM (DICOM series with shuffled names, or one file).
// std-only interface: ITK's bundled Eigen must not meet the system Eigen in a test TU.
#pragma once

#include <string>
#include <vector>

namespace facereg::test {

struct GridData {
  int size[3] = {0, 0, 0};
  double origin[3] = {0, 0, 0};
  double spacing[3] = {1, 1, 1};
  double direction[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major, columns = axis directions
  std::vector<float> values;                          // HU, i fastest
};

// One DICOM CT file per slice k (IPP/IOP/PixelSpacing from the grid; HU stored as int16 with
// RescaleIntercept -1024), named from a seeded shuffle so that name order says nothing.
void write_dicom_series(const GridData& grid, const std::string& dir, const std::string& series_uid, unsigned shuffle_seed);

// A copy of one DICOM slice file moved `shift_mm` along its slice normal (ImagePositionPatient
// changed, a new SOPInstanceUID), every other tag kept: a slice of the same series at another
// place, as a second reconstruction exported under the same series UID would be.
void copy_dicom_slice_shifted(const std::string& from, const std::string& to, double shift_mm);

// One volume file (.nrrd/.mha/.nii...), float HU; size[2] == 1 writes a 2D image.
void write_volume_file(const GridData& grid, const std::string& path);

}  // namespace facereg::test
