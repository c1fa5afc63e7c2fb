// The mask operations of src/skin/mask_ops.hpp done by ITK's filters, for bench_mask_ops.cpp's
// side-by-side (the library keeps its own, faster on these masks). ITK-only translation unit.
#include <algorithm>
#include <limits>

#include "itkBinaryFillholeImageFilter.h"
#include "itkBinaryReconstructionByDilationImageFilter.h"
#include "itkBinaryShapeKeepNObjectsImageFilter.h"
#include "itkImage.h"
#include "itkSignedMaurerDistanceMapImageFilter.h"
#include "itkSliceBySliceImageFilter.h"
#include "itk_mask_ops.hpp"

namespace facereg::detail::itk_variant {
namespace {

using MaskImage = itk::Image<uint8_t, 3>;
using DistanceImage = itk::Image<float, 3>;

size_t voxel_count(const Size3& s) { return static_cast<size_t>(s[0]) * s[1] * s[2]; }

// An ITK image over the mask's own bytes (no copy; the filters only read their inputs).
MaskImage::Pointer wrap(const Mask& mask, const Size3& size, const Spacing3& spacing = {1, 1, 1}) {
  auto image = MaskImage::New();
  MaskImage::RegionType region;
  for (unsigned a = 0; a < 3; ++a) region.SetSize(a, static_cast<itk::SizeValueType>(size[a]));
  image->SetRegions(region);
  image->SetSpacing(spacing.data());
  image->GetPixelContainer()->SetImportPointer(const_cast<uint8_t*>(mask.data()), mask.size(), false);
  return image;
}

void copy_out(const MaskImage* image, Mask& mask) { std::copy_n(image->GetBufferPointer(), mask.size(), mask.begin()); }

}  // namespace

std::vector<float> squared_distance_to(const Mask& mask, const Size3& size, const Spacing3& spacing_mm) {
  const size_t n = voxel_count(size);
  std::vector<float> d2(n, std::numeric_limits<float>::infinity());
  if (std::none_of(mask.begin(), mask.end(), [](uint8_t m) { return m != 0; })) return d2;
  // Maurer's exact EDT measures from the object's contour: outside the object that is the
  // distance to the nearest object voxel (the nearest one always borders the background); the
  // object's own voxels are 0 here.
  auto edt = itk::SignedMaurerDistanceMapImageFilter<MaskImage, DistanceImage>::New();
  edt->SetInput(wrap(mask, size, spacing_mm));
  edt->SetBackgroundValue(0);
  edt->SetSquaredDistance(true);
  edt->SetUseImageSpacing(true);
  edt->SetInsideIsPositive(false);
  edt->Update();
  const float* out = edt->GetOutput()->GetBufferPointer();
  for (size_t i = 0; i < n; ++i) d2[i] = mask[i] ? 0.0f : std::max(0.0f, out[i]);
  return d2;
}

size_t keep_largest_component(Mask& mask, const Size3& size) {
  auto keep = itk::BinaryShapeKeepNObjectsImageFilter<MaskImage>::New();
  keep->SetInput(wrap(mask, size));
  keep->SetForegroundValue(1);
  keep->SetBackgroundValue(0);
  keep->SetFullyConnected(false);  // 6-connected
  keep->SetNumberOfObjects(1);
  keep->SetAttribute("NumberOfPixels");
  keep->Update();
  copy_out(keep->GetOutput(), mask);
  return static_cast<size_t>(std::count(mask.begin(), mask.end(), 1));
}

void drop_components_reaching(Mask& mask, const Size3& size, const Mask& seeds) {
  // The components of `mask` holding a seed: reconstruction by dilation of the seeds under it.
  auto reach = itk::BinaryReconstructionByDilationImageFilter<MaskImage>::New();
  reach->SetMarkerImage(wrap(seeds, size));
  reach->SetMaskImage(wrap(mask, size));
  reach->SetForegroundValue(1);
  reach->SetBackgroundValue(0);
  reach->SetFullyConnected(false);
  reach->Update();
  const uint8_t* reached = reach->GetOutput()->GetBufferPointer();
  for (size_t i = 0; i < mask.size(); ++i)
    if (reached[i]) mask[i] = 0;
}

void fill_enclosed(Mask& mask, const Size3& size) {
  auto fill = itk::BinaryFillholeImageFilter<MaskImage>::New();
  fill->SetInput(wrap(mask, size));
  fill->SetForegroundValue(1);
  fill->SetFullyConnected(false);  // background reaches the border through faces only
  fill->Update();
  copy_out(fill->GetOutput(), mask);
}

void fill_slice_holes(Mask& mask, const Size3& size, int axis) {
  using SliceImage = itk::Image<uint8_t, 2>;
  auto fill2d = itk::BinaryFillholeImageFilter<SliceImage>::New();
  fill2d->SetForegroundValue(1);
  fill2d->SetFullyConnected(false);  // 4-connected in the slice
  auto slices = itk::SliceBySliceImageFilter<MaskImage, MaskImage>::New();
  slices->SetInput(wrap(mask, size));
  slices->SetFilter(fill2d);
  slices->SetDimension(static_cast<unsigned>(axis));
  slices->Update();
  copy_out(slices->GetOutput(), mask);
}

}  // namespace facereg::detail::itk_variant
