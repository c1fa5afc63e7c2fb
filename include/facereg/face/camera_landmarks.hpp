/// Face landmarks of a capture in 3D camera mm: dlib on the colour frame, each landmark lifted
/// with the aligned depth. When the colour frame shows no face (a turned head, poor light), the
/// depth surface itself is rendered as a normal-angle picture -- the same kind of picture the CT
/// side detects on -- from a few virtual views, and detected there. @file
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "facereg/capture/capture.hpp"
#include "facereg/core/types.hpp"
#include "facereg/face/face_detector.hpp"

namespace facereg {

struct CameraLandmarkOptions {
  /// Colour path: dlib runs on the head's part of the frame (from the depth: the pixels within
  /// head_depth_mm of the nearest), upsampled (at most max_upsample times) only while a face of
  /// face_width_mm at the head's depth would be narrower than min_face_px (dlib's window is 80 px).
  int max_upsample = 2;
  double head_depth_mm = 250;
  double face_width_mm = 120;  ///< dlib's face box is about brow to chin, cheek to cheek
  double min_face_px = 90;
  /// Lifting: the median of the valid depths in a window x window box; dropped when fewer than
  /// min_valid are valid, or when under 60 % of them lie within agree_mm of the median (the box
  /// straddles a depth edge: eye corner against the nose, silhouette).
  int window = 5;
  int min_valid = 6;
  double agree_mm = 3.0;
  /// ... or when the median is off the local surface (a plane fitted to the surrounding
  /// 11 x 11 px) by more than this: a landmark on a tube or a spike is not on the face.
  double surface_mm = 4.0;
  bool depth_fallback = true;
  double fallback_mm_per_px = 0.5;  ///< as the CT picture: a face is >= 240 px wide, no upsampling needed
  int fallback_upsample = 0;
  /// Views of the depth surface (yaw, deg), in order until one shows a face. Turned further, a
  /// head shows too little of its far half for dlib; the surface search takes those (in the
  /// envelope of docs/benchmarks.md no accepted pose ever came from the +-45 deg views tried before).
  std::vector<double> fallback_views_deg = {0, 25, -25};
};

struct CameraLandmarks {
  Landmarks3D landmarks;     ///< camera mm
  Landmarks2D landmarks_2d;  ///< colour-frame pixels (both paths: the depth path projects back)
  std::string path;          ///< "color" or "depth"
  double detector_score = 0;
  int detected = 0;  ///< 2D landmarks in 27..47 before lifting
  int lifted = 0;    ///< of those, lifted to 3D
};

/// Rec. 601 luma.
Image<uint8_t> to_gray(const Image<Rgb>& color);

/// The depth surface as a triangle mesh in camera mm, from the depth smoothed over 5 x 5 px (for
/// a picture, not for measuring): one vertex per valid pixel, two triangles
/// per 2 x 2 pixel block whose four depths are valid and within 2 % of each other (no bridges
/// across depth edges), normals toward the camera. Only pixels within `max_depth_range_mm` of
/// the 2nd-percentile depth (the face, not the drapes behind the head).
/// Pixels marked in `skip` (e.g. find_occluders) are left out.
Mesh depth_mesh(const Capture& capture, double max_depth_range_mm = 180.0, const Image<uint8_t>* skip = nullptr);

/// Lifts pixel `px` with the capture's depth. False when the depth there cannot be trusted.
bool lift_landmark(const Capture& capture, const Eigen::Vector2d& px, const CameraLandmarkOptions& options, Vec3& out);

/// Empty when neither path finds a face. Pixels marked in `skip` (occluders) are no part of the
/// head's box nor of the depth surface. `depth_work`, when set, is called on the calling thread
/// whenever the depth path starts work, with the number of threads it then keeps busy: once the
/// colour frame has shown no usable face (1: the depth mesh and first view, the calling thread
/// waiting for them), and before each batch of further views. A caller can meanwhile run, on the
/// cores left, work it will need should the depth path find no face either (register_capture: the
/// surface search). Not called when `options.depth_fallback` is off.
std::optional<CameraLandmarks> find_camera_landmarks(const Capture& capture, const FaceDetector& detector,
                                                     const CameraLandmarkOptions& options = {}, const Image<uint8_t>* skip = nullptr,
                                                     const std::function<void(int threads)>& depth_work = {});

}  // namespace facereg
