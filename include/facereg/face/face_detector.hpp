/// dlib's frontal face detector + 68-landmark shape predictor, loaded once and reused
/// (loading the 95 MB model dominates a single detection). @file
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "facereg/core/types.hpp"

namespace facereg {

std::string default_landmark_model_path();  ///< /usr/share/dlib/shape_predictor_68_face_landmarks.dat

class FaceDetector {
 public:
  /// Throws InputError when the model cannot be read.
  explicit FaceDetector(const std::string& model_path = default_landmark_model_path());
  ~FaceDetector();
  FaceDetector(const FaceDetector&) = delete;
  FaceDetector& operator=(const FaceDetector&) = delete;

  /// The strongest face in `gray`; upsamples (up to `max_upsample` times) while none is found
  /// and the image is small. Empty when no face. Thread-safe: as many detections at once as
  /// there are cores (one dlib detector each), more wait.
  std::optional<Landmarks2D> detect(const Image<uint8_t>& gray, int max_upsample = 2) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facereg
