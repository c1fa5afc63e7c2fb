// std-only face of the ITK transform writer: ITK's bundled Eigen must not meet the system
// Eigen, so only itk_transform_io.cpp includes ITK.
#pragma once

#include <array>
#include <string>

namespace facereg::detail {

// Writes the rigid 4x4 (row-major, last row 0 0 0 1) as an ITK text transform file
// (#Insight Transform File V1.0, AffineTransform_double_3_3) through itk::TransformFileWriter.
// The extension picks ITK's writer: `path` must end in .tfm or .txt. Throws InputError.
void write_itk_affine(const std::array<double, 16>& row_major, const std::string& path);

}  // namespace facereg::detail
