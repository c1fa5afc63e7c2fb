// The bad-input matrix (docs/bad_inputs.md): each case runs the CLI on one broken input and
// asserts the documented answer: the exit code, one error line on stderr naming the input and
// what is wrong, no half-written (temporary) file left, and no transform after a failure.
#pragma once

#include <string>
#include <vector>

namespace facereg::test {

struct BadInput {
  std::string name;   // what is broken, as docs/bad_inputs.md lists it
  std::string args;   // the CLI's arguments, shell-quoted
  int exit_code = 2;  // 2 unusable input, 3 refused
  std::string input;  // the error line names this input (a path or a flag)
  std::string says;   // ... and says this
  std::string out;    // the run's output folder: checked for temporaries and transforms ("" = none)
};

// "'path'" for the shell (paths with spaces, quotes and non-ASCII characters).
std::string quoted(const std::string& path);

// Fills `out` with an earlier run's accepted result (registration.json status ok with a
// transform, registered.ply, the Slicer files, report.html): a failing run must not leave it.
void seed_earlier_result(const std::string& out);

// Runs the case and checks every promise; failures name the case.
void expect_answer(const BadInput& c);

// Every file under `dir` whose name is a temporary of an interrupted or failed write.
std::vector<std::string> temporaries_under(const std::string& dir);

}  // namespace facereg::test
