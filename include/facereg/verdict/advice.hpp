/// What would bring a capture's `precision` spread under the limit: the camera nearer the face,
/// or more still frames fused, predicted from the capture's own evidence (its measured noise, its
/// predicted spread and the misfit factor on it, its range; docs/verdict.md, "Advice"). `precision`
/// refuses a fit whose standard error at the worst target exceeds 2/3 mm: one capture's information
/// limit at that pose, not a fault, and a refusal a user can act on when it says how to capture
/// the face so that it passes. @file
#pragma once

#include <string>
#include <vector>

#include "facereg/capture/depth_mode.hpp"
#include "facereg/verdict/verdict.hpp"

namespace facereg {

/// Where the face lies in the colour frame (its registered points' bounding box, pixels), and the
/// frame: how much nearer the camera can come before the face leaves it.
struct FaceInFrame {
  double u_min = 0, u_max = 0, v_min = 0, v_max = 0;
  PinholeCamera camera;
  /// spread_distance_exponent of the fit; 0 = the equal-weight law's own scaling.
  double distance_exponent = 0;
  /// The face's relief toward the camera: its median depth minus its nearest point's (the nose tip
  /// when frontal, 40-60 mm). A re-capture moves every depth alike, so the nearest lies this much
  /// nearer than the advised median: what must stay beyond the depth mode's Min-Z.
  double relief_mm = 0;
  /// The depth imagers' focal length in the capture's depth mode (Capture::depth_focal_px); 0 = not
  /// known: the advice keeps AdviceOptions::min_face_depth_mm and advises no mode.
  double depth_focal_px = 0;
};

/// The face's points projected into `camera` (the capture's colour camera), their relief, and the
/// capture's depth mode (its depth imagers' focal length, 0 = not known).
FaceInFrame face_in_frame(const std::vector<Vec3>& camera_face_points, const PinholeCamera& camera, double depth_focal_px = 0);

/// How the fit's own noise-predicted spread (predicted_pose_covariance, every point's sigma from
/// NoiseModel::point_sigma_mm with its incidence) scales with the camera's distance: p in
/// spread ~ k^p, read between k = 1 and k = `ratio` (the stereo noise x k^2 at every point, the
/// points per noise patch x k^2). The equal-weight law gives p = 3 where the stereo noise is all of
/// sigma; the CT model's floor, which dominates a grazing point's residual, lowers it (2.6 on a 2x
/// face at 700 mm, yaw -35 deg: tests/test_advice.cpp). 0 when the covariance is not finite.
double spread_distance_exponent(const FineTarget& target, const std::vector<Vec3>& camera_face_points, const FineResult& fine,
                                const NoiseModel& noise, double points_per_patch, const std::vector<Vec3>& probes_ct, double ratio = 0.75);

struct AdviceOptions {
  /// The advised distance brings the predicted spread to this share of the limit, not to the limit
  /// itself: a re-capture's own spread scatters about the prediction (its measured noise scale and
  /// misfit factor are readings; predicted / measured 10th-90th percentile 0.79-1.24 over 140
  /// re-captures, envelope seeds 1-3), and so does its noise share of the spread (the skin offset's
  /// share is geometry and holds). At 0.9 a quarter of the re-captures were refused again by
  /// `precision`; 0.75 is where ~95 % of those 140 would pass, read off their predicted / measured
  /// noise share, and was then shown on seeds 4-6 (docs/benchmarks.md, "The re-capture protocol").
  double margin = 0.75;
  /// The nearest face depth (median over the face's points) advised: the verdict's thresholds were
  /// measured from 400 mm on (the envelope's nearest skin 400-700 mm). The depth mode's Min-Z under
  /// the face's relief (min_z_margin_mm) floors it further where the capture says its mode.
  double min_face_depth_mm = 400;
  /// Where the capture's depth mode is known (FaceInFrame::depth_focal_px), the nearest advised is
  /// also the mode's Min-Z (depth_mode.hpp) + the face's relief + this margin: nearer, the nose gets
  /// no depth. 10 mm: the depth noise is < 0.3 mm there, the rest is the user's placement.
  double min_z_margin_mm = 10;
  /// The D415 depth modes the advice may choose among when the capture's is known (the capture's own
  /// is preferred on a tie): a coarser mode sees nearer (Min-Z ~ f) at noise ~ 1 / f per point and
  /// noise patches ~ 1 / f^2 the face's, so its spread at one depth is (f / f_mode)^2 x
  /// (predict_precision_spread_mm); 848 x 480 at 400 mm holds what 1280 x 720 does at ~525 mm.
  std::vector<DepthMode> depth_modes = {DepthMode{1280, 720}, DepthMode{848, 480}};
  /// The farthest reported (where a passing capture's spread would reach the limit): the verdict
  /// was calibrated up to ~800 mm.
  double max_face_depth_mm = 800;
  /// The face's bounding box must stay this share of the frame's width / height inside it.
  double frame_margin = 0.05;
  /// The most still frames advised: 3 s at 30 fps, longer than a held head stays still.
  int max_frames = 90;
  /// Up to this cell chi2 the misfit factor is taken for noise's, which no distance changes (bias
  /// and standard error scale alike); beyond it, for a misfit of fixed size in mm, whose share of
  /// the pose's variance stays. Fits from the truth with no misfit score a mean 0.75-0.83 (0.85 at
  /// 2x; docs/verdict.md, "The misfit factor's null"), but a 2x face at 700 mm read 1.0 and its
  /// re-capture at 400 mm 0.26 mm against 0.65 predicted with 0.8 here (0.26 with the factor held:
  /// tests/test_advice.cpp); so the cell_chi2 rule's own limit: what passes it is held.
  double noise_cell_chi2 = 1.6;
  /// The refusals the advice also speaks for when `precision` fails too and no rule but these and
  /// `precision` does (advice_applies): rules whose figures the sensor's noise inflates as it does
  /// the pose's spread, which a nearer capture therefore mends. On the envelope every `tre_spread`
  /// refusal (the jackknife spread, 1.26-1.81 mm at 630-700 mm, 2x) and all but one `cell_chi2`
  /// refusal also failed `precision` (docs/benchmarks.md, "The re-capture protocol").
  std::vector<std::string> mendable_rules = {"tre_spread", "cell_chi2"};
};

struct CaptureAdvice {
  bool computed = false;  ///< false when the fit gave no predicted spread (fine did not converge)
  /// The refusal's reason says it (advice_applies): a refusal a capture nearer can mend.
  bool given = false;
  double face_depth_mm = 0;        ///< the capture's median face depth (Evidence::median_depth_mm)
  double limit_mm = 0;             ///< VerdictThresholds::max_predicted_spread_mm
  double precision_spread_mm = 0;  ///< Evidence::precision_spread_mm, what `precision` tested
  /// (predicted_spread_mm / precision_spread_mm)^2: the share of the spread's variance the noise
  /// model gives before the misfit factor.
  double noise_share = 0;
  /// The face depth at which the predicted spread reaches the limit, within [nearest_mm,
  /// max_face_depth_mm] (at an end when it does not reach it inside).
  double limit_depth_mm = 0;
  /// The face depth advised: where the predicted spread is margin x limit, rounded down to 10 mm,
  /// not nearer than nearest_mm; passes_at_advised says whether it gets there.
  double advised_depth_mm = 0;
  double aimed_mm = 0;  ///< AdviceOptions::margin x limit_mm, the spread the advised depth aims at
  double predicted_at_advised_mm = 0;
  double distance_exponent = 0;  ///< FaceInFrame::distance_exponent the prediction used (0: the law's own)
  bool passes_at_advised = false;
  double nearest_mm = 0;          ///< the nearest face depth advised: min_face_depth_mm, Min-Z's, or where the face still fits the frame
  bool nearest_by_frame = false;  ///< nearest_mm is the frame's, not the sensor's
  /// The depth mode advised (depth_mode_known: the capture's mode was known); the re-capture records in
  /// it. min_z_mm: its Min-Z; depth_mode_changed: not the capture's own.
  bool depth_mode_known = false;
  DepthMode depth_mode;
  double min_z_mm = 0;
  bool depth_mode_changed = false;
  double relief_mm = 0;  ///< FaceInFrame::relief_mm
  /// Fused frames: the share of one frame's noise variance the sensor repeats from frame to frame,
  /// read off the measured fusion factor f of n frames (f^2 = s + (1 - s) / n); -1 when not measured
  /// (one frame, or the fusion not measured).
  double static_share = -1;
  int frames = 1;  ///< fused in this capture
  /// The fewest still frames (up to max_frames) whose fusion brings the predicted spread to
  /// margin x limit at this distance; 0 when none does or the static share is not measured.
  int frames_needed = 0;
  int max_frames = 0;                     ///< AdviceOptions::max_frames (or the capture's count when more)
  double predicted_at_max_frames_mm = 0;  ///< with max_frames fused (0 when the static share is not measured)
  /// The forehead was not skin-coloured (SkinColour::from_face: a cap or a drape over it, or a haze
  /// over the lens), set by the caller: the sentence says so, for no distance gives the pose the
  /// forehead it leans on most (facereg_envelope_study --looks, seeds 7-10: within two captures
  /// 28-44 % of capped faces registered, 93-95 % of those without a cap, beard or haze;
  /// docs/benchmarks.md, "The envelope on faces the CT does not show").
  bool forehead_covered = false;
};

/// The spread `precision` would test if the same face were captured with its median depth at
/// `depth_mm` (same pose, the camera moved along its axis) and `frames` still frames fused (0: as
/// many as this capture), from `evidence` as decide() left it and the capture's noise model. The law
/// (the point-to-plane fit's covariance with equal weights): variance ~ c^2 / patches + w^2 / points,
/// c^2 the correlated noise per point at the median depth (the stereo noise ~ z^2, times the
/// fusion factor, with the CT model floor), patches the independent noise patches on the face
/// (~ 1 / z^2, a patch fixed in pixels), w the white quantisation (once per kept point); for the
/// distance, k^distance_exponent instead when given (spread_distance_exponent). The misfit
/// factor: the cells' chi2 up to AdviceOptions::noise_cell_chi2 is noise's and stays, the rest is a
/// misfit of fixed size whose share of the pose's variance stays (a misfit moves the pose by its
/// own size at any distance); whatever else precision_spread_mm holds beyond predicted x misfit
/// factor is held. Checked against the fit's full covariance re-weighed at another distance and
/// against re-captures there (tests/test_advice.cpp, facereg_envelope_study --retry-advised).
/// `depth_focal_px` (0 = the capture's own, noise.focal_px): recorded in a depth mode of that focal
/// instead, the stereo noise x r per point and the noise patch x r^2 in colour pixels, r =
/// noise.focal_px / depth_focal_px (the matching window is fixed in the mode's pixels).
double predict_precision_spread_mm(const Evidence& evidence, const NoiseModel& noise, const VerdictThresholds& thresholds, double depth_mm,
                                   int frames = 0, const AdviceOptions& options = {}, double distance_exponent = 0,
                                   double depth_focal_px = 0);

/// The advice for a capture `evidence` judges (decide() filled it), at any verdict.
CaptureAdvice advise_capture(const Evidence& evidence, const NoiseModel& noise, const VerdictThresholds& thresholds,
                             const FaceInFrame& frame, const AdviceOptions& options = {});

/// Whether a refusal of a fit `evidence` judges is one the advice speaks for: `precision` refused it
/// (first in decide()'s order), or a rule of options.mendable_rules did, `precision` fails too and
/// no rule fails but these.
bool advice_applies(const Evidence& evidence, const VerdictThresholds& thresholds, const AdviceOptions& options = {});

/// The advice in words for the refusal line ("the camera at <= 480 mm from the face (now 620 mm)
/// would be expected to pass: 0.60 mm predicted there ..."); empty when not computed.
std::string advice_sentence(const CaptureAdvice& advice);

/// A refusal's reason with the advice given for it (advice.given): the verdict's reason, that
/// `precision` fails too when a mendable rule refused first, and advice_sentence.
std::string refusal_with_advice(const Verdict& verdict, const CaptureAdvice& advice);

}  // namespace facereg
