#include <dlib/image_io.h>
#include <dlib/pixel.h>

#include "facereg/core/error.hpp"
#include "facereg/core/output_file.hpp"
#include "facereg/face/ct_face.hpp"

namespace facereg {

void save_face_picture(const CtFace& face, const std::string& png_path) {
  const Image<uint8_t>& gray = face.picture;
  dlib::array2d<dlib::rgb_pixel> img(gray.height, gray.width);
  for (int y = 0; y < gray.height; ++y)
    for (int x = 0; x < gray.width; ++x) img[y][x] = dlib::rgb_pixel(gray(x, y), gray(x, y), gray(x, y));
  for (int i = 0; i < kLandmarkCount; ++i) {
    const bool registration = i >= kRegistrationFirst && i <= kRegistrationLast;
    const int radius = registration ? 3 : 2;
    const dlib::rgb_pixel colour = registration ? dlib::rgb_pixel(255, 40, 40) : dlib::rgb_pixel(40, 220, 40);
    const double cx = face.landmarks_2d.px[i].x(), cy = face.landmarks_2d.px[i].y();
    for (int dy = -radius; dy <= radius; ++dy)
      for (int dx = -radius; dx <= radius; ++dx) {
        const int x = static_cast<int>(std::lround(cx)) + dx, y = static_cast<int>(std::lround(cy)) + dy;
        if (dx * dx + dy * dy <= radius * radius && gray.contains(x, y)) img[y][x] = colour;
      }
  }
  write_atomically(png_path, [&](const std::string& temporary) { dlib::save_png(img, temporary); });
}

}  // namespace facereg
