// Is `precision`'s predicted spread calibrated? (issue 8, docs/verdict.md "What `precision` bounds")
// Two modes.
//
// Repeated draws (default): at each of a fixed set of poses (distance, turn, noise, occluders),
// `--draws K` captures that differ only in their noise seed, each registered from the TRUE pose
// (RegisterOptions::given_pose: fine's own error, not the coarse stage's). Per pose, at each TRE
// target: the mean error over the draws (a bias of the fit), the scatter about it, and the
// predicted standard error (predicted_pose_covariance) at the worst target and at the worst of the
// verdict's probes. A calibrated model gives RMS error / predicted ~1 at every pose.
//
// A class (`--class YAW,PITCH,MM,NOISE,OCCLUDERS --seeds FIRST-LAST`, OCCLUDERS one of none, tube,
// tube+tape, tube+tape+drape): the captures of those seeds at that pose (the simulator's defaults
// otherwise: the tests' test::dressed), registered by the default pipeline and scored: how many
// accepted, how many of those at max TRE >= 2 mm, and their evidence. The session 8 tail class is
// `--class 30,20,670,2,tube --seeds 8101-8180`.
//
// Per pose also the cell chi2 of those fits (from the truth: what the misfit factor's null is meant
// to be where the face matches the CT rigidly) and the RMS error against `precision`'s spread
// (predicted x the misfit factor) at the verdict's cell_chi2_null and at `--null X` beside it.
// `--bare` drops every pose's occluders (same poses, same noise seeds): the CT's own skin alone.
//
//   build/bin/facereg_calibration_study [--draws K] [--seed S] [--precision-limit MM] [--cell-chi2-null X] [--null X] [--bare] [CT] >
//   calibration.md build/bin/facereg_calibration_study --class Y,P,MM,X,OCC --seeds A-B [--precision-limit MM] [--cell-chi2-null X] [CT]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "facereg/core/error.hpp"
#include "facereg/core/select.hpp"
#include "facereg/verdict/stability.hpp"
#include "sim_options.hpp"
#include "study_head.hpp"
#include "study_main.hpp"

using namespace facereg;

namespace {

// A pose as the tests dress one (test::dressed: the simulator's defaults otherwise), so that a class
// here is the same captures as a test's or a probe's of the same seeds.
using Pose = test::Dress;

// study::kOccluders level 0-3 on `d`: the tube, + tape, + a drape to the chin.
Pose with_occluders(Pose d, int level) {
  d.tube = level >= 1;
  d.tape = level >= 2;
  d.drape = level >= 3 ? DrapeEdge::kChin : DrapeEdge::kNone;
  return d;
}

struct Args {
  int draws = 12;
  uint64_t seed = 1;
  double other_null = 0.6;  ///< the misfit factor's null reported beside the verdict's
  bool bare = false;        ///< drop the poses' occluders
  bool has_class = false;
  Pose klass{};
  uint64_t first = 0, last = 0;
  std::string ct = study::sample_ct_path();
};

const char* const kUsage =
    "usage: facereg_calibration_study [--draws K] [--seed S] [--precision-limit MM] [--cell-chi2-null X] [--null X] [--bare] [CT]\n"
    "       facereg_calibration_study --class YAW,PITCH,MM,NOISE,OCCLUDERS --seeds FIRST-LAST [--precision-limit MM] [--cell-chi2-null X] "
    "[CT]";

int occluder_level(const std::string& name) {
  for (int l = 0; l < study::kOccluderLevels; ++l)
    if (name == study::kOccluders[l]) return l;
  study::usage_error("unknown occluders '" + name + "'", kUsage);
}

Pose parse_class(const std::string& text) {
  std::vector<std::string> f;
  for (size_t at = 0; at <= text.size();) {
    const size_t comma = std::min(text.find(',', at), text.size());
    f.push_back(text.substr(at, comma - at));
    at = comma + 1;
  }
  if (f.size() != 5) study::usage_error("--class takes YAW,PITCH,MM,NOISE,OCCLUDERS", kUsage);
  const Pose d{std::atof(f[0].c_str()), std::atof(f[1].c_str()), 0, std::atof(f[2].c_str()), std::atof(f[3].c_str())};
  return with_occluders(d, occluder_level(f[4]));
}

Args parse(int argc, char** argv, VerdictThresholds& verdict) {
  Args a;
  int unused_n = 0;
  study::parse_arguments(argc, argv, kUsage, a.ct, [&](const std::string& s, int& i) {
    if (study::parse_draw_option(argc, argv, i, unused_n, a.seed) || study::parse_precision_limit(argc, argv, i, verdict)) return true;
    if (s == "--bare") {
      a.bare = true;
      return true;
    }
    if (i + 1 >= argc) return false;
    if (s == "--draws") {
      a.draws = std::max(2, std::atoi(argv[++i]));
    } else if (s == "--null") {
      a.other_null = std::atof(argv[++i]);
    } else if (s == "--class") {
      a.klass = parse_class(argv[++i]);
      a.has_class = true;
    } else if (s == "--seeds") {
      const std::string range = argv[++i];
      const size_t dash = range.find('-');
      a.first = std::strtoull(range.c_str(), nullptr, 10);
      a.last = dash == std::string::npos ? a.first : std::strtoull(range.c_str() + dash + 1, nullptr, 10);
    } else {
      return false;
    }
    return true;
  });
  if (a.has_class && a.last < a.first) study::usage_error("--seeds FIRST-LAST", kUsage);
  return a;
}

// The predicted pose covariance of a finished fit, as register_capture forms it.
Matrix6 covariance_of(const CtModel& model, const Registration& r, const VerdictThresholds& t) {
  const std::vector<double> sigma = point_sigmas(r.noise, model.target, r.face_points, r.fine);
  return predicted_pose_covariance(model.target, r.face_points, r.fine, sigma, kept_points_per_patch(r.evidence, t, PatchUse::kPoseSpread),
                                   point_white_sigmas(r.noise, model.target, r.face_points, r.fine));
}

int run_class(const Args& a, const study::Head& head, const FaceDetector& detector, const RegisterOptions& options) {
  std::printf("Class %s, seeds %llu-%llu, precision limit %.3f mm\n\n", test::describe(a.klass).c_str(),
              static_cast<unsigned long long>(a.first), static_cast<unsigned long long>(a.last), options.verdict.max_predicted_spread_mm);
  std::printf(
      "| seed | verdict | max TRE (mm) | precision (mm) | predicted | misfit | jackknife | max TRE / precision "
      "|\n|---|---|---|---|---|---|---|---|\n");
  int n = 0, accepted = 0, wrong = 0, good = 0;
  double worst = 0;
  for (uint64_t seed = a.first; seed <= a.last; ++seed) {
    Simulation sim;
    try {
      sim = simulate(head.skin, test::dressed(a.klass, seed));
    } catch (const InputError&) {
      continue;
    }
    const Rigid& truth = sim.scene.pose.ct_to_camera;
    const study::Scored s = study::register_and_score(head.model, head.targets, sim, truth, detector, options);
    ++n;
    const Evidence& e = s.r.evidence;
    if (s.r.ok) {
      ++accepted;
      wrong += s.tre.max_mm >= 2.0;
      good += s.tre.max_mm < 1.5;
      worst = std::max(worst, s.tre.max_mm);
    }
    if (!s.has_fine) {
      std::printf("| %llu | %s | - | - | - | - | - | - |\n", static_cast<unsigned long long>(seed), s.outcome().c_str());
      continue;
    }
    std::printf("| %llu | %s | %.3f | %.3f | %.3f | %.2f | %.3f | %.2f |\n", static_cast<unsigned long long>(seed), s.outcome().c_str(),
                s.tre.max_mm, e.precision_spread_mm, e.predicted_spread_mm, e.misfit_factor, e.tre_spread_mm,
                e.precision_spread_mm > 0 ? s.tre.max_mm / e.precision_spread_mm : 0.0);
    std::fflush(stdout);
  }
  std::printf("\n%d captures; accepted %d (max TRE < 1.5 mm: %d); accepted with max TRE >= 2 mm: %d; worst accepted %.3f mm\n", n, accepted,
              good, wrong, worst);
  return wrong == 0 ? 0 : 1;
}

// Under the model: max over `targets` of |error| / (the spread at the worst target), for `draws`
// poses drawn from N(0, cov) (the fit's own covariance, rotation and translation together).
std::vector<double> model_max_ratios(const Matrix6& cov, const Rigid& ct_to_camera, const std::vector<Vec3>& targets, int draws,
                                     std::mt19937_64& rng) {
  const double s = spread_at_mm(cov, ct_to_camera, targets);
  const Eigen::LLT<Matrix6> llt(cov);
  std::vector<double> out;
  if (llt.info() != Eigen::Success || !(s > 0)) return out;
  std::normal_distribution<double> normal;
  std::vector<Vec3> p;
  for (const Vec3& t : targets) p.push_back(ct_to_camera * t);
  for (int d = 0; d < draws; ++d) {
    Eigen::Matrix<double, 6, 1> z;
    for (int k = 0; k < 6; ++k) z[k] = normal(rng);
    const Eigen::Matrix<double, 6, 1> xi = llt.matrixL() * z;
    double worst = 0;
    for (const Vec3& x : p) worst = std::max(worst, (xi.head<3>().cross(x) + xi.tail<3>()).norm());
    out.push_back(worst / s);
  }
  return out;
}

// The poses of the repeated draws: near and far, head-on and turned, 1x and 2x, bare and
// occluded (the session 8 tail class among them: yaw 30, pitch 20, 670 mm, 2x, tube).
const Pose kPoses[] = {
    {0, 0, 0, 450, 1},
    {0, 0, 0, 450, 2},
    {0, 0, 0, 650, 1},
    {0, 0, 0, 650, 2},
    with_occluders({-25, 10, 0, 550, 2}, 1),
    with_occluders({30, 20, 0, 670, 1}, 1),
    with_occluders({30, 20, 0, 670, 2}, 1),
    with_occluders({-35, -15, 0, 680, 2}, 2),
    {45, 0, 0, 600, 2},
    with_occluders({15, -20, 0, 500, 2}, 3),
    with_occluders({-15, 15, 0, 700, 2}, 3),
};

int run_draws(const Args& a, const study::Head& head, const FaceDetector& detector, const RegisterOptions& options) {
  const std::vector<Vec3>& targets = head.targets;
  std::printf(
      "| pose | fits | median max TRE | max TRE | RMS error at worst target | bias at worst target | scatter at worst target | "
      "predicted, worst target | predicted, worst probe | jackknife (median) | RMS / predicted (targets) | RMS / predicted (probes) | max "
      "TRE / predicted: measured median, 90th, max | the model's median, 90th, 99th, 99.9th | cell chi2: mean, median, 90th | RMS / "
      "precision spread, null %.2f | the same, null %.2f |\n",
      options.verdict.cell_chi2_null, a.other_null);
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  int pose_index = 0;
  for (const Pose& posed : kPoses) {
    const Pose p = a.bare ? with_occluders(posed, 0) : posed;
    std::vector<std::vector<Vec3>> err;  // [draw][target]
    std::vector<double> max_tre, pred_t, pred_p, jackknife, model, measured, chi2;
    std::mt19937_64 mc(7);
    for (int k = 0; k < a.draws; ++k) {
      Simulation sim;
      try {
        sim = simulate(head.skin,
                       test::dressed(p, a.seed * 1000003ull + 1000ull * static_cast<uint64_t>(pose_index) + static_cast<uint64_t>(k)));
      } catch (const InputError&) {
        continue;
      }
      const Rigid& truth = sim.scene.pose.ct_to_camera;
      RegisterOptions o = options;
      o.given_pose = truth;
      const study::Scored s = study::register_and_score(head.model, targets, sim, truth, detector, o);
      if (!s.has_fine || !s.r.fine.converged) continue;
      const Matrix6 cov = covariance_of(head.model, s.r, options.verdict);
      std::vector<Vec3> e;
      for (const Vec3& t : targets) e.push_back(s.r.fine.ct_to_camera * t - truth * t);
      err.push_back(std::move(e));
      max_tre.push_back(s.tre.max_mm);
      pred_t.push_back(spread_at_mm(cov, s.r.fine.ct_to_camera, targets));
      pred_p.push_back(spread_at_mm(cov, s.r.fine.ct_to_camera, head.model.probes));
      jackknife.push_back(s.r.evidence.tre_spread_mm);
      chi2.push_back(s.r.evidence.cell_chi2);
      measured.push_back(s.tre.max_mm / pred_t.back());
      for (double x : model_max_ratios(cov, s.r.fine.ct_to_camera, targets, 500, mc)) model.push_back(x);
    }
    ++pose_index;
    const double k = static_cast<double>(err.size());
    if (err.size() < 2) continue;
    double rms = 0, bias = 0, scatter = 0;
    for (size_t j = 0; j < targets.size(); ++j) {
      Vec3 mean = Vec3::Zero();
      double ss = 0;
      for (const auto& e : err) {
        mean += e[j] / k;
        ss += e[j].squaredNorm();
      }
      double sc = 0;
      for (const auto& e : err) sc += (e[j] - mean).squaredNorm();
      rms = std::max(rms, std::sqrt(ss / k));
      bias = std::max(bias, mean.norm());
      scatter = std::max(scatter, std::sqrt(sc / (k - 1)));
    }
    const double pt = median(pred_t), pp = median(pred_p);
    // precision's spread at the worst target: the predicted one times the misfit factor at `null`.
    auto precision_at = [&](double null) {
      std::vector<double> out;
      for (size_t d = 0; d < chi2.size(); ++d) out.push_back(pred_t[d] * std::sqrt(std::max(1.0, chi2[d] / null)));
      return median(out);
    };
    double chi2_mean = 0;
    for (double c : chi2) chi2_mean += c / static_cast<double>(chi2.size());
    std::printf(
        "| %s | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.2f | %.2f | %.2f, %.2f, "
        "%.2f | %.2f, %.2f, %.2f, %.2f | %.2f, %.2f, %.2f | %.2f | %.2f |\n",
        test::describe(p).c_str(), err.size(), median(max_tre), *std::max_element(max_tre.begin(), max_tre.end()), rms, bias, scatter, pt,
        pp, median(jackknife), rms / pt, rms / pp, median(measured), quantile(measured, 0.9),
        *std::max_element(measured.begin(), measured.end()), median(model), quantile(model, 0.9), quantile(model, 0.99),
        quantile(model, 0.999), chi2_mean, median(chi2), quantile(chi2, 0.9), rms / precision_at(options.verdict.cell_chi2_null),
        rms / precision_at(a.other_null));
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int run(int argc, char** argv) {
  RegisterOptions options;
  const Args args = parse(argc, argv, options.verdict);
  const FaceDetector detector;
  const study::Head head = study::load_head(args.ct, detector);
  return args.has_class ? run_class(args, head, detector, options) : run_draws(args, head, detector, options);
}

int main(int argc, char** argv) { return study::guarded_main(run, argc, argv); }
