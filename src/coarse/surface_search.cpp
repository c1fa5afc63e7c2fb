#include "facereg/coarse/surface_search.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <thread>
#include <unordered_map>

#include "../core/fnv1a.hpp"
#include "facereg/core/parallel.hpp"
#include "facereg/core/select.hpp"

namespace facereg {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The lateral cells of a front map: kCellMm wide at `median_z` (the points' median depth, at
// least 1 mm), from the least ray (x0 = min x / z, y0) to the greatest (x1, y1), at most 2000 a side.
struct CellGrid {
  static constexpr double kCellMm = 5.0;
  double cell = 0.01, ox = 0, oy = 0;
  int w = 0, h = 0;

  CellGrid() = default;
  CellGrid(double x0, double x1, double y0, double y1, double median_z)
      : cell(kCellMm / median_z),
        ox(x0),
        oy(y0),
        w(std::min(2000, static_cast<int>((x1 - x0) / cell) + 1)),
        h(std::min(2000, static_cast<int>((y1 - y0) / cell) + 1)) {}
  static Eigen::Vector2d ray(const Vec3& p) { return {p.x() / p.z(), p.y() / p.z()}; }
  int index(const Eigen::Vector2d& r) const {
    const int x = std::clamp(static_cast<int>((r.x() - ox) / cell), 0, w - 1);
    const int y = std::clamp(static_cast<int>((r.y() - oy) / cell), 0, h - 1);
    return y * w + x;
  }
};

// Where the capture (or a posed CT skin) comes nearest the camera, seen through a morphological
// opening: per lateral cell (kCellMm at the points' median depth, in x / z and y / z) the nearest
// z, then the farthest of those within +-kOpenCells (an empty cell counts as far). Whatever is
// narrower than ~35 mm and stands in front -- a tube, a hose, the rims of them that the occluder
// mask left -- gives way to what is behind it; a face, a cheek, a drape over the chest do not.
// A front is a local minimum of that map (nearest within kApartCells), nearest first; its
// centroid is the mean of the points in its window no farther than the map's value there.
//
// The cells are kCellMm wide at the median depth, so a thing nearer the camera than most of the
// capture (a hose rising toward the lens in front of a far face against a far wall) spans more of
// them than its width: with `own_depth` each cell's window widens to ~kCellMm * (2 kOpenCells + 1)
// at the cell's own depth (never narrower than at the median), so that a 22 mm hose at 250 mm
// gives way as it does at the face's depth -- otherwise the head's nearest front is the hose, and
// the head cut 200 mm behind it can miss the face (envelope captures with the tube to a side).
class FrontMap {
 public:
  static constexpr double kCellMm = CellGrid::kCellMm;
  static constexpr int kOpenCells = 3;
  static constexpr int kApartCells = 15;  // 75 mm: two fronts of one face are not two places

  explicit FrontMap(const std::vector<Vec3>& pts, bool own_depth = false) : pts_(pts) {
    if (pts.empty()) return;
    std::vector<double> z;
    z.reserve(pts.size());
    for (const Vec3& p : pts) z.push_back(p.z());
    const double median_z = std::max(1.0, median(std::move(z)));
    // Each point's ray, divided once.
    std::vector<Eigen::Vector2d> ray;
    ray.reserve(pts.size());
    double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
    for (const Vec3& p : pts) {
      ray.push_back(CellGrid::ray(p));
      x0 = std::min(x0, ray.back().x());
      x1 = std::max(x1, ray.back().x());
      y0 = std::min(y0, ray.back().y());
      y1 = std::max(y1, ray.back().y());
    }
    grid_ = CellGrid(x0, x1, y0, y1, median_z);
    w_ = grid_.w;
    h_ = grid_.h;
    const double inf = std::numeric_limits<double>::infinity();
    nearest_.assign(static_cast<size_t>(w_) * h_, inf);
    cell_of_.reserve(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
      const int c = cell_index(ray[i]);
      cell_of_.push_back(c);
      nearest_[c] = std::min(nearest_[c], pts[i].z());
    }
    // Separable max filter (rows, then columns), each cell's half-width from its own nearest depth.
    std::vector<int> reach(nearest_.size(), kOpenCells);
    if (own_depth)
      for (size_t c = 0; c < nearest_.size(); ++c)
        if (std::isfinite(nearest_[c]))
          reach[c] = std::clamp(static_cast<int>(std::lround(kOpenCells * median_z / nearest_[c])), kOpenCells, 4 * kOpenCells);
    std::vector<double> rows(nearest_.size(), inf);
    opened_.assign(nearest_.size(), inf);
    for (int y = 0; y < h_; ++y)
      for (int x = 0; x < w_; ++x) {
        const int r = reach[y * w_ + x];
        double m = -inf;
        for (int dx = -r; dx <= r; ++dx) m = std::max(m, at(nearest_, x + dx, y));
        rows[y * w_ + x] = m;
      }
    for (int y = 0; y < h_; ++y)
      for (int x = 0; x < w_; ++x) {
        const int r = reach[y * w_ + x];
        double m = -inf;
        for (int dy = -r; dy <= r; ++dy) m = std::max(m, at(rows, x, y + dy));
        opened_[y * w_ + x] = m;
      }
  }

  // The nearest opened depth (infinity when nothing is wide enough).
  double nearest_z() const {
    double m = std::numeric_limits<double>::infinity();
    for (double v : opened_) m = std::min(m, v);
    return m;
  }

  // Up to `count` fronts' centroids, nearest first.
  std::vector<Vec3> fronts(size_t count) const {
    std::vector<int> minima;
    // One front is the nearest cell (the first in raster order of the nearest): a local minimum
    // that the sort below puts first. Found without the 31 x 31 scan of every cell (the search
    // asks each of its 165 turns for one).
    if (count == 1) {
      int best = -1;
      for (int c = 0; c < w_ * h_; ++c)
        if (std::isfinite(opened_[c]) && (best < 0 || opened_[c] < opened_[best])) best = c;
      if (best >= 0) minima.push_back(best);
    }
    for (int y = 0; y < h_ && count != 1; ++y)
      for (int x = 0; x < w_; ++x) {
        const double v = opened_[y * w_ + x];
        if (!std::isfinite(v)) continue;
        bool lowest = true;
        for (int dy = -kApartCells; dy <= kApartCells && lowest; ++dy)
          for (int dx = -kApartCells; dx <= kApartCells; ++dx)
            if (at(opened_, x + dx, y + dy) < v) {
              lowest = false;
              break;
            }
        if (lowest) minima.push_back(y * w_ + x);
      }
    std::stable_sort(minima.begin(), minima.end(), [&](int a, int b) { return opened_[a] < opened_[b]; });
    std::vector<int> picked;  // a plateau gives several minima: one per kApartCells
    for (int c : minima) {
      if (picked.size() >= count) break;
      bool apart = true;
      for (int q : picked) apart = apart && (std::abs(c % w_ - q % w_) > kApartCells || std::abs(c / w_ - q / w_) > kApartCells);
      if (apart) picked.push_back(c);
    }
    std::vector<Vec3> out;
    for (int c : picked) {
      Vec3 sum = Vec3::Zero();
      int n = 0;
      for (size_t i = 0; i < pts_.size(); ++i) {
        const int k = cell_of_[i];
        if (std::abs(k % w_ - c % w_) <= kOpenCells && std::abs(k / w_ - c / w_) <= kOpenCells && pts_[i].z() <= opened_[c]) {
          sum += pts_[i];
          ++n;
        }
      }
      if (n) out.push_back(sum / n);
    }
    return out;
  }

 private:
  int cell_index(const Eigen::Vector2d& ray) const { return grid_.index(ray); }
  double at(const std::vector<double>& v, int x, int y) const {
    if (x < 0 || y < 0 || x >= w_ || y >= h_) return std::numeric_limits<double>::infinity();
    return v[y * w_ + x];
  }
  const std::vector<Vec3>& pts_;
  CellGrid grid_;
  int w_ = 0, h_ = 0;
  std::vector<double> nearest_, opened_;
  std::vector<int> cell_of_;
};

// FrontMap(facing).fronts(1) for one turn's facing CT points, `pose` (its rotation) then `shift`
// applied to them, from the turn prepared on the CT model (SurfaceSearchTurns): the same front,
// bit for bit, from a few slabs of the points. Adding one amount to every depth keeps their order
// (rounding is monotone), so the slabs stay nearest first and the median stays where it was.
// Why each step is exact:
// - the map's cells span the least and the greatest ray (x / z, y / z). A slab's shifted box
//   bounds its points' rays (in front of the camera: x / z is least at the least x, at one end
//   of the depths; every step of it rounds monotonically), so a slab whose bound cannot beat the
//   extreme found so far holds no point that can: only the slabs that can are divided out;
// - the opened map at a cell is the farthest of the nearest depths of the 7 x 7 cells around it,
//   infinite unless every one of them (inside the grid) holds a point. Adding the points slab by
//   slab, the map's minimum is the least value of the windows filled in the first slab that
//   fills one (points of a later slab are no nearer than any of it; the next slabs are read
//   while they can hold a point of that same depth), the first such window in raster order as
//   there; its centroid takes only points no farther than that, summed in their own order.
// Falls back to the map itself when a point could lie within 100 mm of the camera plane or over
// 1e4 mm away. Measured (BM_SurfaceSearchStarts, one thread, CPU): the search's starts -- these
// 165 fronts and the capture's own head and fronts -- 123 ms with a map over every facing point,
// 46 ms so (docs/benchmarks.md, "the turns' fronts prepared on the CT model").
std::vector<Vec3> prepared_turn_front(const FineTarget& target, const Rigid& pose, const SurfaceSearchTurns::Turn& t, const Vec3& shift) {
  const size_t n = t.facing.size(), slabs = t.slab_box.size();
  auto at = [&](uint32_t j) {  // as surface_search's own turns place it, expression for expression
    Vec3 p = pose.linear() * target.points[t.facing[j]].cast<double>();
    p += shift;
    return p;
  };
  if (n == 0 || slabs == 0 || t.by_slab.size() != n || t.slab_start.size() != slabs + 1 || !(t.reach + shift.norm() <= 1e4) ||
      !(t.slab_box[0].lo.z() + shift.z() >= 100.0)) {
    std::vector<Vec3> all;
    all.reserve(n);
    for (uint32_t j = 0; j < n; ++j) all.push_back(at(j));
    return FrontMap(all).fronts(1);
  }
  // The extreme rays: bounds per slab (x0 lower, x1 upper, ...), then the slabs that can beat them.
  struct Bound {
    double x0, x1, y0, y1;
  };
  std::vector<Bound> bound(slabs);
  for (size_t s = 0; s < slabs; ++s) {
    const Vec3 lo = t.slab_box[s].lo + shift, hi = t.slab_box[s].hi + shift;
    bound[s] = {std::min(lo.x() / lo.z(), lo.x() / hi.z()), std::max(hi.x() / lo.z(), hi.x() / hi.z()),
                std::min(lo.y() / lo.z(), lo.y() / hi.z()), std::max(hi.y() / lo.z(), hi.y() / hi.z())};
  }
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  std::vector<uint8_t> read(slabs, 0);
  auto read_slab = [&](size_t s) {
    if (read[s]) return;
    read[s] = 1;
    for (uint32_t k = t.slab_start[s]; k < t.slab_start[s + 1]; ++k) {
      const Eigen::Vector2d r = CellGrid::ray(at(t.by_slab[k]));
      x0 = std::min(x0, r.x());
      x1 = std::max(x1, r.x());
      y0 = std::min(y0, r.y());
      y1 = std::max(y1, r.y());
    }
  };
  const auto lowest = [&](auto key) {
    size_t best = 0;
    for (size_t s = 1; s < slabs; ++s)
      if (key(bound[s]) < key(bound[best])) best = s;
    return best;
  };
  read_slab(lowest([](const Bound& b) { return b.x0; }));
  read_slab(lowest([](const Bound& b) { return -b.x1; }));
  read_slab(lowest([](const Bound& b) { return b.y0; }));
  read_slab(lowest([](const Bound& b) { return -b.y1; }));
  for (size_t s = 0; s < slabs; ++s)
    if (bound[s].x0 < x0 || bound[s].x1 > x1 || bound[s].y0 < y0 || bound[s].y1 > y1) read_slab(s);

  const CellGrid grid(x0, x1, y0, y1, std::max(1.0, at(t.median).z()));
  constexpr int r = FrontMap::kOpenCells, whole = (2 * r + 1) * (2 * r + 1);
  const int w = grid.w, h = grid.h;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> nearest(static_cast<size_t>(w) * h, inf);
  std::vector<uint8_t> cells_filled(nearest.size(), 0);  // per window centre
  struct Added {
    uint32_t j;
    int cell;
    Vec3 p;
  };
  std::vector<Added> added;
  std::vector<int> filled_windows;
  auto opened = [&](int c) {  // the map's value at a filled window's centre
    double v = -inf;
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) v = std::max(v, nearest[c + dy * w + dx]);
    return v;
  };
  double best_z = inf;
  for (size_t s = 0; s < slabs; ++s) {
    if (!filled_windows.empty() && t.slab_box[s].lo.z() + shift.z() > best_z) break;
    for (uint32_t k = t.slab_start[s]; k < t.slab_start[s + 1]; ++k) {
      const Vec3 p = at(t.by_slab[k]);
      if (p.z() > best_z) continue;
      const int c = grid.index(CellGrid::ray(p));
      added.push_back({t.by_slab[k], c, p});
      if (std::isfinite(nearest[c])) {
        nearest[c] = std::min(nearest[c], p.z());
        continue;
      }
      nearest[c] = p.z();
      const int cx = c % w, cy = c / w;
      for (int y = std::max(r, cy - r); y <= std::min(h - 1 - r, cy + r); ++y)
        for (int x = std::max(r, cx - r); x <= std::min(w - 1 - r, cx + r); ++x)
          if (++cells_filled[y * w + x] == whole) filled_windows.push_back(y * w + x);
    }
    if (!filled_windows.empty() && !std::isfinite(best_z))  // the first slab that fills a window
      for (const int c : filled_windows) best_z = std::min(best_z, opened(c));
  }
  if (filled_windows.empty()) return {};
  int best = -1;
  for (const int c : filled_windows)
    if (opened(c) == best_z && (best < 0 || c < best)) best = c;
  std::vector<Added> in;
  for (const Added& a : added)
    if (a.p.z() <= best_z && std::abs(a.cell % w - best % w) <= r && std::abs(a.cell / w - best / w) <= r) in.push_back(a);
  std::sort(in.begin(), in.end(), [](const Added& a, const Added& b) { return a.j < b.j; });
  Vec3 sum = Vec3::Zero();
  int count = 0;
  for (const Added& a : in) {
    sum += a.p;
    ++count;
  }
  if (!count) return {};
  return {sum / count};
}

struct Hypothesis {
  double yaw = 0, pitch = 0, roll = 0;
  Rigid pose = Rigid::Identity();
  double score = -1;
  double evidence = 0;
};

bool by_score(const Hypothesis& a, const Hypothesis& b) { return a.score > b.score; }

// The search's starting turns (SurfaceSearchOptions), yaw-major: the frontal face frame (face u,
// the subject's left -> camera +x, v (up) -> -y, w (out of the face) -> -z) turned by roll * pitch * yaw.
std::vector<Hypothesis> make_turns(const FaceFrame& frame, const SurfaceSearchOptions& o) {
  const Mat3 frontal = Vec3(1, -1, -1).asDiagonal() * frame.axes.transpose();
  std::vector<Hypothesis> turns;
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
        turns.push_back(h);
      }
  return turns;
}

// A target point faces the camera under a turn: its normal points toward the camera.
bool facing_camera(const Vec3& depth_row, const Vec3f& normal) { return depth_row.dot(normal.cast<double>()) < -0.3; }

// What SurfaceSearchTurns was built from: the target (its points and normals: FineTarget::key,
// hashed once when the target was made, so that checking a cache on every search costs nothing),
// the frame's axes and the turns' angles (FNV-1a over their bytes). A target without a key (not
// from make_fine_target) is hashed here: a cache of another model is still never read.
uint64_t turns_key(const FineTarget& target, const FaceFrame& frame, const SurfaceSearchOptions& o) {
  Fnv1a key;
  const uint64_t target_key = target.key ? target.key : fine_target_key(target);
  key.add(&target_key, sizeof target_key);
  key.add(frame.axes.data(), sizeof(double) * 9);
  key.add_all(o.yaw_deg);
  key.add_all(o.pitch_deg);
  key.add_all(o.roll_deg);
  return key.value;
}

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

std::shared_ptr<const SurfaceSearchTurns> prepare_surface_search_turns(const FineTarget& target, const FaceFrame& frame,
                                                                       const SurfaceSearchOptions& o) {
  constexpr double kSlabMm = 1.0;
  auto out = std::make_shared<SurfaceSearchTurns>();
  out->key = turns_key(target, frame, o);
  std::vector<Hypothesis> turns = make_turns(frame, o);
  out->turns.resize(turns.size());
  std::vector<size_t> index(turns.size());
  std::iota(index.begin(), index.end(), size_t{0});
  for_each_parallel(index, o.threads > 0 ? o.threads : default_workers(), [&](size_t k) {
    const Rigid& pose = turns[k].pose;
    SurfaceSearchTurns::Turn& t = out->turns[k];
    // As surface_search's turns compute them, expression for expression: the same bits.
    const Vec3 depth_row = pose.linear().row(2).transpose();
    Vec3 centre = Vec3::Zero();
    std::vector<double> z;
    for (size_t i = 0; i < target.size(); ++i)
      if (facing_camera(depth_row, target.normals[i])) {
        const Vec3 p = pose.linear() * target.points[i].cast<double>();
        t.facing.push_back(static_cast<uint32_t>(i));
        centre += p;
        z.push_back(p.z());
      }
    if (t.facing.empty()) return;
    t.centre = centre / static_cast<double>(t.facing.size());
    // The median depth's point (select.hpp's median: element n / 2 of the sorted depths).
    std::vector<std::pair<double, uint32_t>> depth(z.size());
    for (uint32_t j = 0; j < z.size(); ++j) depth[j] = {z[j], j};
    const size_t middle = std::min(z.size() - 1, static_cast<size_t>(0.5 * static_cast<double>(z.size())));
    std::nth_element(depth.begin(), depth.begin() + static_cast<long>(middle), depth.end());
    t.median = depth[middle].second;
    // Slabs of 1 mm from the nearest point (a counting sort: each slab in position order).
    const double z_min = *std::min_element(z.begin(), z.end());
    std::vector<uint32_t> slab(z.size());
    for (size_t j = 0; j < z.size(); ++j) slab[j] = static_cast<uint32_t>((z[j] - z_min) / kSlabMm);
    const size_t slabs = *std::max_element(slab.begin(), slab.end()) + size_t{1};
    t.slab_start.assign(slabs + 1, 0);
    for (const uint32_t s : slab) ++t.slab_start[s + 1];
    for (size_t s = 0; s < slabs; ++s) t.slab_start[s + 1] += t.slab_start[s];
    std::vector<uint32_t> next(t.slab_start.begin(), t.slab_start.end() - 1);
    t.by_slab.resize(z.size());
    for (uint32_t j = 0; j < z.size(); ++j) t.by_slab[next[slab[j]]++] = j;
    const double inf = std::numeric_limits<double>::infinity();
    t.slab_box.assign(slabs, {Vec3::Constant(inf), Vec3::Constant(-inf)});
    for (uint32_t j = 0; j < z.size(); ++j) {
      const Vec3 p = pose.linear() * target.points[t.facing[j]].cast<double>();
      t.slab_box[slab[j]].lo = t.slab_box[slab[j]].lo.cwiseMin(p);
      t.slab_box[slab[j]].hi = t.slab_box[slab[j]].hi.cwiseMax(p);
      t.reach = std::max(t.reach, p.norm());
    }
  });
  return out;
}

bool wait_for_gate(const std::atomic<int>* gate, int worker) {
  if (!gate) return true;
  for (;;) {
    const int g = gate->load(std::memory_order_relaxed);
    if (g < 0) return false;
    if (worker < g) return true;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

double head_front_z(const std::vector<Vec3>& camera_points) {
  // The nearest front, unless it is something narrow at its own depth standing well clear in front
  // of the nearest thing that is broad at its own (a hose rising toward the lens): a face's own
  // relief, nose to cheeks, is under kClearMm, and there the front stays where it always was.
  constexpr double kClearMm = 50;
  const double near = FrontMap(camera_points).nearest_z(), broad = FrontMap(camera_points, true).nearest_z();
  return std::isfinite(broad) && broad > near + kClearMm ? broad : near;
}

std::vector<Vec3> head_points(const std::vector<Vec3>& camera_points, double head_depth_mm) {
  const double zmin = head_front_z(camera_points);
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
  const auto stopped = [&res] {
    res.reason = "cancelled";
    return res;
  };
  if (!wait_for_gate(o.gate)) return stopped();
  const std::vector<Vec3> head = head_points(camera_points, o.head_depth_mm);
  if (!wait_for_gate(o.gate)) return stopped();
  if (head.size() < 500) {
    res.reason = "only " + std::to_string(head.size()) + " depth points on the head";
    return res;
  }
  // Where to put each start: the capture's fronts (the face, and whatever broad thing also comes
  // near the camera: a drape over the chest, a shoulder), every one tried.
  const std::vector<Vec3> cam_fronts = FrontMap(head).fronts(std::max<size_t>(1, o.anchors));
  if (!wait_for_gate(o.gate)) return stopped();
  if (cam_fronts.empty()) {
    res.reason = "no part of the head is wider than a tube";
    return res;
  }
  double sigma = o.noise_sigma_mm;
  if (o.noise_sigma_at) {  // the inlier scale at the head's median depth (the noise grows with z^2)
    std::vector<double> z;
    z.reserve(head.size());
    for (const Vec3& p : head) z.push_back(p.z());
    sigma = o.noise_sigma_at(median(std::move(z)));
  }
  Vec3 head_centre = Vec3::Zero();
  for (const Vec3& p : head) head_centre += p / static_cast<double>(head.size());

  FineOptions icp;
  icp.initial_max_distance_mm = 25.0;
  icp.final_max_distance_mm = 8.0;
  icp.shrink = 0.7;
  icp.noise_sigma_mm = sigma;
  auto score_of = [&](const FineResult& f) { return static_cast<double>(f.inliers) / static_cast<double>(f.source_points); };

  std::vector<Hypothesis> turns = make_turns(frame, o);
  // The CT side of the turns from the CT model's cache when it was built for these.
  const SurfaceSearchTurns* cached =
      o.turns && o.turns->turns.size() == turns.size() && o.turns->key == turns_key(target, frame, o) ? o.turns : nullptr;
  const int workers = o.threads > 0 ? o.threads : default_workers();
  auto cancelled = [&o] { return o.gate && o.gate->load(std::memory_order_relaxed) < 0; };
  // Before item `index` of a parallel step (for_each_parallel: worker index % workers takes it):
  // waits while the gate holds that worker; false once the search is stopped.
  auto may_run = [&](size_t index) { return wait_for_gate(o.gate, static_cast<int>(index % static_cast<size_t>(workers))); };
  // The CT skin facing the camera under each turn, its front found as the capture's is (moved to
  // the head's place first: the map works in x / z, y / z).
  for_each_parallel(turns, workers, [&](Hypothesis& h) {
    const size_t k = static_cast<size_t>(&h - turns.data());
    if (!may_run(k)) return;
    Vec3 shift;
    std::vector<Vec3> front;
    if (cached) {
      const SurfaceSearchTurns::Turn& t = cached->turns[k];
      if (t.facing.empty()) return;  // score stays -1: dropped
      shift = head_centre - t.centre;
      front = prepared_turn_front(target, h.pose, t, shift);
    } else {
      std::vector<Vec3> facing;
      facing.reserve(target.size());
      Vec3 centre = Vec3::Zero();
      const Vec3 depth_row = h.pose.linear().row(2).transpose();  // a normal's camera z, without the rest of it
      for (size_t i = 0; i < target.size(); ++i)
        if (facing_camera(depth_row, target.normals[i])) {
          facing.push_back(h.pose.linear() * target.points[i].cast<double>());
          centre += facing.back();
        }
      if (facing.empty()) return;  // score stays -1: dropped
      shift = head_centre - centre / static_cast<double>(facing.size());
      for (Vec3& p : facing) p += shift;
      front = FrontMap(facing).fronts(1);
    }
    if (front.empty()) return;
    h.pose.translation() = -(front[0] - shift);  // + a capture front below
    h.score = 0;
  });
  if (cancelled()) return stopped();
  std::vector<Hypothesis> hyps;
  for (const Vec3& anchor : cam_fronts)
    for (const Hypothesis& t : turns) {
      if (t.score < 0) continue;
      Hypothesis h = t;
      h.pose.translation() += anchor;
      hyps.push_back(h);
    }
  res.hypotheses = static_cast<int>(hyps.size());
  if (hyps.empty()) {
    res.reason = "no hypothesis faced the camera";
    return res;
  }
  // The CT forehead and nose as a pose puts them in front of the camera, checked along the
  // camera's rays against what the capture measured there. Seen: the capture is within 3 sigma
  // (>= 2 mm) of it; contradicted: the capture is behind it (the pose puts skin in what the camera
  // saw as air). Nearer than it: hidden (a tube, tape, the face's own relief), not counted.
  // Returns the share seen of seen + contradicted (0 when neither).
  const RayDepth rays(head);
  const std::vector<size_t> rigid = forehead_and_nose(target, frame);
  const double tol = std::max(2.0, 3.0 * sigma);
  auto seen_share = [&](const Rigid& pose, const std::vector<size_t>& ids) {
    size_t seen = 0, contradicted = 0;
    const Vec3 depth_row = pose.linear().row(2).transpose();
    for (size_t i : ids) {
      if (depth_row.dot(target.normals[i].cast<double>()) > -0.3) continue;
      const Vec3 p = pose * target.points[i].cast<double>();
      const double z = rays.nearest_z(p);
      if (!(z > 0)) continue;
      if (std::abs(z - p.z()) <= tol)
        ++seen;
      else if (z > p.z())
        ++contradicted;
    }
    return seen + contradicted ? static_cast<double>(seen) / static_cast<double>(seen + contradicted) : 0.0;
  };
  // Each round's score: the inlier fraction times that share over a sample of the forehead and
  // nose. A surface that is no face (a drape over the chest, nearer and broader than the face)
  // can hold as many inliers as the face holds, but not without the nose standing in air.
  const std::vector<size_t> rigid_sample = evenly_spaced(rigid, o.free_space_points);

  // Coarse to fine. Every hypothesis of a round is independent: on `workers` threads, and the
  // order of `hyps` (so the result) does not depend on the split; stable sorts keep ties in order.
  for (const SurfaceSearchRound& round : o.rounds) {
    const std::vector<Vec3> pts = evenly_spaced(head, round.points);
    FineOptions ro = icp;
    ro.max_iterations = round.iterations;
    for_each_parallel(hyps, workers, [&](Hypothesis& h) {
      if (!may_run(static_cast<size_t>(&h - hyps.data()))) return;
      const FineResult f = fine_register(target, pts, h.pose, ro);
      h.pose = f.ct_to_camera;
      h.score = score_of(f) * seen_share(h.pose, rigid_sample);
    });
    if (cancelled()) return stopped();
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
    // More evidence: the whole forehead and nose (seen_share above).
    for (Hypothesis& h : close) h.evidence = seen_share(h.pose, rigid);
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
