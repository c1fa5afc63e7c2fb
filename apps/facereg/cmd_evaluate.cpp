// facereg evaluate: a registration against the simulator's truth -> TRE over fixed targets
// inside the head, rotation and translation error. Prints and writes evaluation.json.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/output_file.hpp"
#include "facereg/evaluate/evaluate.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/volume/read_volume.hpp"

namespace facereg::cli {

namespace {

struct EvaluateArgs {
  std::string registration, truth, ct, out;
};

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception&) {
    throw InputError(path + ": not valid JSON");
  }
  if (!j.is_object()) throw InputError(path + ": not a JSON object");
  return j;
}

Rigid read_rigid(const nlohmann::json& j, const std::string& path) {
  if (!j.contains("ct_to_camera")) throw InputError(path + ": no ct_to_camera");
  const auto& m = j["ct_to_camera"];
  if (!m.is_array() || m.size() != 4) throw InputError(path + ": ct_to_camera must be 4 rows of 4 numbers");
  Rigid t = Rigid::Identity();
  for (int r = 0; r < 4; ++r) {
    if (!m[r].is_array() || m[r].size() != 4) throw InputError(path + ": ct_to_camera must be 4 rows of 4 numbers");
    for (int c = 0; c < 4; ++c) {
      if (!m[r][c].is_number()) throw InputError(path + ": ct_to_camera must be 4 rows of 4 numbers");
      t.matrix()(r, c) = m[r][c].get<double>();
    }
  }
  const Mat3 rot = t.linear();
  if ((rot * rot.transpose() - Mat3::Identity()).norm() > 1e-4 || rot.determinant() < 0)
    throw InputError(path + ": ct_to_camera is not a rigid transform");
  return t;
}

int run_evaluate(const EvaluateArgs& a) {
  const nlohmann::json reg = read_json(a.registration);
  const nlohmann::json truth = read_json(a.truth);
  const Rigid t_true = read_rigid(truth, a.truth);
  if (!reg.contains("status") || !reg["status"].is_string()) throw InputError(a.registration + ": no \"status\" (not a registration.json)");
  if (reg["status"] != "ok") {
    const std::string reason = reg.contains("reason") && reg["reason"].is_string() ? reg["reason"].get<std::string>() : "no reason given";
    throw Refusal(a.registration + ": the registration failed (" + reason + "): nothing to evaluate");
  }
  const Rigid t_est = read_rigid(reg, a.registration);

  const Volume ct = read_volume(a.ct);
  TreTargetOptions to;
  to.iso_hu = static_cast<float>(naming(a.ct, [&] { return auto_skin_iso_hu(ct); }));
  const auto targets = tre_targets(ct, to);
  if (targets.empty()) throw InputError(a.ct + ": no voxel lies 25 mm inside the head");
  const TreStats s = compute_tre(targets, t_est, t_true);

  nlohmann::json j;
  j["registration"] = a.registration;
  j["truth"] = a.truth;
  j["ct"] = a.ct;
  j["targets"] = {{"count", s.targets},
                  {"erosion_mm", to.erosion_mm},
                  {"iso_hu", to.iso_hu},
                  {"seed", to.seed},
                  {"definition", "voxel centres of the head mask (HU > skin iso, cavities filled) eroded by 25 mm"}};
  j["tre_mm"] = {{"mean", s.mean_mm}, {"median", s.median_mm}, {"max", s.max_mm}};
  j["rotation_error_deg"] = s.rotation_error_deg;
  j["translation_error_mm"] = s.translation_error_mm;
  j["translation_note"] = "|T_est c - T_true c| at the targets' centroid c";
  const std::string out = a.out.empty() ? (std::filesystem::path(a.registration).parent_path() / "evaluation.json").string() : a.out;
  write_text_atomically(out, j.dump(2) + "\n");
  std::printf("TRE over %zu targets: mean %.3f mm, median %.3f mm, max %.3f mm; rotation error %.3f deg, translation error %.3f mm\n",
              s.targets, s.mean_mm, s.median_mm, s.max_mm, s.rotation_error_deg, s.translation_error_mm);
  return 0;
}

}  // namespace

void add_evaluate(CLI::App& app, Runner& run) {
  auto args = std::make_shared<EvaluateArgs>();
  auto* cmd = app.add_subcommand("evaluate", "TRE of a registration against the simulator's ground_truth.json");
  cmd->add_option("--registration", args->registration, "registration.json of facereg register")->required();
  cmd->add_option("--truth", args->truth, "ground_truth.json of facereg simulate")->required();
  cmd->add_option("--ct", args->ct, "The CT the targets are drawn from")->required();
  cmd->add_option("--out", args->out, "Output JSON (default: evaluation.json beside the registration)");
  cmd->callback([&run, args] { run = [args] { return guarded("evaluate", [args] { return run_evaluate(*args); }); }; });
}

}  // namespace facereg::cli
