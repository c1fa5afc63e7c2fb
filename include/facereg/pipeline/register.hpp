/// The registration pipeline, one capture at a time against a CT prepared once:
/// capture -> camera landmarks -> coarse (landmarks) -> face crop -> fine (ICP) -> verdict. @file
#pragma once

#include <algorithm>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facereg/capture/capture.hpp"
#include "facereg/capture/depth_noise.hpp"
#include "facereg/capture/occluders.hpp"
#include "facereg/capture/skin_colour.hpp"
#include "facereg/coarse/coarse.hpp"
#include "facereg/coarse/surface_search.hpp"
#include "facereg/face/camera_landmarks.hpp"
#include "facereg/face/face_detector.hpp"
#include "facereg/fine/face_region.hpp"
#include "facereg/fine/fine.hpp"
#include "facereg/skin/skin.hpp"
#include "facereg/verdict/advice.hpp"
#include "facereg/verdict/stability.hpp"
#include "facereg/verdict/verdict.hpp"
#include "facereg/volume/read_volume.hpp"

namespace facereg {

/// Everything the CT gives, prepared once and reused for every capture.
struct CtModel {
  Mesh skin;                 ///< LPS mm
  Landmarks3D landmarks;     ///< CT face landmarks on the skin, LPS mm
  FaceRegion region;         ///< the face region, from the landmarks
  FineTarget target;         ///< skin samples of the region (+ margin) with normals, KD-tree built
  std::vector<Vec3> probes;  ///< points inside the head where the verdict gauges the TRE (interior_probe_points)
  /// The surface search's turns on this target (default turns), prepared once: each search reads
  /// them instead of deriving them again (the same poses; surface_search.hpp), once their key
  /// matches the target's (FineTarget::key, kept in `target` since make_fine_target: the check is
  /// free, and turns of another model are never read). Shared by copies.
  std::shared_ptr<const SurfaceSearchTurns> search_turns;
  double iso_hu = 0;     ///< skin iso-value, volume units (NaN when unknown, e.g. from a cached model)
  std::string modality;  ///< "CT" or "MR" (DICOM tag, else the histogram's guess); empty when unknown
  /// The verdict's skin-model error for this volume (SkinInfo::model_sigma_mm; the CT default
  /// when unknown): register_capture puts it in the noise model.
  double model_sigma_mm = NoiseModel{}.model_sigma_mm;
  struct Timing {
    double read_s = 0, skin_s = 0, face_s = 0, target_s = 0, total_s = 0;
  } timing;
};

struct CtModelOptions {
  double sample_spacing_mm = 1.0;  ///< CT skin samples for the fine stage (~ the camera's pixel footprint)
  /// The target reaches this far beyond the face region, so that camera points at the crop's edge
  /// find their true match (a target cut at the crop would pull them inward).
  double target_margin_mm = 20.0;
};

/// From a skin mesh and its landmarks (throws Refusal when the landmarks do not give a face frame).
CtModel make_ct_model(Mesh skin, const Landmarks3D& landmarks, const CtModelOptions& options = {});
/// What the volume and its skin tell the model: level, modality, the verdict's model sigma.
void set_volume_facts(CtModel& model, const VolumeReadInfo& read, const SkinInfo& skin);
/// The model `register --ct` makes of a volume whose skin it has extracted: the face's landmarks
/// (find_ct_face) less those on the field of view's edge (drop_landmarks_at_field_edge: the sample
/// CT's lower lip 55-58 lie on its bottom slice, on the cut, not on the lip), make_ct_model and the
/// volume's facts. The one way from a volume to a model: `register --ct`, prepare_ct_model, `bench`
/// and the studies take it, so that a study measures the model the tool registers against.
/// timing.face_s is the landmarks' time. Throws Refusal.
CtModel ct_model_from_skin(Mesh skin, const SkinInfo& skin_info, const Volume& volume, const VolumeReadInfo& read,
                           const FaceDetector& detector, const CtModelOptions& options = {});
/// read_volume + extract_skin + ct_model_from_skin. Throws InputError / Refusal.
CtModel prepare_ct_model(const std::string& ct_path, const FaceDetector& detector, const CtModelOptions& options = {});
/// The output folder of `facereg ct-face` (skin.ply, ct_face.json) as a model: skips the CT
/// (modality, level and model sigma from ct_face.json when it has them).
CtModel load_ct_model(const std::string& ct_face_dir, const CtModelOptions& options = {});

/// The face points fine registers: those of `points` (camera mm) whose position under
/// `ct_to_camera`^-1 lies in the CT face region, at most `max_points` of them evenly spaced in
/// their order (fine-stage time), and their median depth (the noise model's z).
struct FaceCrop {
  std::vector<Vec3> points;  ///< subsampled to max_points
  size_t pixels = 0;         ///< face pixels kept, before the subsampling
  size_t left_out = 0;       ///< face pixels `left_out` took away
  double median_z_mm = 0;
  /// Face pixels per kept point (>= 1 when subsampled): what Evidence::pixels_per_point counts.
  double pixels_per_point() const { return static_cast<double>(pixels) / static_cast<double>(std::max<size_t>(1, points.size())); }
};
/// `left_out` (optional): a face point for which it returns true is not kept, only counted.
FaceCrop crop_face(const CtModel& model, const std::vector<Vec3>& points, const Rigid& ct_to_camera, size_t max_points,
                   const std::function<bool(const Vec3&)>& left_out = {});

/// The fine options for these `face` points (camera mm): `base` with the noise model's sigma at
/// the points' median depth (noise_sigma_mm, the kernel scale and inlier test of a point without
/// its own) and the model's per-point sigma (point_sigma_mm: depth and incidence). The one place
/// register_capture, the tracker and the studies take them from, so that a fit re-run outside the
/// pipeline weighs its points as the pipeline did.
FineOptions fine_options_for(const FineOptions& base, const NoiseModel& noise, const std::vector<Vec3>& face);

/// Per-pixel mean of the valid depths of `frames` (same camera) within max(10 mm, 2 % of z) of
/// their median (a pixel flickering onto another surface); a pixel valid, or near its median, in
/// fewer than half the frames is dropped (flicker at edges). The fused depth has a finer unit than
/// the frames' (up to 1/8 of it, as 16 bits hold the farthest depth): the mean is finer than a
/// unit. Colour from the first frame.
Capture fuse_frames(const std::vector<Capture>& frames);

struct RegisterOptions {
  CameraLandmarkOptions landmarks;
  OccluderOptions occluders;  ///< what stands off the face is removed before the crop and the search
  /// What lies on the face and is not skin-coloured is left out of the crop (the colour learned on
  /// the forehead under the coarse pose) and of the surface search (learned in the skin locus).
  SkinColourOptions skin_colour;
  CoarseOptions coarse;
  FineOptions fine;  ///< noise_sigma_mm is set from the noise model per capture
  VerdictThresholds verdict;
  /// How the advice on a fit's `precision` is bounded (advice.hpp): the nearest distance, the margin.
  AdviceOptions advice;
  /// No face in the colour frame nor the depth surface (a head turned beyond ~35 deg), or a
  /// landmark pose that fine and the verdict refused (the landmarks of a turned face can be far
  /// off): search the pose over the surface before refusing (surface_search.hpp).
  bool surface_search = true;
  SurfaceSearchOptions search;
  int frames = 1;  ///< how many frames the capture fused (noise model)
  /// frames > 1: the noise measured on one of the fused frames alone (estimate_depth_noise): with
  /// the fused capture's own it gives how much of the noise fusing removed (a still scene repeats
  /// much of a stereo camera's error); not ok = the fused noise against the independent-noise
  /// sqrt(pi / 2n) (NoiseModel::fusion_factor). Used when first_frame is not given.
  DepthNoiseEstimate frame_noise;
  /// frames > 1: the first of the fused frames alone (not owned); its noise is measured as the
  /// fused capture's is, on the same pixels (register_capture), in place of frame_noise.
  /// register_fused sets it.
  const Capture* first_frame = nullptr;
  /// frames > 1: the depth unit of the fused frames (mm; NoiseModel::frame_depth_unit_mm). register_fused fills it.
  double frame_depth_unit_mm = 0;
  /// Measure the capture's depth noise (depth_noise.hpp) and scale the noise model by it; false =
  /// the datasheet's (scale 1).
  bool measure_noise = true;
  size_t max_face_points = 8000;  ///< pixel-stride subsampling above this (fine-stage time)
  /// A pose known from elsewhere: no landmarks and no search; the crop, fine and the verdict
  /// start from it (camera_landmarks.path "given"). The studies give the TRUE pose, to measure
  /// what fine and the verdict make of a capture when the coarse stage is perfect (the ceiling).
  std::optional<Rigid> given_pose;
};

/// Seconds per stage. coarse_s holds the surface search (search_s) when it ran; crop_s, fine_s and
/// verdict_s sum over both routes when the landmark pose was refused and the search's was judged.
struct RegistrationTiming {
  double landmarks_s = 0, occluders_s = 0, noise_s = 0, coarse_s = 0, search_s = 0, crop_s = 0, fine_s = 0, verdict_s = 0, total_s = 0;
};

struct Registration {
  bool ok = false;
  std::string stage;                       ///< the stage that refused: "landmarks", "coarse", "fine", "verdict"; empty when ok
  std::string reason;                      ///< why, one line
  std::string rule;                        ///< the verdict test that refused (Verdict::rule); empty otherwise
  Rigid ct_to_camera = Rigid::Identity();  ///< meaningful only when ok
  CameraLandmarks camera_landmarks;
  CoarseResult coarse;
  SurfaceSearchResult search;  ///< filled when the camera landmarks were not found
  FineResult fine;
  Evidence evidence;
  Stability stability;
  /// What would bring the fit's `precision` spread under the limit (advice.hpp), computed for every
  /// fit that gave a predicted spread, accepted or not; a `precision` refusal's reason says it.
  CaptureAdvice advice;
  NoiseModel noise;
  std::vector<Vec3> face_points;      ///< camera mm, the cropped face points fine registered
  size_t occluder_pixels = 0;         ///< depth pixels find_occluders removed
  SkinColour skin_colour;             ///< the capture's skin colour, learned on the forehead under the coarse pose
  size_t not_skin_pixels = 0;         ///< face-region depth pixels left out of the crop by their colour
  DepthNoiseEstimate noise_estimate;  ///< the capture's own noise (when measure_noise)
  RegistrationTiming timing;
};

/// The capture's own depth noise as register_capture measures it: on the head the surface search
/// reads -- within DepthNoiseOptions::near_band_mm of `head_front_z_mm` (head_front_z of the
/// capture's depth points without the occluders; not finite: the 2nd percentile depth) -- with the
/// pixels `occluders` marks (find_occluders) left out.
DepthNoiseEstimate measure_capture_noise(const Capture& capture, const Image<uint8_t>& occluders, double head_front_z_mm);

/// The noise model register_capture starts from for `capture` (its depth unit and, when recorded,
/// its depth mode's focal), `frames` fused frames of depth unit `frame_depth_unit_mm` (frames > 1),
/// and the CT model's sigma: before set_measured.
NoiseModel capture_noise_model(const Capture& capture, double model_sigma_mm, int frames = 1, double frame_depth_unit_mm = 0);

/// Never throws for an untrustworthy result (ok = false with the reason); InputError only for a
/// capture that cannot be used.
Registration register_capture(const CtModel& model, const Capture& capture, const FaceDetector& detector,
                              const RegisterOptions& options = {});

/// Fuses `frames` (fuse_frames) and registers the fusion as register_fused does; timing.total_s
/// includes the fusing.
Registration register_frames(const CtModel& model, const std::vector<Capture>& frames, const FaceDetector& detector,
                             RegisterOptions options = {});

/// Registers `fused`, the fusion of `frames` frames (fuse_frames; 1: a single frame), with
/// options.frames = `frames` and, when frames > 1, the depth unit of `first` (the first of those
/// frames alone) as options.frame_depth_unit_mm and as options.first_frame (its noise measured
/// beside the fusion's, when measure_noise); timing.total_s includes that measurement.
/// For a capture fused already (load_capture); register_frames fuses first.
Registration register_fused(const CtModel& model, const Capture& fused, int frames, const Capture& first, const FaceDetector& detector,
                            RegisterOptions options = {});

}  // namespace facereg
