// One D415 frame of a scene: correlated stereo depth noise, dropouts, quantisation, and the
// colour image (Lambertian skin and drape, sensor noise).
#include <algorithm>
#include <cmath>
#include <random>

#include "facereg/simulate/simulate.hpp"

namespace facereg {
namespace {

// Portable standard normals (std::normal_distribution differs between standard libraries, and
// a seed must give the same capture everywhere): Box-Muller on the 53-bit uniforms of mt19937_64.
class Normal {
 public:
  explicit Normal(std::mt19937_64& rng) : rng_(rng) {}
  double operator()() {
    if (have_) {
      have_ = false;
      return spare_;
    }
    const double u1 = uniform_open(), u2 = uniform_open();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2 * M_PI * u2);
    have_ = true;
    return r * std::cos(2 * M_PI * u2);
  }
  double uniform_open() { return (static_cast<double>(rng_() >> 11) + 0.5) * (1.0 / 9007199254740992.0); }  // (0, 1)

 private:
  std::mt19937_64& rng_;
  bool have_ = false;
  double spare_ = 0;
};

// A unit-variance Gaussian field correlated over the stereo matching window: white noise blurred
// by a Gaussian whose FWHM is the window (in output pixels), renormalised so each pixel has
// variance 1 exactly. Generated on a padded grid so borders are as correlated as the middle.
Image<float> correlated_field(int w, int h, double sigma_px, Normal& normal) {
  const int rad = std::max(1, static_cast<int>(std::ceil(3 * sigma_px)));
  std::vector<double> k(2 * rad + 1);
  double sum2 = 0;
  for (int i = -rad; i <= rad; ++i) {
    k[i + rad] = std::exp(-0.5 * i * i / (sigma_px * sigma_px));
    sum2 += k[i + rad] * k[i + rad];
  }
  const double norm = 1.0 / sum2;  // separable 2D blur of unit white noise: variance (sum k^2)^2
  const int pw = w + 2 * rad, ph = h + 2 * rad;
  std::vector<double> white(static_cast<size_t>(pw) * ph);
  for (double& v : white) v = normal();
  std::vector<double> tmp(static_cast<size_t>(w) * ph);
  for (int y = 0; y < ph; ++y)
    for (int x = 0; x < w; ++x) {
      double acc = 0;
      const double* row = &white[static_cast<size_t>(y) * pw + x];
      for (int i = 0; i <= 2 * rad; ++i) acc += k[i] * row[i];
      tmp[static_cast<size_t>(y) * w + x] = acc;
    }
  Image<float> out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double acc = 0;
      for (int i = 0; i <= 2 * rad; ++i) acc += k[i] * tmp[static_cast<size_t>(y + i) * w + x];
      out(x, y) = static_cast<float>(acc * norm);
    }
  return out;
}

uint8_t to_dn(double v) { return static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

}  // namespace

Capture simulate_frame(const SimulatedScene& s, const SimulateOptions& o, int frame) {
  const PinholeCamera& cam = s.camera;
  const int w = cam.width, h = cam.height;
  // One stream per (seed, frame): frames are independent and any one can be regenerated alone.
  std::seed_seq seq{static_cast<uint32_t>(o.seed), static_cast<uint32_t>(o.seed >> 32), static_cast<uint32_t>(frame), 0x0d415u};
  std::mt19937_64 rng(seq);
  Normal normal(rng);

  Capture c;
  c.camera = cam;
  c.depth_scale = o.depth_scale;
  c.depth = Image<uint16_t>(w, h, 0);
  c.color = Image<Rgb>(w, h);

  // Depth. The noise correlation length is the matching window, converted from native depth
  // pixels to colour pixels by the ratio of focal lengths; FWHM = window -> sigma = window / 2.355.
  const double sigma_px = std::max(0.5, o.stereo_window_px / 2.355 * cam.fx / o.depth_focal_px);
  const Image<float> field = correlated_field(w, h, sigma_px, normal);
  const double unit_mm = o.depth_scale * 1000.0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool drop = normal.uniform_open() < o.dropout;  // drawn for every pixel: streams stay aligned
      if (s.invalid(x, y) || drop) continue;
      const double z = s.depth(x, y);
      const Vec3 ray = cam.unproject(x, y, 1.0).normalized();
      const double cos_inc = std::max(1e-6, -static_cast<double>(s.normal(x, y).cast<double>().dot(ray)));
      const double grazing = std::min(1.0 / cos_inc, o.grazing_noise_cap);
      const double gain = s.noise_gain.empty() ? 1.0 : s.noise_gain(x, y);
      const double zn = z + d415_depth_rms_mm(z, o) * gain * grazing * field(x, y);
      const long units = std::lround(zn / unit_mm);
      if (units >= 1 && units <= 65535) c.depth(x, y) = static_cast<uint16_t>(units);
    }

  // Colour: a light 60 mm above the lens (the D415 sits under an OR lamp or ring light), Lambertian
  // reflectance, a little ambient, then per-channel sensor noise.
  const Vec3 light(0, -60, 0);
  const double ambient = 0.12;
  const Vec3 skin(224, 172, 140), background(70, 125, 150), tube(205, 220, 228), hose(95, 145, 205), headrest(72, 74, 80);
  auto albedo_of = [&](SceneLabel l) -> const Vec3& {
    switch (l) {
      case SceneLabel::kSkin:
        return skin;
      case SceneLabel::kTube:
        return tube;
      case SceneLabel::kHose:
        return hose;
      case SceneLabel::kTape:
        return s.occluders.tape.colour;
      case SceneLabel::kEyePad:
        return s.occluders.eye_pads.colour;
      case SceneLabel::kDrape:
        return s.occluders.drape.colour;
      case SceneLabel::kHeadrest:
        return headrest;
      case SceneLabel::kBackground:
        break;
    }
    return background;
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Vec3 p = cam.unproject(x, y, s.depth(x, y));
      const Vec3 l = (light - p).normalized();
      const double lambert = std::max(0.0, static_cast<double>(s.normal(x, y).cast<double>().dot(l)));
      const Vec3& albedo = albedo_of(static_cast<SceneLabel>(s.label(x, y)));
      const Vec3 v = albedo * (ambient + (1 - ambient) * lambert);
      const double nr = normal(), ng = normal(), nb = normal();
      c.color(x, y) = {to_dn(v.x() + o.color_noise_dn * nr), to_dn(v.y() + o.color_noise_dn * ng), to_dn(v.z() + o.color_noise_dn * nb)};
    }
  return c;
}

Simulation simulate(const Mesh& skin, const SimulateOptions& options) {
  Simulation sim;
  sim.scene = render_scene(skin, options);
  sim.frames.reserve(options.frames);
  for (int f = 0; f < options.frames; ++f) sim.frames.push_back(simulate_frame(sim.scene, options, f));
  return sim;
}

}  // namespace facereg
