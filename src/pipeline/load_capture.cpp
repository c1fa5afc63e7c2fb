// A capture path: folder or .bag, one frame or several fused.
#include "facereg/pipeline/load_capture.hpp"

#include <algorithm>

#include "facereg/capture/bag.hpp"
#include "facereg/core/error.hpp"
#include "facereg/pipeline/register.hpp"

namespace facereg {

CaptureFrames::CaptureFrames(const std::string& path, double folder_fps)
    : path_(path), kind_(is_bag_path(path) ? "bag" : "folder"), folder_fps_(folder_fps) {
  if (kind_ == "bag") bag_ = std::make_unique<BagReader>(path);
  frames_ = bag_ ? bag_->frames() : count_frames(path);
}

CaptureFrames::~CaptureFrames() = default;

Capture CaptureFrames::read(int frame) const { return bag_ ? bag_->read(frame) : read_capture(path_, frame); }

Capture CaptureFrames::read_depth(int frame) const { return bag_ ? bag_->read(frame) : read_capture(path_, frame, false); }

double CaptureFrames::stamp_s(int frame) const {
  if (bag_) {
    const auto& t = bag_->info().depth_times_s;
    if (frame >= 0 && frame < static_cast<int>(t.size())) return t[frame];
  }
  return frame / folder_fps_;
}

namespace {

// What both loaders start from: the source's kind and frame count.
LoadedCapture loaded_from(const CaptureFrames& source) {
  LoadedCapture out;
  out.kind = source.kind();
  out.frames_available = source.frames();
  return out;
}

// `read` fused into `out` (fuse_frames), its first frame kept alone as `single` when there are more.
void fuse_into(LoadedCapture& out, std::vector<Capture>& read) {
  out.frames_fused = static_cast<int>(read.size());
  out.capture = fuse_frames(read);
  if (read.size() > 1) out.single = std::move(read.front());
}

}  // namespace

LoadedCapture load_capture(const std::string& path, int frame, int frames) {
  const CaptureFrames source(path);
  LoadedCapture out = loaded_from(source);
  out.first_frame = frame;
  const int count = frames > 0 ? frames : 1;
  const long long last = static_cast<long long>(frame) + count - 1;  // --frame 2147483647 must not overflow
  if (frame < 0 || last >= out.frames_available)
    throw InputError(path + ": frames " + std::to_string(frame) + ".." + std::to_string(last) + " requested but the capture holds " +
                     std::to_string(out.frames_available));
  std::vector<Capture> read;
  for (int f = frame; f < frame + count; ++f) read.push_back(f == frame ? source.read(f) : source.read_depth(f));
  fuse_into(out, read);
  return out;
}

LoadedCapture load_still_capture(const std::string& path, int max_frames, const StillnessOptions& options) {
  const CaptureFrames source(path);
  LoadedCapture out = loaded_from(source);
  const int last = std::min(std::max(1, max_frames), out.frames_available);
  std::vector<Capture> read;
  read.reserve(static_cast<size_t>(std::max(1, last)));
  read.push_back(source.read(0));  // InputError naming the path when there is none
  // Later frames without their colour: fuse_frames takes the first frame's.
  out.motion = check_leading_frames(
      read.front(), last, [&source](int f) { return source.read_depth(f); }, [&read](Capture&& c) { read.push_back(std::move(c)); },
      options);
  if (!out.motion.empty() && !out.motion.back().still) {
    out.fusion_stop = "motion";
    out.fusion_stop_detail = "frame " + std::to_string(read.size()) + " against frame 0: " + out.motion.back().why;
  } else {
    out.fusion_stop = last < out.frames_available ? "default" : "capture";
    out.fusion_stop_detail = last < out.frames_available
                                 ? "the default " + std::to_string(last) + " of " + std::to_string(out.frames_available) + " frames"
                                 : "all " + std::to_string(out.frames_available) + " frame(s) of the capture";
  }
  fuse_into(out, read);
  return out;
}

}  // namespace facereg
