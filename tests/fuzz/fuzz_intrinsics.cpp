// camera_intrinsic.json of a capture folder on arbitrary bytes (the colour and depth are valid).
#include "fuzz_capture_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto dir = facereg::fuzz::capture_folder("capture");
  facereg::fuzz::write_file(dir / "camera_intrinsic.json", data, size);
  return facereg::fuzz::expect_answer([&] { facereg::read_capture(dir.string()); });
}
