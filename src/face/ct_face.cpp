#include "facereg/face/ct_face.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "facereg/core/error.hpp"

namespace facereg {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Ray/triangle (Moller-Trumbore); `slack` widens the triangle by a relative margin so a ray on
// a shared edge hits one of its triangles despite rounding.
bool ray_hits(const Vec3& o, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c, double slack, double& t) {
  const Vec3 e1 = b - a, e2 = c - a, p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-12) return false;
  const Vec3 s = o - a;
  const double u = s.dot(p) / det;
  const Vec3 q = s.cross(e1);
  const double v = d.dot(q) / det;
  if (u < -slack || v < -slack || u + v > 1 + slack) return false;
  t = e2.dot(q) / det;
  return true;
}

// The landmark at sub-pixel (x, y) lifted along its orthographic ray onto the skin: exact
// intersection with the triangles the renderer saw around it (the ray may cross a neighbour's
// triangle), nearest hit first; bilinear depth as a fallback. False when the ray misses the skin.
bool lift(const Mesh& skin, const RenderResult& render, const OrthoView& view, const Eigen::Vector2d& px, Vec3& out) {
  const Vec3 origin = view.pixel_ray_origin(px.x(), px.y());
  const int cx = static_cast<int>(std::lround(px.x())), cy = static_cast<int>(std::lround(px.y()));
  double best = std::numeric_limits<double>::infinity();
  for (double slack : {1e-9, 1e-3}) {
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        if (!render.triangle.contains(cx + dx, cy + dy)) continue;
        const int id = render.triangle(cx + dx, cy + dy);
        if (id < 0) continue;
        const auto& tri = skin.triangles[id];
        double t;
        if (ray_hits(origin, view.forward, skin.vertices[tri[0]].cast<double>(), skin.vertices[tri[1]].cast<double>(),
                     skin.vertices[tri[2]].cast<double>(), slack, t) &&
            t < best)
          best = t;
      }
    if (std::isfinite(best)) break;
  }
  if (!std::isfinite(best)) {
    const int x0 = static_cast<int>(std::floor(px.x())), y0 = static_cast<int>(std::floor(px.y()));
    double sum = 0, weight = 0;
    for (int c = 0; c < 4; ++c) {
      const int x = x0 + (c & 1), y = y0 + (c >> 1);
      if (!render.triangle.contains(x, y) || render.triangle(x, y) < 0) return false;
      const double w = (1 - std::abs(px.x() - x)) * (1 - std::abs(px.y() - y));
      sum += w * render.depth(x, y), weight += w;
    }
    if (weight <= 0) return false;
    best = sum / weight;
  }
  out = origin + best * view.forward;
  return true;
}

// The nose's relief: how far the nose tip (30) stands in front of both the mean of the eye
// corners (36, 39, 42, 45) and the nasion (27) along the face direction (the smaller of the
// two); -inf without them. Adult noses: 15-25 mm. On the cut of a defaced volume the "nose tip"
// lies on the cut, behind the brow the "nasion" found.
double nose_relief_mm(const Landmarks3D& lm, const Vec3& face_direction) {
  const double none = -std::numeric_limits<double>::infinity();
  if (!lm.valid[30] || !lm.valid[27]) return none;
  Vec3 eyes = Vec3::Zero();
  for (int i : {36, 39, 42, 45}) {
    if (!lm.valid[i]) return none;
    eyes += lm.points[i] / 4.0;
  }
  return std::min((lm.points[30] - eyes).dot(face_direction), (lm.points[30] - lm.points[27]).dot(face_direction));
}

// Below this a "face" is a shading pattern on a flat surface (a defaced volume's cut).
constexpr double kMinNoseReliefMm = 8.0;

// A face's landmarks in 3D, loosely (adults and children, any ancestry): the nose tip 8-40 mm
// in front of the eye corners and nasion, inner eye corners 18-50 mm apart, outer 55-125 mm.
// dlib also answers to shading patterns that are no face: the cut of a defaced volume, an ear
// seen from the side; their lifted landmarks break these.
std::string implausible_face(const Landmarks3D& lm, const Vec3& face_direction, double& relief) {
  relief = nose_relief_mm(lm, face_direction);
  if (!(relief >= kMinNoseReliefMm)) return "no nose tip standing out";
  if (relief > 40) return "a nose tip " + std::to_string(static_cast<int>(relief)) + " mm in front of the eyes";
  if (!lm.valid[39] || !lm.valid[42]) return "no eye corners";
  const double inner = (lm.points[39] - lm.points[42]).norm(), outer = (lm.points[36] - lm.points[45]).norm();
  if (inner < 18 || inner > 50 || outer < 55 || outer > 125)
    return "eye corners " + std::to_string(static_cast<int>(inner)) + "/" + std::to_string(static_cast<int>(outer)) + " mm apart";
  return {};
}

}  // namespace

OrthoView face_view(const Mesh& skin, const Vec3& face_direction, const Vec3& up, double mm_per_px, double margin_mm) {
  OrthoView view;
  view.forward = -face_direction.normalized();
  const Vec3 u = (up - up.dot(view.forward) * view.forward).normalized();
  view.down = -u;
  view.right = view.down.cross(view.forward);  // = up x face_direction: right, down, forward is right-handed
  view.mm_per_px = mm_per_px;
  Eigen::AlignedBox3d box;
  for (const auto& v : skin.vertices) {
    const Vec3 p = v.cast<double>();
    box.extend(Vec3(p.dot(view.right), p.dot(view.down), p.dot(view.forward)));
  }
  if (box.isEmpty()) return view;
  const Vec3 lo = box.min() - Vec3::Constant(margin_mm), hi = box.max() + Vec3::Constant(margin_mm);
  // The pixel origin plane sits in front of the whole skin, so depth is positive.
  view.origin = lo.x() * view.right + lo.y() * view.down + lo.z() * view.forward;
  // A head is < 300 mm across; a surface far wider (depth noise spread over metres) gets a
  // coarser picture, never one of gigabytes: no face is found on it and the caller refuses.
  const double extent_mm = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  if (!std::isfinite(extent_mm)) return OrthoView{};
  view.mm_per_px = std::max(mm_per_px, extent_mm / kMaxFaceViewPx);
  view.width = std::min(kMaxFaceViewPx, static_cast<int>(std::ceil((hi.x() - lo.x()) / view.mm_per_px)) + 1);
  view.height = std::min(kMaxFaceViewPx, static_cast<int>(std::ceil((hi.y() - lo.y()) / view.mm_per_px)) + 1);
  return view;
}

Image<uint8_t> normal_angle_picture(const RenderResult& render, const OrthoView& view) {
  Image<uint8_t> picture(render.triangle.width, render.triangle.height, 0);
  const Vec3f to_viewer = (-view.forward).cast<float>();
  for (int y = 0; y < picture.height; ++y)
    for (int x = 0; x < picture.width; ++x) {
      if (render.triangle(x, y) < 0) continue;
      // Head-light Lambert shading: what a photo of a matte plaster face lit from the camera
      // looks like, which is what dlib's HOG detector and shape model respond to.
      const float c = std::max(0.0f, render.normal(x, y).dot(to_viewer));
      picture(x, y) = static_cast<uint8_t>(std::lround(255.0f * std::min(c, 1.0f)));
    }
  return picture;
}

std::vector<std::pair<Vec3, Vec3>> ct_face_search_directions() {
  const Vec3 axes[6] = {-Vec3::UnitY(), Vec3::UnitY(), -Vec3::UnitX(), Vec3::UnitX(), -Vec3::UnitZ(), Vec3::UnitZ()};
  std::vector<std::pair<Vec3, Vec3>> order;
  // Head upright on the table first (up = superior), the face anterior, then the other sides.
  for (int f = 0; f < 4; ++f) order.emplace_back(axes[f], Vec3::UnitZ());
  for (const Vec3& f : axes)
    for (const Vec3& u : axes) {
      if (std::abs(f.dot(u)) > 0.5 || (u == Vec3::UnitZ() && std::abs(f.z()) < 0.5)) continue;
      order.emplace_back(f, u);
    }
  return order;
}

CtFace find_ct_face(const Mesh& skin, const FaceDetector& detector, const CtFaceOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  if (skin.triangles.empty()) throw InputError("no skin surface to find a face on");
  CtFace face;
  const auto directions = ct_face_search_directions();
  int flat_faces = 0;
  std::string not_faces;  // why the first face-like pattern was not a face
  // Pass 1 without upsampling: at 0.5 mm/px a face is ~300 px wide, far above dlib's 80 px
  // window, so this finds it cheaply; pass 2 upsamples for coarse pictures.
  for (int pass = 0; pass < 2; ++pass) {
    const int upsample = pass == 0 ? 0 : options.max_upsample;
    if (pass == 1 && upsample == 0) break;
    for (const auto& [dir, up] : directions) {
      ++face.directions_tried;
      auto t = std::chrono::steady_clock::now();
      const OrthoView view = face_view(skin, dir, up, options.mm_per_px, options.margin_mm);
      RenderResult render = render_ortho(skin, view);
      Image<uint8_t> picture = normal_angle_picture(render, view);
      face.timing.render_s += seconds_since(t);
      t = std::chrono::steady_clock::now();
      const auto found = detector.detect(picture, upsample);
      face.timing.detect_s += seconds_since(t);
      if (!found) continue;
      t = std::chrono::steady_clock::now();
      face.landmarks_2d = *found;
      face.detector_score = found->detector_score;
      face.face_direction = dir;
      face.up_direction = -view.down;
      face.view = view;
      for (int i = 0; i < kLandmarkCount; ++i) face.landmarks.valid[i] = lift(skin, render, view, found->px[i], face.landmarks.points[i]);
      for (int i = 0; i < kLandmarkCount; ++i)
        if (!face.landmarks.valid[i]) face.landmarks.points[i] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
      // dlib's detector also answers to face-like shading patterns (the cut of a defaced
      // volume, an ear): the lifted landmarks must make a face in 3D.
      double relief = 0;
      const std::string why_not = implausible_face(face.landmarks, dir, relief);
      if (!why_not.empty()) {
        if (not_faces.empty()) not_faces = why_not;
        ++flat_faces;
        face.landmarks = Landmarks3D{};
        face.timing.lift_s += seconds_since(t);
        continue;
      }
      face.picture = std::move(picture);
      face.depth = std::move(render.depth);
      face.timing.lift_s += seconds_since(t);
      face.nose_relief_mm = relief;
      face.timing.total_s = seconds_since(t_start);
      return face;
    }
  }
  std::string flat;
  if (flat_faces > 0)
    flat = "; " + std::to_string(flat_faces) + " face-like pattern(s) whose landmarks are no face in 3D (first: " + not_faces + ")";
  throw Refusal("no face found on the skin in any of " + std::to_string(face.directions_tried) +
                " views (axis-aligned face directions and ups tried" + flat +
                "): the volume may be defaced (face removed for anonymisation) or its field of view may miss the face");
}

const char* to_string(LandmarkPlace place) {
  switch (place) {
    case LandmarkPlace::on_skin:
      return "on_skin";
    case LandmarkPlace::at_field_edge:
      return "at_field_edge";
    default:
      return "off_skin";
  }
}

std::array<LandmarkPlace, kLandmarkCount> drop_landmarks_at_field_edge(Landmarks3D& landmarks, const Volume& volume) {
  std::array<LandmarkPlace, kLandmarkCount> place;
  // Marching cubes closes nothing at the box: within about a voxel of it the mesh is the cut.
  const double margin_mm = 1.5 * volume.spacing.maxCoeff();
  for (int i = 0; i < kLandmarkCount; ++i) {
    if (!landmarks.valid[i]) {
      place[i] = LandmarkPlace::off_skin;
      continue;
    }
    const Vec3 ijk = volume.to_index(landmarks.points[i]);
    double to_edge = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) to_edge = std::min(to_edge, std::min(ijk[a], volume.size[a] - 1 - ijk[a]) * volume.spacing[a]);
    place[i] = to_edge < margin_mm ? LandmarkPlace::at_field_edge : LandmarkPlace::on_skin;
    if (place[i] == LandmarkPlace::at_field_edge) {
      landmarks.valid[i] = false;
      landmarks.points[i] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  return place;
}

}  // namespace facereg
