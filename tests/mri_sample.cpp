#include "mri_sample.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "ct_sample.hpp"
#include "facereg/volume/read_volume.hpp"
#include "test_support.hpp"

namespace facereg::test {

std::string t1_path() { return source_dir() + "/../shared/data/mri/T1_head_ext2.nii.gz"; }

PreparedHead prepare_head(Volume volume) {
  PreparedHead h;
  h.volume = std::move(volume);
  h.skin = extract_skin(h.volume, {}, &h.skin_info);
  h.face = find_ct_face(h.skin, detector());
  h.places = drop_landmarks_at_field_edge(h.face.landmarks, h.volume);
  return h;
}

const PreparedHead& prepared_t1() {
  static const PreparedHead h = prepare_head(read_volume(t1_path()));
  return h;
}

Volume with_rician_noise(const Volume& v, double sigma, unsigned seed) {
  Volume out = v;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  for (float& x : out.values) {
    const double re = x + noise(rng), im = noise(rng);
    x = static_cast<float>(std::sqrt(re * re + im * im));
  }
  return out;
}

Volume with_bias_field(const Volume& v, const Vec3& centre_lps) {
  Volume out = v;
  for (int k = 0; k < v.size[2]; ++k)
    for (int j = 0; j < v.size[1]; ++j)
      for (int i = 0; i < v.size[0]; ++i) {
        const double r = (v.to_physical(Vec3(i, j, k)) - centre_lps).norm() / 100.0;
        out.values[v.index(i, j, k)] *= static_cast<float>(std::max(0.5, 1.25 - 0.5 * r * r));
      }
  return out;
}

Volume resampled(const Volume& v, double spacing_mm) {
  Volume out;
  out.origin = v.origin;
  out.direction = v.direction;
  out.spacing = Vec3::Constant(spacing_mm);
  for (int a = 0; a < 3; ++a) out.size[a] = static_cast<int>(std::floor((v.size[a] - 1) * v.spacing[a] / spacing_mm)) + 1;
  out.values.resize(out.voxel_count());
  for (int k = 0; k < out.size[2]; ++k)
    for (int j = 0; j < out.size[1]; ++j)
      for (int i = 0; i < out.size[0]; ++i) {
        // Same axes and origin: the index scales per axis.
        const Vec3 p(i * spacing_mm / v.spacing[0], j * spacing_mm / v.spacing[1], k * spacing_mm / v.spacing[2]);
        const int i0 = std::min(static_cast<int>(p.x()), v.size[0] - 2), j0 = std::min(static_cast<int>(p.y()), v.size[1] - 2),
                  k0 = std::min(static_cast<int>(p.z()), v.size[2] - 2);
        const double fx = p.x() - i0, fy = p.y() - j0, fz = p.z() - k0;
        double sum = 0;
        for (int c = 0; c < 8; ++c) {
          const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
          sum += (di ? fx : 1 - fx) * (dj ? fy : 1 - fy) * (dk ? fz : 1 - fz) * v.at(i0 + di, j0 + dj, k0 + dk);
        }
        out.values[out.index(i, j, k)] = static_cast<float>(sum);
      }
  return out;
}

}  // namespace facereg::test
