// PNG in memory with libpng, base64 with dlib: the report embeds its pictures.
// zlib level 1: the page's pictures are written on every registration, and level 1 makes them
// several times faster than the default level for files ~20 % larger (docs/benchmarks.md).
#include <dlib/base64.h>
#include <png.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "facereg/report/pictures.hpp"

namespace facereg {

static_assert(sizeof(Rgb) == 3, "Rgb must be packed for libpng");

namespace {

void append(png_structp png, png_bytep data, png_size_t n) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), n);
}

void fail(png_structp, png_const_charp message) { throw std::runtime_error(std::string("png_data_uri: ") + message); }

}  // namespace

std::string png_data_uri(const Image<Rgb>& image) {
  std::string bytes;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, fail, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) throw std::runtime_error("png_data_uri: out of memory");
  try {
    png_set_write_fn(png, &bytes, append, nullptr);
    png_set_compression_level(png, 1);
    png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < image.height; ++y)
      png_write_row(png, reinterpret_cast<png_const_bytep>(&image.data[static_cast<size_t>(y) * image.width]));
    png_write_end(png, nullptr);
  } catch (...) {
    png_destroy_write_struct(&png, &info);
    throw;
  }
  png_destroy_write_struct(&png, &info);
  std::istringstream in(bytes);
  std::ostringstream out;
  dlib::base64().encode(in, out);
  std::string b64 = out.str();
  b64.erase(std::remove(b64.begin(), b64.end(), '\n'), b64.end());  // dlib breaks lines; a URI has none
  return "data:image/png;base64," + b64;
}

}  // namespace facereg
