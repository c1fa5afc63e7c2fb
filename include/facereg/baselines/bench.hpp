/// The benchmark of issue 5: a fixed sweep of simulated D415 captures of a CT, each registered
/// by facereg (the pipeline as it is), the published pipeline, the ISS3D / Harris3D / SIFT
/// keypoint baselines, and the fine-stage duel (our fine stage vs PCL's ICP with normals on the
/// same clouds from the same start). Tables 1 and 2 of the paper, side by side. PCL-free header. @file
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "facereg/core/types.hpp"
#include "facereg/evaluate/evaluate.hpp"
#include "facereg/simulate/simulate.hpp"

namespace facereg::bench {

struct BenchCase {
  std::string name;
  SimulateOptions sim;  ///< pose, distance, depth scale, tube, seed
};

/// The fixed sweep (full: 10 captures; quick: 2 of them, for CI).
std::vector<BenchCase> bench_cases(bool quick);
std::string describe(const BenchCase& c);  ///< "yaw 30, pitch 0, roll 0, 500 mm, 1 mm units, seed 4"

/// Method names, in table order.
inline constexpr const char* kOurs = "facereg";
inline constexpr const char* kPublished = "published (landmark ICP + ICP-N)";
inline constexpr const char* kDuelOurs = "fine duel: facereg fine";
inline constexpr const char* kDuelPcl = "fine duel: PCL ICP-N";             ///< as published: 150 iterations, unbounded, no stopping rule
inline constexpr const char* kDuelPclTuned = "fine duel: PCL ICP-N tuned";  ///< 12 mm bound, translation step < 1e-3 mm
std::vector<std::string> method_names();

/// One method on one capture.
struct MethodRun {
  std::string method;
  std::string case_name;
  bool produced = false;                        ///< a transform came out (ours: verdict ok; baselines: always)
  std::string note;                             ///< e.g. ours' refusal reason, "SAC found no pose"
  double rmse_coarse_mm = 0, rmse_fine_mm = 0;  ///< uniform surface RMSE (see SurfaceDistance)
  TreStats tre_coarse, tre_fine;
  bool success = false;  ///< produced && tre_fine.max_mm < 2
  int camera_features = 0, ct_features = 0;
  double tc_s = 0, tf_s = 0, tt_s = 0;
  int fine_iterations = 0;
};

/// Per method over all captures.
struct MethodSummary {
  std::string method;
  int runs = 0, produced = 0, successes = 0;
  double rmse_coarse_mm = 0, rmse_fine_mm = 0;      ///< means
  double tre_mean_mm = 0;                           ///< mean of the per-capture mean TRE
  double tre_max_mm = 0;                            ///< max over captures of the per-capture max TRE
  double camera_features = 0, ct_features = 0;      ///< means
  double tc_s = 0, tf_s = 0, tt_s = 0;              ///< means
  double tc_ratio = 0, tf_ratio = 0, tt_ratio = 0;  ///< / ours (the duel rows: / our fine stage's T_f)
};

struct BenchReport {
  std::string ct_path;
  bool quick = false;
  std::vector<BenchCase> cases;
  std::vector<MethodRun> runs;
  std::vector<MethodSummary> summary;
  std::string machine;  ///< CPU model, nproc
  std::string date;     ///< UTC
  double wall_s = 0;
};

struct BenchOptions {
  std::string ct_path;
  bool quick = false;
  std::function<void(const std::string&)> progress;  ///< one line per step; may be empty
};

/// Throws InputError when the CT cannot be read.
BenchReport run_bench(const BenchOptions& options);

std::vector<MethodSummary> summarise(const std::vector<MethodRun>& runs);
std::string to_markdown(const BenchReport& report);
/// The summary rows of both tables, one line per method, with a header line.
std::string to_csv(const BenchReport& report);
/// One line per (capture, method), with a header line.
std::string to_runs_csv(const BenchReport& report);

}  // namespace facereg::bench
