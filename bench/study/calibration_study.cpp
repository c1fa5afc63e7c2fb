// Is `precision`'s predicted spread calibrated? (issue 8, docs/verdict.md "What `precision` bounds")
// Three modes.
//
// Repeated draws (default): at each of a fixed set of poses (distance, turn, noise, occluders),
// `--draws K` captures that differ only in their noise seed, each registered from the TRUE pose
// (RegisterOptions::given_pose: fine's own error, not the coarse stage's). Per pose, at each TRE
// target: the mean error over the draws (a bias of the fit), the scatter about it, and the
// predicted standard error (predicted_pose_covariance) at the worst target and at the worst of the
// verdict's probes. A calibrated model gives RMS error / predicted ~1 at every pose; the model's
// own 5th-95th percentile of that statistic at K draws says how far from 1 chance alone reaches
// (K = 24: 0.85-1.17), and the errors whitened by each fit's covariance (mean variance 1 when
// calibrated) use all six directions. `--pose Y,P,MM,X,OCC[,UNIT_MM]` (repeatable) replaces the
// fixed poses (draw seeds by position in the list); `--model-sigma MM` changes the CT model floor
// the noise model assumes and `--skin-deform MM` / `--skin-offset MM` give the draws a CT model
// error (issue 8, session 10: what over-predicts at 1x, docs/verdict.md "The 1x over-prediction").
//
// Sigmas (`--sigmas`, the same poses and draws): per incidence bin, the noise model's grazing
// factor against the simulator's at the same pixels, the depth error the captures hold there, and
// the fit's residuals over their sigma_i.
//
// Offset (`--offset-model [--skin-offset MM]`, the same poses, each draw fitted with and without
// the offset): a uniform skin offset's bias of the pose, linearised from the fit's own Jacobian,
// against the measured one, and the predicted spread with the offset fitted as a 7th parameter.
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
//   calibration.md
//   build/bin/facereg_calibration_study --class Y,P,MM,X,OCC --seeds A-B [--precision-limit MM] [--cell-chi2-null X] [CT]
//   build/bin/facereg_calibration_study --sigmas --draws 12 --pose -40,20,680,1,none [CT]
//   build/bin/facereg_calibration_study --offset-model --skin-offset 0.4 --draws 8 [CT]
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "../../src/core/rigid_step.hpp"
#include "../../src/verdict/noise_sandwich.hpp"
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

// test::describe, with the depth unit when it is not the D415's 1 mm.
std::string label(const Pose& p) {
  std::string s = test::describe(p);
  if (p.depth_scale != 0.001) s += " unit " + std::to_string(p.depth_scale * 1000.0).substr(0, 5) + " mm";
  return s;
}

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
  bool sigmas = false;        ///< --sigmas: the per-point sigma against the simulator's, by incidence
  bool offset_model = false;  ///< --offset-model: a uniform skin offset, linearised, against the measured (issue 8)
  bool offset_cause = false;  ///< --offset-cause: what the offset a 7-parameter fit reads is made of (issue 8)
  Pose klass{};
  uint64_t first = 0, last = 0;
  double model_sigma_mm = -1;  ///< --model-sigma: the CT model's error floor the noise model assumes (a diagnostic; < 0 = the head's)
  /// --skin-deform / --skin-offset / --skin-wavelength: a CT model error in the draws (SimulateOptions; wavelength 0: the simulator's)
  double skin_deform_mm = 0, skin_offset_mm = 0, skin_wavelength_mm = 0;
  std::vector<Pose> poses;  ///< --pose (repeatable): the draws' poses instead of kPoses
  std::string ct = study::sample_ct_path();
};

const char* const kUsage =
    "usage: facereg_calibration_study [--draws K] [--seed S] [--pose YAW,PITCH,MM,NOISE,OCCLUDERS[,UNIT_MM]]... [--model-sigma MM]\n"
    "           [--skin-deform MM [--skin-wavelength MM]] [--skin-offset MM] [--precision-limit MM] [--cell-chi2-null X] [--null X]\n"
    "           [--bare] [CT]\n"
    "       facereg_calibration_study --sigmas [--draws K] [--pose ...]... [CT]\n"
    "       facereg_calibration_study --offset-model [--skin-offset MM] [--draws K] [--pose ...]... [CT]\n"
    "       facereg_calibration_study --offset-cause [--skin-offset MM] [--draws K] [--bare] [--pose ...]... [CT]\n"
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
  if (f.size() != 5 && f.size() != 6) study::usage_error("--class and --pose take YAW,PITCH,MM,NOISE,OCCLUDERS[,DEPTH_UNIT_MM]", kUsage);
  Pose d{std::atof(f[0].c_str()), std::atof(f[1].c_str()), 0, std::atof(f[2].c_str()), std::atof(f[3].c_str())};
  if (f.size() == 6) d.depth_scale = std::atof(f[5].c_str()) / 1000.0;  // the depth unit: quantisation's share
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
    if (s == "--sigmas") {
      a.sigmas = true;
      return true;
    }
    if (s == "--offset-model") {
      a.offset_model = true;
      return true;
    }
    if (s == "--offset-cause") {
      a.offset_cause = true;
      return true;
    }
    if (i + 1 >= argc) return false;
    if (s == "--draws") {
      a.draws = std::max(2, std::atoi(argv[++i]));
    } else if (s == "--null") {
      a.other_null = std::atof(argv[++i]);
    } else if (s == "--model-sigma") {
      a.model_sigma_mm = std::atof(argv[++i]);
    } else if (s == "--skin-deform") {
      a.skin_deform_mm = std::atof(argv[++i]);
    } else if (s == "--skin-wavelength") {
      a.skin_wavelength_mm = std::atof(argv[++i]);
    } else if (s == "--skin-offset") {
      a.skin_offset_mm = std::atof(argv[++i]);
    } else if (s == "--pose") {
      a.poses.push_back(parse_class(argv[++i]));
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

// The fit's pose error in predicted_pose_covariance's coordinates: fit = (x -> x + w x x + t) after
// the truth, in the camera frame.
Eigen::Matrix<double, 6, 1> pose_error(const Rigid& fit, const Rigid& truth) {
  const Rigid e = fit * truth.inverse();
  const Eigen::AngleAxisd aa(e.linear());
  Eigen::Matrix<double, 6, 1> xi;
  xi << aa.angle() * aa.axis(), e.translation();
  return xi;
}

// Each fit's error whitened by its own predicted covariance (L^-1 xi, cov = L L^T): calibrated, the
// whitened errors have covariance I in every direction. Their empirical covariance's eigenvalues
// (about zero), smallest first -- a scale error moves all six, a wrong shape one or two -- and the
// smallest's direction as a pose motion of one standard error of the mean covariance: rotation
// (deg, camera axes) and translation at `centre` (mm, camera axes).
struct Whitened {
  Eigen::Matrix<double, 6, 1> variances = Eigen::Matrix<double, 6, 1>::Zero();
  Vec3 rotation_deg = Vec3::Zero(), translation_mm = Vec3::Zero();
};
Whitened whitened(const std::vector<Matrix6>& covs, const std::vector<Eigen::Matrix<double, 6, 1>>& errors, const Vec3& centre) {
  Whitened w;
  Matrix6 m = Matrix6::Zero(), mean_cov = Matrix6::Zero();
  int n = 0;
  for (size_t k = 0; k < covs.size(); ++k) {
    const Eigen::LLT<Matrix6> llt(covs[k]);
    if (llt.info() != Eigen::Success) continue;
    const Eigen::Matrix<double, 6, 1> z = llt.matrixL().solve(errors[k]);
    m += z * z.transpose();
    mean_cov += covs[k];
    ++n;
  }
  if (n == 0) return w;
  const Eigen::SelfAdjointEigenSolver<Matrix6> eig(m / n);
  w.variances = eig.eigenvalues();
  const Eigen::LLT<Matrix6> llt(mean_cov / n);
  const Eigen::Matrix<double, 6, 1> xi = llt.matrixL() * eig.eigenvectors().col(0);
  w.rotation_deg = xi.head<3>() * 180 / M_PI;
  w.translation_mm = xi.tail<3>() + xi.head<3>().cross(centre);
  return w;
}

// Under the model, the sampling spread of this table's own statistic: `reps` times, one error per
// fit drawn from that fit's covariance, the RMS over the fits at the worst target over the median
// predicted spread there. Its 5th and 95th percentiles: a pose's measured RMS / predicted outside
// them is a miscalibration; inside, K draws cannot tell it from 1 (K = 24: about +-0.2).
std::pair<double, double> model_rms_ratio_interval(const std::vector<Matrix6>& covs, const std::vector<Rigid>& poses,
                                                   const std::vector<Vec3>& targets, double predicted, int reps, std::mt19937_64& rng) {
  std::vector<Eigen::Matrix<double, 6, 6>> chol;
  for (const Matrix6& c : covs) {
    const Eigen::LLT<Matrix6> llt(c);
    if (llt.info() != Eigen::Success) return {0, 0};
    chol.push_back(llt.matrixL());
  }
  std::normal_distribution<double> normal;
  std::vector<double> ratios;
  for (int rep = 0; rep < reps; ++rep) {
    std::vector<double> ss(targets.size(), 0.0);
    for (size_t k = 0; k < chol.size(); ++k) {
      Eigen::Matrix<double, 6, 1> z;
      for (int i = 0; i < 6; ++i) z[i] = normal(rng);
      const Eigen::Matrix<double, 6, 1> xi = chol[k] * z;
      for (size_t j = 0; j < targets.size(); ++j) ss[j] += (xi.head<3>().cross(poses[k] * targets[j]) + xi.tail<3>()).squaredNorm();
    }
    ratios.push_back(std::sqrt(*std::max_element(ss.begin(), ss.end()) / static_cast<double>(chol.size())) / predicted);
  }
  return {quantile(ratios, 0.05), quantile(ratios, 0.95)};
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

// The draws' poses: --pose's, else kPoses.
std::vector<Pose> poses_of(const Args& a) { return a.poses.empty() ? std::vector<Pose>(std::begin(kPoses), std::end(kPoses)) : a.poses; }

// Draw k of the pose_index-th pose `p`: the simulator's options (with the CT model error asked
// for), the capture, and its fit from the true pose (fine's own error). ok = false: the simulator
// refused the pose.
struct Draw {
  SimulateOptions options;
  Simulation sim;
  study::Scored scored;
  bool ok = false;
};
Draw draw_from_truth(const Args& a, const study::Head& head, const Pose& p, int pose_index, int k, const FaceDetector& detector,
                     const RegisterOptions& options) {
  Draw d;
  d.options = test::dressed(p, a.seed * 1000003ull + 1000ull * static_cast<uint64_t>(pose_index) + static_cast<uint64_t>(k));
  d.options.skin_deform_mm = a.skin_deform_mm;
  d.options.skin_offset_mm = a.skin_offset_mm;
  if (a.skin_wavelength_mm > 0) d.options.skin_deform_wavelength_mm = a.skin_wavelength_mm;
  try {
    d.sim = simulate(head.skin, d.options);
  } catch (const InputError&) {
    return d;
  }
  RegisterOptions o = options;
  o.given_pose = d.sim.scene.pose.ct_to_camera;
  d.scored = study::register_and_score(head.model, head.targets, d.sim, d.sim.scene.pose.ct_to_camera, detector, o);
  d.ok = true;
  return d;
}

int run_draws(const Args& a, const study::Head& head, const FaceDetector& detector, const RegisterOptions& options) {
  const std::vector<Vec3>& targets = head.targets;
  std::printf(
      "| pose | fits | median max TRE | max TRE | RMS error at worst target | bias at worst target | scatter at worst target | "
      "predicted, worst target | predicted, worst probe | jackknife (median) | RMS / predicted (targets) | the model's 5th-95th of it | "
      "RMS / predicted (probes) | max "
      "TRE / predicted: measured median, 90th, max | the model's median, 90th, 99th, 99.9th | noise scale: measured, used (median) | "
      "noise patch scale (median) | whitened error variance: mean: 6 directions | whitened mean error: rotation (deg), translation (mm) | "
      "cell chi2: mean, median, 90th | RMS / precision spread, null %.2f | the same, null %.2f |\n",
      options.verdict.cell_chi2_null, a.other_null);
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  int pose_index = 0;
  const std::vector<Pose> poses = poses_of(a);
  for (const Pose& posed : poses) {
    const Pose p = a.bare ? with_occluders(posed, 0) : posed;
    std::vector<std::vector<Vec3>> err;  // [draw][target]
    std::vector<double> max_tre, pred_t, pred_p, jackknife, model, measured, raw_scale, used_scale, patch_scale, chi2;
    std::vector<Matrix6> covs;
    std::vector<Rigid> fitted;
    std::vector<Eigen::Matrix<double, 6, 1>> errors;
    std::mt19937_64 mc(7);
    for (int k = 0; k < a.draws; ++k) {
      const Draw d = draw_from_truth(a, head, p, pose_index, k, detector, options);
      if (!d.ok) continue;
      const Rigid& truth = d.sim.scene.pose.ct_to_camera;
      const study::Scored& s = d.scored;
      if (!s.has_fine || !s.r.fine.converged) continue;
      const Matrix6 cov = covariance_of(head.model, s.r, options.verdict);
      covs.push_back(cov);
      fitted.push_back(s.r.fine.ct_to_camera);
      errors.push_back(pose_error(s.r.fine.ct_to_camera, truth));
      std::vector<Vec3> e;
      for (const Vec3& t : targets) e.push_back(s.r.fine.ct_to_camera * t - truth * t);
      err.push_back(std::move(e));
      max_tre.push_back(s.tre.max_mm);
      pred_t.push_back(spread_at_mm(cov, s.r.fine.ct_to_camera, targets));
      pred_p.push_back(spread_at_mm(cov, s.r.fine.ct_to_camera, head.model.probes));
      jackknife.push_back(s.r.evidence.tre_spread_mm);
      chi2.push_back(s.r.evidence.cell_chi2);
      measured.push_back(s.tre.max_mm / pred_t.back());
      raw_scale.push_back(s.r.noise.measured_scale);
      used_scale.push_back(s.r.noise.scale);
      patch_scale.push_back(s.r.evidence.noise_patch_scale);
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
    const auto [lo, hi] = model_rms_ratio_interval(covs, fitted, targets, pt, 400, mc);
    Vec3 centre = Vec3::Zero();
    for (const Vec3& t : targets) centre += fitted.front() * t / static_cast<double>(targets.size());
    const Whitened wh = whitened(covs, errors, centre);
    const Eigen::Matrix<double, 6, 1>& wv = wh.variances;
    std::printf(
        "| %s | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.2f | %.2f-%.2f | %.2f | %.2f, %.2f, "
        "%.2f | %.2f, %.2f, %.2f, %.2f | %.2f, %.2f | %.2f | %.2f: %.2f %.2f %.2f %.2f %.2f %.2f | (%+.3f %+.3f %+.3f), (%+.3f %+.3f "
        "%+.3f) | %.2f, %.2f, %.2f | %.2f | %.2f |\n",
        label(p).c_str(), err.size(), median(max_tre), *std::max_element(max_tre.begin(), max_tre.end()), rms, bias, scatter, pt, pp,
        median(jackknife), rms / pt, lo, hi, rms / pp, median(measured), quantile(measured, 0.9),
        *std::max_element(measured.begin(), measured.end()), median(model), quantile(model, 0.9), quantile(model, 0.99),
        quantile(model, 0.999), median(raw_scale), median(used_scale), median(patch_scale), wv.mean(), wv[0], wv[1], wv[2], wv[3], wv[4],
        wv[5], wh.rotation_deg.x(), wh.rotation_deg.y(), wh.rotation_deg.z(), wh.translation_mm.x(), wh.translation_mm.y(),
        wh.translation_mm.z(), chi2_mean, median(chi2), quantile(chi2, 0.9), rms / precision_at(options.verdict.cell_chi2_null),
        rms / precision_at(a.other_null));
    std::fflush(stdout);
  }
  return 0;
}

// --sigmas: per incidence bin (the model's, from the CT normal fine matched under the true pose),
// over the fit's matched points of `draws` captures per pose: the model's grazing factor and the
// simulator's (its own rendered normal at the point's pixel), the depth error the capture holds
// there (captured - rendered z, quantisation taken out, over the datasheet sigma_z: the grazing
// factor the sensor really applied), the fit's residual over its sigma_i (1.4826 MAD: what the
// verdict's noise_ratio reads), and each bin's share of the pose information (trace of the
// rotation block of sum J J^T / sigma_i^2).
int run_sigmas(const Args& a, const study::Head& head, const FaceDetector& detector, const RegisterOptions& options) {
  const double edges[] = {0, 20, 40, 50, 60, 65, 70, 75, 90};
  constexpr int kBins = 8;
  std::printf(
      "| pose | incidence (deg) | points | model grazing | simulator grazing | depth error / datasheet sigma_z | residual / sigma_i (MAD) "
      "| "
      "residual RMS / sigma_i | share of the information |\n|---|---|---|---|---|---|---|---|---|\n");
  const std::vector<Pose> poses = poses_of(a);
  int pose_index = 0;
  for (const Pose& p : poses) {
    struct Bin {
      double model_g = 0, sim_g = 0, err2_over = 0, info = 0, res2 = 0;
      std::vector<double> res;
      size_t n = 0;
    };
    std::array<Bin, kBins> bins{};
    double info_all = 0;
    for (int k = 0; k < a.draws; ++k) {
      const Draw d = draw_from_truth(a, head, p, pose_index, k, detector, options);
      if (!d.ok) continue;
      const SimulateOptions& so = d.options;
      const Simulation& sim = d.sim;
      const study::Scored& s = d.scored;
      if (!s.has_fine) continue;
      const Registration& r = s.r;
      const SimulatedScene& sc = sim.scene;
      const double unit = so.depth_scale * 1000.0;
      const Mat3 rot = r.fine.ct_to_camera.linear();
      for (size_t i = 0; i < r.face_points.size() && i < r.fine.match.size(); ++i) {
        const int m = r.fine.match[i];
        if (m < 0 || i >= r.fine.point_sigma_mm.size() || !(r.fine.point_sigma_mm[i] > 0)) continue;
        const Vec3& x = r.face_points[i];
        const Vec3 n = rot * head.model.target.normals[m].cast<double>();
        const double cos_model = std::max(std::abs(n.dot(x)) / (x.norm() * n.norm()), 1e-3);
        const double inc = std::acos(std::min(1.0, cos_model)) * 180 / M_PI;
        const Eigen::Vector2d uv = sc.camera.project(x);
        const int px = static_cast<int>(std::lround(uv.x())), py = static_cast<int>(std::lround(uv.y()));
        if (px < 0 || py < 0 || px >= sc.camera.width || py >= sc.camera.height) continue;
        const Vec3 ray = sc.camera.unproject(px, py, 1.0).normalized();
        const double cos_sim = std::max(1e-6, -static_cast<double>(sc.normal(px, py).cast<double>().dot(ray)));
        const double z_true = sc.depth(px, py);
        const double z_seen = sim.frames[0].depth(px, py) * unit;
        const double sd = d415_depth_rms_mm(z_true, so);
        int b = 0;
        while (b + 1 < kBins && inc >= edges[b + 1]) ++b;
        Bin& bin = bins[b];
        const double sigma = r.fine.point_sigma_mm[i];
        ++bin.n;
        bin.model_g += std::min(1.0 / cos_model, r.noise.grazing_cap);
        bin.sim_g += std::min(1.0 / cos_sim, so.grazing_noise_cap);
        bin.err2_over += ((z_seen - z_true) * (z_seen - z_true) - unit * unit / 12) / (sd * sd);
        const double res = r.fine.residual_mm[i] / sigma;
        bin.res.push_back(res);
        bin.res2 += res * res;
        const double w = x.cross(n).squaredNorm() / (sigma * sigma);
        bin.info += w;
        info_all += w;
      }
    }
    ++pose_index;
    for (int b = 0; b < kBins; ++b) {
      Bin& bin = bins[b];
      if (bin.n == 0) continue;
      const double n = static_cast<double>(bin.n);
      const double med = median(bin.res);
      std::vector<double> dev;
      for (double v : bin.res) dev.push_back(std::abs(v - med));
      std::printf("| %s | %.0f-%.0f | %zu | %.2f | %.2f | %.2f | %.2f | %.2f | %.3f |\n", label(p).c_str(), edges[b], edges[b + 1], bin.n,
                  bin.model_g / n, bin.sim_g / n, std::sqrt(std::max(0.0, bin.err2_over / n)), 1.4826 * median(dev),
                  std::sqrt(bin.res2 / n), info_all > 0 ? bin.info / info_all : 0.0);
    }
    std::fflush(stdout);
  }
  return 0;
}

// --offset-model (issue 8, docs/verdict.md "A CT that is not the patient's skin"): what a uniform
// offset d of the camera's skin along the CT normals does to the fine pose, linearised from each
// clean fit's own Jacobian, and what fitting d beside the pose (a 7th column, -1 for every point)
// would cost in precision. The residual n.(x - p) with p = x + d n is J xi - d: the 6-DoF fit
// absorbs it as xi = -H_pp^-1 h_po d (h_po = J^T W (-1)); the 7-parameter fit's pose block of its
// sandwich covariance against the 6-parameter one is the price. Weights and noise as
// predicted_pose_covariance's (inliers |r| <= 3 sigma_i, 1 / sigma_i^2, the patch sandwich).
struct OffsetModel {
  Matrix6 cov6 = Matrix6::Zero(), cov7 = Matrix6::Zero();                         ///< pose covariance without / with d fitted
  Eigen::Matrix<double, 6, 1> bias_per_mm = Eigen::Matrix<double, 6, 1>::Zero();  ///< the pose's motion per mm of offset
  double offset_sd_mm = 0;                                                        ///< d's own standard error when fitted
  Rigid refit = Rigid::Identity();   ///< one weighted Gauss-Newton step of the 7-parameter fit from this fit's pose
  double offset_mm = 0;              ///< the d that step fits (the camera's skin outside the CT's, mm)
  Rigid refit6 = Rigid::Identity();  ///< the same step with d held at 0: what the change of weights alone moves
};
OffsetModel offset_model(const CtModel& model, const Registration& r, const VerdictThresholds& t) {
  using Mat7 = Eigen::Matrix<double, 7, 7>;
  const std::vector<double> sigma = point_sigmas(r.noise, model.target, r.face_points, r.fine);
  const std::vector<double> white = point_white_sigmas(r.noise, model.target, r.face_points, r.fine);
  const double per_patch = std::max(1.0, kept_points_per_patch(r.evidence, t, PatchUse::kPoseSpread));
  NoiseSandwich<7> fit(per_patch);  // the verdict's own count of the noise (predicted_pose_covariance's)
  Eigen::Matrix<double, 7, 1> grad = Eigen::Matrix<double, 7, 1>::Zero();
  const Mat3 rot = r.fine.ct_to_camera.linear();
  for (size_t i = 0; i < r.face_points.size() && i < r.fine.match.size() && i < sigma.size(); ++i) {
    const int m = r.fine.match[i];
    if (m < 0 || !(std::abs(r.fine.residual_mm[i]) <= 3.0 * sigma[i])) continue;
    const Vec3 x = r.fine.ct_to_camera * model.target.points[m].cast<double>();
    const Vec3 n = rot * model.target.normals[m].cast<double>();
    Eigen::Matrix<double, 7, 1> j;
    j << x.cross(n), n, -1.0;
    fit.add(j, sigma[i], i < white.size() ? white[i] : 0.0);
    grad += j * (-r.fine.residual_mm[i] / (sigma[i] * sigma[i]));  // fine's residual is n.(p - x), camera side
  }
  OffsetModel o;
  const Eigen::LDLT<Matrix6> h6(fit.info.topLeftCorner<6, 6>());
  o.cov6 = sandwich_covariance(h6, Matrix6(fit.meat.topLeftCorner<6, 6>()));
  o.bias_per_mm = -h6.solve(fit.info.topRightCorner<6, 1>());
  const Eigen::LDLT<Mat7> h7(fit.info);
  const Mat7 cov7 = sandwich_covariance(h7, fit.meat);
  o.cov7 = cov7.topLeftCorner<6, 6>();
  o.offset_sd_mm = std::sqrt(cov7(6, 6));
  const Eigen::Matrix<double, 7, 1> step = -h7.solve(grad);
  auto moved = [&](const Eigen::Matrix<double, 6, 1>& xi) { return Rigid(rigid_step(xi) * r.fine.ct_to_camera); };
  o.refit = moved(step.head<6>());
  o.offset_mm = -step[6];  // the parameter is n.(x - p) = -d
  o.refit6 = moved(-h6.solve(grad.head<6>()));
  return o;
}

// Per pose, over `draws` noise seeds each fitted from the truth twice (no offset, then
// --skin-offset d, the same noise): the measured change of the errors at the TRE targets against the
// linear bias at the clean fit, the max TRE with the offset against the clean one plus the linear
// bias, and the predicted spread at the worst target with d fitted over without.
int run_offset_model(const Args& a, const study::Head& head, const FaceDetector& detector, const RegisterOptions& options) {
  Args clean = a, offset = a;
  clean.skin_offset_mm = 0;
  offset.skin_offset_mm = a.skin_offset_mm != 0 ? a.skin_offset_mm : 0.4;
  const double d = offset.skin_offset_mm;
  const std::vector<Vec3>& targets = head.targets;
  const std::vector<Pose> poses = poses_of(a);
  int pose_index = 0;
  std::printf("Skin offset %.2f mm, %d draws per pose, fits from the truth\n\n", d, a.draws);
  std::printf(
      "| pose | fits | max TRE, clean (median) | max TRE, offset (median) | clean + linear bias (median) | worst-target shift: "
      "measured (median) | linear (median) | cosine measured vs linear (median) | max TRE offset / predicted (median) | max TRE "
      "offset / precision (median) | linear bias / predicted (median) | predicted 6-DoF (median) | predicted, d fitted (median) | "
      "inflation (median, max) | sd of fitted d (median) | 7-parameter step: fitted d, offset (median) | max TRE, offset (median) | "
      "fitted d, clean (median) | max TRE, clean (median) | 6-parameter step, max TRE clean (median) "
      "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Pose& p : poses) {
    std::vector<double> tre0, tre1, lin, shift_m, shift_l, cosine, over_pred, over_prec, bias_over, pred6, pred7, infl, sd_d, d1_hat,
        tre1_7, d0_hat, tre0_7, tre0_6;
    for (int k = 0; k < a.draws; ++k) {
      const Draw d0 = draw_from_truth(clean, head, p, pose_index, k, detector, options);
      const Draw d1 = draw_from_truth(offset, head, p, pose_index, k, detector, options);
      if (!d0.ok || !d1.ok || !d0.scored.has_fine || !d1.scored.has_fine || !d0.scored.r.fine.converged || !d1.scored.r.fine.converged)
        continue;
      const Rigid& truth = d0.sim.scene.pose.ct_to_camera;
      const Rigid& f0 = d0.scored.r.fine.ct_to_camera;
      const Rigid& f1 = d1.scored.r.fine.ct_to_camera;
      const OffsetModel m = offset_model(head.model, d0.scored.r, options.verdict);
      const Eigen::Matrix<double, 6, 1> xi = m.bias_per_mm * d;
      double worst_m = 0, worst_l = 0, lin_max = 0, dot = 0, nm = 0, nl = 0;
      for (const Vec3& t : targets) {
        const Vec3 x = f0 * t;
        const Vec3 measured = f1 * t - f0 * t;
        const Vec3 linear = xi.head<3>().cross(x) + xi.tail<3>();
        worst_m = std::max(worst_m, measured.norm());
        worst_l = std::max(worst_l, linear.norm());
        lin_max = std::max(lin_max, (x + linear - truth * t).norm());
        dot += measured.dot(linear);
        nm += measured.squaredNorm();
        nl += linear.squaredNorm();
      }
      const double s6 = spread_at_mm(m.cov6, f0, targets), s7 = spread_at_mm(m.cov7, f0, targets);
      const double s1 = spread_at_mm(covariance_of(head.model, d1.scored.r, options.verdict), f1, targets);
      tre0.push_back(d0.scored.tre.max_mm);
      tre1.push_back(d1.scored.tre.max_mm);
      lin.push_back(lin_max);
      shift_m.push_back(worst_m);
      shift_l.push_back(worst_l);
      cosine.push_back(nm > 0 && nl > 0 ? dot / std::sqrt(nm * nl) : 0.0);
      over_pred.push_back(d1.scored.tre.max_mm / s1);
      over_prec.push_back(d1.scored.tre.max_mm / d1.scored.r.evidence.precision_spread_mm);
      bias_over.push_back(worst_l / s6);
      pred6.push_back(s6);
      pred7.push_back(s7);
      infl.push_back(s7 / s6);
      sd_d.push_back(m.offset_sd_mm);
      const OffsetModel m1 = offset_model(head.model, d1.scored.r, options.verdict);
      double w0 = 0, w1 = 0, w6 = 0;
      for (const Vec3& t : targets) {
        w6 = std::max(w6, (m.refit6 * t - truth * t).norm());
        w0 = std::max(w0, (m.refit * t - truth * t).norm());
        w1 = std::max(w1, (m1.refit * t - truth * t).norm());
      }
      d0_hat.push_back(m.offset_mm);
      tre0_7.push_back(w0);
      d1_hat.push_back(m1.offset_mm);
      tre1_7.push_back(w1);
      tre0_6.push_back(w6);
    }
    ++pose_index;
    if (tre0.empty()) continue;
    std::printf(
        "| %s | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.2f | %.2f | %.2f | %.2f | %.3f | %.3f | %.2f, %.2f | %.3f | %+.3f | %.3f | "
        "%+.3f | %.3f | %.3f |\n",
        label(p).c_str(), tre0.size(), median(tre0), median(tre1), median(lin), median(shift_m), median(shift_l), median(cosine),
        median(over_pred), median(over_prec), median(bias_over), median(pred6), median(pred7), median(infl),
        *std::max_element(infl.begin(), infl.end()), median(sd_d), median(d1_hat), median(tre1_7), median(d0_hat), median(tre0_7),
        median(tre0_6));
    std::fflush(stdout);
  }
  return 0;
}

// --offset-cause (issue 8, session 11): where the offset a 7-parameter fit reads on a capture comes
// from. Every fitted inlier's residual at the TRUE pose splits exactly into the capture's error
// (n . (p - p_true), p_true the noise-free point of the same pixel: noise and quantisation) and the
// geometry (n . (p_true - m): the rendered skin against the matched CT sample's tangent plane, an
// offset the draw was given included). The same weighted 7-parameter least squares (pose + a
// uniform offset, predicted_pose_covariance's weights 1 / sigma_i^2 on |r| <= 3 sigma_i) read on
// each part says which carries the reading; beside them the reading at fine's pose, without the
// points near a depth edge (within kEdgePx of an invalid or background pixel), and under fine's own
// Geman-McClure weights.
struct OffsetRow {
  Eigen::Matrix<double, 7, 1> j;
  double sigma = 0, white = 0, w_gm = 0;
  double r_fine = 0, r_truth = 0, noise = 0;
  bool near_edge = false;
  bool inner_true = false, inner_seen = false;  ///< inside the face region shrunk by kInnerMm: the true point, the captured one
  double incidence_deg = 0;                     ///< between the camera ray and the matched CT normal
  /// The same point's row on the TRUE skin: the derivative at the noise-free point and its own normal,
  /// and the capture error along that normal (the regression nearest-sample matching would be
  /// without the noise moving the match).
  Eigen::Matrix<double, 7, 1> j_true;
  double noise_true = 0;
  double cut_sigmas = 0;  ///< |fine's residual| / sigma: the verdict's fits keep <= 3
};
constexpr double kInnerMm = 6.0;
constexpr int kIncidenceBins = 6;
constexpr double kIncidenceEdges[kIncidenceBins + 1] = {0, 20, 35, 50, 60, 70, 90};
struct IncidenceBin {
  double share = 0, noise = 0, geometry = 0, noise_mean = 0, sigma = 0;
  size_t n = 0;
};
constexpr int kEdgePx = 4;

// The offset d (camera skin outside the CT's, mm) fitted beside the pose to `value(row)` over
// the rows `keep` selects, weighed 1 / sigma^2 (or fine's GM weight), and its standard error
// (the verdict's count of the noise). NaN when the rows do not determine it.
template <class Value, class Keep>
std::pair<double, double> read_offset(const std::vector<OffsetRow>& rows, double per_patch, Value value, Keep keep, bool gm = false) {
  using Mat7 = Eigen::Matrix<double, 7, 7>;
  NoiseSandwich<7> fit(per_patch);
  Mat7 h = Mat7::Zero();
  Eigen::Matrix<double, 7, 1> g = Eigen::Matrix<double, 7, 1>::Zero();
  for (const OffsetRow& row : rows) {
    if (!keep(row)) continue;
    fit.add(row.j, row.sigma, row.white);
    const double w = gm ? row.w_gm : 1.0 / (row.sigma * row.sigma);
    h += w * row.j * row.j.transpose();
    g += w * value(row) * row.j;
  }
  const Eigen::LDLT<Mat7> ldlt(h), info(fit.info);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (ldlt.info() != Eigen::Success || info.info() != Eigen::Success) return {nan, nan};
  const Mat7 cov = sandwich_covariance(info, fit.meat);
  return {ldlt.solve(g)[6], std::sqrt(std::max(0.0, cov(6, 6)))};
}

// Mean and its standard error over draws.
std::pair<double, double> mean_se(const std::vector<double>& v) {
  if (v.size() < 2) return {v.empty() ? 0.0 : v[0], 0.0};
  double m = 0, ss = 0;
  for (double x : v) m += x / static_cast<double>(v.size());
  for (double x : v) ss += (x - m) * (x - m);
  return {m, std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()))};
}

int run_offset_cause(const Args& a, const study::Head& head, const FaceDetector& detector, const RegisterOptions& options) {
  const std::vector<Pose> poses = poses_of(a);
  std::printf("Skin offset %.2f mm, %d draws per pose, fits from the truth; offsets in mm as mean +- its standard error over the draws\n\n",
              a.skin_offset_mm, a.draws);
  std::printf(
      "| pose | fits | inliers | near an edge | d at fine's pose | median sd of d | mean d / sd | RMS d / sd | d at the truth | of it: "
      "geometry | of it: capture error | d without edge points | d, GM weights | geometry: weighted mean residual (um) | capture error: "
      "weighted mean (um) | d, region shrunk %.0f mm: by the true point | of it: capture error | by the captured point "
      "| capture error on the true skin's rows | d, every matched point | d, 2 sigma cut | d, incidence < 60 deg (sd) "
      "| d, incidence < 45 deg (sd) | shape_scale's offset "
      "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
      kInnerMm);
  int pose_index = 0;
  for (const Pose& posed : poses) {
    const Pose p = a.bare ? with_occluders(posed, 0) : posed;
    std::vector<double> d_fine, sd, z, d_truth, d_geom, d_noise, d_noedge, d_gm, mean_geom, mean_noise, inl, edge, d_in_true, d_in_seen,
        d_in_true_noise, d_oracle, d_matched, d_cut2, d_inc60, sd_inc60, d_inc45, sd_inc45, shape_offset;
    std::array<IncidenceBin, kIncidenceBins> bins{};
    for (int k = 0; k < a.draws; ++k) {
      const Draw d = draw_from_truth(a, head, p, pose_index, k, detector, options);
      if (!d.ok || !d.scored.has_fine || !d.scored.r.fine.converged) continue;
      const Registration& r = d.scored.r;
      const SimulatedScene& sc = d.sim.scene;
      const Rigid truth_inv = sc.pose.ct_to_camera.inverse();
      const std::vector<double> sigma = point_sigmas(r.noise, head.model.target, r.face_points, r.fine);
      const std::vector<double> white = point_white_sigmas(r.noise, head.model.target, r.face_points, r.fine);
      const double per_patch = std::max(1.0, kept_points_per_patch(r.evidence, options.verdict, PatchUse::kPoseSpread));
      Vec3 centre = Vec3::Zero();
      std::vector<OffsetRow> rows;
      for (size_t i = 0; i < r.face_points.size() && i < r.fine.match.size() && i < sigma.size(); ++i) {
        const int m = r.fine.match[i];
        if (m < 0 || !(sigma[i] > 0) || !std::isfinite(r.fine.residual_mm[i])) continue;
        const Vec3& x = r.face_points[i];
        const Eigen::Vector2d uv = sc.camera.project(x);
        const int px = static_cast<int>(std::lround(uv.x())), py = static_cast<int>(std::lround(uv.y()));
        if (!sc.depth.contains(px, py)) continue;
        const Vec3 pm = head.model.target.points[m].cast<double>(), n = head.model.target.normals[m].cast<double>();
        const Vec3 x_true = sc.camera.unproject(px, py, sc.depth(px, py));
        OffsetRow row;
        row.j << pm.cross(n), n, 1.0;  // centred below
        row.sigma = sigma[i];
        row.white = i < white.size() ? white[i] : 0.0;
        row.r_fine = r.fine.residual_mm[i];
        row.cut_sigmas = std::abs(row.r_fine) / sigma[i];
        row.r_truth = n.dot(truth_inv * x - pm);
        row.noise = n.dot(truth_inv.linear() * (x - x_true));
        row.inner_true = head.model.region.contains(truth_inv * x_true, -kInnerMm);
        row.inner_seen = head.model.region.contains(truth_inv * x, -kInnerMm);
        const Vec3 n_true = (truth_inv.linear() * sc.normal(px, py).cast<double>()).normalized();
        const Vec3 x_true_ct = truth_inv * x_true;
        row.j_true << x_true_ct.cross(n_true), n_true, 1.0;
        row.noise_true = n_true.dot(truth_inv.linear() * (x - x_true));
        const Vec3 n_cam = sc.pose.ct_to_camera.linear() * n;
        row.incidence_deg = std::acos(std::min(1.0, std::abs(n_cam.dot(x.normalized())))) * 180.0 / M_PI;
        const double k = std::max(options.fine.kernel_sigmas * sigma[i], options.fine.final_max_distance_mm / 3.0);
        const double s = k * k / (k * k + row.r_fine * row.r_fine);
        row.w_gm = s * s / (sigma[i] * sigma[i]);
        for (int dy = -kEdgePx; dy <= kEdgePx && !row.near_edge; ++dy)
          for (int dx = -kEdgePx; dx <= kEdgePx; ++dx) {
            const int u = px + dx, v = py + dy;
            if (!sc.depth.contains(u, v) || sc.invalid(u, v) || !(sc.depth(u, v) < sc.background_z_mm)) {
              row.near_edge = true;
              break;
            }
          }
        centre += pm;
        rows.push_back(row);
      }
      if (rows.size() < 50) continue;
      centre /= static_cast<double>(rows.size());
      for (OffsetRow& row : rows) {
        row.j.head<3>() -= centre.cross(row.j.segment<3>(3));  // (pm - c) x n: conditioning
        row.j_true.head<3>() -= centre.cross(row.j_true.segment<3>(3));
      }
      const auto all = [](const OffsetRow& w) { return w.cut_sigmas <= 3.0; };  // the verdict's inliers
      const auto fine_value = [](const OffsetRow& w) { return w.r_fine; };
      d_matched.push_back(read_offset(rows, per_patch, fine_value, [](const OffsetRow&) { return true; }).first);
      d_cut2.push_back(read_offset(rows, per_patch, fine_value, [](const OffsetRow& w) { return w.cut_sigmas <= 2.0; }).first);
      const auto [d60, sd60] =
          read_offset(rows, per_patch, fine_value, [](const OffsetRow& w) { return w.cut_sigmas <= 3.0 && w.incidence_deg < 60; });
      d_inc60.push_back(d60);
      sd_inc60.push_back(sd60);
      const auto [d45, sd45] =
          read_offset(rows, per_patch, fine_value, [](const OffsetRow& w) { return w.cut_sigmas <= 3.0 && w.incidence_deg < 45; });
      d_inc45.push_back(d45);
      sd_inc45.push_back(sd45);
      shape_offset.push_back(r.evidence.depth_scale_skin_offset_mm);
      const auto [df, sdf] = read_offset(
          rows, per_patch, [](const OffsetRow& w) { return w.r_fine; }, all);
      d_fine.push_back(df);
      sd.push_back(sdf);
      z.push_back(df / sdf);
      d_truth.push_back(read_offset(
                            rows, per_patch, [](const OffsetRow& w) { return w.r_truth; }, all)
                            .first);
      d_geom.push_back(read_offset(
                           rows, per_patch, [](const OffsetRow& w) { return w.r_truth - w.noise; }, all)
                           .first);
      d_noise.push_back(read_offset(
                            rows, per_patch, [](const OffsetRow& w) { return w.noise; }, all)
                            .first);
      d_noedge.push_back(read_offset(
                             rows, per_patch, [](const OffsetRow& w) { return w.r_fine; }, [](const OffsetRow& w) { return !w.near_edge; })
                             .first);
      d_gm.push_back(read_offset(
                         rows, per_patch, [](const OffsetRow& w) { return w.r_fine; }, all, true)
                         .first);
      {
        std::vector<OffsetRow> oracle = rows;
        for (OffsetRow& row : oracle) row.j = row.j_true;
        d_oracle.push_back(read_offset(
                               oracle, per_patch, [](const OffsetRow& w) { return w.noise_true; }, all)
                               .first);
      }
      d_in_true.push_back(read_offset(
                              rows, per_patch, [](const OffsetRow& w) { return w.r_fine; }, [](const OffsetRow& w) { return w.inner_true; })
                              .first);
      d_in_seen.push_back(read_offset(
                              rows, per_patch, [](const OffsetRow& w) { return w.r_fine; }, [](const OffsetRow& w) { return w.inner_seen; })
                              .first);
      d_in_true_noise.push_back(
          read_offset(
              rows, per_patch, [](const OffsetRow& w) { return w.noise; }, [](const OffsetRow& w) { return w.inner_true; })
              .first);
      double sw = 0, sg = 0, se = 0;
      size_t near = 0, inliers = 0;
      for (const OffsetRow& row : rows) {
        if (row.cut_sigmas > 3.0) continue;
        const double w = 1.0 / (row.sigma * row.sigma);
        sw += w;
        sg += w * (row.r_truth - row.noise);
        se += w * row.noise;
        near += row.near_edge;
        ++inliers;
      }
      // Each row's share of the reading: d = sum_i c_i r_i, c_i = e_7^T H^-1 j_i / sigma_i^2 (sum c_i = 1).
      {
        Eigen::Matrix<double, 7, 7> h = Eigen::Matrix<double, 7, 7>::Zero();
        for (const OffsetRow& row : rows)
          if (row.cut_sigmas <= 3.0) h += row.j * row.j.transpose() / (row.sigma * row.sigma);
        const Eigen::Matrix<double, 7, 1> e7 = Eigen::LDLT<Eigen::Matrix<double, 7, 7>>(h).solve(Eigen::Matrix<double, 7, 1>::Unit(6));
        for (const OffsetRow& row : rows) {
          if (row.cut_sigmas > 3.0) continue;
          int b = 0;
          while (b + 1 < kIncidenceBins && row.incidence_deg >= kIncidenceEdges[b + 1]) ++b;
          const double c = e7.dot(row.j) / (row.sigma * row.sigma);
          IncidenceBin& bin = bins[b];
          bin.share += c;
          bin.noise += c * row.noise;
          bin.geometry += c * (row.r_truth - row.noise);
          bin.noise_mean += row.noise;
          bin.sigma += row.sigma;
          ++bin.n;
        }
      }
      mean_geom.push_back(1000.0 * sg / sw);
      mean_noise.push_back(1000.0 * se / sw);
      inl.push_back(static_cast<double>(inliers));
      edge.push_back(static_cast<double>(near) / static_cast<double>(std::max<size_t>(1, inliers)));
    }
    ++pose_index;
    if (d_fine.size() < 2) continue;
    double z2 = 0;
    for (double v : z) z2 += v * v / static_cast<double>(z.size());
    auto pm = [](const std::vector<double>& v) {
      const auto [m, s] = mean_se(v);
      char buf[64];
      std::snprintf(buf, sizeof buf, "%+.3f +- %.3f", m, s);
      return std::string(buf);
    };
    auto pm1 = [](const std::vector<double>& v) {
      const auto [m, s] = mean_se(v);
      char buf[64];
      std::snprintf(buf, sizeof buf, "%+.1f +- %.1f", m, s);
      return std::string(buf);
    };
    std::printf(
        "| %s | %zu | %.0f | %.1f %% | %s | %.3f | %+.2f | %.2f | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s "
        "(%.3f) | %s (%.3f) | %s |\n",
        label(p).c_str(), d_fine.size(), median(inl), 100.0 * median(edge), pm(d_fine).c_str(), median(sd), mean_se(z).first, std::sqrt(z2),
        pm(d_truth).c_str(), pm(d_geom).c_str(), pm(d_noise).c_str(), pm(d_noedge).c_str(), pm(d_gm).c_str(), pm1(mean_geom).c_str(),
        pm1(mean_noise).c_str(), pm(d_in_true).c_str(), pm(d_in_true_noise).c_str(), pm(d_in_seen).c_str(), pm(d_oracle).c_str(),
        pm(d_matched).c_str(), pm(d_cut2).c_str(), pm(d_inc60).c_str(), median(sd_inc60), pm(d_inc45).c_str(), median(sd_inc45),
        pm(shape_offset).c_str());
    const double draws = static_cast<double>(d_fine.size());
    for (int b = 0; b < kIncidenceBins; ++b) {
      const IncidenceBin& bin = bins[b];
      if (bin.n == 0) continue;
      std::printf(
          "|   | incidence %.0f-%.0f deg: points/draw %.0f, share of d %+.3f, d from capture error %+.3f, from geometry %+.3f; "
          "capture error mean %+.1f um, sigma %.2f mm |\n",
          kIncidenceEdges[b], kIncidenceEdges[b + 1], static_cast<double>(bin.n) / draws, bin.share / draws, bin.noise / draws,
          bin.geometry / draws, 1000.0 * bin.noise_mean / static_cast<double>(bin.n), bin.sigma / static_cast<double>(bin.n));
    }
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int run(int argc, char** argv) {
  RegisterOptions options;
  const Args args = parse(argc, argv, options.verdict);
  const FaceDetector detector;
  study::Head head = study::load_head(args.ct, detector);
  if (args.model_sigma_mm >= 0) head.model.model_sigma_mm = args.model_sigma_mm;
  if (args.sigmas) return run_sigmas(args, head, detector, options);
  if (args.offset_model) return run_offset_model(args, head, detector, options);
  if (args.offset_cause) return run_offset_cause(args, head, detector, options);
  return args.has_class ? run_class(args, head, detector, options) : run_draws(args, head, detector, options);
}

int main(int argc, char** argv) { return study::guarded_main(run, argc, argv); }
