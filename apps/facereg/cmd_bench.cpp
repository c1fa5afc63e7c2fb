// facereg bench: the published method's Tables 1 and 2 reproduced side by side with facereg,
// the PCL keypoint baselines and the fine-stage duel, on a fixed sweep of simulated captures.
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/output_file.hpp"

#ifdef FACEREG_HAVE_BASELINES
#include "facereg/baselines/bench.hpp"
#endif

namespace facereg::cli {
namespace {

struct BenchArgs {
  bool quick = false;
  std::string out;
  std::string ct = "data/sample/ct.nrrd";
};

#ifdef FACEREG_HAVE_BASELINES
void write_file(const std::filesystem::path& path, const std::string& text) { write_text_atomically(path.string(), text); }

int run_bench(const BenchArgs& a) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(a.ct, ec)) throw InputError(a.ct + ": no such file or folder (fetch it with scripts/fetch_sample.sh or pass --ct)");
  if (!a.out.empty()) {
    make_output_folder(a.out, "--out");
    for (const char* name : {"bench.md", "bench.csv", "bench_runs.csv"}) remove_output((fs::path(a.out) / name).string());
  }
  bench::BenchOptions o;
  o.ct_path = a.ct;
  o.quick = a.quick;
  o.progress = [](const std::string& m) { progress("bench", m); };
  const bench::BenchReport report = bench::run_bench(o);
  const std::string md = bench::to_markdown(report);
  std::cout << md << std::flush;
  if (!a.out.empty()) {
    write_file(fs::path(a.out) / "bench.md", md);
    write_file(fs::path(a.out) / "bench.csv", bench::to_csv(report));
    write_file(fs::path(a.out) / "bench_runs.csv", bench::to_runs_csv(report));
    progress("bench", "wrote " + (fs::path(a.out) / "bench.md").string() + ", bench.csv, bench_runs.csv");
  }
  return 0;
}
#endif

}  // namespace

void add_bench(CLI::App& app, Runner& run) {
  auto args = std::make_shared<BenchArgs>();
  auto* cmd = app.add_subcommand("bench", "facereg vs the published pipeline and PCL keypoint baselines on simulated captures (issue 5)");
  cmd->add_flag("--quick", args->quick, "a small subset of the sweep (2 captures), fit for CI");
  cmd->add_option("--out", args->out, "also write DIR/bench.md, DIR/bench.csv and DIR/bench_runs.csv");
  cmd->add_option("--ct", args->ct, "the CT (DICOM folder or volume file)")->capture_default_str();
  cmd->callback([&run, args] {
    run = [args] {
      return guarded("bench", [args]() -> int {
#ifdef FACEREG_HAVE_BASELINES
        return run_bench(*args);
#else
        throw InputError("built without PCL: the baselines library (src/baselines) is missing");
#endif
      });
    };
  });
}

}  // namespace facereg::cli
