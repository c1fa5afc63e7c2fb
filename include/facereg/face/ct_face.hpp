/// The face on the CT skin: a normal-angle picture rendered from the face direction, dlib's 68
/// landmarks on it, and each landmark lifted onto the skin (LPS mm). @file
#pragma once

#include <string>
#include <vector>

#include "facereg/core/types.hpp"
#include "facereg/face/face_detector.hpp"
#include "facereg/render/rasterize.hpp"

namespace facereg {

struct CtFaceOptions {
  double mm_per_px = 0.5;  ///< picture resolution
  double margin_mm = 10;   ///< around the skin's silhouette
  int max_upsample = 1;    ///< dlib upsampling in the second search pass (see find_ct_face)
};

struct CtFaceTiming {
  double render_s = 0;  ///< all directions tried
  double detect_s = 0;
  double lift_s = 0;
  double total_s = 0;
};

struct CtFace {
  Landmarks3D landmarks;      ///< LPS mm, on the skin; invalid where the ray misses it (chin cut off...)
  Landmarks2D landmarks_2d;   ///< in `picture` pixels
  Vec3 face_direction;        ///< LPS unit vector from the head towards the viewer (anterior if labelled right)
  Vec3 up_direction;          ///< LPS unit vector of picture up (superior if labelled right)
  double detector_score = 0;  ///< dlib detection confidence
  double nose_relief_mm = 0;  ///< the nose tip in front of the eye corners and the nasion (>= 8 mm, else not a face)
  int directions_tried = 0;
  OrthoView view;          ///< the picture's geometry: pixel (x, y) looks along view.forward
  Image<uint8_t> picture;  ///< normal-angle picture, 0 = background
  Image<float> depth;      ///< mm along view.forward from the pixel origin, 0 = background
  CtFaceTiming timing;
};

/// The largest face_view picture side: 1200 mm at 0.5 mm/px (a head is < 300 mm across; a CT
/// with shoulders stays well inside). A wider surface is pictured coarser, not bigger.
inline constexpr int kMaxFaceViewPx = 2400;

/// The view looking at `skin` against `face_direction` with picture up = `up` (made orthogonal):
/// picture right = up x face_direction, so a face seen from the front is neither upside down nor
/// mirrored (the patient's right appears on the picture's left, as for a viewer facing them).
/// `mm_per_px` is raised where the picture would exceed kMaxFaceViewPx (view.mm_per_px says).
OrthoView face_view(const Mesh& skin, const Vec3& face_direction, const Vec3& up, double mm_per_px, double margin_mm);

/// Pixel = 255 * cos(angle between the surface normal and the ray back to the viewer), 0 where
/// no surface or facing away.
Image<uint8_t> normal_angle_picture(const RenderResult& render, const OrthoView& view);

/// Directions tried, in order: anterior (-Y, up +Z), then posterior, right, left with up +Z, then
/// every other axis-aligned (face, up) pair. First pass without upsampling; if no direction
/// shows a face, a second pass with up to options.max_upsample. Detections whose lifted landmarks
/// make no face in 3D (nose tip 8-40 mm in front of the eye corners and nasion, inner eye
/// corners 18-50 mm apart, outer 55-125 mm) are skipped: dlib answers to the cut of a defaced
/// volume and to an ear seen from the side. Throws Refusal when no face (a defaced volume, or a
/// field of view that misses the face), naming those causes.
CtFace find_ct_face(const Mesh& skin, const FaceDetector& detector, const CtFaceOptions& options = {});

/// The picture in colour with all 68 landmarks drawn, the registration set (27-47) larger and
/// red, the others green; written as PNG. Throws InputError when the file cannot be written.
void save_face_picture(const CtFace& face, const std::string& png_path);

/// Where a CT landmark lies against the volume's field of view.
enum class LandmarkPlace {
  on_skin,        ///< on the skin, inside the field
  at_field_edge,  ///< within 1.5 voxels of the volume's box: on the cut the field makes (a nose tip at the edge)
  off_skin,       ///< its ray missed the skin: beyond the field (a chin cut off) or a hole
};
const char* to_string(LandmarkPlace place);

/// Marks landmarks at the field's edge invalid (the surface there is the cut, not skin, so they
/// would pull the coarse fit) and returns every landmark's place.
std::array<LandmarkPlace, kLandmarkCount> drop_landmarks_at_field_edge(Landmarks3D& landmarks, const Volume& volume);

/// The orientations of the search above, in order: (face direction, up) pairs.
std::vector<std::pair<Vec3, Vec3>> ct_face_search_directions();

}  // namespace facereg
