// facereg report: rebuilds report.html from a finished registration.json (the CT and capture it names).
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "facereg/core/error.hpp"
#include "facereg/report/report.hpp"

namespace facereg::cli {

namespace {

struct ReportArgs {
  std::string registration, out;
};

int run_report(const ReportArgs& a) {
  namespace fs = std::filesystem;
  std::ifstream in(a.registration);
  if (!in) throw InputError(a.registration + ": cannot read");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw InputError(a.registration + ": not valid JSON");
  const ReportSources sources = [&] {
    try {
      return load_report_sources(j);
    } catch (const nlohmann::json::exception&) {
      throw InputError(a.registration + ": a field has the wrong type (not a registration.json written by facereg register)");
    } catch (const InputError& e) {
      // The library names the file "registration.json"; the line names the one given.
      const std::string what = e.what(), generic = "registration.json: ";
      if (what.rfind(generic, 0) != 0) throw;
      throw InputError(a.registration + ": " + what.substr(generic.size()));
    }
  }();
  const std::string out = a.out.empty() ? (fs::path(a.registration).parent_path() / "report.html").string() : a.out;
  write_report(out, j, sources.scene());
  std::printf("%s\n", out.c_str());
  return 0;
}

}  // namespace

void add_report(CLI::App& app, Runner& run) {
  auto args = std::make_shared<ReportArgs>();
  auto* cmd =
      app.add_subcommand("report", "Rebuild report.html (overlay, residuals, landmarks, CT slices, verdict) from registration.json");
  cmd->add_option("--registration", args->registration, "registration.json written by facereg register")->required();
  cmd->add_option("--out", args->out, "HTML file to write (default: report.html beside the registration)");
  cmd->callback([&run, args] { run = [args] { return guarded("report", [args] { return run_report(*args); }); }; });
}

}  // namespace facereg::cli
