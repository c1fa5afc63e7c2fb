/// The depth noise of one capture, measured from its own surface (no CT): residuals of robust
/// local quadric fits over windows well beyond the stereo noise's correlation length, corrected
/// for the part of the correlated noise a quadric absorbs, for the depth quantisation and for
/// grazing incidence, pooled by the median over windows (edges, occluders and the nose's
/// non-quadric shape spoil a minority of windows). Method and figures: docs/verdict.md.
///
/// The result is the coefficient c of sigma_z = c * z^2 (single frame, along the ray, at normal
/// incidence): the D415 datasheet's is subpixel / (focal * baseline) = 0.08 / (1004.7 * 55)
/// = 1.45e-6 / mm (NoiseModel, verdict.hpp), so c over that is the capture's noise scale. @file
#pragma once

#include <cstddef>

#include "facereg/capture/capture.hpp"
#include "facereg/capture/depth_mode.hpp"

namespace facereg {

struct DepthNoiseOptions {
  /// Noise correlation assumed: the D4's stereo matching window, 7 px at the depth imagers' native
  /// 1280x720 (focal 1004.7 px), as in docs/simulator.md; in colour pixels a Gaussian of
  /// sigma = window / 2.355 * fx / focal. A window of +-window_sigmas of those on each side. The
  /// correction for what a window absorbs uses the width measured on the capture instead.
  double matching_window_px = 7.0;
  double depth_focal_px = kD415NativeDepthFocalPx;  ///< used when the capture does not say its depth mode's (Capture::depth_focal_px)
  /// The measured correlation width replaces the assumed one when it reads beyond this factor of
  /// it either way (7 px captures read 0.83-1.08 x; 4 px ones 0.57-0.63 x, 12 px 1.44-1.53 x).
  double correlation_tolerance = 1.3;
  /// The noise and its correlation are read on the windows whose noise variance (per z^4 and
  /// incidence, as the model scales it) is within this factor of the median window's: beyond it a
  /// window holds an edge or a shape no quadric follows (the tube, the hose, a tape strip's edge),
  /// whose residuals are no noise and fall off faster than the noise's (docs/verdict.md).
  double max_variance_ratio = 4.0;
  double window_sigmas = 3.0;     ///< 13 x 13 px at 640 x 480: larger windows see the face's shape (docs/verdict.md)
  double min_valid = 0.9;         ///< fraction of a window's pixels with depth
  double min_inliers = 0.9;       ///< fraction within 3 robust sigma of the fit
  double grazing_cap = 3.0;       ///< noise grows as 1/cos(incidence), at most this factor
  double max_incidence_deg = 60;  ///< windows seen more obliquely are skipped (the head's flanks: no quadric)
  double near_band_mm = 200.0;    ///< pixels within this of the nearest depth (the head), when no mask
  /// The head's nearest depth (mm) the band starts at, when the caller knows it (head_front_z: the
  /// nearest front broader than a hose); 0 = the 2nd percentile of the usable pixels' depths.
  double near_mm = 0;
  size_t max_windows = 400;  ///< evenly spaced: bounded time
};

struct DepthNoiseEstimate {
  bool ok = false;            ///< false: too few usable windows (then coefficient = 0)
  double coefficient = 0;     ///< sigma_z = coefficient * z^2 (mm^-1), median over windows
  double standard_error = 0;  ///< of the coefficient (1.4826 MAD / sqrt(windows))
  double median_depth_mm = 0;
  int windows = 0;      ///< usable windows, max_variance_ratio's outliers left out
  double absorbed = 0;  ///< fraction of the correlated noise variance a window's quadric absorbs (at the measured width)
  /// The noise correlation's Gaussian sigma in colour pixels (ACF exp(-d^2 / (4 s^2))), measured
  /// from the residuals' lag 1-3 autocorrelation; 0 when too few windows held enough noise above
  /// the quantisation to read it (then the assumed width is used).
  double correlation_sigma_px = 0;
  double assumed_correlation_sigma_px = 0;  ///< DepthNoiseOptions::matching_window_px in colour pixels
  /// The width the absorbed share and the verdict's noise patch use: the measured one when it is
  /// beyond correlation_tolerance of the assumed one, else the assumed one.
  double used_correlation_sigma_px = 0;
  int correlation_windows = 0;  ///< windows the correlation was read on
  /// Share of the residual variance (beyond quantisation) that is white: the fit of the ACF's
  /// shape, (1 - white) x the quadric's residual ACF at the width (depth_noise.cpp).
  double white_share = 0;
};

/// `mask` (optional, same size as the depth): the pixels to measure on (non-zero); empty = every
/// valid pixel within near_band_mm of the nearest depth. `skip` (optional, same size): pixels
/// never used, nor counted for the nearest depth (find_occluders': a hose nearer than the face).
DepthNoiseEstimate estimate_depth_noise(const Capture& capture, const DepthNoiseOptions& options = {}, const Image<uint8_t>& mask = {},
                                        const Image<uint8_t>& skip = {});

}  // namespace facereg
