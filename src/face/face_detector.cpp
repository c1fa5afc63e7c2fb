#include "facereg/face/face_detector.hpp"

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_transforms.h>

#include <filesystem>
#include <mutex>

#include "facereg/core/error.hpp"
#include "facereg/core/parallel.hpp"

namespace facereg {

std::string default_landmark_model_path() { return "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"; }

struct FaceDetector::Impl {
  // dlib's detector keeps scratch state (the image's HOG pyramid): one copy per core, each used
  // by one detection at a time. The shape predictor is read-only while predicting: shared.
  std::vector<dlib::frontal_face_detector> detectors;
  std::unique_ptr<std::mutex[]> busy;
  dlib::shape_predictor predictor;
};

FaceDetector::FaceDetector(const std::string& model_path) : impl_(std::make_unique<Impl>()) {
  impl_->detectors.assign(static_cast<size_t>(default_workers()), dlib::get_frontal_face_detector());
  impl_->busy = std::make_unique<std::mutex[]>(impl_->detectors.size());
  std::error_code ec;
  if (!std::filesystem::is_regular_file(model_path, ec))
    throw InputError(model_path + ": dlib 68-landmark model not found (Debian package libdlib-data)");
  try {
    dlib::deserialize(model_path) >> impl_->predictor;
  } catch (const std::exception& e) {
    throw InputError(model_path + ": cannot read the dlib landmark model (" + std::string(e.what()) + ")");
  }
  if (impl_->predictor.num_parts() != static_cast<unsigned long>(kLandmarkCount))
    throw InputError(model_path + ": landmark model has " + std::to_string(impl_->predictor.num_parts()) + " points, expected 68");
}

FaceDetector::~FaceDetector() = default;

std::optional<Landmarks2D> FaceDetector::detect(const Image<uint8_t>& gray, int max_upsample) const {
  if (gray.empty()) return std::nullopt;
  dlib::array2d<unsigned char> img(gray.height, gray.width);
  for (int y = 0; y < gray.height; ++y)
    for (int x = 0; x < gray.width; ++x) img[y][x] = gray(x, y);
  // A free detector, or wait for the first.
  size_t k = 0;
  while (k < impl_->detectors.size() && !impl_->busy[k].try_lock()) ++k;
  if (k == impl_->detectors.size()) impl_->busy[k = 0].lock();
  std::lock_guard<std::mutex> lock(impl_->busy[k], std::adopt_lock);
  dlib::frontal_face_detector& detector = impl_->detectors[k];
  // The HOG detector's window is 80x80 px: smaller faces need a larger image. Doubling stops
  // at max_upsample or once the image would exceed 2048 px (then faces are not small).
  double scale = 1.0;
  for (int up = 0;; ++up) {
    std::vector<dlib::rect_detection> found;
    detector(img, found);
    if (!found.empty()) {
      const auto best = std::max_element(found.begin(), found.end(),
                                         [](const auto& a, const auto& b) { return a.detection_confidence < b.detection_confidence; });
      const dlib::full_object_detection shape = impl_->predictor(img, best->rect);
      Landmarks2D lm;
      for (int i = 0; i < kLandmarkCount; ++i) lm.px[i] = Eigen::Vector2d(shape.part(i).x(), shape.part(i).y()) / scale;
      lm.detector_score = best->detection_confidence;
      lm.face_box = Eigen::AlignedBox2d(Eigen::Vector2d(best->rect.left(), best->rect.top()) / scale,
                                        Eigen::Vector2d(best->rect.right(), best->rect.bottom()) / scale);
      return lm;
    }
    if (up >= max_upsample || 2 * std::max(img.nc(), img.nr()) > 2048) return std::nullopt;
    dlib::pyramid_up(img);
    scale *= 2.0;
  }
}

}  // namespace facereg
