// A capture path: folder or .bag, one frame or several fused.
#include "facereg/pipeline/load_capture.hpp"

#include <memory>

#include "facereg/capture/bag.hpp"
#include "facereg/core/error.hpp"
#include "facereg/pipeline/register.hpp"

namespace facereg {

LoadedCapture load_capture(const std::string& path, int frame, int frames) {
  LoadedCapture out;
  out.kind = is_bag_path(path) ? "bag" : "folder";
  std::unique_ptr<BagReader> bag;
  if (out.kind == "bag") bag = std::make_unique<BagReader>(path);
  out.frames_available = bag ? bag->frames() : count_frames(path);
  out.first_frame = frame;
  out.frames_fused = frames > 0 ? frames : 1;
  const long long last = static_cast<long long>(frame) + out.frames_fused - 1;  // --frame 2147483647 must not overflow
  if (frame < 0 || last >= out.frames_available)
    throw InputError(path + ": frames " + std::to_string(frame) + ".." + std::to_string(last) + " requested but the capture holds " +
                     std::to_string(out.frames_available));
  std::vector<Capture> read;
  for (int f = frame; f < frame + out.frames_fused; ++f) read.push_back(bag ? bag->read(f) : read_capture(path, f));
  out.capture = fuse_frames(read);
  return out;
}

}  // namespace facereg
