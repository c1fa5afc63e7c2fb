/// Did the head (or the camera) move between two frames of a recording? Fusing frames of a moving
/// head averages depth of different poses: a blurred face, a wrong transform that looks
/// confident. Each frame is compared with the first on the head's depth: the rigid motion that
/// best explains the per-pixel depth change (point-to-plane along each pixel's ray, frame 0's
/// normals, robust weights), and how far it moves the head's surface. @file
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "facereg/capture/capture.hpp"

namespace facereg {

struct StillnessOptions {
  /// A frame is still when its fitted motion moves the head's surface by at most
  /// clamp(noise_factor x noise_mm, max_motion_mm, max_motion_cap_mm) RMS against the first
  /// frame: fused, such frames shift the face by at most that (their mean by about half). The
  /// noise term keeps the depth noise of a far 2x face (0.2-0.6 mm RMS of fitted "motion" between
  /// still frames) from reading as motion; the cap keeps a slow drift out of the fusion even
  /// there. Against frame 0, so a drift adds up until it is caught.
  double max_motion_mm = 0.25;
  double noise_factor = 3.0;
  double max_motion_cap_mm = 0.75;
  /// ... and when at most this share of the head's pixels jumped beyond max(10 mm, 2 % of z)
  /// (a head moved by centimetres: its depth no longer overlaps the first frame's).
  double max_jumped_share = 0.2;
  /// The head: valid depth within this of the nearest skin (the 1st percentile of the frame's
  /// depth), so the table or drape behind it, which does not move with it, is left out.
  double head_depth_mm = 120.0;
  int stride_px = 2;  ///< samples every stride_px pixels in x and y (time)
};

/// The motion of one frame against the first.
struct FrameMotion {
  bool still = false;
  double motion_rms_mm = 0;  ///< RMS over the head's samples of the fitted motion's displacement
  double motion_max_mm = 0;  ///< its largest
  double noise_mm = 0;       ///< what depth noise alone makes motion_rms_mm read (the fit's standard error, calibrated)
  double limit_mm = 0;       ///< the motion_rms_mm this frame was allowed (StillnessOptions)
  double jumped_share = 0;   ///< share of the head's samples whose depth jumped (see max_jumped_share)
  size_t samples = 0;        ///< head samples valid in both frames
  std::string why;           ///< not still: why, one line
};

/// Frame 0 of a recording prepared once (its head samples and normals), each later frame checked
/// against it.
class StillnessCheck {
 public:
  explicit StillnessCheck(const Capture& first, const StillnessOptions& options = {});
  /// Throws std::invalid_argument when `frame`'s depth image is not the first's size.
  FrameMotion check(const Capture& frame) const;
  size_t samples() const { return pixels_.size(); }  ///< head samples of the first frame

 private:
  StillnessOptions options_;
  int width_ = 0, height_ = 0;
  double first_unit_mm_ = 1;
  std::vector<int> pixels_;  ///< pixel index of each sample
  std::vector<Vec3> points_, normals_;
  double patch_samples_ = 1;  ///< samples per independent noise patch
};

/// The leading run of still frames of a recording, the one rule `register`'s default fuses by
/// (load_still_capture) and the envelope study's --still mirrors: frames 1 .. count - 1, `read(k)`
/// giving frame k, each checked against `first` in turn until one moved; `keep` receives each still
/// frame. Returns every check made (the last that of the frame that moved, if one did).
std::vector<FrameMotion> check_leading_frames(const Capture& first, int count, const std::function<Capture(int)>& read,
                                              const std::function<void(Capture&&)>& keep, const StillnessOptions& options = {});

}  // namespace facereg
