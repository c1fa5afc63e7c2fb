// facereg register: one capture against the CT -> registration.json (+ registered.ply and the
// Slicer files when ok, navigation_outputs.cpp; --igtl sends the result).
// Exit 0 ok, 3 refused (status "failed", no transform), 2 unusable input.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <future>
#include <nlohmann/json.hpp>
#include <optional>

#include "advice_json.hpp"
#include "commands.hpp"
#include "facereg/capture/depth_mode.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/output_file.hpp"
#include "facereg/core/rigid_json.hpp"
#include "facereg/pipeline/load_capture.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/report/report.hpp"
#include "facereg/skin/mesh_io.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"
#include "navigation_outputs.hpp"

namespace facereg::cli {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct RegisterArgs {
  std::string ct, ct_model, capture, out;
  int frame = 0;
  bool frame_given = false;  // --frame N: that frame alone
  int frames = 0;            // --frames N: exactly N; neither: the leading still frames (load_still_capture)
  NavigationArgs nav;
  bool no_report = false;
  std::string depth_mode;  // --depth-mode WxH: the mode a folder without "depth_focal_px" was recorded in
};

// The capture's depth mode (Capture::depth_focal_px: its noise, correlation and Min-Z) from
// --depth-mode when the capture does not say it; one that says another is refused, not overridden.
void apply_depth_mode(const RegisterArgs& a, LoadedCapture& loaded) {
  if (a.depth_mode.empty()) return;
  DepthMode mode;
  if (!parse_depth_mode(a.depth_mode.c_str(), mode)) throw InputError("--depth-mode: expected WxH, e.g. 848x480");
  const double focal = depth_mode_focal_px(mode);
  for (Capture* c : {&loaded.capture, &loaded.single}) {
    if (c->depth_focal_px > 0 && std::abs(c->depth_focal_px - focal) > 0.5)
      throw InputError("--depth-mode " + a.depth_mode + ": the capture says its depth was recorded at focal " +
                       std::to_string(c->depth_focal_px) + " px, not " + std::to_string(focal));
    c->depth_focal_px = focal;
  }
}

nlohmann::json vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json registration_json(const Registration& r, const CtModel& model, const RegisterArgs& a, const LoadedCapture& loaded) {
  nlohmann::json j;
  j["status"] = r.ok ? "ok" : "failed";
  if (!r.ok) {
    j["reason"] = r.reason;
    j["failed_stage"] = r.stage;
    if (!r.rule.empty()) j["failed_rule"] = r.rule;
  } else {
    j["ct_to_camera"] = rigid_json(r.ct_to_camera);
    j["ct_to_camera_note"] = "4x4 row-major: CT LPS mm -> colour camera mm (x right, y down, z forward)";
  }
  const Evidence& e = r.evidence;
  j["metrics"] = {{"rmse_mm", e.inlier_rmse_mm},
                  {"inlier_fraction", e.inlier_fraction},
                  {"overlap", e.overlap},
                  // Of the CT face points the overlap tests: hidden behind what the capture left out
                  // as not skin (not tested), and the share where the camera sees past the fitted skin.
                  {"overlap_hidden_points", e.overlap_hidden},
                  {"free_space_fraction", e.free_space_fraction},
                  {"iterations", r.fine.iterations},
                  {"landmark_residual_mm", e.landmark_residual_mm},
                  {"landmark_residual_max_mm", e.landmark_residual_max_mm},
                  {"noise_ratio", e.noise_ratio},
                  {"tre_spread_mm", e.tre_spread_mm},
                  {"predicted_spread_mm", e.predicted_spread_mm},
                  {"precision_spread_mm", e.precision_spread_mm},  // predicted x misfit_factor (+) offset_spread: what `precision` tests
                  // A uniform skin offset's share: the worst probe's shift per mm of offset, and that
                  // times the offset's assumed standard deviation (VerdictThresholds::skin_offset_sd_mm).
                  {"offset_shift_per_mm", e.offset_shift_per_mm},
                  {"offset_spread_mm", e.offset_spread_mm},
                  {"misfit_factor", e.misfit_factor},
                  {"spread_ratio", e.spread_ratio},  // tre_spread / predicted_spread: what `tre_spread` tests beside the mm
                  {"cell_chi2", e.cell_chi2},
                  // The CT skin's per-axis scale (face frame u, v, w) the face matches, its standard
                  // errors, and the deviation `shape_scale` tests.
                  {"shape_scale", nlohmann::json::array({e.shape_scale.x(), e.shape_scale.y(), e.shape_scale.z()})},
                  {"shape_scale_se", nlohmann::json::array({e.shape_scale_se.x(), e.shape_scale_se.y(), e.shape_scale_se.z()})},
                  {"shape_scale_deviation", e.shape_scale_deviation},
                  {"expected_sigma_mm", e.expected_sigma_mm},
                  {"noise_scale", r.noise.scale},  // against the D415 datasheet, as used (docs/verdict.md)
                  {"noise_scale_measured", r.noise.measured_scale},
                  {"noise_fusion_factor", r.noise.fusion_factor()},
                  {"median_depth_mm", e.median_depth_mm},
                  {"face_points", e.face_points},
                  {"occluder_pixels", r.occluder_pixels},
                  {"not_skin_pixels", r.not_skin_pixels},  // face-region pixels left out by their colour (tape, pads, drape)
                  {"skin_colour_learned", r.skin_colour.valid},
                  {"correspondences", e.correspondences},
                  {"fine_converged", r.fine.converged},
                  {"fine_convergence", r.fine.convergence},
                  {"fine_final_max_distance_mm", r.fine.final_max_distance_mm},
                  {"fine_coarse_rotation_deg", e.fine_coarse_rotation_deg},
                  {"fine_coarse_translation_mm", e.fine_coarse_translation_mm},
                  {"cells", e.cells},
                  {"biased_cells", e.biased_cells},
                  {"max_cell_bias_mm", e.max_cell_bias_mm},
                  {"max_cell_bias_se", e.max_cell_bias_z},
                  {"coarse_rms_mm", r.coarse.rms_mm},
                  {"coarse_inliers", r.coarse.inlier_ids.size()},
                  {"coarse_pairs", r.coarse.ids.size()}};
  nlohmann::json ct_pts = nlohmann::json::array(), cam_pts = nlohmann::json::array();
  for (int id : r.coarse.ids) {
    ct_pts.push_back(vec(model.landmarks.points[id]));
    cam_pts.push_back(vec(r.camera_landmarks.landmarks.points[id]));
  }
  j["landmarks"] = {
      {"ids", r.coarse.ids},  {"inlier_ids", r.coarse.inlier_ids},      {"ct_lps_mm", ct_pts},
      {"camera_mm", cam_pts}, {"camera_path", r.camera_landmarks.path}, {"detector_score", r.camera_landmarks.detector_score}};
  if (r.camera_landmarks.path == "surface_search")
    j["surface_search"] = {{"yaw_deg", r.search.yaw_deg},
                           {"pitch_deg", r.search.pitch_deg},
                           {"roll_deg", r.search.roll_deg},
                           {"score", r.search.score},
                           {"runner_up_score", r.search.runner_up_score},
                           {"forehead_nose_seen", r.search.evidence},
                           {"runner_up_forehead_nose_seen", r.search.runner_up_evidence},
                           {"hypotheses", r.search.hypotheses}};
  j["capture"] = {{"path", a.capture},
                  {"kind", loaded.kind},
                  {"frame", loaded.first_frame},
                  {"frames_fused", loaded.frames_fused},
                  {"frames_available", loaded.frames_available},
                  {"fusion_stop", loaded.fusion_stop},  // requested, capture, default or motion
                  {"fusion_stop_detail", loaded.fusion_stop_detail},
                  {"depth_scale", loaded.capture.depth_scale}};
  if (!loaded.motion.empty()) {  // frames 1, 2, ... against frame 0 (StillnessCheck), the last the one that stopped a "motion"
    nlohmann::json m = nlohmann::json::array();
    for (const FrameMotion& f : loaded.motion)
      m.push_back({{"motion_rms_mm", f.motion_rms_mm}, {"noise_mm", f.noise_mm}, {"jumped_share", f.jumped_share}, {"still", f.still}});
    j["capture"]["frame_motion"] = m;
  }
  // The camera's depth scale as the face reads it against the CT's (docs/verdict.md, "The
  // camera's depth scale"): a reading the user can act on by correcting the capture's depth_scale.
  if (e.depth_scale_se > 0)
    j["depth_scale_reading"] = {
        {"scale", e.depth_scale},
        {"standard_error", e.depth_scale_se},
        {"error_percent", 100 * (e.depth_scale - 1)},
        {"skin_offset_mm", e.depth_scale_skin_offset_mm},
        {"face_range_mm", e.face_range_mm},
        {"target_shift_mm", e.depth_scale_shift_mm},
        {"target_shift_se_mm", e.depth_scale_shift_se_mm},
        {"corrected_capture_depth_scale", loaded.capture.depth_scale / e.depth_scale},
        {"note",
         "the face's size against the CT's (a skin offset fitted beside it): a depth scale error e of the camera reads 1 + e and "
         "moves every target by about e x face_range_mm along the line of sight. The verdict refuses a reading beyond 4 standard "
         "errors that moves the targets > 1 mm; a reading within its noise does not prove the camera right (target_shift_se_mm "
         "is 0.5-2 mm at 450-700 mm at the datasheet noise, to ~5 mm at 2x): calibrate the camera's depth (docs/verdict.md). "
         "corrected_capture_depth_scale is the capture's depth_scale divided by the reading"}};
  if (r.advice.computed) j["advice"] = advice_json(r.advice);
  j["ct"] = a.ct_model.empty() ? a.ct : a.ct_model;
  j["model"] = {{"modality", model.modality}, {"skin_level", model.iso_hu}, {"model_sigma_mm", model.model_sigma_mm}};
  return j;
}

namespace fs = std::filesystem;

// What a run writes into --out besides the Slicer files (navigation_outputs.hpp).
constexpr const char* kRegisterFiles[] = {"registration.json", "report.html", "registered.ply"};

// Before anything can fail: no earlier run's result may stay beside this run's.
void clear_register_outputs(const std::string& out) {
  for (const char* name : kRegisterFiles) remove_output((fs::path(out) / name).string());
  clear_navigation_outputs(out);
}

// A refusal before there is a registration (the CT model cannot be made): registration.json
// still says so, as for every exit 3.
void write_early_refusal(const RegisterArgs& a, const std::string& json_path, const std::string& reason) {
  const nlohmann::json j = {{"status", "failed"},
                            {"reason", reason},
                            {"failed_stage", "ct_model"},
                            {"failed_rule", "ct_face"},
                            {"capture", {{"path", a.capture}}},
                            {"ct", a.ct_model.empty() ? a.ct : a.ct_model}};
  write_text_atomically(json_path, j.dump(2) + "\n");
}

// Writes `write`'s files or none: on failure every output of this run is removed again, so a
// half set (a transform file without its registration.json) never stays.
void write_all_or_none(const std::string& out, const std::function<void()>& write) {
  try {
    write();
  } catch (const InputError&) {
    try {
      clear_register_outputs(out);
    } catch (const InputError&) {  // the first failure is the one to report
    }
    throw;
  }
}

int run_register(const RegisterArgs& a) {
  const auto t0 = Clock::now();
  make_output_folder(a.out, "--out");
  clear_register_outputs(a.out);
  const std::string json_path = (fs::path(a.out) / "registration.json").string();
  auto t = Clock::now();
  // --frames N fuses the first N frames; --frame N reads that one (folder or .bag alike); neither:
  // the recording's leading still frames, up to kDefaultStillFrames (a moved head is not fused).
  LoadedCapture loaded =
      a.frame_given || a.frames > 0 ? load_capture(a.capture, a.frames > 0 ? 0 : a.frame, a.frames) : load_still_capture(a.capture);
  apply_depth_mode(a, loaded);
  const Capture& cap = loaded.capture;
  const int n = loaded.frames_fused;
  const double capture_s = since(t);
  // The 95 MB landmark model loads while the CT model is read; a capture that cannot be read
  // is reported before (a pending load would hold up the exit by a second).
  auto detector_future = std::async(std::launch::async, [] { return std::make_unique<FaceDetector>(); });

  t = Clock::now();
  CtModel model;
  std::unique_ptr<FaceDetector> detector;
  std::optional<Volume> ct_volume;  // for the report's slices
  double ct_read_s = 0, skin_s = 0, ct_face_s = 0;
  try {
    if (!a.ct_model.empty()) {
      model = naming(a.ct_model, [&] { return load_ct_model(a.ct_model); });
      if (!a.no_report) ct_volume = model_ct_volume(a.ct_model);
      detector = detector_future.get();
    } else {
      progress("register", "preparing the CT " + a.ct);
      VolumeReadInfo read_info;
      const Volume& ct = ct_volume.emplace(read_volume(a.ct, {}, &read_info));
      ct_read_s = since(t);
      auto ts = Clock::now();
      SkinInfo skin_info;
      Mesh skin = naming(a.ct, [&] { return extract_skin(ct, {}, &skin_info); });
      skin_s = since(ts);
      detector = detector_future.get();
      model = naming(a.ct, [&] { return ct_model_from_skin(std::move(skin), skin_info, ct, read_info, *detector); });
      ct_face_s = model.timing.face_s;
    }
  } catch (const Refusal& e) {
    write_early_refusal(a, json_path, e.what());
    throw Refusal(std::string(e.what()) + " (" + json_path + ")");
  }
  const double ct_s = since(t);

  const RegisterOptions ro;
  const Registration r = register_fused(model, cap, n, loaded.single, *detector, ro);

  nlohmann::json j = registration_json(r, model, a, loaded);
  add_report_fields(j, r, model, ro.verdict);
  j["timing_s"] = {{"read_capture", capture_s},
                   {"ct_model", ct_s},
                   {"ct_read", ct_read_s},
                   {"ct_skin", skin_s},
                   {"ct_face", ct_face_s},
                   {"ct_target", model.timing.target_s},
                   {"landmarks", r.timing.landmarks_s},
                   {"occluders", r.timing.occluders_s},
                   {"noise", r.timing.noise_s},
                   {"coarse", r.timing.coarse_s},
                   {"search", r.timing.search_s},
                   {"crop", r.timing.crop_s},
                   {"fine", r.timing.fine_s},
                   {"verdict", r.timing.verdict_s},
                   {"registration", r.timing.total_s},
                   {"total", since(t0)}};
  // registration.json goes last: once it is there, the files it speaks for are complete.
  write_all_or_none(a.out, [&] {
    if (r.ok) {
      Mesh cloud;
      const Rigid cam_to_ct = r.ct_to_camera.inverse();
      for (const auto& p : r.face_points) cloud.vertices.push_back((cam_to_ct * p).cast<float>());
      write_atomically((fs::path(a.out) / "registered.ply").string(), [&](const std::string& temporary) { write_ply(cloud, temporary); });
      write_navigation_outputs(r, a.out);
    }
    if (!a.no_report)
      write_report((fs::path(a.out) / "report.html").string(), j, {&model.skin, model.landmarks, ct_volume ? &*ct_volume : nullptr, &cap});
    write_text_atomically(json_path, j.dump(2) + "\n");
  });
  if (!r.ok) {
    send_to_navigation(a.nav, r, json_path + " written (status failed)");
    throw Refusal(a.capture + ": " + r.reason + " (" + json_path + ")");
  }
  // The jackknife spread is the capture's own estimate of how far points inside the head may be off.
  std::printf(
      "status ok (%s): rmse %.3f mm (expected noise %.3f mm), inliers %.1f %%, overlap %.1f %%, %d iterations, "
      "TRE spread %.2f mm (jackknife SE inside the head), %.3f s\n",
      r.camera_landmarks.path.c_str(), r.evidence.inlier_rmse_mm, r.evidence.expected_sigma_mm, 100 * r.evidence.inlier_fraction,
      100 * r.evidence.overlap, r.fine.iterations, r.evidence.tre_spread_mm, since(t0));
  std::fflush(stdout);  // the summary stays on stdout even when the send below fails
  send_to_navigation(a.nav, r, "results written to " + a.out);
  return 0;
}

}  // namespace

void add_register(CLI::App& app, Runner& run) {
  auto args = std::make_shared<RegisterArgs>();
  auto* cmd = app.add_subcommand("register", "Register a capture to the CT: registration.json (+ registered.ply), exit 3 when refused");
  auto* ct = cmd->add_option("--ct", args->ct, "CT: DICOM folder or .nii/.nii.gz/.nrrd/.nhdr/.mha/.mhd");
  auto* model = cmd->add_option("--ct-model", args->ct_model, "Output folder of facereg ct-face (skin.ply, ct_face.json) instead of --ct");
  ct->excludes(model);
  cmd->add_option("--capture", args->capture, "Capture folder (camera_intrinsic.json, color/, depth/) or RealSense .bag recording")
      ->required();
  cmd->add_option("--out", args->out, "Output folder")->required();
  auto* frame = cmd->add_option("--frame", args->frame, "Register this frame alone (0-based)")->check(kFrameIndex);
  auto* frames = cmd->add_option("--frames", args->frames,
                                 "Fuse exactly the first N frames (per-pixel mean depth); default: the leading still frames, up to " +
                                     std::to_string(kDefaultStillFrames))
                     ->check(kFrameCount);
  frame->excludes(frames);
  cmd->add_option("--depth-mode", args->depth_mode,
                  std::string("The depth mode the capture was recorded in, when it does not say (a .bag and a simulated folder do): ") +
                      kDepthModeHelp + ". Its Min-Z floors the advised distance; unknown: 400 mm");
  add_navigation_options(*cmd, args->nav);
  cmd->add_flag("--no-report", args->no_report, "Skip report.html (the HTML page of the result, see facereg report)");
  cmd->callback([&run, args, frame] {
    args->frame_given = frame->count() > 0;
    run = [args] {
      return guarded("register", [args] {
        if (args->ct.empty() && args->ct_model.empty()) throw InputError("one of --ct or --ct-model is required");
        return run_register(*args);
      });
    };
  });
}

}  // namespace facereg::cli
