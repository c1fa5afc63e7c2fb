// Output files: written whole or not at all (temporary + rename), no earlier run's result
// beside a new one, runs killed while writing leave nothing that parses as a result, and two
// runs on one CT model at once both succeed.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "bad_input_matrix.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/output_file.hpp"
#include "reg_fixture.hpp"
#include "register_cli_fixture.hpp"
#include "test_support.hpp"

namespace facereg::test {
namespace {

namespace fs = std::filesystem;

TEST(OutputFiles, WriteAtomicallyLeavesTheOldFileOrTheNewOne) {
  const std::string dir = scratch_dir("output_files_atomic");
  const std::string path = dir + "/result.json";
  EXPECT_EQ(fs::path(temporary_name(path)).extension(), ".json");  // ITK and VTK pick their format by it
  EXPECT_TRUE(is_temporary_name(temporary_name(path)));
  EXPECT_FALSE(is_temporary_name(path));
  write_text_atomically(path, "first");
  EXPECT_EQ(slurp(path), "first");
  // A writer that fails halfway: the old file stays, no temporary is left, the error names the file.
  try {
    write_atomically(path, [](const std::string& temporary) {
      std::ofstream(temporary) << "half";
      throw std::runtime_error("disk full");
    });
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": cannot write (disk full)"), std::string::npos) << e.what();
  }
  EXPECT_EQ(slurp(path), "first");
  EXPECT_TRUE(temporaries_under(dir).empty());
  // A folder in the way of the rename.
  fs::create_directories(dir + "/taken.json/inside");
  EXPECT_THROW(write_text_atomically(dir + "/taken.json", "x"), InputError);
  EXPECT_TRUE(temporaries_under(dir).empty());
  EXPECT_THROW(remove_output(dir + "/taken.json"), InputError);
}

TEST(OutputFiles, RemoveOutputClearsDeadRunsTemporariesOnly) {
  const std::string dir = scratch_dir("output_files_remove");
  const pid_t child = fork();
  if (child == 0) _exit(0);
  waitpid(child, nullptr, 0);  // a process id no longer alive
  const std::string dead = dir + "/registration.tmp-" + std::to_string(child) + ".json";
  const std::string alive = dir + "/registration.tmp-1.json";  // init: alive
  const std::string other = dir + "/registered.tmp-" + std::to_string(child) + ".ply";
  for (const std::string& f : {dead, alive, other, dir + "/registration.json"}) std::ofstream(f) << "x";
  remove_output(dir + "/registration.json");
  EXPECT_FALSE(fs::exists(dir + "/registration.json"));
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(alive)) << "a running process's temporary was removed";
  EXPECT_TRUE(fs::exists(other)) << "another output's temporary was removed";
  remove_output(dir + "/never_written.json");  // absent is fine
}

bool parses_as_json(const std::string& file) {
  std::ifstream in(file);
  return !nlohmann::json::parse(in, nullptr, false).is_discarded();
}

// What a reader may find in --out after a run was killed: each file complete, and
// registration.json (written last) only beside the complete files it speaks for.
void expect_no_half_result(const std::string& out, const std::string& when) {
  SCOPED_TRACE(when);
  const std::string json = out + "/registration.json";
  if (fs::exists(json)) {
    ASSERT_TRUE(parses_as_json(json)) << "half a registration.json";
    std::ifstream in(json);
    const auto j = nlohmann::json::parse(in);
    EXPECT_TRUE(j.contains("status"));
    if (j.value("status", "") == "ok") {
      for (const char* name : {"registered.ply", "camera_model_to_ct.tfm", "ct_volume_to_camera.tfm", "camera_face.vtk", "report.html"})
        EXPECT_TRUE(fs::exists(out + "/" + name)) << name << " missing beside an ok registration.json";
    }
  }
  if (fs::exists(out + "/report.html")) {
    const std::string page = slurp(out + "/report.html");
    EXPECT_NE(page.find("</html>"), std::string::npos) << "half a report.html";
  }
  for (const char* name : {"camera_model_to_ct.tfm", "ct_volume_to_camera.tfm"}) {
    if (fs::exists(out + "/" + name)) {
      EXPECT_NE(slurp(out + "/" + name).find("FixedParameters"), std::string::npos) << "half " << name;
    }
  }
  if (fs::exists(out + "/registered.ply")) {
    const std::string ply = slurp(out + "/registered.ply");
    EXPECT_EQ(ply.rfind("ply\n", 0), 0u) << "half registered.ply";
  }
}

// Starts the CLI in the background; returns its process id.
pid_t spawn_cli(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    std::vector<char*> argv;
    const std::string exe = cli();
    argv.push_back(const_cast<char*>(exe.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

std::string capture_for_outputs() {
  static const std::string dir = [] {
    SimulateOptions so;
    so.seed = 12;
    return write_sim("output_files_capture", prepared_ct().skin, so);
  }();
  return dir;
}

// SIGKILL at random moments of a register run and the moment its first temporary appears (the
// write phase); every time, what is left in --out is whole or absent. The next run clears the
// dead run's temporaries. Then two runs on one model at once.
TEST(OutputFiles, KilledOrConcurrentRegisterRunsLeaveWholeResults) {
  const std::string model = ct_model_dir(), capture = capture_for_outputs();
  const std::string out = scratch_dir("output_files_killed");
  const std::vector<std::string> args = {"register", "--ct-model", model, "--capture", capture, "--out", out};
  using Clock = std::chrono::steady_clock;
  auto t = Clock::now();
  ASSERT_EQ(wait_exit(spawn_cli(args)), 0);
  const double run_s = std::chrono::duration<double>(Clock::now() - t).count();
  expect_no_half_result(out, "complete run");
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> when(0.5 * run_s, 1.1 * run_s);  // the second half: writing
  int killed_writing = 0;
  for (int k = 0; k < 4; ++k) {
    const pid_t pid = spawn_cli(args);
    bool ended = false;
    if (k < 2) {
      std::this_thread::sleep_for(std::chrono::duration<double>(when(rng)));
    } else {  // the moment a temporary shows up (however slow the machine), unless the run ends first
      while (temporaries_under(out).empty() && !(ended = waitpid(pid, nullptr, WNOHANG) == pid))
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      killed_writing += !ended;
    }
    if (!ended) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    expect_no_half_result(out, "killed run " + std::to_string(k));
  }
  EXPECT_GE(killed_writing, 1) << "no kill landed in the write phase";
  ASSERT_EQ(wait_exit(spawn_cli(args)), 0);
  expect_no_half_result(out, "run after the kills");
  EXPECT_TRUE(temporaries_under(out).empty()) << "a killed run's temporary outlived the next run";

  // Two runs on one CT model at once (the model folder is only read) both succeed.
  const std::string a = scratch_dir("output_files_concurrent_a"), b = scratch_dir("output_files_concurrent_b");
  const pid_t pa = spawn_cli({"register", "--ct-model", model, "--capture", capture, "--out", a});
  const pid_t pb = spawn_cli({"register", "--ct-model", model, "--capture", capture, "--out", b});
  EXPECT_EQ(wait_exit(pa), 0);
  EXPECT_EQ(wait_exit(pb), 0);
  EXPECT_EQ(read_json(a + "/registration.json")["ct_to_camera"], read_json(b + "/registration.json")["ct_to_camera"]);
}

int count_files(const std::string& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.is_regular_file();
  return n;
}

// simulate (and convert, through the same clear_capture) into a used folder: only its own
// frames are there afterwards, so --frames cannot fuse an earlier capture into the new one.
TEST(OutputFiles, SimulateIntoAUsedFolderKeepsOnlyItsFrames) {
  const std::string out = scratch_dir("output_files_simulate_used");
  auto r = run_cli("simulate --flat-target --frames 3 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(count_files(out + "/depth"), 3);
  std::ofstream(out + "/color/000007.jpg") << "an earlier JPEG frame";
  r = run_cli("simulate --flat-target --frames 1 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(count_files(out + "/depth"), 1);
  EXPECT_EQ(count_files(out + "/color"), 1);
  EXPECT_TRUE(parses_as_json(out + "/ground_truth.json"));
  // A failing simulate leaves no earlier truth behind.
  r = run_cli("simulate --flat-target --frames 0 --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(out + "/ground_truth.json"));
}

}  // namespace
}  // namespace facereg::test
