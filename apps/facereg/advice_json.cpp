// registration.json's "advice" (advice_json.hpp).
#include "advice_json.hpp"

namespace facereg::cli {

nlohmann::json advice_json(const CaptureAdvice& a) {
  nlohmann::json j = {
      {"face_depth_mm", a.face_depth_mm},  // the face's median depth now
      {"precision_spread_mm", a.precision_spread_mm},
      {"limit_mm", a.limit_mm},
      {"noise_share", a.noise_share},  // of precision_spread_mm^2: what the distance moves (the rest is the misfit's)
      {"limit_face_depth_mm", a.limit_depth_mm},
      {"advised_face_depth_mm", a.advised_depth_mm},
      {"aimed_mm", a.aimed_mm},  // margin x limit_mm: what advised_face_depth_mm aims at (a re-capture's spread scatters about it)
      {"predicted_at_advised_mm", a.predicted_at_advised_mm},
      {"distance_exponent", a.distance_exponent},  // spread ~ depth^p, p read off the fit's own covariance (0: the z^3 law)
      {"expected_to_pass_at_advised", a.passes_at_advised},
      {"given_with_refusal", a.given},  // the refusal's reason says it: a refusal a nearer capture can mend (advice_applies)
      {"nearest_face_depth_mm", a.nearest_mm},
      {"nearest_set_by", a.nearest_by_frame ? "colour_frame" : "sensor"},
      {"frames_fused", a.frames},
      {"face_relief_mm", a.relief_mm},           // the face's median depth minus its nearest point's
      {"forehead_covered", a.forehead_covered},  // its colour not the skin's: the skin colour was learned from the face
      {"note",
       "predicted from this capture's own measured noise, predicted spread and misfit factor (docs/verdict.md, \"Advice\"): the "
       "spread `precision` tests at other distances of the camera along its axis (the sensor noise ~ z^2, the independent noise "
       "patches on the face ~ 1 / z^2: ~ z^3, the misfit's share held), limit_face_depth_mm where it reaches limit_mm, "
       "advised_face_depth_mm where it reaches aimed_mm (not nearer than nearest_face_depth_mm: the D415's range or the "
       "face leaving the colour frame). A prediction, not a promise: the re-capture is judged afresh"}};
  if (a.depth_mode_known) {  // the capture said its depth mode: the advised one, and its Min-Z under the face's relief
    j["depth_mode"] = depth_mode_text(a.depth_mode);
    j["depth_mode_changed"] = a.depth_mode_changed;
    j["depth_min_z_mm"] = a.min_z_mm;
  }
  if (a.static_share >= 0) {
    j["static_noise_share"] = a.static_share;  // of one frame's noise variance, repeated from frame to frame (measured fusion)
    j["frames_needed"] = a.frames_needed;      // 0: no burst up to max_frames reaches aimed_mm at this distance
    j["max_frames"] = a.max_frames;
    j["predicted_at_max_frames_mm"] = a.predicted_at_max_frames_mm;
  }
  return j;
}

}  // namespace facereg::cli
