// The installed package as another project sees it: `cmake --install` into a temporary prefix,
// examples/ configured against it (CMAKE_PREFIX_PATH) and built, then run on the sample CT and a
// simulated capture; and every installed public header compiled with nothing but the package's
// own dependencies (no src/ header, no ITK, VTK, dlib or PCL).
#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <sstream>

#include "facereg/evaluate/evaluate.hpp"
#include "facereg/simulate/simulate.hpp"
#include "reg_fixture.hpp"
#include "register_cli_fixture.hpp"
#include "test_support.hpp"

namespace facereg {
namespace {

namespace fs = std::filesystem;

std::string cmake() { return FACEREG_CMAKE_COMMAND; }

// Configures and builds the project in `source` against the package installed in `prefix`,
// with this build's compiler, type and flags (the sanitizer pass links its runtime so).
test::RunResult configure_and_build(const std::string& source, const std::string& build, const std::string& prefix) {
  auto r =
      test::run_command(cmake() + " -S " + source + " -B " + build + " -DCMAKE_PREFIX_PATH=" + prefix + " " + FACEREG_CONSUMER_CMAKE_ARGS);
  if (r.exit_code != 0) return r;
  return test::run_command(cmake() + " --build " + build + " -j2");
}

// The 4x4 after the line "ct_to_camera" in the example's output.
std::optional<Rigid> printed_transform(const std::string& out) {
  const auto at = out.find("ct_to_camera\n");
  if (at == std::string::npos) return std::nullopt;
  std::istringstream in(out.substr(at + 13));
  Mat4 m;
  for (int i = 0; i < 16; ++i)
    if (!(in >> m(i / 4, i % 4))) return std::nullopt;
  Rigid t;
  t.matrix() = m;
  return t;
}

TEST(Package, InstalledExampleRegistersTheSample) {
  const std::string root = test::scratch_dir("package");
  const std::string prefix = root + "/prefix";
  auto r = test::run_command(cmake() + " --install " + FACEREG_BINARY_DIR + " --prefix " + prefix);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(prefix + "/include/facereg/pipeline/register.hpp"));
  EXPECT_FALSE(fs::exists(prefix + "/include/facereg/baselines")) << "the PCL baselines are not part of the package";
  EXPECT_TRUE(fs::exists(prefix + "/lib/cmake/facereg/faceregConfigVersion.cmake"));
  // The installed CLI runs from the prefix.
  r = test::run_command(prefix + "/bin/facereg --help");
  EXPECT_EQ(r.exit_code, 0) << r.err;

  r = configure_and_build(test::source_dir() + "/tests/package_headers", root + "/headers_build", prefix);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;

  const std::string build = root + "/example_build";
  r = configure_and_build(test::source_dir() + "/examples", build, prefix);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

  SimulateOptions so;
  so.yaw_deg = 10;
  so.seed = 14;
  const std::string cap = test::write_sim("package_capture", test::prepared_ct().skin, so);
  r = test::run_command(build + "/register_capture " + test::sample_nrrd() + " " + cap);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  std::printf("%s", r.out.c_str());
  const auto estimate = printed_transform(r.out);
  ASSERT_TRUE(estimate) << r.out;
  const auto truth_rows = test::read_json(cap + "/ground_truth.json")["ct_to_camera"];
  Rigid truth;
  for (int i = 0; i < 16; ++i) truth.matrix()(i / 4, i % 4) = truth_rows[i / 4][i % 4].get<double>();
  const TreStats tre = compute_tre(test::prepared_ct().tre_targets, *estimate, truth);
  EXPECT_LT(tre.max_mm, 1.0);

  // An unusable capture: exit 2, one line naming it, no transform.
  r = test::run_command(build + "/register_capture " + test::sample_nrrd() + " " + root + "/no_such_capture");
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_EQ(test::lines(r.err), 1) << r.err;
  EXPECT_FALSE(printed_transform(r.out));
}

}  // namespace
}  // namespace facereg
