// facereg convert: a RealSense .bag -> the Open3D capture folder (depth aligned to colour), so
// every tool that reads folders can use the recording; bag.json beside it says what was read.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "facereg/capture/bag.hpp"
#include "facereg/capture/capture.hpp"
#include "facereg/core/error.hpp"
#include "facereg/core/output_file.hpp"

namespace facereg::cli {
namespace {

struct ConvertArgs {
  std::string bag, out;
  int frames = 0;  // 0: every frame from --start on
  int start = 0;
};

nlohmann::json camera_json(const StreamCamera& c) {
  return {{"width", c.pinhole.width},
          {"height", c.pinhole.height},
          {"fx", c.pinhole.fx},
          {"fy", c.pinhole.fy},
          {"cx", c.pinhole.cx},
          {"cy", c.pinhole.cy},
          {"distortion_model", distortion_model_name(c.distortion.model)},
          {"distortion_coeffs", c.distortion.coeffs}};
}

int run_convert(const ConvertArgs& a) {
  // The folder holds this recording's frames only, even when this run fails (a used folder's
  // extra frames would be fused by --frames).
  make_output_folder(a.out, "--out");
  remove_output((std::filesystem::path(a.out) / "bag.json").string());
  clear_capture(a.out);
  const BagReader bag(a.bag);
  const int available = bag.frames();
  const int count = a.frames > 0 ? a.frames : available - a.start;
  if (a.start >= available || count < 1 || static_cast<long long>(a.start) + count > available)
    throw InputError(a.bag + ": frames " + std::to_string(a.start) + ".." +
                     std::to_string(static_cast<long long>(a.start) + std::max(count, 1) - 1) + " requested but the bag holds " +
                     std::to_string(available) + " depth frames");
  nlohmann::json frames = nlohmann::json::array();
  for (int f = 0; f < count; ++f) {
    write_capture(a.out, bag.read(a.start + f), f);
    frames.push_back({{"folder_frame", f},
                      {"bag_depth_frame", a.start + f},
                      {"bag_color_frame", bag.color_index(a.start + f)},
                      {"depth_time_s", bag.info().depth_times_s[a.start + f]},
                      {"color_time_s", bag.info().color_times_s[bag.color_index(a.start + f)]}});
  }
  const BagInfo& i = bag.info();
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    rows.push_back({i.depth_to_color.matrix()(r, 0), i.depth_to_color.matrix()(r, 1), i.depth_to_color.matrix()(r, 2),
                    i.depth_to_color.matrix()(r, 3)});
  const nlohmann::json j = {{"bag", a.bag},
                            {"device", i.device},
                            {"depth_topic", i.depth_topic},
                            {"color_topic", i.color_topic},
                            {"depth_camera", camera_json(i.depth_camera)},
                            {"color_camera", camera_json(i.color_camera)},
                            {"depth_to_color_mm", rows},
                            {"depth_units_m", i.depth_units},
                            {"depth_units_from_bag", i.depth_units_from_bag},
                            {"depth_frames", available},
                            {"color_frames", i.color_times_s.size()},
                            {"frames", frames}};
  const std::string path = (std::filesystem::path(a.out) / "bag.json").string();
  write_text_atomically(path, j.dump(2) + "\n");
  progress("convert", "wrote " + std::to_string(count) + " frame(s) of " + a.bag + " to " + a.out);
  return 0;
}

}  // namespace

void add_convert(CLI::App& app, Runner& run) {
  auto args = std::make_shared<ConvertArgs>();
  auto* cmd = app.add_subcommand("convert", "RealSense .bag -> capture folder (Open3D layout, depth aligned to colour)");
  cmd->add_option("--bag", args->bag, "RealSense .bag recording (RealSense Viewer, librealsense recorder, facereg simulate --bag)")
      ->required();
  cmd->add_option("--out", args->out, "Capture folder to write (camera_intrinsic.json, color/, depth/, bag.json)")->required();
  cmd->add_option("--frames", args->frames, "Convert N depth frames (default: all from --start)")->check(kFrameCount);
  cmd->add_option("--start", args->start, "First depth frame (0-based)")->check(kFrameIndex)->capture_default_str();
  cmd->callback([&run, args] { run = [args] { return guarded("convert", [args] { return run_convert(*args); }); }; });
}

}  // namespace facereg::cli
