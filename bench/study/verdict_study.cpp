// The verdict study (docs/verdict.md): simulated captures of the sample CT whose skin is not the
// CT's -- moved along its normals (offset), deformed by a smooth random field, or another head
// (scaled, bumped) -- registered with the default pipeline. For each: what the verdict said and
// the TRE of the fine transform it judged (computed whether accepted or not). The thresholds
// must accept the genuine rows (at the datasheet noise; at 2x the TRE spread may refuse a few)
// and never accept a row with max TRE >= 2 mm.
//
//   build/bin/facereg_verdict_study [--no-search] [--datasheet-noise] [--occluders] [--occluder-set LIST] [--noisy-only]
//                                   [--frames N] [--precision-limit MM] [--cell-chi2-null X] [--max-cell-chi2 X] [--bias-floor MM]
//                                   [--scales] [--no-edge-mixing] [--edge-mixing X] [CT] > study.md
//   (CT default: data/sample/ct.nrrd; any head volume `register --ct` takes, e.g. an MR, with its own
//   model sigma: study_head.hpp)
//
// --no-search: the landmark route alone (no landmark-free surface search after a refusal), so
// that every row's TRE is that of the landmark pose the verdict judged. --datasheet-noise: the
// noise model at the datasheet's sigma instead of the one measured on each capture. --occluders:
// every capture also intubated, taped, eye-padded and draped to the chin (what the colour shows is
// not skin is left out before fine: the refusals must not go with it). --noisy-only: only the 2x-noise
// poses (68 rows: a quicker look at where the measured noise matters most). --frames N: each
// capture registered from N frames of the still head fused (register_frames), with the
// simulator's default static noise share. --precision-limit MM: the `precision` rule's limit
// (VerdictThresholds::max_predicted_spread_mm), --max-cell-chi2 X / --bias-floor MM the cell tests'
// limits (VerdictThresholds::max_cell_chi2, bias_floor_mm),
// --cell-chi2-null X its misfit factor's null
// (VerdictThresholds::cell_chi2_null). --occluder-set LIST: like --occluders with only the
// comma-separated occluders of LIST (tube, tape, pads, chin, nose: the drape to the chin or the nose
// tip). --scales: instead of the changes above, the genuine head and heads stretched 2-5 % along
// one LPS axis (x, y, z): the slight wrong shapes the verdict has least power on, more so under
// occluders (issue 8). The last column names every rule a row's evidence
// fails (the verdict reports the first): what another limit of one rule would leave to the others.
// --no-edge-mixing / --edge-mixing X: the depth edges' band all holes as before session 14, or that
// share of it mixed (SimulateOptions::edge_mixing; a tiny X: the band's measured width, all holes).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "facereg/core/error.hpp"
#include "facereg/evaluate/evaluate.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/occluders.hpp"
#include "facereg/simulate/simulate.hpp"
#include "study_head.hpp"
#include "study_main.hpp"

using namespace facereg;

namespace {

SimulateOptions at_pose(double yaw, double pitch, double distance, double depth_scale, bool tube, double noise = 1) {
  SimulateOptions o;
  o.noise = noise;
  o.yaw_deg = yaw;
  o.pitch_deg = pitch;
  o.distance_mm = distance;
  o.depth_scale = depth_scale;
  o.tube = tube;
  return o;
}

struct Change {
  const char* name;
  Vec3 scale;
  double bump_mm, offset_mm, deform_mm, wavelength_mm;
  bool genuine;  // the same, rigid patient (a uniform offset is the iso-value's choice, not a new shape)
};

const char* const kUsage =
    "usage: facereg_verdict_study [--no-search] [--datasheet-noise] [--occluders] [--occluder-set LIST] [--noisy-only] [--frames N] "
    "[--precision-limit MM] [--cell-chi2-null X] [--max-cell-chi2 X] [--bias-floor MM] [--scales] [--no-edge-mixing] [--edge-mixing X] "
    "[CT]";

struct OccluderSet {
  bool tube = false, tape = false, pads = false;
  DrapeEdge drape = DrapeEdge::kNone;
};

// " tube tape pads drape" for what the capture holds (the study's pose column).
std::string occluder_names(const SimulateOptions& so) {
  std::string n = std::string(so.tube ? " tube" : "") + (so.tape ? " tape" : "") + (so.eye_pads ? " pads" : "");
  if (so.drape != DrapeEdge::kNone) n += so.drape == DrapeEdge::kChin ? " drape" : " drape to the nose";
  return n;
}

// "tube,tape,pads,chin" (any of them; "nose" for a drape to the nose tip).
OccluderSet parse_occluder_set(const std::string& list) {
  OccluderSet set;
  size_t start = 0;
  while (start <= list.size()) {
    const size_t end = std::min(list.find(',', start), list.size());
    const std::string item = list.substr(start, end - start);
    if (item == "tube")
      set.tube = true;
    else if (item == "tape")
      set.tape = true;
    else if (item == "pads")
      set.pads = true;
    else if (item == "chin" || item == "nose")
      set.drape = parse_drape_edge(item, "--occluder-set");
    else
      throw InputError("--occluder-set: unknown occluder '" + item + "' (tube, tape, pads, chin, nose)");
    start = end + 1;
  }
  return set;
}

}  // namespace

int run(int argc, char** argv) {
  std::string path = study::sample_ct_path();
  RegisterOptions options;
  bool occluders = false, noisy_only = false, scales = false;
  OccluderSet occluder_set{true, true, true, DrapeEdge::kChin};
  int frames = 1;
  double edge_mixing = SimulateOptions{}.edge_mixing;
  study::parse_arguments(argc, argv, kUsage, path, [&](const std::string& s, int& i) {
    if (study::parse_precision_limit(argc, argv, i, options.verdict)) return true;
    if (s == "--no-search")
      options.surface_search = false;
    else if (s == "--datasheet-noise")
      options.measure_noise = false;
    else if (s == "--occluders")
      occluders = true;
    else if (s == "--occluder-set" && i + 1 < argc) {
      occluders = true;
      occluder_set = parse_occluder_set(argv[++i]);
    } else if (s == "--scales")
      scales = true;
    else if (s == "--noisy-only")
      noisy_only = true;
    else if (s == "--frames" && i + 1 < argc)
      frames = std::max(1, std::atoi(argv[++i]));
    else if (s == "--no-edge-mixing")
      edge_mixing = 0;  // the edge band all holes, 2 colour px: the simulator before session 14
    else if (s == "--edge-mixing" && i + 1 < argc)
      edge_mixing = std::clamp(std::atof(argv[++i]), 0.0, 1.0);
    else
      return false;
    return true;
  });
  const FaceDetector detector;
  // The head as the envelope prepares it: on another head (an MR) its own model sigma, not the CT's.
  const study::Head head = study::load_head(path, detector);
  const Mesh& skin = head.skin;
  const CtModel& model = head.model;
  const std::vector<Vec3>& targets = head.targets;
  Eigen::AlignedBox3d box;
  for (const Vec3f& v : skin.vertices) box.extend(v.cast<double>());
  const Vec3 centre = box.center();
  const FaceFrame& f = model.region.frame;
  auto at = [&](double u, double v, double w) -> Vec3 { return f.origin + f.axes * Vec3(u, v, w); };
  const std::vector<Vec3> bumps = {at(0, 50, 5), at(-30, 20, 0), at(35, -25, -10), at(15, -15, 15)};

  const std::vector<SimulateOptions> poses = {at_pose(0, 0, 500, 0.001, false), at_pose(30, 0, 650, 0.0001, true),
                                              at_pose(-30, 10, 600, 0.001, false), at_pose(0, -10, 450, 0.0001, true),
                                              at_pose(15, -5, 700, 0.001, false),
                                              // A noisier sensor (issue 8): twice the datasheet's sigma.
                                              at_pose(0, 0, 500, 0.001, false, 2), at_pose(30, 0, 650, 0.0001, true, 2)};
  const Vec3 one(1, 1, 1);
  std::vector<Change> changes = {
      {"none", one, 0, 0, 0, 60, true},
      {"offset +0.5 mm", one, 0, 0.5, 0, 60, true},
      {"offset -0.5 mm", one, 0, -0.5, 0, 60, true},
      {"deform 0.25 mm RMS", one, 0, 0, 0.25, 60, false},
      {"deform 0.5 mm RMS", one, 0, 0, 0.5, 60, false},
      {"deform 0.75 mm RMS", one, 0, 0, 0.75, 60, false},
      {"deform 1.0 mm RMS", one, 0, 0, 1.0, 60, false},
      {"deform 0.5 mm RMS, 30 mm waves", one, 0, 0, 0.5, 30, false},
      {"deform 1.0 mm RMS, 100 mm waves", one, 0, 0, 1.0, 100, false},
      {"head x1.06 y0.95 z1.04 + 3 mm bumps", {1.06, 0.95, 1.04}, 3, 0, 0, 60, false},
      {"head x1.06 y0.95 z1.04", {1.06, 0.95, 1.04}, 0, 0, 0, 60, false},
      {"head x1.08 z0.95", {1.08, 1.0, 0.95}, 0, 0, 0, 60, false},
      {"3 mm bumps", one, 3, 0, 0, 60, false},
      {"2 mm bumps", one, 2, 0, 0, 60, false},
      {"head x1.05", {1.05, 1, 1}, 0, 0, 0, 60, false},
      {"head x1.03", {1.03, 1, 1}, 0, 0, 0, 60, false},
      {"head z1.05", {1, 1, 1.05}, 0, 0, 0, 60, false},
  };
  if (scales) {
    static const char* const kNames[3][4] = {{"head x1.02", "head x1.03", "head x1.04", "head x1.05"},
                                             {"head y1.02", "head y1.03", "head y1.04", "head y1.05"},
                                             {"head z1.02", "head z1.03", "head z1.04", "head z1.05"}};
    changes = {{"none", one, 0, 0, 0, 60, true}};
    for (int axis = 0; axis < 3; ++axis)
      for (int k = 0; k < 4; ++k) {
        Vec3 scale = one;
        scale[axis] = 1.02 + 0.01 * k;
        changes.push_back({kNames[axis][k], scale, 0, 0, 0, 60, false});
      }
  }

  std::printf(
      "| change | pose | seed | path | verdict | TRE mean / max (mm) | noise ratio | max cell z | max cell bias (mm) | cells | cell chi2 | "
      "TRE spread (mm) | "
      "predicted spread (mm) | misfit factor | noise scale (measured) | shape scale u / v / w (SE) | overlap | rules failed |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  int genuine = 0, genuine_ok = 0, genuine_noisy = 0, genuine_noisy_ok = 0, accepted = 0, wrong_accepted = 0, wrong = 0, wrong_refused = 0;
  double worst_accepted = 0;
  for (const Change& c : changes) {
    const Mesh seen = c.scale == one && c.bump_mm == 0 ? skin : warp_head(skin, centre, c.scale, bumps, c.bump_mm);
    for (const SimulateOptions& p : poses)
      for (uint64_t seed : {7u, 8u}) {
        if (noisy_only && p.noise == 1) continue;
        SimulateOptions so = p;
        so.seed = seed;
        so.frames = frames;
        so.edge_mixing = edge_mixing;
        so.skin_offset_mm = c.offset_mm;
        so.skin_deform_mm = c.deform_mm;
        so.skin_deform_wavelength_mm = c.wavelength_mm;
        if (occluders) {
          so.tube = occluder_set.tube || so.tube;
          so.tape = occluder_set.tape;
          so.eye_pads = occluder_set.pads;
          so.drape = occluder_set.drape;
        }
        const Simulation sim = simulate(seen, so);
        const Registration r = register_frames(model, sim.frames, detector, options);
        const bool has_fine = r.ok || r.stage == "verdict";
        TreStats t;
        if (has_fine) t = compute_tre(targets, r.fine.ct_to_camera, sim.scene.pose.ct_to_camera);
        const Evidence& e = r.evidence;
        char pose[96];
        std::snprintf(pose, sizeof pose, "yaw %+.0f pitch %+.0f %.0f mm%s%s", p.yaw_deg, p.pitch_deg, p.distance_mm,
                      occluder_names(so).c_str(), p.noise != 1 ? " noise 2x" : "");
        char tre[48] = "-";
        if (has_fine) std::snprintf(tre, sizeof tre, "%.2f / %.2f", t.mean_mm, t.max_mm);
        const std::string verdict = r.ok ? "ok" : "refused (" + (r.rule.empty() ? r.stage : r.rule) + ")";
        const std::string path_taken = r.camera_landmarks.path.empty() ? "-" : r.camera_landmarks.path;
        char shape[96];
        std::snprintf(shape, sizeof shape, "%.3f / %.3f / %.3f (%.3f / %.3f / %.3f)", e.shape_scale.x(), e.shape_scale.y(),
                      e.shape_scale.z(), e.shape_scale_se.x(), e.shape_scale_se.y(), e.shape_scale_se.z());
        std::printf(
            "| %s | %s | %llu | %s | %s | %s | %.2f | %.1f | %.2f | %d | %.2f | %.2f | %.3f | %.3f | %.2f (%.2f) | %s | %s | %s |\n",
            c.name, pose, static_cast<unsigned long long>(seed), path_taken.c_str(), verdict.c_str(), tre, e.noise_ratio, e.max_cell_bias_z,
            e.max_cell_bias_mm, e.cells, e.cell_chi2, e.tre_spread_mm, e.predicted_spread_mm, e.misfit_factor, r.noise.scale,
            r.noise.measured_scale, shape, has_fine ? study::overlap_text(e).c_str() : "-",
            has_fine ? study::failed_rules(e, options.verdict).c_str() : "-");
        std::fflush(stdout);
        if (c.genuine && p.noise == 1) {
          ++genuine;
          genuine_ok += r.ok;
        }
        if (c.genuine && p.noise != 1) {
          ++genuine_noisy;
          genuine_noisy_ok += r.ok;
        }
        if (r.ok) {
          ++accepted;
          worst_accepted = std::max(worst_accepted, t.max_mm);
          if (t.max_mm >= 2.0) ++wrong_accepted;
        }
        if (has_fine && t.max_mm >= 2.0) {
          ++wrong;
          wrong_refused += !r.ok;
        }
      }
  }
  std::printf(
      "\nGenuine (no change or a uniform offset) accepted: %d / %d at the datasheet noise, %d / %d at 2x. Accepted: %d, worst max "
      "TRE among them %.2f mm; accepted with max TRE >= 2 mm: %d. Fine transforms with max TRE >= 2 mm refused: %d / %d.\n",
      genuine_ok, genuine, genuine_noisy_ok, genuine_noisy, accepted, worst_accepted, wrong_accepted, wrong_refused, wrong);
  return wrong_accepted == 0 && genuine_ok == genuine ? 0 : 1;
}

int main(int argc, char** argv) { return study::guarded_main(run, argc, argv); }
