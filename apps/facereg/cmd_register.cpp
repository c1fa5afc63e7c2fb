// facereg register: one capture against the CT -> registration.json (+ registered.ply when ok).
// Exit 0 ok, 3 refused (status "failed", no transform), 2 unusable input.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "facereg/core/error.hpp"
#include "facereg/face/ct_face.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/skin/mesh_io.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"

namespace facereg::cli {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct RegisterArgs {
  std::string ct, ct_model, capture, out;
  int frame = 0;
  int frames = 0;  // 0: --frame only
};

nlohmann::json vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json rigid_json(const Rigid& t) {
  nlohmann::json rows = nlohmann::json::array();
  const Mat4 m = t.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

nlohmann::json registration_json(const Registration& r, const CtModel& model, const RegisterArgs& a, const Capture& cap, int frames) {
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
                  {"iterations", r.fine.iterations},
                  {"landmark_residual_mm", e.landmark_residual_mm},
                  {"landmark_residual_max_mm", e.landmark_residual_max_mm},
                  {"noise_ratio", e.noise_ratio},
                  {"tre_spread_mm", e.tre_spread_mm},
                  {"cell_chi2", e.cell_chi2},
                  {"expected_sigma_mm", e.expected_sigma_mm},
                  {"median_depth_mm", e.median_depth_mm},
                  {"face_points", e.face_points},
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
                           {"score", r.search.score},
                           {"runner_up_score", r.search.runner_up_score},
                           {"hypotheses", r.search.hypotheses}};
  j["capture"] = {{"dir", a.capture}, {"frame", a.frame}, {"frames_fused", frames}, {"depth_scale", cap.depth_scale}};
  j["ct"] = a.ct_model.empty() ? a.ct : a.ct_model;
  j["model"] = {{"modality", model.modality}, {"skin_level", model.iso_hu}, {"model_sigma_mm", model.model_sigma_mm}};
  return j;
}

int run_register(const RegisterArgs& a) {
  const auto t0 = Clock::now();
  namespace fs = std::filesystem;
  // The 95 MB landmark model loads while the CT and the capture are read.
  auto detector_future = std::async(std::launch::async, [] { return std::make_unique<FaceDetector>(); });

  auto t = Clock::now();
  std::vector<Capture> frames;
  const int n = a.frames > 0 ? a.frames : 1;
  const int first = a.frames > 0 ? 0 : a.frame;
  if (a.frames > 0 && count_frames(a.capture) < a.frames)
    throw InputError(a.capture + ": --frames " + std::to_string(a.frames) + " but the capture holds " +
                     std::to_string(count_frames(a.capture)));
  for (int f = first; f < first + n; ++f) frames.push_back(read_capture(a.capture, f));
  const Capture cap = fuse_frames(frames);
  const double capture_s = since(t);

  t = Clock::now();
  CtModel model;
  std::unique_ptr<FaceDetector> detector;
  double ct_read_s = 0, skin_s = 0, ct_face_s = 0;
  if (!a.ct_model.empty()) {
    model = load_ct_model(a.ct_model);
    detector = detector_future.get();
  } else {
    progress("register", "preparing the CT " + a.ct);
    VolumeReadInfo read_info;
    const Volume ct = read_volume(a.ct, {}, &read_info);
    ct_read_s = since(t);
    auto ts = Clock::now();
    SkinInfo skin_info;
    Mesh skin = extract_skin(ct, {}, &skin_info);
    skin_s = since(ts);
    detector = detector_future.get();
    ts = Clock::now();
    CtFace face = find_ct_face(skin, *detector);
    drop_landmarks_at_field_edge(face.landmarks, ct);
    ct_face_s = since(ts);
    model = make_ct_model(std::move(skin), face.landmarks);
    set_volume_facts(model, read_info, skin_info);
  }
  const double ct_s = since(t);

  RegisterOptions ro;
  ro.frames = n;
  const Registration r = register_capture(model, cap, *detector, ro);

  fs::create_directories(a.out);
  nlohmann::json j = registration_json(r, model, a, cap, n);
  j["timing_s"] = {{"read_capture", capture_s},
                   {"ct_model", ct_s},
                   {"ct_read", ct_read_s},
                   {"ct_skin", skin_s},
                   {"ct_face", ct_face_s},
                   {"ct_target", model.timing.target_s},
                   {"landmarks", r.timing.landmarks_s},
                   {"coarse", r.timing.coarse_s},
                   {"crop", r.timing.crop_s},
                   {"fine", r.timing.fine_s},
                   {"verdict", r.timing.verdict_s},
                   {"registration", r.timing.total_s},
                   {"total", since(t0)}};
  const std::string json_path = (fs::path(a.out) / "registration.json").string();
  std::ofstream out(json_path);
  out << j.dump(2) << "\n";
  if (!out) throw InputError(json_path + ": cannot write");
  if (!r.ok) {
    fs::remove(fs::path(a.out) / "registered.ply");  // no stale result beside a refusal
    throw Refusal(r.reason + " (" + json_path + ")");
  }
  Mesh cloud;
  const Rigid cam_to_ct = r.ct_to_camera.inverse();
  for (const auto& p : r.face_points) cloud.vertices.push_back((cam_to_ct * p).cast<float>());
  write_ply(cloud, (fs::path(a.out) / "registered.ply").string());
  // The jackknife spread is the capture's own estimate of how far points inside the head may be off.
  std::printf(
      "status ok (%s): rmse %.3f mm (expected noise %.3f mm), inliers %.1f %%, overlap %.1f %%, %d iterations, "
      "TRE spread %.2f mm (jackknife SE inside the head), %.3f s\n",
      r.camera_landmarks.path.c_str(), r.evidence.inlier_rmse_mm, r.evidence.expected_sigma_mm, 100 * r.evidence.inlier_fraction,
      100 * r.evidence.overlap, r.fine.iterations, r.evidence.tre_spread_mm, since(t0));
  return 0;
}

}  // namespace

void add_register(CLI::App& app, Runner& run) {
  auto args = std::make_shared<RegisterArgs>();
  auto* cmd = app.add_subcommand("register", "Register a capture to the CT: registration.json (+ registered.ply), exit 3 when refused");
  auto* ct = cmd->add_option("--ct", args->ct, "CT: DICOM folder or .nii/.nii.gz/.nrrd/.nhdr/.mha/.mhd");
  auto* model = cmd->add_option("--ct-model", args->ct_model, "Output folder of facereg ct-face (skin.ply, ct_face.json) instead of --ct");
  ct->excludes(model);
  cmd->add_option("--capture", args->capture, "Capture folder (camera_intrinsic.json, color/, depth/)")->required();
  cmd->add_option("--out", args->out, "Output folder")->required();
  auto* frame = cmd->add_option("--frame", args->frame, "Frame to register (0-based)")->check(CLI::NonNegativeNumber);
  auto* frames = cmd->add_option("--frames", args->frames, "Fuse the first N frames (per-pixel median depth)")->check(CLI::PositiveNumber);
  frame->excludes(frames);
  cmd->callback([&run, args] {
    run = [args] {
      return guarded("register", [args] {
        if (args->ct.empty() && args->ct_model.empty()) throw InputError("one of --ct or --ct-model is required");
        return run_register(*args);
      });
    };
  });
}

}  // namespace facereg::cli
