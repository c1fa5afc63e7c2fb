// Each subcommand lives in its own file and registers itself on the app here.
// A command's callback returns the process exit code (0 ok, 2 bad input, 3 refused).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace facereg::cli {

using Runner = std::function<int()>;

// Each adds its subcommand to `app`; `run` is set to the command's body when it is chosen.
void add_ct_face(CLI::App& app, Runner& run);
void add_simulate(CLI::App& app, Runner& run);
void add_register(CLI::App& app, Runner& run);
void add_evaluate(CLI::App& app, Runner& run);
void add_bench(CLI::App& app, Runner& run);
void add_convert(CLI::App& app, Runner& run);
void add_report(CLI::App& app, Runner& run);
void add_track(CLI::App& app, Runner& run);

// Runs `body`, mapping facereg::InputError -> 2 and facereg::Refusal -> 3, each reported as
// one line "facereg <command>: <message>" on stderr. Any other exception is a bug but still
// one line and exit 2, never a crash.
int guarded(const std::string& command, const std::function<int()>& body);

// Progress for steps over a second: one line on stderr.
void progress(const std::string& command, const std::string& message);

}  // namespace facereg::cli
