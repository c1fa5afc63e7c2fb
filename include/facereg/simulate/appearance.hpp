/// How the simulated face looks and where the D415's depth fails on it beyond the geometry: the
/// light (a lamp at the lens, an overhead or side OR lamp with the shadows it casts, or a flat
/// shadowless light), a haze over the lens (a sterile camera cover), and shiny ointment on the eyes
/// and lips. docs/simulator.md, "Hair, cap, ointment, light". @file
#pragma once

#include <cstdint>
#include <string>

#include "facereg/core/types.hpp"
#include "facereg/render/rasterize.hpp"

namespace facereg {

struct SimulateOptions;

/// camera: a point light 60 mm above the lens (the simulator's light before these options);
/// overhead: an OR lamp above the head end, 45 deg off the optical axis toward the top of the head;
/// side: an OR lamp to the image right, ~67 deg off the axis; flat: shadowless ambient light (no
/// shading at all: the colour is the albedo).
enum class LightKind : uint8_t { kCamera, kOverhead, kSide, kFlat };
const char* to_string(LightKind light);
/// Parse "camera|overhead|side|flat"; throw InputError naming `what` otherwise.
LightKind parse_light(const std::string& text, const std::string& what);

struct Lighting {
  Vec3 position_mm = Vec3(0, -60, 0);  ///< camera frame
  double ambient = 0.12;               ///< colour = albedo (ambient + (1 - ambient) max(0, n.l)), in shadow ambient only
  bool shadows = false;                ///< the lamp casts shadows (the nose's on the cheek); none from the lens's light
};
/// The light of `options` for a face whose nearest point is options.distance_mm away.
Lighting lighting(const SimulateOptions& options);

/// 1 where the lamp cannot see the surface of `depth` (camera z per pixel, 0 / background ignored
/// where `label` is 0): the scene mesh rendered from the light (a shadow map), compared at each
/// pixel's 3D point with a bias of 1.5 mm + 1 % of the range.
Image<uint8_t> cast_shadows(const Mesh& scene, const Rigid& mesh_to_camera, const PinholeCamera& camera, const Image<float>& depth,
                            const Image<uint8_t>& label, const Vec3& light_mm);

/// 1 on the skin under ointment or a tear film (closed eyes, lips): ellipses about the face's eye
/// anchors (34 x 16 mm) and its mouth (56 x 18 mm), in CT x, z. `anchors_ct` = the two eyes and the mouth.
Image<uint8_t> ointment_mask(const PinholeCamera& camera, const Rigid& ct_to_camera, const Image<float>& depth, const Image<uint8_t>& label,
                             const Vec3 (&anchors_ct)[3]);

}  // namespace facereg
