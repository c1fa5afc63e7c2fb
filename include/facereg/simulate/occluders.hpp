/// What lies between the D415 and the patient's face in the operating room: an endotracheal
/// tube with its connector and breathing hose, tape, eye pads, a drape and headrest parts. Each
/// is placed from the CT skin (anchors found on the skin, anthropometric offsets where the skin
/// has no answer) and drawn from the seed within realistic ranges when the option leaves it open;
/// the layout records every value used. Sizes and their sources: docs/simulator.md.
/// All geometry in CT LPS mm; none of it moves the truth ct_to_camera. @file
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "facereg/core/types.hpp"

namespace facereg {

struct SimulateOptions;

/// Every surface the simulated camera can see. kTube is the endotracheal tube and its 15 mm
/// connector; kHose the corrugated breathing hose beyond; kBackground the table drape behind the
/// head; kDrape the cloth over the lower face.
enum class SceneLabel : uint8_t {
  kBackground = 0,
  kSkin = 1,
  kTube = 2,
  kHose = 3,
  kTape = 4,
  kEyePad = 5,
  kDrape = 6,
  kHeadrest = 7,
};
/// True for the labels that hide skin which the CT has (everything but skin and background).
inline bool is_occluder(SceneLabel l) { return l != SceneLabel::kBackground && l != SceneLabel::kSkin; }

enum class TubeSide : uint8_t { kChest, kLeft, kRight };  ///< the patient's left = +X LPS
enum class DrapeEdge : uint8_t { kNone, kChin, kNose };
const char* to_string(TubeSide side);
const char* to_string(DrapeEdge edge);
/// Parse "chest|left|right" / "none|chin|nose"; throw InputError naming `what` otherwise.
TubeSide parse_tube_side(const std::string& text, const std::string& what);
DrapeEdge parse_drape_edge(const std::string& text, const std::string& what);

/// Where the face is, from the CT skin. The nose tip is the most anterior skin vertex; the mouth
/// is the skin of the midline 33 mm below it when the skin reaches there (else 15 mm behind the
/// tip's depth: the skin was cut); eyes, chin from adult anthropometry relative to the nose tip.
struct FaceAnchors {
  Vec3 nose_tip = Vec3::Zero();
  Vec3 mouth = Vec3::Zero();                              ///< stomion, on the lips' surface
  bool mouth_on_skin = false;                             ///< false: the skin does not reach the mouth (cut scan)
  std::array<Vec3, 2> eyes{Vec3::Zero(), Vec3::Zero()};   ///< patient right (-X), left (+X)
  double chin_z = 0;                                      ///< LPS z of the chin line (gnathion level)
  Vec3 head_min = Vec3::Zero(), head_max = Vec3::Zero();  ///< skin bounding box
};
FaceAnchors face_anchors(const Mesh& ct_skin);

/// One sample of a tube's centreline (every 0.5 mm of arc length).
struct TubeSample {
  Vec3 centre = Vec3::Zero();
  Vec3 tangent = Vec3::UnitY();
  double radius_mm = 0;
  double radius_slope = 0;  ///< d radius / d arc length (the hose's corrugation)
  SceneLabel label = SceneLabel::kTube;
};

struct TubeLayout {
  bool present = false;
  TubeSide side = TubeSide::kChest;
  double bend_deg = 0;         ///< angle between the anterior axis and the tube beyond the bend
  double diameter_mm = 0;      ///< endotracheal tube, outer
  double inside_mm = 20;       ///< starts this far inside the mouth (no gap at the lips)
  double straight_mm = 10;     ///< leaves the lips straight (bite block) before bending
  double bend_radius_mm = 30;  ///< circular arc
  double after_bend_mm = 40;   ///< straight tube between the bend and the connector
  double connector_diameter_mm = 15, connector_mm = 25;
  double hose_diameter_mm = 22, hose_mm = 150, hose_pitch_mm = 5, hose_depth_mm = 1.5;  ///< corrugation
  Vec3 mouth = Vec3::Zero();
  Vec3 bend_towards = Vec3::Zero();  ///< unit: inferior (chest) or the patient's left/right
  std::vector<TubeSample> path;
};

struct TapeLayout {
  bool present = false;
  double width_mm = 0;         ///< along the superior axis
  double thickness_mm = 0;     ///< proud of the skin, along its normal
  double centre_z = 0;         ///< LPS z of the strip's centre line (the upper lip)
  double half_span_mm = 65;    ///< from the midline across each cheek
  Vec3 colour = Vec3::Zero();  ///< RGB albedo
};

struct EyePadLayout {
  bool present = false;
  double thickness_mm = 0;               ///< at the pad's centre; 40 % of it at its rim
  double width_mm = 48, height_mm = 36;  ///< an ellipse on the skin around each eye
  std::array<Vec3, 2> centres{Vec3::Zero(), Vec3::Zero()};
  Vec3 colour = Vec3::Zero();  ///< RGB albedo
};

struct DrapeLayout {
  DrapeEdge edge = DrapeEdge::kNone;
  double edge_z = 0;  ///< LPS z: the drape covers the skin below it
  double gap_mm = 0;  ///< least distance in front of the skin's anterior envelope
  double fold_amplitude_mm = 0, fold_wavelength_mm = 0;
  std::array<double, 4> fold_phases{0, 0, 0, 0};
  double fold_angle_deg = 0;   ///< direction of the second fold family against the vertical
  Vec3 colour = Vec3::Zero();  ///< RGB albedo
};

struct HeadrestLayout {
  bool present = false;
  double gap_mm = 0;  ///< between the skin's lateral extreme and each bar
  double width_mm = 25, depth_mm = 40, height_mm = 160;
  std::array<Vec3, 2> centres{Vec3::Zero(), Vec3::Zero()};
};

/// The per-capture noise texture: the depth noise sigma is multiplied by
/// 1 + amplitude * (cos(k1.p + phi1) + cos(k2.p + phi2) + cos(k3.p + phi3)) / 3 at pixel p.
struct NoiseTexture {
  double amplitude = 0;
  std::array<double, 3> wavelength_px{0, 0, 0}, angle_deg{0, 0, 0}, phase{0, 0, 0};
};

struct OccluderLayout {
  FaceAnchors anchors;
  TubeLayout tube;
  TapeLayout tape;
  EyePadLayout eye_pads;
  DrapeLayout drape;
  HeadrestLayout headrest;
  NoiseTexture noise_texture;
};

/// Resolves the options against the CT skin: what the options fixed, the rest drawn from
/// options.seed (its own stream: the noise of the frames does not change).
OccluderLayout layout_occluders(const Mesh& ct_skin, const SimulateOptions& options);

struct LabelledMesh {
  Mesh mesh;
  SceneLabel label = SceneLabel::kTube;
};
/// The occluders' surfaces. Tape and pads follow `seen_skin` (the skin the camera sees, same
/// vertices as the CT skin the layout was made from).
std::vector<LabelledMesh> occluder_meshes(const OccluderLayout& layout, const Mesh& seen_skin);

/// The noise multiplier per pixel (all ones when the amplitude is 0).
Image<float> noise_gain_image(const NoiseTexture& texture, int width, int height);

}  // namespace facereg
