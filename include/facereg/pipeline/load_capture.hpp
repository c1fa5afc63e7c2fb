/// "A capture path" as every command takes it: a capture folder (Open3D layout) or a RealSense
/// .bag, one frame or N consecutive frames fused (fuse_frames). The one place that decides. @file
#pragma once

#include <string>

#include "facereg/capture/capture.hpp"

namespace facereg {

struct LoadedCapture {
  Capture capture;           ///< the frame, or the fused frames
  std::string kind;          ///< "folder" or "bag"
  int first_frame = 0;       ///< 0-based
  int frames_fused = 1;      ///< frames behind `capture`
  int frames_available = 0;  ///< depth frames in the folder / bag
};

/// frames == 0: frame `frame` alone; frames > 0: frames first..first+frames-1 fused, where
/// first = `frame`. Throws InputError naming the path when it holds too few frames or is unreadable.
LoadedCapture load_capture(const std::string& path, int frame = 0, int frames = 0);

}  // namespace facereg
