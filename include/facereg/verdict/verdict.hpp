/// The verdict: is the fine transform the truth, or refuse? A confident wrong transform is the
/// worst output, so every test below must pass, and every threshold is tied to the D415 noise
/// model (docs: the comments beside each number).
///
/// Noise model (Intel's D415 depth RMS, as in the simulator): sigma_z = z^2 * s / (f * B), with the
/// subpixel accuracy s = 0.08, baseline B = 55 mm and the depth focal length f = 1004.7 px
/// (1280 px at 65 deg HFOV): 0.29 mm at 400 mm, 0.36 mm at 500 mm, 0.71 mm at 700 mm. Each point's
/// expected point-to-plane residual sigma also holds the depth quantisation (unit/sqrt(12)) and a
/// CT model floor (the skin iso-surface on 1 x 1 x 1.5 mm voxels). @file
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "facereg/capture/capture.hpp"
#include "facereg/capture/depth_mode.hpp"
#include "facereg/coarse/coarse.hpp"
#include "facereg/fine/face_region.hpp"
#include "facereg/fine/fine.hpp"
#include "facereg/render/rasterize.hpp"

namespace facereg {

struct NoiseModel {
  double subpixel = 0.08;
  double baseline_mm = kD415BaselineMm;
  double focal_px = kD415NativeDepthFocalPx;  ///< the depth mode's (Capture::depth_focal_px when known)
  double depth_unit_mm = 1.0;                 ///< capture depth_scale in mm (quantisation step)
  int frames = 1;                             ///< fused frames (fuse_frames: per-pixel mean, flicker left out)
  /// frames > 1: the depth unit of the frames that were fused (mm; 0 = not known). Their mean
  /// dithers it: its white part is what white_sigma_mm counts.
  double frame_depth_unit_mm = 0;
  /// CT skin model error: the iso-surface of a 0.96 x 0.96 x 1.5 mm CT places the skin to ~0.1-0.2 mm.
  double model_sigma_mm = 0.15;
  /// The capture's own sensor noise against the datasheet's (capture/depth_noise.hpp), as used.
  /// The estimate sees sensor noise plus the skin's own relief off a local quadric (model_sigma_mm
  /// below, taken out in quadrature); on datasheet-noise captures it still reads 1.0-1.17, and a
  /// scale that loose lets a stretched head through (docs/verdict.md). So: 1 below
  /// kMinMeasuredScale (the verdict's calibration), the measurement above, at most kMaxScale.
  double scale = 1.0;
  double measured_scale = 0;  ///< the sensor's estimate before the rules above (0 = none)
  static constexpr double kMinMeasuredScale = 1.25;
  static constexpr double kMaxScale = 3.0;
  /// sigma_z = coefficient * z^2 by the datasheet.
  double datasheet_coefficient() const { return subpixel / (focal_px * baseline_mm); }
  /// Single-frame depth RMS at depth z (mm): the D415 model times the capture's scale.
  double sigma_z_mm(double z_mm) const { return scale * z_mm * z_mm * datasheet_coefficient(); }
  /// The fused depth's sensor sigma over one frame's, as measured (set_measured with a frame's
  /// coefficient); 0 = not measured.
  double measured_fusion = 0;
  /// Sets scale (and measured_scale) from the coefficient measured on the capture (sigma = c z^2
  /// at its median depth z; a capture fused from `frames` frames as it is); keeps 1 when c <= 0.
  /// `frame_coefficient` (frames > 1): the one measured on one of those frames alone; then the
  /// fusion factor is what the two measurements say (measured_fusion), not an assumption.
  void set_measured(double coefficient, double z_mm, double frame_coefficient = 0);
  /// The fused depth keeps this fraction of one frame's sensor noise sigma: measured_fusion when
  /// measured, else 1 / sqrt(n), the mean of n frames of independent noise (the least a sensor
  /// whose noise partly repeats from frame to frame can keep; docs/simulator.md).
  double fusion_factor() const;
  /// 1 / sqrt(n) for n = frames > 1, else 1.
  double independent_fusion_factor() const;
  /// Expected residual sigma of one (fused) point at depth z: sigma_z * fusion_factor, the depth
  /// unit's quantisation and the CT model's. Skin seen head-on on the optical axis:
  /// point_sigma_mm((0, 0, z), (0, 0, -1)).
  double sigma_mm(double z_mm) const;
  /// The depth noise grows as 1 / cos(incidence) up to this factor (the D4's stereo matching on a
  /// slanted surface; the simulator's model, and DepthNoiseOptions::grazing_cap, which measures the
  /// scale at normal incidence: the angle is counted here only).
  double grazing_cap = 3.0;
  /// Expected point-to-plane residual sigma of camera point p (camera mm) on skin of unit normal
  /// n (camera frame): the depth error (sigma_z x min(1 / cos(incidence), grazing_cap), with the
  /// quantisation) moves the point along its ray, which the residual sees x cos(incidence) / (ray
  /// z component) -- the same as head-on up to ~70 deg of incidence, less beyond (where the
  /// grazing factor stops growing) -- plus the CT model's error along the normal.
  double point_sigma_mm(const Vec3& p, const Vec3& n) const;
  /// The variance (mm^2) of camera point p's depth error along its ray on skin of unit normal n: the
  /// stereo noise x fusion x min(1 / cos(incidence), grazing_cap) and the depth unit's quantisation
  /// (point_sigma_mm carries it to the residual; the free-space test reads it along the ray).
  double ray_variance_mm2(const Vec3& p, const Vec3& n) const;
  /// The depth unit's quantisation alone (unit / sqrt(12)) as point_sigma_mm carries it to the
  /// residual: the part of it that is white, independent from pixel to pixel (|ACF| <= 0.05 at lags
  /// 1-3 px on simulated faces, docs/verdict.md), where the stereo noise is correlated. Fused
  /// frames (frame_depth_unit_mm set): the frames' unit / sqrt(12 n), as the mean of n frames whose
  /// noise dithers it leaves it (measured on the simulator: 1.05-1.12 x that, white; a noise-free
  /// frame would leave the whole unit / sqrt(12): counting less as white is the strict side), or
  /// the fused depth's own unit / sqrt(12) when larger.
  double white_sigma_mm(const Vec3& p, const Vec3& n) const;
  /// The unit / sqrt(12) white_sigma_mm carries to the residual, before the incidence.
  double white_quantisation_mm() const;
  /// point_sigma_mm as FineOptions::point_sigma_mm takes it (a copy of this model).
  std::function<double(const Vec3&, const Vec3&)> point_sigma_function() const;
};

/// The sigma_i fine weighed each camera point with (FineResult::point_sigma_mm) when fine carried
/// them; else point_sigma_mm of the point on the skin fine matched it to (its CT normal under the
/// fine pose); sigma_mm(z) for a point without a match. What the verdict normalises residuals by and
/// predicted_spread_mm weighs with.
std::vector<double> point_sigmas(const NoiseModel& noise, const FineTarget& target, const std::vector<Vec3>& camera_points,
                                 const FineResult& fine);
/// The white share of each of those sigmas (NoiseModel::white_sigma_mm of the point on the skin fine
/// matched it to; 0 without a match): what predicted_pose_covariance counts per point, not per patch.
std::vector<double> point_white_sigmas(const NoiseModel& noise, const FineTarget& target, const std::vector<Vec3>& camera_points,
                                       const FineResult& fine);

struct Evidence {
  double median_depth_mm = 0;
  double expected_sigma_mm = 0;  ///< NoiseModel::sigma_mm at the median depth
  size_t face_points = 0;        ///< camera points in the face region
  size_t correspondences = 0;
  double inlier_fraction = 0;
  double inlier_rmse_mm = 0;
  double noise_ratio = 0;  ///< robust residual sigma / expected sigma, per point (1.4826 MAD of r_i / sigma_i)
  double overlap = 0;      ///< fraction of the CT face region facing the camera that the capture covers
  /// The overlap's counts (gather_evidence): CT face points it tests (facing the camera, not behind
  /// the target itself, not hidden), those a kept camera point covers, those hidden behind what the
  /// capture left out as not skin (CameraView: not counted), and of the tested points those where
  /// the capture's depth lies beyond the CT point by more than its noise allows -- the camera sees
  /// through where the pose puts skin: evidence against the pose (free_space_fraction: of overlap_points).
  size_t overlap_points = 0;
  size_t overlap_covered = 0;
  size_t overlap_hidden = 0;
  size_t free_space_violations = 0;
  double free_space_fraction = 0;
  int landmark_pairs = 0;
  double landmark_residual_mm = 0;  ///< median |T_fine ct - cam| over the eye/nose pairs
  double landmark_residual_max_mm = 0;
  double fine_coarse_rotation_deg = 0;
  double fine_coarse_translation_mm = 0;  ///< at the CT face-frame origin
  /// Residual structure: mean residual per face cell (~0.3 interocular wide). A different head
  /// leaves a smooth bias the noise cannot explain; noise averages out within a cell.
  struct Cell {
    int u = 0, v = 0;  ///< cell index in the CT face frame
    size_t points = 0;
    double mean_mm = 0;   ///< mean residual, each clipped to +-4 sigma_i
    double sigma_mm = 0;  ///< RMS of the expected sigma_i
  };
  std::vector<Cell> cell_stats;
  /// Face pixels each kept camera point stands for (FaceCrop::pixels / its points: >= 1 where the
  /// crop was subsampled to max_face_points), set by the caller. A cell's standard error counts its
  /// pixels (points x this), not its kept points, so the verdict does not depend on a speed option.
  double pixels_per_point = 1;
  /// The colour focal length of the capture (gather_evidence: the camera's fx): the noise patch in
  /// colour pixels grows as fx^2 (noise_patch_px); 0 = the calibration's.
  double focal_px = 0;
  /// The depth imagers' focal length in the capture's depth mode (gather_evidence: the noise
  /// model's): the same window spans (1004.7 / it)^2 the colour pixels (noise_patch_px).
  double depth_focal_px = 0;
  /// The noise patch's area against the one the thresholds assume at this focal length: (measured /
  /// assumed correlation width)^2 (DepthNoiseEstimate), 1 when not measured. A 4 px stereo window
  /// correlates the noise over 1/3 the area of the 7 px one every threshold was calibrated at, so
  /// a cell's mean and the pose rest on 3 x the independent samples the 7 px patch counts.
  double noise_patch_scale = 1;
  /// Filled by decide(): cells with enough points, those found biased, the worst bias.
  int cells = 0;
  int biased_cells = 0;
  double max_cell_bias_mm = 0;
  double max_cell_bias_z = 0;      ///< |bias| / its standard error
  double cell_chi2 = 0;            ///< mean over the cells of (bias / its standard error)^2: ~1 or less for noise
  double tre_spread_mm = 0;        ///< block-jackknife standard error of positions inside the head (stability.hpp)
  double predicted_spread_mm = 0;  ///< the same standard error as the sensor noise alone gives it (predicted_spread_mm, stability.hpp)
  /// Filled by decide(): sqrt(max(1, cell_chi2 / VerdictThresholds::cell_chi2_null)), the share of the
  /// residual structure the noise does not explain, and predicted_spread_mm times it with the skin
  /// offset's share in quadrature (what `precision` tests).
  double misfit_factor = 1;
  double precision_spread_mm = 0;
  /// The worst probe's shift per mm of a uniform skin offset (skin_offset_shift_mm; 0 when not
  /// computed), and filled by decide(): that times VerdictThresholds::skin_offset_sd_mm, the
  /// offset's share of precision_spread_mm (in quadrature with predicted x misfit).
  double offset_shift_per_mm = 0;
  double offset_spread_mm = 0;
  /// Filled by decide(): tre_spread_mm / predicted_spread_mm, the spread the capture's own residuals
  /// give the pose against the one its noise model predicts (0 when either was not measured).
  double spread_ratio = 0;
  /// Per-axis scale of the CT skin the face matches, in the face frame (u, v, w), fitted with the
  /// rigid pose (shape_scale.hpp), and the standard error of each from the noise model (0 = not measured).
  Vec3 shape_scale = Vec3::Ones();
  Vec3 shape_scale_se = Vec3::Zero();
  /// Filled by decide(): the largest |s_k - 1| over the axes whose deviation exceeds
  /// VerdictThresholds::shape_scale_z standard errors (0 when none does), and that axis (0 u, 1 v, 2 w).
  double shape_scale_deviation = 0;
  int shape_scale_axis = -1;
  /// The camera's depth scale as the face reads it: one isotropic scale of the CT skin the face
  /// matches, a uniform skin offset free beside it (ShapeScale::isotropic; the CT's scale is
  /// calibrated, so 1 + e is the camera's depth scale error e), its standard error (0 = not
  /// measured), that offset (mm), and the distance of the fitted face's centroid from the camera
  /// centre. A depth scale error e scales the scene about the camera centre: the rigid fit lays the
  /// CT on a face (1 + e) as far, so every target moves by about e x face_range_mm along the line of
  /// sight (docs/verdict.md, "The camera's depth scale").
  double depth_scale = 1;
  double depth_scale_se = 0;
  double depth_scale_skin_offset_mm = 0;
  double face_range_mm = 0;
  /// Filled by decide(): |depth_scale - 1| x face_range_mm, the target shift the reading implies,
  /// depth_scale_se x face_range_mm, its standard error (mm), and the shift when the reading lies
  /// beyond VerdictThresholds::depth_scale_z standard errors (0 when within them): what
  /// `depth_scale` tests.
  double depth_scale_shift_mm = 0;
  double depth_scale_shift_se_mm = 0;
  double depth_scale_deviation_mm = 0;
  bool fine_converged = false;
  std::string fine_convergence;
};

struct VerdictThresholds {
  size_t min_face_points = 1000;      ///< below this the fit rests on too small a patch
  double min_inlier_fraction = 0.70;  ///< inlier: |r| <= 3 sigma_i; a genuine capture loses < 10 %
  /// Robust residual sigma against the noise model: 1 for a genuine capture (the model bounds
  /// the sensor's RMS from above: 0.84-0.98 measured on the simulated pose set). The MAD estimate
  /// over >= 100 independent noise patches has a relative SE <= 0.12; 1.5 is > 4 SE above 1.
  double max_noise_ratio = 1.5;
  /// Of the CT face points the camera could see at the fitted pose (a depth buffer of the target:
  /// inner walls behind eyelids or nostrils left out); genuine: 0.81-0.99 on the CT and the T1.
  double min_overlap = 0.5;
  /// Gross-failure guards only. The CT and camera dlib landmarks disagree by 4-15 mm (median over
  /// the pairs) at the TRUE pose -- a modality gap between the normal-angle CT picture and the
  /// colour photo, not noise -- and the coarse pose is off by up to 26 deg while fine still
  /// lands within 0.3 mm (measured on the simulated pose set). These limits (~1.6 x the worst
  /// genuine values) only catch a fine pose that contradicts the landmarks outright; the
  /// surface tests above and below are what vouch for a transform.
  double max_landmark_residual_mm = 25.0;
  double max_fine_coarse_rotation_deg = 40.0;
  double max_fine_coarse_translation_mm = 40.0;
  /// Cell bias: |mean residual| must exceed both the noise (bias_z standard errors; the standard
  /// error counts one independent sample per noise-correlation patch of `correlation_px` pixels,
  /// times Evidence::noise_patch_scale: the capture's measured correlation)
  /// and an absolute floor of 2 x the CT model sigma, to count. One biased cell is a refusal.
  double bias_z = 5.0;
  double bias_floor_mm = 0.3;
  double correlation_px = 25.0;  ///< ~5 x 5 px stereo matching window, at correlation_fx_px
  /// The pose's predicted spread (predicted_spread_mm) counts one independent sample per this many
  /// pixels at correlation_fx_px: the integral of the noise's correlation, which is what a fit
  /// averaging over many patches sees. Noise blurred by a Gaussian of width s (the D415's 7 px window
  /// at 640x480: s = 1.83 px) correlates as exp(-d^2 / 4 s^2), whose integral is 4 pi s^2 = 42.1 px.
  /// At the cells' 25 px the fit's error ran 1.11-1.44 x the prediction (median 1.26) near and far, 1x and 2x
  /// (repeated noise draws, facereg_calibration_study; docs/verdict.md "What `precision` bounds").
  double pose_correlation_px = 42.1;
  /// The colour focal length correlation_px holds at: the D415's 640x480 mode, where every
  /// threshold was calibrated (960 / tan(34.7 deg) x 4/9 = 616.185 px; librealsense reports
  /// 615-617). The stereo window is fixed in the depth imagers' pixels, so in colour pixels its
  /// area grows as fx^2: 2.25 x at 1280x720 (noise_patch_px).
  double correlation_fx_px = 616.185;
  /// The depth imagers' focal length those patches hold at: the native 1280x720 mode (1004.7 px)
  /// every threshold was calibrated in. The window is fixed in the depth mode's pixels, so a
  /// coarser mode's spans more colour pixels: (1004.7 / f_depth)^2 the area, 2.28 x at 848x480.
  double correlation_depth_focal_px = kD415NativeDepthFocalPx;
  size_t min_cell_points = 40;  ///< a cell counts from this many face pixels (kept points x Evidence::pixels_per_point)
  int max_biased_cells = 0;
  /// Many cells each a little off (a deformed or different face the rigid fit spreads its misfit
  /// over) can stay under the one-cell test: the mean squared bias z over all cells catches them.
  /// Counted by the cells' pixels (issue 8, session 8) genuine fits score a median 0.78, 95th
  /// percentile 1.32-1.41, flat in distance (envelope seeds 1 and 2, max TRE < 1.5 mm; counted by the
  /// kept points they read 0.34 at 400-500 mm and 0.70 at 600-800 mm); the limit sits 1.2 x above
  /// that percentile as 1.3 did above the kept-point count's 1.03 (docs/verdict.md, "Cells count pixels").
  double max_cell_chi2 = 1.6;
  /// A cell cannot know its bias better than the CT skin is known (model_sigma_mm): the standard
  /// error in that mean has this floor (real cells: >= 0.15 mm, so it only guards huge cells).
  double cell_chi2_se_floor_mm = 0.1;
  /// Block-jackknife standard error of the positions inside the head (stability.hpp, 4 x 4 blocks:
  /// 15 degrees of freedom), two limits, both from genuine captures (envelope seed 1, 188 fits
  /// of the sample CT's own face at 1x and 2x noise, every occluder). Absolute: the spread is a
  /// measured TRE scale (max TRE / it: median 1.0), and on genuine fits it reads at most 1.6 x the
  /// noise-predicted spread (95th percentile of the ratio below); precision held that to 0.75 mm
  /// when this was set, so a fit whose own spread exceeds 0.75 x 1.6 = 1.2 mm is looser than any fit
  /// precision passes (precision's 0.70 mm since leaves this limit as measured, not re-derived).
  double max_tre_spread_mm = 1.2;
  /// Against the noise: a face the CT matches rigidly moves the pose as its noise predicts, one
  /// that does not match moves it more. Genuine fits read tre_spread / predicted_spread 0.7-1.6
  /// (5th-95th percentile, median 1.1; at most 2.31), the verdict study's genuine rows (with a
  /// uniform +-0.5 mm skin offset) 1.0-2.03; faces deformed by 0.5-0.75 mm RMS at the datasheet
  /// noise 1.9-12.7. The limit sits above every genuine fit measured (docs/verdict.md). Those
  /// ratios and the 2.5 were against the spread predicted with the cells' 25 px patch; against
  /// pose_correlation_px's (sqrt(42.1 / 25) = 1.30 x larger) the same test is 2.5 / 1.30 = 1.93.
  double max_spread_ratio = 1.93;
  /// Precision: the standard error of positions inside the head that the capture's measured noise
  /// gives the fit (predicted_spread_mm). The four-quadrant jackknife of the time scattered (three
  /// degrees of freedom) and accepted far-turned 2x-noise faces with max TRE 2.0-2.3 mm while
  /// reading 0.6-1.2 mm; this has no sampling scatter. Over the envelope (seeds 1 and 2, 2 x 192 captures,
  /// 273 fits every other rule passed) the max TRE was 1.34 x it (median; 95th percentile 3.0 x):
  /// at 0.75 mm none accepted reached 2 mm (max 1.69 mm), and 11 of 259 fits with max TRE < 1.5 mm
  /// were refused with them (docs/verdict.md, "Precision at elevated noise"). Re-set for the face
  /// region with the cheeks, which lowered this spread by ~10 % where far-turned 2x fits were no
  /// better for it: at 0.75 mm the verdict study then accepted 1.48-1.87 mm fits at its hardest pose
  /// (spread x misfit 0.71-0.75 mm) and envelope seed 1 had a 2.04 mm fit at 0.79 mm. At 0.70 mm the
  /// study's worst accepted is 1.65 mm, the envelope accepts none at 1.5-2 mm (3 before), none at
  /// >= 2 mm, and registers 3 / 6 / 5 / 9 fewer of 192 (seeds 1, 2, 3, 7; docs/verdict.md,
  /// "`precision` with the cheeks"). Session 9: that spread was ~1.3 x too small (it counted the
  /// cells' 25 px patch, not the correlation's integral: pose_correlation_px), and the 0.70 mm let a
  /// fit reach 2 mm 2.2 calibrated standard errors out (2.09 mm, `facereg simulate ... --seed 8162`).
  /// Now the limit is derived from the calibrated model: 2 mm is at least 3 standard errors at the
  /// worst target, and under the model's own covariance the max TRE over the 200 targets exceeds
  /// 3 x the spread in <= 0.1 % of draws at every pose measured (99.9th percentile 2.82-3.00 x;
  /// facereg_calibration_study; docs/verdict.md, "What `precision` bounds").
  double max_predicted_spread_mm = 2.0 / 3.0;
  /// ... and the noise is not the only thing the fit cannot see: a CT skin uniformly off the
  /// patient's (the iso-level's choice and partial volume, a few tenths of a mm; a sensor reading
  /// into the skin) moves the targets ~1.3 mm per mm of offset while the residual keeps nothing of
  /// it (docs/verdict.md, "A CT that is not the patient's skin"). `precision` counts such an offset
  /// as an unknown of this standard deviation: the pose's motion per mm of offset
  /// (skin_offset_pose_shift) times it at the worst probe, in quadrature with the noise's spread.
  /// 0.25 mm: the envelope's --skin-error draws (uniform in +-0.5 mm) have a standard deviation of
  /// 0.29 mm; half a 0.5 mm voxel of partial volume. Not fitted as a parameter: on clean captures
  /// such a fit reads a spurious offset (-0.2 to -0.6 mm at 2x noise, turned), a second-order bias
  /// of nearest-sample matching under the noise (docs/verdict.md, "A uniform skin offset in
  /// `precision`"). 0: not counted (the sessions before 11).
  double skin_offset_sd_mm = 0.25;
  /// ... but a face that does not match the CT rigidly misplaces the pose beyond what its noise
  /// predicts, and the misfit tests above see less of it the noisier the capture (at 2x noise a face
  /// deformed by 0.75 mm RMS passed cell_chi2 at 1.24 with max TRE 2.49 mm). So, as a least-squares
  /// covariance is scaled by its reduced chi-square, the predicted spread is scaled by
  /// sqrt(cell_chi2 / cell_chi2_null) when the cells hold more structure than genuine captures do:
  /// a misfit correlated over a cell propagates to the pose as noise of that size would.
  /// cell_chi2_null is the cell chi2 genuine captures score (the cell standard error is conservative):
  /// median 0.46 over the 219 fits with max TRE < 1.5 mm of envelope seeds 1 and 2 (1x and 2x), 0.57
  /// over the verdict study's 12 genuine 2x rows (docs/verdict.md, "The misfit at elevated noise").
  /// Counted by pixels the genuine median is 0.78, but at 0.75-0.8 the misfit scaling let a 2.04 mm
  /// envelope fit and a 2.76 mm occluded study fit through; 0.6 passes none >= 2 mm and keeps the
  /// kept-point count's genuine yield (docs/verdict.md, "Cells count pixels").
  /// So 0.6 is not the chi2 of noise alone, and is kept as a margin (session 10, measured on the
  /// calibrated spread: docs/verdict.md, "The misfit factor's null"): fits from the truth with no
  /// misfit score a mean 0.75-0.83 (0.66 at 1x, 0.85 at 2x); their RMS error over `precision`'s
  /// spread reads 0.76-0.94 at 0.6, where a null of 0.8 would read 0.88-1.05. But 0.8 accepts 7
  /// more heads stretched anterior-posterior (2.75-4.84 mm, verdict study --scales), whose cell chi2
  /// (1.0-1.6) the genuine fits it would gain share (0.64-1.41): no null tells them apart.
  double cell_chi2_null = 0.6;
  /// Shape: a face that is the CT's skin stretched along one face axis (a CT whose slice spacing is
  /// wrong, a different head) refuses when some per-axis scale |s_k - 1| exceeds both shape_scale_z
  /// standard errors and max_shape_scale_deviation (docs/verdict.md, "A head of the wrong shape").
  /// Genuine fits (envelope seed 1: 317 fits every other rule passed, pipeline and from the truth)
  /// read at most 3.4 standard errors on any axis (95th percentile 2.7: the noise-model errors are
  /// about right) and |s - 1| <= 0.022. Since the quantisation counts once per point (session 10)
  /// envelope seeds 1-3 read at most 3.5 / 3.8 / 4.0 (95th percentile 2.5-2.7; seed 3's 3.96 with
  /// |s - 1| 0.010, the nearest past 0.02 at 3.8): z = 4 was set on the old, ~5 % larger errors.
  /// The occluded study's heads stretched 5 % S-I read s_v
  /// 1.035-1.046 (5-18 standard errors at 1x noise), those 3 % wider s_u 1.016-1.028 (2.7-13.5).
  double shape_scale_z = 4.0;
  double max_shape_scale_deviation = 0.02;
  /// The camera's depth scale (docs/verdict.md, "The camera's depth scale"): refused when the
  /// face reads a depth scale error beyond depth_scale_z standard errors that moves the targets by
  /// more than max_depth_scale_shift_mm. The study's genuine fits (facereg_depth_bias_study: the
  /// true camera and a skin 0.5 mm off the CT, 1x and 2x noise, occluded or not) read at most 3.0
  /// standard errors; a camera 0.5-1 % off in scale moves the targets 2-8 mm and its reading is
  /// beyond 4 standard errors only near (~450-550 mm) and at 1x noise: the rest cannot be seen
  /// (the standard error x the face's range is 0.5-2 mm at 1x, to ~5 mm at 2x), so the depth scale must be
  /// calibrated (README, "What it cannot see").
  double depth_scale_z = 4.0;
  double max_depth_scale_shift_mm = 1.0;
  /// Free space (Evidence::free_space_fraction; docs/verdict.md, "Free space"): of the CT face points
  /// the overlap tests, the share where the capture's depth lies beyond the fitted skin by more than
  /// its noise allows -- the camera sees through where the pose puts skin. Genuine fits read 0.000
  /// (envelope seeds 1-3, every fit < 1.5 mm; the verdict studies' genuine rows), faces deformed or
  /// stretched up to 0.016; the T1 head fitted as the CT 0.013-0.36 (median ~0.09), wrong poses of the
  /// CT's own face 0.02-0.36. 0.05 sits 3 x above the deformed faces' maximum, for what the simulator
  /// does not draw (a real sensor's mixed pixels at the face's outline). The last rule: it refuses no
  /// fit that every other rule passes in any run measured, and stands behind them against a wrong head.
  /// Without a CameraView (the tracker) the fraction is 0 and the rule passes.
  double max_free_space_fraction = 0.05;
};

struct Verdict {
  bool ok = false;
  std::string reason;  ///< why not (empty when ok)
  std::string rule;    ///< the test that refused: "face_points", "converged", "fine_vs_coarse", "inliers", "noise_ratio",
                       ///< "biased_cells", "cell_chi2", "shape_scale", "depth_scale", "tre_spread", "precision", "overlap", "landmarks",
                       ///< "free_space";
                       ///< empty when ok
};

/// What the camera saw along each CT point's ray, for the overlap (gather_evidence): the capture's
/// depth (aligned to the colour camera gather_evidence is given), and the pixels the capture left
/// out of the face as not skin: find_occluders' (a tube standing off the skin) and find_not_skin's
/// (tape, eye pads, a drape by their colour; 0 where it did not judge). Any may be null: without
/// the capture the overlap is the CT's alone (every tested point counts, none is hidden).
struct CameraView {
  const Capture* capture = nullptr;
  const Image<uint8_t>* occluders = nullptr;
  const Image<uint8_t>* not_skin = nullptr;
};

/// Camera face points are in the camera frame; the fine result's match/residual refer to them.
/// Overlap: the CT face-region points that face the camera (within 70 deg of the line of sight:
/// beyond that the D415 returns no depth) and project into the image, covered when a camera point
/// lies within 3 pixel footprints; points behind the target's own nearer skin (the nose at 30 deg
/// yaw, the orbit behind an MR's eyelids) are not tested. With `view`, free space: an uncovered
/// point whose pixel the capture left out as not skin, and whose depth there is nearer than the
/// point, as near within its noise, or missing, is hidden behind what the capture knows is no skin
/// (a tube, eye pads, tape, a drape) and not tested either; an uncovered point whose pixel's depth
/// lies beyond it by more than its noise is a free-space violation (counted, still uncovered).
Evidence gather_evidence(const FineTarget& target, const FaceRegion& ct_region, const std::vector<Vec3>& camera_face_points,
                         const FineResult& fine, const CoarseResult& coarse, const Landmarks3D& ct_landmarks,
                         const Landmarks3D& camera_landmarks, const NoiseModel& noise, const PinholeCamera& camera,
                         const CameraView& view = {});

/// A test's noise patch with the capture's measured correlation (Evidence::noise_patch_scale, the
/// patch's area against the calibration's) trusted only in the direction that makes the test
/// stricter: the width is read on the windows of noise alone (depth_noise.hpp), but before that
/// the tube's and tape's edges read it narrow on genuine captures (session 7) and the reading
/// remains a sample, so a looser test on a measured narrow patch is not to be had.
enum class PatchUse {
  kPoseSpread,  ///< predicted_spread_mm: a larger patch predicts a looser pose (stricter `precision`)
  kMisfit,      ///< the cells and shape_scale: a smaller patch gives smaller standard errors (stricter)
};

/// Colour pixels sharing one noise-correlation patch in a capture of colour focal length fx_px:
/// correlation_px (kMisfit) or pose_correlation_px (kPoseSpread) x (fx_px / correlation_fx_px)^2,
/// x (correlation_depth_focal_px / depth_focal_px)^2 for a depth mode of that focal (0 = the
/// calibration's). Without the scale a 1280x720 capture counted 2.25 x the independent patches it
/// has, and its predicted spread read 1.5 x too small (docs/benchmarks.md, "Variations the envelope
/// never drew"); an 848x480 depth mode's would count 2.28 x (docs/benchmarks.md, "Depth modes and Min-Z").
double noise_patch_px(const VerdictThresholds& thresholds, double fx_px, PatchUse use = PatchUse::kMisfit, double depth_focal_px = 0);

/// `calibrated_patch` x max(1, measured_scale) for kPoseSpread, x min(1, measured_scale) for kMisfit.
double stricter_patch(double calibrated_patch, double measured_scale, PatchUse use);

/// Kept camera points sharing one noise patch in the capture `evidence` judges: the patch's colour
/// pixels at its focal length (noise_patch_px), the measured correlation trusted only where that
/// makes `use` stricter (stricter_patch), over the face pixels each kept point stands for
/// (Evidence::pixels_per_point). What the cells, shape_scale and the predicted spread count by.
double kept_points_per_patch(const Evidence& evidence, const VerdictThresholds& thresholds, PatchUse use);

/// Fills the cell summary of `evidence` (cells, biased_cells, max_cell_bias_*) and decides.
Verdict decide(Evidence& evidence, const VerdictThresholds& thresholds = {});

/// Every verdict rule as a row (the report's table), in the order decide() tests them: what it
/// measures, the value, the limit, and whether it passes. `evidence` as decide() left it (cells
/// filled). decide() refuses on the first row that fails.
struct RuleCheck {
  std::string rule;  ///< Verdict::rule's name
  std::string what;  ///< in words
  double value = 0;
  double threshold = 0;
  std::string comparison;  ///< ">=" or "<=": value must be ... threshold to pass
  bool pass = false;
};
std::vector<RuleCheck> verdict_checks(const Evidence& evidence, const VerdictThresholds& thresholds = {});

}  // namespace facereg
