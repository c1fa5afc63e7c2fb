// The verdict's rules as table rows, in decide()'s order (the report shows every one of them).
#include "facereg/verdict/verdict.hpp"

namespace facereg {

std::vector<RuleCheck> verdict_checks(const Evidence& e, const VerdictThresholds& t) {
  std::vector<RuleCheck> rows;
  auto at_least = [&](const char* rule, const char* what, double value, double limit) {
    rows.push_back({rule, what, value, limit, ">=", !(value < limit)});  // as decide(), NaN included
  };
  auto at_most = [&](const char* rule, const char* what, double value, double limit) {
    rows.push_back({rule, what, value, limit, "<=", !(value > limit)});
  };
  at_least("face_points", "camera points in the face region", static_cast<double>(e.face_points), static_cast<double>(t.min_face_points));
  at_least("converged", "fine registration converged (1 = yes)", e.fine_converged ? 1 : 0, 1);
  at_most("fine_vs_coarse", "rotation from the coarse pose (deg)", e.fine_coarse_rotation_deg, t.max_fine_coarse_rotation_deg);
  at_most("fine_vs_coarse", "translation from the coarse pose (mm)", e.fine_coarse_translation_mm, t.max_fine_coarse_translation_mm);
  at_least("inliers", "fraction of face points within 3 sigma of the CT skin", e.inlier_fraction, t.min_inlier_fraction);
  at_most("noise_ratio", "robust residual sigma / expected sensor sigma", e.noise_ratio, t.max_noise_ratio);
  at_most("biased_cells", "face cells off the CT skin beyond noise", e.biased_cells, t.max_biased_cells);
  at_most("cell_chi2", "mean squared cell bias (standard errors^2)", e.cell_chi2, t.max_cell_chi2);
  at_most("shape_scale", "largest per-axis scale |s - 1| of the CT skin beyond its standard errors", e.shape_scale_deviation,
          t.max_shape_scale_deviation);
  at_most("depth_scale", "target shift the face's depth scale reading implies, beyond its standard errors (mm)", e.depth_scale_deviation_mm,
          t.max_depth_scale_shift_mm);
  at_most("tre_spread", "jackknife spread of points inside the head (mm)", e.tre_spread_mm, t.max_tre_spread_mm);
  at_most("tre_spread", "jackknife spread / noise-predicted spread", e.spread_ratio, t.max_spread_ratio);
  at_most("precision", "noise-propagated standard error inside the head, misfit-scaled (mm)", e.precision_spread_mm,
          t.max_predicted_spread_mm);
  at_least("overlap", "fraction of the facing CT face region covered", e.overlap, t.min_overlap);
  at_most("landmarks", "median landmark distance after fine (mm)", e.landmark_residual_mm, t.max_landmark_residual_mm);
  at_most("free_space", "share of the tested CT face points the camera sees past", e.free_space_fraction, t.max_free_space_fraction);
  return rows;
}

}  // namespace facereg
