#include "facereg/volume/read_volume.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include "facereg/core/error.hpp"
#include "itk_volume_io.hpp"

namespace facereg {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// Volume files go by extension; anything else gets a message saying what would be accepted.
void check_file_kind(const std::string& path) {
  const std::string name = lower(fs::path(path).filename().string());
  for (const char* ext : {".nii", ".nii.gz", ".nrrd", ".nhdr", ".mha", ".mhd"})
    if (ends_with(name, ext)) return;
  for (const char* ext : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".gif"})
    if (ends_with(name, ext)) throw InputError(path + ": a 2D image, not a CT volume (give a DICOM folder or a volume file)");
  if (ends_with(name, ".dcm") || ends_with(name, ".ima"))
    throw InputError(path + ": a single DICOM file; give the folder holding the whole series");
  throw InputError(path + ": not a DICOM folder nor a .nii/.nii.gz/.nrrd/.nhdr/.mha/.mhd volume file");
}

void check_folder(const std::string& path) {
  std::error_code ec;
  fs::directory_iterator it(path, ec);
  if (ec) throw InputError(path + ": cannot list the folder (" + ec.message() + ")");
  for (const auto& entry : it)
    if (entry.is_regular_file(ec)) return;
  throw InputError(path + ": empty folder (no files; expected one DICOM file per slice)");
}

void check_geometry(const Volume& v, const std::string& path) {
  for (int a = 0; a < 3; ++a) {
    if (v.size[a] < 1) throw InputError(path + ": empty volume");
    if (!(v.spacing[a] > 0) || !std::isfinite(v.spacing[a])) throw InputError(path + ": invalid voxel spacing");
  }
  // Direction cosines must be a rotation or a reflection: the skin and the renderer rely on it.
  if (!v.direction.allFinite() || !(v.direction.transpose() * v.direction).isIdentity(1e-3))
    throw InputError(path + ": direction cosines are not orthonormal (sheared or tilted grid is not supported)");
  if (!v.origin.allFinite()) throw InputError(path + ": invalid origin");
}

}  // namespace

Volume read_volume(const std::string& path, const VolumeReadOptions& options, VolumeReadInfo* info) {
  std::error_code ec;
  if (path.empty()) throw InputError("--ct: no path given");
  if (!fs::exists(path, ec)) throw InputError(path + ": no such file or folder");
  const bool is_dir = fs::is_directory(path, ec);
  if (is_dir) {
    check_folder(path);
  } else {
    check_file_kind(path);
    if (!options.series_uid.empty()) throw InputError(path + ": --series applies to DICOM folders only");
  }
  detail::RawVolume raw = is_dir ? detail::itk_read_dicom_folder(path, options.series_uid, options.bin_to_mm)
                                 : detail::itk_read_volume_file(path, options.bin_to_mm);
  Volume v;
  for (int a = 0; a < 3; ++a) {
    v.size[a] = raw.size[a];
    v.origin[a] = raw.origin[a];
    v.spacing[a] = raw.spacing[a];
    for (int b = 0; b < 3; ++b) v.direction(a, b) = raw.direction[3 * a + b];
  }
  v.values = std::move(raw.values);
  check_geometry(v, path);
  if (info) {
    info->source_kind = is_dir ? "dicom" : "file";
    info->series_uid = raw.series_uid;
    info->series_found = raw.series_found;
    info->note = raw.note;
    info->modality = raw.modality;
  }
  return v;
}

}  // namespace facereg
