// facereg simulate: what a RealSense D415 would capture of the CT's patient, with the truth.
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "facereg/capture/capture.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/output_file.hpp"
#include "facereg/core/rigid_json.hpp"
#include "facereg/simulate/bag_sim.hpp"
#include "facereg/simulate/motion.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"

namespace facereg::cli {
namespace {

struct SimulateArgs {
  std::string ct;
  std::string out;
  bool flat_target = false;
  std::string tube_side = "chest", tube_from = "lips", drape = "none";
  std::vector<double> tape_colour, pad_colour, drape_colour, hair_colour, cap_colour, skin_colour;  // R,G,B when given
  std::string light = "camera";
  SimulateOptions options;
  std::string depth_mode;  // --depth-mode WxH, parsed into options.depth_mode
  std::string bag;         // simulate --bag: a RealSense recording instead of the folder (bag_sim.hpp)
  BagSimOptions bag_options;
  std::string motion;   // --motion SPEC: every frame at its own pose (motion.hpp); empty = the same pose
  std::string swap_ct;  // the head seen from the motion's swap frame on
};

// The skin the camera sees of a CT / MR file (and what its skin extraction found).
Mesh read_skin(const std::string& path, nlohmann::json* skin_json) {
  progress("simulate", "reading " + path);
  VolumeReadInfo vinfo;
  const Volume volume = read_volume(path, {}, &vinfo);
  progress("simulate", "extracting the skin");
  SkinInfo sinfo;
  Mesh skin = naming(path, [&] { return extract_skin(volume, {}, &sinfo); });
  *skin_json = {{"level", sinfo.iso_hu},
                {"units", sinfo.hounsfield ? "HU" : "volume units (not HU)"},
                {"modality", head_modality(vinfo.modality, sinfo)},
                {"vertices", sinfo.vertices},
                {"triangles", sinfo.triangles}};
  return skin;
}

nlohmann::json jumps_json(const MotionSpec& m) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& jump : m.jumps) out.push_back({{"frame", jump.frame}, {"mm", jump.mm}, {"deg", jump.deg}});
  return out;
}

// Renders a moving head frame by frame into the folder (or the bag): the per-frame truths.
nlohmann::json simulate_motion(const SimulateArgs& a, const Mesh& skin, const Mesh* other, const MotionSpec& m, Simulation& sim) {
  const SimulateOptions& o = a.options;
  if (a.bag.empty()) {
    sim.scene = render_scene(skin, o);  // the unmoved scene: camera, occluder layout
    for (int f = 0; f < o.frames; ++f) write_capture(a.out, simulate_moving_frame(skin, other, o, m, f).capture, f);
  } else {
    sim = write_simulated_bag(a.bag, skin, o, a.bag_options, &m, other);
  }
  nlohmann::json frames = nlohmann::json::array();
  for (int f = 0; f < o.frames; ++f) {
    const bool swapped = m.swap_frame >= 0 && f >= m.swap_frame;
    frames.push_back({{"frame", f},
                      {"time_s", f / m.fps},
                      {"head", swapped ? "swap" : "ct"},
                      {"ct_to_camera", rigid_json(moving_pose(swapped ? *other : skin, o, m, f))}});
  }
  return frames;
}

nlohmann::json vec_json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

// Every occluder parameter used, the seed-drawn ones included; absent occluders are "present": false.
nlohmann::json occluders_json(const OccluderLayout& L) {
  const FaceAnchors& f = L.anchors;
  nlohmann::json j;
  j["anchors"] = {{"nose_tip_ct", vec_json(f.nose_tip)},
                  {"mouth_ct", vec_json(f.mouth)},
                  {"mouth_on_skin", f.mouth_on_skin},
                  {"mouth_corners_ct", {vec_json(f.mouth_corners[0]), vec_json(f.mouth_corners[1])}},
                  {"nostrils_ct", {vec_json(f.nostrils[0]), vec_json(f.nostrils[1])}},
                  {"eyes_ct", {vec_json(f.eyes[0]), vec_json(f.eyes[1])}},
                  {"chin_z", f.chin_z}};
  const TubeLayout& t = L.tube;
  j["tube"] = {{"present", t.present},
               {"side", to_string(t.side)},
               {"from", to_string(t.from)},
               {"bend_deg", t.bend_deg},
               {"turn_deg", t.turn_deg},
               {"diameter_mm", t.diameter_mm},
               {"inside_mm", t.inside_mm},
               {"straight_mm", t.straight_mm},
               {"bend_radius_mm", t.bend_radius_mm},
               {"after_bend_mm", t.after_bend_mm},
               {"connector_diameter_mm", t.connector_diameter_mm},
               {"connector_mm", t.connector_mm},
               {"hose_diameter_mm", t.hose_diameter_mm},
               {"hose_mm", t.hose_mm},
               {"hose_pitch_mm", t.hose_pitch_mm},
               {"hose_depth_mm", t.hose_depth_mm},
               {"mouth_ct", vec_json(t.mouth)},
               {"exit_direction_ct", vec_json(t.exit_direction)},
               {"bend_towards_ct", vec_json(t.bend_towards)},
               {"wrapped", t.wrapped},
               {"wrap_mm", t.wrap_mm},
               {"wrap_thickness_mm", t.wrap_thickness_mm}};
  const PilotLineLayout& pl = L.pilot_line;
  j["pilot_line"] = {{"present", pl.present},
                     {"diameter_mm", pl.diameter_mm},
                     {"leaves_at_mm", pl.leaves_at_mm},
                     {"length_mm", pl.length_mm},
                     {"fall_slope", pl.fall_slope},
                     {"side", pl.side},
                     {"balloon_diameter_mm", pl.balloon_diameter_mm},
                     {"balloon_mm", pl.balloon_mm},
                     {"valve_diameter_mm", pl.valve_diameter_mm},
                     {"valve_mm", pl.valve_mm}};
  const TapeLayout& tape = L.tape;
  j["tape"] = {{"present", tape.present},   {"width_mm", tape.width_mm},         {"thickness_mm", tape.thickness_mm},
               {"centre_z", tape.centre_z}, {"half_span_mm", tape.half_span_mm}, {"colour", vec_json(tape.colour)}};
  const EyePadLayout& p = L.eye_pads;
  j["eye_pads"] = {{"present", p.present},
                   {"thickness_mm", p.thickness_mm},
                   {"width_mm", p.width_mm},
                   {"height_mm", p.height_mm},
                   {"centres_ct", {vec_json(p.centres[0]), vec_json(p.centres[1])}},
                   {"colour", vec_json(p.colour)}};
  const DrapeLayout& d = L.drape;
  j["drape"] = {{"edge", to_string(d.edge)},
                {"edge_z", d.edge_z},
                {"gap_mm", d.gap_mm},
                {"fold_amplitude_mm", d.fold_amplitude_mm},
                {"fold_wavelength_mm", d.fold_wavelength_mm},
                {"fold_phases", d.fold_phases},
                {"fold_angle_deg", d.fold_angle_deg},
                {"colour", vec_json(d.colour)}};
  const HeadrestLayout& h = L.headrest;
  j["headrest"] = {{"present", h.present},   {"gap_mm", h.gap_mm},       {"width_mm", h.width_mm},
                   {"depth_mm", h.depth_mm}, {"height_mm", h.height_mm}, {"centres_ct", {vec_json(h.centres[0]), vec_json(h.centres[1])}}};
  const HairLayout& hair = L.hair;
  j["hair"] = {{"eyebrows", hair.eyebrows},       {"moustache", hair.moustache},       {"beard", hair.beard},
               {"eyebrow_mm", hair.eyebrow_mm},   {"moustache_mm", hair.moustache_mm}, {"beard_mm", hair.beard_mm},
               {"colour", vec_json(hair.colour)}, {"noise_gain", hair.noise_gain},     {"dropout", hair.dropout}};
  const CapLayout& cap = L.cap;
  j["cap"] = {{"present", cap.present}, {"thickness_mm", cap.thickness_mm}, {"edge_mm", cap.edge_mm},
              {"fold_mm", cap.fold_mm}, {"fold_phases", cap.fold_phases},   {"colour", vec_json(cap.colour)}};
  const NoiseTexture& n = L.noise_texture;
  j["noise_texture"] = {{"amplitude", n.amplitude}, {"wavelength_px", n.wavelength_px}, {"angle_deg", n.angle_deg}, {"phase", n.phase}};
  return j;
}

int run_simulate(SimulateArgs& a) {
  // A used folder keeps none of its old frames or truth, even when this run fails: --frames
  // would fuse old frames with new ones, and an old truth would score the wrong capture.
  make_output_folder(a.out, "--out");
  remove_output((std::filesystem::path(a.out) / "ground_truth.json").string());
  if (a.bag.empty()) clear_capture(a.out);
  a.options.tube_side = parse_tube_side(a.tube_side, "--tube-side");
  a.options.tube_from = parse_tube_from(a.tube_from, "--tube-from");
  a.options.drape = parse_drape_edge(a.drape, "--drape");
  auto colour = [](const std::vector<double>& v, Vec3& out) {
    if (v.size() == 3) out = Vec3(v[0], v[1], v[2]);
  };
  colour(a.tape_colour, a.options.tape_colour);
  colour(a.pad_colour, a.options.pad_colour);
  colour(a.drape_colour, a.options.drape_colour);
  colour(a.hair_colour, a.options.hair_colour);
  colour(a.cap_colour, a.options.cap_colour);
  colour(a.skin_colour, a.options.skin_colour);
  a.options.light = parse_light(a.light, "--light");
  const auto t0 = std::chrono::steady_clock::now();
  validate(a.options);
  const MotionSpec motion = parse_motion_spec(a.motion);
  if (motion.swap_frame >= 0 && a.swap_ct.empty())
    throw InputError("--motion swap=" + std::to_string(motion.swap_frame) + " needs --swap-ct (the other head)");
  if (motion.swap_frame < 0 && !a.swap_ct.empty()) throw InputError("--swap-ct needs swap=FRAME in --motion");
  Mesh skin;
  nlohmann::json skin_json;
  if (a.flat_target) {
    skin = flat_target_mesh();
  } else {
    if (a.ct.empty()) throw InputError("--ct is required (or --flat-target)");
    skin = read_skin(a.ct, &skin_json);
  }
  Mesh other;
  nlohmann::json other_json;
  if (motion.swap_frame >= 0) other = read_skin(a.swap_ct, &other_json);
  progress("simulate", "rendering " + std::to_string(a.options.frames) + " frame(s)");
  Simulation sim;
  nlohmann::json motion_frames;
  if (!a.motion.empty()) {
    motion_frames = simulate_motion(a, skin, motion.swap_frame >= 0 ? &other : nullptr, motion, sim);
  } else {
    sim = a.bag.empty() ? simulate(skin, a.options) : write_simulated_bag(a.bag, skin, a.options, a.bag_options);
    if (a.bag.empty())
      for (int f = 0; f < static_cast<int>(sim.frames.size()); ++f) write_capture(a.out, sim.frames[f], f);
  }
  std::filesystem::create_directories(a.out);  // for ground_truth.json when the frames are in the bag

  const SimulateOptions& o = a.options;
  const PinholeCamera& cam = sim.scene.camera;
  const Lighting light = lighting(o);
  nlohmann::json j;
  j["ct_to_camera"] = rigid_json(sim.scene.pose.ct_to_camera);
  j["ct_to_camera_note"] = "4x4 row-major: CT LPS mm -> colour camera mm (x right, y down, z forward)";
  j["source"] = a.flat_target ? "flat target" : a.ct;
  j["parameters"] = {{"yaw_deg", o.yaw_deg},
                     {"pitch_deg", o.pitch_deg},
                     {"roll_deg", o.roll_deg},
                     {"distance_mm", o.distance_mm},
                     {"seed", o.seed},
                     {"depth_scale", o.depth_scale},
                     {"noise", o.noise},
                     {"width", o.width},
                     {"height", o.height},
                     {"fx", cam.fx},
                     {"fy", cam.fy},
                     {"cx", cam.cx},
                     {"cy", cam.cy},
                     {"tube", o.tube},
                     {"tube_side", to_string(o.tube_side)},
                     {"tube_from", to_string(o.tube_from)},
                     {"pilot_line", o.pilot_line},
                     {"tube_wrap", o.tube_wrap},
                     {"tube_bend_deg", o.tube_bend_deg},
                     {"tube_diameter_mm", o.tube_diameter_mm},
                     {"tape", o.tape},
                     {"eye_pads", o.eye_pads},
                     {"drape", to_string(o.drape)},
                     {"headrest", o.headrest},
                     {"noise_texture", o.noise_texture},
                     {"depth_bias_pct", o.depth_bias_pct},
                     {"depth_ring_pct", o.depth_ring_pct},
                     {"frames", o.frames},
                     {"static_noise_share", o.static_noise_share},
                     {"flat_target", a.flat_target},
                     {"dropout", o.dropout},
                     {"skin_offset_mm", o.skin_offset_mm},
                     {"skin_deform_mm", o.skin_deform_mm},
                     {"skin_deform_wavelength_mm", o.skin_deform_wavelength_mm},
                     {"subpixel", o.subpixel},
                     {"baseline_mm", o.baseline_mm},
                     {"depth_focal_px", o.depth_focal_px},
                     {"depth_mode", depth_mode_text(o.depth_mode)},
                     {"depth_mode_focal_px", simulated_depth_focal_px(o)},
                     {"disparity_shift_px", o.depth_mode.disparity_shift_px},
                     {"min_z_mm", simulated_min_z_mm(o)},
                     {"stereo_window_px", o.stereo_window_px},
                     {"grazing_invalid_deg", o.grazing_invalid_deg},
                     {"grazing_noise_cap", o.grazing_noise_cap},
                     {"halo_px", o.halo_px},
                     {"edge_mixing", o.edge_mixing},
                     {"edge_band_px", o.edge_band_px},
                     {"background_gap_mm", o.background_gap_mm},
                     {"color_noise_dn", o.color_noise_dn},
                     {"skin_colour", vec_json(o.skin_colour)},
                     {"light", to_string(o.light)},
                     {"light_position_mm", vec_json(light.position_mm)},
                     {"ambient", light.ambient},
                     {"haze", o.haze},
                     {"ointment", o.ointment}};
  j["occluders"] = occluders_json(sim.scene.occluders);
  j["head_centre_ct"] = vec_json(sim.scene.pose.head_centre_ct);
  j["nearest_point_ct"] = vec_json(sim.scene.pose.nearest_ct);
  j["background_z_mm"] = sim.scene.background_z_mm;
  j["depth_rms_at_distance_mm"] = d415_depth_rms_mm(o.distance_mm, o);
  if (!skin_json.is_null()) j["skin"] = skin_json;
  if (!motion_frames.is_null()) {  // simulate --motion: the truth per frame; ct_to_camera above is frame 0's
    j["ct_to_camera"] = motion_frames[0]["ct_to_camera"];
    j["frames"] = motion_frames;
    j["motion"] = {{"spec", a.motion},
                   {"fps", motion.fps},
                   {"drift_mm_per_s", motion.drift_mm_per_s},
                   {"drift_deg_per_s", motion.drift_deg_per_s},
                   {"breathing_mm", motion.breathing_mm},
                   {"breathing_hz", motion.breathing_hz},
                   {"jumps", jumps_json(motion)},
                   {"swap_frame", motion.swap_frame},
                   {"swap_ct", a.swap_ct}};
    if (!other_json.is_null()) j["swap_skin"] = other_json;
  }
  if (!a.bag.empty()) {  // the truth is the colour camera's; the depth imager sits at depth_to_color^-1
    const Mat4 d2c = a.bag_options.depth_to_color.matrix();
    j["bag"] = {{"path", a.bag},
                {"depth_width", o.depth_mode.width},
                {"depth_height", o.depth_mode.height},
                {"depth_fx", simulated_depth_camera(a.options, a.bag_options).fx},
                {"depth_to_color_mm",
                 {{d2c(0, 0), d2c(0, 1), d2c(0, 2), d2c(0, 3)},
                  {d2c(1, 0), d2c(1, 1), d2c(1, 2), d2c(1, 3)},
                  {d2c(2, 0), d2c(2, 1), d2c(2, 2), d2c(2, 3)},
                  {0.0, 0.0, 0.0, 1.0}}}};
  }
  const std::string gt = (std::filesystem::path(a.out) / "ground_truth.json").string();
  write_text_atomically(gt, j.dump(2) + "\n");
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  progress("simulate", "wrote " + a.out + " (" + std::to_string(o.frames) + " frame(s), " + fixed(secs, 1) + " s)");
  return 0;
}

}  // namespace

void add_simulate(CLI::App& app, Runner& run) {
  auto args = std::make_shared<SimulateArgs>();
  auto* cmd = app.add_subcommand("simulate", "Simulate a RealSense D415 capture of the CT's face, with the true ct_to_camera");
  SimulateOptions& o = args->options;
  cmd->add_option("--ct", args->ct, "CT: DICOM folder or .nrrd/.nii/.mha file");
  cmd->add_option("--out", args->out, "Capture folder to write (camera_intrinsic.json, color/, depth/, ground_truth.json)")->required();
  cmd->add_option("--yaw", o.yaw_deg, "Head turn about its superior axis, deg (+ = nose to the image right)")->capture_default_str();
  cmd->add_option("--pitch", o.pitch_deg, "Head nod about the left-right axis, deg (+ = nose down in the image)")->capture_default_str();
  cmd->add_option("--roll", o.roll_deg, "Head tilt about the view axis, deg (+ = top of head to the image right)")->capture_default_str();
  cmd->add_option("--distance", o.distance_mm, "Camera z of the nearest skin point (nose tip when frontal), mm")->capture_default_str();
  cmd->add_option("--seed", o.seed, "Noise seed")->capture_default_str();
  cmd->add_option("--depth-scale", o.depth_scale, "Metres per depth unit")->capture_default_str();
  cmd->add_option("--noise", o.noise, "Depth noise factor K (sigma = K z^2 s / (f B)); 0 = noise-free")->capture_default_str();
  cmd->add_option("--width", o.width, "Colour/depth width, px")->capture_default_str();
  cmd->add_option("--height", o.height, "Colour/depth height, px")->capture_default_str();
  cmd->add_option("--fx", o.fx, "Focal length x, px (default: D415 colour camera at this size)");
  cmd->add_option("--fy", o.fy, "Focal length y, px (default: D415 colour camera at this size)");
  cmd->add_flag("--tube", o.tube, "Add an endotracheal tube (from the lips unless --tube-from), bending away, with its connector and hose");
  cmd->add_option("--tube-side", args->tube_side, "Where the tube bends: chest, left or right (the patient's), or up (from a nostril)")
      ->capture_default_str();
  cmd->add_option("--tube-from", args->tube_from, "Where the tube leaves the face: lips, corner (of the mouth) or nostril")
      ->capture_default_str();
  cmd->add_flag("--pilot-line", o.pilot_line, "Add the cuff's pilot line and balloon hanging from the tube");
  cmd->add_flag("--tube-wrap", o.tube_wrap, "Add tape wrapped around the tube where it leaves the face");
  cmd->add_option(
         "--tube-bend", o.tube_bend_deg,
         "Tube angle off the anterior axis beyond the bend, deg (0 = drawn in 30..70; from a nostril: off the face's plane, 5..20)")
      ->capture_default_str();
  cmd->add_option("--tube-diameter", o.tube_diameter_mm, "Tube outer diameter, mm (0 = drawn in 9..12; from a nostril 8..9.6)")
      ->capture_default_str();
  cmd->add_flag("--tape", o.tape, "Add a tape strip across the upper lip and cheeks");
  cmd->add_flag("--eye-pads", o.eye_pads, "Add gauze pads over the closed eyes");
  cmd->add_option("--drape", args->drape, "A drape over the face below the chin or the nose tip: none, chin or nose")
      ->capture_default_str();
  cmd->add_option("--tape-colour", args->tape_colour, "Tape colour R,G,B (0-255; default drawn white or beige)")
      ->expected(3)
      ->delimiter(',');
  cmd->add_option("--pad-colour", args->pad_colour, "Eye pad colour R,G,B (0-255; default white gauze)")->expected(3)->delimiter(',');
  cmd->add_option("--drape-colour", args->drape_colour, "Drape colour R,G,B (0-255; default surgical blue)")->expected(3)->delimiter(',');
  cmd->add_flag("--headrest", o.headrest, "Add headrest / pin-clamp bars at the sides of the head");
  cmd->add_flag("--eyebrows", o.eyebrows, "Add eyebrows standing 1..3 mm (drawn) proud of the skin");
  cmd->add_flag("--moustache", o.moustache, "Add a moustache 3..8 mm (drawn) proud of the upper lip");
  cmd->add_flag("--beard", o.beard, "Add a beard 5..20 mm (drawn) proud of the chin and lower cheeks");
  cmd->add_option("--beard-mm", o.beard_mm, "The beard's thickness, mm (0 = drawn in 5..20)")->capture_default_str();
  cmd->add_option("--hair-colour", args->hair_colour, "Hair colour R,G,B (0-255; default drawn dark brown, black or grey)")
      ->expected(3)
      ->delimiter(',');
  cmd->add_flag("--cap", o.cap, "Add a surgical cap over the forehead above the brows");
  cmd->add_option("--cap-colour", args->cap_colour, "Cap colour R,G,B (0-255; default drawn blue or green)")->expected(3)->delimiter(',');
  cmd->add_flag("--ointment", o.ointment, "Shiny ointment on the closed eyes and the lips (depth holes and outliers, highlights)");
  cmd->add_option("--skin-colour", args->skin_colour, "Skin albedo R,G,B (0-255; default 224,172,140)")->expected(3)->delimiter(',');
  cmd->add_option("--light", args->light,
                  "The lamp: camera (60 mm above the lens), overhead, side (OR lamps, shadows) or flat (no shading)")
      ->capture_default_str();
  cmd->add_option("--haze", o.haze, "Colour mixed this far toward a grey veil (a sterile cover over the lens), 0..0.6")
      ->capture_default_str();
  cmd->add_option("--noise-texture", o.noise_texture, "The noise sigma varies smoothly across the image within 1 +- this (0..0.9)")
      ->capture_default_str();
  cmd->add_option("--depth-bias", o.depth_bias_pct,
                  "The unit's depth scale error, % of z (-10..10): depth x (1 + PCT/100), the truth unchanged")
      ->capture_default_str();
  cmd->add_option("--depth-ring", o.depth_ring_pct,
                  "A concentric depth error about the image centre, peak-to-peak % of z (0..10; docs/simulator.md)")
      ->capture_default_str();
  cmd->add_option("--frames", o.frames, "Frames of the same scene (same pose unless --motion)")->capture_default_str();
  cmd->add_option("--static-noise-share", o.static_noise_share,
                  "Share of the depth noise variance that repeats in every frame (0..1; the rest is new per frame)")
      ->capture_default_str();
  cmd->add_option("--motion", args->motion,
                  "Move the head over the frames: drift=MM_PER_S,DEG_PER_S;breathing=MM,HZ;jump=FRAME[,MM,DEG];swap=FRAME;fps=F "
                  "(docs/tracking.md)");
  cmd->add_option("--swap-ct", args->swap_ct, "With --motion swap=FRAME: the other head's CT/MR, seen from that frame on");
  cmd->add_option("--dropout", o.dropout, "Fraction of pixels randomly without depth")->capture_default_str();
  cmd->add_option("--stereo-window", o.stereo_window_px,
                  "Stereo matching window at the depth imagers' native 1280x720, px: the depth noise's correlation (FWHM)")
      ->capture_default_str();
  cmd->add_option("--skin-offset", o.skin_offset_mm, "The camera's skin lies this far outside the CT iso-surface, mm")
      ->capture_default_str();
  cmd->add_option("--skin-deform", o.skin_deform_mm, "RMS of a smooth random skin displacement (soft-tissue change), mm")
      ->capture_default_str();
  cmd->add_option("--skin-wavelength", o.skin_deform_wavelength_mm, "Wavelength of that displacement, mm")->capture_default_str();
  cmd->add_flag("--flat-target", args->flat_target, "Image a 600 mm flat target instead of a CT (noise measurements)");
  cmd->add_option("--bag", args->bag, "Write a RealSense .bag (unaligned depth, LZ4) instead of the folder; --out gets ground_truth.json")
      ->each([args, cmd](const std::string&) {
        // The bag's colour defaults to the D415's 1280x720 mode unless --width/--height say otherwise.
        if (!cmd->count("--width")) args->options.width = 1280;
        if (!cmd->count("--height")) args->options.height = 720;
      });
  cmd->add_option("--depth-mode", args->depth_mode, std::string("Depth mode: ") + kDepthModeHelp + "; its focal sets the noise and Min-Z")
      ->check([](const std::string& v) {
        DepthMode m;
        return parse_depth_mode(v.c_str(), m) ? std::string() : "expected WxH, 16..4096 px each, e.g. 848x480";
      })
      ->each([&o](const std::string& v) { parse_depth_mode(v.c_str(), o.depth_mode); });
  cmd->add_option("--depth-width", o.depth_mode.width, "Depth imager width, px (the depth mode's; bag: its stream)")->capture_default_str();
  cmd->add_option("--depth-height", o.depth_mode.height, "Depth imager height, px (the depth mode's; bag: its stream)")
      ->capture_default_str();
  cmd->add_option("--disparity-shift", o.depth_mode.disparity_shift_px, "D4 disparity shift, px: Min-Z = f B / (126 + shift)")
      ->capture_default_str();
  cmd->add_flag_function(
      "--no-min-z", [&o](int64_t) { o.clip_min_z = false; }, "Depth at any range: no Min-Z holes (the simulator before session 13)");
  cmd->add_option("--edge-mixing", o.edge_mixing,
                  "Share of the band at depth edges given a depth between the two surfaces, the rest holes (0..1; docs/simulator.md)")
      ->capture_default_str();
  cmd->add_option("--edge-band", o.edge_band_px, "That band's radius in the depth mode's pixels")->capture_default_str();
  cmd->add_flag_function(
      "--no-edge-mixing", [&o](int64_t) { o.edge_mixing = 0; }, "Edge bands all holes, halo_px wide (the simulator before session 14)");
  cmd->add_option("--depth-fx", args->bag_options.depth_fx,
                  "Bag: depth camera focal length, px (default: the depth mode's, 1004.7 px at 1280x720)");
  cmd->callback([&run, args] { run = [args] { return guarded("simulate", [args] { return run_simulate(*args); }); }; });
}

}  // namespace facereg::cli
