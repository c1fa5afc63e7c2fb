// ct_face.json of a `facereg ct-face` folder on arbitrary bytes, beside a small valid skin.ply
// (an 80 mm sphere): load_ct_model as `register --ct-model` runs it.
#include <cmath>

#include "facereg/pipeline/register.hpp"
#include "facereg/skin/mesh_io.hpp"
#include "fuzz_support.hpp"

namespace {

facereg::Mesh sphere() {
  facereg::Mesh m;
  const int rings = 12, segments = 24;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double theta = M_PI * r / rings, phi = 2 * M_PI * s / segments;
      const facereg::Vec3f n(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
      m.vertices.push_back(80.0f * n);
      m.normals.push_back(n);
    }
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const int a = r * segments + s, b = r * segments + (s + 1) % segments;
      m.triangles.push_back({a, a + segments, b});
      m.triangles.push_back({b, a + segments, b + segments});
    }
  return m;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto dir = facereg::fuzz::scratch() / "ct_model";
  static const bool skin_written = [&] {
    std::filesystem::create_directories(dir);
    facereg::write_ply(sphere(), (dir / "skin.ply").string());
    return true;
  }();
  (void)skin_written;
  facereg::fuzz::write_file(dir / "ct_face.json", data, size);
  return facereg::fuzz::expect_answer([&] { facereg::load_ct_model(dir.string()); });
}
