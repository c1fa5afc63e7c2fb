// Variations the envelope never drew (brief, issue 8; docs/benchmarks.md): every threshold was
// tuned on the envelope's family (yaw +-60, pitch +-30, roll 0/+-20, 400-700 mm, occluders none /
// tube / tape / drape to the chin, noise 1x/2x, texture 0.3, 640x480, 1 mm depth units). Each row
// here changes one thing outside that family -- a noisier or differently correlated sensor, another
// resolution or depth unit, nearer or farther, turned further, other occluders, a deformed skin,
// another head, the wrong head -- over the same seeded draw of envelope captures (row 0 is that
// draw unchanged: a paired reference). A capture accepted with max TRE >= 2 mm is a bug; on the
// wrong-head rows there is no truth, and any acceptance is one.
// Depth: recorded at 1280x720 where the nearest skin is beyond its Min-Z, else at 848x480, as the
// envelope's --depth-mode auto (since session 13: before it, 1280x720 without Min-Z).
//
//   build/bin/facereg_variation_study [--n N] [--seed S] [--rows I,J,..] [--frames F] [--still] [--mri PATH] [--diagnose] [CT]
//
// --n captures per row (default 16); --rows only the listed rows (0-based, as printed);
// --frames F registers each capture from F frames of the still head fused (default 1; frame 0 is
// the same for every F); --still fuses only the leading frames the stillness check finds still
// (as `register` does by default: `--frames 10 --still` is its default path);
// --mri the second head (default ../shared/data/mri/T1_head_ext2.nii.gz beside the source);
// --diagnose adds every refusal's reason. Exit 1 when something wrong was accepted.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "facereg/core/error.hpp"
#include "facereg/core/select.hpp"
#include "study_head.hpp"
#include "study_main.hpp"

using namespace facereg;

namespace {

enum HeadId { kCt = 0, kMri = 1 };

// One variation: what is changed on top of the envelope capture (its own random stream, so the
// envelope's draw of poses stays aligned across rows), which head the camera sees and which
// model it is registered against.
struct Row {
  const char* name;
  std::function<void(SimulateOptions&, std::mt19937_64&, int)> vary;
  HeadId seen = kCt, model = kCt;
};

double signed_magnitude(double like, double lo, double hi, std::mt19937_64& rng) {
  return std::copysign(std::uniform_real_distribution<double>(lo, hi)(rng), like);
}

void nasal(SimulateOptions& o, TubeSide side) {
  o.tube = true;
  o.tube_from = TubeFrom::kNostril;
  o.tube_side = side;
}

std::vector<Row> rows() {
  const Vec3 skin_albedo(224, 172, 140);  // the simulator's skin (docs/simulator.md, "Colour")
  auto nothing = [](SimulateOptions&, std::mt19937_64&, int) {};
  return {
      {"envelope family (reference)", nothing},
      {"noise 3x", [](SimulateOptions& o, std::mt19937_64&, int) { o.noise = 3; }},
      {"noise texture 0.6", [](SimulateOptions& o, std::mt19937_64&, int) { o.noise_texture = 0.6; }},
      {"dropouts 7 %", [](SimulateOptions& o, std::mt19937_64&, int) { o.dropout = 0.07; }},
      {"correlation window 4 px", [](SimulateOptions& o, std::mt19937_64&, int) { o.stereo_window_px = 4; }},
      {"correlation window 12 px", [](SimulateOptions& o, std::mt19937_64&, int) { o.stereo_window_px = 12; }},
      {"1280x720 (D415 colour intrinsics)",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         o.width = 1280;
         o.height = 720;
       }},
      {"depth unit 0.1 mm", [](SimulateOptions& o, std::mt19937_64&, int) { o.depth_scale = 0.0001; }},
      {"300-350 mm",
       [](SimulateOptions& o, std::mt19937_64& g, int) { o.distance_mm = std::uniform_real_distribution<double>(300, 350)(g); }},
      {"800-900 mm",
       [](SimulateOptions& o, std::mt19937_64& g, int) { o.distance_mm = std::uniform_real_distribution<double>(800, 900)(g); }},
      {"yaw +-70..80", [](SimulateOptions& o, std::mt19937_64& g, int) { o.yaw_deg = signed_magnitude(o.yaw_deg, 70, 80, g); }},
      {"pitch +-30..40", [](SimulateOptions& o, std::mt19937_64& g, int) { o.pitch_deg = signed_magnitude(o.pitch_deg, 30, 40, g); }},
      {"tube 12 mm bent 80 deg to a side",
       [](SimulateOptions& o, std::mt19937_64&, int i) {
         o.tube = true;
         o.tube_diameter_mm = 12;
         o.tube_bend_deg = 80;
         o.tube_side = i % 2 ? TubeSide::kLeft : TubeSide::kRight;
       }},
      {"drape to the nose", [](SimulateOptions& o, std::mt19937_64&, int) { o.drape = DrapeEdge::kNose; }},
      {"eye pads", [](SimulateOptions& o, std::mt19937_64&, int) { o.eye_pads = true; }},
      {"headrest in view", [](SimulateOptions& o, std::mt19937_64&, int) { o.headrest = true; }},
      {"tube+tape+eye pads+drape to the chin",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         o.tube = o.tape = o.eye_pads = true;
         o.drape = DrapeEdge::kChin;
       }},
      {"tape the colour of skin",
       [skin_albedo](SimulateOptions& o, std::mt19937_64&, int) {
         o.tape = true;
         o.tape_colour = skin_albedo;
       }},
      {"skin deformed 1 mm RMS", [](SimulateOptions& o, std::mt19937_64&, int) { o.skin_deform_mm = 1.0; }},
      {"another head: the T1 MRI, its own model", nothing, kMri, kMri},
      {"wrong head: CT patient vs the T1 model", nothing, kCt, kMri},
      {"wrong head: T1 patient vs the CT model", nothing, kMri, kCt},
      // Two unseen things at once where each loosens the verdict: a smaller correlation window
      // makes the noise estimate read high and the cells hold more independent patches than the
      // verdict counts; 3x noise leaves the cell tests little power against a deformed face.
      {"skin deformed 0.5 mm RMS", [](SimulateOptions& o, std::mt19937_64&, int) { o.skin_deform_mm = 0.5; }},
      {"skin deformed 0.5 mm RMS + window 4 px",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         o.skin_deform_mm = 0.5;
         o.stereo_window_px = 4;
       }},
      {"skin deformed 0.75 mm RMS + window 4 px",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         o.skin_deform_mm = 0.75;
         o.stereo_window_px = 4;
       }},
      {"skin deformed 0.75 mm RMS + noise 3x",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         o.skin_deform_mm = 0.75;
         o.noise = 3;
       }},
      // Intubations our tube never drew (session 12): the tube taped at a corner of the mouth, a
      // nasotracheal tube standing off the nose, the cuff's pilot line, tape wound round the tube.
      // Each on every capture, with the capture's own tape and drape level and tube side.
      {"tube taped at a mouth corner",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         o.tube = true;
         o.tube_from = TubeFrom::kCorner;
       }},
      {"nasotracheal tube up over the nose", [](SimulateOptions& o, std::mt19937_64&, int) { nasal(o, TubeSide::kUp); }},
      {"nasotracheal tube to a side",
       [](SimulateOptions& o, std::mt19937_64&, int i) { nasal(o, i % 2 ? TubeSide::kLeft : TubeSide::kRight); }},
      {"tube with its pilot line",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         o.tube = true;
         o.pilot_line = true;
       }},
      {"tube wrapped in tape",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         o.tube = true;
         o.tube_wrap = true;
       }},
      {"nasotracheal tube up + pilot line + tape wrap",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         nasal(o, TubeSide::kUp);
         o.pilot_line = o.tube_wrap = true;
       }},
      // Maxillofacial surgery: the nose behind the tube and the eyes under pads, the upper-face
      // landmarks and the nose both gone.
      {"nasotracheal tube up + eye pads",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         nasal(o, TubeSide::kUp);
         o.eye_pads = true;
       }},
      // What the CT does not show and the operating room does (session 13): other skin tones (dlib's
      // contrast, the skin-colour model), other lamps (shading and cast shadows, or none at all),
      // hair standing off the skin with poor depth on it, a cap over the forehead coarse leans on,
      // shiny ointment, a sterile cover's haze over the lens with its noisier depth.
      {"skin tone medium (120,80,60)", [](SimulateOptions& o, std::mt19937_64&, int) { o.skin_colour = Vec3(120, 80, 60); }},
      {"skin tone dark (70,45,35)", [](SimulateOptions& o, std::mt19937_64&, int) { o.skin_colour = Vec3(70, 45, 35); }},
      {"overhead OR lamp (shadows)", [](SimulateOptions& o, std::mt19937_64&, int) { o.light = LightKind::kOverhead; }},
      {"side OR lamp (shadows)", [](SimulateOptions& o, std::mt19937_64&, int) { o.light = LightKind::kSide; }},
      {"flat shadowless light", [](SimulateOptions& o, std::mt19937_64&, int) { o.light = LightKind::kFlat; }},
      {"eyebrows + moustache", [](SimulateOptions& o, std::mt19937_64&, int) { o.eyebrows = o.moustache = true; }},
      {"full beard + moustache + eyebrows", [](SimulateOptions& o, std::mt19937_64&, int) { o.eyebrows = o.moustache = o.beard = true; }},
      {"surgical cap", [](SimulateOptions& o, std::mt19937_64&, int) { o.cap = true; }},
      {"ointment on eyes and lips", [](SimulateOptions& o, std::mt19937_64&, int) { o.ointment = true; }},
      {"sterile cover: haze 0.4 + noise 1.5x",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         o.haze = 0.4;
         o.noise *= 1.5;
       }},
      {"dark skin + beard + cap + side lamp",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         o.skin_colour = Vec3(70, 45, 35);
         o.eyebrows = o.moustache = o.beard = o.cap = true;
         o.light = LightKind::kSide;
       }},
      // Row 43 taken apart: dark hair on dark skin (the colour cannot tell them), the haze alone.
      {"dark skin + full beard + moustache + eyebrows",
       [](SimulateOptions& o, std::mt19937_64&, int) {
         o.skin_colour = Vec3(70, 45, 35);
         o.eyebrows = o.moustache = o.beard = true;
       }},
      {"haze 0.4 alone", [](SimulateOptions& o, std::mt19937_64&, int) { o.haze = 0.4; }},
  };
}

struct Tally {
  int captures = 0, out_of_view = 0, good = 0, accepted_1_5_to_2 = 0, accepted_wrong = 0, accepted = 0;
  std::map<std::string, int> refused;  // rule (or stage) -> count
  std::vector<double> seconds;
};

struct Args {
  int n = 16;
  uint64_t seed = 1;
  std::vector<int> only;
  int frames = 1;
  bool still = false;
  bool diagnose = false;
  std::string ct = study::sample_ct_path();
  std::string mri = std::string(FACEREG_SOURCE_DIR) + "/../shared/data/mri/T1_head_ext2.nii.gz";
};

const char* const kUsage =
    "usage: facereg_variation_study [--n N] [--seed S] [--rows I,J,..] [--frames F] [--still] [--mri PATH] [--diagnose] [CT]";

Args parse(int argc, char** argv) {
  Args a;
  study::parse_arguments(argc, argv, kUsage, a.ct, [&](const std::string& s, int& i) {
    if (study::parse_draw_option(argc, argv, i, a.n, a.seed)) return true;
    if (s == "--diagnose")
      a.diagnose = true;
    else if (s == "--mri" && i + 1 < argc)
      a.mri = argv[++i];
    else if (s == "--rows" && i + 1 < argc)
      a.only = study::parse_index_list(argv[++i]);
    else if (s == "--frames" && i + 1 < argc)
      a.frames = std::clamp(std::atoi(argv[++i]), 1, 100);
    else if (s == "--still")
      a.still = true;
    else
      return false;
    return true;
  });
  return a;
}

std::string refusals(const std::map<std::string, int>& m) {
  std::vector<std::pair<int, std::string>> v;
  for (const auto& [rule, count] : m) v.push_back({-count, rule});
  std::sort(v.begin(), v.end());
  std::string out;
  for (const auto& [count, rule] : v) out += (out.empty() ? "" : ", ") + rule + " " + std::to_string(-count);
  return out.empty() ? "-" : out;
}

}  // namespace

int run(int argc, char** argv) {
  const Args args = parse(argc, argv);
  const std::vector<Row> all_rows = rows();
  auto wanted = [&](int r) { return args.only.empty() || std::find(args.only.begin(), args.only.end(), r) != args.only.end(); };
  bool need_mri = false;
  for (int r = 0; r < static_cast<int>(all_rows.size()); ++r)
    need_mri |= wanted(r) && (all_rows[r].seen == kMri || all_rows[r].model == kMri);
  const FaceDetector detector;
  // Both heads as register --ct prepares them.
  std::vector<study::Head> heads;
  heads.push_back(study::load_head(args.ct, detector));
  if (need_mri) heads.push_back(study::load_head(args.mri, detector));
  const RegisterOptions options;

  std::printf("| row | # | yaw | pitch | roll | mm | occluders | noise | path | verdict | TRE mean / max (mm) | noise scale | s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<Tally> tallies(all_rows.size());
  int cut_short = 0;
  for (int ri = 0; ri < static_cast<int>(all_rows.size()); ++ri) {
    if (!wanted(ri)) continue;
    const Row& row = all_rows[ri];
    const bool truth = row.seen == row.model;  // the wrong head has no true pose
    const study::Head& seen = heads[row.seen];
    const study::Head& model = heads[row.model];
    Tally& t = tallies[ri];
    std::mt19937_64 rng(args.seed);  // the same envelope captures in every row
    for (int i = 0; i < args.n; ++i) {
      SimulateOptions so = study::drawn_pose(rng, args.seed, i);
      const int level = i % study::kOccluderLevels;
      so.noise = (i / study::kOccluderLevels) % 2 ? 2.0 : 1.0;
      study::dress(so, level, rng);
      std::mt19937_64 own(args.seed * 7919 + static_cast<uint64_t>(ri) * 1000003 + static_cast<uint64_t>(i));
      row.vary(so, own, i);
      choose_user_depth_mode(so);  // as the envelope's auto: 848x480 where 1280x720's Min-Z cuts the nose
      so.frames = args.frames;
      Simulation sim;
      try {
        sim = simulate(seen.skin, so);
      } catch (const InputError&) {
        ++t.out_of_view;
        continue;
      }
      const double still_s = args.still ? study::keep_still_frames(sim, cut_short) : 0.0;
      study::Scored s = study::register_and_score(model.model, model.targets, sim, sim.scene.pose.ct_to_camera, detector, options);
      s.seconds += still_s;
      ++t.captures;
      t.seconds.push_back(s.seconds);
      if (s.r.ok) {
        ++t.accepted;
        if (!truth || s.tre.max_mm >= 2.0)
          ++t.accepted_wrong;
        else if (s.tre.max_mm >= 1.5)
          ++t.accepted_1_5_to_2;
        else
          ++t.good;
      } else {
        ++t.refused[s.outcome()];
      }
      char tre[48] = "-";
      if (s.has_fine && truth) std::snprintf(tre, sizeof tre, "%.2f / %.2f", s.tre.mean_mm, s.tre.max_mm);
      std::string occ = study::kOccluders[level];
      if (so.tube && level == 0) occ = "tube";
      if (so.tube && so.tube_from != TubeFrom::kLips)
        occ += std::string("(") + to_string(so.tube_from) + "," + to_string(so.tube_side) + ")";
      if (so.pilot_line) occ += "+pilot";
      if (so.tube_wrap) occ += "+wrap";
      if (so.eye_pads) occ += "+pads";
      if (so.headrest) occ += "+headrest";
      if (so.drape == DrapeEdge::kNose) occ += "+drape(nose)";
      if (so.eyebrows) occ += "+brows";
      if (so.moustache) occ += "+moustache";
      if (so.beard) occ += "+beard";
      if (so.cap) occ += "+cap";
      if (so.ointment) occ += "+ointment";
      std::printf("| %d | %d | %+.0f | %+.0f | %+.0f | %.0f | %s | %.0fx | %s | %s | %s | %.2f | %.2f |\n", ri, i, so.yaw_deg, so.pitch_deg,
                  so.roll_deg, so.distance_mm, occ.c_str(), so.noise,
                  s.r.camera_landmarks.path.empty() ? "-" : s.r.camera_landmarks.path.c_str(),
                  s.r.ok ? "ok" : ("refused (" + s.outcome() + ")").c_str(), tre, s.r.noise.scale, s.seconds);
      if (args.diagnose && !s.r.ok) std::printf("|   | | diag: why: %s |\n", s.r.reason.c_str());
      if (args.diagnose && s.has_fine)
        std::printf(
            "|   | | diag: inliers %.3f noise ratio %.2f chi2 %.2f max cell z %.2f spread %.2f (predicted %.2f) precision %.2f %s |\n",
            s.r.evidence.inlier_fraction, s.r.evidence.noise_ratio, s.r.evidence.cell_chi2, s.r.evidence.max_cell_bias_z,
            s.r.evidence.tre_spread_mm, s.r.evidence.predicted_spread_mm, s.r.evidence.precision_spread_mm,
            study::overlap_text(s.r.evidence).c_str());
      std::fflush(stdout);
    }
  }

  std::printf(
      "\n| variation | captures | registered, max TRE < 1.5 mm | accepted, 1.5-2 mm | **accepted, >= 2 mm** | refused (by rule) | median s "
      "|\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  int wrong = 0;
  for (int ri = 0; ri < static_cast<int>(all_rows.size()); ++ri) {
    if (!wanted(ri)) continue;
    const Tally& t = tallies[ri];
    const bool truth = all_rows[ri].seen == all_rows[ri].model;
    wrong += t.accepted_wrong;
    char skipped[48] = "";
    if (t.out_of_view) std::snprintf(skipped, sizeof skipped, " (+%d out of view)", t.out_of_view);
    std::printf("| %s | %d%s | %s | %s | %d | %s | %.2f |\n", all_rows[ri].name, t.captures, skipped,
                truth ? std::to_string(t.good).c_str() : "-", truth ? std::to_string(t.accepted_1_5_to_2).c_str() : "-", t.accepted_wrong,
                refusals(t.refused).c_str(), median(t.seconds));
  }
  if (args.frames > 1)
    std::printf("\nFrames per capture: %d%s; %d captures fused fewer.\n", args.frames,
                args.still ? ", the leading still run fused (--still)" : "", cut_short);
  std::printf("\nAccepted with max TRE >= 2 mm (or the wrong head accepted): %d.\n", wrong);
  return wrong == 0 ? 0 : 1;
}

int main(int argc, char** argv) { return study::guarded_main(run, argc, argv); }
