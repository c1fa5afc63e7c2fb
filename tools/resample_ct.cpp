// Resamples a CT (volume file or DICOM folder, as ITK reads it) onto another grid size over the
// same field of view (trilinear), for the big-CT benchmark: e.g. the sample's 256x256x108 at
// 0.96 x 0.96 x 1.5 mm to 512x512x400 (0.48 x 0.48 x 0.40 mm, a normal head CT). Writes a 16-bit
// volume file (.nrrd, .mha, .nii...) and/or a DICOM series (one int16 file per slice). Output
// goes to /tmp or another scratch folder, never into the repository.
//   build/bin/resample_ct --in data/sample/ct.nrrd --size 512 512 400 --nrrd /tmp/ct512.nrrd --dicom /tmp/ct512_dicom
#include <CLI/CLI.hpp>
#include <array>
#include <filesystem>
#include <iostream>
#include <string>

#include "../tests/volume_writer_itk.hpp"
#include "itkCastImageFilter.h"
#include "itkImage.h"
#include "itkImageFileReader.h"
#include "itkImageFileWriter.h"
#include "itkLinearInterpolateImageFunction.h"
#include "itkResampleImageFilter.h"

int main(int argc, char** argv) {
  CLI::App app{"Resample a CT onto a finer or coarser grid over the same field of view"};
  std::string in, nrrd, dicom;
  std::array<unsigned, 3> size{512, 512, 400};
  app.add_option("--in", in, "volume file")->required();
  app.add_option("--size", size, "output grid size (i j k)");
  app.add_option("--nrrd", nrrd, "write a 16-bit volume file here (.nrrd, .mha, .nii)");
  app.add_option("--dicom", dicom, "write a DICOM series into this folder");
  CLI11_PARSE(app, argc, argv);
  using Image = itk::Image<float, 3>;
  try {
    auto reader = itk::ImageFileReader<Image>::New();
    reader->SetFileName(in);
    reader->Update();
    const Image* src = reader->GetOutput();
    const auto n = src->GetLargestPossibleRegion().GetSize();
    // Same extent (first voxel's outer corner to the last one's), finer voxels.
    Image::SpacingType spacing;
    Image::PointType origin = src->GetOrigin();
    Image::SizeType out_size;
    for (unsigned a = 0; a < 3; ++a) {
      out_size[a] = size[a];
      spacing[a] = src->GetSpacing()[a] * n[a] / size[a];
      const double shift = 0.5 * (spacing[a] - src->GetSpacing()[a]);
      for (unsigned r = 0; r < 3; ++r) origin[r] += src->GetDirection()(r, a) * shift;
    }
    auto resample = itk::ResampleImageFilter<Image, Image>::New();
    resample->SetInput(src);
    resample->SetInterpolator(itk::LinearInterpolateImageFunction<Image>::New());
    resample->SetSize(out_size);
    resample->SetOutputSpacing(spacing);
    resample->SetOutputOrigin(origin);
    resample->SetOutputDirection(src->GetDirection());
    resample->SetDefaultPixelValue(-1024);
    resample->Update();
    const Image* out = resample->GetOutput();
    if (!nrrd.empty()) {
      using Short = itk::Image<short, 3>;
      auto cast = itk::CastImageFilter<Image, Short>::New();
      cast->SetInput(out);
      auto writer = itk::ImageFileWriter<Short>::New();
      writer->SetInput(cast->GetOutput());
      writer->SetFileName(nrrd);
      writer->UseCompressionOn();
      writer->Update();
    }
    if (!dicom.empty()) {
      facereg::test::GridData g;
      for (int a = 0; a < 3; ++a) {
        g.size[a] = static_cast<int>(out_size[a]);
        g.origin[a] = origin[a];
        g.spacing[a] = spacing[a];
        for (int b = 0; b < 3; ++b) g.direction[3 * a + b] = src->GetDirection()(a, b);
      }
      g.values.assign(out->GetBufferPointer(), out->GetBufferPointer() + out->GetLargestPossibleRegion().GetNumberOfPixels());
      std::filesystem::create_directories(dicom);
      facereg::test::write_dicom_series(g, dicom, "2.25.512512400", 1);
    }
  } catch (const itk::ExceptionObject& e) {
    std::cerr << in << ": " << e.GetDescription() << "\n";
    return 2;
  }
  return 0;
}
