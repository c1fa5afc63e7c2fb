#include "itk_transform_io.hpp"

#include "facereg/core/error.hpp"
#include "itkAffineTransform.h"
#include "itkTransformFileWriter.h"

namespace facereg::detail {

void write_itk_affine(const std::array<double, 16>& m, const std::string& path) {
  using Affine = itk::AffineTransform<double, 3>;
  auto transform = Affine::New();
  Affine::MatrixType linear;
  Affine::OutputVectorType translation;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) linear(r, c) = m[4 * r + c];
    translation[r] = m[4 * r + 3];
  }
  // Centre stays at the origin, so ITK's offset equals this translation: x -> A x + t.
  transform->SetMatrix(linear);
  transform->SetTranslation(translation);
  auto writer = itk::TransformFileWriterTemplate<double>::New();
  writer->SetInput(transform);
  writer->SetFileName(path);
  try {
    writer->Update();
  } catch (const itk::ExceptionObject&) {  // its description spans lines; the error is one
    throw InputError(path + ": cannot write the ITK transform file");
  }
}

}  // namespace facereg::detail
