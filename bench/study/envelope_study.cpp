// The operating-room envelope (issue 8, docs/benchmarks.md): simulated captures of the sample CT
// drawn at random over head turns (yaw -60..60, pitch -30..30, roll 0/+-20 deg), distances
// (400-700 mm), occluders (none; tube; tube + tape; tube + tape + drape to the chin; the tube
// towards the chest or a side) and sensor noise (1x, 2x the D415 model, with a +-30 % noise
// texture), each registered with the default pipeline and its fine
// transform scored against the truth. The goal: >= 95 % registered with max TRE < 1.5 mm, none
// accepted with max TRE >= 2 mm.
//
//   build/bin/facereg_envelope_study [--n N] [--seed S] [--frames F] [--still] [--static-share S] [--no-search] [--only I,J,..]
//                                    [--diagnose] [--save DIR] [--rerun-jackknife] [--precision-limit MM] [--cell-chi2-null X]
//                                    [--max-cell-chi2 X] [--bias-floor MM] [--max-face-points N] [--skin-error] [--looks] [--retry-advised
//                                    [N]] [--advice-margin X] [--mendable RULES] [--depth-mode auto|WxH] [--no-min-z] [--no-edge-mixing]
//                                    [--edge-mixing X] [--noise-only] [CT] > envelope.md
//
// --frames F registers each capture from F frames of the still head fused (register_frames; the
// time per capture then includes the fusing); --static-share the share of the depth noise variance
// the frames repeat (SimulateOptions::static_noise_share; default the simulator's). Frame 0 is the
// same for every F and share: F = 1 is the single-frame envelope. --still fuses only the leading
// frames the stillness check finds still against frame 0 (as `register` without --frame/--frames
// does, load_still_capture): on these still heads, what the check costs when it cuts one short.
//
// --save DIR writes every capture it registers to DIR/capture_I (write_capture, every frame): a slow
// or failing one can then be re-run, profiled, alone (`facereg register --capture DIR/capture_I`).
// --only registers just the listed captures of the draw (same captures, same seeds);
// --diagnose adds, for every capture that reached fine, the search's scores, the misfit and
// precision figures, and every refusal's reason, each capture's time per stage; and for every capture two "fit" lines,
// the pipeline's and the oracle's (the same capture registered from the TRUE pose:
// RegisterOptions::given_pose), each with its max TRE, the verdict's figures and every rule it fails
// (scripts/ceiling.py tabulates them: the ceiling of a perfect coarse stage, and the gap by reason).
// --rerun-jackknife adds the jackknives by fine re-runs beside the verdict's one-step one (slow).
// --precision-limit sets the `precision` rule's limit (VerdictThresholds::max_predicted_spread_mm),
// --cell-chi2-null its misfit factor's null (VerdictThresholds::cell_chi2_null); --max-cell-chi2 and
// --bias-floor the cell tests' limits (VerdictThresholds::max_cell_chi2, bias_floor_mm);
// --max-face-points the crop's subsampling cap (RegisterOptions::max_face_points).
//
// --skin-error gives every capture a CT model error (the patient's skin the camera sees is not the CT's
// iso-surface; SimulateOptions::skin_offset_mm / skin_deform_mm / skin_deform_wavelength_mm,
// docs/simulator.md): a uniform offset along the normal drawn in [-0.5, +0.5] mm (the iso-level
// choice), a smooth deformation of RMS drawn in [0, 0.3] mm (soft tissue under the headrest,
// oedema) and wavelength drawn in [20, 60] mm. Without it every capture sees the CT's exact skin
// (a perfect CT). The three are drawn from the capture's own seed, not from the draw's stream, so a
// seed's poses, occluders and noise are the same with and without it; the row's last column says
// them (offset / RMS @ wavelength, mm).
//
// --looks gives every capture what the CT does not show (docs/simulator.md, "Hair, cap, ointment,
// light"), drawn as --skin-error's error from the capture's own seed (another stream: the draw's
// poses, occluders and noise unchanged): a skin of Fitzpatrick type I-VI (uniform), a lamp (at the
// lens 25 %, overhead 35 %, to a side 20 %, shadowless 20 %), eyebrows always, a moustache 15 %,
// a beard with it 20 %, a beard alone 5 % (5-20 mm), the hair black, dark brown or grey
// (40 / 40 / 20 %), a cap 25 % (blue or green), ointment 30 %, a sterile cover's haze 10 % (0.2-0.4).
// The row's last column says the look; the summary tabulates the protocol per look.
//
// --retry-advised [N] re-captures every capture refused with advice (CaptureAdvice::given: `precision`
// failed, and no rule before it but AdviceOptions::mendable_rules; verdict/advice.hpp) as its advice
// says: the same pose, occluders, noise level and frames, the camera moved along its axis so that the
// face's median depth is the advised one, a new noise seed (the capture's + a x kRetrySeed for the
// a-th re-capture); a re-capture refused with advice again is re-captured on its own advice, up to N
// re-captures (default 1). Each line says the advice's predicted spread beside the one the re-capture
// measured, and the summary gives the protocol "capture; if refused with advice, re-capture at the
// advised distance" over the draw, within 2 .. N + 1 captures. --advice-margin sets
// AdviceOptions::margin, --mendable the rules besides `precision` it speaks for (comma-separated,
// "-" none: --advice-margin 0.9 --mendable - is main 50f2a75's protocol).
//
// --depth-mode: the D415 depth mode each capture records in (SimulateOptions::depth_mode; its
// focal length sets the noise, its correlation's width and Min-Z, docs/simulator.md). auto (the
// default) as a user would choose: the native 1280x720 where the nearest skin lies at least
// 10 mm beyond its Min-Z (choose_user_depth_mode) (439 mm), else 848x480 (Min-Z 291 mm, 1.51 x the noise); WxH: that
// mode for every capture. A re-capture records in the mode its advice says (CaptureAdvice::depth_mode).
// --no-min-z: depth at any range, the 1280x720 envelope before session 13 (the mode 1280x720).
// --no-edge-mixing: the depth edges' bands all holes, no mixed pixels (the simulator before session 14);
// --edge-mixing X that share of the band mixed (SimulateOptions::edge_mixing; a tiny X: the band's
// measured width, all holes).
//
// --noise-only: no registration; per capture, frame 0's depth-noise estimate against the truth (the
// nominal scale x the noise texture's RMS gain over the skin pixels, noise_truth): as
// register_capture reads it (measure_capture_noise), as main 0191fff read it (the nearest 2 %
// band), on the skin pixels alone (an oracle mask), and the scale the pipeline measures on the
// fusion of --frames; then the shares within 20 % (docs/benchmarks.md, "The noise estimate on the
// head").
//
// CT: the head (default the sample CT); any volume `register --ct` takes, e.g. the T1 MRI of
// ../shared/data/mri, is simulated from its own skin and registered against its own model with its
// own model sigma (study_head.hpp; docs/heads.md, "The whole envelope on the T1").
//
// The draw is seeded (default 1): the same N and seed give the same captures. Every capture has a
// seed of its own, so the occluders' drawn parameters (tube side and bend, tape) vary too. A pose
// whose face leaves the view (the simulator refuses it) is counted and skipped.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "facereg/capture/capture.hpp"
#include "facereg/capture/depth_mode.hpp"
#include "facereg/capture/occluders.hpp"
#include "facereg/coarse/surface_search.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/select.hpp"
#include "facereg/pipeline/register.hpp"
#include "facereg/simulate/simulate.hpp"
#include "study_head.hpp"
#include "study_main.hpp"

using namespace facereg;

namespace {

struct Group {
  int captures = 0, registered = 0, good = 0, wrong_accepted = 0;
};

constexpr int kMaxRetries = 9;  // --retry-advised's N at most

struct Args {
  int n = 192;
  uint64_t seed = 1;
  bool search = true;
  bool diagnose = false;
  bool rerun_jackknife = false;
  bool skin_error = false;
  bool looks = false;
  int retry_advised = 0;  // re-captures at most per capture (--retry-advised [N])
  int frames = 1;
  bool still = false;  // --still: fuse only the leading still frames (StillnessCheck), as `register` does by default
  size_t max_face_points = RegisterOptions{}.max_face_points;
  double static_share = SimulateOptions{}.static_noise_share;
  std::vector<int> only;
  std::string save;
  std::string ct = study::sample_ct_path();
  bool auto_mode = true;  // --depth-mode auto; else `mode` for every capture
  DepthMode mode;
  bool min_z = true;
  double edge_mixing = SimulateOptions{}.edge_mixing;  // --no-edge-mixing: 0
  bool noise_only = false;                             // --noise-only: the noise estimate against its truth, no registration
};

void choose_depth_mode(const Args& a, SimulateOptions& so) {
  so.clip_min_z = a.min_z;
  so.edge_mixing = a.edge_mixing;
  so.depth_mode = a.mode;
  if (a.auto_mode && a.min_z) choose_user_depth_mode(so);
}

const char* const kUsage =
    "usage: facereg_envelope_study [--n N] [--seed S] [--frames F] [--still] [--static-share S] [--no-search] [--only I,J,..] [--diagnose] "
    "[--save DIR] [--rerun-jackknife] [--precision-limit MM] [--cell-chi2-null X] [--max-cell-chi2 X] [--bias-floor MM] [--max-face-points "
    "N] [--skin-error] [--looks] [--retry-advised [N]] [--advice-margin X] [--mendable RULES] [--depth-mode auto|WxH] [--no-min-z] "
    "[--no-edge-mixing] [--edge-mixing X] [--noise-only] [CT]";

Args parse(int argc, char** argv, RegisterOptions& options) {
  Args a;
  study::parse_arguments(argc, argv, kUsage, a.ct, [&](const std::string& s, int& i) {
    if (study::parse_draw_option(argc, argv, i, a.n, a.seed) || study::parse_precision_limit(argc, argv, i, options.verdict)) return true;
    if (s == "--no-search")
      a.search = false;
    else if (s == "--frames" && i + 1 < argc)
      a.frames = std::clamp(std::atoi(argv[++i]), 1, 100);
    else if (s == "--still")
      a.still = true;
    else if (s == "--static-share" && i + 1 < argc)
      a.static_share = std::clamp(std::atof(argv[++i]), 0.0, 1.0);
    else if (s == "--diagnose")
      a.diagnose = true;
    else if (s == "--noise-only")
      a.noise_only = true;
    else if (s == "--rerun-jackknife")
      a.rerun_jackknife = true;
    else if (s == "--skin-error")
      a.skin_error = true;
    else if (s == "--looks")
      a.looks = true;
    else if (s == "--retry-advised")
      a.retry_advised =
          i + 1 < argc && std::isdigit(static_cast<unsigned char>(argv[i + 1][0])) ? std::clamp(std::atoi(argv[++i]), 1, kMaxRetries) : 1;
    else if (s == "--advice-margin" && i + 1 < argc)
      options.advice.margin = std::clamp(std::atof(argv[++i]), 0.3, 1.0);
    else if (s == "--mendable" && i + 1 < argc)
      options.advice.mendable_rules = study::parse_name_list(argv[++i]);
    else if (s == "--max-face-points" && i + 1 < argc)
      a.max_face_points = static_cast<size_t>(std::max(1000L, std::atol(argv[++i])));
    else if (s == "--depth-mode" && i + 1 < argc) {
      const std::string m = argv[++i];
      a.auto_mode = m == "auto";
      if (!a.auto_mode && !parse_depth_mode(m.c_str(), a.mode))
        throw InputError(std::string("--depth-mode: auto or WxH: ") + kDepthModeHelp);
    } else if (s == "--no-min-z") {
      a.min_z = false;
      a.auto_mode = false;  // 1280x720 unless --depth-mode says another
    } else if (s == "--no-edge-mixing")
      a.edge_mixing = 0;  // edge bands all holes: the simulator before session 14
    else if (s == "--edge-mixing" && i + 1 < argc)
      a.edge_mixing = std::clamp(std::atof(argv[++i]), 0.0, 1.0);
    else if (s == "--save" && i + 1 < argc)
      a.save = argv[++i];
    else if (s == "--only" && i + 1 < argc)
      a.only = study::parse_index_list(argv[++i]);
    else
      return false;
    return true;
  });
  return a;
}

// One registration's outcome as a machine-readable line (scripts/ceiling.py): the path, the verdict,
// the max TRE of its fine transform against the truth, the verdict's precision figures, and every
// rule its evidence fails.
void print_fit(const char* label, const Registration& r, const std::vector<Vec3>& targets, const Rigid& truth,
               const VerdictThresholds& thresholds) {
  const bool has_fine = r.ok || r.stage == "verdict";
  const Evidence& e = r.evidence;
  std::printf("|   | fit %s: path=%s ok=%d stage=%s rule=%s", label,
              r.camera_landmarks.path.empty() ? "-" : r.camera_landmarks.path.c_str(), r.ok ? 1 : 0,
              r.stage.empty() ? "-" : r.stage.c_str(), r.rule.empty() ? "-" : r.rule.c_str());
  if (has_fine) {
    const TreStats t = compute_tre(targets, r.fine.ct_to_camera, truth);
    std::printf(
        " max=%.3f mean=%.3f pred=%.4f misfit=%.3f prec=%.4f chi2=%.3f bias=%.3f cellz=%.2f jk=%.4f ratio=%.3f z=%.0f scale=%.3f "
        "points=%zu shape=%.4f,%.4f,%.4f se=%.4f,%.4f,%.4f oshift=%.3f ospread=%.4f dsoffset=%.3f %s fails=%s",
        t.max_mm, t.mean_mm, e.predicted_spread_mm, e.misfit_factor, e.precision_spread_mm, e.cell_chi2, e.max_cell_bias_mm,
        e.max_cell_bias_z, e.tre_spread_mm, e.spread_ratio, e.median_depth_mm, r.noise.scale, e.face_points, e.shape_scale.x(),
        e.shape_scale.y(), e.shape_scale.z(), e.shape_scale_se.x(), e.shape_scale_se.y(), e.shape_scale_se.z(), e.offset_shift_per_mm,
        e.offset_spread_mm, e.depth_scale_skin_offset_mm, study::overlap_text(e).c_str(), study::failed_rules(e, thresholds).c_str());
  }
  std::printf(" |\n");
}

// --skin-error's CT model error for one capture (the header comment's ranges), drawn from a stream
// of the capture's own seed so that the draw's stream (poses, occluders) is untouched; the
// simulator's noise and skin field have streams of their own. Portable uniforms, not
// std::uniform_real_distribution, so a seed draws the same error with any standard library.
class OwnStream {
 public:
  OwnStream(uint64_t capture_seed, uint32_t salt) {
    std::seed_seq seq{static_cast<uint32_t>(capture_seed), static_cast<uint32_t>(capture_seed >> 32), salt};
    rng_.seed(seq);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(rng_() >> 11) * (1.0 / 9007199254740992.0); }

 private:
  std::mt19937_64 rng_;
};

void draw_skin_error(SimulateOptions& so) {
  OwnStream u(so.seed, 0x5e77u);
  so.skin_offset_mm = u.uniform(-0.5, 0.5);
  so.skin_deform_mm = u.uniform(0.0, 0.3);
  so.skin_deform_wavelength_mm = u.uniform(20.0, 60.0);
}

// --looks: what the CT does not show, drawn per capture from a stream of the capture's own seed
// (as --skin-error; the draw's stream, and so every pose, occluder and noise, untouched), and what
// the capture's row says of it. The patient's own (skin, hair and its colour, the beard's length,
// the cap's colour) are fixed here, so that a re-capture (a new simulator seed) shows the same
// patient; the cap's fit and folds are the simulator's draw, as a re-dressed tube's bend is.
struct Look {
  int skin_type = 2;  // Fitzpatrick I..VI
  std::string hair = "none", text;
};

// Fitzpatrick I..VI as albedos (the simulator's default is II); every one in the skin locus.
const Vec3 kSkinTypes[6] = {{236, 196, 170}, {224, 172, 140}, {196, 142, 108}, {160, 110, 80}, {110, 72, 54}, {70, 45, 35}};
const char* const kSkinTypeNames[6] = {"I", "II", "III", "IV", "V", "VI"};

Look draw_looks(SimulateOptions& so) {
  OwnStream u(so.seed, 0x100c5u);
  Look look;
  look.skin_type = std::min(5, static_cast<int>(u.uniform(0, 6))) + 1;
  so.skin_colour = kSkinTypes[look.skin_type - 1];
  const double light = u.uniform(0, 1);  // an OR lamp overhead most often; at the lens, to a side, shadowless
  so.light = light < 0.25 ? LightKind::kCamera : light < 0.6 ? LightKind::kOverhead : light < 0.8 ? LightKind::kSide : LightKind::kFlat;
  so.eyebrows = true;
  const double facial = u.uniform(0, 1), beard_mm = u.uniform(5, 20), hair = u.uniform(0, 1);
  so.moustache = facial >= 0.6 && facial < 0.95;  // 15 % a moustache, 20 % a beard with it, 5 % a beard alone
  so.beard = facial >= 0.75;
  so.beard_mm = so.beard ? beard_mm : 0.0;  // the simulator refuses a length without a beard
  so.hair_colour = hair < 0.4 ? Vec3(30, 26, 24) : hair < 0.8 ? Vec3(62, 44, 32) : Vec3(150, 146, 140);  // black, dark brown, grey
  so.cap = u.uniform(0, 1) < 0.25;
  so.cap_colour = u.uniform(0, 1) < 0.5 ? Vec3(92, 140, 192) : Vec3(96, 152, 124);  // blue or green non-woven
  so.ointment = u.uniform(0, 1) < 0.3;
  const double haze = u.uniform(0, 1), haze_level = u.uniform(0.2, 0.4);
  so.haze = haze < 0.1 ? haze_level : 0.0;  // a sterile cover over the lens, rarely
  const char* colour = hair < 0.4 ? "black" : hair < 0.8 ? "brown" : "grey";
  char text[160];
  if (so.beard)
    look.hair = so.moustache ? "beard+moustache" : "beard";
  else if (so.moustache)
    look.hair = "moustache";
  char beard[24] = "";
  if (so.beard) std::snprintf(beard, sizeof beard, " %.0f mm", so.beard_mm);
  std::snprintf(text, sizeof text, "%s %s brows%s%s%s (%s)%s%s%s", kSkinTypeNames[look.skin_type - 1], to_string(so.light),
                so.moustache ? "+moustache" : "", so.beard ? "+beard" : "", beard, colour, so.cap ? " cap" : "",
                so.ointment ? " ointment" : "", so.haze > 0 ? (" haze " + std::to_string(so.haze).substr(0, 4)).c_str() : "");
  look.text = text;
  return look;
}

// The re-captures' noise seeds: apart from every capture's own (seed x 100000 + i).
constexpr uint64_t kRetrySeed = 1000000000ULL;

// --retry-advised's tally of the a-th re-captures (of the captures refused with advice, then of
// the re-captures refused with advice again).
struct Retries {
  int tried = 0, expected = 0, left_view = 0, registered = 0, good = 0, wrong_accepted = 0;
  int good_by_noise[2] = {0, 0};
  std::map<std::string, int> refused;           // by rule (or stage)
  std::vector<double> predicted_over_measured;  // the advice's spread / the re-capture's precision spread
};

// The protocol's first captures refused with advice, by the rule that refused them: how many, and
// how many the re-captures registered with max TRE < 1.5 mm.
struct AdvisedByRule {
  int advised = 0, good = 0;
};

// --looks: the protocol's outcome over the captures of one look (a skin type, a lamp, ...).
struct LookTally {
  int captures = 0, accepted_1_5_to_2 = 0, wrong_accepted = 0;
  int good_at[kMaxRetries + 2] = {};         // registered with max TRE < 1.5 mm first at the k-th capture
  std::map<std::string, int> first_refused;  // the first capture's refusals, by rule (or stage)
};

// The looks a capture counts in: its skin type, lamp, facial hair, and each of cap, ointment,
// haze; and dark hair on dark skin (V-VI), which the colour cannot tell from the skin.
std::vector<std::string> look_keys(const Look& look, const SimulateOptions& so) {
  std::vector<std::string> keys = {"skin " + std::string(kSkinTypeNames[look.skin_type - 1]), std::string("light ") + to_string(so.light),
                                   "hair " + look.hair, so.cap ? "cap" : "no cap"};
  if (so.ointment) keys.push_back("ointment");
  if (so.haze > 0) keys.push_back("haze");
  if (so.beard && look.skin_type >= 5 && so.hair_colour.x() < 100) keys.push_back("dark beard on skin V-VI");
  if (!so.cap && !so.beard && so.haze == 0) keys.push_back("no cap, beard or haze");
  return keys;
}

// --noise-only: the noise scale a perfect estimator reads -- the nominal scale (--noise) x the RMS
// of the noise texture's gain (SimulateOptions::noise_texture) over the skin pixels with depth in
// frame 0: the noise the verdict's face points carry. The texture's +-30 % moves it 0.75-1.25 x.
double noise_truth(const Simulation& sim, const SimulateOptions& so) {
  const SimulatedScene& s = sim.scene;
  const Capture& f = sim.frames.front();
  double ss = 0;
  size_t n = 0;
  for (int y = 0; y < f.depth.height; ++y)
    for (int x = 0; x < f.depth.width; ++x)
      if (f.depth(x, y) && s.label(x, y) == static_cast<uint8_t>(SceneLabel::kSkin)) {
        const double g = s.noise_gain.empty() ? 1.0 : s.noise_gain(x, y);
        ss += g * g;
        ++n;
      }
  return so.noise * (n ? std::sqrt(ss / n) : 1.0);
}

// One estimate's scale as NoiseModel::set_measured reads it on a capture (the CT model's sigma out
// in quadrature; measured_scale, before the verdict's floor and cap). 0: no estimate.
double measured_scale(const DepthNoiseEstimate& e, const Capture& c, double model_sigma_mm) {
  NoiseModel m = capture_noise_model(c, model_sigma_mm);
  m.set_measured(e.ok ? e.coefficient : 0.0, e.median_depth_mm);
  return m.measured_scale;
}

// --noise-only's tally: estimate / truth within 20 % (and 10 %), below 0.8, above 1.2.
struct NoiseTally {
  int n = 0, within20 = 0, within10 = 0, low = 0, high = 0;
  void add(double r) {
    ++n;
    within20 += r >= 0.8 && r <= 1.2;
    within10 += r >= 0.9 && r <= 1.1;
    low += r < 0.8;
    high += r > 1.2;
  }
  std::string text() const {
    char t[160];
    std::snprintf(t, sizeof t, "%d / %d within 20 %% (%.1f %%), %d within 10 %%, %d below 0.8, %d above 1.2", within20, n,
                  n ? 100.0 * within20 / n : 0.0, within10, low, high);
    return t;
  }
};

// --noise-only: frame 0's estimate as register_capture reads it (measure_capture_noise), as main
// 0191fff read it (the band from the nearest 2 % of every depth, occluders in) and on the simulated
// skin alone (the scene's labels: what an estimator told the face would read), each over the truth;
// and the scale the pipeline measures on the fusion (the fused depth over its first frame, both as
// register_capture reads them) over the truth.
struct NoiseRow {
  double pipeline, nearest_band, skin, fused;
};
NoiseRow print_noise_row(int i, const SimulateOptions& so, int level, const Simulation& sim, const CtModel& model,
                         const RegisterOptions& o) {
  const Capture& first = sim.frames.front();
  const double truth = noise_truth(sim, so), model_sigma = model.model_sigma_mm;
  auto on_head = [&](const Capture& c, const Image<uint8_t>& occluders) {
    return measure_capture_noise(c, occluders, head_front_z(depth_points(c, &occluders)));
  };
  const Image<uint8_t> occluders = find_occluders(first, o.occluders);
  const DepthNoiseEstimate frame = on_head(first, occluders);
  Image<uint8_t> skin(first.depth.width, first.depth.height, 0);
  for (size_t k = 0; k < skin.data.size(); ++k) skin.data[k] = sim.scene.label.data[k] == static_cast<uint8_t>(SceneLabel::kSkin);
  NoiseRow row{measured_scale(frame, first, model_sigma) / truth, measured_scale(estimate_depth_noise(first), first, model_sigma) / truth,
               measured_scale(estimate_depth_noise(first, {}, skin), first, model_sigma) / truth, 0};
  row.fused = row.pipeline;  // one frame: the capture is frame 0
  double fusion = 0;
  if (sim.frames.size() > 1) {  // as register_fused: the fusion's own occluders, its first frame read on them
    const Capture fused = fuse_frames(sim.frames);
    const Image<uint8_t> fused_occluders = find_occluders(fused, o.occluders);
    const double front = head_front_z(depth_points(fused, &fused_occluders));
    const DepthNoiseEstimate f = measure_capture_noise(fused, fused_occluders, front);
    NoiseModel m = capture_noise_model(fused, model_sigma, static_cast<int>(sim.frames.size()), first.depth_scale * 1000.0);
    m.set_measured(f.coefficient, f.median_depth_mm, measure_capture_noise(first, fused_occluders, front).coefficient);
    row.fused = m.measured_scale / truth;
    fusion = m.measured_fusion;
  }
  std::printf("| %d | %+.0f | %+.0f | %.0f | %s%s | %.0fx | %s | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %d |\n", i, so.yaw_deg,
              so.pitch_deg, so.distance_mm, study::kOccluders[level],
              so.tube ? (std::string(" (") + to_string(so.tube_side) + ")").c_str() : "", so.noise, depth_mode_text(so.depth_mode).c_str(),
              sim.frames.size(), truth, row.pipeline, row.nearest_band, row.skin, row.fused, fusion, frame.windows);
  std::fflush(stdout);
  return row;
}

}  // namespace

int run(int argc, char** argv) {
  RegisterOptions options;
  const Args args = parse(argc, argv, options);
  options.surface_search = args.search;
  options.max_face_points = args.max_face_points;
  const FaceDetector detector;
  const study::Head head = study::load_head(args.ct, detector);
  const Mesh& skin = head.skin;
  const CtModel& model = head.model;
  const std::vector<Vec3>& targets = head.targets;

  std::mt19937_64 rng(args.seed);
  if (args.noise_only) {
    std::printf(
        "| # | yaw | pitch | mm | occluders | noise | depth mode | frames | truth | on the head / truth | nearest 2 %% band / truth | skin "
        "only / truth | fused / truth | fusion | windows |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  } else {
    std::printf(
        "| # | yaw | pitch | roll | mm | occluders | noise | path | verdict | TRE mean / max (mm) | TRE spread (mm) | noise scale | s | "
        "skin "
        "error (mm) |%s\n",
        args.looks ? " looks |" : "");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|%s\n", args.looks ? "---|" : "");
  }
  std::map<std::string, LookTally> by_look;
  NoiseTally noise_tally[4], noise_by[study::kOccluderLevels][2];  // --noise-only: head, band, skin, fused; head by group
  Group all, by[study::kOccluderLevels][2];
  std::map<std::string, Group> by_mode;  // the first captures, by the depth mode they recorded in
  Retries retries[kMaxRetries];
  std::map<std::string, AdvisedByRule> advised_by_rule;
  int good_within[kMaxRetries + 2] = {};  // registered with max TRE < 1.5 mm within k captures
  int out_of_view = 0, cut_short = 0;
  std::vector<double> seconds;
  for (int i = 0; i < args.n; ++i) {
    SimulateOptions so = study::drawn_pose(rng, args.seed, i);
    const int level = (i / 3) % study::kOccluderLevels;
    const int noise = (i / (3 * study::kOccluderLevels)) % 2;
    so.noise = noise ? 2.0 : 1.0;
    study::dress(so, level, rng);
    so.frames = args.frames;
    so.static_noise_share = args.static_share;
    if (args.skin_error) draw_skin_error(so);
    const Look look = args.looks ? draw_looks(so) : Look{};
    choose_depth_mode(args, so);
    if (!args.only.empty() && std::find(args.only.begin(), args.only.end(), i) == args.only.end()) continue;
    Simulation sim;
    try {
      sim = simulate(skin, so);
    } catch (const InputError&) {
      ++out_of_view;
      continue;
    }
    if (!args.save.empty())
      for (size_t f = 0; f < sim.frames.size(); ++f)
        write_capture(args.save + "/capture_" + std::to_string(i), sim.frames[f], static_cast<int>(f));
    // --still: the frames `register` would fuse by default (load_still_capture): the leading run
    // still against frame 0; its time counts in the capture's.
    const double still_s = args.still ? study::keep_still_frames(sim, cut_short) : 0.0;
    if (args.noise_only) {
      const NoiseRow row = print_noise_row(i, so, level, sim, model, options);
      int k = 0;
      for (double r : {row.pipeline, row.nearest_band, row.skin, row.fused}) noise_tally[k++].add(r);
      noise_by[level][noise].add(row.pipeline);
      continue;
    }
    study::Scored scored = study::register_and_score(model, targets, sim, sim.scene.pose.ct_to_camera, detector, options);
    scored.seconds += still_s;
    const Registration& r = scored.r;
    const bool has_fine = scored.has_fine;
    const TreStats& t = scored.tre;
    seconds.push_back(scored.seconds);
    for (Group* g : {&all, &by[level][noise], &by_mode[depth_mode_text(so.depth_mode) + (so.clip_min_z ? "" : " without Min-Z")]}) {
      ++g->captures;
      g->registered += r.ok;
      g->good += r.ok && t.max_mm < 1.5;
      g->wrong_accepted += r.ok && t.max_mm >= 2.0;
    }
    char tre[48] = "-";
    if (has_fine) std::snprintf(tre, sizeof tre, "%.2f / %.2f", t.mean_mm, t.max_mm);
    const std::string verdict = r.ok ? "ok" : "refused (" + scored.outcome() + ")";
    char skin_error[48] = "-";
    if (args.skin_error)
      std::snprintf(skin_error, sizeof skin_error, "%+.2f / %.2f @ %.0f", so.skin_offset_mm, so.skin_deform_mm,
                    so.skin_deform_wavelength_mm);
    std::printf("| %d | %+.0f | %+.0f | %+.0f | %.0f | %s%s | %.0fx | %s | %s | %s | %.2f | %.2f | %.2f | %s |%s\n", i, so.yaw_deg,
                so.pitch_deg, so.roll_deg, so.distance_mm, study::kOccluders[level],
                so.tube ? (std::string(" (") + to_string(so.tube_side) + ")").c_str() : "", so.noise,
                r.camera_landmarks.path.empty() ? "-" : r.camera_landmarks.path.c_str(), verdict.c_str(), tre, r.evidence.tre_spread_mm,
                r.noise.scale, seconds.back(), skin_error, args.looks ? (" " + look.text + " |").c_str() : "");
    if (args.diagnose && has_fine) {
      // Fine from the TRUE pose is the "fit truth" line below (register_frames with given_pose):
      // one oracle fit per capture, not two.
      std::printf(
          "|   | diag: search score %.3f runner-up %.3f evidence %.2f/%.2f; inliers %zu, inlier frac %.3f noise ratio %.2f chi2 %.2f |\n",
          r.search.score, r.search.runner_up_score, r.search.evidence, r.search.runner_up_evidence, r.fine.inliers,
          r.evidence.inlier_fraction, r.evidence.noise_ratio, r.evidence.cell_chi2);
      std::printf(
          "|   | diag: jackknife spread %.3f mm, predicted spread %.3f mm, max TRE %.3f mm; cells %d, max cell z %.2f, misfit factor %.2f "
          "|\n",
          r.stability.tre_spread_mm, r.stability.predicted_spread_mm, t.max_mm, r.evidence.cells, r.evidence.max_cell_bias_z,
          r.evidence.misfit_factor);
      if (r.fine.converged && args.rerun_jackknife) {
        // The verdict's one-step leave-outs against re-running fine without each block, and the
        // four-quadrant re-run jackknife the verdict used before (docs/verdict.md).
        const FineOptions fo = fine_options_for(options.fine, r.noise, r.face_points);
        std::printf("|   | diag: jackknife by re-runs (mm):");
        for (const auto& [blocks, label] : {std::pair{4, "4x4"}, {2, "2x2"}}) {
          JackknifeOptions jo;
          jo.columns = jo.rows = blocks;
          jo.rerun = true;
          std::printf(" %sr %.3f", label,
                      jackknife_stability(model.target, model.region.frame, r.face_points, r.fine, fo, model.probes, jo).tre_spread_mm);
        }
        std::printf(" |\n");
      }
    }
    if (args.diagnose && !r.ok) std::printf("|   | diag: why: %s |\n", r.reason.c_str());
    if (args.diagnose) {
      const RegistrationTiming& tm = r.timing;
      std::printf(
          "|   | diag: time (ms): occluders %.0f, landmarks %.0f, noise %.0f, coarse %.0f (search %.0f), crop %.0f, fine %.0f, verdict "
          "%.0f; "
          "total %.0f |\n",
          1e3 * tm.occluders_s, 1e3 * tm.landmarks_s, 1e3 * tm.noise_s, 1e3 * tm.coarse_s, 1e3 * tm.search_s, 1e3 * tm.crop_s,
          1e3 * tm.fine_s, 1e3 * tm.verdict_s, 1e3 * seconds.back());
      RegisterOptions oracle = options;
      oracle.given_pose = sim.scene.pose.ct_to_camera;
      print_fit("pipeline", r, targets, sim.scene.pose.ct_to_camera, options.verdict);
      print_fit("truth", register_frames(model, sim.frames, detector, oracle), targets, sim.scene.pose.ct_to_camera, options.verdict);
    }
    // The protocol: a refusal with advice is re-captured as it says, the re-capture's own refusal
    // with advice again, up to --retry-advised re-captures.
    good_within[1] += r.ok && t.max_mm < 1.5;
    int good_at = r.ok && t.max_mm < 1.5 ? 1 : 0;  // the capture of the protocol that registered < 1.5 mm (0: none)
    double worst_accepted_mm = r.ok ? t.max_mm : 0;
    const study::Scored* last = &scored;
    study::Scored again_scored;
    SimulateOptions again = so;
    if (!r.ok && r.advice.given) ++advised_by_rule[r.rule].advised;
    for (int attempt = 0; attempt < args.retry_advised && !last->r.ok && last->r.advice.given; ++attempt) {
      const Registration& before = last->r;
      const CaptureAdvice a = before.advice;
      const double was_mm = before.evidence.median_depth_mm, overlap_was = before.evidence.overlap;
      const size_t face_points_was = before.evidence.face_points;
      Retries& tally = retries[attempt];
      const DepthMode mode_was = again.depth_mode;
      again.distance_mm += a.advised_depth_mm - was_mm;
      if (a.depth_mode_known) again.depth_mode = a.depth_mode;  // the advice's mode: where the re-capture's nose keeps its depth
      again.seed = so.seed + static_cast<uint64_t>(attempt + 1) * kRetrySeed;
      ++tally.tried;
      tally.expected += a.passes_at_advised;
      Simulation sim2;
      try {
        sim2 = simulate(skin, again);
      } catch (const InputError&) {
        ++tally.left_view;
        std::printf("|   | retry: the face leaves the view at %.0f mm |\n", again.distance_mm);
        break;
      }
      if (args.still) study::keep_still_frames(sim2, cut_short);
      again_scored = study::register_and_score(model, targets, sim2, sim2.scene.pose.ct_to_camera, detector, options);
      last = &again_scored;
      const Registration& r2 = again_scored.r;
      const bool good2 = r2.ok && again_scored.tre.max_mm < 1.5;
      tally.registered += r2.ok;
      tally.good += good2;
      tally.good_by_noise[noise] += good2;
      tally.wrong_accepted += r2.ok && again_scored.tre.max_mm >= 2.0;
      if (!r2.ok) ++tally.refused[again_scored.outcome()];
      if (again_scored.has_fine && r2.evidence.precision_spread_mm > 0)
        tally.predicted_over_measured.push_back(a.predicted_at_advised_mm / r2.evidence.precision_spread_mm);
      // "retry I" for the first re-capture (as before), "retry I.a" for the a-th.
      const std::string label = std::to_string(i) + (attempt > 0 ? "." + std::to_string(attempt + 1) : "");
      std::printf(
          "|   | retry %s: advised face depth %.0f mm (was %.0f; nearest %.0f by %s), distance %.0f mm, expected to pass %d, predicted "
          "%.3f mm; re-capture: %s, face depth %.0f mm, precision %.3f mm, max TRE %s mm, frames %d, points %zu (were %zu), overlap %.2f "
          "(was %.2f), depth mode %s (was %s) |\n",
          label.c_str(), a.advised_depth_mm, was_mm, a.nearest_mm, a.nearest_by_frame ? "frame" : "sensor", again.distance_mm,
          a.passes_at_advised ? 1 : 0, a.predicted_at_advised_mm, r2.ok ? "ok" : ("refused (" + again_scored.outcome() + ")").c_str(),
          r2.evidence.median_depth_mm, r2.evidence.precision_spread_mm,
          again_scored.has_fine ? std::to_string(again_scored.tre.max_mm).c_str() : "-", r2.noise.frames, r2.evidence.face_points,
          face_points_was, r2.evidence.overlap, overlap_was, depth_mode_text(again.depth_mode).c_str(), depth_mode_text(mode_was).c_str());
      if (args.diagnose && !r2.ok) std::printf("|   | retry %s why: %s |\n", label.c_str(), r2.reason.c_str());
      if (r2.ok) worst_accepted_mm = std::max(worst_accepted_mm, again_scored.tre.max_mm);
      if (good2) {
        good_within[attempt + 2] += 1;
        good_at = attempt + 2;
        ++advised_by_rule[r.rule].good;
      }
    }
    if (args.looks)
      for (const std::string& key : look_keys(look, so)) {
        LookTally& lt = by_look[key];
        ++lt.captures;
        ++lt.good_at[good_at];
        lt.accepted_1_5_to_2 += worst_accepted_mm >= 1.5 && worst_accepted_mm < 2.0;
        lt.wrong_accepted += worst_accepted_mm >= 2.0;
        if (!r.ok) ++lt.first_refused[scored.outcome()];
      }
    std::fflush(stdout);
  }

  if (args.noise_only) {
    std::printf("\nFrame 0's noise estimate / the truth (%d captures, %d left the view):\n", noise_tally[0].n, out_of_view);
    const char* names[] = {"on the head (register_capture)", "nearest 2 % band (main 0191fff)", "skin only (the scene's labels)",
                           "fused, as the pipeline measures its scale"};
    for (int k = 0; k < 4; ++k) std::printf("- %s: %s\n", names[k], noise_tally[k].text().c_str());
    for (int l = 0; l < study::kOccluderLevels; ++l)
      for (int n = 0; n < 2; ++n) std::printf("- on the head, %s %dx: %s\n", study::kOccluders[l], n + 1, noise_by[l][n].text().c_str());
    return 0;
  }
  std::printf("\n| occluders | noise | captures | registered | max TRE < 1.5 mm | accepted with max TRE >= 2 mm |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (int l = 0; l < study::kOccluderLevels; ++l)
    for (int n = 0; n < 2; ++n) {
      const Group& g = by[l][n];
      std::printf("| %s | %dx | %d | %d | %d | %d |\n", study::kOccluders[l], n + 1, g.captures, g.registered, g.good, g.wrong_accepted);
    }
  const double pct = all.captures ? 100.0 * all.good / all.captures : 0.0;
  std::printf(
      "\nAll (%d frame(s) fused, static noise share %.2f; %s): %d captures (%d poses left the view, skipped); registered %d; registered "
      "with "
      "max TRE < 1.5 mm: %d (%.1f %%); "
      "accepted with max TRE >= 2 mm: %d. Registration time per capture: median %.3f s, 90th percentile %.3f s, max %.3f s.\n",
      args.frames, args.static_share,
      args.skin_error ? "CT skin error per capture: offset [-0.5, +0.5] mm, deformation RMS [0, 0.3] mm at wavelength [20, 60] mm"
                      : "the CT's exact skin",
      all.captures, out_of_view, all.registered, all.good, pct, all.wrong_accepted, median(seconds), quantile(seconds, 0.9),
      seconds.empty() ? 0.0 : *std::max_element(seconds.begin(), seconds.end()));
  std::string modes;
  for (const auto& [m, g] : by_mode)
    modes += (modes.empty() ? "" : "; ") + m + ": " + std::to_string(g.captures) + " captures, registered " + std::to_string(g.registered) +
             ", < 1.5 mm " + std::to_string(g.good) + ", accepted >= 2 mm " + std::to_string(g.wrong_accepted);
  std::printf("Depth modes (--depth-mode %s): %s.\n", args.auto_mode ? "auto" : depth_mode_text(args.mode).c_str(), modes.c_str());
  if (args.still) std::printf("Stillness check (--still): %d captures fused fewer than %d frames.\n", cut_short, args.frames);
  if (args.retry_advised > 0) {
    std::string rules;
    for (const std::string& m : options.advice.mendable_rules) rules += (rules.empty() ? "" : ", ") + m;
    std::printf("Re-capture protocol (--retry-advised %d, advice margin %.2f, advice also for: %s):\n", args.retry_advised,
                options.advice.margin, rules.empty() ? "none" : rules.c_str());
    int wrong = all.wrong_accepted;
    for (int k = 0; k < args.retry_advised; ++k) {
      const Retries& rt = retries[k];
      wrong += rt.wrong_accepted;
      std::string again;
      for (const auto& [rule, count] : rt.refused) again += (again.empty() ? "" : ", ") + rule + " " + std::to_string(count);
      const std::vector<double>& q = rt.predicted_over_measured;
      std::printf(
          "Re-capture %d: %d refused with advice (%d expected to pass by their advice; %d left the view); registered %d, with max TRE "
          "< 1.5 mm %d (1x %d, 2x %d), accepted with max TRE >= 2 mm %d; refused again: %s. The advice's predicted spread / the "
          "re-capture's precision spread: median %.3f, 10th-90th percentile %.3f-%.3f (n %zu).\n",
          k + 1, rt.tried, rt.expected, rt.left_view, rt.registered, rt.good, rt.good_by_noise[0], rt.good_by_noise[1], rt.wrong_accepted,
          again.empty() ? "none" : again.c_str(), q.empty() ? 0.0 : median(q), q.empty() ? 0.0 : quantile(q, 0.1),
          q.empty() ? 0.0 : quantile(q, 0.9), q.size());
    }
    std::string by_rule;
    for (const auto& [rule, c] : advised_by_rule)
      by_rule += (by_rule.empty() ? "" : "; ") + rule + " " + std::to_string(c.advised) + " -> " + std::to_string(c.good);
    std::printf("First captures refused with advice, by rule -> registered < 1.5 mm by a re-capture: %s.\n",
                by_rule.empty() ? "none" : by_rule.c_str());
    int good = 0;
    for (int k = 1; k <= args.retry_advised + 1; ++k) {
      good += good_within[k];
      std::printf(
          "Protocol \"capture; if refused with advice, re-capture at the advised distance\", within %d captures: registered with max TRE "
          "< 1.5 mm %d of %d (%.1f %%)%s\n",
          k, good, all.captures, all.captures ? 100.0 * good / all.captures : 0.0,
          k == args.retry_advised + 1 ? (", accepted with max TRE >= 2 mm " + std::to_string(wrong) + ".").c_str() : ".");
    }
  }
  if (args.looks) {
    std::printf(
        "\nBy look (--looks; a capture counts in each of its looks; the protocol as above, within 1 / 2 / %d captures; accepted: "
        "the worst accepted fit of the capture's protocol):\n\n",
        args.retry_advised + 1);
    std::printf(
        "| look | captures | one capture < 1.5 mm | within 2 | within %d | accepted 1.5-2 mm | accepted >= 2 mm | first capture refused by "
        "|\n",
        args.retry_advised + 1);
    std::printf("|---|---|---|---|---|---|---|---|\n");
    for (const auto& [key, lt] : by_look) {
      int within[3] = {lt.good_at[1], 0, 0};
      within[1] = within[0] + (args.retry_advised >= 1 ? lt.good_at[2] : 0);
      within[2] = within[0];
      for (int k = 2; k <= args.retry_advised + 1; ++k) within[2] += lt.good_at[k];
      std::string refused;
      for (const auto& [rule, c] : lt.first_refused) refused += (refused.empty() ? "" : ", ") + rule + " " + std::to_string(c);
      auto share = [&lt](int c) {
        char text[32];
        std::snprintf(text, sizeof text, "%d (%.0f %%)", c, lt.captures ? 100.0 * c / lt.captures : 0.0);
        return std::string(text);
      };
      std::printf("| %s | %d | %s | %s | %s | %d | %d | %s |\n", key.c_str(), lt.captures, share(within[0]).c_str(),
                  share(within[1]).c_str(), share(within[2]).c_str(), lt.accepted_1_5_to_2, lt.wrong_accepted,
                  refused.empty() ? "-" : refused.c_str());
    }
  }
  return all.wrong_accepted == 0 && pct >= 95.0 ? 0 : 1;
}

int main(int argc, char** argv) { return study::guarded_main(run, argc, argv); }
