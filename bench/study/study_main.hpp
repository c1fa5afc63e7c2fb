// The study tools' main: a bad input (an unreadable CT, a bad option) is one line on stderr and
// exit 2, as the CLI's, not an uncaught exception.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "facereg/core/error.hpp"
#include "facereg/simulate/simulate.hpp"
#include "facereg/verdict/verdict.hpp"

namespace facereg::study {

/// Prints `why` (if any) and `usage` on stderr and exits 2.
[[noreturn]] inline void usage_error(const std::string& why, const char* usage) {
  std::fprintf(stderr, "%s%s\n", why.empty() ? "" : (why + "; ").c_str(), usage);
  std::exit(2);
}

/// The draw every random study takes: `--n N` (at least 1) and `--seed S`. True when argv[i] was
/// one of them (i is then past its value).
inline bool parse_draw_option(int argc, char** argv, int& i, int& n, uint64_t& seed) {
  const std::string s = argv[i];
  if (i + 1 >= argc || (s != "--n" && s != "--seed")) return false;
  if (s == "--n")
    n = std::max(1, std::atoi(argv[++i]));
  else
    seed = std::strtoull(argv[++i], nullptr, 10);
  return true;
}

/// "a,b,c" as {"a", "b", "c"} (empty items dropped; "-" as none).
inline std::vector<std::string> parse_name_list(const std::string& text) {
  std::vector<std::string> out;
  if (text == "-") return out;
  for (size_t at = 0; at < text.size();) {
    const size_t comma = std::min(text.find(',', at), text.size());
    if (comma > at) out.push_back(text.substr(at, comma - at));
    at = comma + 1;
  }
  return out;
}

/// "3,7,12" as {3, 7, 12}: the captures or rows a study is told to run alone.
inline std::vector<int> parse_index_list(const std::string& text) {
  std::vector<int> out;
  for (const std::string& item : parse_name_list(text)) out.push_back(std::atoi(item.c_str()));
  return out;
}

/// The studies' argument loop: `own(s, i)` takes the study's own options (true when argv[i] = s
/// was one; i is then past its value); -h/--help, an unknown option or missing value, and the
/// positional CT path are answered alike by every study.
template <class Own>
void parse_arguments(int argc, char** argv, const char* usage, std::string& ct, Own own) {
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    if (own(s, i)) continue;
    if (s == "--help" || s == "-h") usage_error("", usage);
    if (s.rfind("-", 0) == 0) usage_error(s + ": unknown option or missing value", usage);
    ct = s;
  }
}

/// Capture i of a seeded draw: yaw -60..60, pitch -30..30 (deg), roll 0 / -20 / +20 by turn,
/// 400-700 mm, and the capture's own noise seed. The same (seed, i) gives the same pose in every
/// study; the other options keep their defaults.
inline SimulateOptions drawn_pose(std::mt19937_64& rng, uint64_t seed, int i) {
  std::uniform_real_distribution<double> yaw(-60, 60), pitch(-30, 30), distance(400, 700);
  const double rolls[] = {0, -20, 20};
  SimulateOptions so;
  so.yaw_deg = yaw(rng);
  so.pitch_deg = pitch(rng);
  so.roll_deg = rolls[i % 3];
  so.distance_mm = distance(rng);
  so.seed = seed * 100000 + static_cast<uint64_t>(i);
  return so;
}

/// Every verdict rule the evidence fails (decide() stops at the first), comma-separated, "-" for none:
/// what a change of one threshold would leave to the others.
inline std::string failed_rules(const Evidence& e, const VerdictThresholds& t) {
  std::string out;
  for (const RuleCheck& c : verdict_checks(e, t))
    if (!c.pass && out.find(c.rule) == std::string::npos) out += (out.empty() ? "" : ",") + c.rule;
  return out.empty() ? "-" : out;
}

/// The overlap and its free-space counts (Evidence::overlap_*): "overlap 0.93 hidden 412 free 0.012 (35)".
inline std::string overlap_text(const Evidence& e) {
  char text[96];
  std::snprintf(text, sizeof text, "overlap %.3f hidden %zu free %.3f (%zu)", e.overlap, e.overlap_hidden, e.free_space_fraction,
                e.free_space_violations);
  return text;
}

/// `--precision-limit MM` (VerdictThresholds::max_predicted_spread_mm), `--cell-chi2-null X`
/// (VerdictThresholds::cell_chi2_null, the misfit factor's null), `--max-cell-chi2 X` and
/// `--bias-floor MM` (the cell tests' limits: VerdictThresholds::max_cell_chi2, bias_floor_mm), for
/// the studies that calibrate the `precision` rule and the cells. True when argv[i] was one of them
/// (i is then past its value).
inline bool parse_precision_limit(int argc, char** argv, int& i, VerdictThresholds& t) {
  const std::string s = argv[i];
  if (i + 1 >= argc) return false;
  if (s == "--precision-limit") {
    t.max_predicted_spread_mm = std::atof(argv[++i]);
  } else if (s == "--cell-chi2-null") {
    t.cell_chi2_null = std::atof(argv[++i]);
  } else if (s == "--max-cell-chi2") {
    t.max_cell_chi2 = std::atof(argv[++i]);
  } else if (s == "--bias-floor") {
    t.bias_floor_mm = std::atof(argv[++i]);
  } else {
    return false;
  }
  return true;
}

/// The sample CT the studies use unless given another.
inline std::string sample_ct_path() { return std::string(FACEREG_SOURCE_DIR) + "/data/sample/ct.nrrd"; }

/// run(argc, argv), an InputError turned into one line and exit code 2.
inline int guarded_main(int (*run)(int, char**), int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}

}  // namespace facereg::study
