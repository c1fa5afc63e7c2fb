// Hair and a surgical cap on the seen skin (docs/simulator.md, "Hair, cap, ointment, light"): each
// an offset patch of the skin whose thickness tapers to nothing at the patch's edge, so that it
// rises from the skin as hair does, not as a step. Regions are placed from the face's anchors
// (adult anthropometry, Farkas: the brow ~14 mm above the eye's level, the subnasale ~18 mm below
// the nose tip, the lower lip's edge ~5 mm below the stomion); none of it measured on the sample.
#include <algorithm>
#include <cmath>

#include "facereg/simulate/occluders.hpp"

namespace facereg {
namespace {

// 0 at t <= 0, 1 at t >= 1, smooth between: the patches' tapering edges.
double ramp(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

constexpr double kBrowAboveEyeMm = 14, kBrowHalfLengthMm = 20, kBrowHalfHeightMm = 4.5, kBrowArchMm = 3;
constexpr double kSubnasaleBelowNoseMm = 18, kLowerLipBelowMouthMm = 5, kMoustacheHalfWidthMm = 26;
constexpr double kBeardBesideMouthMm = 30, kBeardCheekBelowNoseMm = 12, kBeardHalfWidthMm = 80;
constexpr double kCapTightMm = 1, kCapRiseMm = 15;

// The anterior-facing skin within `behind` mm of the nose tip's depth (LPS y grows posteriorly).
bool front(const Vec3f& v, const Vec3f& n, const FaceAnchors& f, double behind, float max_normal_y) {
  return n.y() < max_normal_y && v.y() < f.nose_tip.y() + behind;
}

double eyebrow(const Vec3f& v, const FaceAnchors& f) {
  double w = 0;
  for (const Vec3& e : f.eyes) {
    const double lateral = e.x() > f.nose_tip.x() ? 1 : -1;
    const double u = (v.x() - (e.x() + 2 * lateral)) / kBrowHalfLengthMm;  // medial 18 mm, lateral 22 mm of the eye
    const double dz = (v.z() - (e.z() + kBrowAboveEyeMm + kBrowArchMm * (1 - u * u))) / kBrowHalfHeightMm;
    w = std::max(w, ramp((1 - (u * u + dz * dz)) / 0.4));
  }
  return w;
}

double moustache(const Vec3f& v, const FaceAnchors& f) {
  const double top = f.nose_tip.z() - kSubnasaleBelowNoseMm, bottom = f.mouth.z() + kLowerLipBelowMouthMm - 1;
  const double u = (v.x() - f.nose_tip.x()) / kMoustacheHalfWidthMm, dz = (v.z() - 0.5 * (top + bottom)) / (0.5 * (top - bottom));
  return ramp((1 - (u * u * u * u + dz * dz)) / 0.3);
}

// Below the lower lip, and beside the mouth up the cheeks to 12 mm below the nose tip's level.
double beard(const Vec3f& v, const FaceAnchors& f) {
  const double ax = std::abs(v.x() - f.nose_tip.x());
  if (ax > kBeardHalfWidthMm) return 0;
  const double chin = (f.mouth.z() - kLowerLipBelowMouthMm - v.z()) / 6;
  const double cheek = std::min((f.nose_tip.z() - kBeardCheekBelowNoseMm - v.z()) / 8, (ax - kBeardBesideMouthMm) / 6);
  return ramp(std::max(chin, cheek)) * ramp((kBeardHalfWidthMm - ax) / 10);
}

// Hair is not a smooth shell: its thickness varies by a quarter over a centimetre or so.
double fuzz(const Vec3f& v) { return 0.75 + 0.25 * std::cos(2 * M_PI * v.x() / 11.0) * std::cos(2 * M_PI * v.z() / 13.0); }

Mesh hair_patch(const HairLayout& h, const FaceAnchors& f, const Mesh& skin) {
  std::vector<float> t(skin.vertices.size(), 0.f);
  for (size_t i = 0; i < skin.vertices.size(); ++i) {
    const Vec3f& v = skin.vertices[i];
    const Vec3f& n = skin.normals[i];
    double mm = 0;
    if (h.eyebrows && front(v, n, f, 60, -0.1f)) mm = std::max(mm, h.eyebrow_mm * eyebrow(v, f));
    if (h.moustache && front(v, n, f, 40, -0.1f)) mm = std::max(mm, h.moustache_mm * moustache(v, f));
    if (h.beard && front(v, n, f, 120, 0.5f)) mm = std::max(mm, h.beard_mm * beard(v, f));  // under the chin too
    if (mm > 0.05) t[i] = static_cast<float>(mm * fuzz(v));
  }
  return offset_patch(skin, t);
}

Mesh cap_patch(const CapLayout& c, const FaceAnchors& f, const Mesh& skin) {
  std::vector<float> t(skin.vertices.size(), 0.f);
  const double edge_z = 0.5 * (f.eyes[0].z() + f.eyes[1].z()) + c.edge_mm;
  for (size_t i = 0; i < skin.vertices.size(); ++i) {
    const Vec3f& v = skin.vertices[i];
    const double above = v.z() - edge_z;
    if (above <= 0) continue;
    const double rise = ramp(above / kCapRiseMm);  // the elastic band hugs the skin
    const double folds =
        c.fold_mm * rise * 0.5 *
        (std::cos(2 * M_PI * v.x() / 35.0 + c.fold_phases[0]) + std::cos(2 * M_PI * (0.5 * v.x() + v.z()) / 28.0 + c.fold_phases[1]));
    t[i] = static_cast<float>(std::max(0.5, kCapTightMm + (c.thickness_mm - kCapTightMm) * rise + folds));
  }
  return offset_patch(skin, t);
}

}  // namespace

std::vector<LabelledMesh> hair_meshes(const OccluderLayout& L, const Mesh& seen_skin) {
  std::vector<LabelledMesh> out;
  if (L.hair.any()) out.push_back({hair_patch(L.hair, L.anchors, seen_skin), SceneLabel::kHair});
  if (L.cap.present) out.push_back({cap_patch(L.cap, L.anchors, seen_skin), SceneLabel::kCap});
  return out;
}

}  // namespace facereg
