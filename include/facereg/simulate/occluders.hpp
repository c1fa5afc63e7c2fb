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
/// head; kDrape the cloth over the lower face; kPilotLine the cuff's inflation line and its pilot
/// balloon hanging from the tube (tape wrapped around the tube is kTape); kHair eyebrows, a
/// moustache or a beard standing proud of the skin the CT has; kCap a surgical cap over the forehead.
enum class SceneLabel : uint8_t {
  kBackground = 0,
  kSkin = 1,
  kTube = 2,
  kHose = 3,
  kTape = 4,
  kEyePad = 5,
  kDrape = 6,
  kHeadrest = 7,
  kPilotLine = 8,
  kHair = 9,
  kCap = 10,
};
/// True for the labels that hide skin which the CT has (everything but skin and background).
inline bool is_occluder(SceneLabel l) { return l != SceneLabel::kBackground && l != SceneLabel::kSkin; }

/// Where the tube bends to: inferior, the patient's left (+X LPS) or right, or superior (up over
/// the nose and forehead: a nasotracheal tube's usual way, docs/simulator.md).
enum class TubeSide : uint8_t { kChest, kLeft, kRight, kUp };
/// Where the tube leaves the face: between the lips, taped at a corner of the mouth (the corner
/// on the side it bends to; the patient's right when it bends to the chest or up), or from a
/// nostril (nasotracheal intubation).
enum class TubeFrom : uint8_t { kLips, kCorner, kNostril };
enum class DrapeEdge : uint8_t { kNone, kChin, kNose };
const char* to_string(TubeSide side);
const char* to_string(TubeFrom from);
const char* to_string(DrapeEdge edge);
/// Parse "chest|left|right|up" / "lips|corner|nostril" / "none|chin|nose"; throw InputError
/// naming `what` otherwise.
TubeSide parse_tube_side(const std::string& text, const std::string& what);
TubeFrom parse_tube_from(const std::string& text, const std::string& what);
DrapeEdge parse_drape_edge(const std::string& text, const std::string& what);

/// Where the face is, from the CT skin. The nose tip is the most anterior skin vertex; the mouth
/// is the skin of the midline 33 mm below it when the skin reaches there (else 15 mm behind the
/// tip's depth: the skin was cut); its corners 25 mm to each side on the skin (else 8 mm behind
/// the mouth); eyes, chin, nostrils from adult anthropometry relative to the nose tip.
struct FaceAnchors {
  Vec3 nose_tip = Vec3::Zero();
  Vec3 mouth = Vec3::Zero();                                      ///< stomion, on the lips' surface
  bool mouth_on_skin = false;                                     ///< false: the skin does not reach the mouth (cut scan)
  std::array<Vec3, 2> mouth_corners{Vec3::Zero(), Vec3::Zero()};  ///< cheilion, patient right (-X), left (+X)
  std::array<Vec3, 2> nostrils{Vec3::Zero(), Vec3::Zero()};       ///< each nostril's opening, right (-X), left (+X)
  std::array<Vec3, 2> eyes{Vec3::Zero(), Vec3::Zero()};           ///< patient right (-X), left (+X)
  double chin_z = 0;                                              ///< LPS z of the chin line (gnathion level)
  Vec3 head_min = Vec3::Zero(), head_max = Vec3::Zero();          ///< skin bounding box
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
  TubeFrom from = TubeFrom::kLips;
  /// From the lips or a corner: the angle between the anterior axis and the tube beyond the
  /// bend. From a nostril: the tube beyond the bend is tilted this far off the face's plane
  /// toward the camera (from the superior, inferior or lateral axis `side` names).
  double bend_deg = 0;
  double turn_deg = 0;         ///< the bend's arc, exit_direction to the tube beyond (= bend_deg from the mouth)
  double diameter_mm = 0;      ///< endotracheal tube, outer
  double inside_mm = 20;       ///< starts this far inside the mouth or nostril (no gap at the skin)
  double straight_mm = 10;     ///< leaves the face straight (bite block) before bending
  double bend_radius_mm = 30;  ///< circular arc
  double after_bend_mm = 40;   ///< straight tube between the bend and the connector
  double connector_diameter_mm = 15, connector_mm = 25;
  double hose_diameter_mm = 22, hose_mm = 150, hose_pitch_mm = 5, hose_depth_mm = 1.5;  ///< corrugation
  Vec3 mouth = Vec3::Zero();           ///< where the tube leaves the face: stomion, a mouth corner or a nostril
  Vec3 exit_direction = Vec3::Zero();  ///< unit: the tube's direction where it leaves the face
  Vec3 bend_towards = Vec3::Zero();    ///< unit, across exit_direction: the way the bend turns
  std::vector<TubeSample> path;
  /// Tape wrapped around the tube where it leaves the face (kTape, the tape's colour): a sleeve
  /// wrap_mm long from the skin outward, wrap_thickness_mm over the tube's radius.
  bool wrapped = false;
  double wrap_mm = 0, wrap_thickness_mm = 0;
  std::vector<TubeSample> wrap;
};

/// The cuff's inflation line: it leaves the tube's wall leaves_at_mm beyond the face, falls toward
/// the table (posterior: the patient is supine) as it drifts to one side until it lies on the
/// skin, runs on along it, and ends in the pilot balloon and its valve (kPilotLine).
struct PilotLineLayout {
  bool present = false;
  double diameter_mm = 2.0;                          ///< outer
  double leaves_at_mm = 0;                           ///< arc length along the tube beyond where it leaves the face
  double length_mm = 0;                              ///< from the tube to the balloon
  double fall_slope = 0;                             ///< while free it falls this many mm toward the table per mm of drift
  double side = 1;                                   ///< +1: it trails to the patient's left (+X), -1 to the right
  double balloon_diameter_mm = 10, balloon_mm = 25;  ///< an ellipsoid
  double valve_diameter_mm = 7, valve_mm = 20;       ///< the check valve's housing and Luer port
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

/// Hair the CT does not show as skin (its iso-surface runs under it): a layer standing proud of
/// the skin along its normals, tapering to nothing at its edge, with a fuzz of its own; the D415
/// measures it worse than skin (fine dark strands scatter the projector's pattern), so its pixels get
/// noise_gain x the depth noise and lose dropout of their depth per frame (docs/simulator.md, "Hair,
/// cap, ointment, light").
struct HairLayout {
  bool eyebrows = false, moustache = false, beard = false;
  double eyebrow_mm = 0, moustache_mm = 0, beard_mm = 0;  ///< proud of the skin at each patch's middle
  Vec3 colour = Vec3::Zero();                             ///< RGB albedo
  double noise_gain = 2.0, dropout = 0.3;
  bool any() const { return eyebrows || moustache || beard; }
};

/// A surgical (bouffant) cap: everything above edge_mm over the eyes' level, thickness_mm proud of
/// the skin (puffed cloth with folds of fold_mm), tight at its elastic edge (1 mm there, full
/// thickness 15 mm above it).
struct CapLayout {
  bool present = false;
  double thickness_mm = 0, edge_mm = 0, fold_mm = 0;
  std::array<double, 2> fold_phases{0, 0};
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
  PilotLineLayout pilot_line;
  TapeLayout tape;
  EyePadLayout eye_pads;
  DrapeLayout drape;
  HeadrestLayout headrest;
  NoiseTexture noise_texture;
  HairLayout hair;
  CapLayout cap;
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

/// The skin vertices with thickness > 0, moved that far along their normals; the triangles whose
/// three vertices all moved (tape, pads, hair and cap lie on the skin so).
Mesh offset_patch(const Mesh& skin, const std::vector<float>& thickness);

/// The hair's and the cap's surfaces on `seen_skin` (src/simulate/hair.cpp).
std::vector<LabelledMesh> hair_meshes(const OccluderLayout& layout, const Mesh& seen_skin);

/// The noise multiplier per pixel (all ones when the amplitude is 0).
Image<float> noise_gain_image(const NoiseTexture& texture, int width, int height);

}  // namespace facereg
