#include "bad_input_matrix.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "facereg/core/output_file.hpp"
#include "test_support.hpp"

namespace facereg::test {
namespace {

namespace fs = std::filesystem;

// Lines the commands print while working (commands.hpp progress), allowed before the error.
bool is_progress(const std::string& line) {
  for (const char* p : {"reading ", "one DICOM series", "extracting the skin", "finding the face", "preparing the CT", "rendering "})
    if (line.find(std::string(": ") + p) != std::string::npos) return true;
  return line.find(" DICOM series; chose ") != std::string::npos;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace

std::string quoted(const std::string& path) {
  std::string q = "'";
  for (char c : path) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void seed_earlier_result(const std::string& out) {
  fs::create_directories(out);
  const nlohmann::json ok = {{"status", "ok"}, {"ct_to_camera", {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 500}, {0, 0, 0, 1}}}};
  std::ofstream(out + "/registration.json") << ok.dump();
  for (const char* name : {"registered.ply", "camera_model_to_ct.tfm", "ct_volume_to_camera.tfm", "camera_face.vtk", "report.html"})
    std::ofstream(out + "/" + name) << "earlier run\n";
}

std::vector<std::string> temporaries_under(const std::string& dir) {
  std::vector<std::string> found;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return found;
  for (const auto& entry : fs::recursive_directory_iterator(dir, ec))
    if (is_temporary_name(entry.path().string())) found.push_back(entry.path().string());
  return found;
}

void expect_answer(const BadInput& c) {
  SCOPED_TRACE(c.name);
  const RunResult r = run_cli(c.args);
  EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.err;
  const std::vector<std::string> lines = split_lines(r.err);
  ASSERT_FALSE(lines.empty()) << "no message on stderr";
  const std::string& error = lines.back();
  std::printf("| %s | %d | `%s` |\n", c.name.c_str(), r.exit_code, error.c_str());  // docs/bad_inputs.md's table
  EXPECT_EQ(error.rfind("facereg", 0), 0u) << r.err;
  EXPECT_NE(error.find(c.input), std::string::npos) << "the line does not name " << c.input << ": " << error;
  EXPECT_NE(error.find(c.says), std::string::npos) << "the line does not say \"" << c.says << "\": " << error;
  for (size_t i = 0; i + 1 < lines.size(); ++i) EXPECT_TRUE(is_progress(lines[i])) << "more than one error line: " << r.err;
  for (const char* raw : {"json.exception", "bad_alloc", "what():", "ITK ERROR", "179769313486231570"})
    EXPECT_EQ(r.err.find(raw), std::string::npos) << "raw library text: " << r.err;
  if (c.out.empty()) return;
  EXPECT_TRUE(temporaries_under(c.out).empty()) << "half-written file left: " << temporaries_under(c.out).front();
  const std::string json = c.out + "/registration.json";
  if (fs::exists(json)) {
    std::ifstream in(json);
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << json << " does not parse";
    EXPECT_NE(j.value("status", ""), "ok") << json << " says ok after exit " << r.exit_code;
    EXPECT_FALSE(j.contains("ct_to_camera")) << json << " holds a transform after exit " << r.exit_code;
  }
  if (c.exit_code == 3 && c.args.rfind("register", 0) == 0) {
    EXPECT_TRUE(fs::exists(json)) << "a refusal without registration.json";
  }
  for (const char* name : {"registered.ply", "camera_model_to_ct.tfm", "ct_volume_to_camera.tfm", "camera_face.vtk"})
    EXPECT_FALSE(fs::exists(c.out + "/" + name)) << name << " left after exit " << r.exit_code;
  if (c.exit_code == 2) {
    EXPECT_FALSE(fs::exists(c.out + "/report.html")) << "an earlier report.html left after exit 2";
  }
}

}  // namespace facereg::test
