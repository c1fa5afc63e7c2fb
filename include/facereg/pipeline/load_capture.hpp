/// "A capture path" as every command takes it: a capture folder (Open3D layout) or a RealSense
/// .bag, one frame or N consecutive frames fused (fuse_frames). The one place that decides. @file
#pragma once

#include <memory>
#include <string>

#include "facereg/capture/capture.hpp"
#include "facereg/capture/stillness.hpp"

namespace facereg {

class BagReader;

/// The frames of a capture path, read one at a time (a bag stays open; nothing is preloaded).
/// Throws InputError naming the path when it is unreadable.
class CaptureFrames {
 public:
  /// `folder_fps`: a capture folder has no time stamps; frame f is at f / folder_fps.
  explicit CaptureFrames(const std::string& path, double folder_fps = 30.0);
  ~CaptureFrames();
  CaptureFrames(const CaptureFrames&) = delete;
  CaptureFrames& operator=(const CaptureFrames&) = delete;

  const std::string& kind() const { return kind_; }  ///< "folder" or "bag"
  int frames() const { return frames_; }             ///< depth frames
  Capture read(int frame) const;                     ///< 0-based
  /// The depth of `frame` (a folder's colour is not read; a bag's frame is read whole).
  Capture read_depth(int frame) const;
  double stamp_s(int frame) const;  ///< the bag's depth header stamp, or frame / folder_fps

 private:
  std::string path_, kind_;
  double folder_fps_ = 30.0;
  int frames_ = 0;
  std::unique_ptr<BagReader> bag_;
};

struct LoadedCapture {
  Capture capture;           ///< the frame, or the fused frames
  Capture single;            ///< frames_fused > 1: the first of them alone (its own noise: RegisterOptions::frame_noise)
  std::string kind;          ///< "folder" or "bag"
  int first_frame = 0;       ///< 0-based
  int frames_fused = 1;      ///< frames behind `capture`
  int frames_available = 0;  ///< depth frames in the folder / bag
  /// Why no more frames were fused: "requested" (a frame or a count asked for), "capture" (the
  /// capture holds no more), "default" (kDefaultStillFrames reached) or "motion" (the next frame
  /// moved against the first: StillnessCheck).
  std::string fusion_stop = "requested";
  std::string fusion_stop_detail;  ///< one line: the count, or the frame that moved and by how much
  /// load_still_capture: the check of each frame after the first that was read (the fused ones,
  /// then the one that moved, if any).
  std::vector<FrameMotion> motion;
};

/// How many still frames `register` fuses when not told (docs/benchmarks.md, "Fusing a
/// recording's still frames by default"): beyond ~10 the fused noise hardly falls (a still scene
/// repeats part of a stereo camera's noise) while reading and fusing cost ~5 ms a frame.
constexpr int kDefaultStillFrames = 10;

/// frames == 0: frame `frame` alone; frames > 0: frames first..first+frames-1 fused, where
/// first = `frame`. Throws InputError naming the path when it holds too few frames or is unreadable.
LoadedCapture load_capture(const std::string& path, int frame = 0, int frames = 0);

/// The leading still frames of the capture fused: frames 0, 1, ... up to `max_frames` while each
/// is still against frame 0 (StillnessCheck); a one-frame capture is read as load_capture(path)
/// reads it. Throws InputError as load_capture.
LoadedCapture load_still_capture(const std::string& path, int max_frames = kDefaultStillFrames, const StillnessOptions& options = {});

}  // namespace facereg
