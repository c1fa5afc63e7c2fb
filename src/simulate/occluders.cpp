// The operating room's occluders (occluders.hpp): where they go on the skin, what the seed draws,
// and their surfaces. Sizes and sources: docs/simulator.md.
#include "facereg/simulate/occluders.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "facereg/core/error.hpp"
#include "facereg/simulate/simulate.hpp"

namespace facereg {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kRingSegments = 48;  // facet sagitta 11 * (1 - cos(pi/48)) = 0.024 mm on the hose
constexpr double kPathStepMm = 0.5;

// Adult anthropometry relative to the pronasale (nose tip), after Farkas (docs/simulator.md).
constexpr double kMouthBelowNoseMm = 33;   // pronasale - stomion, vertical
constexpr double kMouthBehindNoseMm = 15;  // nasal tip projection: the lips lie this far behind the tip
constexpr double kEyeAboveNoseMm = 30;     // pronasale to the endocanthion level
constexpr double kEyeLateralMm = 31;       // half the pupil distance
constexpr double kChinBelowNoseMm = 70;    // pronasale - gnathion, vertical
constexpr double kUpperLipAboveMouthMm = 9;
constexpr double kMouthCornerLateralMm = 25;  // half the mouth's width (cheilion - cheilion ~ 50 mm)
constexpr double kMouthCornerBehindMm = 8;    // the corners lie behind the stomion (the lips follow the dental arch)
// A nostril's opening on the nose's base: midway between the tip and the subnasale (subnasale -
// pronasale ~ 20 mm, mostly along the anterior axis), a quarter of the alar width (~ 35 mm) off the midline.
constexpr double kNostrilLateralMm = 8;
constexpr double kNostrilBehindNoseMm = 10;
constexpr double kNostrilBelowNoseMm = 9;
// The nostril's axis where a nasotracheal tube leaves it: down the face, 30 deg toward the camera.
constexpr double kNostrilExitDeg = 30;

// [0, 1) from 53 bits: portable (std distributions differ between standard libraries).
struct Uniform {
  std::mt19937_64 rng;
  explicit Uniform(uint64_t seed)
      : rng([seed] {
          std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), 0x0cc1u};
          return std::mt19937_64(seq);
        }()) {}
  double operator()() { return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0); }
  double in(double lo, double hi) { return lo + (hi - lo) * (*this)(); }
};

// The most anterior (least y) skin point near the line through (x, z) along Y, within `radius`
// in XZ, facing anterior and in front of `max_y`; +inf when the skin has none there.
double anterior_skin_y(const Mesh& skin, double x, double z, double radius, double max_y) {
  double best = kInf;
  for (size_t i = 0; i < skin.vertices.size(); ++i) {
    const Vec3f& v = skin.vertices[i];
    if (std::abs(v.x() - x) > radius || std::abs(v.z() - z) > radius || v.y() > max_y) continue;
    if (!skin.normals.empty() && skin.normals[i].y() > -0.2f) continue;
    best = std::min(best, static_cast<double>(v.y()));
  }
  return best;
}

// A closed tube swept along `path` (all samples one label).
Mesh sweep(const std::vector<TubeSample>& path) {
  Mesh m;
  if (path.size() < 2) return m;
  Vec3 u = std::abs(path[0].tangent.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  u = (u - u.dot(path[0].tangent) * path[0].tangent).normalized();
  for (size_t i = 0; i < path.size(); ++i) {
    const TubeSample& s = path[i];
    u = (u - u.dot(s.tangent) * s.tangent).normalized();  // parallel transport: no twist
    const Vec3 v = s.tangent.cross(u);
    for (int k = 0; k < kRingSegments; ++k) {
      const double a = 2 * M_PI * k / kRingSegments;
      const Vec3 radial = std::cos(a) * u + std::sin(a) * v;
      m.vertices.push_back((s.centre + s.radius_mm * radial).cast<float>());
      m.normals.push_back((radial - s.radius_slope * s.tangent).normalized().cast<float>());
    }
  }
  for (int i = 0; i + 1 < static_cast<int>(path.size()); ++i)
    for (int k = 0; k < kRingSegments; ++k) {
      const int a0 = i * kRingSegments + k, a1 = i * kRingSegments + (k + 1) % kRingSegments;
      const int b0 = a0 + kRingSegments, b1 = a1 + kRingSegments;
      m.triangles.push_back({a0, a1, b1});
      m.triangles.push_back({a0, b1, b0});
    }
  // End caps with their own flat normals (a cap seen end-on must not shade like the wall).
  for (int cap = 0; cap < 2; ++cap) {
    const int ring = cap ? static_cast<int>(path.size()) - 1 : 0;
    const Vec3 n = cap ? path.back().tangent : Vec3(-path.front().tangent);
    const int centre = static_cast<int>(m.vertices.size());
    m.vertices.push_back(path[ring].centre.cast<float>());
    m.normals.push_back(n.cast<float>());
    for (int k = 0; k < kRingSegments; ++k) {
      const Vec3f rim = m.vertices[ring * kRingSegments + k];
      m.vertices.push_back(rim);
      m.normals.push_back(n.cast<float>());
    }
    for (int k = 0; k < kRingSegments; ++k) m.triangles.push_back({centre, centre + 1 + k, centre + 1 + (k + 1) % kRingSegments});
  }
  return m;
}

// The endotracheal tube's centreline at arc length s from its start inside the face: straight out
// of the lips or nostril along exit_direction, a circular bend of turn_deg toward bend_towards,
// straight on to the connector, then the hose in the same direction.
void tube_centre(const TubeLayout& t, double s, TubeSample& out) {
  const Vec3 a = t.exit_direction, b = t.bend_towards;
  const double theta = t.turn_deg * kDeg, r = t.bend_radius_mm;
  const double l1 = t.inside_mm + t.straight_mm, l2 = l1 + r * theta;
  const Vec3 p0 = t.mouth - t.inside_mm * a, p1 = p0 + l1 * a;
  if (s <= l1) {
    out.centre = p0 + s * a;
    out.tangent = a;
  } else if (s <= l2) {
    const double phi = (s - l1) / r;
    out.centre = p1 + r * std::sin(phi) * a + r * (1 - std::cos(phi)) * b;
    out.tangent = std::cos(phi) * a + std::sin(phi) * b;
  } else {
    const Vec3 t2 = std::cos(theta) * a + std::sin(theta) * b;
    const Vec3 p2 = p1 + r * std::sin(theta) * a + r * (1 - std::cos(theta)) * b;
    out.centre = p2 + (s - l2) * t2;
    out.tangent = t2;
  }
}

std::vector<TubeSample> tube_path(const TubeLayout& t) {
  const double l2 = (t.inside_mm + t.straight_mm) + t.bend_radius_mm * (t.turn_deg * kDeg);  // where the bend ends
  auto at = [&t](double s, TubeSample& out) { tube_centre(t, s, out); };
  struct Part {
    double length, radius;
    SceneLabel label;
    bool corrugated;
  };
  const Part parts[] = {{l2 + t.after_bend_mm, 0.5 * t.diameter_mm, SceneLabel::kTube, false},
                        {t.connector_mm, 0.5 * t.connector_diameter_mm, SceneLabel::kTube, false},
                        {t.hose_mm, 0.5 * t.hose_diameter_mm, SceneLabel::kHose, true}};
  std::vector<TubeSample> path;
  double start = 0;
  for (const Part& part : parts) {
    const int n = static_cast<int>(std::ceil(part.length / kPathStepMm));
    for (int i = 0; i <= n; ++i) {  // a part's first sample repeats the last one's centre: the step face
      const double local = part.length * i / n;
      TubeSample s;
      at(start + local, s);
      s.label = part.label;
      s.radius_mm = part.radius;
      if (part.corrugated) {  // outer diameter at the crests, hose_depth deep troughs
        const double k = 2 * M_PI / t.hose_pitch_mm, h = 0.5 * t.hose_depth_mm;
        s.radius_mm = part.radius - h + h * std::cos(k * local);
        s.radius_slope = -h * k * std::sin(k * local);
      }
      path.push_back(s);
    }
    start += part.length;
  }
  return path;
}

// Tape wound round the tube from the skin outward: a sleeve over the tube, thicker by the tape.
std::vector<TubeSample> tube_wrap_path(const TubeLayout& t) {
  std::vector<TubeSample> path;
  const int n = static_cast<int>(std::ceil(t.wrap_mm / kPathStepMm));
  for (int i = 0; i <= n; ++i) {
    TubeSample s;
    tube_centre(t, t.inside_mm + t.wrap_mm * i / n, s);
    s.radius_mm = 0.5 * t.diameter_mm + t.wrap_thickness_mm;
    s.label = SceneLabel::kTape;
    path.push_back(s);
  }
  return path;
}

// The frontmost anterior-facing skin (least LPS y) per 1 mm cell of (x, z): where a line lying
// on the face comes to rest.
struct SkinFront {
  static constexpr double kStep = 1.0;
  Vec3 lo = Vec3::Zero();
  int nx = 0, nz = 0;
  std::vector<double> y;
  explicit SkinFront(const Mesh& skin, const FaceAnchors& f) : lo(f.head_min) {
    nx = static_cast<int>(std::ceil((f.head_max.x() - lo.x()) / kStep)) + 1;
    nz = static_cast<int>(std::ceil((f.head_max.z() - lo.z()) / kStep)) + 1;
    y.assign(static_cast<size_t>(nx) * nz, kInf);
    for (size_t i = 0; i < skin.vertices.size(); ++i) {
      const Vec3f& v = skin.vertices[i];
      if (!skin.normals.empty() && skin.normals[i].y() > -0.2f) continue;
      const int ix = static_cast<int>(std::lround((v.x() - lo.x()) / kStep)), iz = static_cast<int>(std::lround((v.z() - lo.z()) / kStep));
      double& c = y[static_cast<size_t>(iz) * nx + ix];
      c = std::min(c, static_cast<double>(v.y()));
    }
  }
  // The frontmost skin within `radius` of (x, z); +inf where there is none (off the face).
  double at(double x, double z, double radius) const {
    const int r = static_cast<int>(std::ceil(radius / kStep));
    const int ix = static_cast<int>(std::lround((x - lo.x()) / kStep)), iz = static_cast<int>(std::lround((z - lo.z()) / kStep));
    double best = kInf;
    for (int jz = std::max(0, iz - r); jz <= std::min(nz - 1, iz + r); ++jz)
      for (int jx = std::max(0, ix - r); jx <= std::min(nx - 1, ix + r); ++jx) best = std::min(best, y[static_cast<size_t>(jz) * nx + jx]);
    return best;
  }
};

// The pilot line: a light, limp line. From the tube's wall on its side it falls toward the table
// (posterior: the patient is supine) fall_slope mm per mm of its sideways drift across the cheek
// until it rests on the skin (or the back of the head's depth, beside the head), then runs on
// along the skin; the balloon (an ellipsoid) and the valve's housing follow on the same curve.
std::vector<TubeSample> pilot_line_path(const PilotLineLayout& p, const TubeLayout& t, const FaceAnchors& f, const Mesh& skin) {
  TubeSample at_tube;
  tube_centre(t, t.inside_mm + p.leaves_at_mm, at_tube);
  const Vec3 side(p.side, 0, 0);
  Vec3 out = side - side.dot(at_tube.tangent) * at_tube.tangent;
  out = out.norm() > 0.1 ? out.normalized() : Vec3(0, -1, 0);
  const double r_line = 0.5 * p.diameter_mm;
  const Vec3 start = at_tube.centre + (0.5 * t.diameter_mm + r_line) * out;
  const Vec3 drift = Vec3(p.side, 0, -0.5).normalized();  // sideways across the cheek, 27 deg toward the chest
  const Vec3 falling = (drift + Vec3(0, p.fall_slope, 0)).normalized();
  const SkinFront front(skin, f);
  const double total = p.length_mm + p.balloon_mm + p.valve_mm;
  std::vector<TubeSample> path;
  Vec3 c = start;
  bool resting = false;
  for (double s = 0; s <= total + 1e-9; s += kPathStepMm) {
    TubeSample q;
    q.label = SceneLabel::kPilotLine;
    q.radius_mm = r_line;
    if (s > p.length_mm + p.balloon_mm) {
      q.radius_mm = 0.5 * p.valve_diameter_mm;
    } else if (s > p.length_mm) {
      const double u = 2 * (s - p.length_mm) / p.balloon_mm - 1;
      q.radius_mm = std::max(r_line, 0.5 * p.balloon_diameter_mm * std::sqrt(std::max(0.0, 1 - u * u)));
    }
    if (s > 0) c += kPathStepMm * (resting ? drift : falling);
    const double rest = std::min(front.at(c.x(), c.z(), q.radius_mm + SkinFront::kStep) - q.radius_mm, f.head_max.y());
    resting = c.y() >= rest - 1e-6;
    c.y() = std::min(c.y(), rest);
    q.centre = c;
    path.push_back(q);
  }
  // Tangents and the radius' slope along the arc as it came out.
  for (size_t i = 0; i < path.size(); ++i) {
    const size_t a = i ? i - 1 : 0, b = std::min(i + 1, path.size() - 1);
    const Vec3 d = path[b].centre - path[a].centre;
    path[i].tangent = d.norm() > 1e-9 ? d.normalized() : (i ? path[i - 1].tangent : drift);
    path[i].radius_slope = d.norm() > 1e-9 ? (path[b].radius_mm - path[a].radius_mm) / d.norm() : 0;
  }
  return path;
}

Mesh tape_mesh(const TapeLayout& tape, const FaceAnchors& f, const Mesh& skin) {
  std::vector<float> t(skin.vertices.size(), 0.f);
  for (size_t i = 0; i < skin.vertices.size(); ++i) {
    const Vec3f& v = skin.vertices[i];
    if (std::abs(v.z() - tape.centre_z) <= 0.5 * tape.width_mm && std::abs(v.x() - f.nose_tip.x()) <= tape.half_span_mm &&
        skin.normals[i].y() < -0.2f && v.y() < f.nose_tip.y() + 80)
      t[i] = static_cast<float>(tape.thickness_mm);
  }
  return offset_patch(skin, t);
}

Mesh eye_pad_mesh(const EyePadLayout& pads, const Mesh& skin) {
  std::vector<float> t(skin.vertices.size(), 0.f);
  for (const Vec3& c : pads.centres)
    for (size_t i = 0; i < skin.vertices.size(); ++i) {
      const Vec3f& v = skin.vertices[i];
      const double ex = (v.x() - c.x()) / (0.5 * pads.width_mm), ez = (v.z() - c.z()) / (0.5 * pads.height_mm);
      const double rho2 = ex * ex + ez * ez;
      if (rho2 > 1 || skin.normals[i].y() > -0.1f || v.y() > c.y() + 25) continue;
      t[i] = static_cast<float>(pads.thickness_mm * (0.4 + 0.6 * std::sqrt(1 - rho2)));  // domed gauze
    }
  return offset_patch(skin, t);
}

// A cloth heightfield y(x, z) in front of the skin's anterior envelope below the edge line. The
// cloth does not follow the skin into hollows: the envelope is a running minimum from the edge
// down (it tents from the chin over the neck) and blurred; beyond the head it falls back to the
// table. Folds add up to fold_amplitude in front of the gap.
Mesh drape_mesh(const DrapeLayout& d, const FaceAnchors& f, const Mesh& skin) {
  constexpr double step = 3.0, below = 300.0, beside = 60.0;
  const double x0 = f.head_min.x() - beside, x1 = f.head_max.x() + beside;
  const int nx = static_cast<int>(std::ceil((x1 - x0) / step)) + 1, nz = static_cast<int>(std::ceil(below / step)) + 1;
  auto cell = [&](int ix, int iz) { return static_cast<size_t>(iz) * nx + ix; };  // iz = 0 at the edge, growing inferiorly
  std::vector<double> env(static_cast<size_t>(nx) * nz, kInf);
  for (const Vec3f& v : skin.vertices) {
    const int ix = static_cast<int>(std::lround((v.x() - x0) / step)), iz = static_cast<int>(std::lround((d.edge_z - v.z()) / step));
    if (ix < 0 || ix >= nx || iz < 0 || iz >= nz) continue;
    env[cell(ix, iz)] = std::min(env[cell(ix, iz)], static_cast<double>(v.y()));
  }
  // Where the skin does not reach the edge line (a cut scan, or a face turned away), the cloth hangs
  // from the skin's lowest 10 mm above the line (or the 15 mm just above it).
  std::vector<double> lowest_z(nx, kInf), hang(nx, kInf);
  for (const Vec3f& v : skin.vertices) {
    const int ix = static_cast<int>(std::lround((v.x() - x0) / step));
    if (ix >= 0 && ix < nx && v.z() >= d.edge_z) lowest_z[ix] = std::min(lowest_z[ix], static_cast<double>(v.z()));
  }
  for (const Vec3f& v : skin.vertices) {
    const int ix = static_cast<int>(std::lround((v.x() - x0) / step));
    if (ix < 0 || ix >= nx || v.z() < d.edge_z || v.z() > std::max(d.edge_z + 15, lowest_z[ix] + 10)) continue;
    hang[ix] = std::min(hang[ix], static_cast<double>(v.y()));
  }
  for (int ix = 0; ix < nx; ++ix) env[cell(ix, 0)] = std::min(env[cell(ix, 0)], hang[ix]);
  for (int iz = 1; iz < nz; ++iz)
    for (int ix = 0; ix < nx; ++ix) env[cell(ix, iz)] = std::min(env[cell(ix, iz)], env[cell(ix, iz - 1)]);
  // Columns the skin never reaches: fall back at 45 deg from the nearest column, at most to the table.
  for (int iz = 0; iz < nz; ++iz)
    for (int ix = 0; ix < nx; ++ix) {
      if (std::isfinite(env[cell(ix, iz)])) continue;
      double best = f.head_max.y();
      for (int jx = 0; jx < nx; ++jx)
        if (std::isfinite(env[cell(jx, iz)])) best = std::min(best, env[cell(jx, iz)] + step * std::abs(jx - ix));
      env[cell(ix, iz)] = best;
    }
  // Each node no deeper than its 8 neighbours: the cloth between nodes stays in front of the skin.
  {
    const std::vector<double> e = env;
    for (int iz = 0; iz < nz; ++iz)
      for (int ix = 0; ix < nx; ++ix)
        for (int dz = -1; dz <= 1; ++dz)
          for (int dx = -1; dx <= 1; ++dx) {
            const int jx = ix + dx, jz = iz + dz;
            if (jx >= 0 && jx < nx && jz >= 0 && jz < nz) env[cell(ix, iz)] = std::min(env[cell(ix, iz)], e[cell(jx, jz)]);
          }
  }
  // Blur (cloth spans detail), but never behind the envelope itself.
  std::vector<double> blur(env.size()), tmp(env.size());
  const int r = 3;
  for (int pass = 0; pass < 2; ++pass) {
    const std::vector<double>& src = pass ? tmp : env;
    std::vector<double>& dst = pass ? blur : tmp;
    for (int iz = 0; iz < nz; ++iz)
      for (int ix = 0; ix < nx; ++ix) {
        double acc = 0, w = 0;
        for (int k = -r; k <= r; ++k) {
          const int jx = pass ? ix : std::clamp(ix + k, 0, nx - 1), jz = pass ? std::clamp(iz + k, 0, nz - 1) : iz;
          const double wk = std::exp(-0.5 * k * k / 4.0);
          acc += wk * src[cell(jx, jz)];
          w += wk;
        }
        dst[cell(ix, iz)] = acc / w;
      }
  }
  const double kf = 2 * M_PI / d.fold_wavelength_mm, beta = d.fold_angle_deg * kDeg;
  auto height = [&](int ix, int iz) {
    const double x = x0 + ix * step, z = d.edge_z - iz * step;
    const double fold =
        0.5 * (std::sin(kf * x + d.fold_phases[0]) + std::sin(kf / 1.3 * (x * std::cos(beta) + z * std::sin(beta)) + d.fold_phases[1]));
    return std::min(blur[cell(ix, iz)], env[cell(ix, iz)]) - d.gap_mm - d.fold_amplitude_mm * 0.5 * (1 + fold);
  };
  Mesh m;
  std::vector<double> y(env.size());
  for (int iz = 0; iz < nz; ++iz)
    for (int ix = 0; ix < nx; ++ix) y[cell(ix, iz)] = height(ix, iz);
  for (int iz = 0; iz < nz; ++iz)
    for (int ix = 0; ix < nx; ++ix) {
      const double yx = (y[cell(std::min(ix + 1, nx - 1), iz)] - y[cell(std::max(ix - 1, 0), iz)]) / (2 * step);
      const double yz = -(y[cell(ix, std::min(iz + 1, nz - 1))] - y[cell(ix, std::max(iz - 1, 0))]) / (2 * step);  // z falls with iz
      m.vertices.push_back(Vec3(x0 + ix * step, y[cell(ix, iz)], d.edge_z - iz * step).cast<float>());
      m.normals.push_back(Vec3(yx, -1, yz).normalized().cast<float>());
    }
  for (int iz = 0; iz + 1 < nz; ++iz)
    for (int ix = 0; ix + 1 < nx; ++ix) {
      const int a = static_cast<int>(cell(ix, iz)), b = static_cast<int>(cell(ix + 1, iz));
      const int c = static_cast<int>(cell(ix + 1, iz + 1)), e = static_cast<int>(cell(ix, iz + 1));
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, e});
    }
  return m;
}

// An axis-aligned box with flat faces.
Mesh box_mesh(const Vec3& centre, const Vec3& size) {
  Mesh m;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = -1; sign <= 1; sign += 2) {
      Vec3 n = Vec3::Zero();
      n[axis] = sign;
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const int base = static_cast<int>(m.vertices.size());
      for (int k = 0; k < 4; ++k) {
        Vec3 p = centre + 0.5 * sign * size[axis] * n.cwiseAbs();
        p[u] += 0.5 * size[u] * ((k == 1 || k == 2) ? 1 : -1);
        p[v] += 0.5 * size[v] * (k >= 2 ? 1 : -1);
        m.vertices.push_back(p.cast<float>());
        m.normals.push_back(n.cast<float>());
      }
      m.triangles.push_back({base, base + 1, base + 2});
      m.triangles.push_back({base, base + 2, base + 3});
    }
  return m;
}

}  // namespace

Mesh offset_patch(const Mesh& skin, const std::vector<float>& thickness) {
  Mesh m;
  std::vector<int> index(skin.vertices.size(), -1);
  for (size_t i = 0; i < skin.vertices.size(); ++i) {
    if (!(thickness[i] > 0)) continue;
    index[i] = static_cast<int>(m.vertices.size());
    m.vertices.push_back(skin.vertices[i] + thickness[i] * skin.normals[i]);
    m.normals.push_back(skin.normals[i]);
  }
  for (const auto& t : skin.triangles)
    if (index[t[0]] >= 0 && index[t[1]] >= 0 && index[t[2]] >= 0) m.triangles.push_back({index[t[0]], index[t[1]], index[t[2]]});
  return m;
}

const char* to_string(TubeSide side) {
  return side == TubeSide::kChest ? "chest" : side == TubeSide::kLeft ? "left" : side == TubeSide::kRight ? "right" : "up";
}
const char* to_string(TubeFrom from) { return from == TubeFrom::kLips ? "lips" : from == TubeFrom::kCorner ? "corner" : "nostril"; }
const char* to_string(DrapeEdge edge) { return edge == DrapeEdge::kNone ? "none" : edge == DrapeEdge::kChin ? "chin" : "nose"; }

TubeSide parse_tube_side(const std::string& s, const std::string& what) {
  if (s == "chest") return TubeSide::kChest;
  if (s == "left") return TubeSide::kLeft;
  if (s == "right") return TubeSide::kRight;
  if (s == "up") return TubeSide::kUp;
  throw InputError(what + ": '" + s + "' is not chest, left, right or up");
}

TubeFrom parse_tube_from(const std::string& s, const std::string& what) {
  if (s == "lips") return TubeFrom::kLips;
  if (s == "corner") return TubeFrom::kCorner;
  if (s == "nostril") return TubeFrom::kNostril;
  throw InputError(what + ": '" + s + "' is not lips, corner or nostril");
}

DrapeEdge parse_drape_edge(const std::string& s, const std::string& what) {
  if (s == "none") return DrapeEdge::kNone;
  if (s == "chin") return DrapeEdge::kChin;
  if (s == "nose") return DrapeEdge::kNose;
  throw InputError(what + ": '" + s + "' is not none, chin or nose");
}

FaceAnchors face_anchors(const Mesh& skin) {
  if (skin.vertices.empty()) throw InputError("simulate: the skin mesh is empty");
  FaceAnchors f;
  Eigen::AlignedBox3d box;
  f.nose_tip = skin.vertices[0].cast<double>();
  for (const Vec3f& v : skin.vertices) {
    box.extend(v.cast<double>());
    if (v.y() < f.nose_tip.y()) f.nose_tip = v.cast<double>();
  }
  f.head_min = box.min();
  f.head_max = box.max();
  const Vec3& n = f.nose_tip;
  // The lips: the skin on the midline at the stomion's height, if the scan reaches it.
  const double mouth_z = n.z() - kMouthBelowNoseMm;
  const double lips_y = anterior_skin_y(skin, n.x(), mouth_z, 3.0, n.y() + 50);
  f.mouth_on_skin = std::isfinite(lips_y);
  f.mouth = Vec3(n.x(), f.mouth_on_skin ? lips_y : n.y() + kMouthBehindNoseMm, mouth_z);
  for (int side = 0; side < 2; ++side) {
    const double x = n.x() + (side ? kMouthCornerLateralMm : -kMouthCornerLateralMm);
    const double y = anterior_skin_y(skin, x, mouth_z, 3.0, f.mouth.y() + 30);
    f.mouth_corners[side] = Vec3(x, std::isfinite(y) ? y : f.mouth.y() + kMouthCornerBehindMm, mouth_z);
    f.nostrils[side] = n + Vec3(side ? kNostrilLateralMm : -kNostrilLateralMm, kNostrilBehindNoseMm, -kNostrilBelowNoseMm);
  }
  for (int side = 0; side < 2; ++side) {
    const double x = n.x() + (side ? kEyeLateralMm : -kEyeLateralMm), z = n.z() + kEyeAboveNoseMm;
    const double y = anterior_skin_y(skin, x, z, 4.0, n.y() + 60);
    f.eyes[side] = Vec3(x, std::isfinite(y) ? y : n.y() + 25, z);
  }
  f.chin_z = n.z() - kChinBelowNoseMm;
  return f;
}

OccluderLayout layout_occluders(const Mesh& ct_skin, const SimulateOptions& o) {
  OccluderLayout L;
  L.anchors = face_anchors(ct_skin);
  const FaceAnchors& f = L.anchors;
  // Every value is drawn, used or not, in a fixed order: one option does not shift another's draw.
  Uniform u(o.seed);
  const double bend = u.in(30, 70), diameter = u.in(9, 12);
  const double tape_width = u.in(15, 25), tape_thickness = u.in(0.5, 1.0), tape_colour = u();
  const double pad_thickness = u.in(2, 4);
  const double gap = u.in(5, 20), fold_amplitude = u.in(3, 10), fold_wavelength = u.in(30, 60);
  std::array<double, 4> phases;
  for (double& p : phases) p = u.in(0, 2 * M_PI);
  const double fold_angle = u.in(-60, 60), headrest_gap = u.in(10, 25);
  NoiseTexture tex;
  for (int i = 0; i < 3; ++i) {
    tex.wavelength_px[i] = u.in(0.6, 1.5) * std::hypot(o.width, o.height);
    tex.angle_deg[i] = u.in(0, 180);
    tex.phase[i] = u.in(0, 2 * M_PI);
  }
  // Drawn after everything above, so that captures made before these options are unchanged.
  const double nostril_tilt = u.in(5, 20), nostril_diameter = u.in(8, 9.6), nostril_pick = u();
  const double pilot_leaves = u.in(15, 35), pilot_length = u.in(80, 150), pilot_fall = u.in(1, 3), pilot_side = u();
  const double wrap_length = u.in(15, 30), wrap_thickness = u.in(0.5, 1.5);
  // Hair and cap (session 13), again after every earlier draw.
  const double brow = u.in(1, 3), moustache = u.in(3, 8), beard = u.in(5, 20), hair_pick = u();
  const double cap_thickness = u.in(3, 10), cap_edge = u.in(22, 32), cap_fold = u.in(1, 3);
  const double cap_phase0 = u.in(0, 2 * M_PI), cap_phase1 = u.in(0, 2 * M_PI), cap_pick = u();

  TubeLayout& t = L.tube;
  t.present = o.tube;
  t.side = o.tube_side;
  t.from = o.tube_from;
  const bool nasal = o.tube_from == TubeFrom::kNostril;
  t.bend_deg = o.tube_bend_deg > 0 ? o.tube_bend_deg : nasal ? nostril_tilt : bend;
  t.diameter_mm = o.tube_diameter_mm > 0 ? o.tube_diameter_mm : nasal ? nostril_diameter : diameter;
  const Vec3 side_axis = o.tube_side == TubeSide::kChest  ? Vec3(0, 0, -1)
                         : o.tube_side == TubeSide::kUp   ? Vec3(0, 0, 1)
                         : o.tube_side == TubeSide::kLeft ? Vec3(1, 0, 0)
                                                          : Vec3(-1, 0, 0);
  const int on_left = o.tube_side == TubeSide::kLeft ? 1 : o.tube_side == TubeSide::kRight ? 0 : -1;  // -1: not to a side
  if (!nasal) {  // out of the mouth toward the camera, bending to the side
    t.mouth = o.tube_from == TubeFrom::kLips ? f.mouth : f.mouth_corners[on_left > 0 ? 1 : 0];
    t.exit_direction = Vec3(0, -1, 0);
    t.bend_towards = side_axis;
    t.turn_deg = t.bend_deg;
  } else {  // down out of the nostril, then a tight bend standing off the nose to the side asked
    t.mouth = f.nostrils[on_left >= 0 ? on_left : nostril_pick < 0.5 ? 0 : 1];
    t.exit_direction = Vec3(0, -std::sin(kNostrilExitDeg * kDeg), -std::cos(kNostrilExitDeg * kDeg));
    const Vec3 beyond = std::cos(t.bend_deg * kDeg) * side_axis + std::sin(t.bend_deg * kDeg) * Vec3(0, -1, 0);
    const double c = std::clamp(beyond.dot(t.exit_direction), -1.0, 1.0);
    t.turn_deg = std::acos(c) / kDeg;
    const Vec3 across = beyond - c * t.exit_direction;
    t.bend_towards =
        across.norm() > 1e-9 ? across.normalized() : Vec3(0, -std::cos(kNostrilExitDeg * kDeg), std::sin(kNostrilExitDeg * kDeg));
    t.inside_mm = 8;        // the vestibule: deeper, the tube's straight part would cross the ala
    t.straight_mm = 5;      // it bends just below the nostril
    t.bend_radius_mm = 15;  // the preformed curve of a nasal RAE tube
  }
  t.wrapped = o.tube_wrap;
  t.wrap_mm = wrap_length;
  t.wrap_thickness_mm = wrap_thickness;
  if (t.present) t.path = tube_path(t);
  if (t.present && t.wrapped) t.wrap = tube_wrap_path(t);

  PilotLineLayout& pl = L.pilot_line;
  pl.present = o.tube && o.pilot_line;
  pl.leaves_at_mm = pilot_leaves;
  pl.length_mm = pilot_length;
  pl.fall_slope = pilot_fall;
  pl.side = on_left >= 0 ? (on_left ? 1.0 : -1.0) : pilot_side < 0.5 ? -1.0 : 1.0;  // it trails the way the tube bends
  if (pl.present) pl.path = pilot_line_path(pl, t, f, ct_skin);

  TapeLayout& tape = L.tape;
  tape.present = o.tape;
  tape.width_mm = tape_width;
  tape.thickness_mm = tape_thickness;
  tape.centre_z = f.mouth.z() + kUpperLipAboveMouthMm;
  tape.colour = tape_colour < 0.5 ? Vec3(240, 240, 236) : Vec3(226, 210, 182);  // white silk or beige fabric tape
  if (o.tape_colour.minCoeff() >= 0) tape.colour = o.tape_colour;

  EyePadLayout& pads = L.eye_pads;
  pads.present = o.eye_pads;
  pads.thickness_mm = pad_thickness;
  pads.centres = f.eyes;
  pads.colour = o.pad_colour.minCoeff() >= 0 ? o.pad_colour : Vec3(238, 238, 232);  // white gauze

  DrapeLayout& d = L.drape;
  d.edge = o.drape;
  d.edge_z = o.drape == DrapeEdge::kNose ? f.nose_tip.z() : f.chin_z;
  d.gap_mm = gap;
  d.fold_amplitude_mm = fold_amplitude;
  d.fold_wavelength_mm = fold_wavelength;
  d.fold_phases = phases;
  d.fold_angle_deg = fold_angle;
  d.colour = o.drape_colour.minCoeff() >= 0 ? o.drape_colour : Vec3(55, 105, 165);  // surgical blue

  HeadrestLayout& h = L.headrest;
  h.present = o.headrest;
  h.gap_mm = headrest_gap;
  const Vec3 c = 0.5 * (f.head_min + f.head_max);
  h.centres[0] = Vec3(f.head_min.x() - h.gap_mm - 0.5 * h.width_mm, c.y(), c.z());
  h.centres[1] = Vec3(f.head_max.x() + h.gap_mm + 0.5 * h.width_mm, c.y(), c.z());

  tex.amplitude = o.noise_texture;
  L.noise_texture = tex;

  HairLayout& hair = L.hair;
  hair.eyebrows = o.eyebrows;
  hair.moustache = o.moustache;
  hair.beard = o.beard;
  hair.eyebrow_mm = brow;
  hair.moustache_mm = moustache;
  hair.beard_mm = o.beard_mm > 0 ? o.beard_mm : beard;
  // Dark brown, black or grey hair: the grey is nearly as light as the skin, the black darker than any.
  hair.colour = hair_pick < 1.0 / 3 ? Vec3(62, 44, 32) : hair_pick < 2.0 / 3 ? Vec3(30, 26, 24) : Vec3(150, 146, 140);
  if (o.hair_colour.minCoeff() >= 0) hair.colour = o.hair_colour;

  CapLayout& cap = L.cap;
  cap.present = o.cap;
  cap.thickness_mm = cap_thickness;
  cap.edge_mm = cap_edge;
  cap.fold_mm = cap_fold;
  cap.fold_phases = {cap_phase0, cap_phase1};
  cap.colour = cap_pick < 0.5 ? Vec3(92, 140, 192) : Vec3(96, 152, 124);  // blue or green non-woven
  if (o.cap_colour.minCoeff() >= 0) cap.colour = o.cap_colour;
  return L;
}

std::vector<LabelledMesh> occluder_meshes(const OccluderLayout& L, const Mesh& seen_skin) {
  std::vector<LabelledMesh> out;
  if (L.tube.present) {
    std::vector<TubeSample> tube, hose;
    for (const TubeSample& s : L.tube.path) (s.label == SceneLabel::kHose ? hose : tube).push_back(s);
    out.push_back({sweep(tube), SceneLabel::kTube});
    out.push_back({sweep(hose), SceneLabel::kHose});
    if (!L.tube.wrap.empty()) out.push_back({sweep(L.tube.wrap), SceneLabel::kTape});
  }
  if (L.pilot_line.present) out.push_back({sweep(L.pilot_line.path), SceneLabel::kPilotLine});
  const bool need_normals = L.tape.present || L.eye_pads.present || L.hair.any() || L.cap.present;
  if (need_normals && seen_skin.normals.size() != seen_skin.vertices.size())
    throw InputError("simulate: the skin mesh has no normals to lay tape or pads on");
  if (L.tape.present) out.push_back({tape_mesh(L.tape, L.anchors, seen_skin), SceneLabel::kTape});
  if (L.eye_pads.present) out.push_back({eye_pad_mesh(L.eye_pads, seen_skin), SceneLabel::kEyePad});
  if (L.drape.edge != DrapeEdge::kNone) out.push_back({drape_mesh(L.drape, L.anchors, seen_skin), SceneLabel::kDrape});
  if (L.headrest.present)
    for (const Vec3& c : L.headrest.centres)
      out.push_back({box_mesh(c, Vec3(L.headrest.width_mm, L.headrest.depth_mm, L.headrest.height_mm)), SceneLabel::kHeadrest});
  for (LabelledMesh& m : hair_meshes(L, seen_skin)) out.push_back(std::move(m));
  return out;
}

Image<float> noise_gain_image(const NoiseTexture& t, int width, int height) {
  Image<float> gain(width, height, 1.f);
  if (t.amplitude == 0) return gain;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      double f = 0;
      for (int i = 0; i < 3; ++i) {
        const double a = t.angle_deg[i] * kDeg;
        f += std::cos(2 * M_PI * (x * std::cos(a) + y * std::sin(a)) / t.wavelength_px[i] + t.phase[i]);
      }
      gain(x, y) = static_cast<float>(std::max(0.0, 1 + t.amplitude * f / 3));
    }
  return gain;
}

}  // namespace facereg
