// The one implementation of mask_ops.hpp. ITK has each of these (SignedMaurerDistanceMap,
// BinaryShapeKeepNObjects, BinaryReconstructionByDilation, BinaryFillhole, SliceBySlice
// fill-hole); on the sample CT's real masks, same run, ITK's took 1.9-9x the wall time of these
// (docs/benchmarks.md, "ITK where ITK has it"; bench/bench_mask_ops.cpp keeps the comparison),
// so these stay, once: the evaluation's head mask and EDT use them too.
#include "mask_ops.hpp"

#include <algorithm>
#include <limits>
#include <thread>

namespace facereg::detail {
namespace {

constexpr double kFar = 1e30;  // no `on` voxel on the line yet

size_t voxel_count(const Size3& s) { return static_cast<size_t>(s[0]) * s[1] * s[2]; }

// 1D squared distance transform of the sampled function f (lower envelope of parabolas
// rooted at every finite sample), samples `step` mm apart.
void distance_1d(const std::vector<double>& f, double step, std::vector<double>& d, std::vector<int>& v, std::vector<double>& z) {
  const int n = static_cast<int>(f.size());
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] >= 0.5 * kFar) continue;
    const double xq = q * step;
    double s = -std::numeric_limits<double>::infinity();
    while (k >= 0) {
      const double xv = v[k] * step;
      s = ((f[q] + xq * xq) - (f[v[k]] + xv * xv)) / (2.0 * (xq - xv));
      if (s <= z[k])
        --k;
      else
        break;
    }
    if (k < 0) s = -std::numeric_limits<double>::infinity();
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  if (k < 0) {
    std::fill(d.begin(), d.end(), kFar);
    return;
  }
  int j = 0;
  for (int p = 0; p < n; ++p) {
    const double x = p * step;
    while (z[j + 1] < x) ++j;
    const double dx = x - v[j] * step;
    d[p] = dx * dx + f[v[j]];
  }
}

// Runs work(first, last) over [0, count) split across the hardware threads.
template <typename F>
void parallel_ranges(int count, F&& work) {
  const int threads = std::max(1, std::min<int>(static_cast<int>(std::thread::hardware_concurrency()), 8));
  if (threads == 1 || count < 64) return work(0, count);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(work, count * t / threads, count * (t + 1) / threads);
  for (auto& th : pool) th.join();
}

}  // namespace

std::vector<float> squared_distance_to(const Mask& mask, const Size3& size, const Spacing3& spacing_mm) {
  const size_t n = voxel_count(size);
  std::vector<float> grid(n);
  for (size_t i = 0; i < n; ++i) grid[i] = mask[i] ? 0.0f : static_cast<float>(kFar);
  const size_t stride[3] = {1, static_cast<size_t>(size[0]), static_cast<size_t>(size[0]) * size[1]};
  // The transform separates: one 1D pass per axis over every line along it. Lines across
  // i are done kBlock at a time so that each cache line fetched serves kBlock lines.
  constexpr int kBlock = 16;
  for (int axis = 0; axis < 3; ++axis) {
    const int len = size[axis];
    const int a1 = axis == 0 ? 1 : 0, a2 = axis == 2 ? 1 : 2;  // a1 = 0 (contiguous) unless axis is 0
    const int block = axis == 0 ? 1 : kBlock;
    const int groups1 = (size[a1] + block - 1) / block;
    const int jobs = groups1 * size[a2];
    auto work = [&](int first, int last) {
      std::vector<double> f(len), d(len), z(len + 1);
      std::vector<int> v(len);
      std::vector<float> buf(static_cast<size_t>(block) * len);
      for (int job = first; job < last; ++job) {
        const int u0 = (job % groups1) * block, w = job / groups1;
        const int lines = std::min(block, size[a1] - u0);
        const size_t base = u0 * stride[a1] + w * stride[a2];
        for (int p = 0; p < len; ++p)
          for (int l = 0; l < lines; ++l) buf[l * len + p] = grid[base + l * stride[a1] + p * stride[axis]];
        for (int l = 0; l < lines; ++l) {
          for (int p = 0; p < len; ++p) f[p] = buf[l * len + p];
          distance_1d(f, spacing_mm[axis], d, v, z);
          for (int p = 0; p < len; ++p) buf[l * len + p] = static_cast<float>(std::min(d[p], kFar));
        }
        for (int p = 0; p < len; ++p)
          for (int l = 0; l < lines; ++l) grid[base + l * stride[a1] + p * stride[axis]] = buf[l * len + p];
      }
    };
    parallel_ranges(jobs, work);
  }
  for (float& g : grid)
    if (g >= 0.5 * kFar) g = std::numeric_limits<float>::infinity();
  return grid;
}

namespace {

// A 2D or 3D block of voxels: runs go along dimension 0, lines are indexed u1 + n1 * u2.
struct View {
  int n[3];
  size_t stride[3];
  size_t base = 0;
  size_t at(int u0, int u1, int u2) const { return base + u0 * stride[0] + u1 * stride[1] + u2 * stride[2]; }
};

View whole(const Size3& s) { return View{{s[0], s[1], s[2]}, {1, static_cast<size_t>(s[0]), static_cast<size_t>(s[0]) * s[1]}, 0}; }

// Runs of equal voxels along dimension 0, joined into 6- (3D) or 4-connected (2D) components by
// union-find on overlapping runs of neighbouring lines: memory and time go with the number of
// runs, not of voxels.
struct Runs {
  std::vector<int> begin, end, line_first, parent;
  int root(int r) {
    while (parent[r] != r) r = parent[r] = parent[parent[r]];
    return r;
  }
  void join(int a, int b) {
    a = root(a), b = root(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

Runs connected_runs(const Mask& mask, const View& v, bool on) {
  Runs r;
  const int lines = v.n[1] * v.n[2];
  r.line_first.reserve(lines + 1);
  for (int u2 = 0; u2 < v.n[2]; ++u2)
    for (int u1 = 0; u1 < v.n[1]; ++u1) {
      r.line_first.push_back(static_cast<int>(r.begin.size()));
      int start = -1;
      for (int u0 = 0; u0 <= v.n[0]; ++u0) {
        const bool in = u0 < v.n[0] && (mask[v.at(u0, u1, u2)] != 0) == on;
        if (in && start < 0) start = u0;
        if (!in && start >= 0) r.begin.push_back(start), r.end.push_back(u0), start = -1;
      }
    }
  r.line_first.push_back(static_cast<int>(r.begin.size()));
  r.parent.resize(r.begin.size());
  for (size_t i = 0; i < r.parent.size(); ++i) r.parent[i] = static_cast<int>(i);
  auto join_lines = [&r](int la, int lb) {
    int a = r.line_first[la], b = r.line_first[lb];
    const int a_end = r.line_first[la + 1], b_end = r.line_first[lb + 1];
    while (a < a_end && b < b_end) {
      if (r.begin[a] < r.end[b] && r.begin[b] < r.end[a]) r.join(a, b);
      if (r.end[a] < r.end[b])
        ++a;
      else
        ++b;
    }
  };
  for (int u2 = 0; u2 < v.n[2]; ++u2)
    for (int u1 = 0; u1 < v.n[1]; ++u1) {
      const int line = u1 + v.n[1] * u2;
      if (u1 > 0) join_lines(line, line - 1);
      if (u2 > 0) join_lines(line, line - v.n[1]);
    }
  return r;
}

// Marks in `out` the off voxels of `mask` in `v` that no path of off voxels links to the
// block's border.
void mark_enclosed(const Mask& mask, const View& v, Mask& out) {
  Runs r = connected_runs(mask, v, false);
  std::vector<uint8_t> outside(r.begin.size(), 0);
  for (int u2 = 0; u2 < v.n[2]; ++u2)
    for (int u1 = 0; u1 < v.n[1]; ++u1) {
      const int line = u1 + v.n[1] * u2;
      const bool border_line = u1 == 0 || u1 + 1 == v.n[1] || (v.n[2] > 1 && (u2 == 0 || u2 + 1 == v.n[2]));
      for (int i = r.line_first[line]; i < r.line_first[line + 1]; ++i)
        if (border_line || r.begin[i] == 0 || r.end[i] == v.n[0]) outside[r.root(i)] = 1;
    }
  for (int u2 = 0; u2 < v.n[2]; ++u2)
    for (int u1 = 0; u1 < v.n[1]; ++u1) {
      const int line = u1 + v.n[1] * u2;
      for (int i = r.line_first[line]; i < r.line_first[line + 1]; ++i)
        if (!outside[r.root(i)])
          for (int u0 = r.begin[i]; u0 < r.end[i]; ++u0) out[v.at(u0, u1, u2)] = 1;
    }
}

}  // namespace

size_t keep_largest_component(Mask& mask, const Size3& size) {
  const View v = whole(size);
  Runs r = connected_runs(mask, v, true);
  if (r.begin.empty()) return 0;
  std::vector<size_t> voxels(r.begin.size(), 0);
  for (size_t i = 0; i < r.begin.size(); ++i) voxels[r.root(static_cast<int>(i))] += r.end[i] - r.begin[i];
  const int best = static_cast<int>(std::max_element(voxels.begin(), voxels.end()) - voxels.begin());
  for (int u2 = 0; u2 < v.n[2]; ++u2)
    for (int u1 = 0; u1 < v.n[1]; ++u1) {
      const int line = u1 + v.n[1] * u2;
      for (int i = r.line_first[line]; i < r.line_first[line + 1]; ++i)
        if (r.root(i) != best)
          for (int u0 = r.begin[i]; u0 < r.end[i]; ++u0) mask[v.at(u0, u1, u2)] = 0;
    }
  return voxels[best];
}

void drop_components_reaching(Mask& mask, const Size3& size, const Mask& seeds) {
  const View v = whole(size);
  Runs r = connected_runs(mask, v, true);
  std::vector<uint8_t> reaches(r.begin.size(), 0);
  auto each_run = [&](auto&& f) {
    for (int u2 = 0; u2 < v.n[2]; ++u2)
      for (int u1 = 0; u1 < v.n[1]; ++u1) {
        const int line = u1 + v.n[1] * u2;
        for (int i = r.line_first[line]; i < r.line_first[line + 1]; ++i) f(i, u1, u2);
      }
  };
  each_run([&](int i, int u1, int u2) {
    for (int u0 = r.begin[i]; u0 < r.end[i]; ++u0)
      if (seeds[v.at(u0, u1, u2)]) reaches[r.root(i)] = 1;
  });
  each_run([&](int i, int u1, int u2) {
    if (reaches[r.root(i)])
      for (int u0 = r.begin[i]; u0 < r.end[i]; ++u0) mask[v.at(u0, u1, u2)] = 0;
  });
}

void fill_enclosed(Mask& mask, const Size3& size) {
  Mask enclosed(mask.size(), 0);
  mark_enclosed(mask, whole(size), enclosed);
  for (size_t i = 0; i < mask.size(); ++i) mask[i] |= enclosed[i];
}

void fill_slice_holes(Mask& mask, const Size3& size, int axis) {
  const View all = whole(size);
  const int a1 = axis == 0 ? 1 : 0, a2 = axis == 2 ? 1 : 2;
  Mask holes(mask.size(), 0);
  for (int s = 0; s < size[axis]; ++s) {
    const View slice{{size[a1], size[a2], 1}, {all.stride[a1], all.stride[a2], 0}, s * all.stride[axis]};
    mark_enclosed(mask, slice, holes);
  }
  for (size_t i = 0; i < mask.size(); ++i) mask[i] |= holes[i];
}

}  // namespace facereg::detail
