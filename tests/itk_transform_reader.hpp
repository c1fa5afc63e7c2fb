// Test helper: reads an ITK transform file with itk::TransformFileReader and maps points
// through it with ITK's own TransformPoint. std-only interface: ITK's bundled Eigen must not
// meet the system Eigen in a test TU.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace facereg::test {

struct ItkTransformFile {
  std::string class_name;                     // e.g. "AffineTransform"
  std::vector<std::array<double, 3>> mapped;  // the points through the file's transform
};

// Throws std::runtime_error when the file holds not exactly one transform.
ItkTransformFile map_with_itk_transform_file(const std::string& path, const std::vector<std::array<double, 3>>& points);

}  // namespace facereg::test
