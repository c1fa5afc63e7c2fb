// PNG in memory with libpng's simplified API, base64 with dlib: the report embeds its pictures.
#include <dlib/base64.h>
#include <png.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "facereg/report/pictures.hpp"

namespace facereg {

static_assert(sizeof(Rgb) == 3, "Rgb must be packed for libpng");

std::string png_data_uri(const Image<Rgb>& image) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = 0;
  // First call sizes the buffer, the second writes it.
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.data.data(), 0, nullptr))
    throw std::runtime_error(std::string("png_data_uri: ") + png.message);
  std::string bytes(size, '\0');
  if (!png_image_write_to_memory(&png, bytes.data(), &size, 0, image.data.data(), 0, nullptr))
    throw std::runtime_error(std::string("png_data_uri: ") + png.message);
  bytes.resize(size);
  std::istringstream in(bytes);
  std::ostringstream out;
  dlib::base64().encode(in, out);
  std::string b64 = out.str();
  b64.erase(std::remove(b64.begin(), b64.end(), '\n'), b64.end());  // dlib breaks lines; a URI has none
  return "data:image/png;base64," + b64;
}

}  // namespace facereg
