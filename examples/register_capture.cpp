// One capture registered against one CT through the facereg library.
//   register_capture CT CAPTURE
// CT: a DICOM folder or a volume file (.nrrd, .nii.gz, ...), or the output folder of
// `facereg ct-face` (its skin and landmarks are reused). CAPTURE: a capture folder or a .bag.
// Prints ct_to_camera (CT LPS mm -> colour camera mm) and exits 0; a refusal exits 3, an
// unusable input 2 (the CLI's codes).
#include <cstdio>
#include <filesystem>

#include "facereg/core/error.hpp"
#include "facereg/pipeline/load_capture.hpp"
#include "facereg/pipeline/register.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s CT|CT_FACE_DIR CAPTURE\n", argv[0]);
    return 2;
  }
  try {
    const facereg::Capture capture = facereg::load_capture(argv[2]).capture;
    const facereg::FaceDetector detector;  // dlib's 68-landmark model: load once, reuse
    const std::string ct = argv[1];
    const facereg::CtModel model =
        std::filesystem::exists(ct + "/ct_face.json") ? facereg::load_ct_model(ct) : facereg::prepare_ct_model(ct, detector);
    const facereg::Registration r = facereg::register_capture(model, capture, detector);
    if (!r.ok) {
      std::printf("refused (%s, rule %s): %s\n", r.stage.c_str(), r.rule.c_str(), r.reason.c_str());
      return 3;  // never use r.ct_to_camera of a refusal
    }
    const facereg::Mat4 m = r.ct_to_camera.matrix();
    std::printf("ct_to_camera\n");
    for (int i = 0; i < 4; ++i) std::printf("%.6f %.6f %.6f %.6f\n", m(i, 0), m(i, 1), m(i, 2), m(i, 3));
    std::printf("rmse %.3f mm, TRE spread %.2f mm\n", r.evidence.inlier_rmse_mm, r.evidence.tre_spread_mm);
    return 0;
  } catch (const facereg::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const facereg::Refusal& e) {
    std::fprintf(stderr, "refused: %s\n", e.what());
    return 3;
  }
}
