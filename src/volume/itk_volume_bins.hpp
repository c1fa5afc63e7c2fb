// Internal, ITK-facing: reading a volume at about the resolution the skin needs (a 512x512x400
// head CT at 0.5 mm is 4x finer than the ~1 mm the skin and the face need, and 420 MB as float).
// Include only from ITK-only translation units (no Eigen-based facereg header beside it).
#pragma once

#include <string>

#include "itkImage.h"
#include "itkImageIOBase.h"
#include "itkImageSource.h"

namespace facereg::detail {

using ItkVolume = itk::Image<float, 3>;

// `source`'s output, averaged over bins of round(bin_to_mm / spacing) voxels per axis (at
// least 1; bin_to_mm <= 0: no bins) by itk::BinShrinkImageFilter (a box filter: each output voxel
// is the mean of the voxels it covers, so no aliasing from dropped voxels). Streamed in slabs: a
// source that reads only what is asked (a DICOM series) never holds the fine grid whole.
// Appends what it did to `note`.
ItkVolume::Pointer read_binned(itk::ImageSource<ItkVolume>* source, double bin_to_mm, std::string& note);

// A volume file through `io` (ReadImageInformation done), binned as read_binned. Files of 8- or
// 16-bit integers are read in their own type before binning: a 16-bit 512x512x400 CT then needs
// 210 MB, not the 630 MB of reading it as float.
ItkVolume::Pointer read_file_binned(itk::ImageIOBase* io, const std::string& path, double bin_to_mm, std::string& note);

}  // namespace facereg::detail
