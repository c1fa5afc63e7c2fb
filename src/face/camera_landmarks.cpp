#include "facereg/face/camera_landmarks.hpp"
#include "facereg/core/select.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <future>

#include "facereg/core/parallel.hpp"
#include "facereg/face/ct_face.hpp"
#include "facereg/render/rasterize.hpp"

namespace facereg {

Image<uint8_t> to_gray(const Image<Rgb>& c) {
  Image<uint8_t> g(c.width, c.height);
  for (size_t i = 0; i < c.data.size(); ++i) {
    const Rgb& p = c.data[i];
    g.data[i] = static_cast<uint8_t>(std::lround(0.299 * p.r + 0.587 * p.g + 0.114 * p.b));
  }
  return g;
}

namespace {

// Three passes (~9 x 9 px triangular, measured: one pass leaves dlib blind on a 500 mm capture).
constexpr int kSmoothPasses = 3;

// Depth for the picture: repeatedly, the mean of the valid depths within 5 x 5 px and 5 mm of their median.
// The raw D415 noise and its 1 % dropouts turn the normal-angle shading into speckle that
// defeats dlib's HOG detector; a 5 x 5 mean cuts the noise ~5x and fills isolated dropouts.
// Only pixels nearer than z_max and not in `skip` take part (the rest of the image is not pictured).
Image<float> smoothed_depth_mm(const Capture& cap, double z_max, const Image<uint8_t>* skip) {
  const int w = cap.depth.width, h = cap.depth.height;
  Image<float> in(w, h, 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double z = cap.depth_mm(x, y);
      if (z > 0 && z <= z_max && !(skip && (*skip)(x, y))) in(x, y) = static_cast<float>(z);
    }
  Image<float> out(w, h, 0.0f);
  // Most of the image (the drapes behind the head, beyond z_max) holds no depth: a pixel whose
  // 5 x 5 holds fewer than 8 valid ones is 0 without looking at them, told by a running count of
  // the valid pixels per column window. The values, their median and their sum are those of the
  // plain loop (each sum of <= 25 floats is exact in double, so its order does not matter).
  std::vector<int> column(static_cast<size_t>(w));
  for (int pass = 0; pass < kSmoothPasses; ++pass) {
    for (int y = 0; y < h; ++y) {
      const int y0 = std::max(0, y - 2), y1 = std::min(h - 1, y + 2);
      for (int x = 0; x < w; ++x) {
        int n = 0;
        for (int yy = y0; yy <= y1; ++yy) n += in(x, yy) > 0;
        column[static_cast<size_t>(x)] = n;
      }
      int window = 0;  // valid pixels in columns x - 2 .. x + 2
      for (int x = 0; x < std::min(w, 2); ++x) window += column[static_cast<size_t>(x)];
      for (int x = 0; x < w; ++x) {
        if (x + 2 < w) window += column[static_cast<size_t>(x + 2)];
        if (x - 3 >= 0) window -= column[static_cast<size_t>(x - 3)];
        if (window < 8) {
          out(x, y) = 0.0f;
          continue;
        }
        float v[25];
        int m = 0;
        const int x0 = std::max(0, x - 2), x1 = std::min(w - 1, x + 2);
        for (int yy = y0; yy <= y1; ++yy) {
          const float* row = &in(0, yy);
          for (int xx = x0; xx <= x1; ++xx)
            if (row[xx] > 0) v[m++] = row[xx];
        }
        std::nth_element(v, v + m / 2, v + m);
        const float med = v[m / 2];
        double sum = 0;
        int kept = 0;
        for (int k = 0; k < m; ++k)
          if (std::abs(v[k] - med) <= 5.0f) {
            sum += v[k];
            ++kept;
          }
        out(x, y) = static_cast<float>(sum / kept);
      }
    }
    std::swap(in, out);
  }
  return in;
}

}  // namespace

Mesh depth_mesh(const Capture& cap, double max_range_mm, const Image<uint8_t>* skip) {
  const int w = cap.depth.width, h = cap.depth.height;
  std::vector<double> valid;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (cap.depth(x, y) && !(skip && (*skip)(x, y))) valid.push_back(cap.depth_mm(x, y));
  Mesh m;
  if (valid.empty()) return m;
  const double z_max = quantile(std::move(valid), 0.02) + max_range_mm;
  const Image<float> depth = smoothed_depth_mm(cap, z_max, skip);

  Image<int> vid(w, h, -1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double z = depth(x, y);
      if (z <= 0 || z > z_max) continue;
      vid(x, y) = static_cast<int>(m.vertices.size());
      m.vertices.push_back(cap.camera.unproject(x, y, z).cast<float>());
    }
  m.normals.assign(m.vertices.size(), Vec3f::Zero());
  auto close = [&](int a, int b) { return std::abs(m.vertices[a].z() - m.vertices[b].z()) < 0.02f * m.vertices[a].z(); };
  auto add = [&](int a, int b, int c) {
    // Counter-clockwise seen from the camera (the outside): pixel order (x right, y down)
    // a=(x,y), b=(x,y+1), c=(x+1,y) winds counter-clockwise on screen.
    m.triangles.push_back({a, b, c});
    const Vec3f n = (m.vertices[b] - m.vertices[a]).cross(m.vertices[c] - m.vertices[a]);
    m.normals[a] += n;
    m.normals[b] += n;
    m.normals[c] += n;
  };
  for (int y = 0; y + 1 < h; ++y)
    for (int x = 0; x + 1 < w; ++x) {
      const int a = vid(x, y), b = vid(x, y + 1), c = vid(x + 1, y), d = vid(x + 1, y + 1);
      if (a < 0 || b < 0 || c < 0 || d < 0) continue;
      if (!close(a, b) || !close(a, c) || !close(a, d)) continue;
      add(a, b, c);
      add(c, b, d);
    }
  for (size_t i = 0; i < m.normals.size(); ++i) {
    Vec3f& n = m.normals[i];
    if (n.squaredNorm() == 0) n = -m.vertices[i].normalized();
    n.normalize();
    if (n.dot(m.vertices[i]) > 0) n = -n;  // toward the camera: outward, into the air
  }
  return m;
}

bool lift_landmark(const Capture& cap, const Eigen::Vector2d& px, const CameraLandmarkOptions& o, Vec3& out) {
  const int cx = static_cast<int>(std::lround(px.x())), cy = static_cast<int>(std::lround(px.y()));
  const int r = o.window / 2;
  std::vector<double> z;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      if (cap.depth.contains(cx + dx, cy + dy) && cap.depth(cx + dx, cy + dy)) z.push_back(cap.depth_mm(cx + dx, cy + dy));
  if (static_cast<int>(z.size()) < o.min_valid) return false;
  const double med = median(z);
  const auto agree = std::count_if(z.begin(), z.end(), [&](double v) { return std::abs(v - med) <= o.agree_mm; });
  if (agree < 0.6 * static_cast<double>(z.size())) return false;

  // Local surface: least-squares plane z = a + b dx + c dy over 11 x 11 px (depths within 15 mm of
  // the median, so the drapes behind a silhouette do not count).
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  int n = 0;
  for (int dy = -5; dy <= 5; ++dy)
    for (int dx = -5; dx <= 5; ++dx) {
      if (!cap.depth.contains(cx + dx, cy + dy) || !cap.depth(cx + dx, cy + dy)) continue;
      const double v = cap.depth_mm(cx + dx, cy + dy);
      if (std::abs(v - med) > 15.0) continue;
      const Eigen::Vector3d row(1.0, dx, dy);
      ata += row * row.transpose();
      atb += row * v;
      ++n;
    }
  if (n >= 12) {
    const Eigen::Vector3d abc = ata.ldlt().solve(atb);
    if (abc.allFinite() && std::abs(abc(0) - med) > o.surface_mm) return false;
  }
  out = cap.camera.unproject(px.x(), px.y(), med);
  return true;
}

namespace {

CameraLandmarks lift_all(const Capture& cap, const Landmarks2D& lm2, const std::string& path, const CameraLandmarkOptions& o) {
  CameraLandmarks c;
  c.landmarks_2d = lm2;
  c.path = path;
  c.detector_score = lm2.detector_score;
  for (int i = 0; i < kLandmarkCount; ++i) {
    const bool inside = lm2.px[i].allFinite() &&
                        cap.depth.contains(static_cast<int>(std::lround(lm2.px[i].x())), static_cast<int>(std::lround(lm2.px[i].y())));
    c.landmarks.valid[i] = inside && lift_landmark(cap, lm2.px[i], o, c.landmarks.points[i]);
    if (!c.landmarks.valid[i]) c.landmarks.points[i] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    if (i >= kRegistrationFirst && i <= kRegistrationLast) {
      c.detected += inside;
      c.lifted += c.landmarks.valid[i];
    }
  }
  return c;
}

// A face found on a rendered view of the depth surface, back in the colour frame: the rendered
// surface point under each landmark, projected, then lifted as on the colour path.
CameraLandmarks lift_depth_landmarks(const Capture& cap, const Landmarks2D& found, const OrthoView& view, const RenderResult& rr,
                                     const CameraLandmarkOptions& o) {
  Landmarks2D in_color = found;
  for (int i = 0; i < kLandmarkCount; ++i) {
    const int x = static_cast<int>(std::lround(found.px[i].x())), y = static_cast<int>(std::lround(found.px[i].y()));
    if (!rr.triangle.contains(x, y) || rr.triangle(x, y) < 0) {
      in_color.px[i] = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    const Vec3 p = view.pixel_ray_origin(found.px[i].x(), found.px[i].y()) + rr.depth(x, y) * view.forward;
    in_color.px[i] = cap.camera.project(p);
  }
  return lift_all(cap, in_color, "depth", o);
}

// The depth path: the depth surface rendered like the CT face picture, from the camera's own
// direction and a few turned ones (a head turned away from the camera is frontal in one).
struct DepthView {
  double yaw = 0;
  OrthoView view;
  RenderResult rr;
  std::optional<Landmarks2D> found;
};

void look(const Mesh& mesh, const FaceDetector& det, const CameraLandmarkOptions& o, DepthView& v) {
  const Eigen::AngleAxisd turn(v.yaw * M_PI / 180.0, Vec3::UnitY());
  const Vec3 face_dir = turn * Vec3(0, 0, -1);  // from the head toward the viewer
  v.view = face_view(mesh, face_dir, Vec3(0, -1, 0), o.fallback_mm_per_px, 10.0);
  v.rr = render_ortho(mesh, v.view);
  v.found = det.detect(normal_angle_picture(v.rr, v.view), o.fallback_upsample);
}

// The depth path's mesh and its first view, made before anyone knows whether they are needed
// (find_camera_landmarks). The first view is left to detect_on_depth when the mesh is too small to
// picture a face, or when `not_needed` was set by then (the colour frame showed the face).
struct DepthStart {
  Mesh mesh;
  bool pictured = false;
  bool looked = false;  ///< `first` holds the first view
  DepthView first;
};

DepthStart start_depth(const Capture& cap, const FaceDetector& det, const CameraLandmarkOptions& o, const Image<uint8_t>* skip,
                       const std::atomic<bool>& not_needed) {
  DepthStart s;
  s.mesh = depth_mesh(cap, 180.0, skip);
  s.pictured = s.mesh.triangles.size() >= 1000;
  if (s.pictured && !o.fallback_views_deg.empty() && !not_needed) {
    s.first.yaw = o.fallback_views_deg.front();
    look(s.mesh, det, o, s.first);
    s.looked = true;
  }
  return s;
}

std::optional<CameraLandmarks> detect_on_depth(const Capture& cap, const FaceDetector& det, const CameraLandmarkOptions& o,
                                               const DepthStart& start, const std::function<void(int threads)>& depth_work) {
  if (!start.pictured || o.fallback_views_deg.empty()) return std::nullopt;
  if (start.looked && start.first.found) return lift_depth_landmarks(cap, *start.first.found, start.first.view, start.first.rr, o);
  // The other views are independent: rendered and detected a core's worth at a time, the first
  // view (in the given order) with a face wins, whatever the split.
  const size_t workers = static_cast<size_t>(default_workers());
  for (size_t first = start.looked ? 1 : 0; first < o.fallback_views_deg.size(); first += workers) {
    std::vector<DepthView> batch;
    for (size_t i = first; i < std::min(o.fallback_views_deg.size(), first + workers); ++i)
      batch.push_back({o.fallback_views_deg[i], {}, {}, {}});
    if (depth_work) depth_work(static_cast<int>(batch.size()));
    for_each_parallel(batch, static_cast<int>(batch.size()), [&](DepthView& v) { look(start.mesh, det, o, v); });
    for (const DepthView& v : batch)
      if (v.found) return lift_depth_landmarks(cap, *v.found, v.view, v.rr, o);
  }
  return std::nullopt;
}

// Where the head is in the image, from the depth: the box of the pixels within head_depth_mm of
// the 2nd-percentile depth (not `skip`), and their median depth.
struct HeadInImage {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  double depth_mm = 0;
};

HeadInImage head_in_image(const Capture& cap, double head_depth_mm, const Image<uint8_t>* skip) {
  HeadInImage head;
  std::vector<double> z;
  for (int y = 0; y < cap.depth.height; ++y)
    for (int x = 0; x < cap.depth.width; ++x)
      if (cap.depth(x, y) && !(skip && (*skip)(x, y))) z.push_back(cap.depth_mm(x, y));
  if (z.empty()) return head;
  const double z_max = quantile(z, 0.02) + head_depth_mm;
  head.x0 = cap.depth.width;
  head.y0 = cap.depth.height;
  std::vector<double> in_head;
  for (int y = 0; y < cap.depth.height; ++y)
    for (int x = 0; x < cap.depth.width; ++x) {
      if (!cap.depth(x, y) || (skip && (*skip)(x, y))) continue;
      const double d = cap.depth_mm(x, y);
      if (d > z_max) continue;
      in_head.push_back(d);
      head.x0 = std::min(head.x0, x);
      head.y0 = std::min(head.y0, y);
      head.x1 = std::max(head.x1, x);
      head.y1 = std::max(head.y1, y);
    }
  head.depth_mm = median(std::move(in_head));
  return head;
}

// dlib on the colour frame, cropped to the head (a quarter of the pixels or less: the HOG scan
// costs per pixel), upsampled only as far as the head's distance says a face needs to fill
// dlib's 80 px window (each doubling costs 4x, in vain when the face is not there).
std::optional<Landmarks2D> detect_on_color(const Capture& cap, const FaceDetector& det, const CameraLandmarkOptions& o,
                                           const Image<uint8_t>* skip) {
  const Image<uint8_t> gray = to_gray(cap.color);
  const HeadInImage head = head_in_image(cap, o.head_depth_mm, skip);
  if (head.x1 < head.x0) return det.detect(gray, o.max_upsample);  // no depth: the whole frame, as before
  const int mx = (head.x1 - head.x0) / 5 + 10, my = (head.y1 - head.y0) / 5 + 10;
  const int x0 = std::max(0, head.x0 - mx), y0 = std::max(0, head.y0 - my);
  const int x1 = std::min(gray.width - 1, head.x1 + mx), y1 = std::min(gray.height - 1, head.y1 + my);
  Image<uint8_t> crop(x1 - x0 + 1, y1 - y0 + 1);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) crop(x - x0, y - y0) = gray(x, y);
  const double face_px = cap.camera.fx * o.face_width_mm / head.depth_mm;
  int upsample = 0;
  while (upsample < o.max_upsample && face_px * (1 << upsample) < o.min_face_px) ++upsample;
  auto found = det.detect(crop, upsample);
  if (!found) return std::nullopt;
  const Eigen::Vector2d offset(x0, y0);
  for (auto& p : found->px) p += offset;
  found->face_box.translate(offset);
  return found;
}

}  // namespace

std::optional<CameraLandmarks> find_camera_landmarks(const Capture& cap, const FaceDetector& det, const CameraLandmarkOptions& o,
                                                     const Image<uint8_t>* skip, const std::function<void(int threads)>& depth_work) {
  // The depth path's mesh and first view are made on another core while dlib reads the colour
  // frame (one core's work): ready when the colour frame shows no face, as on every far-turned or
  // intubated capture, and idle time thrown away when it does. The views' order decides as before.
  // Once the colour frame has shown the face, the first view is not started (the landmark path
  // then waits at most for the mesh).
  std::atomic<bool> colour_found{false};
  std::future<DepthStart> depth;
  if (o.depth_fallback) depth = std::async(std::launch::async, [&] { return start_depth(cap, det, o, skip, colour_found); });
  if (const auto found = detect_on_color(cap, det, o, skip)) {
    CameraLandmarks c = lift_all(cap, *found, "color", o);
    colour_found = c.lifted >= 3;
    if (c.lifted >= 3 || !o.depth_fallback) return c;
  }
  if (!o.depth_fallback) return std::nullopt;
  if (depth_work) depth_work(1);
  return detect_on_depth(cap, det, o, depth.get(), depth_work);
}

}  // namespace facereg
