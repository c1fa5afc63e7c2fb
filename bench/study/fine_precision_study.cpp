// How precise is the fine fit itself, and what makes it more precise? (issue 8, docs/benchmarks.md)
// Simulated captures of the sample CT (yaw -60..60, pitch -30..30, roll 0/+-20 deg, 400-700 mm,
// no occluder or a tube, 1x or 2x the D415 noise with a +-30 % texture); for each, the face is
// cropped under the TRUE pose and fine is run from the true pose with each variant below, so
// what is measured is the fit's own error (noise), not the coarse stage's. Per variant: the
// max TRE over the targets inside the head, the noise-predicted spread (the quantisation counted
// once per point, as register_capture counts it), and the residual sigma per incidence band (is the
// point-to-plane noise angle dependent?).
//
//   build/bin/facereg_fine_precision_study [--n N] [--seed S] [--noise X] [CT] > precision.md
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "facereg/capture/depth_noise.hpp"
#include "facereg/capture/occluders.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/select.hpp"
#include "facereg/evaluate/evaluate.hpp"
#include "facereg/face/ct_face.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/verdict/stability.hpp"
#include "facereg/volume/read_volume.hpp"
#include "study_main.hpp"

using namespace facereg;

namespace {

struct Args {
  int n = 48;
  uint64_t seed = 1;
  double noise = 2.0;
  std::string ct = study::sample_ct_path();
};

const char* const kUsage = "usage: facereg_fine_precision_study [--n N] [--seed S] [--noise X] [CT]";

Args parse(int argc, char** argv) {
  Args a;
  study::parse_arguments(argc, argv, kUsage, a.ct, [&](const std::string& s, int& i) {
    if (study::parse_draw_option(argc, argv, i, a.n, a.seed)) return true;
    if (s != "--noise" || i + 1 >= argc) return false;
    a.noise = std::atof(argv[++i]);
    return true;
  });
  return a;
}

// A fine variant: a name, the region's change and the options' change.
struct Variant {
  const char* name;
  std::function<void(FaceRegion&)> region;
  std::function<void(FineOptions&, const NoiseModel&)> fine;
};

struct Tally {
  std::vector<double> max_tre, predicted;
};

}  // namespace

int run(int argc, char** argv) {
  const Args args = parse(argc, argv);
  const Volume ct = read_volume(args.ct);
  SkinInfo info;
  const Mesh skin = extract_skin(ct, {}, &info);
  const FaceDetector detector;
  const Landmarks3D ct_landmarks = find_ct_face(skin, detector).landmarks;
  TreTargetOptions to;
  to.iso_hu = static_cast<float>(info.iso_hu);
  const std::vector<Vec3> targets = tre_targets(ct, to);
  const RegisterOptions ro;

  // Variants against main's fine: one sigma and the face region without the cheeks (the "base").
  auto one_sigma = [](FineOptions& f, const NoiseModel&) { f.point_sigma_mm = nullptr; };
  auto per_point = [](FineOptions& f, const NoiseModel& nm) { f.point_sigma_mm = nm.point_sigma_function(); };
  auto no_cheeks = [](FaceRegion& r) { r.u_half_cheek = 0; };
  const std::vector<Variant> variants = {
      {"main: one sigma, no cheeks", no_cheeks, one_sigma},
      {"per-point sigma, no cheeks", no_cheeks, per_point},
      {"one sigma, cheeks 1.2 d", nullptr, one_sigma},
      {"per-point sigma, cheeks 1.2 d (this branch)", nullptr, per_point},
      {"per-point sigma, cheeks 1.3 d", [](FaceRegion& r) { r.u_half_cheek = 1.3 * r.frame.interocular_mm; }, per_point},
      {"per-point sigma, |u| <= 1.1 d everywhere", [](FaceRegion& r) { r.u_half = 1.1 * r.frame.interocular_mm; }, per_point},
  };
  std::vector<CtModel> models;
  for (const Variant& v : variants) {
    CtModel m = make_ct_model(skin, ct_landmarks);
    if (v.region) {
      v.region(m.region);  // from face_region(): this branch's cheeks
      // The target as make_ct_model cuts it, from the changed region.
      const PointCloud samples = sample_surface(m.skin, CtModelOptions{}.sample_spacing_mm);
      PointCloud face;
      for (size_t i = 0; i < samples.size(); ++i)
        if (m.region.contains(samples.points[i], CtModelOptions{}.target_margin_mm)) {
          face.points.push_back(samples.points[i]);
          face.normals.push_back(samples.normals[i]);
        }
      m.target = make_fine_target(face);
    }
    models.push_back(std::move(m));
  }
  std::vector<Tally> tally(variants.size());
  // Residual / head-on sigma per incidence band (10 deg), variant "base", all captures.
  std::vector<std::vector<double>> band(9), model(9);

  std::mt19937_64 rng(args.seed);
  std::printf("| # | yaw | pitch | roll | mm | tube | scale |");
  for (const Variant& v : variants) std::printf(" %s: max TRE / predicted |", v.name);
  std::printf("\n");
  for (int i = 0; i < args.n; ++i) {
    SimulateOptions so = study::drawn_pose(rng, args.seed, i);
    so.noise = args.noise;
    so.tube = i % 2 == 1;
    so.noise_texture = 0.3;
    choose_user_depth_mode(so);  // as the envelope's auto: 848x480 where 1280x720's Min-Z cuts the nose
    Simulation sim;
    try {
      sim = simulate(skin, so);
    } catch (const InputError&) {
      continue;
    }
    const Capture& cap = sim.frames[0];
    const Rigid truth = sim.scene.pose.ct_to_camera;
    const Image<uint8_t> occ = find_occluders(cap, ro.occluders);
    const std::vector<Vec3> points = depth_points(cap, &occ);
    NoiseModel nm;
    nm.depth_unit_mm = cap.depth_scale * 1000.0;
    nm.model_sigma_mm = models[0].model_sigma_mm;  // as register_capture with this model
    const DepthNoiseEstimate est = estimate_depth_noise(cap);
    nm.set_measured(est.coefficient, est.median_depth_mm);
    std::printf("| %d | %+.0f | %+.0f | %+.0f | %.0f | %d | %.2f |", i, so.yaw_deg, so.pitch_deg, so.roll_deg, so.distance_mm,
                so.tube ? 1 : 0, nm.scale);
    for (size_t v = 0; v < variants.size(); ++v) {
      const CtModel& m = models[v];
      const FaceCrop crop = crop_face(m, points, truth, ro.max_face_points);
      if (crop.points.size() < 1000) {
        std::printf(" - |");
        continue;
      }
      FineOptions fo = ro.fine;
      fo.noise_sigma_mm = nm.sigma_mm(crop.median_z_mm);
      if (variants[v].fine) variants[v].fine(fo, nm);
      const FineResult f = fine_register(m.target, crop.points, truth, fo);
      const TreStats t = compute_tre(targets, f.ct_to_camera, truth);
      // The verdict's sigma_i for the per-point fits, the head-on one for one-sigma fits (main's),
      // and their white shares, counted once per point as register_capture counts them
      // (predicted_pose_covariance), not once per patch with the rest.
      std::vector<double> sigma = point_sigmas(nm, m.target, crop.points, f);
      std::vector<double> white = point_white_sigmas(nm, m.target, crop.points, f);
      const Mat3 rot = f.ct_to_camera.linear();
      for (size_t k = 0; k < crop.points.size(); ++k) {
        const double head_on = nm.sigma_mm(crop.points[k].z());
        const int j = f.match[k];
        if (v == 0 && j >= 0) {
          const Vec3 n = rot * m.target.normals[j].cast<double>();
          const double inc = std::acos(std::min(1.0, std::abs(n.dot(crop.points[k].normalized())))) * 180 / M_PI;
          const size_t b = std::min<size_t>(8, static_cast<size_t>(inc / 10));
          band[b].push_back(f.residual_mm[k] / head_on);
          model[b].push_back(sigma[k] / head_on);
        }
        if (!fo.point_sigma_mm) {
          sigma[k] = head_on;
          white[k] = nm.white_sigma_mm(Vec3(0, 0, crop.points[k].z()), Vec3(0, 0, -1));
        }
      }
      const double per_patch = noise_patch_px(ro.verdict, cap.camera.fx, PatchUse::kPoseSpread) * static_cast<double>(crop.points.size()) /
                               static_cast<double>(crop.pixels);
      const double pred = predicted_spread_mm(m.target, crop.points, f, sigma, per_patch, m.probes, white);
      tally[v].max_tre.push_back(t.max_mm);
      tally[v].predicted.push_back(pred);
      std::printf(" %.2f / %.2f |", t.max_mm, pred);
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  std::printf(
      "\n| variant | fits | median max TRE | RMS max TRE | max TRE < 1.5 mm | median predicted | predicted <= 0.75 mm "
      "|\n|---|---|---|---|---|---|---|\n");
  for (size_t v = 0; v < variants.size(); ++v) {
    const Tally& t = tally[v];
    double ss = 0;
    int good = 0, tight = 0;
    for (double x : t.max_tre) {
      ss += x * x;
      good += x < 1.5;
    }
    for (double x : t.predicted) tight += x <= 0.75;
    std::printf("| %s | %zu | %.3f | %.3f | %d | %.3f | %d |\n", variants[v].name, t.max_tre.size(), median(t.max_tre),
                std::sqrt(ss / std::max<size_t>(1, t.max_tre.size())), good, median(t.predicted), tight);
  }
  std::printf(
      "\n| incidence (deg) | points | robust sigma of r / head-on sigma(z) | NoiseModel::point_sigma_mm / head-on (median) "
      "|\n|---|---|---|---|\n");
  for (size_t b = 0; b < band.size(); ++b) {
    std::vector<double> a;
    for (double r : band[b]) a.push_back(std::abs(r));
    std::printf("| %zu-%zu | %zu | %.3f | %.3f |\n", 10 * b, 10 * b + 10, a.size(), a.empty() ? 0.0 : 1.4826 * median(a), median(model[b]));
  }
  return 0;
}

int main(int argc, char** argv) { return study::guarded_main(run, argc, argv); }
