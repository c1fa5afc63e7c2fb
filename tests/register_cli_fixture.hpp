// Shared by the register CLI tests: the sample CT's ct-face model folder (made once per
// process) and simulated capture folders with their ground truth.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "facereg/simulate/simulate.hpp"

namespace facereg::test {

// ct-face of the sample CT, run once per process: its output folder is the cached CT model the
// runs reuse (--ct-model). Named after the first test that asks, since ctest runs each test as
// its own process, in parallel.
const std::string& ct_model_dir();

// simulate(skin, so) written as a capture folder (+ ground_truth.json) under <build folder>/test_out/<name>.
std::string write_sim(const std::string& name, const Mesh& skin, SimulateOptions so);

nlohmann::json read_json(const std::string& path);

// Lines in a CLI's output.
int lines(const std::string& s);

}  // namespace facereg::test
