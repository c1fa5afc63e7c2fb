#include "facereg/coarse/surface_search.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

#include "facereg/core/parallel.hpp"
#include "facereg/core/select.hpp"

namespace facereg {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The camera z below which `fraction` of the points lie: a robust "nearest", not fooled by a
// few stray pixels in front of the face.
double z_percentile(const std::vector<Vec3>& pts, double fraction) {
  std::vector<double> z;
  z.reserve(pts.size());
  for (const Vec3& p : pts) z.push_back(p.z());
  return quantile(std::move(z), fraction);
}

// Mean of the points within 5 mm of the 5th-percentile depth: the most prominent part facing the
// camera (the nose, or a cheek when the head is turned far).
Vec3 front_centroid(const std::vector<Vec3>& pts) {
  const double zmin = z_percentile(pts, 0.05);
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (const Vec3& p : pts)
    if (p.z() < zmin + 5.0) {
      sum += p;
      ++n;
    }
  return sum / std::max(1, n);
}

struct Hypothesis {
  double yaw = 0, pitch = 0, roll = 0;
  Rigid pose = Rigid::Identity();
  double score = -1;
  double evidence = 0;
};

bool by_score(const Hypothesis& a, const Hypothesis& b) { return a.score > b.score; }

// The CT target points of the forehead (above the brows) and the nose (dorsum to tip): rigid,
// and what a tube, tape, eye pads or a drape to the chin leave in view.
std::vector<size_t> forehead_and_nose(const FineTarget& target, const FaceFrame& f) {
  const double d = f.interocular_mm;
  std::vector<size_t> out;
  for (size_t i = 0; i < target.size(); ++i) {
    const Vec3 q = f.local(target.points[i].cast<double>());
    const bool forehead = q.y() > 0.3 * d && q.y() < 1.2 * d && std::abs(q.x()) < 0.6 * d;
    const bool nose = q.y() < 0 && q.y() > f.nose_base_v_mm && std::abs(q.x()) < 0.25 * d && q.z() > 0.15 * d;
    if (forehead || nose) out.push_back(i);
  }
  return out;
}

// The capture's depth along camera rays, from its points alone: the nearest z per 1.5 mrad
// bin of (x / z, y / z) (~0.75 mm at 500 mm, about the D415's pixel there).
class RayDepth {
 public:
  explicit RayDepth(const std::vector<Vec3>& pts) {
    for (const Vec3& p : pts) {
      auto [it, added] = bins_.emplace(key(p), p.z());
      if (!added) it->second = std::min(it->second, p.z());
    }
  }
  double nearest_z(const Vec3& p) const {  // NaN when the capture has nothing on this ray
    const auto it = bins_.find(key(p));
    return it == bins_.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
  }

 private:
  static int64_t key(const Vec3& p) {
    const auto bx = static_cast<int64_t>(std::floor(p.x() / p.z() / kBin)), by = static_cast<int64_t>(std::floor(p.y() / p.z() / kBin));
    return bx * 1000003 + by;
  }
  static constexpr double kBin = 0.0015;
  std::unordered_map<int64_t, double> bins_;
};

}  // namespace

std::vector<Vec3> head_points(const std::vector<Vec3>& camera_points, double head_depth_mm) {
  const double zmin = z_percentile(camera_points, 0.02);
  std::vector<Vec3> head;
  for (const Vec3& p : camera_points)
    if (p.z() < zmin + head_depth_mm) head.push_back(p);
  return head;
}

SurfaceSearchResult surface_search(const FineTarget& target, const FaceFrame& frame, const std::vector<Vec3>& camera_points,
                                   const SurfaceSearchOptions& o) {
  SurfaceSearchResult res;
  if (camera_points.empty() || target.size() == 0 || o.rounds.empty()) {
    res.reason = "no depth points";
    return res;
  }
  const std::vector<Vec3> head = head_points(camera_points, o.head_depth_mm);
  if (head.size() < 500) {
    res.reason = "only " + std::to_string(head.size()) + " depth points on the head";
    return res;
  }
  const Vec3 cam_front = front_centroid(head);

  // Frontal: face u (subject's left) -> camera +x, v (up) -> -y, w (out of the face) -> -z.
  const Mat3 frontal = Vec3(1, -1, -1).asDiagonal() * frame.axes.transpose();
  FineOptions icp;
  icp.initial_max_distance_mm = 25.0;
  icp.final_max_distance_mm = 8.0;
  icp.shrink = 0.7;
  icp.noise_sigma_mm = o.noise_sigma_mm;
  auto score_of = [&](const FineResult& f) { return static_cast<double>(f.inliers) / static_cast<double>(f.source_points); };

  std::vector<Hypothesis> hyps;
  for (double yaw : o.yaw_deg)
    for (double pitch : o.pitch_deg)
      for (double roll : o.roll_deg) {
        Hypothesis h;
        h.yaw = yaw;
        h.pitch = pitch;
        h.roll = roll;
        h.pose.linear() = (Eigen::AngleAxisd(roll * kDeg, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch * kDeg, Vec3::UnitX()) *
                           Eigen::AngleAxisd(yaw * kDeg, Vec3::UnitY()))
                              .toRotationMatrix() *
                          frontal;
        hyps.push_back(h);
      }
  const int workers = o.threads > 0 ? o.threads : default_workers();
  // Place each start: the CT skin nearest to the camera (facing it) onto the capture's nearest part.
  for_each_parallel(hyps, workers, [&](Hypothesis& h) {
    std::vector<Vec3> facing;
    for (size_t i = 0; i < target.size(); ++i)
      if ((h.pose.linear() * target.normals[i].cast<double>()).z() < -0.3)
        facing.push_back(h.pose.linear() * target.points[i].cast<double>());
    if (facing.empty()) return;  // score stays -1: dropped
    h.pose.translation() = cam_front - front_centroid(facing);
    h.score = 0;
  });
  hyps.erase(std::remove_if(hyps.begin(), hyps.end(), [](const Hypothesis& h) { return h.score < 0; }), hyps.end());
  res.hypotheses = static_cast<int>(hyps.size());
  if (hyps.empty()) {
    res.reason = "no hypothesis faced the camera";
    return res;
  }
  // Coarse to fine. Every hypothesis of a round is independent: on `workers` threads, and the
  // order of `hyps` (so the result) does not depend on the split; stable sorts keep ties in order.
  for (const SurfaceSearchRound& round : o.rounds) {
    const std::vector<Vec3> pts = evenly_spaced(head, round.points);
    FineOptions ro = icp;
    ro.max_iterations = round.iterations;
    for_each_parallel(hyps, workers, [&](Hypothesis& h) {
      const FineResult f = fine_register(target, pts, h.pose, ro);
      h.pose = f.ct_to_camera;
      h.score = score_of(f);
    });
    std::stable_sort(hyps.begin(), hyps.end(), by_score);
    hyps.resize(std::min(hyps.size(), std::max<size_t>(1, round.keep)));
  }
  auto apart = [&](const Hypothesis& a, const Hypothesis& b) {
    return rotation_angle_deg(a.pose.linear() * b.pose.linear().transpose()) > 20.0;
  };
  std::vector<Hypothesis> close;  // the winner and every rival far from it that scores about as well
  close.push_back(hyps[0]);
  for (size_t i = 1; i < hyps.size(); ++i)
    if (apart(hyps[i], hyps[0])) {
      res.runner_up_score = std::max(res.runner_up_score, hyps[i].score);
      if (hyps[i].score > o.max_runner_up_ratio * hyps[0].score) close.push_back(hyps[i]);
    }
  if (close.size() > 1) {
    // More evidence: the CT forehead and nose as each pose puts them in front of the camera,
    // checked along the camera's rays against what the capture measured there. Seen: the
    // capture is within 3 sigma (>= 2 mm) of it; contradicted: the capture is behind it (the
    // pose puts skin in what the camera saw as air). Nearer than it: hidden (a tube, tape, the
    // face's own relief), not counted. The share seen of seen + contradicted is the evidence.
    const RayDepth rays(head);
    const std::vector<size_t> rigid = forehead_and_nose(target, frame);
    const double tol = std::max(2.0, 3.0 * o.noise_sigma_mm);
    for (Hypothesis& h : close) {
      size_t seen = 0, contradicted = 0;
      for (size_t i : rigid) {
        if ((h.pose.linear() * target.normals[i].cast<double>()).z() > -0.3) continue;
        const Vec3 p = h.pose * target.points[i].cast<double>();
        const double z = rays.nearest_z(p);
        if (!(z > 0)) continue;
        if (std::abs(z - p.z()) <= tol)
          ++seen;
        else if (z > p.z())
          ++contradicted;
      }
      h.evidence = seen + contradicted ? static_cast<double>(seen) / static_cast<double>(seen + contradicted) : 0.0;
    }
    std::stable_sort(close.begin(), close.end(), [](const Hypothesis& a, const Hypothesis& b) { return a.evidence > b.evidence; });
    res.evidence = close[0].evidence;
    // The best rival far from the one the evidence picked.
    for (size_t i = 1; i < close.size(); ++i)
      if (apart(close[i], close[0])) res.runner_up_evidence = std::max(res.runner_up_evidence, close[i].evidence);
  }
  const Hypothesis& best = close[0];
  res.ct_to_camera = best.pose;
  res.yaw_deg = best.yaw;
  res.pitch_deg = best.pitch;
  res.roll_deg = best.roll;
  res.score = best.score;
  if (close.size() > 1 && !(res.evidence > 0 && res.evidence >= o.evidence_margin * res.runner_up_evidence)) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "ambiguous: two poses over 20 deg apart fit the surface about equally (%.2f, %.2f) and see about as much of "
                  "the forehead and nose (%.2f, %.2f)",
                  hyps[0].score, res.runner_up_score, res.evidence, res.runner_up_evidence);
    res.reason = buf;
    return res;
  }
  res.ok = true;
  return res;
}

}  // namespace facereg
