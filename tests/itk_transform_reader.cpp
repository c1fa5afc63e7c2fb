#include "itk_transform_reader.hpp"

#include <stdexcept>

#include "itkTransform.h"
#include "itkTransformFileReader.h"

namespace facereg::test {

ItkTransformFile map_with_itk_transform_file(const std::string& path, const std::vector<std::array<double, 3>>& points) {
  auto reader = itk::TransformFileReaderTemplate<double>::New();
  reader->SetFileName(path);
  reader->Update();
  const auto* list = reader->GetTransformList();
  if (list->size() != 1) throw std::runtime_error(path + ": " + std::to_string(list->size()) + " transforms");
  const auto* transform = dynamic_cast<const itk::Transform<double, 3, 3>*>(list->front().GetPointer());
  if (!transform) throw std::runtime_error(path + ": not a 3D transform");
  ItkTransformFile out;
  out.class_name = transform->GetNameOfClass();
  for (const auto& p : points) {
    itk::Point<double, 3> in;
    for (int i = 0; i < 3; ++i) in[i] = p[i];
    const auto q = transform->TransformPoint(in);
    out.mapped.push_back({q[0], q[1], q[2]});
  }
  return out;
}

}  // namespace facereg::test
