// facereg: one executable, one subcommand per job. Thin: parse, call the library, write
// results. Exit 2 = bad usage or unreadable input, 3 = input fine but result refused.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "facereg/core/error.hpp"

namespace facereg::cli {

int guarded(const std::string& command, const std::function<int()>& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::cerr << "facereg " << command << ": " << e.what() << "\n";
    return 2;
  } catch (const Refusal& e) {
    std::cerr << "facereg " << command << ": refused: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "facereg " << command << ": error: " << e.what() << "\n";
    return 2;
  }
}

void make_output_folder(const std::string& dir, const std::string& flag) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (dir.empty()) throw InputError(flag + ": no folder given");
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) throw InputError(dir + ": not a folder (" + flag + " names an existing file)");
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec)) throw InputError(dir + ": cannot create the output folder (" + flag + ")");
}

void progress(const std::string& command, const std::string& message) { std::cerr << "facereg " << command << ": " << message << "\n"; }

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace facereg::cli

int main(int argc, char** argv) {
  CLI::App app{"facereg: register a face RGB-D capture to the patient's CT"};
  app.require_subcommand(1);
  // A usage error is one line, as every other error (CLI11's default adds a second about --help),
  // and names the subcommand as the others do ("facereg simulate: ..."): CLI11 lists a subcommand
  // as parsed before it parses its options, so the one whose option failed is known here.
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    const auto used = a->get_subcommands();
    const std::string who = used.empty() ? "facereg" : "facereg " + used.front()->get_name();
    return who + ": " + std::string(e.what()) + " (see --help)\n";
  });
  facereg::cli::Runner run;
  facereg::cli::add_ct_face(app, run);
  facereg::cli::add_simulate(app, run);
  facereg::cli::add_register(app, run);
  facereg::cli::add_evaluate(app, run);
  facereg::cli::add_bench(app, run);
  facereg::cli::add_convert(app, run);
  facereg::cli::add_report(app, run);
  facereg::cli::add_track(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help or the one-line usage error
    return rc == 0 ? 0 : 2;
  }
  return run ? run() : 2;
}
