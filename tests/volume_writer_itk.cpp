#include "volume_writer_itk.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

#include <cstdio>

#include "gdcmAttribute.h"
#include "gdcmReader.h"
#include "gdcmTrace.h"
#include "gdcmWriter.h"
#include "itkGDCMImageIO.h"
#include "itkImage.h"
#include "itkImageFileWriter.h"
#include "itkMetaDataObject.h"

namespace facereg::test {
namespace {

template <typename Image>
void set_geometry(Image* image, const GridData& g, int k) {
  typename Image::PointType origin;
  for (int r = 0; r < 3; ++r) origin[r] = g.origin[r] + g.direction[3 * r + 2] * g.spacing[2] * k;
  typename Image::SpacingType spacing;
  for (int a = 0; a < 3; ++a) spacing[a] = g.spacing[a];
  typename Image::DirectionType d;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) d(r, c) = g.direction[3 * r + c];
  image->SetOrigin(origin);
  image->SetSpacing(spacing);
  image->SetDirection(d);
}

// A text value (DS, UI...) padded to the even length DICOM wants.
void set_text(gdcm::DataSet& ds, const gdcm::Tag& tag, gdcm::VR vr, std::string value) {
  if (value.size() % 2) value += vr == gdcm::VR::UI ? '\0' : ' ';
  gdcm::DataElement e(tag);
  e.SetVR(vr);
  e.SetByteValue(value.data(), static_cast<uint32_t>(value.size()));
  ds.Replace(e);
}

}  // namespace

void write_dicom_series(const GridData& g, const std::string& dir, const std::string& series_uid, unsigned shuffle_seed) {
  itk::Object::GlobalWarningDisplayOff();
  gdcm::Trace::WarningOff();
  using Slice = itk::Image<int16_t, 3>;
  std::vector<int> names(g.size[2]);
  std::iota(names.begin(), names.end(), 1);
  std::shuffle(names.begin(), names.end(), std::mt19937(shuffle_seed));
  const size_t plane = static_cast<size_t>(g.size[0]) * g.size[1];
  for (int k = 0; k < g.size[2]; ++k) {
    auto slice = Slice::New();
    Slice::RegionType region;
    region.SetSize({{static_cast<itk::SizeValueType>(g.size[0]), static_cast<itk::SizeValueType>(g.size[1]), 1}});
    slice->SetRegions(region);
    slice->Allocate();
    for (size_t p = 0; p < plane; ++p) slice->GetBufferPointer()[p] = static_cast<int16_t>(std::lround(g.values[k * plane + p]));
    set_geometry(slice.GetPointer(), g, k);
    // A slice's own frame is right-handed (row, column, row x column); the stack order is in the positions.
    Slice::DirectionType d = slice->GetDirection();
    const double n[3] = {d(1, 0) * d(2, 1) - d(2, 0) * d(1, 1), d(2, 0) * d(0, 1) - d(0, 0) * d(2, 1),
                         d(0, 0) * d(1, 1) - d(1, 0) * d(0, 1)};
    for (int r = 0; r < 3; ++r) d(r, 2) = n[r];
    slice->SetDirection(d);
    auto& dict = slice->GetMetaDataDictionary();
    auto set = [&dict](const char* tag, const std::string& value) { itk::EncapsulateMetaData<std::string>(dict, tag, value); };
    set("0008|0016", "1.2.840.10008.5.1.4.1.1.2");
    set("0008|0018", series_uid + "." + std::to_string(k + 1));
    set("0008|0060", "CT");
    set("0020|000d", series_uid + ".0");
    set("0020|000e", series_uid);
    set("0020|0013", std::to_string(k + 1));
    set("0028|0004", "MONOCHROME2");
    set("0028|1052", "-1024");
    set("0028|1053", "1");
    auto io = itk::GDCMImageIO::New();
    io->KeepOriginalUIDOn();
    auto writer = itk::ImageFileWriter<Slice>::New();
    writer->SetImageIO(io);
    writer->SetInput(slice);
    writer->SetFileName(dir + "/s" + std::to_string(names[k]) + ".dcm");
    writer->Update();
  }
}

void copy_dicom_slice_shifted(const std::string& from, const std::string& to, double shift_mm) {
  gdcm::Reader reader;
  reader.SetFileName(from.c_str());
  if (!reader.Read()) throw std::runtime_error(from + ": not readable");
  gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  gdcm::Attribute<0x0020, 0x0032> ipp;
  ipp.SetFromDataSet(ds);
  gdcm::Attribute<0x0020, 0x0037> iop;
  iop.SetFromDataSet(ds);
  const double r[3] = {iop.GetValue(0), iop.GetValue(1), iop.GetValue(2)}, c[3] = {iop.GetValue(3), iop.GetValue(4), iop.GetValue(5)};
  const double n[3] = {r[1] * c[2] - r[2] * c[1], r[2] * c[0] - r[0] * c[2], r[0] * c[1] - r[1] * c[0]};
  // Written as text (DS) here: GDCM's own DS formatting trips -Wstringop-truncation in its header.
  char position[96];
  std::snprintf(position, sizeof position, "%.4f\\%.4f\\%.4f", ipp.GetValue(0) + shift_mm * n[0], ipp.GetValue(1) + shift_mm * n[1],
                ipp.GetValue(2) + shift_mm * n[2]);
  set_text(ds, gdcm::Tag(0x0020, 0x0032), gdcm::VR::DS, position);
  const gdcm::Tag sop_tag(0x0008, 0x0018);
  const gdcm::ByteValue* old_uid = ds.GetDataElement(sop_tag).GetByteValue();
  std::string uid = old_uid ? std::string(old_uid->GetPointer(), old_uid->GetLength()) : "2.25.1";
  while (!uid.empty() && (uid.back() == '\0' || uid.back() == ' ')) uid.pop_back();
  uid += ".9";
  set_text(ds, sop_tag, gdcm::VR::UI, uid);
  gdcm::Writer writer;
  writer.SetFile(reader.GetFile());
  writer.SetFileName(to.c_str());
  if (!writer.Write()) throw std::runtime_error(to + ": cannot write");
}

void write_volume_file(const GridData& g, const std::string& path) {
  itk::Object::GlobalWarningDisplayOff();
  if (g.size[2] == 1) {
    using Image2 = itk::Image<float, 2>;
    auto image = Image2::New();
    Image2::RegionType region;
    region.SetSize({{static_cast<itk::SizeValueType>(g.size[0]), static_cast<itk::SizeValueType>(g.size[1])}});
    image->SetRegions(region);
    image->Allocate();
    std::copy(g.values.begin(), g.values.end(), image->GetBufferPointer());
    auto writer = itk::ImageFileWriter<Image2>::New();
    writer->SetInput(image);
    writer->SetFileName(path);
    writer->Update();
    return;
  }
  using Image3 = itk::Image<float, 3>;
  auto image = Image3::New();
  Image3::RegionType region;
  region.SetSize({{static_cast<itk::SizeValueType>(g.size[0]), static_cast<itk::SizeValueType>(g.size[1]),
                   static_cast<itk::SizeValueType>(g.size[2])}});
  image->SetRegions(region);
  image->Allocate();
  std::copy(g.values.begin(), g.values.end(), image->GetBufferPointer());
  set_geometry(image.GetPointer(), g, 0);
  auto writer = itk::ImageFileWriter<Image3>::New();
  writer->SetInput(image);
  writer->SetFileName(path);
  writer->UseCompressionOff();
  writer->Update();
}

}  // namespace facereg::test
