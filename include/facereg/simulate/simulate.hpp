/// An Intel RealSense D415 looking at the patient's CT skin: what the camera would capture from
/// a chosen pose, with the true CT->camera transform. The physics and its sources are in
/// docs/simulator.md; every constant below is documented there.
///
/// Pose: frontal = the camera on the face side (anterior, -Y LPS) looking posteriorly (+Y), image
/// up = superior (+Z). Camera axes in LPS for the frontal pose: x = +X (the patient's left, on the
/// image right), y = -Z (inferior), z = +Y (posterior). The head turns about its centre (the
/// skin's bounding-box centre), which stays on the optical axis:
/// yaw   about the head's superior axis (+Z LPS), right-handed: +yaw turns the nose toward the
/// patient's left, i.e. to the image right;
/// pitch about the camera's x axis (the patient's left-right axis, +X LPS), right-handed:
/// +pitch moves the nose down in the image (chin toward the chest, as in a nod);
/// roll  about the optical axis (+Y LPS in the frontal pose), right-handed: +roll moves the top
/// of the head toward the image right.
/// Applied in that order: head = R_Y(roll) * R_X(pitch) * R_Z(yaw) about the head centre.
/// Distance: the camera z of the skin vertex nearest to the camera (the nose tip when frontal). @file
#pragma once

#include <cstdint>
#include <vector>

#include "facereg/capture/capture.hpp"
#include "facereg/capture/depth_mode.hpp"
#include "facereg/core/types.hpp"
#include "facereg/render/rasterize.hpp"
#include "facereg/simulate/appearance.hpp"
#include "facereg/simulate/occluders.hpp"

namespace facereg {

struct SimulateOptions {
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
  double distance_mm = 500;  ///< camera z of the nearest skin point
  uint64_t seed = 0;
  double depth_scale = 0.001;  ///< metres per depth unit (D415 default: 1 mm)
  double noise = 1.0;          ///< scales the depth noise sigma; 0 = noise-free depth (still quantised)
  int width = 640, height = 480;
  double fx = 0, fy = 0;  ///< colour focal lengths (px); 0 = the D415 colour camera at width x height
  int frames = 1;         ///< same pose; the noise's temporal part new in each frame
  /// Share of the depth noise variance that is static: the same field in every frame of a
  /// capture (the projector pattern, the scene texture and the matching repeat on a still scene),
  /// the rest new in each frame. A single frame's noise is unchanged (frame 0 is the same field
  /// for any share); the median of many frames keeps about sqrt(share) of one frame's sigma.
  /// docs/simulator.md ("Static and temporal noise").
  double static_noise_share = 0.5;

  /// The operating room's occluders (occluders.hpp, docs/simulator.md). 0 = drawn from the seed
  /// within the realistic range (the value used is in the layout / ground_truth.json).
  bool tube = false;  ///< endotracheal tube from the lips, bending away, connector and hose beyond
  TubeSide tube_side = TubeSide::kChest;
  TubeFrom tube_from = TubeFrom::kLips;  ///< the lips, a corner of the mouth or a nostril
  double tube_bend_deg = 0;              ///< off the anterior axis; 0 = drawn in 30..70 (nostril: off the face's plane, 5..20)
  double tube_diameter_mm = 0;           ///< outer; 0 = drawn in 9..12 (nostril: 8..9.6)
  bool pilot_line = false;               ///< the cuff's pilot line and balloon hanging from the tube
  bool tube_wrap = false;                ///< tape wrapped around the tube where it leaves the face
  bool tape = false;                     ///< a strip across the upper lip and cheeks
  bool eye_pads = false;                 ///< gauze pads over the closed eyes
  DrapeEdge drape = DrapeEdge::kNone;    ///< a cloth over the face below the chin or the nose tip
  bool headrest = false;                 ///< headrest / pin-clamp bars at the sides of the head
  /// Their colours (RGB albedo, 0-255); any component < 0 = the default: tape drawn white or
  /// beige, pads white gauze, the drape surgical blue (docs/simulator.md).
  Vec3 tape_colour = Vec3::Constant(-1), pad_colour = Vec3::Constant(-1), drape_colour = Vec3::Constant(-1);
  /// The depth noise sigma varies smoothly across the image within 1 +- noise_texture (a unit
  /// that is noisier in one corner than another); 0 = uniform, as before.
  double noise_texture = 0;
  /// The unit's depth error, the same in every frame (docs/simulator.md, "Depth bias"): the depth
  /// is z (1 + depth_bias_pct / 100 + ring(r)). depth_bias_pct is a global depth scale error (a
  /// unit's calibration drifting with temperature): the scene seen (1 + e) its size and (1 + e) as
  /// far, the colour unchanged. depth_ring_pct is the peak-to-peak of a concentric pattern about the
  /// principal point, in % of z: ring(r) = depth_ring_pct / 200 * cos(2 pi r / R), R the image's
  /// half diagonal (centre and corners high, a trough at R / 2). 0 = none (the capture unchanged).
  /// The truth stays the head's true pose: the error is the sensor's.
  double depth_bias_pct = 0;
  double depth_ring_pct = 0;

  /// What the operating room shows and the CT does not (docs/simulator.md, "Hair, cap, ointment,
  /// light"); all off by default (the capture unchanged). Hair and cap thicknesses and colours are
  /// drawn from the seed (beard_mm > 0 fixes the beard's); a colour with a component < 0 = drawn.
  bool eyebrows = false, moustache = false, beard = false;
  double beard_mm = 0;  ///< 0 = drawn in 5..20
  Vec3 hair_colour = Vec3::Constant(-1);
  bool cap = false;  ///< a surgical cap over the forehead above the brows
  Vec3 cap_colour = Vec3::Constant(-1);
  bool ointment = false;                   ///< shiny ointment / tear film on the closed eyes and the lips
  Vec3 skin_colour = Vec3(224, 172, 140);  ///< the skin's albedo (a light skin, as before)
  LightKind light = LightKind::kCamera;    ///< the lamp (appearance.hpp)
  double haze = 0;                         ///< 0..0.6: colour mixed this far toward a grey veil (a sterile cover over the lens)

  /// The patient's skin as the camera sees it, against the CT's iso-surface (docs/simulator.md):
  /// moved along its outward normal by skin_offset_mm (iso-value / partial-volume bias) plus a
  /// smooth random field of RMS skin_deform_mm and the given wavelength (soft-tissue change between
  /// scan and capture). The bone, and so the truth ct_to_camera, does not move.
  double skin_offset_mm = 0;
  double skin_deform_mm = 0;
  double skin_deform_wavelength_mm = 60;

  /// Sensor model (docs/simulator.md). Defaults are the D415's.
  double dropout = 0.01;                            ///< fraction of valid pixels randomly lost
  double subpixel = 0.08;                           ///< stereo matching subpixel RMS (px)
  double baseline_mm = kD415BaselineMm;             ///< left-right imager baseline
  double depth_focal_px = kD415NativeDepthFocalPx;  ///< depth imager focal length at native 1280x720, HFOV 65 deg
  double stereo_window_px = 7.0;                    ///< matching window in the depth mode's pixels: the noise correlation
  /// The depth imagers' output mode (capture/depth_mode.hpp): their focal length there (the native
  /// one scaled) sets the depth noise z^2 s / (f B) and the noise correlation's width in colour
  /// pixels (the matching window is fixed in the mode's pixels), and Min-Z: nothing nearer than
  /// f B / (126 + disparity shift) gets a depth (a hole, as the sensor gives). Native 1280 x 720:
  /// Min-Z 439 mm; 848 x 480: 291 mm at 1.51 x the noise. docs/simulator.md, "Depth modes and Min-Z".
  DepthMode depth_mode;
  bool clip_min_z = true;             ///< false: depth at any range (the simulator before session 13)
  double grazing_invalid_deg = 78.0;  ///< incidence beyond this: no depth
  double grazing_noise_cap = 3.0;     ///< noise grows as 1/cos(incidence), at most this factor
  double halo_px = 2.0;               ///< with edge_mixing 0: the invalid band around depth discontinuities (colour px)
  /// Depth discontinuities as the D4 returns them (docs/simulator.md, "Depth edges", measured on a
  /// real D435 recording): a band of edge_band_px (the depth mode's pixels) around every jump, of
  /// which this share gets a depth between the two surfaces (t uniform from the near one to the far
  /// one, mostly the same in every frame) and the rest none. 0 = the band all holes, halo_px colour
  /// px wide (the simulator before session 14).
  double edge_mixing = 0.37;
  double edge_band_px = 1.5;
  double background_gap_mm = 30.0;  ///< drape plane this far behind the farthest skin point
  double color_noise_dn = 2.0;      ///< colour sensor noise, 8-bit DN RMS

  /// The head moved in the camera frame after the pose above (simulate --motion, motion.hpp):
  /// ct_to_camera = head_motion * the pose of yaw/pitch/roll/distance. The drape plane behind the
  /// head stays where the unmoved pose puts it (the table does not move with the head).
  Rigid head_motion = Rigid::Identity();

  /// Render from another camera than the colour one (simulate --bag: the depth imager), placed
  /// by colour -> view; the pose and so the truth stay the colour camera's (bag_sim.hpp).
  bool render_other_view = false;
  PinholeCamera view_camera;
  Rigid color_to_view = Rigid::Identity();
};

/// The D415 colour camera (OV2740: HFOV 69.4 deg at 1920x1080, square pixels) at width x height:
/// modes with another aspect ratio crop the sensor, so the scale is max(W/1920, H/1080).
PinholeCamera d415_color_camera(int width, int height);

/// The depth imagers' focal length (px) in options.depth_mode (depth_focal_px is the native one's).
double simulated_depth_focal_px(const SimulateOptions& options);
/// One pixel of the depth mode in `camera`'s pixels (its fx over the mode's focal length): what
/// the matching window's reach (noise correlation, edge band) spans in the rendered image.
double depth_mode_px_in_camera(const PinholeCamera& camera, const SimulateOptions& options);
/// The nearest depth (mm) the depth mode sees: 0 when options.clip_min_z is off.
double simulated_min_z_mm(const SimulateOptions& options);

/// The depth mode a user records in at options.distance_mm (the nearest skin): the native 1280x720
/// where that lies at least margin_mm beyond its Min-Z, else 848x480 (Min-Z 291 mm): nearer, the
/// nose's holes are plain in the viewer, and 10 mm is well above the noise there. options.depth_mode
/// is set; nothing changes without Min-Z (clip_min_z false).
void choose_user_depth_mode(SimulateOptions& options, double margin_mm = 10);

/// RMS depth noise of the D415 at depth z (mm): z^2 * subpixel / (f * baseline) * noise, f the
/// depth mode's focal length (simulated_depth_focal_px).
double d415_depth_rms_mm(double z_mm, const SimulateOptions& options);

/// Throws InputError naming the option when `options` cannot be simulated.
void validate(const SimulateOptions& options);

struct SimulatedPose {
  Rigid ct_to_camera = Rigid::Identity();
  Vec3 head_centre_ct = Vec3::Zero();  ///< bounding-box centre of the skin, LPS mm
  Vec3 nearest_ct = Vec3::Zero();      ///< the skin vertex nearest to the camera (defines distance)
  double farthest_z_mm = 0;            ///< camera z of the skin vertex farthest from the camera
};
SimulatedPose simulated_pose(const Mesh& skin, const SimulateOptions& options);

/// A 600 x 600 mm square in the LPS XZ plane through the origin, facing anterior (-Y): a flat
/// target for the noise statistics, posed like a face (frontal = fronto-parallel).
Mesh flat_target_mesh(double size_mm = 600.0);

/// The CT skin moved as SimulateOptions::skin_offset_mm / skin_deform_mm say (deterministic for
/// the seed); the mesh itself when both are 0.
Mesh patient_skin(const Mesh& ct_skin, const SimulateOptions& options);

/// Another head, for refusal tests and studies: `skin` scaled anisotropically about `centre`
/// (x, y, z factors in LPS) and given Gaussian bumps (height bump_mm, radius bump_radius_mm) along
/// its normals at `bump_centres`. Normals are kept (the changes are smooth).
Mesh warp_head(const Mesh& skin, const Vec3& centre, const Vec3& scale, const std::vector<Vec3>& bump_centres = {}, double bump_mm = 0,
               double bump_radius_mm = 12);

/// A pixel at a depth edge the matcher gives a depth between the surfaces (edge_mixing).
struct MixedPixel {
  int index = 0;                  ///< y * width + x
  float near_mm = 0, far_mm = 0;  ///< the two surfaces' depths around it
  float t = 0;                    ///< depth = near + t (far - near) in frame 0
};

/// The noise-free truth every frame of a simulation shares.
struct SimulatedScene {
  PinholeCamera camera;
  SimulatedPose pose;
  Image<float> depth;      ///< exact camera z (mm) of the first surface per pixel, background included
  Image<uint8_t> label;    ///< SceneLabel
  Image<Vec3f> normal;     ///< unit normal in the camera frame, toward the camera side of the surface
  Image<uint8_t> invalid;  ///< 1 = no depth in any frame: grazing, stereo occlusion shadow, edge halo, nearer than Min-Z
  double background_z_mm = 0;
  OccluderLayout occluders;       ///< every occluder parameter used
  Image<float> noise_gain;        ///< per-pixel depth noise multiplier (the noise texture)
  Image<uint8_t> shadow;          ///< 1 = the lamp's shadow (empty: no shadows cast)
  Image<uint8_t> ointment;        ///< 1 = shiny skin (empty: none)
  std::vector<MixedPixel> mixed;  ///< the edge band's pixels with a mixed depth (valid in `invalid`)
  /// The static part of the depth noise (unit variance per pixel, correlated over the matching
  /// window), shared by every frame (static_depth_noise); empty = simulate_frame draws it itself.
  Image<float> static_noise;
};
SimulatedScene render_scene(const Mesh& skin, const SimulateOptions& options);

/// The static part of the depth noise of every capture drawn with options.seed (a unit-variance
/// field): drawn so that frame 0's noise is the very field a capture without a static part has,
/// and every pair of frames correlates by options.static_noise_share.
Image<float> static_depth_noise(const PinholeCamera& camera, const SimulateOptions& options);

/// One frame of `scene`: noisy, quantised depth with dropouts and a noisy colour image.
/// Deterministic for (options.seed, frame). The depth noise is
/// sqrt(share) * static + sqrt(1 - share) * temporal (SimulateOptions::static_noise_share).
Capture simulate_frame(const SimulatedScene& scene, const SimulateOptions& options, int frame);

struct Simulation {
  SimulatedScene scene;
  std::vector<Capture> frames;  ///< options.frames of them
};
/// validate + render_scene + simulate_frame for every frame. Throws InputError when the face
/// would leave the view.
Simulation simulate(const Mesh& skin, const SimulateOptions& options);

}  // namespace facereg
