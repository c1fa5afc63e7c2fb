// facereg simulate: what a RealSense D415 would capture of the CT's patient, with the truth.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "facereg/capture/capture.hpp"
#include "facereg/core/error.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"

namespace facereg::cli {
namespace {

struct SimulateArgs {
  std::string ct;
  std::string out;
  bool flat_target = false;
  SimulateOptions options;
};

nlohmann::json rigid_json(const Rigid& t) {
  nlohmann::json rows = nlohmann::json::array();
  const Mat4 m = t.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

nlohmann::json vec_json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

int run_simulate(const SimulateArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  validate(a.options);
  Mesh skin;
  nlohmann::json skin_json;
  if (a.flat_target) {
    skin = flat_target_mesh();
  } else {
    if (a.ct.empty()) throw InputError("--ct is required (or --flat-target)");
    progress("simulate", "reading " + a.ct);
    VolumeReadInfo vinfo;
    const Volume volume = read_volume(a.ct, {}, &vinfo);
    progress("simulate", "extracting the skin");
    SkinInfo sinfo;
    skin = extract_skin(volume, {}, &sinfo);
    skin_json = {{"level", sinfo.iso_hu},
                 {"units", sinfo.hounsfield ? "HU" : "volume units (not HU)"},
                 {"modality", head_modality(vinfo.modality, sinfo)},
                 {"vertices", sinfo.vertices},
                 {"triangles", sinfo.triangles}};
  }
  progress("simulate", "rendering " + std::to_string(a.options.frames) + " frame(s)");
  const Simulation sim = simulate(skin, a.options);
  for (int f = 0; f < static_cast<int>(sim.frames.size()); ++f) write_capture(a.out, sim.frames[f], f);

  const SimulateOptions& o = a.options;
  const PinholeCamera& cam = sim.scene.camera;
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
                     {"frames", o.frames},
                     {"flat_target", a.flat_target},
                     {"dropout", o.dropout},
                     {"skin_offset_mm", o.skin_offset_mm},
                     {"skin_deform_mm", o.skin_deform_mm},
                     {"skin_deform_wavelength_mm", o.skin_deform_wavelength_mm},
                     {"subpixel", o.subpixel},
                     {"baseline_mm", o.baseline_mm},
                     {"depth_focal_px", o.depth_focal_px},
                     {"stereo_window_px", o.stereo_window_px},
                     {"grazing_invalid_deg", o.grazing_invalid_deg},
                     {"grazing_noise_cap", o.grazing_noise_cap},
                     {"halo_px", o.halo_px},
                     {"background_gap_mm", o.background_gap_mm},
                     {"color_noise_dn", o.color_noise_dn}};
  j["head_centre_ct"] = vec_json(sim.scene.pose.head_centre_ct);
  j["nearest_point_ct"] = vec_json(sim.scene.pose.nearest_ct);
  j["background_z_mm"] = sim.scene.background_z_mm;
  j["depth_rms_at_distance_mm"] = d415_depth_rms_mm(o.distance_mm, o);
  if (!skin_json.is_null()) j["skin"] = skin_json;
  const std::string gt = (std::filesystem::path(a.out) / "ground_truth.json").string();
  std::ofstream out(gt);
  out << j.dump(2) << "\n";
  if (!out) throw InputError(gt + ": cannot write");
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  progress("simulate", "wrote " + a.out + " (" + std::to_string(o.frames) + " frame(s), " + std::to_string(secs).substr(0, 5) + " s)");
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
  cmd->add_flag("--tube", o.tube, "Add an intubation tube leaving the mouth toward the camera");
  cmd->add_option("--frames", o.frames, "Frames with independent noise, same pose")->capture_default_str();
  cmd->add_option("--dropout", o.dropout, "Fraction of pixels randomly without depth")->capture_default_str();
  cmd->add_option("--skin-offset", o.skin_offset_mm, "The camera's skin lies this far outside the CT iso-surface, mm")
      ->capture_default_str();
  cmd->add_option("--skin-deform", o.skin_deform_mm, "RMS of a smooth random skin displacement (soft-tissue change), mm")
      ->capture_default_str();
  cmd->add_option("--skin-wavelength", o.skin_deform_wavelength_mm, "Wavelength of that displacement, mm")->capture_default_str();
  cmd->add_flag("--flat-target", args->flat_target, "Image a 600 mm flat target instead of a CT (noise measurements)");
  cmd->callback([&run, args] { run = [args] { return guarded("simulate", [args] { return run_simulate(*args); }); }; });
}

}  // namespace facereg::cli
