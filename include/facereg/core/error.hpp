/// The two ways the library says no. The CLI maps them to exit codes:
/// InputError -> 2 (bad or unreadable input), Refusal -> 3 (input fine, result untrustworthy). @file
#pragma once

#include <stdexcept>
#include <string>

namespace facereg {

/// The input cannot be used. The message names the input and what is wrong, in one line.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The input was readable but the result cannot be trusted (no face, failed verdict).
struct Refusal : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace facereg
