#include "facereg/pipeline/register.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <future>
#include <utility>

#include "face_pixels.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/parallel.hpp"
#include "facereg/core/select.hpp"
#include "facereg/face/ct_face.hpp"
#include "facereg/pipeline/ct_face_json.hpp"
#include "facereg/pipeline/skin_crop.hpp"
#include "facereg/skin/mesh_io.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/verdict/fit_precision.hpp"
#include "facereg/volume/read_volume.hpp"

namespace facereg {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

CtModel make_ct_model(Mesh skin, const Landmarks3D& landmarks, const CtModelOptions& o) {
  const auto t = Clock::now();
  CtModel m;
  m.skin = std::move(skin);
  m.landmarks = landmarks;
  m.iso_hu = std::numeric_limits<double>::quiet_NaN();
  const auto frame = face_frame(landmarks);
  if (!frame) throw Refusal("the CT face landmarks lack an eye or the nose base (33): no face frame");
  m.region = face_region(*frame);
  const PointCloud samples = sample_surface(m.skin, o.sample_spacing_mm);
  PointCloud face;
  for (size_t i = 0; i < samples.size(); ++i)
    if (m.region.contains(samples.points[i], o.target_margin_mm)) {
      face.points.push_back(samples.points[i]);
      face.normals.push_back(samples.normals[i]);
    }
  if (face.size() < 1000) throw Refusal("the CT skin has only " + std::to_string(face.size()) + " points in the face region");
  m.target = make_fine_target(face);
  m.probes = interior_probe_points(m.skin);
  m.search_turns = prepare_surface_search_turns(m.target, m.region.frame);
  m.timing.target_s = since(t);
  return m;
}

void set_volume_facts(CtModel& m, const VolumeReadInfo& read, const SkinInfo& skin) {
  m.iso_hu = skin.iso_hu;
  m.modality = head_modality(read.modality, skin);
  m.model_sigma_mm = skin.model_sigma_mm;
}

CtModel ct_model_from_skin(Mesh skin, const SkinInfo& skin_info, const Volume& volume, const VolumeReadInfo& read,
                           const FaceDetector& detector, const CtModelOptions& o) {
  const auto t = Clock::now();
  CtFace face = find_ct_face(skin, detector);
  drop_landmarks_at_field_edge(face.landmarks, volume);
  const double face_s = since(t);
  CtModel m = make_ct_model(std::move(skin), face.landmarks, o);
  set_volume_facts(m, read, skin_info);
  m.timing.face_s = face_s;
  return m;
}

CtModel prepare_ct_model(const std::string& ct_path, const FaceDetector& detector, const CtModelOptions& o) {
  const auto t0 = Clock::now();
  auto t = Clock::now();
  VolumeReadInfo read_info;
  const Volume ct = read_volume(ct_path, {}, &read_info);
  const double read_s = since(t);
  t = Clock::now();
  SkinInfo info;
  Mesh skin = extract_skin(ct, {}, &info);
  const double skin_s = since(t);
  CtModel m = ct_model_from_skin(std::move(skin), info, ct, read_info, detector, o);
  m.timing.read_s = read_s;
  m.timing.skin_s = skin_s;
  m.timing.total_s = since(t0);
  return m;
}

CtModel load_ct_model(const std::string& dir, const CtModelOptions& o) {
  const auto t0 = Clock::now();
  namespace fs = std::filesystem;
  const std::string json_path = (fs::path(dir) / "ct_face.json").string();
  const CtFaceFile face = read_ct_face_json(json_path);
  Mesh skin = read_ply((fs::path(dir) / "skin.ply").string());
  if (skin.normals.size() != skin.vertices.size()) throw InputError((fs::path(dir) / "skin.ply").string() + ": no vertex normals");
  CtModel m = make_ct_model(std::move(skin), face.landmarks, o);
  if (face.has_level) m.iso_hu = face.iso_hu;
  if (face.has_model_sigma) m.model_sigma_mm = face.model_sigma_mm;
  if (!face.modality.empty()) m.modality = face.modality;
  if (!(m.model_sigma_mm > 0) || m.model_sigma_mm > 5) throw InputError(json_path + ": skin.model_sigma_mm must lie in (0, 5] mm");
  m.timing.total_s = since(t0);
  return m;
}

FaceCrop crop_face(const CtModel& model, const std::vector<Vec3>& points, const Rigid& ct_to_camera, size_t max_points,
                   const std::function<bool(const Vec3&)>& left_out) {
  const Rigid cam_to_ct = ct_to_camera.inverse();
  FaceCrop crop;
  for (const Vec3& p : points) {
    if (!model.region.contains(cam_to_ct * p)) continue;
    if (left_out && left_out(p))
      ++crop.left_out;
    else
      crop.points.push_back(p);
  }
  crop.pixels = crop.points.size();
  crop.points = evenly_spaced(crop.points, max_points);
  std::vector<double> z;
  z.reserve(crop.points.size());
  for (const auto& p : crop.points) z.push_back(p.z());
  crop.median_z_mm = median(std::move(z));
  return crop;
}

FineOptions fine_options_for(const FineOptions& base, const NoiseModel& noise, const std::vector<Vec3>& face) {
  std::vector<double> z;
  z.reserve(face.size());
  for (const Vec3& p : face) z.push_back(p.z());
  FineOptions fo = base;
  fo.noise_sigma_mm = noise.sigma_mm(median(std::move(z)));
  fo.point_sigma_mm = noise.point_sigma_function();
  return fo;
}

Capture fuse_frames(const std::vector<Capture>& frames) {
  if (frames.empty()) throw std::invalid_argument("fuse_frames: no frames");
  Capture out = frames.front();
  if (frames.size() == 1) return out;
  const size_t need = (frames.size() + 1) / 2;
  const double unit_mm = out.depth_scale * 1000.0;
  std::vector<double> fused(out.depth.data.size(), 0.0);
  std::vector<uint16_t> v;
  for (size_t p = 0; p < fused.size(); ++p) {
    v.clear();
    for (const auto& f : frames)
      if (f.depth.data[p]) v.push_back(f.depth.data[p]);
    if (v.size() < need) continue;
    // The mean of the depths near the median: the noise averages (and dithers the depth unit
    // away, docs/benchmarks.md "Several frames"); a pixel flickering onto another surface (a jump
    // beyond max(10 mm, 2 % of z), as at an edge) does not.
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    const double median_mm = v[v.size() / 2] * unit_mm, reach_mm = frame_depth_jump_mm(median_mm);
    double sum = 0;
    int kept = 0;
    for (const uint16_t d : v)
      if (std::abs(d * unit_mm - median_mm) <= reach_mm) sum += d * unit_mm, ++kept;
    if (kept >= static_cast<int>(need)) fused[p] = sum / kept;
  }
  // A finer depth unit keeps the mean's sub-unit precision: the finest of 1/8, 1/4, 1/2, 1 of the
  // frames' unit that still holds the farthest depth in 16 bits.
  const double farthest_mm = *std::max_element(fused.begin(), fused.end());
  int split = 8;
  while (split > 1 && farthest_mm / (unit_mm / split) > 65535.0) split /= 2;
  out.depth_scale /= split;
  const double out_unit_mm = unit_mm / split;
  for (size_t p = 0; p < fused.size(); ++p)
    out.depth.data[p] = fused[p] > 0 ? static_cast<uint16_t>(std::clamp(std::lround(fused[p] / out_unit_mm), 1L, 65535L)) : 0;
  return out;
}

namespace {

// Steps 3-5 from reg.coarse: the face crop, fine, the verdict. Sets ok, stage, reason and rule.
// `points`: depth_points(cap).
void crop_fine_verdict(const CtModel& model, const Capture& cap, const std::vector<Vec3>& points, const Image<uint8_t>& occluders,
                       const RegisterOptions& o, Registration& reg) {
  auto refuse = [&](const std::string& stage, const std::string& why) {
    reg.ok = false;
    reg.stage = stage;
    reg.reason = why;
  };
  // 3. Face points: every valid pixel whose coarse-mapped position lies in the CT face region,
  // but not what its colour shows is not skin (tape, eye pads, a drape), judged against the skin
  // colour of the forehead the coarse pose points at (skin_colour.hpp). Decided from the colour
  // alone, before fine: nothing that merely misfits the CT is left out.
  auto t = Clock::now();
  reg.skin_colour = forehead_skin_colour(model, cap, points, reg.coarse.ct_to_camera, o.skin_colour);
  Image<uint8_t> not_skin;
  const FaceCrop crop =
      crop_skin_face(model, cap, points, reg.coarse.ct_to_camera, reg.skin_colour, o.max_face_points, o.skin_colour, &not_skin);
  reg.not_skin_pixels = crop.left_out;
  const std::vector<Vec3>& face = reg.face_points = crop.points;
  reg.timing.crop_s += since(t);
  if (face.size() < o.verdict.min_face_points)
    return refuse("fine", "only " + std::to_string(face.size()) + " depth points in the face region (need " +
                              std::to_string(o.verdict.min_face_points) + ")");

  // 4. Fine.
  t = Clock::now();
  const FineOptions fo = fine_options_for(o.fine, reg.noise, face);
  reg.fine = fine_register(model.target, face, reg.coarse.ct_to_camera, fo);
  reg.timing.fine_s += since(t);

  // 5. Verdict.
  t = Clock::now();
  reg.evidence = gather_evidence(model.target, model.region, face, reg.fine, reg.coarse, model.landmarks, reg.camera_landmarks.landmarks,
                                 reg.noise, cap.camera, CameraView{&cap, &occluders, &not_skin});
  reg.evidence.pixels_per_point = crop.pixels_per_point();
  // The noise patch as wide as the capture's own correlation reads (depth_noise.hpp), not the
  // calibration's 7 px stereo window.
  const DepthNoiseEstimate& ne = reg.noise_estimate;
  if (ne.ok && ne.used_correlation_sigma_px > 0 && ne.assumed_correlation_sigma_px > 0)
    reg.evidence.noise_patch_scale = std::pow(ne.used_correlation_sigma_px / ne.assumed_correlation_sigma_px, 2);
  reg.stability = {};
  if (reg.fine.converged) {
    reg.stability = jackknife_stability(model.target, model.region.frame, face, reg.fine, fo, model.probes);
    reg.evidence.tre_spread_mm = reg.stability.tre_spread_mm;
    gather_fit_precision(model.target, model.region.frame, face, reg.fine, reg.noise, model.probes, o.verdict, reg.evidence);
    reg.stability.predicted_spread_mm = reg.evidence.predicted_spread_mm;
  }
  const Verdict v = decide(reg.evidence, o.verdict);
  reg.advice = CaptureAdvice{};
  if (reg.fine.converged) {
    FaceInFrame in_frame = face_in_frame(face, cap.camera, cap.depth_focal_px);
    const double per_patch = kept_points_per_patch(reg.evidence, o.verdict, PatchUse::kPoseSpread);
    in_frame.distance_exponent = spread_distance_exponent(model.target, face, reg.fine, reg.noise, per_patch, model.probes);
    reg.advice = advise_capture(reg.evidence, reg.noise, o.verdict, in_frame, o.advice);
    // A `precision` refusal is one capture's information limit at this pose: say how to capture
    // the face so that it passes; also when a rule the noise inflates alike refused it first.
    const bool given = !v.ok && reg.advice.computed && advice_applies(reg.evidence, o.verdict, o.advice);
    // The exponent is a secant read between k = 1 and 0.75 of the depth; advice that lands nearer
    // extrapolates it, and reads it again between 1 and there (at k = 0.61 the first secant put the
    // spread 7 % short of the fit's covariance re-weighed there: tests/test_advice.cpp).
    const double k = reg.advice.advised_depth_mm / reg.evidence.median_depth_mm;
    if (given && k > 0 && k < 0.75) {
      in_frame.distance_exponent = spread_distance_exponent(model.target, face, reg.fine, reg.noise, per_patch, model.probes, k);
      reg.advice = advise_capture(reg.evidence, reg.noise, o.verdict, in_frame, o.advice);
    }
    reg.advice.given = given;
    reg.advice.forehead_covered = reg.skin_colour.from_face;
  }
  reg.timing.verdict_s += since(t);
  reg.rule = v.rule;
  if (reg.advice.given) return refuse("verdict", refusal_with_advice(v, reg.advice));
  if (!v.ok) return refuse("verdict", v.reason);
  reg.ok = true;
  reg.stage.clear();
  reg.reason.clear();
  reg.ct_to_camera = reg.fine.ct_to_camera;
}

// The search fits no drape: as near as the face and broader than it, it is left out by the
// capture's skin colour, learned without a pose from the head's pixels in the skin locus
// (skin_colour.hpp). No skin colour learned (no colour, or too varied): every point.
SurfaceSearchResult search_capture(const CtModel& model, const Capture& cap, const std::vector<Vec3>& all, const RegisterOptions& o,
                                   const NoiseModel& noise, const std::atomic<int>* gate) {
  auto pixel = [&](const Vec3& p) { return nearest_pixel(cap.camera, p); };
  std::vector<Eigen::Vector2i> head;
  Eigen::AlignedBox2i head_box;
  const SurfaceSearchResult stopped{false, "cancelled"};
  // Gated (surface_search.hpp) step by step when it runs beside the depth path.
  if (!wait_for_gate(gate)) return stopped;
  for (const Vec3& p : head_points(all, o.search.head_depth_mm)) {
    head.push_back(pixel(p));
    head_box.extend(head.back());
  }
  if (!wait_for_gate(gate)) return stopped;
  const SkinColour colour = learn_skin_colour_in_locus(cap, head, o.skin_colour);
  if (!wait_for_gate(gate)) return stopped;
  const Image<uint8_t> not_skin = find_not_skin(cap, colour, o.skin_colour, &head_box);
  if (!wait_for_gate(gate)) return stopped;
  // Tape and pads lie on the skin (tape is 12-25 mm wide) and the search's ICP takes them for skin
  // within a millimetre: only what is not skin and lies over 12 mm from skin in the image is left
  // out -- a drape's expanse, not its rim.
  std::vector<double> z;
  z.reserve(all.size());
  for (const Vec3& p : all) z.push_back(p.z());
  const int radius_px = z.empty() ? 0 : static_cast<int>(12.0 * cap.camera.fx / median(std::move(z)));
  const Image<uint8_t> apart = apart_from_skin(not_skin, head, radius_px);
  if (!wait_for_gate(gate)) return stopped;
  std::vector<Vec3> skin;
  skin.reserve(all.size());
  for (const Vec3& p : all)
    if (!marked(apart, pixel(p))) skin.push_back(p);
  SurfaceSearchOptions so = o.search;
  so.noise_sigma_at = [&noise](double z) { return noise.sigma_mm(z); };
  so.gate = gate;
  so.turns = model.search_turns.get();
  return surface_search(model.target, model.region.frame, skin, so);
}

}  // namespace

DepthNoiseEstimate measure_capture_noise(const Capture& capture, const Image<uint8_t>& occluders, double head_front_z_mm) {
  DepthNoiseOptions o;
  if (std::isfinite(head_front_z_mm)) o.near_mm = head_front_z_mm;
  return estimate_depth_noise(capture, o, {}, occluders);
}

NoiseModel capture_noise_model(const Capture& capture, double model_sigma_mm, int frames, double frame_depth_unit_mm) {
  NoiseModel m;
  m.depth_unit_mm = capture.depth_scale * 1000.0;
  if (capture.depth_focal_px > 0) m.focal_px = capture.depth_focal_px;  // the recorded depth mode's: sigma ~ z^2 / f
  m.frames = std::max(1, frames);
  if (m.frames > 1) m.frame_depth_unit_mm = frame_depth_unit_mm;
  m.model_sigma_mm = model_sigma_mm;
  return m;
}

Registration register_capture(const CtModel& model, const Capture& cap, const FaceDetector& detector, const RegisterOptions& o) {
  const auto t0 = Clock::now();
  Registration reg;
  reg.noise = capture_noise_model(cap, model.model_sigma_mm, o.frames, o.frame_depth_unit_mm);
  // The surface search when started beside the depth path (step 1); its gate (SurfaceSearchOptions::gate).
  std::future<SurfaceSearchResult> early_search;
  std::atomic<int> search_gate{0};
  const int cores = default_workers();
  auto stop_search = [&] {  // not needed (any more): stopped and joined
    search_gate = -1;
    if (early_search.valid()) early_search.wait();
  };
  auto done = [&] {
    stop_search();  // its stop counted in the time
    reg.timing.total_s = since(t0);
    return reg;
  };

  // 0. Whatever stands off the face (a tube, its connector and hose) is no part of the face:
  // left out of the landmark detection's depth, the crop, the search and the noise estimate alike.
  auto t = Clock::now();
  const Image<uint8_t> occluders = find_occluders(cap, o.occluders);
  const std::vector<Vec3> points = depth_points(cap, &occluders);
  reg.occluder_pixels = static_cast<size_t>(std::count(occluders.data.begin(), occluders.data.end(), uint8_t{1}));
  reg.timing.occluders_s = since(t);

  // The capture's own depth noise (used from step 2 on) is measured on another core meanwhile
  // (step 1 is mostly one core's work), on the head the search reads: without the occluders'
  // pixels, within its band of the head's nearest broad front (head_front_z). A hose inside the
  // band, nearer than the face, read 3-6x the noise (docs/verdict.md, "The noise estimate on the
  // head"). A fusion's first frame alone is read on the same pixels, for the fusion factor.
  std::future<std::pair<DepthNoiseEstimate, DepthNoiseEstimate>> noise;
  if (o.measure_noise)
    noise = std::async(std::launch::async, [&cap, &reg, &o, &occluders, &points] {
      const auto t_noise = Clock::now();
      const double front = head_front_z(points);
      std::pair<DepthNoiseEstimate, DepthNoiseEstimate> e{measure_capture_noise(cap, occluders, front), o.frame_noise};
      if (o.frames > 1 && o.first_frame) e.second = measure_capture_noise(*o.first_frame, occluders, front);
      reg.timing.noise_s = since(t_noise);
      return e;
    });

  // The capture's own depth noise, not the datasheet's, weighs fine and sets the verdict's sigma
  // (and the search's inlier scale). Taken where first needed, so that its measurement overlaps
  // the landmark detection too, which does not use it.
  auto settle_noise = [&] {
    if (!noise.valid()) return;
    const auto [fused, frame] = noise.get();
    reg.noise_estimate = fused;
    reg.noise.set_measured(fused.coefficient, fused.median_depth_mm, o.frames > 1 && frame.ok ? frame.coefficient : 0.0);
  };
  if (o.given_pose) {
    settle_noise();
    reg.camera_landmarks.path = "given";
    reg.coarse.ok = true;
    reg.coarse.ct_to_camera = *o.given_pose;
    crop_fine_verdict(model, cap, points, occluders, o, reg);
    return done();
  }

  // 1. Camera landmarks. Once the colour frame has shown no face, the surface search (step 2')
  // starts beside the depth path's views: they rarely find a face where the colour frame did not
  // (a far-turned or intubated head), and the search takes the cores they leave idle (the calling
  // thread waiting for the depth mesh and first view; the serial parts of either), no more: the
  // depth path keeps its speed. Its result does not depend on when or on how many cores it ran; a
  // search no longer needed (the depth path's pose accepted) is stopped on leaving.
  double early_search_s = 0;
  std::function<void(int)> depth_work;
  if (o.surface_search)
    depth_work = [&](int busy) {
      search_gate = std::max(0, cores - busy);
      if (early_search.valid()) return;
      settle_noise();
      early_search = std::async(std::launch::async, [&, sigma = reg.noise] {
        const auto t_search = Clock::now();
        SurfaceSearchResult s = search_capture(model, cap, points, o, sigma, &search_gate);
        early_search_s = since(t_search);
        return s;
      });
    };
  // Leaving by an exception too: the search is stopped and joined before what it reads goes.
  struct JoinOnLeaving {
    decltype(stop_search)& stop;
    ~JoinOnLeaving() { stop(); }
  } join_search{stop_search};
  t = Clock::now();
  const auto lm = find_camera_landmarks(cap, detector, o.landmarks, &occluders, depth_work);
  reg.timing.landmarks_s = since(t);
  settle_noise();
  // The depth path's pose is judged on this thread, the search meanwhile on the other cores.
  search_gate = std::max(1, lm ? cores - 1 : cores);

  // 2. Coarse from the landmarks, then crop, fine, verdict.
  std::string first;  // why the landmark route gave no transform
  if (lm) {
    reg.camera_landmarks = *lm;
    t = Clock::now();
    reg.coarse = coarse_register(model.landmarks, lm->landmarks, o.coarse);
    reg.timing.coarse_s = since(t);
    if (reg.coarse.ok) {
      crop_fine_verdict(model, cap, points, occluders, o, reg);
      if (reg.ok) return done();
    } else {
      reg.stage = "coarse";
      reg.reason = reg.coarse.reason;
    }
    if (!o.surface_search) return done();
    first = "the landmark pose was refused (" + reg.reason + ")";
  } else {
    first = "no face found in the colour frame nor in the depth surface";
    if (!o.surface_search) {
      reg.stage = "landmarks";
      reg.reason = first;
      return done();
    }
  }

  // 2'. No landmarks, or their pose refused: the landmark-free surface search proposes one, and
  // the same crop, fine and verdict judge it. Landmark pairs play no part in this verdict.
  reg.camera_landmarks.path = "surface_search";
  reg.coarse = CoarseResult{};
  reg.fine = FineResult{};
  reg.evidence = Evidence{};
  reg.advice = CaptureAdvice{};
  reg.rule.clear();
  t = Clock::now();
  if (early_search.valid()) {
    search_gate = cores;
    reg.search = early_search.get();
    reg.timing.search_s = early_search_s;  // its own time, overlapped with the depth path's
  } else {
    reg.search = search_capture(model, cap, points, o, reg.noise, nullptr);
    reg.timing.search_s = since(t);
  }
  reg.timing.coarse_s += reg.timing.search_s;
  reg.coarse.ok = reg.search.ok;
  reg.coarse.reason = reg.search.reason;
  reg.coarse.ct_to_camera = reg.search.ct_to_camera;
  if (!reg.coarse.ok) {
    reg.stage = "coarse";
    reg.reason = first + "; the landmark-free surface search found no pose: " + reg.search.reason;
    return done();
  }
  crop_fine_verdict(model, cap, points, occluders, o, reg);
  if (!reg.ok) reg.reason = first + "; the landmark-free surface search proposed a pose, refused: " + reg.reason;
  return done();
}

Registration register_frames(const CtModel& model, const std::vector<Capture>& frames, const FaceDetector& detector,
                             RegisterOptions options) {
  const auto t0 = Clock::now();
  const Capture fused = fuse_frames(frames);
  Registration reg = register_fused(model, fused, static_cast<int>(frames.size()), frames.front(), detector, std::move(options));
  reg.timing.total_s = since(t0);
  return reg;
}

Registration register_fused(const CtModel& model, const Capture& fused, int frames, const Capture& first, const FaceDetector& detector,
                            RegisterOptions options) {
  const auto t0 = Clock::now();
  options.frames = frames;
  // What fusing removed is measured against one of the frames alone, not assumed (NoiseModel::set_measured).
  if (frames > 1) options.frame_depth_unit_mm = first.depth_scale * 1000.0;
  if (frames > 1) options.first_frame = &first;  // its noise read beside the fusion's (register_capture)
  Registration reg = register_capture(model, fused, detector, options);
  reg.timing.total_s = since(t0);
  return reg;
}

}  // namespace facereg
